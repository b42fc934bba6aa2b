/* Building a simulation from a scenario: materials, gravity, the contact chain, walls,
 * time step, stages. Every value is checked here, with its file and line in the message. */
#include "internal.h"

#include <gsl/gsl_errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define WHERE(s) gr_scenario_where(sim->sc, (s), where, sizeof where)

/* refuse keys a group does not know, listing those it does */
int gr_check_keys(const gr_sim *sim, const config_setting_t *g, const char *known,
                  const char *who, gr_diag *d)
{
    char where[600];
    int n = g ? config_setting_length(g) : 0;
    for (int k = 0; k < n; k++) {
        const config_setting_t *c = config_setting_get_elem(g, (unsigned)k);
        const char *name = config_setting_name(c);
        if (!name)
            continue;
        size_t len = strlen(name);
        int ok = 0;
        for (const char *p = known; *p && !ok;) {
            const char *e = strchr(p, ',');
            size_t l = e ? (size_t)(e - p) : strlen(p);
            ok = l == len && !strncmp(p, name, len);
            p = e ? e + 1 : p + l;
        }
        if (!ok) {
            char list[512];
            snprintf(list, sizeof list, "%s", known);
            for (char *q = list; *q; q++)
                if (*q == ',')
                    *q = ' ';
            return gr_diag_set(d, GR_ERR_INVALID, "%s: %s: unknown key '%s' (known: %s)",
                               WHERE(c), who, name, list);
        }
    }
    return GR_OK;
}

/* a number in group g under key; *out unchanged when absent */
int gr_get_number(const gr_sim *sim, const config_setting_t *g, const char *key, double lo,
                  double hi, double *out, gr_diag *d)
{
    char where[600];
    const config_setting_t *c = g ? config_setting_get_member(g, key) : NULL;
    if (!c)
        return GR_OK;
    double x;
    if (!gr_scenario_number(c, &x) || !isfinite(x))
        return gr_diag_set(d, GR_ERR_INVALID, "%s: '%s' must be a number", WHERE(c), key);
    if (x < lo || x > hi)
        return gr_diag_set(d, GR_ERR_INVALID, "%s: '%s' must be in [%g, %g] (got %g)",
                           WHERE(c), key, lo, hi, x);
    *out = x;
    return GR_OK;
}

/* a vector of exactly n numbers */
int gr_get_vector(const gr_sim *sim, const config_setting_t *g, const char *key, int n,
                  double *out, gr_diag *d)
{
    char where[600];
    const config_setting_t *c = g ? config_setting_get_member(g, key) : NULL;
    if (!c)
        return GR_OK;
    if (!config_setting_is_aggregate(c) || config_setting_length(c) != n)
        return gr_diag_set(d, GR_ERR_INVALID, "%s: '%s' must be a list of %d numbers",
                           WHERE(c), key, n);
    for (int k = 0; k < n; k++)
        if (!gr_scenario_number(config_setting_get_elem(c, (unsigned)k), &out[k]))
            return gr_diag_set(d, GR_ERR_INVALID, "%s: '%s' element %d is not a number",
                               WHERE(c), key, k);
    return GR_OK;
}

int gr_material_index(const gr_sim *sim, const config_setting_t *g, int *out, gr_diag *d)
{
    char where[600];
    const config_setting_t *c = g ? config_setting_get_member(g, "material") : NULL;
    *out = 0;
    if (!c)
        return GR_OK;
    const char *name = config_setting_get_string(c);
    for (int k = 0; name && k < sim->nmats; k++)
        if (!strcmp(sim->mats[k].name, name)) {
            *out = k;
            return GR_OK;
        }
    char list[512] = "";
    for (int k = 0; k < sim->nmats; k++)
        snprintf(list + strlen(list), sizeof list - strlen(list), "%s%s", k ? ", " : "",
                 sim->mats[k].name);
    return gr_diag_set(d, GR_ERR_INVALID, "%s: unknown material '%s' (defined: %s)", WHERE(c),
                       name ? name : "(not a string)", list);
}

