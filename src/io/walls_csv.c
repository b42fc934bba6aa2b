/* walls.csv: a row per wall at every output instant (the wall's contact count, force sums,
 * torque, h' and the stresses), flushed each time so a crash loses nothing written. */
#include "io/io.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

struct gr_walls_csv {
    FILE *f;
    char *path;
};

int gr_io_mkdir_p(const char *dir)
{
    char buf[4096];
    snprintf(buf, sizeof buf, "%s", dir);
    for (char *p = buf + 1; *p; p++)
        if (*p == '/') {
            *p = 0;
            mkdir(buf, 0777);
            *p = '/';
        }
    return mkdir(buf, 0777) == 0 || errno == EEXIST ? 0 : -1;
}

/* --resume: the file goes on from the length it had at the checkpoint */
static FILE *reopen(const char *path, long bytes, gr_diag *d)
{
    struct stat st;
    if (stat(path, &st) || st.st_size < bytes) {
        gr_diag_set(d, GR_ERR_IO, "cannot resume: %s is missing or shorter (%lld bytes) than "
                    "when the checkpoint was written (%ld bytes)", path,
                    stat(path, &st) ? -1LL : (long long)st.st_size, bytes);
        return NULL;
    }
    if (truncate(path, (off_t)bytes)) {
        gr_diag_set(d, GR_ERR_IO, "cannot resume: truncating %s: %s", path, strerror(errno));
        return NULL;
    }
    FILE *f = fopen(path, "a");
    if (!f)
        gr_diag_set(d, GR_ERR_IO, "cannot append to %s: %s", path, strerror(errno));
    return f;
}

int gr_walls_csv_open(const char *path, long resume_bytes, gr_walls_csv **out, gr_diag *d)
{
    *out = NULL;
    FILE *f = resume_bytes >= 0 ? reopen(path, resume_bytes, d) : fopen(path, "w");
    if (!f)
        return resume_bytes >= 0 ? d->status
                                 : gr_diag_set(d, GR_ERR_IO, "cannot write %s: %s", path,
                                               strerror(errno));
    gr_walls_csv *c = calloc(1, sizeof *c);
    if (!c || !(c->path = strdup(path))) {
        fclose(f);
        free(c);
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
    }
    c->f = f;
    if (resume_bytes < 0) {
        fprintf(f, "# granite wall measurement; sigma_n = sum(f.n)/L, tau = sum(f.t)/L, L = "
                "measure length or h' (height of the highest contact); per unit depth\n");
        fprintf(f, "time_s,stage,wall,contacts,fn_sum_N,ft_sum_N,fx_N,fy_N,torque_Nm,height_m,"
                "sigma_n_N_per_m,tau_N_per_m,escaped\n");
    }
    *out = c;
    return GR_OK;
}

int gr_walls_csv_write(gr_walls_csv *c, const gr_sim *sim, const char *stage, gr_diag *d)
{
    for (int k = 0; k < gr_sim_wall_count(sim); k++) {
        gr_wall_stats s;
        gr_sim_wall_stats(sim, k, &s);
        fprintf(c->f, "%.9g,%s,%s,%d,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%ld\n",
                gr_sim_time(sim), stage, s.name, s.contacts, s.fn, s.ft, s.force[0],
                s.force[1], s.torque, s.height, s.sigma_n, s.tau, s.escaped);
    }
    if (fflush(c->f) || ferror(c->f))
        return gr_diag_set(d, GR_ERR_IO, "cannot write %s: %s", c->path, strerror(errno));
    return GR_OK;
}

long gr_walls_csv_bytes(const gr_walls_csv *c)
{
    long n = c ? ftell(c->f) : 0;
    return n > 0 ? n : 0;
}

void gr_walls_csv_close(gr_walls_csv *c)
{
    if (!c)
        return;
    fclose(c->f);
    free(c->path);
    free(c);
}
