/* Time stepping: velocity Verlet (or symplectic Euler) for translation and spin, stages, and
 * the force pass. Only the work a scene needs is done: no spin update without rotation, no
 * gravity term without gravity, no wall pass without walls. */
#include "internal.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

/* f = m g and t = 0 for particles [lo, hi): what the force pass adds to. An axis without
 * gravity is cleared without reading the masses. */
static void reset_forces(gr_sim *sim, size_t lo, size_t hi)
{
    gr_particles *p = &sim->p;
    for (int a = 0; a < sim->dim; a++) {
        double *restrict f = p->f[a];
        const double *restrict m = p->m;
        const double g = sim->gravity[a];
        if (g == 0) {
            memset(f + lo, 0, (hi - lo) * sizeof(double));
            continue;
        }
        for (size_t i = lo; i < hi; i++)
            f[i] = m[i] * g;
    }
    if (p->rot)
        for (int a = sim->dim == 2 ? 2 : 0; a < 3; a++)
            memset(p->t[a] + lo, 0, (hi - lo) * sizeof(double));
}

int gr_sim_compute_forces(gr_sim *sim, gr_diag *d)
{
    gr_sim_settle(sim);   /* a pending kick needs the forces about to be replaced */
    reset_forces(sim, 0, sim->p.n);
    int rc = gr_contact_forces(sim, 0, false, d);
    sim->forces_valid = rc == GR_OK;
    return rc;
}

/* ---- the per-particle passes of a step ------------------------------------------------ */
/* Each is a loop over a slice of the particles, run by every worker of the pool on its own
 * slice (or by the caller alone), so they scale with the threads like the pair pass. */

typedef struct step_job {
    gr_sim *sim;
    double h, dt;
    int nw;
    bool finish;               /* the last step's deferred finish comes first (advance_job) */
    double v2max[GR_MAX_THREADS], xmax[GR_MAX_THREADS];   /* each worker's slice */
} step_job;

void gr_slice_of(size_t n, int w, int nw, size_t *lo, size_t *hi)
{
    *lo = n * (size_t)w / (size_t)nw;
    *hi = n * (size_t)(w + 1) / (size_t)nw;
}

static void run_slices(gr_sim *sim, void (*fn)(void *, int), step_job *j)
{
    j->sim = sim;
    j->nw = sim->pool ? sim->nthreads : 1;
    if (sim->pool)
        gr_pool_run(sim->pool, fn, j);
    else
        fn(j, 0);
}

void gr_kick_slice(gr_particles *p, int dim, double h, size_t lo, size_t hi)
{
    for (int a = 0; a < dim; a++) {
        double *restrict v = p->v[a];
        const double *restrict f = p->f[a], *restrict im = p->inv_m;
        for (size_t i = lo; i < hi; i++)
            v[i] += h * f[i] * im[i];
    }
    if (!p->rot)
        return;
    for (int a = dim == 2 ? 2 : 0; a < 3; a++) {
        double *restrict w = p->w[a];
        const double *restrict t = p->t[a], *restrict ii = p->inv_i;
        for (size_t i = lo; i < hi; i++)
            w[i] += h * t[i] * ii[i];
    }
}

/* The first pass over particles [lo, hi) in one walk: the closing half kick left by the
 * last step (when 'closing'), the kick that starts this step (half of it for velocity
 * Verlet, all of it for symplectic Euler), the drift, and the forces set to gravity alone
 * for the force pass that follows (the old ones have no reader left). Separate loops for
 * each of these read the arrays once a loop: in a scene larger than the caches that was a
 * walk through memory each (docs/performance.md, "Large scenes"). Each particle sees the
 * same operations in the same order as there, so the results are the same bits. 'dim',
 * 'closing' and 'grav' (the scene has gravity: else the forces start at zero and the masses
 * are not read) are literals at the call sites; the loop vectorises (two particles at a
 * time with SSE2). Notes the largest speed squared and the largest coordinate (for the
 * displacement bound, see skin_test) in *v2max and *xmax. */
