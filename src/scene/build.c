/* Building a run from a scenario: materials, gravity, the contact chain, walls, particles,
 * time step, stages, guards, outputs, the study. Every value is checked here, with its file
 * and line in the message, before the engine takes the assembled parts (engine/sim.h). */
#include "scene/scene.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define WHERE(s) gr_sc_where(sc, (s), where, sizeof where)

/* what the scene reads before the engine exists */
typedef struct scene_parts {
    gr_sim_def def;
    gr_sim_tuning tune;
    double frac;               /* time.fraction of the Rayleigh time */
    bool auto_step;
    double skin;               /* of the largest radius */
    double near;               /* of the skin */
} scene_parts;

static int read_materials(const gr_scenario *sc, gr_sim_def *def, gr_diag *d)
{
    char where[600];
    const config_setting_t *ms = config_lookup(&sc->cfg, "materials");
    int n = ms ? config_setting_length(ms) : 0;
    if (n > GR_MAX_MATERIALS)
        return gr_diag_set(d, GR_ERR_INVALID, "%s: at most %d materials", WHERE(ms),
                           GR_MAX_MATERIALS);
    if (n == 0) {   /* the paper's material */
        def->mats[0] = (gr_material){"default", 2500.0, 1e10, 0.25};
        def->nmats = 1;
        return GR_OK;
    }
    for (int k = 0; k < n; k++) {
        const config_setting_t *m = config_setting_get_elem(ms, (unsigned)k);
        gr_material *mt = &def->mats[k];
        *mt = (gr_material){"default", 2500.0, 1e10, 0.25};
        int rc = gr_sc_keys_of(sc, m, "materials.[]", "material", d);
        if (!rc && !config_setting_lookup_string(m, "name", &mt->name))
            rc = gr_diag_set(d, GR_ERR_INVALID, "%s: material needs a name", WHERE(m));
        if (!rc)
            rc = gr_sc_number(sc, m, "density", &mt->density, d);
        if (!rc)
            rc = gr_sc_number(sc, m, "E", &mt->young, d);
        if (!rc)
            rc = gr_sc_number(sc, m, "nu", &mt->poisson, d);
        if (rc)
            return rc;
    }
    def->nmats = n;
    return GR_OK;
}

static gr_params context(const gr_sim_def *def)
{
    return (gr_params){.dim = def->dim, .materials = def->mats, .n_materials = def->nmats,
                       .normal_exponent = 1.5};
}

static int read_scene(gr_run *run, gr_sim_def *def, gr_diag *d)
{
    char where[600];
    const gr_scenario *sc = run->sc;
    const config_t *cfg = &sc->cfg;
    int rc = gr_sc_keys_of(sc, config_root_setting(cfg), "", "scenario", d);
    if (rc)
        return rc;
    /* required: a 2D scene read as 3D (the old default) runs, wrongly, without a word */
    const config_setting_t *dim = config_lookup(cfg, "dimension");
    if (!dim)
        return gr_diag_set(d, GR_ERR_INVALID, "%s: 'dimension' is missing: give dimension = 2; "
                           "(the plane x-y, y up) or dimension = 3;", sc->path);
    if (config_setting_type(dim) != CONFIG_TYPE_INT ||
        (config_setting_get_int(dim) != 2 && config_setting_get_int(dim) != 3))
        return gr_diag_set(d, GR_ERR_INVALID, "%s: dimension must be 2 or 3", WHERE(dim));
    def->dim = config_setting_get_int(dim);
    const config_setting_t *root = config_root_setting(cfg);
    if ((rc = gr_sc_vector(sc, root, "gravity", def->dim, def->gravity, d)))
        return rc;
    const config_setting_t *ms = config_lookup(cfg, "measure");
    rc = gr_sc_keys_of(sc, ms, "measure", "measure", d);
    if (!rc)
        rc = gr_sc_number(sc, ms, "floor", &def->floor_level, d);
    if (!rc)
        rc = gr_sc_vector(sc, ms, "moment_point", def->dim, def->moment_point, d);
    if (!rc)
        rc = read_materials(sc, def, d);
    if (rc)
        return rc;
    gr_params ctx = context(def);
    const config_setting_t *contact = config_lookup(cfg, "contact");
    if (!contact)
        return gr_diag_set(d, GR_ERR_INVALID, "%s: no contact group (at least contact.normal)",
                           sc->path);
    return gr_chain_build(&def->chain, contact, NULL, sc->path, run->reg, &ctx, sc->path, d);
}

