/* Contacts: the core computes geometry and relative velocities, packs contacts into
 * structure-of-arrays batches, runs the plugin chain once per batch and scatters the forces
 * and torques. Particle pairs and particle-wall contacts share this path. */
#include "internal.h"

#include <math.h>
#include <string.h>

void gr_batch_bind(gr_batch_buf *bb, int dim)
{
    gr_contact_batch *b = &bb->b;
    memset(b, 0, sizeof *b);
    b->dim = dim;
    b->i = bb->i;
    b->j = bb->j;
    b->mi = bb->mi;
    b->mj = bb->mj;
    b->delta = bb->delta;
    b->vn = bb->vn;
    b->reff = bb->reff;
    b->meff = bb->meff;
    b->ieff = bb->ieff;
    b->fn = bb->fn;
    b->kn = bb->kn;
    for (int a = 0; a < 3; a++) {
        bool in_plane = a < dim;
        b->nrm[a] = in_plane ? bb->nrm[a] : NULL;
        b->vt[a] = in_plane ? bb->vt[a] : NULL;
        b->ft[a] = in_plane ? bb->ft[a] : NULL;
        /* angular vectors: only the out-of-plane axis exists in 2D */
        bool ang = dim == 3 || a == 2;
        b->wr[a] = ang ? bb->wr[a] : NULL;
        b->mr[a] = ang ? bb->mr[a] : NULL;
    }
}

static void zero_outputs(gr_batch_buf *bb, size_t n, int dim)
{
    memset(bb->fn, 0, n * sizeof(double));
    memset(bb->kn, 0, n * sizeof(double));
    for (int a = 0; a < 3; a++) {
        if (a < dim)
            memset(bb->ft[a], 0, n * sizeof(double));
        memset(bb->mr[a], 0, n * sizeof(double));
    }
}

static const char *slot_name[GR_SLOTS] = {"normal", "damping", "tangential", "rolling"};

int gr_batch_run(gr_sim *sim, gr_batch_buf *bb, const gr_chain *ch, size_t n, gr_diag *d)
{
    gr_contact_batch *b = &bb->b;
    size_t S = ch->state_size;
    b->n = n;
    b->dt = sim->dt;
    b->time = sim->time;
    zero_outputs(bb, n, sim->dim);
    for (size_t k = 0; k < n && S; k++)
        memcpy(bb->hist + k * S, bb->home[k], S);
    /* guard steps only (core/guards.c): inputs sane, and which slot made a non-finite value */
    if (sim->guard_now && gr_guard_inputs(sim, bb, n, d))
        return d->status;
    for (int s = 0; s < GR_SLOTS; s++) {
        const gr_slot *sl = &ch->slot[s];
        if (!sl->desc)
            continue;
        b->state = bb->hist + sl->state_offset;
        b->state_stride = S;
        int rc = sl->desc->compute(sl->self, b, d);
        if (rc)
            return gr_diag_prefix(d, "step %ld: %s '%s' (%s)", sim->step, slot_name[s],
                                  sl->desc->name, sl->file);
        if (sim->guard_now && gr_guard_outputs(sim, bb, sl, s, n, d))
            return d->status;
    }
    for (size_t k = 0; k < n && S; k++)
        memcpy(bb->home[k], bb->hist + k * S, S);
    return GR_OK;
}

/* n x v for the torque of a tangential force; 2D keeps only the z component */
static void apply_pairs(const gr_sim *sim, const gr_batch_buf *bb, size_t n, double *const *f,
                        double *const *t)
{
    const gr_particles *p = &sim->p;
    int dim = sim->dim;
    for (size_t k = 0; k < n; k++) {
        int32_t i = bb->i[k], j = bb->j[k];
        double F[3] = {0};
        for (int a = 0; a < dim; a++) {
            F[a] = bb->fn[k] * bb->nrm[a][k] + bb->ft[a][k];
            f[a][i] += F[a];
            f[a][j] -= F[a];
        }
        if (!p->rot)
            continue;
        const double nx = bb->nrm[0][k], ny = bb->nrm[1][k];
        const double fx = bb->ft[0][k], fy = bb->ft[1][k];
        if (dim == 2) {
            double c = nx * fy - ny * fx;
            t[2][i] += -bb->arm_i[k] * c + bb->mr[2][k];
            t[2][j] += -bb->arm_j[k] * c - bb->mr[2][k];
            continue;
        }
        const double nz = bb->nrm[2][k], fz = bb->ft[2][k];
        double c[3] = {ny * fz - nz * fy, nz * fx - nx * fz, nx * fy - ny * fx};
        for (int a = 0; a < 3; a++) {
            t[a][i] += -bb->arm_i[k] * c[a] + bb->mr[a][k];
            t[a][j] += -bb->arm_j[k] * c[a] - bb->mr[a][k];
        }
    }
}