__attribute__((always_inline)) static inline void
walk_translation(gr_sim *sim, size_t lo, size_t hi, double hc, double h, double dt,
                 const int dim, const bool closing, const bool grav, double *v2max,
                 double *xmax)
{
    gr_particles *p = &sim->p;
    const double *restrict im = p->inv_m, *restrict m = p->m;
    double *restrict v[3], *restrict x[3], *restrict f[3];
    double g[3];
    for (int a = 0; a < dim; a++) {
        v[a] = p->v[a];
        x[a] = p->x[a];
        f[a] = p->f[a];
        g[a] = sim->gravity[a] == 0 ? 0.0 : sim->gravity[a];   /* -0 as +0: m g is +0 */
    }
    double vm = 0, xm = 0;
#pragma omp simd reduction(max : vm, xm)
    for (size_t i = lo; i < hi; i++) {
        double v2 = 0;
        for (int a = 0; a < dim; a++) {
            double fa = f[a][i], va = v[a][i];
            if (closing)
                va += hc * fa * im[i];
            va += h * fa * im[i];
            v[a][i] = va;
            double xa = x[a][i] + dt * va;
            x[a][i] = xa;
            f[a][i] = grav ? m[i] * g[a] : 0.0;
            v2 += va * va;
            double ax = fabs(xa);
            xm = ax > xm ? ax : xm;   /* selects, which the simd reduction turns into max */
        }
        vm = v2 > vm ? v2 : vm;
    }
    *v2max = vm;
    *xmax = xm;
}

/* the same for the spin: kicks, and the torque cleared */
static void walk_spin(gr_particles *p, int dim, double hc, double h, bool closing, size_t lo,
                      size_t hi)
{
    for (int a = dim == 2 ? 2 : 0; a < 3; a++) {
        double *restrict w = p->w[a], *restrict t = p->t[a];
        const double *restrict ii = p->inv_i;
        for (size_t i = lo; i < hi; i++) {
            double wa = w[i];
            if (closing)
                wa += hc * t[i] * ii[i];
            w[i] = wa + h * t[i] * ii[i];
            t[i] = 0;
        }
    }
}

/* the first pass over particles [lo, hi); raises *v2max and *xmax to the range's largest */
static void advance_range(gr_sim *sim, const step_job *j, size_t lo, size_t hi, double *v2max,
                          double *xmax)
{
    gr_particles *p = &sim->p;
    if (j->finish)   /* the last step's reduction (sparse: the halos, the walls) first */
        gr_reduce_slice(sim, lo, hi);
    bool closing = j->finish && sim->pend_kick;
    double hc = sim->pend_h, v2m, xm;
    /* one copy of the walk for each combination, so that none tests them per particle */
#define WALK(D, C, G) walk_translation(sim, lo, hi, hc, j->h, j->dt, D, C, G, &v2m, &xm)
    switch ((sim->dim == 3) << 2 | closing << 1 | sim->has_gravity) {
    case 0: WALK(2, false, false); break;
    case 1: WALK(2, false, true); break;
    case 2: WALK(2, true, false); break;
    case 3: WALK(2, true, true); break;
    case 4: WALK(3, false, false); break;
    case 5: WALK(3, false, true); break;
    case 6: WALK(3, true, false); break;
    default: WALK(3, true, true); break;
    }
#undef WALK
    if (p->rot)
        walk_spin(p, sim->dim, hc, j->h, closing, lo, hi);
    *v2max = fmax(*v2max, v2m);
    *xmax = fmax(*xmax, xm);
}

/* each worker walks the particles whose pairs it ran in the last force pass
 * (gr_first_pass_range) */
static void advance_job(void *arg, int w)
{
    step_job *j = arg;
    size_t it = 0, lo, hi;
    double v2 = 0, xm = 0;   /* into the shared job once, at the end */
    while (gr_first_pass_range(j->sim, w, j->nw, &it, &lo, &hi))
        advance_range(j->sim, j, lo, hi, &v2, &xm);
    j->v2max[w] = v2;
    j->xmax[w] = xm;
}

/* the largest displacement squared of a particle since the last neighbour build */
static double max_displacement2(const gr_sim *sim)
{
    const gr_particles *p = &sim->p;
    double m = 0;
    for (size_t i = 0; i < p->n; i++) {
        double d2 = 0;
        for (int a = 0; a < sim->dim; a++) {
            double dx = p->x[a][i] - p->x0[a][i];
            d2 += dx * dx;
        }
        m = fmax(m, d2);
    }
    return m;
}

