/* The settled-packing cache: a stage marked `cache = true` saves its state at its end as a
 * checkpoint (checkpoint.c) named by a hash of everything that stage depends on; the scene
 * layer computes the hash (src/scene/stages.c) and decides when to load and save. */
#include "io/io.h"

#include <errno.h>
#include <string.h>

void gr_cache_path(const char *dir, uint64_t hash, char *buf, size_t n)
{
    snprintf(buf, n, "%s/packing-%016llx.ckpt", dir, (unsigned long long)hash);
}

int gr_cache_prepare_dir(const char *dir, gr_diag *d)
{
    if (gr_io_mkdir_p(dir))
        return gr_diag_set(d, GR_ERR_IO, "cannot create cache folder %s: %s", dir,
                           strerror(errno));
    return GR_OK;
}