static int read_materials(gr_sim *sim, gr_diag *d)
{
    char where[600];
    const config_setting_t *ms = config_lookup(&sim->sc->cfg, "materials");
    int n = ms ? config_setting_length(ms) : 0;
    if (n > GR_MAX_MATERIALS)
        return gr_diag_set(d, GR_ERR_INVALID, "%s: at most %d materials", WHERE(ms),
                           GR_MAX_MATERIALS);
    if (n == 0) {   /* the paper's material */
        sim->mats[0] = (gr_material){"default", 2500.0, 1e10, 0.25};
        sim->nmats = 1;
        return GR_OK;
    }
    for (int k = 0; k < n; k++) {
        const config_setting_t *m = config_setting_get_elem(ms, (unsigned)k);
        gr_material *mt = &sim->mats[k];
        *mt = (gr_material){"default", 2500.0, 1e10, 0.25};
        int rc = gr_check_keys(sim, m, "name,density,E,nu", "material", d);
        if (!rc && !config_setting_lookup_string(m, "name", &mt->name))
            rc = gr_diag_set(d, GR_ERR_INVALID, "%s: material needs a name", WHERE(m));
        if (!rc)
            rc = gr_get_number(sim, m, "density", 1e-300, 1e300, &mt->density, d);
        if (!rc)
            rc = gr_get_number(sim, m, "E", 1e-300, 1e300, &mt->young, d);
        if (!rc)
            rc = gr_get_number(sim, m, "nu", -1.0, 0.5, &mt->poisson, d);
        if (rc)
            return rc;
    }
    sim->nmats = n;
    return GR_OK;
}

static gr_params context(const gr_sim *sim)
{
    return (gr_params){.dim = sim->dim, .materials = sim->mats, .n_materials = sim->nmats,
                       .normal_exponent = 1.5};
}

static int read_walls(gr_sim *sim, gr_diag *d)
{
    char where[600];
    const config_setting_t *ws = config_lookup(&sim->sc->cfg, "walls");
    int n = ws ? config_setting_length(ws) : 0;
    sim->walls = gr_xcalloc((size_t)n, sizeof *sim->walls);
    gr_params ctx = context(sim);
    for (int k = 0; k < n; k++) {
        const config_setting_t *g = config_setting_get_elem(ws, (unsigned)k);
        gr_wall *w = &sim->walls[k];
        const char *name = NULL;
        char def[32];
        snprintf(def, sizeof def, "wall%d", k);
        config_setting_lookup_string(g, "name", &name);
        w->name = strdup(name ? name : def);
        w->group = g;
        w->stats.name = w->name;
        sim->nwalls = k + 1;
        int rc = gr_material_index(sim, g, &w->mat, d);
        if (!rc)
            rc = gr_slot_resolve(&w->slot, GR_KIND_BOUNDARY, g, sim->sc, sim->reg, &ctx, d);
        if (rc)
            return rc;
        w->ops = w->slot.desc->extension(w->slot.self, GR_EXT_BOUNDARY);
        if (!w->ops || !w->ops->contacts)
            return gr_diag_set(d, GR_ERR_PLUGIN, "%s: boundary '%s' (%s) gives no contact "
                               "operations", WHERE(g), w->slot.desc->name, w->slot.file);
        const config_setting_t *cc = config_setting_get_member(g, "contact");
        char who[300];
        snprintf(who, sizeof who, "%s: wall '%s'", WHERE(g), w->name);
        w->own_chain = cc != NULL;
        /* for tests and diagnosis: ask fixed boundaries about every particle every step */
        w->full_scan = getenv("GRANITE_WALL_FULL_SCAN") != NULL;
        rc = cc ? gr_chain_build(&w->chain, cc, &sim->chain, sim->sc, sim->reg, &ctx, who, d)
                : GR_OK;
        if (!cc)
            w->chain = sim->chain;
        if (rc)
            return rc;
        w->floor_level = sim->floor_level;
    }
    return GR_OK;
}

/* Rayleigh time of the smallest particle, from its material. */
static double rayleigh_time(const gr_sim *sim)
{
    double t = INFINITY;
    for (size_t i = 0; i < sim->p.n; i++) {
        const gr_material *m = &sim->mats[sim->p.mat[i]];
        double G = m->young / (2 * (1 + m->poisson));
        double tr = M_PI * sim->p.r[i] * sqrt(m->density / G) / (0.1631 * m->poisson + 0.8766);
        t = fmin(t, tr);
    }
    return t;
}

