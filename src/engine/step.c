/* Time stepping: velocity Verlet (or symplectic Euler) for translation and spin, and the
 * per-particle passes around the force pass. Only the work a scene needs is done: no spin
 * update without rotation, no gravity term without gravity, no wall pass without walls. */
#include "engine/internal.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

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
    sim->near_bound = INFINITY;   /* called outside the steps: positions may be new */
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

/* the first pass over particles [lo, hi); raises *v2max and *xmax to the range's largest.
 * Built for AVX-512/AVX2/baseline (GR_SIMD_CLONES): the walk streams every particle array,
 * 5 % of the 3D column's step in the baseline copy */
GR_SIMD_CLONES static void advance_range(gr_sim *sim, const step_job *j, size_t lo, size_t hi,
                                         double *v2max, double *xmax)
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
    sim->near_bound += grow;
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
    rc = gr_contact_forces(sim, verlet ? 0.5 * dt : 0, defer && !sim->guard.now, d);
    sim->forces_valid = rc == GR_OK;
    if (rc)
        return rc;
    sim->step++;
    return sim->guard.now ? gr_guard_state(sim, true, d) : GR_OK;
}

/* a guard step (src/engine/guards.c) checks every batch of its force pass and every particle */
static int one_step(gr_sim *sim, bool defer, gr_diag *d)
{
    sim->guard.now = sim->guard.every > 0 && (sim->step + 1) % sim->guard.every == 0;
    int rc = step_body(sim, defer, d);
    sim->guard.now = false;
    return rc;
}

/* ---- what the stage loop and callers step with ---------------------------------------- */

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
    sim->drift_bound = sim->near_bound = INFINITY;   /* the caller may have moved them */
    for (long k = 0; k < nsteps; k++) {
        int rc = one_step(sim, k + 1 < nsteps, d);
        if (rc)
            return rc;
    }
    return GR_OK;
}

int gr_sim_step_deferred(gr_sim *sim, gr_diag *d)
{
    return one_step(sim, true, d);
}

void gr_sim_positions_changed(gr_sim *sim)
{
    sim->drift_bound = sim->near_bound = INFINITY;
}

/* forces are computed once per state: a second evaluation would advance the history springs
 * twice, and a resumed run would differ from an uninterrupted one */
int gr_sim_ensure_forces(gr_sim *sim, gr_diag *d)
{
    return sim->forces_valid ? GR_OK : gr_sim_compute_forces(sim, d);
}

int gr_sim_reorder(gr_sim *sim, gr_diag *d)
{
    if (sim->p.n < GR_SORT_MIN)
        return GR_OK;
    return gr_neigh_sort(&sim->nb, &sim->p, sim->chain.state_size, d);
}

/* particles placed or carried outside a wall are caught at once, not check_every later */
int gr_sim_check_escapes(gr_sim *sim, gr_diag *d)
{
    if (sim->check_every <= 0 || !sim->nwalls)
        return GR_OK;
    return gr_walls_escapes(sim, sim->step, d);
}
