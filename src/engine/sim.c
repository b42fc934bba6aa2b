/* A simulation's life outside the step: assembly from resolved parts (engine/sim.h), the
 * accessors of the public API, energies, and what a stage does between steps (deleting,
 * colouring, a wall's new parameters). */
#include "engine/internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Spin is integrated only when some law in some chain reads or makes it. */
static bool chain_rotates(const gr_chain *ch)
{
    return (ch->needs & GR_NEED_OMEGA) || (ch->provides & (GR_PROVIDE_FT | GR_PROVIDE_TORQUE));
}

/* what of def was not moved into the simulation: walls from 'from' on, whose own chains
 * share their unset slots with 'scene' (and the scene chain itself when it is def's) */
static void release_def(gr_sim_def *def, int from, const gr_chain *scene)
{
    for (int k = from; k < def->nwalls; k++) {
        gr_wall_def *w = &def->walls[k];
        if (w->own_chain)
            gr_chain_release(&w->chain, scene);
        gr_slot_release(&w->slot);
        w->own_chain = false;
    }
    if (scene == &def->chain)
        gr_chain_release(&def->chain, NULL);
}

static int take_walls(gr_sim *sim, gr_sim_def *def, gr_diag *d)
{
    sim->walls = gr_xcalloc((size_t)def->nwalls, sizeof *sim->walls);
    if (!sim->walls)
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
    for (int k = 0; k < def->nwalls; k++) {
        gr_wall_def *wd = &def->walls[k];
        gr_wall *w = &sim->walls[k];
        w->name = strdup(wd->name ? wd->name : "wall");
        w->slot = wd->slot;
        w->own_chain = wd->own_chain;
        w->chain = wd->own_chain ? wd->chain : sim->chain;
        w->mat = wd->mat;
        w->stats.name = w->name;
        w->floor_level = def->floor_level;
        memset(&wd->slot, 0, sizeof wd->slot);   /* moved */
        wd->own_chain = false;
        sim->nwalls = k + 1;
        w->ops = w->slot.desc->extension(w->slot.self, GR_EXT_BOUNDARY);
        if (!w->name || !w->ops || !w->ops->contacts)
            return gr_diag_set(d, w->name ? GR_ERR_PLUGIN : GR_ERR_NOMEM, "wall '%s': boundary "
                               "'%s' (%s) gives no contact operations", w->name ? w->name : "?",
                               w->slot.desc->name, w->slot.file);
        gr_wall_measure_normal(w);
    }
    return GR_OK;
}

int gr_sim_new(gr_sim_def *def, gr_sim **out, gr_diag *d)
{
    *out = NULL;
    gr_sim *sim = calloc(1, sizeof *sim);
    if (!sim) {
        release_def(def, 0, &def->chain);
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
    }
    sim->drift_bound = sim->near_bound = INFINITY;   /* no step has bounded them yet */
    sim->log = def->log ? def->log : stderr;
    sim->dim = def->dim;
    memcpy(sim->mats, def->mats, sizeof sim->mats);
    sim->nmats = def->nmats;
    memcpy(sim->gravity, def->gravity, sizeof sim->gravity);
    sim->has_gravity = sim->gravity[0] != 0 || sim->gravity[1] != 0 || sim->gravity[2] != 0;
    sim->floor_level = def->floor_level;
    memcpy(sim->moment_point, def->moment_point, sizeof sim->moment_point);
    sim->chain = def->chain;
    memset(&def->chain, 0, sizeof def->chain);   /* moved */
    int rc = take_walls(sim, def, d);
    if (rc) {
        release_def(def, sim->nwalls, &sim->chain);   /* what was not yet moved */
        gr_sim_destroy(sim);
        return rc;
    }
    bool rot = chain_rotates(&sim->chain);
    for (int k = 0; k < sim->nwalls; k++)
        rot |= chain_rotates(&sim->walls[k].chain);
    sim->measure_walls = sim->nwalls > 0;
    sim->bb = calloc(1, sizeof *sim->bb);
    if (!sim->bb || gr_particles_init(&sim->p, sim->dim, rot, 1024)) {
        gr_sim_destroy(sim);
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
    }
    *out = sim;
    return GR_OK;
}