/* Whether some particle moved more than half the skin since the last neighbour build.
 * Reading every reference position each step to find out was a sixth of the first pass's
 * memory traffic, so the step keeps an upper bound on every particle's displacement
 * instead: it grows by the step's largest speed times dt (with room for the drift's
 * rounding), and only when it passes half the skin are the positions compared, which
 * either rebuilds the list or brings the bound down to the largest displacement found.
 * The list is rebuilt at the same step as by comparing every step. A bound of INFINITY
 * (set whenever positions may have changed outside the step: gr_sim_step and stage
 * entry, a caller's hook, a resume) asks for the comparison at once. */
static bool skin_test(gr_sim *sim, double v2max, double xmax, double dt)
{
    const double half = 0.5 * sim->nb.skin;
    double grow = fabs(dt) * sqrt(v2max) * (1 + 1e-12) + 8 * DBL_EPSILON * xmax;
    sim->drift_bound += grow;
    if (sim->drift_bound < half * (1 - 1e-9))
        return false;
    double d2 = max_displacement2(sim);
    sim->skin_checks++;
    if (d2 > half * half)
        return true;
    sim->drift_bound = sqrt(d2) * (1 + 1e-12);
    return false;
}

/* returns whether the neighbour list must be rebuilt for the new positions */
static bool advance(gr_sim *sim, double h, double dt)
{
    step_job j = {.h = h, .dt = dt, .finish = sim->pend_reduce || sim->pend_kick};
    run_slices(sim, advance_job, &j);
    sim->pend_reduce = sim->pend_kick = false;
    sim->forces_valid = false;   /* f and t now hold gravity only */
    double v2 = 0, xm = 0;
    for (int w = 0; w < j.nw; w++) {
        v2 = fmax(v2, j.v2max[w]);
        xm = fmax(xm, j.xmax[w]);
    }
    return skin_test(sim, v2, xm, dt);
}

/* Every check_every steps, before the list is refreshed and the forces see them, tunnelled
 * particles stop the run or are removed (boundary.escape). */
static int check_escapes(gr_sim *sim, long step, gr_diag *d)
{
    if (!sim->nwalls || sim->check_every <= 0 || step % sim->check_every != 0)
        return GR_OK;
    return gr_walls_escapes(sim, step, d);
}

/* Every GR_SORT_EVERY rebuilds, scenes too large for the caches are reordered in space so
 * that touching particles sit close in memory (measured in docs/performance.md); smaller
 * scenes keep their creation order. Ids, not indices, name particles across a sort. */
#define GR_SORT_EVERY 20
#define GR_SORT_MIN 8192
static int refresh_neighbours(gr_sim *sim, bool moved, gr_diag *d)
{
    int rc = check_escapes(sim, sim->step + 1, d);   /* positions of the step being taken */
    if (rc)
        return rc;
    if (!moved && !gr_neigh_stale(&sim->nb, &sim->p))
        return GR_OK;
    if (sim->p.n >= GR_SORT_MIN && sim->nb.builds % GR_SORT_EVERY == 0 &&
        (rc = gr_neigh_sort(&sim->nb, &sim->p, sim->chain.state_size, d)))
        return rc;
    rc = gr_neigh_build(&sim->nb, &sim->p, sim->chain.state_size, d);
    sim->drift_bound = rc ? INFINITY : 0;   /* the reference positions are now these */
    return rc;
}

/* defer: the step's closing work may wait for the next step's first pass (nothing reads
 * the particles in between; see must_settle) */
static int step_body(gr_sim *sim, bool defer, gr_diag *d)
{
    double dt = sim->dt;
    /* velocity Verlet: half kick, drift, forces at the new positions, half kick (done by
     * the force pass once each particle's sum is complete); symplectic Euler: v from the
     * old forces, then x */
    bool verlet = sim->integrator == 0;
    bool moved = advance(sim, verlet ? 0.5 * dt : dt, dt);
    int rc = refresh_neighbours(sim, moved, d);
    if (rc)
        return rc;
    sim->time += dt;
    /* f held gravity: advance(); a guard step checks the finished state */
    rc = gr_contact_forces(sim, verlet ? 0.5 * dt : 0, defer && !sim->guard_now, d);
    sim->forces_valid = rc == GR_OK;
    if (rc)
        return rc;
    sim->step++;
    return sim->guard_now ? gr_guard_state(sim, true, d) : GR_OK;
}