/* two walls of one name could not be told apart in walls.csv or a stage's overrides */
static int wall_name(const gr_scenario *sc, const config_setting_t *g, int k,
                     const gr_sim_def *def, char *name, size_t n, gr_diag *d)
{
    char where[600];
    const char *given = NULL;
    config_setting_lookup_string(g, "name", &given);
    if (given)
        snprintf(name, n, "%s", given);
    else
        snprintf(name, n, "wall%d", k);
    for (int q = 0; q < k; q++)
        if (!strcmp(def->walls[q].name, name))
            return gr_diag_set(d, GR_ERR_INVALID, "%s: two walls are named '%s'", WHERE(g),
                               name);
    return GR_OK;
}

static int read_wall(gr_run *run, gr_sim_def *def, int k, const config_setting_t *g,
                     gr_diag *d)
{
    char where[600], who[300], name[256];
    const gr_scenario *sc = run->sc;
    gr_wall_def *w = &def->walls[k];
    gr_params ctx = context(def);
    int rc = wall_name(sc, g, k, def, name, sizeof name, d);
    if (!rc)
        rc = (w->name = strdup(name)) ? GR_OK : gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
    if (!rc)
        rc = gr_sc_material(sc, g, def->mats, def->nmats, &w->mat, d);
    if (!rc)
        rc = gr_slot_resolve(&w->slot, GR_KIND_BOUNDARY, g, sc->path, run->reg, &ctx, d);
    if (rc)
        return rc;
    const gr_boundary_ops *ops = w->slot.desc->extension(w->slot.self, GR_EXT_BOUNDARY);
    if (!ops || !ops->contacts)
        return gr_diag_set(d, GR_ERR_PLUGIN, "%s: boundary '%s' (%s) gives no contact "
                           "operations", WHERE(g), w->slot.desc->name, w->slot.file);
    const config_setting_t *cc = config_setting_get_member(g, "contact");
    snprintf(who, sizeof who, "%s: wall '%s'", WHERE(g), w->name);
    w->own_chain = cc != NULL;
    return cc ? gr_chain_build(&w->chain, cc, &def->chain, sc->path, run->reg, &ctx, who, d)
              : GR_OK;
}

static int read_walls(gr_run *run, gr_sim_def *def, gr_diag *d)
{
    const config_setting_t *ws = config_lookup(&run->sc->cfg, "walls");
    int n = ws ? config_setting_length(ws) : 0;
    def->walls = gr_xcalloc((size_t)n, sizeof *def->walls);
    run->wall_group = gr_xcalloc((size_t)n, sizeof *run->wall_group);
    if (!def->walls || !run->wall_group)
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
    for (int k = 0; k < n; k++) {
        const config_setting_t *g = config_setting_get_elem(ws, (unsigned)k);
        run->wall_group[k] = g;
        def->nwalls = run->nwalls = k + 1;
        int rc = read_wall(run, def, k, g, d);
        if (rc)
            return rc;
    }
    return GR_OK;
}

/* boundary = { escape = "stop" | "delete"; check_every = 100; }: what a particle found
 * outside a wall does to the run, and how often (in steps; 0 never) that is looked for. A
 * check is one outside() call per particle and wall, so every 100 steps costs nothing. */
static int read_boundary(const gr_scenario *sc, gr_sim_tuning *t, gr_diag *d)
{
    char where[600];
    const config_setting_t *b = config_lookup(&sc->cfg, "boundary");
    double every = 100;
    int rc = gr_sc_keys_of(sc, b, "boundary", "boundary", d);
    if (!rc)
        rc = gr_sc_number(sc, b, "check_every", &every, d);
    if (rc)
        return rc;
    if (every != floor(every))
        return gr_diag_set(d, GR_ERR_INVALID, "%s: 'check_every' must be a whole number of "
                           "steps (got %g)", WHERE(config_setting_get_member(b, "check_every")),
                           every);
    t->check_every = (long)every;
    const config_setting_t *e = b ? config_setting_get_member(b, "escape") : NULL;
    const char *mode = e ? config_setting_get_string(e) : "stop";
    if (mode && !strcmp(mode, "stop"))
        t->escape_delete = false;
    else if (mode && !strcmp(mode, "delete"))
        t->escape_delete = true;
    else
        return gr_diag_set(d, GR_ERR_INVALID, "%s: 'escape' must be \"stop\" or \"delete\"",
                           WHERE(e));
    return GR_OK;
}