int gr_sim_add_particle(gr_sim *sim, const double *x, double r, int mat, int layer,
                        const double *v, const double *w, gr_diag *d)
{
    gr_particles *p = &sim->p;
    if (gr_particles_add(p, x, r, sim->mats[mat].density, mat, layer))
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory adding particle %zu", p->n);
    size_t k = p->n - 1;
    for (int a = 0; v && a < sim->dim; a++)
        p->v[a][k] = v[a];
    if (p->rot && w)
        for (int a = sim->dim == 2 ? 2 : 0; a < 3; a++)
            p->w[a][k] = w[a];
    return GR_OK;
}

double gr_sim_rayleigh_time(const gr_sim *sim)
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

double gr_sim_max_radius(const gr_sim *sim)
{
    double rmax = 0;
    for (size_t i = 0; i < sim->p.n; i++)
        rmax = fmax(rmax, sim->p.r[i]);
    return rmax;
}

int gr_sim_start(gr_sim *sim, const gr_sim_tuning *t, gr_diag *d)
{
    if (gr_particles_shrink(&sim->p))
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory for %zu particles", sim->p.n);
    sim->dt = t->dt;
    sim->integrator = t->integrator;
    sim->nb.skin = t->skin;
    sim->near_margin = t->near_margin;
    sim->check_every = t->check_every;
    sim->escape_delete = t->escape_delete;
    sim->guard = (gr_guards){.every = t->guard_every, .max_overlap = t->max_overlap,
                             .max_travel = t->max_travel, .max_ke_jump = t->max_ke_jump,
                             .floor = t->ke_floor};
    for (int k = 0; k < sim->nwalls; k++)
        sim->walls[k].full_scan = t->wall_full_scan;
    size_t S = sim->chain.state_size;
    for (int k = 0; k < sim->nwalls; k++)
        S = S > sim->walls[k].chain.state_size ? S : sim->walls[k].chain.state_size;
    sim->bb->hist = calloc(GR_BATCH * S + 1, 1);
    if (!sim->bb->hist)
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
    gr_batch_bind(sim->bb, sim->dim);
    sim->nthreads = gr_threads_default(t->threads, sim->p.n);
    if (gr_workers_init(sim))
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory for %d threads", sim->nthreads);
    return gr_neigh_build(&sim->nb, &sim->p, sim->chain.state_size, d);
}

void gr_sim_destroy(gr_sim *sim)
{
    if (!sim)
        return;
    gr_workers_free(sim);
    for (int k = 0; k < sim->nwalls; k++) {
        gr_wall *w = &sim->walls[k];
        if (w->own_chain)
            gr_chain_release(&w->chain, &sim->chain);
        gr_slot_release(&w->slot);
        free(w->name);
        free(w->keys);
        free(w->hist);
        free(w->spare_keys);
        free(w->spare_hist);
        gr_wall_candidates_free(w);
    }
    free(sim->walls);
    gr_chain_release(&sim->chain, NULL);
    gr_neigh_free(&sim->nb);
    gr_particles_free(&sim->p);
    free(sim->deg);
    gr_pair_rec_free(sim);
    if (sim->bb)
        free(sim->bb->hist);
    free(sim->bb);
    free(sim);
}

/* ---- between steps -------------------------------------------------------------------- */

/* remove the flagged particles (kill has p.n entries), keeping the pair list and its history
 * in step; wall history is keyed by particle id and needs nothing */
int gr_sim_remove(gr_sim *sim, const unsigned char *kill, gr_diag *d)
{
    int rc = gr_neigh_compact(&sim->nb, kill, sim->p.n, sim->chain.state_size, d);
    if (!rc)
        gr_particles_remove_if(&sim->p, kill);
    sim->forces_valid = false;   /* they included the removed particles' contacts */
    gr_sim_layout_changed(sim);  /* candidates are particle indices, which just moved */
    return rc;
}

int gr_sim_delete_above(gr_sim *sim, double level, size_t *deleted, gr_diag *d)
{
    gr_particles *p = &sim->p;
    unsigned char *kill = calloc(p->n + 1, 1);
    if (!kill)
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
    size_t n = 0;
    for (size_t i = 0; i < p->n; i++)
        n += kill[i] = p->x[sim->dim - 1][i] > level;
    int rc = gr_sim_remove(sim, kill, d);
    free(kill);
    if (!rc)
        rc = gr_neigh_build(&sim->nb, p, sim->chain.state_size, d);
    *deleted = n;
    return rc;
}

