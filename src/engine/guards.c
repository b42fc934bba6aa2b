/* Numerical guards: a run that has gone wrong stops with a diagnostic naming the particle or
 * contact, the step and, for a non-finite force, the plugin that produced it, instead of
 * running on and writing garbage (or a checkpoint of garbage).
 *
 * The settings come from the scenario's guards group (src/scene/build.c).
 * Every guards.check_every steps (default 100; 0 turns the guards off) the force pass of that
 * step checks every batch (inputs: finite geometry, overlap at most max_overlap of the smaller
 * radius; outputs of each slot: finite), and after the step every particle is checked:
 * finite position, velocity and spin, and at most max_travel of its radius per step (a
 * speed no stable explicit step produces). With max_ke_jump > 0 the kinetic energy may not
 * grow over one interval by more than that factor of what it had plus the gravitational
 * energy released plus ke_floor (default M |g| r_max: belts, and elastic energy set free,
 * are not measured, so growth below that scale is not judged). See docs/stability.md. */
#include "engine/internal.h"

#include <math.h>
#include <string.h>

/* "particles 3 and 17" or "particle 3 and wall 'AB'" */
static void who(const gr_sim *sim, const gr_batch_buf *bb, size_t k, char *buf, size_t n)
{
    const gr_particles *p = &sim->p;
    int32_t i = bb->i[k], j = bb->j[k];
    if (j >= 0)
        snprintf(buf, n, "particles %d and %d", p->id[i], p->id[j]);
    else
        snprintf(buf, n, "particle %d and wall '%s'", p->id[i], sim->walls[-1 - j].name);
}

int gr_guard_inputs(const gr_sim *sim, const gr_batch_buf *bb, size_t n, gr_diag *d)
{
    const gr_particles *p = &sim->p;
    char c[200];
    for (size_t k = 0; k < n; k++) {
        bool ok = isfinite(bb->delta[k]) && isfinite(bb->vn[k]);
        for (int a = 0; a < sim->dim; a++)
            ok &= isfinite(bb->nrm[a][k]) != 0;
        int32_t i = bb->i[k], j = bb->j[k];
        if (!ok) {
            who(sim, bb, k, c, sizeof c);
            return gr_diag_set(d, GR_ERR_NUMERIC, "step %ld (t = %g s): guard: the contact of "
                               "%s has a non-finite overlap, normal or velocity: the particle "
                               "state was already non-finite before this step's forces",
                               sim->step + 1, sim->time, c);
        }
        double r = j >= 0 ? fmin(p->r[i], p->r[j]) : p->r[i];
        if (bb->delta[k] > sim->guard.max_overlap * r) {
            who(sim, bb, k, c, sizeof c);
            return gr_diag_set(d, GR_ERR_NUMERIC, "step %ld (t = %g s): guard: the contact of "
                               "%s overlaps by %.3g of the smaller radius (%g m; limit "
                               "guards.max_overlap = %g): the time step is too large or the "
                               "stiffness too low for this impact", sim->step + 1, sim->time,
                               c, bb->delta[k] / r, bb->delta[k], sim->guard.max_overlap);
        }
    }
    return GR_OK;
}

static const char *bad_output(const gr_sim *sim, const gr_batch_buf *bb, size_t k, double *v)
{
    if (!isfinite(*v = bb->fn[k]))
        return "normal force fn";
    if (!isfinite(*v = bb->kn[k]))
        return "stiffness kn";
    for (int a = 0; a < sim->dim; a++)
        if (!isfinite(*v = bb->ft[a][k]))
            return "tangential force ft";
    for (int a = sim->dim == 2 ? 2 : 0; a < 3; a++)
        if (!isfinite(*v = bb->mr[a][k]))
            return "rolling torque mr";
    return NULL;
}

int gr_guard_outputs(const gr_sim *sim, const gr_batch_buf *bb, const gr_slot *sl, int slot,
                     size_t n, gr_diag *d)
{
    char c[200];
    for (size_t k = 0; k < n; k++) {
        double v;
        const char *what = bad_output(sim, bb, k, &v);
        if (!what)
            continue;
        who(sim, bb, k, c, sizeof c);
        return gr_diag_set(d, GR_ERR_NUMERIC, "step %ld (t = %g s): guard: %s law '%s' (%s) "
                           "returned a non-finite %s (%g) for the contact of %s, from finite "
                           "inputs (overlap %g m, normal velocity %g m/s)", sim->step + 1,
                           sim->time, gr_slot_name(slot), sl->desc->name, sl->file, what, v, c,
                           bb->delta[k], bb->vn[k]);
    }
    return GR_OK;
}

static int check_particle(const gr_sim *sim, size_t i, bool full, gr_diag *d)
{
    const gr_particles *p = &sim->p;
    double v2 = 0;
    bool xok = true, vok = true, wok = true;
    for (int a = 0; a < sim->dim; a++) {
        xok &= isfinite(p->x[a][i]) != 0;
        vok &= isfinite(p->v[a][i]) != 0;
        v2 += p->v[a][i] * p->v[a][i];
    }
    for (int a = sim->dim == 2 ? 2 : 0; p->rot && a < 3; a++)
        wok &= isfinite(p->w[a][i]) != 0;
    if (!xok || !vok || !wok)
        return gr_diag_set(d, GR_ERR_NUMERIC, "step %ld (t = %g s): guard: particle %d has a "
                           "non-finite %s (the last clean check was at step %ld; "
                           "guards.check_every = 1 names the contact and plugin that made it)",
                           sim->step, sim->time, p->id[i], !xok ? "position" : !vok ?
                           "velocity" : "spin", sim->guard.step);
    double travel = sqrt(v2) * sim->dt / p->r[i];
    if (full && travel > sim->guard.max_travel)
        return gr_diag_set(d, GR_ERR_NUMERIC, "step %ld (t = %g s): guard: particle %d moves "
                           "%.3g of its radius per step (speed %g m/s; limit guards.max_travel "
                           "= %g): the time step is too large for this speed, or energy is being "
                           "created", sim->step, sim->time, p->id[i], travel, sqrt(v2),
                           sim->guard.max_travel);
    return GR_OK;
}