static int read_neighbor(const gr_scenario *sc, scene_parts *sp, gr_diag *d)
{
    const config_setting_t *nb = config_lookup(&sc->cfg, "neighbor");
    sp->skin = 0.5;   /* of the largest radius; docs/performance.md has the measurements */
    sp->near = 0.1;   /* of the skin; the same */
    int rc = gr_sc_keys_of(sc, nb, "neighbor", "neighbor", d);
    if (!rc)
        rc = gr_sc_number(sc, nb, "skin", &sp->skin, d);
    return rc ? rc : gr_sc_number(sc, nb, "near", &sp->near, d);
}

static int read_time(gr_run *run, scene_parts *sp, gr_diag *d)
{
    char where[600];
    const gr_scenario *sc = run->sc;
    const config_setting_t *t = config_lookup(&sc->cfg, "time");
    int rc = gr_sc_keys_of(sc, t, "time", "time", d);
    sp->frac = 0.2;
    if (!rc)
        rc = gr_sc_number(sc, t, "fraction", &sp->frac, d);
    if (rc)
        return rc;
    const config_setting_t *st = t ? config_setting_get_member(t, "step") : NULL;
    sp->auto_step = true;
    if (st && config_setting_type(st) != CONFIG_TYPE_STRING) {
        if ((rc = gr_sc_number(sc, t, "step", &sp->tune.dt, d)))
            return rc;
        sp->auto_step = false;
    } else if (st && strcmp(config_setting_get_string(st), "auto") != 0) {
        return gr_diag_set(d, GR_ERR_INVALID, "%s: time step must be a number or \"auto\" "
                           "(got \"%s\")", WHERE(st), config_setting_get_string(st));
    }
    const char *integ = "verlet";
    if (t)
        config_setting_lookup_string(t, "integrator", &integ);
    if (!strcmp(integ, "verlet"))
        sp->tune.integrator = 0;
    else if (!strcmp(integ, "euler"))
        sp->tune.integrator = 1;
    else
        return gr_diag_set(d, GR_ERR_INVALID, "%s: unknown integrator '%s' (known: verlet, "
                           "euler)", WHERE(config_setting_get_member(t, "integrator")), integ);
    bool force = false;
    if ((rc = gr_sc_bool(sc, t, "force", &force, d)))
        return rc;
    run->opt.force |= force;
    return GR_OK;
}

static int read_stage(const gr_scenario *sc, const config_setting_t *g, gr_stage *st,
                      gr_diag *d)
{
    char where[600];
    int rc = gr_sc_keys_of(sc, g, "stages.[]",
                        "stage", d);
    const char *name = "run";
    config_setting_lookup_string(g, "name", &name);
    st->name = strdup(name);
    st->duration = -1;
    if (!rc && !st->name)
        rc = gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
    if (!rc)
        rc = gr_sc_number(sc, g, "duration", &st->duration, d);
    if (!rc)
        rc = gr_sc_number(sc, g, "until_ke", &st->until_ke, d);
    if (!rc)
        rc = gr_sc_number(sc, g, "min_time", &st->min_time, d);
    const config_setting_t *da = config_setting_get_member(g, "delete_above");
    st->has_delete_above = da != NULL;
    if (!rc)
        rc = gr_sc_number(sc, g, "delete_above", &st->delete_above, d);
    long long layers = 0;
    if (!rc)
        rc = gr_sc_count(sc, g, "layers", &layers, d);
    st->layers = (int)layers;
    st->walls = config_setting_get_member(g, "walls");
    if (!rc)
        rc = gr_sc_bool(sc, g, "cache", &st->cache, d);
    if (!rc && st->duration < 0)
        rc = gr_diag_set(d, GR_ERR_INVALID, "%s: stage '%s' needs a duration (s)", WHERE(g),
                         st->name);
    return rc;
}

