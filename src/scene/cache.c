/* The settled-packing cache: a stage marked `cache = true` saves the state at its end as a
 * checkpoint named by a hash of everything that stage depends on (the scene, the contact
 * laws, the particles, the time step and every stage up to it, after --set overrides; not
 * the outputs, title or study). A later run with the same hash starts from the saved state
 * and skips those stages. The folder is the run's option (the CLI takes it from
 * GRANITE_CACHE_DIR); without one there is no cache; with cache_refresh (GRANITE_NO_CACHE)
 * the stages run and save again. */
#include "scene/scene.h"

#include <string.h>
#include <unistd.h>

static void mix(uint64_t *h, const void *p, size_t n)
{
    const unsigned char *c = p;
    for (size_t k = 0; k < n; k++)
        *h = (*h ^ c[k]) * 1099511628211ull;
}

/* a canonical walk: names, types and values, independent of formatting and comments */
void gr_sc_hash_setting(uint64_t *h, const config_setting_t *s)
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
            gr_sc_hash_setting(h, config_setting_get_elem(s, (unsigned)k));
    }
}

static uint64_t packing_hash(const gr_run *run, int last_stage)
{
    uint64_t h = 1469598103934665603ull;
    mix(&h, GRANITE_VERSION, sizeof GRANITE_VERSION);
    const gr_chain *chain = gr_sim_chain(run->sim);
    for (int k = 0; k < GR_SLOTS; k++) {   /* the laws' own versions and state layouts */
        const gr_plugin *pl = chain->slot[k].desc;
        if (pl) {
            mix(&h, pl->version, strlen(pl->version) + 1);
            mix(&h, &pl->state_size, sizeof pl->state_size);
        }
    }
    const config_setting_t *root = config_root_setting(&run->sc->cfg);
    for (int k = 0; k < config_setting_length(root); k++) {
        const config_setting_t *s = config_setting_get_elem(root, (unsigned)k);
        const char *name = config_setting_name(s);
        if (!strcmp(name, "output") || !strcmp(name, "title") || !strcmp(name, "stages") ||
            !strcmp(name, "study"))
            continue;
        gr_sc_hash_setting(&h, s);
    }
    const config_setting_t *st = config_lookup(&run->sc->cfg, "stages");
    for (int k = 0; st && k <= last_stage; k++)
        gr_sc_hash_setting(&h, config_setting_get_elem(st, (unsigned)k));
    return h;
}

static void cache_file(const gr_run *run, int stage, char *buf, size_t n)
{
    gr_cache_path(run->opt.cache_dir, packing_hash(run, stage), buf, n);
}

/* the last stage marked cache = true whose saved state exists; loads it */
int gr_run_cache_load(gr_run *run, gr_diag *d)
{
    if (!run->opt.cache_dir || run->opt.cache_refresh)
        return GR_OK;
    for (int k = run->nstages - 1; k >= 0; k--) {
        if (!run->stages[k].cache)
            continue;
        char path[4096];
        cache_file(run, k, path, sizeof path);
        if (access(path, R_OK) != 0)
            continue;
        gr_diag dd = {0};
        gr_ckpt_run c;
        int touched = 0;
        if (gr_checkpoint_read(run->sim, path, run->nstages, NULL, NULL, &c, &touched, &dd)) {
            if (!touched) {   /* refused before anything changed: just pack again */
                fprintf(run->log, "granite: ignoring packing cache: %s\n", dd.msg);
                return GR_OK;
            }
            return gr_diag_set(d, GR_ERR_IO, "packing cache %s failed half-way; delete it "
                               "and run again (%s)", path, dd.msg);
        }
        run->stage = c.stage;
        run->stage_t0 = c.stage_t0;
        run->next_out = gr_sim_time(run->sim);   /* a new run: its own output numbering */
        gr_ckpt_run_free(&c);
        fprintf(run->log, "granite: reusing the settled packing of stage '%s' from %s "
                "(%zu particles; set GRANITE_NO_CACHE=1 to recompute)\n",
                run->stages[k].name, path, gr_sim_count(run->sim));
        return GR_OK;
    }
    return GR_OK;
}

int gr_run_cache_save(gr_run *run, int stage, gr_diag *d)
{
    if (!run->opt.cache_dir)
        return GR_OK;
    int rc = gr_cache_prepare_dir(run->opt.cache_dir, d);
    /* the saved state carries its forces, so a run that loads it and this run both start
     * the next stage from the same evaluation */
    if (!rc)
        rc = gr_sim_ensure_forces(run->sim, d);
    if (rc)
        return rc;
    char path[4096];
    cache_file(run, stage, path, sizeof path);
    gr_ckpt_run c;
    gr_run_clocks(run, stage + 1, &c);   /* the saved state resumes with the next stage */
    rc = gr_checkpoint_write(run->sim, &c, path, d);
    if (!rc)
        fprintf(run->log, "granite: saved the settled packing of stage '%s' to %s\n",
                run->stages[stage].name, path);
    return rc;
}
