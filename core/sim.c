/* Time stepping: velocity Verlet (or symplectic Euler) for translation and spin, stages, and
 * the force pass. Only the passes a scene needs run: no spin update without rotation, no
 * gravity pass without gravity, no wall pass without walls. */
#include "internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static void zero_forces(gr_sim *sim)
{
    gr_particles *p = &sim->p;
    for (int a = 0; a < sim->dim; a++)
        memset(p->f[a], 0, p->n * sizeof(double));
    if (p->rot)
        for (int a = sim->dim == 2 ? 2 : 0; a < 3; a++)
            memset(p->t[a], 0, p->n * sizeof(double));
}

static void add_gravity(gr_sim *sim)
{
    gr_particles *p = &sim->p;
    for (int a = 0; a < sim->dim; a++) {
        double g = sim->gravity[a];
        if (g == 0)
            continue;
        double *restrict f = p->f[a];
        const double *restrict m = p->m;
        for (size_t i = 0; i < p->n; i++)
            f[i] += m[i] * g;
    }
}

int gr_sim_compute_forces(gr_sim *sim, gr_diag *d)
{
    zero_forces(sim);
    if (sim->has_gravity)
        add_gravity(sim);
    int rc = gr_pairs_compute(sim, d);
    if (!rc && sim->nwalls)
        rc = gr_walls_compute(sim, d);
    sim->forces_valid = rc == GR_OK;
    return rc;
}

static void kick(gr_sim *sim, double h)
{
    gr_particles *p = &sim->p;
    for (int a = 0; a < sim->dim; a++) {
        double *restrict v = p->v[a];
        const double *restrict f = p->f[a], *restrict im = p->inv_m;
        for (size_t i = 0; i < p->n; i++)
            v[i] += h * f[i] * im[i];
    }
    if (!p->rot)
        return;
    for (int a = sim->dim == 2 ? 2 : 0; a < 3; a++) {
        double *restrict w = p->w[a];
        const double *restrict t = p->t[a], *restrict ii = p->inv_i;
        for (size_t i = 0; i < p->n; i++)
            w[i] += h * t[i] * ii[i];
    }
}

static void drift(gr_sim *sim, double h)
{
    gr_particles *p = &sim->p;
    for (int a = 0; a < sim->dim; a++) {
        double *restrict x = p->x[a];
        const double *restrict v = p->v[a];
        for (size_t i = 0; i < p->n; i++)
            x[i] += h * v[i];
    }
}

/* Every check_every steps, before the list is refreshed and the forces see them, tunnelled
 * particles stop the run or are removed (boundary.escape). */
static int check_escapes(gr_sim *sim, long step, gr_diag *d)
{
    if (!sim->nwalls || sim->check_every <= 0 || step % sim->check_every != 0)
        return GR_OK;
    return gr_walls_escapes(sim, step, d);
}

static int refresh_neighbours(gr_sim *sim, gr_diag *d)
{
    int rc = check_escapes(sim, sim->step + 1, d);   /* positions of the step being taken */
    if (rc)
        return rc;
    if (!gr_neigh_stale(&sim->nb, &sim->p))
        return GR_OK;
    return gr_neigh_build(&sim->nb, &sim->p, sim->chain.state_size, d);
}

static int check_finite(gr_sim *sim, gr_diag *d)
{
    gr_particles *p = &sim->p;
    for (int a = 0; a < sim->dim; a++)
        for (size_t i = 0; i < p->n; i++)
            if (!isfinite(p->x[a][i]) || !isfinite(p->v[a][i]))
                return gr_diag_set(d, GR_ERR_NUMERIC, "step %ld (t = %g s): particle %d has a "
                                   "non-finite position or velocity", sim->step, sim->time,
                                   p->id[i]);
    return GR_OK;
}