static int read_time(gr_sim *sim, gr_diag *d)
{
    char where[600];
    const config_setting_t *t = config_lookup(&sim->sc->cfg, "time");
    int rc = gr_check_keys(sim, t, "step,fraction,integrator,duration,force", "time", d);
    double frac = 0.2;
    if (!rc)
        rc = gr_get_number(sim, t, "fraction", 1e-6, 10.0, &frac, d);
    if (rc)
        return rc;
    sim->rayleigh = rayleigh_time(sim);
    const config_setting_t *st = t ? config_setting_get_member(t, "step") : NULL;
    sim->dt = frac * sim->rayleigh;
    if (st && config_setting_type(st) != CONFIG_TYPE_STRING) {
        if ((rc = gr_get_number(sim, t, "step", 1e-300, 1e300, &sim->dt, d)))
            return rc;
    } else if (st && strcmp(config_setting_get_string(st), "auto") != 0) {
        return gr_diag_set(d, GR_ERR_INVALID, "%s: time step must be a number or \"auto\" "
                           "(got \"%s\")", WHERE(st), config_setting_get_string(st));
    }
    if (!isfinite(sim->dt))
        return gr_diag_set(d, GR_ERR_INVALID, "%s: no particles to derive an automatic time "
                           "step from; give time.step", sim->sc->path);
    const char *integ = "verlet";
    if (t)
        config_setting_lookup_string(t, "integrator", &integ);
    if (!strcmp(integ, "verlet"))
        sim->integrator = 0;
    else if (!strcmp(integ, "euler"))
        sim->integrator = 1;
    else
        return gr_diag_set(d, GR_ERR_INVALID, "%s: unknown integrator '%s' (known: verlet, "
                           "euler)", WHERE(config_setting_get_member(t, "integrator")), integ);
    int force = 0;
    if (t)
        config_setting_lookup_bool(t, "force", &force);
    sim->opt.force |= force;
    return GR_OK;
}

/* The explicit step against the Rayleigh estimate: warn above half of it, refuse above
 * GR_DT_REFUSE of it unless forced (the run would blow up or tunnel). */
#define GR_DT_WARN 0.5
#define GR_DT_REFUSE 2.0
static int check_step(gr_sim *sim, gr_diag *d)
{
    double ratio = sim->dt / sim->rayleigh;
    if (ratio > GR_DT_REFUSE && !sim->opt.force)
        return gr_diag_set(d, GR_ERR_NUMERIC, "%s: time step %g s is %.1f times the Rayleigh "
                           "time %g s of the smallest particle (limit %.1f); refusing to run "
                           "(set time.force = true or pass --force to run anyway)",
                           sim->sc->path, sim->dt, ratio, sim->rayleigh, GR_DT_REFUSE);
    if (ratio > GR_DT_WARN)
        fprintf(sim->log, "granite: warning: time step %g s is %.2f times the Rayleigh time "
                "%g s (critical estimate %g s)\n", sim->dt, ratio, sim->rayleigh,
                GR_DT_WARN * sim->rayleigh);
    return GR_OK;
}

static int read_stage(gr_sim *sim, const config_setting_t *g, gr_stage *st, gr_diag *d)
{
    char where[600];
    int rc = gr_check_keys(sim, g, "name,duration,until_ke,min_time,delete_above,layers,walls,cache",
                           "stage", d);
    const char *name = "run";
    config_setting_lookup_string(g, "name", &name);
    st->name = strdup(name);
    st->duration = -1;
    if (!rc)
        rc = gr_get_number(sim, g, "duration", 0, 1e300, &st->duration, d);
    if (!rc)
        rc = gr_get_number(sim, g, "until_ke", 0, 1e300, &st->until_ke, d);
    if (!rc)
        rc = gr_get_number(sim, g, "min_time", 0, 1e300, &st->min_time, d);
    const config_setting_t *da = config_setting_get_member(g, "delete_above");
    st->has_delete_above = da != NULL;
    if (!rc)
        rc = gr_get_number(sim, g, "delete_above", -1e300, 1e300, &st->delete_above, d);
    double layers = 0;
    if (!rc)
        rc = gr_get_number(sim, g, "layers", 0, 1000, &layers, d);
    st->layers = (int)layers;
    st->walls = config_setting_get_member(g, "walls");
    config_setting_lookup_bool(g, "cache", &st->cache);
    if (!rc && st->duration < 0)
        rc = gr_diag_set(d, GR_ERR_INVALID, "%s: stage '%s' needs a duration (s)", WHERE(g),
                         st->name);
    return rc;
}