static int read_stages(gr_run *run, gr_diag *d)
{
    const gr_scenario *sc = run->sc;
    const config_setting_t *ss = config_lookup(&sc->cfg, "stages");
    int n = ss ? config_setting_length(ss) : 0;
    run->stages = calloc((size_t)(n ? n : 1), sizeof *run->stages);
    if (!run->stages)
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
    if (n == 0) {   /* one stage from time.duration, which is then required */
        const config_setting_t *t = config_lookup(&sc->cfg, "time");
        run->nstages = 1;
        run->stages[0].name = strdup("run");
        if (!run->stages[0].name)
            return gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
        /* an embedding program may step the engine itself; gr_run_execute refuses it */
        run->no_plan = !t || !config_setting_get_member(t, "duration");
        return gr_sc_number(sc, t, "duration", &run->stages[0].duration, d);
    }
    for (int k = 0; k < n; k++) {
        run->nstages = k + 1;
        int rc = read_stage(sc, config_setting_get_elem(ss, (unsigned)k), &run->stages[k], d);
        if (rc)
            return rc;
        run->any_stage_walls |= run->stages[k].walls != NULL;
    }
    return GR_OK;
}

static int read_guards(const gr_scenario *sc, gr_sim_tuning *t, gr_diag *d)
{
    const config_setting_t *g = config_lookup(&sc->cfg, "guards");
    double every = 100;
    t->max_overlap = 0.5;
    t->max_travel = 0.5;
    t->max_ke_jump = 0;
    t->ke_floor = -1;
    int rc = gr_sc_keys_of(sc, g, "guards",
                        "guards", d);
    if (!rc)
        rc = gr_sc_number(sc, g, "check_every", &every, d);
    if (!rc)
        rc = gr_sc_number(sc, g, "max_overlap", &t->max_overlap, d);
    if (!rc)
        rc = gr_sc_number(sc, g, "max_travel", &t->max_travel, d);
    if (!rc)
        rc = gr_sc_number(sc, g, "max_ke_jump", &t->max_ke_jump, d);
    if (!rc)
        rc = gr_sc_number(sc, g, "ke_floor", &t->ke_floor, d);
    if (rc)
        return rc;
    if (every != floor(every))
        return gr_diag_set(d, GR_ERR_INVALID, "%s: guards: 'check_every' must be a whole "
                           "number of steps (got %g)", sc->path, every);
    t->guard_every = (long)every;
    return GR_OK;
}

/* output.vtk_format = "binary" (appended, zlib-compressed: the default) | "ascii" */
static int read_vtk_format(const gr_scenario *sc, const config_setting_t *o, int *format,
                           gr_diag *d)
{
    char where[600];
    const config_setting_t *f = o ? config_setting_get_member(o, "vtk_format") : NULL;
    const char *v = f ? config_setting_get_string(f) : "binary";
    *format = GR_VTK_BINARY;
    if (v && !strcmp(v, "ascii"))
        *format = GR_VTK_ASCII;
    else if (!v || strcmp(v, "binary"))
        return gr_diag_set(d, GR_ERR_INVALID, "%s: output: 'vtk_format' must be \"binary\" or "
                           "\"ascii\" (got %s%s%s)", WHERE(f), v ? "\"" : "", v ? v : "a non-string",
                           v ? "\"" : "");
    return GR_OK;
}

/* output = { every; vtk; vtk_format; contacts; walls; figures; checkpoint_every; } */
static int read_output(gr_run *run, gr_diag *d)
{
    char where[600];
    const gr_scenario *sc = run->sc;
    const config_setting_t *o = config_lookup(&sc->cfg, "output");
    double every = 0;
    run->ckpt_every = -1;
    run->vtk = run->walls_csv = run->figures = true;
    static const char *moved[] = {"snapshots", "picture_size", "record"};
    for (int k = 0; o && k < 3; k++) {
        const config_setting_t *c = config_setting_get_member(o, moved[k]);
        if (c)
            return gr_diag_set(d, GR_ERR_INVALID, "%s: output: '%s' belongs to the study "
                               "group now (study = { name = \"belt_vortex\"; %s = ...; })",
                               WHERE(c), moved[k], moved[k]);
    }
    int rc = gr_sc_keys_of(sc, o, "output",
                        "output", d);
    if (!rc)
        rc = gr_sc_number(sc, o, "every", &every, d);
    if (!rc)
        rc = gr_sc_number(sc, o, "checkpoint_every", &run->ckpt_every, d);
    if (!rc)
        rc = gr_sc_bool(sc, o, "vtk", &run->vtk, d);
    if (!rc)
        rc = gr_sc_bool(sc, o, "walls", &run->walls_csv, d);
    if (!rc)
        rc = gr_sc_bool(sc, o, "figures", &run->figures, d);
    run->frames.contacts = run->vtk;
    if (!rc)
        rc = gr_sc_bool(sc, o, "contacts", &run->frames.contacts, d);
    run->frames.contacts &= run->vtk;
    if (!rc)
        rc = read_vtk_format(sc, o, &run->frames.format, d);
    run->out_every = every > 0 ? every : INFINITY;
    return rc;
}