/* Fill batch entry k for the pair (i, j) with unit normal n (j -> i) and overlap delta. */
static void fill_pair(const gr_sim *sim, gr_batch_buf *bb, size_t k, int32_t i, int32_t j,
                      const double *n, double delta)
{
    const gr_particles *p = &sim->p;
    int dim = sim->dim;
    uint32_t needs = sim->chain.needs;
    bb->i[k] = i;
    bb->j[k] = j;
    bb->mi[k] = p->mat[i];
    bb->mj[k] = p->mat[j];
    bb->delta[k] = delta;
    double ai = p->r[i] - 0.5 * delta, aj = p->r[j] - 0.5 * delta;
    bb->arm_i[k] = ai;
    bb->arm_j[k] = aj;
    bb->reff[k] = p->r[i] * p->r[j] / (p->r[i] + p->r[j]);
    bb->meff[k] = p->m[i] * p->m[j] / (p->m[i] + p->m[j]);
    double dv[3] = {0}, vn = 0;
    for (int a = 0; a < dim; a++) {
        bb->nrm[a][k] = n[a];
        dv[a] = p->v[a][i] - p->v[a][j];
        vn += dv[a] * n[a];
    }
    bb->vn[k] = vn;
    if (p->rot && (needs & GR_NEED_INERTIA))
        bb->ieff[k] = 1.0 / (p->inv_i[i] + p->inv_i[j]);
    if (dim == 2) {
        double s = p->rot ? ai * p->w[2][i] + aj * p->w[2][j] : 0;
        if (p->rot)
            bb->wr[2][k] = p->w[2][i] - p->w[2][j];
        /* v_rel = dv - s z x n = dv + s (n_y, -n_x) */
        double vx = dv[0] + s * n[1], vy = dv[1] - s * n[0];
        bb->vt[0][k] = vx - vn * n[0];
        bb->vt[1][k] = vy - vn * n[1];
        return;
    }
    double s[3] = {0};
    if (p->rot)
        for (int a = 0; a < 3; a++) {
            s[a] = ai * p->w[a][i] + aj * p->w[a][j];
            bb->wr[a][k] = p->w[a][i] - p->w[a][j];
        }
    double sxn[3] = {s[1] * n[2] - s[2] * n[1], s[2] * n[0] - s[0] * n[2],
                     s[0] * n[1] - s[1] * n[0]};
    for (int a = 0; a < 3; a++)
        bb->vt[a][k] = dv[a] - sxn[a] - vn * n[a];
}

typedef struct range_out {
    double *f[3], *t[3];      /* where this worker accumulates */
    size_t ncontact;
} range_out;

static int flush_pairs(gr_sim *sim, gr_batch_buf *bb, size_t n, range_out *o, gr_diag *d)
{
    if (!n)
        return GR_OK;
    int rc = gr_batch_run(sim, bb, &sim->chain, n, d);
    if (!rc)
        apply_pairs(sim, bb, n, o->f, o->t);
    return rc;
}

/* the pairs of rows [r0, r1): geometry, batches through the chain, forces into o */
static int pairs_range(gr_sim *sim, gr_batch_buf *bb, size_t r0, size_t r1, range_out *o,
                       gr_diag *d)
{
    const gr_particles *p = &sim->p;
    gr_neigh *nb = &sim->nb;
    size_t S = sim->chain.state_size, used = 0;
    const int dim = sim->dim;
    const double *restrict r = p->r;
    bb->wall = -1;
    for (size_t i = r0; i < r1; i++)
        for (size_t k = nb->start[i]; k < nb->start[i + 1]; k++) {
            int32_t j = nb->j[k];
            double dx[3] = {0}, r2 = 0, rs = r[i] + r[j];
            for (int a = 0; a < dim; a++) {
                dx[a] = p->x[a][i] - p->x[a][j];
                r2 += dx[a] * dx[a];
            }
            if (r2 >= rs * rs) {
                if (nb->touch[k] && S)
                    memset(nb->hist + k * S, 0, S);   /* contact ended: history forgotten */
                nb->touch[k] = 0;
                continue;
            }
            nb->touch[k] = 1;
            double dist = sqrt(r2), inv = dist > 0 ? 1.0 / dist : 0;
            double n[3] = {dx[0] * inv, dx[1] * inv, dx[2] * inv};
            if (dist == 0)
                n[dim - 1] = 1;   /* coincident centres: push apart along "up" */
            fill_pair(sim, bb, used, (int32_t)i, j, n, rs - dist);
            bb->home[used++] = nb->hist + k * S;
            o->ncontact++;
            if (used == GR_BATCH) {
                int rc = flush_pairs(sim, bb, used, o, d);
                if (rc)
                    return rc;
                used = 0;
            }
        }
    return flush_pairs(sim, bb, used, o, d);
}