static int read_stages(gr_sim *sim, gr_diag *d)
{
    const config_setting_t *ss = config_lookup(&sim->sc->cfg, "stages");
    int n = ss ? config_setting_length(ss) : 0;
    if (n == 0) {   /* one stage from time.duration */
        sim->stages = calloc(1, sizeof *sim->stages);
        sim->nstages = 1;
        sim->stages[0].name = strdup("run");
        sim->stages[0].duration = 0;
        return gr_get_number(sim, config_lookup(&sim->sc->cfg, "time"), "duration", 0, 1e300,
                             &sim->stages[0].duration, d);
    }
    sim->stages = calloc((size_t)n, sizeof *sim->stages);
    sim->nstages = n;
    for (int k = 0; k < n; k++) {
        int rc = read_stage(sim, config_setting_get_elem(ss, (unsigned)k), &sim->stages[k], d);
        if (rc)
            return rc;
        sim->any_stage_walls |= sim->stages[k].walls != NULL;
    }
    return GR_OK;
}

static int read_scene(gr_sim *sim, gr_diag *d)
{
    char where[600];
    config_t *cfg = &sim->sc->cfg;
    int rc = gr_check_keys(sim, config_root_setting(cfg),
                           "dimension,gravity,materials,contact,walls,particles,time,neighbor,"
                           "measure,output,stages,title,boundary,guards", "scenario", d);
    if (rc)
        return rc;
    const config_setting_t *dim = config_lookup(cfg, "dimension");
    sim->dim = 3;
    if (dim && (config_setting_type(dim) != CONFIG_TYPE_INT ||
                (config_setting_get_int(dim) != 2 && config_setting_get_int(dim) != 3)))
        return gr_diag_set(d, GR_ERR_INVALID, "%s: dimension must be 2 or 3", WHERE(dim));
    if (dim)
        sim->dim = config_setting_get_int(dim);
    const config_setting_t *root = config_root_setting(cfg);
    if ((rc = gr_get_vector(sim, root, "gravity", sim->dim, sim->gravity, d)))
        return rc;
    sim->has_gravity = sim->gravity[0] != 0 || sim->gravity[1] != 0 || sim->gravity[2] != 0;
    const config_setting_t *ms = config_lookup(cfg, "measure");
    rc = gr_check_keys(sim, ms, "floor,moment_point", "measure", d);
    if (!rc)
        rc = gr_get_number(sim, ms, "floor", -1e300, 1e300, &sim->floor_level, d);
    if (!rc)
        rc = gr_get_vector(sim, ms, "moment_point", sim->dim, sim->moment_point, d);
    if (!rc)
        rc = read_materials(sim, d);
    if (rc)
        return rc;
    gr_params ctx = context(sim);
    const config_setting_t *contact = config_lookup(cfg, "contact");
    if (!contact)
        return gr_diag_set(d, GR_ERR_INVALID, "%s: no contact group (at least contact.normal)",
                           sim->sc->path);
    return gr_chain_build(&sim->chain, contact, NULL, sim->sc, sim->reg, &ctx, sim->sc->path,
                          d);
}

/* Spin is integrated only when some law in some chain reads or makes it. */
static bool needs_rotation(const gr_sim *sim)
{
    uint32_t need = GR_NEED_OMEGA, prov = GR_PROVIDE_FT | GR_PROVIDE_TORQUE;
    bool rot = (sim->chain.needs & need) || (sim->chain.provides & prov);
    for (int k = 0; k < sim->nwalls; k++)
        rot |= (sim->walls[k].chain.needs & need) || (sim->walls[k].chain.provides & prov);
    return rot;
}

/* boundary = { escape = "stop" | "delete"; check_every = 100; }: what a particle found
 * outside a wall does to the run, and how often (in steps; 0 never) that is looked for. A
 * check is one outside() call per particle and wall, so every 100 steps costs nothing. */