/* The explicit step against the Rayleigh estimate: warn above half of it, refuse above
 * GR_DT_REFUSE of it unless forced (the run would blow up or tunnel). */
#define GR_DT_WARN 0.5
#define GR_DT_REFUSE 2.0
static int check_step(gr_run *run, gr_diag *d)
{
    double ratio = run->dt / run->rayleigh;
    if (ratio > GR_DT_REFUSE && !run->opt.force)
        return gr_diag_set(d, GR_ERR_NUMERIC, "%s: time step %g s is %.1f times the Rayleigh "
                           "time %g s of the smallest particle (limit %.1f); refusing to run "
                           "(set time.force = true or pass --force to run anyway)",
                           run->sc->path, run->dt, ratio, run->rayleigh, GR_DT_REFUSE);
    if (ratio > GR_DT_WARN)
        fprintf(run->log, "granite: warning: time step %g s is %.2f times the Rayleigh time "
                "%g s (critical estimate %g s)\n", run->dt, ratio, run->rayleigh,
                GR_DT_WARN * run->rayleigh);
    return GR_OK;
}

/* study = { name = "NAME"; ...its parameters... }: one of the studies the caller offers */
static int read_study(gr_run *run, gr_diag *d)
{
    char where[600], who[200];
    const gr_scenario *sc = run->sc;
    const config_setting_t *g = config_lookup(&sc->cfg, "study");
    if (!g)
        return GR_OK;
    const char *name = NULL;
    if (!config_setting_is_group(g) || !config_setting_lookup_string(g, "name", &name))
        return gr_diag_set(d, GR_ERR_INVALID, "%s: study: expected a group with name = \"NAME\"",
                           WHERE(g));
    const gr_study *st = NULL;
    char known[300] = "";
    for (int k = 0; k < run->opt.nstudies; k++) {
        if (!strcmp(run->opt.studies[k]->name, name))
            st = run->opt.studies[k];
        snprintf(known + strlen(known), sizeof known - strlen(known), "%s%s", k ? ", " : "",
                 run->opt.studies[k]->name);
    }
    if (!st)
        return gr_diag_set(d, GR_ERR_INVALID, "%s: unknown study '%s' (known: %s)", WHERE(g),
                           name, known[0] ? known : "none");
    snprintf(who, sizeof who, "study '%s'", name);
    gr_value *v = NULL;
    int nv = 0;
    int rc = gr_params_parse(NULL, st->params, g, "name", sc->path, who, 0, &v, &nv, d);
    if (rc)
        return rc;
    gr_params p = {.spec = st->params, .v = v, .n = nv, .dim = run->dim,
                   .where = WHERE(g)};
    void *self = NULL;
    rc = st->create(&p, run, &self, d);
    gr_values_free(v, nv);
    if (rc)
        return rc;
    /* made (and so checked) always; followed only where it may write its files */
    if (run->figures && run->opt.out_dir)
        return gr_run_observe(run, st->observer, self, d);
    if (st->observer->destroy)
        st->observer->destroy(self);
    return GR_OK;
}

/* checks = { initial = true; max_overlap = 0.1; }: the state before the first step is
 * checked (src/engine/initial.c); initial = false is the opt-out for a scene meant so */
static int read_checks(const gr_scenario *sc, bool *on, gr_initial_limits *lim, gr_diag *d)
{
    const config_setting_t *c = config_lookup(&sc->cfg, "checks");
    *on = true;
    lim->max_overlap = 0.1;
    int rc = gr_sc_keys(sc, c, "initial,max_overlap", "checks", d);
    if (!rc)
        rc = gr_sc_bool(sc, c, "initial", on, d);
    return rc ? rc : gr_sc_number(sc, c, "max_overlap", &lim->max_overlap, d);
}