static int one_step(gr_sim *sim, gr_diag *d)
{
    double dt = sim->dt;
    int rc;
    if (sim->integrator == 0) {   /* velocity Verlet: forces at the new positions */
        kick(sim, 0.5 * dt);
        drift(sim, dt);
        if ((rc = refresh_neighbours(sim, d)))
            return rc;
        sim->time += dt;
        if ((rc = gr_sim_compute_forces(sim, d)))
            return rc;
        kick(sim, 0.5 * dt);
    } else {                      /* symplectic Euler: v from old forces, then x */
        kick(sim, dt);
        drift(sim, dt);
        if ((rc = refresh_neighbours(sim, d)))
            return rc;
        sim->time += dt;
        if ((rc = gr_sim_compute_forces(sim, d)))
            return rc;
    }
    sim->step++;
    if (sim->step % 1000 == 0)
        return check_finite(sim, d);
    return GR_OK;
}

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

/* ---- stages ---------------------------------------------------------------------------- */

/* output.record names the stage whose figures and report are made; default the last */
static int recorded_stage(const gr_sim *sim)
{
    const char *name = NULL;
    config_lookup_string(&sim->sc->cfg, "output.record", &name);
    for (int k = 0; name && k < sim->nstages; k++)
        if (!strcmp(sim->stages[k].name, name))
            return k;
    return sim->nstages - 1;
}

/* every output instant: files, then the record of the stage */
static int output_now(gr_sim *sim, gr_diag *d)
{
    int rc = gr_output_write(sim, d);
    return rc ? rc : gr_record_sample(sim, d);
}

static int stage_begin(gr_sim *sim, gr_diag *d)
{
    gr_stage *st = &sim->stages[sim->stage];
    sim->stage_t0 = sim->time;
    sim->next_out = sim->time;   /* output instants count from each stage's start */
    int rc = sim->any_stage_walls ? gr_walls_apply_stage(sim, st->walls, d) : GR_OK;
    if (!rc && sim->check_every > 0 && sim->nwalls)   /* placed outside: caught at once */
        rc = gr_walls_escapes(sim, sim->step, d);
    /* forces are computed once per state: a second evaluation would advance the history
     * springs twice, and a resumed run would differ from an uninterrupted one */
    if (!rc && !sim->forces_valid)
        rc = gr_sim_compute_forces(sim, d);
    if (!rc && sim->stage == recorded_stage(sim) && !sim->rec)
        rc = gr_record_begin(sim, d);
    return rc;
}

static void colour_layers(gr_sim *sim, int layers)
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

/* remove the flagged particles (kill has p.n entries), keeping the pair list and its history
 * in step; wall history is keyed by particle id and needs nothing */
int gr_sim_remove(gr_sim *sim, const unsigned char *kill, gr_diag *d)
{
    int rc = gr_neigh_compact(&sim->nb, kill, sim->p.n, sim->chain.state_size, d);
    if (!rc)
        gr_particles_remove_if(&sim->p, kill);
    sim->forces_valid = false;   /* they included the removed particles' contacts */
    return rc;
}

static int stage_end(gr_sim *sim, gr_diag *d)
{
    gr_stage *st = &sim->stages[sim->stage];
    gr_particles *p = &sim->p;
    if (st->has_delete_above) {
        unsigned char *kill = calloc(p->n + 1, 1);
        if (!kill)
            return gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
        size_t n = 0, n_old = p->n;
        for (size_t i = 0; i < p->n; i++)
            n += kill[i] = p->x[sim->dim - 1][i] > st->delete_above;
        gr_particles_remove_if(p, kill);
        int rc = gr_neigh_compact(&sim->nb, kill, n_old, sim->chain.state_size, d);
        free(kill);
        if (!rc)
            rc = gr_neigh_build(&sim->nb, p, sim->chain.state_size, d);
        if (rc)
            return rc;
        sim->forces_valid = false;
        fprintf(sim->log, "granite: stage '%s': deleted %zu particles above %g m, %zu remain\n",
                st->name, n, st->delete_above, p->n);
    }
    if (st->layers > 0)
        colour_layers(sim, st->layers);
    return GR_OK;
}

