/* The state a run starts from, checked before its first step. The guards (guards.c) run
 * every guards.check_every steps, so a scene that starts broken (grains overlapping by half
 * a radius, two grains at one centre, a grain behind a wall, a grain that crosses the
 * neighbour skin in one step) used to run for a hundred steps, blow grains out of the box
 * and sometimes end with exit 0. Here each is an input error naming the particles (and the
 * wall), found once over the first neighbour list (every pair within the skin is in it).
 * The scene layer adds where each particle came from (a CSV file and line). */
#include "internal.h"

#include <math.h>
#include <string.h>

static void at(const gr_sim *sim, size_t i, char *buf, size_t n)
{
    const gr_particles *p = &sim->p;
    if (sim->dim == 2)
        snprintf(buf, n, "(%.6g, %.6g)", p->x[0][i], p->x[1][i]);
    else
        snprintf(buf, n, "(%.6g, %.6g, %.6g)", p->x[0][i], p->x[1][i], p->x[2][i]);
}

/* positions and velocities finite and radii sane: what the later checks rely on */
static int check_values(const gr_sim *sim, gr_initial_fault *f, gr_diag *d)
{
    const gr_particles *p = &sim->p;
    for (size_t i = 0; i < p->n; i++) {
        bool ok = isfinite(p->r[i]) && p->r[i] > 0 && p->m[i] > 0 && isfinite(p->inv_m[i]);
        for (int a = 0; a < sim->dim; a++)
            ok &= isfinite(p->x[a][i]) && isfinite(p->v[a][i]);
        if (ok)
            continue;
        f->id[0] = p->id[i];
        return gr_diag_set(d, GR_ERR_INVALID, "particle %d has a non-finite position or "
                           "velocity, or a radius or mass no step can use (r = %g m, m = %g kg)",
                           p->id[i], p->r[i], p->m[i]);
    }
    return GR_OK;
}

static int check_pair(const gr_sim *sim, size_t i, size_t j, double limit, gr_initial_fault *f,
                      gr_diag *d)
{
    const gr_particles *p = &sim->p;
    double r2 = 0;
    for (int a = 0; a < sim->dim; a++)
        r2 += (p->x[a][i] - p->x[a][j]) * (p->x[a][i] - p->x[a][j]);
    double dist = sqrt(r2), rmin = fmin(p->r[i], p->r[j]);
    double overlap = p->r[i] + p->r[j] - dist;
    if (dist > 1e-9 * rmin && overlap <= limit * rmin)
        return GR_OK;
    char c[120];
    at(sim, i, c, sizeof c);
    f->id[0] = p->id[i] < p->id[j] ? p->id[i] : p->id[j];
    f->id[1] = p->id[i] < p->id[j] ? p->id[j] : p->id[i];
    if (dist <= 1e-9 * rmin)
        return gr_diag_set(d, GR_ERR_INVALID, "particles %d and %d have the same centre %s (a "
                           "particle listed twice?)", f->id[0], f->id[1], c);
    return gr_diag_set(d, GR_ERR_INVALID, "particles %d and %d overlap by %.3g of the smaller "
                       "radius (%g m; limit checks.max_overlap = %g): no step starts from "
                       "that, the contact force would blow them apart", f->id[0], f->id[1],
                       overlap / rmin, overlap, limit);
}

/* every pair in the first neighbour list (within r_i + r_j + skin, so every touching one) */
static int check_pairs(const gr_sim *sim, double limit, gr_initial_fault *f, gr_diag *d)
{
    const gr_neigh *nb = &sim->nb;
    for (size_t i = 0; i < nb->nrows && i < sim->p.n; i++)
        for (size_t k = nb->start[i]; k < nb->start[i + 1]; k++) {
            int rc = check_pair(sim, i, (size_t)nb->j[k], limit, f, d);
            if (rc)
                return rc;
        }
    return GR_OK;
}

static int check_walls(const gr_sim *sim, gr_initial_fault *f, gr_diag *d)
{
    const gr_particles *p = &sim->p;
    for (size_t i = 0; i < p->n; i++) {
        double x[3] = {p->x[0][i], p->x[1][i], sim->dim == 3 ? p->x[2][i] : 0.0};
        for (int w = 0; w < sim->nwalls; w++) {
            const gr_wall *wl = &sim->walls[w];
            if (!wl->ops->outside || wl->ops->outside(wl->slot.self, x, p->r[i]) != 1)
                continue;
            char c[120];
            at(sim, i, c, sizeof c);
            f->id[0] = p->id[i];
            f->wall = w;
            return gr_diag_set(d, GR_ERR_INVALID, "particle %d at %s is outside wall '%s' "
                               "before the first step", p->id[i], c, wl->name);
        }
    }
    return GR_OK;
}

/* a grain that moves more than the skin in one step can pass a neighbour the list never
 * held; more than guards.max_travel of its radius trips the travel guard later anyway */
static int check_speeds(const gr_sim *sim, gr_initial_fault *f, gr_diag *d)
{
    const gr_particles *p = &sim->p;
    for (size_t i = 0; i < p->n; i++) {
        double v2 = 0;
        for (int a = 0; a < sim->dim; a++)
            v2 += p->v[a][i] * p->v[a][i];
        double step = sqrt(v2) * sim->dt;
        bool skin = step > sim->nb.skin;
        bool travel = sim->guard.every > 0 && step > sim->guard.max_travel * p->r[i];
        if (!skin && !travel)
            continue;
        f->id[0] = p->id[i];
        return gr_diag_set(d, GR_ERR_INVALID, "particle %d starts at %g m/s: %g m per step (time "
                           "step %g s), more than %s (%g m)", p->id[i], sqrt(v2), step, sim->dt,
                           skin ? "the neighbour skin" : "guards.max_travel of its radius",
                           skin ? sim->nb.skin : sim->guard.max_travel * p->r[i]);
    }
    return GR_OK;
}

int gr_sim_check_initial(const gr_sim *sim, const gr_initial_limits *lim, gr_initial_fault *f,
                         gr_diag *d)
{
    *f = (gr_initial_fault){.id = {-1, -1}, .wall = -1};
    int rc = check_values(sim, f, d);
    if (!rc)
        rc = check_pairs(sim, lim->max_overlap, f, d);
    if (!rc)
        rc = check_walls(sim, f, d);
    if (!rc)
        rc = check_speeds(sim, f, d);
    return rc;
}