/* the initial state's verdict, with where each particle named came from */
static int check_initial(gr_run *run, gr_diag *d)
{
    bool on;
    gr_initial_limits lim;
    gr_initial_fault f;
    int rc = read_checks(run->sc, &on, &lim, d);
    if (rc || !on || !(rc = gr_sim_check_initial(run->sim, &lim, &f, d)))
        return rc;
    gr_diag_prefix(d, "%s: initial state", run->sc->path);
    for (int k = 0; k < 2 && f.id[k] >= 0; k++) {
        char where[4200];
        size_t n = strlen(d->msg);
        gr_sources_where(&run->src, f.id[k], where, sizeof where);
        snprintf(d->msg + n, sizeof d->msg - n, "%s particle %d from %s", k ? "," : ";",
                 f.id[k], where);
    }
    size_t n = strlen(d->msg);
    snprintf(d->msg + n, sizeof d->msg - n, " (checks = { initial = false; } runs it anyway)");
    return rc;
}

static void release_parts(scene_parts *sp)
{
    gr_sim_def *def = &sp->def;
    for (int k = 0; k < def->nwalls; k++) {
        gr_wall_def *w = &def->walls[k];
        if (w->own_chain)
            gr_chain_release(&w->chain, &def->chain);
        gr_slot_release(&w->slot);
        free((char *)w->name);
    }
    free(def->walls);
    gr_chain_release(&def->chain, NULL);
}

/* the engine from the parts; afterwards def owns nothing but the walls' names */
static int make_engine(gr_run *run, scene_parts *sp, gr_diag *d)
{
    sp->def.log = run->log;
    int rc = gr_sim_new(&sp->def, &run->sim, d);
    for (int k = 0; k < sp->def.nwalls; k++)
        free((char *)sp->def.walls[k].name);
    free(sp->def.walls);
    memset(&sp->def, 0, sizeof sp->def);
    return rc;
}

int gr_run_build(gr_run *run, gr_diag *d)
{
    scene_parts sp = {0};
    int rc = read_scene(run, &sp.def, d);
    if (!rc)
        rc = read_walls(run, &sp.def, d);
    if (!rc)
        rc = read_boundary(run->sc, &sp.tune, d);
    run->dim = sp.def.dim;
    run->nmats = sp.def.nmats;
    memcpy(run->mats, sp.def.mats, sizeof run->mats);
    gr_material mats[GR_MAX_MATERIALS];
    memcpy(mats, sp.def.mats, sizeof mats);
    if (rc) {
        release_parts(&sp);
        return rc;
    }
    if ((rc = make_engine(run, &sp, d)))
        return rc;
    rc = gr_generate_particles(run->sc, run->sim, mats, run->nmats, run->dim,
                               run->opt.progress ? run->log : NULL, &run->src, d);
    if (!rc)
        rc = read_neighbor(run->sc, &sp, d);
    if (!rc)
        rc = read_time(run, &sp, d);
    run->rayleigh = gr_sim_rayleigh_time(run->sim);
    if (!rc && sp.auto_step)
        sp.tune.dt = sp.frac * run->rayleigh;
    if (!rc && !isfinite(sp.tune.dt))
        rc = gr_diag_set(d, GR_ERR_INVALID, "%s: no particles to derive an automatic time "
                         "step from; give time.step", run->sc->path);
    run->dt = sp.tune.dt;
    run->integrator = sp.tune.integrator;
    if (!rc)
        rc = read_stages(run, d);
    if (!rc)
        rc = gr_run_check_stage_walls(run, d);
    if (!rc)
        rc = read_guards(run->sc, &sp.tune, d);
    if (!rc)
        rc = read_output(run, d);
    if (!rc)
        rc = check_step(run, d);
    if (!rc)   /* what the readers above let pass: every value's type and range */
        rc = gr_sc_check_types(run->sc, d);
    if (rc)
        return rc;
    sp.tune.skin = sp.skin * gr_sim_max_radius(run->sim);
    sp.tune.near_margin = sp.near * sp.tune.skin;
    sp.tune.threads = run->opt.threads;
    sp.tune.wall_full_scan = run->opt.wall_full_scan != 0;
    rc = gr_sim_start(run->sim, &sp.tune, d);
    if (!rc)
        rc = check_initial(run, d);
    return rc ? rc : read_study(run, d);
}