static int read_boundary(gr_sim *sim, gr_diag *d)
{
    char where[600];
    const config_setting_t *b = config_lookup(&sim->sc->cfg, "boundary");
    double every = 100;
    int rc = gr_check_keys(sim, b, "escape,check_every", "boundary", d);
    if (!rc)
        rc = gr_get_number(sim, b, "check_every", 0, 1e12, &every, d);
    if (rc)
        return rc;
    if (every != floor(every))
        return gr_diag_set(d, GR_ERR_INVALID, "%s: 'check_every' must be a whole number of "
                           "steps (got %g)", WHERE(config_setting_get_member(b, "check_every")),
                           every);
    sim->check_every = (long)every;
    const config_setting_t *e = b ? config_setting_get_member(b, "escape") : NULL;
    const char *mode = e ? config_setting_get_string(e) : "stop";
    if (mode && !strcmp(mode, "stop"))
        sim->escape_delete = false;
    else if (mode && !strcmp(mode, "delete"))
        sim->escape_delete = true;
    else
        return gr_diag_set(d, GR_ERR_INVALID, "%s: 'escape' must be \"stop\" or \"delete\"",
                           WHERE(e));
    return GR_OK;
}

static int read_neighbor(gr_sim *sim, gr_diag *d)
{
    const config_setting_t *nb = config_lookup(&sim->sc->cfg, "neighbor");
    double skin = 0.5;   /* of the largest radius; see bench/ for the measurement */
    int rc = gr_check_keys(sim, nb, "skin", "neighbor", d);
    if (!rc)
        rc = gr_get_number(sim, nb, "skin", 1e-3, 100.0, &skin, d);
    double rmax = 0;
    for (size_t i = 0; i < sim->p.n; i++)
        rmax = fmax(rmax, sim->p.r[i]);
    sim->nb.skin = sim->skin = skin * rmax;
    return rc;
}

int gr_sim_create(gr_scenario *sc, gr_registry *reg, const gr_run_options *opt, gr_sim **out,
                  gr_diag *d)
{
    *out = NULL;
    gsl_set_error_handler_off();   /* GSL must never abort the process */
    gr_sim *sim = calloc(1, sizeof *sim);
    if (!sim)
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
    sim->drift_bound = INFINITY;   /* no step has bounded the displacements yet */
    sim->sc = sc;
    sim->reg = reg;
    if (opt)
        sim->opt = *opt;
    sim->log = sim->opt.log ? sim->opt.log : stderr;
    sim->bb = calloc(1, sizeof *sim->bb);
    int rc = sim->bb ? read_scene(sim, d) : gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
    if (!rc)
        rc = read_walls(sim, d);
    if (!rc)
        rc = read_boundary(sim, d);
    if (!rc)
        rc = gr_particles_init(&sim->p, sim->dim, needs_rotation(sim), 1024);
    if (!rc)
        rc = gr_generate_particles(sim, d);
    if (!rc)
        rc = read_neighbor(sim, d);
    if (!rc)
        rc = read_time(sim, d);
    if (!rc)
        rc = read_stages(sim, d);
    if (!rc)
        rc = gr_guards_read(sim, d);
    if (!rc)
        rc = check_step(sim, d);
    if (!rc) {
        size_t S = sim->chain.state_size;
        for (int k = 0; k < sim->nwalls; k++)
            S = S > sim->walls[k].chain.state_size ? S : sim->walls[k].chain.state_size;
        sim->bb->hist = calloc(GR_BATCH * S + 1, 1);
        gr_batch_bind(sim->bb, sim->dim);
        sim->nthreads = gr_threads_default(sim->opt.threads);
        if (gr_workers_init(sim))
            rc = gr_diag_set(d, GR_ERR_NOMEM, "out of memory for %d threads", sim->nthreads);
        sim->measure_walls = sim->nwalls > 0;
        if (!rc)
            rc = gr_neigh_build(&sim->nb, &sim->p, sim->chain.state_size, d);
    }
    if (rc) {
        gr_sim_destroy(sim);
        return rc;
    }
    *out = sim;
    return GR_OK;
}