void gr_sim_colour_layers(gr_sim *sim, int layers)
{
    gr_particles *p = &sim->p;
    int up = sim->dim - 1;
    double lo = INFINITY, hi = -INFINITY;
    for (size_t i = 0; i < p->n; i++) {
        lo = fmin(lo, p->x[up][i]);
        hi = fmax(hi, p->x[up][i]);
    }
    double h = (hi - lo) / layers;
    for (size_t i = 0; i < p->n; i++) {
        int l = h > 0 ? (int)((p->x[up][i] - lo) / h) : 0;
        p->layer[i] = l >= layers ? layers - 1 : l;
    }
}

void gr_sim_measure_walls(gr_sim *sim, bool on) { sim->measure_walls = on && sim->nwalls > 0; }
int gr_sim_threads(const gr_sim *sim) { return sim->nthreads; }

/* ---- walls ---------------------------------------------------------------------------- */

const gr_plugin *gr_sim_wall_plugin(const gr_sim *sim, int w) { return sim->walls[w].slot.desc; }
const char *gr_sim_wall_name(const gr_sim *sim, int w) { return sim->walls[w].name; }
const gr_slot *gr_sim_wall_slot(const gr_sim *sim, int w) { return &sim->walls[w].slot; }
const gr_chain *gr_sim_chain(const gr_sim *sim) { return &sim->chain; }

const gr_chain *gr_sim_wall_chain(const gr_sim *sim, int w, bool *own)
{
    if (own)
        *own = sim->walls[w].own_chain;
    return &sim->walls[w].chain;
}

double gr_sim_wall_measure_length(const gr_sim *sim, int w)
{
    const gr_wall *wl = &sim->walls[w];
    return wl->ops->measure_length ? wl->ops->measure_length(wl->slot.self) : 0;
}

void gr_sim_wall_rebind(gr_sim *sim, int w, void *self, gr_value *values, int nvalues)
{
    gr_wall *wl = &sim->walls[w];
    wl->slot.desc->destroy(wl->slot.self);
    gr_values_free(wl->slot.values, wl->slot.nvalues);
    wl->slot.self = self;
    wl->slot.values = values;
    wl->slot.nvalues = nvalues;
    wl->ops = wl->slot.desc->extension(self, GR_EXT_BOUNDARY);
    gr_wall_measure_normal(wl);
    gr_sim_layout_changed(sim);   /* a wall may have moved: find its candidates again */
}

/* ---- `granite check` ------------------------------------------------------------------ */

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

void gr_sim_describe_fields(const gr_sim *sim, FILE *f)
{
    int dim = sim->dim, ang = dim == 2 ? 1 : 3;
    fprintf(f, "fields     position[%d] velocity[%d] force[%d] radius mass", dim, dim, dim);
    if (sim->p.rot)
        fprintf(f, " omega[%d] torque[%d] inertia", ang, ang);
    describe_history(sim, f);
}

void gr_sim_describe_passes(const gr_sim *sim, const char *measurement, FILE *f)
{
    char esc[80] = "";
    if (sim->nwalls && sim->check_every > 0)
        snprintf(esc, sizeof esc, " escape-check(every %ld steps, %s)", sim->check_every,
                 sim->escape_delete ? "delete" : "stop");
    fprintf(f, "\npasses     %sneighbour-list%s pair-contacts%s%s%s%s\n",
            sim->has_gravity ? "gravity " : "", gr_sim_needs_bounds(sim) ? " contact-bounds" : "",
            sim->nwalls ? " wall-contacts" : "", sim->p.rot ? " spin-integration" : "",
            measurement, esc);
}

/* ---- accessors of the public API ------------------------------------------------------ */