/* a stage ends at its duration, or early once the kinetic energy per particle is small */
static bool stage_done(gr_sim *sim)
{
    gr_stage *st = &sim->stages[sim->stage];
    double t = sim->time - sim->stage_t0;
    if (t >= st->duration - 0.5 * sim->dt)
        return true;
    if (st->until_ke > 0 && t >= st->min_time && sim->step % 200 == 0 && sim->p.n)
        return gr_sim_kinetic_energy(sim) / (double)sim->p.n < st->until_ke;
    return false;
}

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void progress(gr_sim *sim, double *last, long *last_step, bool final)
{
    double t = now();
    if (!sim->opt.progress || (!final && t - *last < (sim->opt.progress == 2 ? 0.5 : 10.0)))
        return;
    gr_stage *st = &sim->stages[sim->stage];
    double rate = (double)(sim->step - *last_step) / fmax(t - *last, 1e-9);
    double left = (st->duration - (sim->time - sim->stage_t0)) / sim->dt;
    double eta = rate > 0 ? left / rate : 0;
    fprintf(sim->log, "%sstage %s  t = %.4f s  step %ld  %.3g steps/s  %.3g particle-steps/s"
            "  ETA %02d:%02d:%02d%s", sim->opt.progress == 2 ? "\r" : "", st->name,
            sim->time, sim->step, rate, rate * (double)sim->p.n, (int)(eta / 3600),
            (int)fmod(eta / 60, 60), (int)fmod(eta, 60), sim->opt.progress == 2 && !final
            ? "   " : "\n");
    fflush(sim->log);
    *last = t;
    *last_step = sim->step;
}

int gr_sim_step(gr_sim *sim, long nsteps, gr_diag *d)
{
    for (long k = 0; k < nsteps; k++) {
        int rc = one_step(sim, d);
        if (rc)
            return rc;
    }
    return GR_OK;
}

int gr_sim_run(gr_sim *sim, gr_diag *d)
{
    int rc = sim->step == 0 ? gr_cache_try_load(sim, d) : GR_OK;
    if (!rc)
        rc = gr_output_open(sim, d);
    for (; !rc && sim->stage < sim->nstages; sim->stage++) {
        if ((rc = stage_begin(sim, d)))
            break;
        double last = now();
        long last_step = sim->step;
        if (!rc)
            rc = output_now(sim, d);
        while (!rc && !stage_done(sim)) {
            rc = one_step(sim, d);
            if (!rc && sim->opt.on_step)
                sim->opt.on_step(sim, sim->opt.user);
            if (!rc && sim->time >= sim->next_out - 0.5 * sim->dt)
                rc = output_now(sim, d);
            progress(sim, &last, &last_step, false);
        }
        progress(sim, &last, &last_step, true);
        if (!rc && sim->rec && sim->stage == recorded_stage(sim))
            rc = output_now(sim, d);   /* the stage's last instant belongs to its record */
        if (!rc && sim->rec && sim->stage == recorded_stage(sim))
            rc = gr_record_finish(sim, d);
        if (!rc)
            rc = stage_end(sim, d);
        if (!rc && sim->stages[sim->stage].cache)
            rc = gr_cache_save(sim, sim->stage, d);
    }
    if (!rc)
        rc = gr_output_write(sim, d);
    return rc;
}

/* ---- accessors ------------------------------------------------------------------------- */

int gr_sim_has_field(const gr_sim *sim, gr_field f)
{
    switch (f) {
    case GR_FIELD_OMEGA:
    case GR_FIELD_TORQUE: return sim->p.rot;
    case GR_FIELD_HISTORY: return sim->chain.state_size > 0 || sim->nb.hist == NULL ? 
                                  sim->chain.state_size > 0 : 0;
    default: return f < GR_FIELD_COUNT;
    }
}

size_t gr_sim_count(const gr_sim *sim) { return sim->p.n; }
int gr_sim_dim(const gr_sim *sim) { return sim->dim; }
double gr_sim_time(const gr_sim *sim) { return sim->time; }
double gr_sim_dt(const gr_sim *sim) { return sim->dt; }
long gr_sim_steps(const gr_sim *sim) { return sim->step; }
size_t gr_sim_contact_count(const gr_sim *sim) { return sim->ncontacts; }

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

int gr_sim_wall_count(const gr_sim *sim) { return sim->nwalls; }

int gr_sim_wall_stats(const gr_sim *sim, int w, gr_wall_stats *out)
{
    if (w < 0 || w >= sim->nwalls)
        return GR_ERR_INVALID;
    *out = sim->walls[w].stats;
    return GR_OK;
}