/* first row of worker w's share, so every worker gets about the same number of pairs */
static size_t split_row(const gr_neigh *nb, int w, int nw)
{
    size_t target = nb->npairs * (size_t)w / (size_t)nw, lo = 0, hi = nb->nrows;
    while (lo < hi) {
        size_t mid = (lo + hi) / 2;
        if (nb->start[mid] < target)
            lo = mid + 1;
        else
            hi = mid;
    }
    return lo;
}

static void own_targets(gr_sim *sim, range_out *o)
{
    gr_particles *p = &sim->p;
    for (int a = 0; a < 3; a++) {
        o->f[a] = a < sim->dim ? p->f[a] : NULL;
        o->t[a] = p->rot && (sim->dim == 3 || a == 2) ? p->t[a] : NULL;
    }
}

/* Workers after the first accumulate into private arrays, added in worker order, so a
 * fixed thread count gives bit-identical results run after run. */
typedef struct par_job {
    gr_sim *sim;
    int nw;
    range_out out[GR_MAX_THREADS];
    gr_diag dg[GR_MAX_THREADS];
    int rc[GR_MAX_THREADS];
} par_job;

static void targets_of(gr_sim *sim, int w, range_out *o)
{
    gr_particles *p = &sim->p;
    memset(o, 0, sizeof *o);
    if (w == 0) {
        own_targets(sim, o);
        return;
    }
    for (int a = 0; a < 3; a++) {
        o->f[a] = a < sim->dim ? sim->wf[w][a] : NULL;
        o->t[a] = p->rot && (sim->dim == 3 || a == 2) ? sim->wt[w][a] : NULL;
        if (o->f[a])
            memset(o->f[a], 0, p->n * sizeof(double));
        if (o->t[a])
            memset(o->t[a], 0, p->n * sizeof(double));
    }
}

static void pair_job(void *arg, int w)
{
    par_job *j = arg;
    gr_sim *sim = j->sim;
    targets_of(sim, w, &j->out[w]);
    j->dg[w].status = 0;
    j->dg[w].msg[0] = 0;
    j->rc[w] = pairs_range(sim, sim->wbb[w], split_row(&sim->nb, w, j->nw),
                           split_row(&sim->nb, w + 1, j->nw), &j->out[w], &j->dg[w]);
}

/* each worker adds a slice of particles; the workers' arrays in fixed order */
static void reduce_job(void *arg, int w)
{
    par_job *j = arg;
    size_t n = j->sim->p.n, lo = n * (size_t)w / (size_t)j->nw;
    size_t hi = n * (size_t)(w + 1) / (size_t)j->nw;
    range_out *o0 = &j->out[0];
    for (int q = 1; q < j->nw; q++)
        for (int a = 0; a < 3; a++) {
            double *restrict f = o0->f[a], *restrict t = o0->t[a];
            const double *restrict fq = j->out[q].f[a], *restrict tq = j->out[q].t[a];
            for (size_t i = lo; f && i < hi; i++)
                f[i] += fq[i];
            for (size_t i = lo; t && i < hi; i++)
                t[i] += tq[i];
        }
}

size_t gr_pair_job_size(void) { return sizeof(par_job); }

static int pairs_parallel(gr_sim *sim, gr_diag *d)
{
    if (gr_workers_reserve(sim, sim->p.n))
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory for %d threads", sim->nthreads);
    par_job *j = sim->job;
    j->sim = sim;
    j->nw = sim->nthreads;
    gr_pool_run(sim->pool, pair_job, j);
    gr_pool_run(sim->pool, reduce_job, j);
    sim->ncontacts = 0;
    int rc = GR_OK;
    for (int w = 0; w < j->nw; w++) {
        sim->ncontacts += j->out[w].ncontact;
        if (j->rc[w] && !rc) {
            rc = j->rc[w];
            *d = j->dg[w];
        }
    }
    return rc;
}

int gr_pairs_compute(gr_sim *sim, gr_diag *d)
{
    if (sim->pool && sim->nb.npairs > 4096)
        return pairs_parallel(sim, d);
    range_out o = {0};
    own_targets(sim, &o);
    int rc = pairs_range(sim, sim->bb, 0, sim->nb.nrows, &o, d);
    sim->ncontacts = o.ncontact;
    return rc;
}