/* a guard step (core/guards.c) checks every batch of its force pass and every particle */
static int one_step(gr_sim *sim, bool defer, gr_diag *d)
{
    sim->guard_now = sim->guard_every > 0 && (sim->step + 1) % sim->guard_every == 0;
    int rc = step_body(sim, defer, d);
    sim->guard_now = false;
    return rc;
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

/* ---- checkpoints ----------------------------------------------------------------------- */

/* output.checkpoint_every: seconds of simulated time; by default a tenth of the stage */
static double checkpoint_period(const gr_sim *sim)
{
    return sim->ckpt_every < 0 ? 0.1 * sim->stages[sim->stage].duration : sim->ckpt_every;
}

/* instants counted from the stage start, so a resumed run keeps the same ones */
static void schedule_checkpoints(gr_sim *sim)
{
    double every = checkpoint_period(sim);
    if (!(every > 0) || !sim->opt.out_dir) {
        sim->next_ckpt = INFINITY;
        return;
    }
    double k = floor((sim->time - sim->stage_t0 + 0.5 * sim->dt) / every) + 1;
    sim->next_ckpt = sim->stage_t0 + k * every;
}

/* DIR/checkpoint.ckpt, after the particle guards: a bad state never replaces a good one */
static int write_checkpoint(gr_sim *sim, gr_diag *d)
{
    if (!sim->opt.out_dir)
        return GR_OK;
    int rc = gr_guard_state(sim, false, d);
    char path[4096];
    snprintf(path, sizeof path, "%s/checkpoint.ckpt", sim->opt.out_dir);
    if (!rc)
        rc = gr_checkpoint_write(sim, path, d);
    if (!rc)
        sim->last_ckpt = sim->time;
    return rc;
}

/* the instants the run loop acts on, shared with must_settle() */
static bool output_due(const gr_sim *sim) { return sim->time >= sim->next_out - 0.5 * sim->dt; }
static bool ckpt_due(const gr_sim *sim) { return sim->time >= sim->next_ckpt - 0.5 * sim->dt; }
static int stop_requested(const gr_sim *sim) { return sim->opt.stop ? (int)*sim->opt.stop : 0; }

/* periodic checkpoints, and the one a signal asks for before the run stops */
static int checkpoint_due(gr_sim *sim, gr_diag *d)
{
    int sig = stop_requested(sim);
    if (!sig && !ckpt_due(sim))
        return GR_OK;
    int rc = write_checkpoint(sim, d);
    schedule_checkpoints(sim);
    if (rc || !sig)
        return rc;
    if (!sim->opt.out_dir)
        return gr_diag_set(d, GR_ERR_INTERRUPTED, "interrupted (signal %d) at step %ld, t = %g "
                           "s (no output folder: nothing saved)", sig, sim->step, sim->time);
    return gr_diag_set(d, GR_ERR_INTERRUPTED, "interrupted (signal %d) at step %ld, t = %g s: "
                       "the state is saved in %s/checkpoint.ckpt; continue with granite run "
                       "--resume %s", sig, sim->step, sim->time, sim->opt.out_dir,
                       sim->opt.out_dir);
}

/* a run stopped by a numerical failure says which checkpoint is still good */
static void name_last_checkpoint(const gr_sim *sim, gr_diag *d)
{
    size_t n = strlen(d->msg);
    if (d->status != GR_ERR_NUMERIC || !sim->opt.out_dir || n + 1 >= sizeof d->msg)
        return;
    if (sim->last_ckpt >= 0)
        snprintf(d->msg + n, sizeof d->msg - n, "; the last good checkpoint (t = %g s) is kept "
                 "in %s/checkpoint.ckpt", sim->last_ckpt, sim->opt.out_dir);
    else
        snprintf(d->msg + n, sizeof d->msg - n, "; no checkpoint was written before it");
}

int gr_sim_resume(gr_sim *sim, const char *path, gr_diag *d)
{
    int rc = gr_checkpoint_resume(sim, path, d);
    if (rc)
        return rc;
    sim->resumed = true;
    sim->forces_valid = true;   /* saved with the state */
    sim->last_ckpt = sim->time;
    if (sim->resume_threads && sim->resume_threads != sim->nthreads)
        fprintf(sim->log, "granite: warning: the run was started with %d worker threads and "
                "resumes with %d: it will not be bit-identical to an uninterrupted run\n",
                sim->resume_threads, sim->nthreads);
    fprintf(sim->log, "granite: resuming from %s at t = %g s, step %ld (%s '%s')\n", path,
            sim->time, sim->step, sim->stage < sim->nstages ? "stage" : "finished after",
            sim->stages[sim->stage < sim->nstages ? sim->stage : sim->nstages - 1].name);
    return GR_OK;
}

static int stage_begin(gr_sim *sim, gr_diag *d)
{
    gr_stage *st = &sim->stages[sim->stage];
    sim->stage_t0 = sim->time;
    sim->next_out = sim->time;   /* output instants count from each stage's start */
    int rc = sim->any_stage_walls ? gr_walls_apply_stage(sim, st->walls, d) : GR_OK;
    if (!rc && sim->p.n >= GR_SORT_MIN)   /* a settled packing is reordered once at the start */
        rc = gr_neigh_sort(&sim->nb, &sim->p, sim->chain.state_size, d);
    if (!rc && sim->check_every > 0 && sim->nwalls)   /* placed outside: caught at once */
        rc = gr_walls_escapes(sim, sim->step, d);
    /* forces are computed once per state: a second evaluation would advance the history
     * springs twice, and a resumed run would differ from an uninterrupted one */
    if (!rc && !sim->forces_valid)
        rc = gr_sim_compute_forces(sim, d);
    if (!rc && sim->stage == recorded_stage(sim) && !sim->rec)
        rc = gr_record_begin(sim, d);
    sim->begun = sim->stage + 1;
    schedule_checkpoints(sim);
    return rc;
}

/* a resumed run re-enters the stage it was saved in: the stage's wall parameters again,
 * but its clocks, output instants and forces come from the checkpoint */
static int stage_continue(gr_sim *sim, gr_diag *d)
{
    gr_stage *st = &sim->stages[sim->stage];
    int rc = sim->any_stage_walls ? gr_walls_apply_stage(sim, st->walls, d) : GR_OK;
    if (!rc && sim->stage == recorded_stage(sim) && !sim->rec) {
        rc = gr_record_begin(sim, d);
        if (!rc && sim->rec)
            fprintf(sim->log, "granite: note: the figures and report of stage '%s' cover the "
                    "part after the resume (t >= %g s); walls.csv and the frames are whole\n",
                    st->name, sim->time);
    }
    schedule_checkpoints(sim);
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
    gr_sim_layout_changed(sim);    /* candidates are particle indices, which just moved */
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
        size_t n = 0;
        for (size_t i = 0; i < p->n; i++)
            n += kill[i] = p->x[sim->dim - 1][i] > st->delete_above;
        int rc = gr_sim_remove(sim, kill, d);
        free(kill);
        if (!rc)
            rc = gr_neigh_build(&sim->nb, p, sim->chain.state_size, d);
        if (rc)
            return rc;
        fprintf(sim->log, "granite: stage '%s': deleted %zu particles above %g m, %zu remain\n",
                st->name, n, st->delete_above, p->n);
    }
    if (st->layers > 0)
        colour_layers(sim, st->layers);
    return GR_OK;
}