void gr_sim_destroy(gr_sim *sim)
{
    if (!sim)
        return;
    gr_output_close(sim);
    gr_record_free(sim);
    gr_workers_free(sim);
    for (int k = 0; k < sim->nwalls; k++) {
        gr_wall *w = &sim->walls[k];
        if (w->own_chain)
            gr_chain_release(&w->chain, false, &sim->chain);
        gr_slot_release(&w->slot);
        free(w->name);
        free(w->keys);
        free(w->hist);
        gr_wall_candidates_free(w);
    }
    free(sim->walls);
    gr_chain_release(&sim->chain, true, NULL);
    for (int k = 0; k < sim->nstages; k++)
        free(sim->stages[k].name);
    free(sim->stages);
    gr_neigh_free(&sim->nb);
    gr_particles_free(&sim->p);
    if (sim->bb)
        free(sim->bb->hist);
    free(sim->bb);
    free(sim);
}

/* A stage may change a wall's parameters (belts still while packing): the wall's values are
 * parsed again with the stage's given values on top, and the plugin is created anew. */
static int override_wall(gr_sim *sim, gr_wall *w, const config_setting_t *over, gr_diag *d)
{
    char who[300], where[600];
    const gr_plugin *pl = w->slot.desc;
    snprintf(who, sizeof who, "boundary '%s' (wall '%s')", pl->name, w->name);
    gr_value *base, *top;
    int nb, nt;
    int rc = gr_params_parse(pl->params, w->group, "law,name,material,contact", sim->sc, who,
                             &base, &nb, d);
    if (rc)
        return rc;
    if ((rc = gr_params_parse_partial(pl->params, over, sim->sc, who, &top, &nt, d))) {
        gr_params_free(base, nb);
        return rc;
    }
    for (int k = 0; k < nb; k++)
        if (top[k].given) {
            free((void *)base[k].vec);
            base[k] = top[k];
            top[k].vec = NULL;
        }
    gr_params_free(top, nt);
    gr_params p = context(sim);
    p.spec = pl->params;
    p.v = base;
    p.n = nb;
    p.where = gr_scenario_where(sim->sc, over ? over : w->group, where, sizeof where);
    void *self = NULL;
    rc = pl->create(&p, &self, d);
    if (rc) {
        gr_params_free(base, nb);
        return rc;
    }
    pl->destroy(w->slot.self);
    gr_params_free(w->slot.values, w->slot.nvalues);
    w->slot.self = self;
    w->slot.values = base;
    w->slot.nvalues = nb;
    w->ops = pl->extension(self, GR_EXT_BOUNDARY);
    return GR_OK;
}

int gr_walls_apply_stage(gr_sim *sim, const config_setting_t *over, gr_diag *d)
{
    char where[600];
    int n = over ? config_setting_length(over) : 0;
    for (int k = 0; k < n; k++) {   /* names first, so a typo is an error, not a no-op */
        const config_setting_t *o = config_setting_get_elem(over, (unsigned)k);
        const char *name = config_setting_name(o);
        gr_wall *w = NULL;
        for (int q = 0; name && q < sim->nwalls; q++)
            if (!strcmp(sim->walls[q].name, name))
                w = &sim->walls[q];
        if (!w)
            return gr_diag_set(d, GR_ERR_INVALID, "%s: stage names unknown wall '%s'", WHERE(o),
                               name ? name : "?");
    }
    /* each stage starts from the walls' own values: overrides do not leak into the next */
    for (int q = 0; q < sim->nwalls; q++) {
        gr_wall *w = &sim->walls[q];
        int rc = override_wall(sim, w, over ? config_setting_get_member(over, w->name) : NULL,
                               d);
        if (rc)
            return rc;
    }
    gr_sim_layout_changed(sim);   /* a wall may have moved: find its candidates again */
    return GR_OK;
}

/* the resolved value of every parameter of a slot, marking defaults */
static void describe_values(const gr_slot *sl, FILE *f, const char *indent)
{
    for (int k = 0; k < sl->nvalues; k++) {
        const gr_param_spec *ps = &sl->desc->params[k];
        fprintf(f, "%s    %s = ", indent, ps->name);
        if (ps->type == GR_PARAM_STRING)
            fprintf(f, "\"%s\"", sl->values[k].str ? sl->values[k].str : "");
        else if (ps->type == GR_PARAM_VECTOR)
            fprintf(f, "[%d values]", sl->values[k].vec_len);
        else if (ps->type == GR_PARAM_BOOL)
            fprintf(f, "%s", sl->values[k].num ? "true" : "false");
        else
            fprintf(f, "%g", sl->values[k].num);
        fprintf(f, " %s%s\n", ps->unit ? ps->unit : "", sl->values[k].given ? "" : " (default)");
    }
}

