/* The settled-packing cache: a stage marked `cache = true` saves the state at its end as a
 * checkpoint named by a hash of everything that stage depends on (the scene, the contact
 * laws, the particles, the time step and every stage up to it, after --set overrides).
 * A later run with the same hash starts from the saved state and skips those stages. */
#include "internal.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static void mix(uint64_t *h, const void *p, size_t n)
{
    const unsigned char *c = p;
    for (size_t k = 0; k < n; k++)
        *h = (*h ^ c[k]) * 1099511628211ull;
}

/* a canonical walk: names, types and values, independent of formatting and comments */
static void hash_setting(uint64_t *h, const config_setting_t *s)
{
    const char *name = config_setting_name(s);
    int t = config_setting_type(s);
    if (name)
        mix(h, name, strlen(name) + 1);
    mix(h, &t, sizeof t);
    switch (t) {
    case CONFIG_TYPE_INT: {
        double v = config_setting_get_int(s);   /* 1 and 1.0 hash alike */
        mix(h, &v, sizeof v);
        break;
    }
    case CONFIG_TYPE_INT64: {
        double v = (double)config_setting_get_int64(s);
        mix(h, &v, sizeof v);
        break;
    }
    case CONFIG_TYPE_FLOAT: {
        double v = config_setting_get_float(s);
        mix(h, &v, sizeof v);
        break;
    }
    case CONFIG_TYPE_BOOL: {
        int v = config_setting_get_bool(s);
        mix(h, &v, sizeof v);
        break;
    }
    case CONFIG_TYPE_STRING: {
        const char *v = config_setting_get_string(s);
        mix(h, v, strlen(v) + 1);
        break;
    }
    default:
        for (int k = 0; k < config_setting_length(s); k++)
            hash_setting(h, config_setting_get_elem(s, (unsigned)k));
    }
}

static uint64_t packing_hash(const gr_sim *sim, int last_stage)
{
    uint64_t h = 1469598103934665603ull;
    mix(&h, GRANITE_VERSION, sizeof GRANITE_VERSION);
    for (int k = 0; k < GR_SLOTS; k++) {   /* the laws' own versions and state layouts */
        const gr_plugin *pl = sim->chain.slot[k].desc;
        if (pl) {
            mix(&h, pl->version, strlen(pl->version) + 1);
            mix(&h, &pl->state_size, sizeof pl->state_size);
        }
    }
    const config_setting_t *root = config_root_setting(&sim->sc->cfg);
    for (int k = 0; k < config_setting_length(root); k++) {
        const config_setting_t *s = config_setting_get_elem(root, (unsigned)k);
        const char *name = config_setting_name(s);
        if (!strcmp(name, "output") || !strcmp(name, "title") || !strcmp(name, "stages"))
            continue;
        hash_setting(&h, s);
    }
    const config_setting_t *st = config_lookup(&sim->sc->cfg, "stages");
    for (int k = 0; st && k <= last_stage; k++)
        hash_setting(&h, config_setting_get_elem(st, (unsigned)k));
    return h;
}

static void cache_dir(char *buf, size_t n)
{
    const char *env = getenv("GRANITE_CACHE_DIR");
    const char *home = getenv("HOME");
    if (env && *env)
        snprintf(buf, n, "%s", env);
    else
        snprintf(buf, n, "%s/.cache/granite", home && *home ? home : "/tmp");
}

void gr_cache_path(const gr_sim *sim, int stage, char *buf, size_t n)
{
    char dir[3000];
    cache_dir(dir, sizeof dir);
    snprintf(buf, n, "%s/packing-%016llx.ckpt", dir,
             (unsigned long long)packing_hash(sim, stage));
}

/* the last stage marked cache = true whose saved state exists; loads it */
int gr_cache_try_load(gr_sim *sim, gr_diag *d)
{
    if (getenv("GRANITE_NO_CACHE"))
        return GR_OK;
    for (int k = sim->nstages - 1; k >= 0; k--) {
        if (!sim->stages[k].cache)
            continue;
        char path[4096];
        gr_cache_path(sim, k, path, sizeof path);
        if (access(path, R_OK) != 0)
            continue;
        gr_diag dd = {0};
        int touched = 0;
        if (gr_checkpoint_read(sim, path, &touched, &dd)) {
            if (!touched) {   /* refused before anything changed: just pack again */
                fprintf(sim->log, "granite: ignoring packing cache: %s\n", dd.msg);
                return GR_OK;
            }
            return gr_diag_set(d, GR_ERR_IO, "packing cache %s failed half-way; delete it "
                               "and run again (%s)", path, dd.msg);
        }
        sim->frame = 0;              /* a new run: its own output numbering */
        sim->next_out = sim->time;
        sim->forces_valid = true;    /* forces were saved with the state */
        fprintf(sim->log, "granite: reusing the settled packing of stage '%s' from %s "
                "(%zu particles; set GRANITE_NO_CACHE=1 to recompute)\n",
                sim->stages[k].name, path, sim->p.n);
        return GR_OK;
    }
    return GR_OK;
}

int gr_cache_save(gr_sim *sim, int stage, gr_diag *d)
{
    char dir[3000], path[4096];
    cache_dir(dir, sizeof dir);
    char tmp[3000];
    snprintf(tmp, sizeof tmp, "%s", dir);
    for (char *p = tmp + 1; *p; p++)
        if (*p == '/') {
            *p = 0;
            mkdir(tmp, 0777);
            *p = '/';
        }
    if (mkdir(dir, 0777) && errno != EEXIST)
        return gr_diag_set(d, GR_ERR_IO, "cannot create cache folder %s: %s", dir,
                           strerror(errno));
    gr_cache_path(sim, stage, path, sizeof path);
    /* the saved state carries its forces, so a run that loads it and this run both start
     * the next stage from the same evaluation */
    if (!sim->forces_valid) {
        int rc = gr_sim_compute_forces(sim, d);
        if (rc)
            return rc;
    }
    int saved = sim->stage;
    sim->stage = stage + 1;   /* the saved state resumes with the next stage */
    int rc = gr_checkpoint_write(sim, path, d);
    sim->stage = saved;
    if (!rc)
        fprintf(sim->log, "granite: saved the settled packing of stage '%s' to %s\n",
                sim->stages[stage].name, path);
    return rc;
}