/* a stage ends at its duration, or early once the kinetic energy per particle is small */
static bool stage_time_up(const gr_sim *sim)
{
    const gr_stage *st = &sim->stages[sim->stage];
    return sim->time - sim->stage_t0 >= st->duration - 0.5 * sim->dt;
}

/* a stage that ends on kinetic energy tests it every 200 steps after its min_time */
static bool ke_test_due(const gr_sim *sim)
{
    const gr_stage *st = &sim->stages[sim->stage];
    return st->until_ke > 0 && sim->time - sim->stage_t0 >= st->min_time && sim->step % 200 == 0;
}

static bool stage_done(gr_sim *sim)
{
    if (stage_time_up(sim))
        return true;
    if (ke_test_due(sim) && sim->p.n)
        return gr_sim_kinetic_energy(sim) / (double)sim->p.n < sim->stages[sim->stage].until_ke;
    return false;
}

/* whether anything after the step just taken reads the particles: a caller's hook, an
 * output instant, a checkpoint (or a signal's), the stage's end test. Then the step's
 * deferred finish is done at once; otherwise the next step's first pass does it. */
static bool must_settle(const gr_sim *sim)
{
    return sim->opt.on_step || stop_requested(sim) || output_due(sim) || ckpt_due(sim) ||
           stage_time_up(sim) || ke_test_due(sim);
}