static void describe_chain(const gr_chain *ch, FILE *f, const char *indent)
{
    static const char *slot[GR_SLOTS] = {"normal", "damping", "tangential", "rolling"};
    for (int s = 0; s < GR_SLOTS; s++) {
        const gr_slot *sl = &ch->slot[s];
        if (!sl->desc) {
            fprintf(f, "%s%-10s (none)\n", indent, slot[s]);
            continue;
        }
        fprintf(f, "%s%-10s %s %s  %s\n", indent, slot[s], sl->desc->name, sl->desc->version,
                sl->file);
        describe_values(sl, f, indent);
    }
    fprintf(f, "%shistory    %zu bytes per contact\n", indent, ch->state_size);
}

/* history kept per contact: the pair list's, and each wall's whose chain differs */
static void describe_history(const gr_sim *sim, FILE *f)
{
    if (sim->chain.state_size)
        fprintf(f, " history[%zu B/contact]", sim->chain.state_size);
    for (int k = 0; k < sim->nwalls; k++) {
        const gr_wall *w = &sim->walls[k];
        if (w->own_chain && w->chain.state_size)
            fprintf(f, " history(wall %s)[%zu B/contact]", w->name, w->chain.state_size);
    }
}

/* what `granite run` will do about wall totals (core/output.c decides the same way); an
 * embedding program that writes no output folder always gets them (gr_sim_wall_stats) */
static const char *wall_measurement(const gr_sim *sim)
{
    if (!sim->nwalls)
        return "";
    int walls = 1, figures = 1;
    const config_setting_t *o = config_lookup(&sim->sc->cfg, "output");
    if (o) {
        config_setting_lookup_bool(o, "walls", &walls);
        config_setting_lookup_bool(o, "figures", &figures);
    }
    if (walls)
        return " wall-measurement(walls.csv)";
    return figures && sim->dim == 2 ? " wall-measurement(figures)" : "";
}

void gr_sim_describe(const gr_sim *sim, FILE *f)
{
    const gr_particles *p = &sim->p;
    fprintf(f, "scenario   %s\n", sim->sc->path);
    fprintf(f, "dimension  %d\nparticles  %zu\nmaterials  %d\n", sim->dim, p->n, sim->nmats);
    fprintf(f, "time step  %g s (%.3f of the Rayleigh time %g s), %s\n", sim->dt,
            sim->dt / sim->rayleigh, sim->rayleigh,
            sim->integrator ? "symplectic Euler" : "velocity Verlet");
    fprintf(f, "contact chain (particle-particle):\n");
    describe_chain(&sim->chain, f, "  ");
    for (int k = 0; k < sim->nwalls; k++) {
        const gr_wall *w = &sim->walls[k];
        fprintf(f, "wall %s: boundary %s %s  %s\n", w->name, w->slot.desc->name,
                w->slot.desc->version, w->slot.file);
        describe_values(&w->slot, f, "");
        if (w->own_chain)
            describe_chain(&w->chain, f, "  ");
        else
            fprintf(f, "  (particle-particle chain)\n");
    }
    fprintf(f, "fields     position[%d] velocity[%d] force[%d] radius mass", sim->dim, sim->dim,
            sim->dim);
    if (p->rot)
        fprintf(f, " omega[%d] torque[%d] inertia", sim->dim == 2 ? 1 : 3, sim->dim == 2 ? 1 : 3);
    describe_history(sim, f);
    char esc[80] = "";
    if (sim->nwalls && sim->check_every > 0)
        snprintf(esc, sizeof esc, " escape-check(every %ld steps, %s)", sim->check_every,
                 sim->escape_delete ? "delete" : "stop");
    fprintf(f, "\npasses     %sneighbour-list pair-contacts%s%s%s%s\n",
            sim->has_gravity ? "gravity " : "", sim->nwalls ? " wall-contacts" : "",
            p->rot ? " spin-integration" : "", wall_measurement(sim), esc);
    fprintf(f, "stages    ");
    for (int k = 0; k < sim->nstages; k++)
        fprintf(f, " %s(%g s)", sim->stages[k].name, sim->stages[k].duration);
    fprintf(f, "\n");
}