static int check_energy(gr_sim *sim, gr_diag *d)
{
    const gr_particles *p = &sim->p;
    if (sim->guard.floor < 0) {   /* M |g| r_max: the energy of lifting the scene a radius */
        double m = 0, rmax = 0, g = 0;
        for (size_t i = 0; i < p->n; i++) {
            m += p->m[i];
            rmax = fmax(rmax, p->r[i]);
        }
        for (int a = 0; a < sim->dim; a++)
            g += sim->gravity[a] * sim->gravity[a];
        sim->guard.floor = m * sqrt(g) * rmax;
    }
    double ke = gr_sim_kinetic_energy(sim), pe = gr_sim_potential_energy(sim);
    if (sim->guard.have) {
        double budget = sim->guard.ke + fmax(0, sim->guard.pe - pe) + sim->guard.floor;
        if (ke > sim->guard.max_ke_jump * budget)
            return gr_diag_set(d, GR_ERR_NUMERIC, "step %ld (t = %g s): guard: kinetic energy "
                               "%g J is %.3g times what the interval since step %ld allows (%g J "
                               "kinetic + %g J released by gravity + %g J floor; limit "
                               "guards.max_ke_jump = %g)", sim->step, sim->time, ke,
                               ke / budget, sim->guard.step, sim->guard.ke,
                               fmax(0, sim->guard.pe - pe), sim->guard.floor, sim->guard.max_ke_jump);
    }
    sim->guard.ke = ke;
    sim->guard.pe = pe;
    sim->guard.have = true;
    return GR_OK;
}

/* full: the scheduled check (guard_now), with speeds and energy; otherwise finiteness
 * only */
int gr_guard_state(gr_sim *sim, bool full, gr_diag *d)
{
    if (sim->guard.every <= 0)
        return GR_OK;
    for (size_t i = 0; i < sim->p.n; i++) {
        int rc = check_particle(sim, i, full, d);
        if (rc)
            return rc;
    }
    if (full && sim->guard.max_ke_jump > 0) {
        int rc = check_energy(sim, d);
        if (rc)
            return rc;
    }
    if (full)
        sim->guard.step = sim->step;
    return GR_OK;
}

/* the pairs of the neighbour list within guards.max_overlap of the smaller radius */
static int check_overlaps(const gr_sim *sim, gr_diag *d)
{
    const gr_particles *p = &sim->p;
    const gr_neigh *nb = &sim->nb;
    for (size_t i = 0; i < nb->nrows && i < p->n; i++)
        for (size_t k = nb->start[i]; k < nb->start[i + 1]; k++) {
            size_t j = (size_t)nb->j[k];
            double r2 = 0, rmin = fmin(p->r[i], p->r[j]);
            for (int a = 0; a < sim->dim; a++)
                r2 += (p->x[a][i] - p->x[a][j]) * (p->x[a][i] - p->x[a][j]);
            double delta = p->r[i] + p->r[j] - sqrt(r2);
            if (delta <= sim->guard.max_overlap * rmin)
                continue;
            return gr_diag_set(d, GR_ERR_NUMERIC, "step %ld (t = %g s): guard: particles %d and "
                               "%d overlap by %.3g of the smaller radius (%g m; limit "
                               "guards.max_overlap = %g): the time step is too large or the "
                               "stiffness too low for this impact", sim->step, sim->time,
                               p->id[i] < p->id[j] ? p->id[i] : p->id[j],
                               p->id[i] < p->id[j] ? p->id[j] : p->id[i], delta / rmin, delta,
                               sim->guard.max_overlap);
        }
    return GR_OK;
}

static int check_wall_totals(const gr_sim *sim, gr_diag *d)
{
    for (int w = 0; w < sim->nwalls; w++) {
        const gr_wall_stats *st = &sim->walls[w].stats;
        bool ok = isfinite(st->fn) && isfinite(st->ft) && isfinite(st->torque) &&
                  isfinite(st->sigma_n) && isfinite(st->tau) && isfinite(st->height);
        for (int a = 0; a < 3; a++)
            ok &= isfinite(st->force[a]) != 0;
        if (!ok)
            return gr_diag_set(d, GR_ERR_NUMERIC, "step %ld (t = %g s): guard: the totals of "
                               "wall '%s' are not finite (fn %g N, ft %g N)", sim->step,
                               sim->time, sim->walls[w].name, st->fn, st->ft);
    }
    return GR_OK;
}

/* Before anything is written: the scheduled guards run every check_every steps, so the
 * state at an output instant or a checkpoint may have gone bad since the last one (NaN,
 * 1e185 N rows in walls.csv and a "good" checkpoint already blown up, with --force and a
 * huge step). Reads only: no energy interval, no guard step, so writing changes nothing
 * the scheduled guards see. */
int gr_sim_check_output(const gr_sim *sim, gr_diag *d)
{
    if (sim->guard.every <= 0)
        return GR_OK;
    for (size_t i = 0; i < sim->p.n; i++) {
        int rc = check_particle(sim, i, true, d);
        if (rc)
            return rc;
    }
    int rc = check_overlaps(sim, d);
    return rc ? rc : check_wall_totals(sim, d);
}