static double clock_s(clockid_t id)
{
    struct timespec ts;
    clock_gettime(id, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double now(void) { return clock_s(CLOCK_MONOTONIC); }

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
            "  %zu contacts  ETA %02d:%02d:%02d%s", sim->opt.progress == 2 ? "\r" : "", st->name,
            sim->time, sim->step, rate, rate * (double)sim->p.n, sim->ncontacts, (int)(eta / 3600),
            (int)fmod(eta / 60, 60), (int)fmod(eta, 60), sim->opt.progress == 2 && !final
            ? "   " : "\n");
    fflush(sim->log);
    *last = t;
    *last_step = sim->step;
}

int gr_sim_step(gr_sim *sim, long nsteps, gr_diag *d)
{
    /* the first half-kick needs the forces of the current state; a simulation stepped
     * without gr_sim_run has had no stage start to compute them */
    if (nsteps > 0 && !sim->forces_valid) {
        int rc = gr_sim_compute_forces(sim, d);
        if (rc)
            return rc;
    }
    gr_sim_settle(sim);
    sim->drift_bound = INFINITY;   /* the caller may have moved particles since */
    for (long k = 0; k < nsteps; k++) {
        int rc = one_step(sim, k + 1 < nsteps, d);
        if (rc)
            return rc;
    }
    return GR_OK;
}

int gr_sim_run(gr_sim *sim, gr_diag *d)
{
    sim->last_ckpt = sim->resumed ? sim->last_ckpt : -1;
    int rc = sim->step == 0 && !sim->resumed ? gr_cache_try_load(sim, d) : GR_OK;
    if (!rc)
        rc = gr_output_open(sim, d);
    for (; !rc && sim->stage < sim->nstages; sim->stage++) {
        bool cont = sim->resumed && sim->begun == sim->stage + 1;
        sim->resumed = false;
        if ((rc = cont ? stage_continue(sim, d) : stage_begin(sim, d)))
            break;
        sim->drift_bound = INFINITY;   /* loaded, generated or resumed: compare at once */
        double last = now();
        long last_step = sim->step;
        if (!rc && !cont)   /* a resumed stage wrote its first instant before it was saved */
            rc = output_now(sim, d);
        double loop0 = now(), cpu0 = clock_s(CLOCK_PROCESS_CPUTIME_ID);
        while (!rc && !stage_done(sim)) {
            sim->loop_psteps += (double)sim->p.n;
            rc = one_step(sim, true, d);
            if (!rc && must_settle(sim))
                gr_sim_settle(sim);
            if (!rc && sim->opt.on_step) {
                sim->opt.on_step(sim, sim->opt.user);
                sim->drift_bound = INFINITY;   /* the hook may have moved particles */
            }
            if (!rc && output_due(sim))
                rc = output_now(sim, d);
            if (!rc)
                rc = checkpoint_due(sim, d);
            progress(sim, &last, &last_step, false);
        }
        gr_sim_settle(sim);   /* the loop may have ended on an error after a deferred step */
        sim->loop_wall += now() - loop0;
        sim->loop_cpu += clock_s(CLOCK_PROCESS_CPUTIME_ID) - cpu0;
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
    if (!rc)   /* the finished state: a --resume of it has nothing left to do */
        rc = write_checkpoint(sim, d);
    if (rc)
        name_last_checkpoint(sim, d);
    return rc;
}

/* ---- accessors ------------------------------------------------------------------------- */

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

void gr_sim_neighbour_stats(const gr_sim *sim, long *builds, long *checks)
{
    *builds = (long)sim->nb.builds;
    *checks = sim->skin_checks;
}

void gr_sim_loop_time(const gr_sim *sim, double *wall, double *cpu, double *psteps)
{
    *wall = sim->loop_wall;
    *cpu = sim->loop_cpu;
    *psteps = sim->loop_psteps;
}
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