double gr_sim_kinetic_energy(const gr_sim *sim)
{
    const gr_particles *p = &sim->p;
    double e = 0;
    for (size_t i = 0; i < p->n; i++) {
        double v2 = 0, w2 = 0;
        for (int a = 0; a < sim->dim; a++)
            v2 += p->v[a][i] * p->v[a][i];
        if (p->rot)
            for (int a = sim->dim == 2 ? 2 : 0; a < 3; a++)
                w2 += p->w[a][i] * p->w[a][i];
        e += 0.5 * p->m[i] * v2 + (p->rot ? 0.5 * w2 / p->inv_i[i] : 0);
    }
    return e;
}

double gr_sim_potential_energy(const gr_sim *sim)
{
    const gr_particles *p = &sim->p;
    double e = 0;
    for (size_t i = 0; i < p->n; i++)
        for (int a = 0; a < sim->dim; a++)
            e -= p->m[i] * sim->gravity[a] * p->x[a][i];
    return e;
}

int gr_sim_has_field(const gr_sim *sim, gr_field f)
{
    switch (f) {
    case GR_FIELD_OMEGA:
    case GR_FIELD_TORQUE: return sim->p.rot;
    case GR_FIELD_HISTORY: {   /* kept per pair or per wall contact, by any chain */
        size_t S = sim->chain.state_size;
        for (int k = 0; k < sim->nwalls; k++)
            S = S > sim->walls[k].chain.state_size ? S : sim->walls[k].chain.state_size;
        return S > 0;
    }
    default: return f < GR_FIELD_COUNT;
    }
}

size_t gr_sim_count(const gr_sim *sim) { return sim->p.n; }
int gr_sim_dim(const gr_sim *sim) { return sim->dim; }
double gr_sim_time(const gr_sim *sim) { return sim->time; }
double gr_sim_dt(const gr_sim *sim) { return sim->dt; }
long gr_sim_steps(const gr_sim *sim) { return sim->step; }
size_t gr_sim_contact_count(const gr_sim *sim) { return sim->ncontacts; }

void gr_sim_neighbour_stats(const gr_sim *sim, long *builds, long *checks)
{
    *builds = (long)sim->nb.builds;
    *checks = sim->skin_checks;
}

void gr_sim_near_stats(const gr_sim *sim, long *refreshes, long *near, long *listed)
{
    bool on = sim->near_margin > 0;
    *refreshes = on ? (long)sim->nb.near_refreshes : 0;
    *near = on ? (long)sim->nb.nnear : 0;
    *listed = on ? (long)sim->nb.npairs : 0;
}

double *gr_sim_field_mut(gr_sim *sim, gr_field f, int axis)
{
    gr_particles *p = &sim->p;
    if (axis < 0 || axis > 2)
        return NULL;
    switch (f) {
    case GR_FIELD_POSITION: return axis < sim->dim ? p->x[axis] : NULL;
    case GR_FIELD_VELOCITY: return axis < sim->dim ? p->v[axis] : NULL;
    case GR_FIELD_FORCE: return axis < sim->dim ? p->f[axis] : NULL;
    case GR_FIELD_OMEGA: return p->rot ? p->w[axis] : NULL;
    case GR_FIELD_TORQUE: return p->rot ? p->t[axis] : NULL;
    case GR_FIELD_RADIUS: return p->r;
    case GR_FIELD_MASS: return p->m;
    default: return NULL;
    }
}

const double *gr_sim_field(const gr_sim *sim, gr_field f, int axis)
{
    return gr_sim_field_mut((gr_sim *)sim, f, axis);
}

const int32_t *gr_sim_ids(const gr_sim *sim) { return sim->p.id; }
const int32_t *gr_sim_materials(const gr_sim *sim) { return sim->p.mat; }
int32_t *gr_sim_layers(gr_sim *sim) { return sim->p.layer; }
int gr_sim_wall_count(const gr_sim *sim) { return sim->nwalls; }
double gr_sim_floor_level(const gr_sim *sim) { return sim->floor_level; }

void gr_sim_gravity(const gr_sim *sim, double g[3])
{
    for (int a = 0; a < 3; a++)
        g[a] = sim->gravity[a];
}

int gr_sim_wall_stats(const gr_sim *sim, int w, gr_wall_stats *out)
{
    if (w < 0 || w >= sim->nwalls)
        return GR_ERR_INVALID;
    *out = sim->walls[w].stats;
    return GR_OK;
}
