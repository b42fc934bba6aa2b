/* Contacts: the core computes geometry and relative velocities, packs contacts into
 * structure-of-arrays batches, runs the plugin chain once per batch and scatters the forces
 * and torques. Particle pairs and particle-wall contacts share this path.
 *
 * The pair path is the hot loop of a run, in three passes per batch of 256 contacts (see
 * docs/performance.md for what each change measured): a scan of the neighbour list that
 * keeps touching pairs without branching on the test; the geometry, a straight loop with
 * literal flags that GCC vectorises; then history in, the chain, history out, and the
 * scatter of forces. */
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
    if (S)
        gr_hist_gather(bb, n, S);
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
    if (S)
        gr_hist_scatter(bb, n, S);
    return GR_OK;
}

/* Contact history moves between the pair list and the batch a word at a time: state sizes
 * are multiples of 8 bytes, and a call to memcpy per contact cost more than the copy. */
static inline void copy_words(unsigned char *dst, const unsigned char *src, size_t S)
{
    for (size_t w = 0; w < S; w += 8)
        memcpy(dst + w, src + w, 8);
}

void gr_hist_gather(gr_batch_buf *bb, size_t n, size_t S)
{
    for (size_t k = 0; k < n; k++)
        copy_words(bb->hist + k * S, bb->home[k], S);
}

void gr_hist_scatter(const gr_batch_buf *bb, size_t n, size_t S)
{
    for (size_t k = 0; k < n; k++)
        copy_words(bb->home[k], bb->hist + k * S, S);
}

/* Forces and torques of n pair contacts into f and t: i gets F and j -F; the torque of the
 * tangential force is -arm (n x ft). 2D keeps only its z component. */
static void apply_pairs2(const gr_batch_buf *bb, size_t n, bool rot, double *const *f,
                         double *const *t)
{
    double *restrict fx = f[0], *restrict fy = f[1], *restrict tz = rot ? t[2] : NULL;
    for (size_t k = 0; k < n; k++) {
        int32_t i = bb->i[k], j = bb->j[k];
        double nx = bb->nrm[0][k], ny = bb->nrm[1][k];
        double ftx = bb->ft[0][k], fty = bb->ft[1][k];
        double Fx = bb->fn[k] * nx + ftx, Fy = bb->fn[k] * ny + fty;
        fx[i] += Fx;
        fy[i] += Fy;
        fx[j] -= Fx;
        fy[j] -= Fy;
        if (tz) {
            double c = nx * fty - ny * ftx, mr = bb->mr[2][k];
            tz[i] += -bb->arm_i[k] * c + mr;
            tz[j] += -bb->arm_j[k] * c - mr;
        }
    }
}

static void apply_pairs3(const gr_batch_buf *bb, size_t n, bool rot, double *const *f,
                         double *const *t)
{
    for (size_t k = 0; k < n; k++) {
        int32_t i = bb->i[k], j = bb->j[k];
        double F[3];
        for (int a = 0; a < 3; a++) {
            F[a] = bb->fn[k] * bb->nrm[a][k] + bb->ft[a][k];
            f[a][i] += F[a];
            f[a][j] -= F[a];
        }
        if (!rot)
            continue;
        double c[3];
        gr_cross(c, (double[3]){bb->nrm[0][k], bb->nrm[1][k], bb->nrm[2][k]},
                 (double[3]){bb->ft[0][k], bb->ft[1][k], bb->ft[2][k]});
        for (int a = 0; a < 3; a++) {
            t[a][i] += -bb->arm_i[k] * c[a] + bb->mr[a][k];
            t[a][j] += -bb->arm_j[k] * c[a] - bb->mr[a][k];
        }
    }
}

/* Geometry of the n pairs (bb->i, bb->j) of a 2D batch: unit normal j -> i, overlap,
 * lever arms, effective radius and mass, and relative velocities. Branch-free (selects
 * only) so that the compiler can vectorise it. 'rot' and 'vt' are literals at the call
 * sites, so each variant folds its tests away. */
__attribute__((always_inline)) static inline void geom2(const gr_particles *p,
                                                       gr_batch_buf *restrict bb, size_t n, bool rot,
                         bool vt, bool inertia)
{
    const double *restrict x = p->x[0], *restrict y = p->x[1];
    const double *restrict vx = p->v[0], *restrict vy = p->v[1];
    const double *restrict r = p->r, *restrict m = p->m;
    const double *restrict w = rot ? p->w[2] : NULL, *restrict ii = p->inv_i;
    const int32_t *restrict mat = p->mat;
    for (size_t k = 0; k < n; k++) {
        int32_t i = bb->i[k], j = bb->j[k];
        double dx = x[i] - x[j], dy = y[i] - y[j];
        double dist = sqrt(dx * dx + dy * dy);
        double inv = 1.0 / (dist > 0 ? dist : 1.0);
        /* coincident centres: push apart along "up" */
        double nx = dist > 0 ? dx * inv : 0.0, ny = dist > 0 ? dy * inv : 1.0;
        double ri = r[i], rj = r[j], delta = ri + rj - dist;
        double ai = ri - 0.5 * delta, aj = rj - 0.5 * delta;
        bb->mi[k] = mat[i];
        bb->mj[k] = mat[j];
        bb->nrm[0][k] = nx;
        bb->nrm[1][k] = ny;
        bb->delta[k] = delta;
        bb->arm_i[k] = ai;
        bb->arm_j[k] = aj;
        bb->reff[k] = ri * rj / (ri + rj);
        bb->meff[k] = m[i] * m[j] / (m[i] + m[j]);
        double dvx = vx[i] - vx[j], dvy = vy[i] - vy[j];
        double vn = dvx * nx + dvy * ny;
        bb->vn[k] = vn;
        if (inertia)
            bb->ieff[k] = 1.0 / (ii[i] + ii[j]);
        double s = 0;
        if (rot) {
            s = ai * w[i] + aj * w[j];
            bb->wr[2][k] = w[i] - w[j];
        }
        if (vt) {   /* v_rel = dv - s z x n = dv + s (n_y, -n_x), minus its normal part */
            bb->vt[0][k] = dvx + s * ny - vn * nx;
            bb->vt[1][k] = dvy - s * nx - vn * ny;
        }
    }
}

static void geom2_any(const gr_sim *sim, gr_batch_buf *bb, size_t n)
{
    const gr_particles *p = &sim->p;
    uint32_t needs = sim->chain.needs;
    bool vt = needs & GR_NEED_VT, inertia = p->rot && (needs & GR_NEED_INERTIA);
    /* every combination with literal flags, so each copy is a straight vectorisable loop */
    switch ((p->rot ? 4 : 0) | (vt ? 2 : 0) | (inertia ? 1 : 0)) {
    case 7: geom2(p, bb, n, true, true, true); break;
    case 6: geom2(p, bb, n, true, true, false); break;
    case 5: geom2(p, bb, n, true, false, true); break;
    case 4: geom2(p, bb, n, true, false, false); break;
    case 2: geom2(p, bb, n, false, true, false); break;
    default: geom2(p, bb, n, false, false, false); break;
    }
}

/* 3D: the same quantities with a 3-component spin */
static void geom3(const gr_sim *sim, gr_batch_buf *bb, size_t n)
{
    const gr_particles *p = &sim->p;
    uint32_t needs = sim->chain.needs;
    for (size_t k = 0; k < n; k++) {
        int32_t i = bb->i[k], j = bb->j[k];
        double dx[3], r2 = 0;
        for (int a = 0; a < 3; a++) {
            dx[a] = p->x[a][i] - p->x[a][j];
            r2 += dx[a] * dx[a];
        }
        double dist = sqrt(r2), inv = dist > 0 ? 1.0 / dist : 0;
        double nv[3] = {dx[0] * inv, dx[1] * inv, dx[2] * inv};
        if (dist == 0)
            nv[2] = 1;
        double delta = p->r[i] + p->r[j] - dist;
        double ai = p->r[i] - 0.5 * delta, aj = p->r[j] - 0.5 * delta;
        bb->mi[k] = p->mat[i];
        bb->mj[k] = p->mat[j];
        bb->delta[k] = delta;
        bb->arm_i[k] = ai;
        bb->arm_j[k] = aj;
        bb->reff[k] = p->r[i] * p->r[j] / (p->r[i] + p->r[j]);
        bb->meff[k] = p->m[i] * p->m[j] / (p->m[i] + p->m[j]);
        double dv[3], vn = 0, s[3] = {0};
        for (int a = 0; a < 3; a++) {
            bb->nrm[a][k] = nv[a];
            dv[a] = p->v[a][i] - p->v[a][j];
            vn += dv[a] * nv[a];
        }
        bb->vn[k] = vn;
        if (p->rot && (needs & GR_NEED_INERTIA))
            bb->ieff[k] = 1.0 / (p->inv_i[i] + p->inv_i[j]);
        if (p->rot)
            for (int a = 0; a < 3; a++) {
                s[a] = ai * p->w[a][i] + aj * p->w[a][j];
                bb->wr[a][k] = p->w[a][i] - p->w[a][j];
            }
        if (!(needs & GR_NEED_VT))
            continue;
        double sxn[3];
        gr_cross(sxn, s, nv);
        for (int a = 0; a < 3; a++)
            bb->vt[a][k] = dv[a] - sxn[a] - vn * nv[a];
    }
}

typedef struct range_out {
    double *f[3], *t[3];      /* where this worker accumulates */
    size_t ncontact;
} range_out;

/* kept out of line: inlined, it crowded the scan loop's registers */
__attribute__((noinline)) static int flush_pairs(gr_sim *sim, gr_batch_buf *bb, size_t n, range_out *o, gr_diag *d)
{
    if (!n)
        return GR_OK;
    if (sim->dim == 2)
        geom2_any(sim, bb, n);
    else
        geom3(sim, bb, n);
    int rc = gr_batch_run(sim, bb, &sim->chain, n, d);
    if (rc)
        return rc;
    if (sim->dim == 2)
        apply_pairs2(bb, n, sim->p.rot, o->f, o->t);
    else
        apply_pairs3(bb, n, sim->p.rot, o->f, o->t);
    return GR_OK;
}

__attribute__((always_inline)) static inline int
scan_rows(gr_sim *sim, gr_batch_buf *bb, size_t r0, size_t r1, range_out *o, gr_diag *d,
          const bool d3)
{
    const gr_particles *p = &sim->p;
    gr_neigh *nb = &sim->nb;
    const size_t S = sim->chain.state_size;
    const double *restrict x = p->x[0], *restrict y = p->x[1], *restrict z = p->x[2];
    const double *restrict r = p->r;
    const int32_t *restrict nj = nb->j;
    const size_t *restrict start = nb->start;
    unsigned char *restrict touch = nb->touch, *hist = nb->hist;
    size_t used = 0;
    for (size_t i = r0; i < r1; i++) {
        const double xi = x[i], yi = y[i], zi = d3 ? z[i] : 0, ri = r[i];
        for (size_t k = start[i]; k < start[i + 1]; k++) {
            int32_t j = nj[k];
            double dx = xi - x[j], dy = yi - y[j], dz = d3 ? zi - z[j] : 0;
            double rs = ri + r[j];
            /* written without a branch on the contact test, which about half the pairs
             * pass in a dense pack: the entry is always written and kept only if touching */
            unsigned char in = dx * dx + dy * dy + dz * dz < rs * rs;
            if (touch[k] > in && S)
                memset(hist + k * S, 0, S);   /* contact ended: history forgotten */
            touch[k] = in;
            bb->i[used] = (int32_t)i;
            bb->j[used] = j;
            bb->home[used] = hist + k * S;
            used += in;
            if (used == GR_BATCH) {
                int rc = flush_pairs(sim, bb, used, o, d);
                if (rc)
                    return rc;
                o->ncontact += used;
                used = 0;
            }
        }
    }
    o->ncontact += used;
    return flush_pairs(sim, bb, used, o, d);
}

/* The pairs of rows [r0, r1) that touch go into batches (indices only; flush_pairs computes
 * the rest), pairs that stopped touching forget their history. One copy per dimension. */
static int pairs_range(gr_sim *sim, gr_batch_buf *bb, size_t r0, size_t r1, range_out *o,
                       gr_diag *d)
{
    bb->wall = -1;
    if (sim->dim == 3)
        return scan_rows(sim, bb, r0, r1, o, d, true);
    return scan_rows(sim, bb, r0, r1, o, d, false);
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
    /* [span_lo, span_hi): the particles worker w's pairs can touch, for the list numbered
     * span_build with span_nw workers; the reduction reads only these */
    size_t span_lo[GR_MAX_THREADS], span_hi[GR_MAX_THREADS];
    size_t span_build;
    int span_nw;
    bool span_ok;
    double kick_h;             /* the reduction also kicks by this (0: no kick) */
} par_job;

/* With spatially sorted particles a worker's rows touch a band of indices barely wider
 * than the rows themselves, so the other workers need not add its whole arrays. */
static void find_spans(gr_sim *sim, par_job *j)
{
    const gr_neigh *nb = &sim->nb;
    for (int w = 0; w < j->nw; w++) {
        size_t r0 = split_row(nb, w, j->nw), r1 = split_row(nb, w + 1, j->nw);
        size_t lo = r0, hi = r1;
        for (size_t k = nb->start[r0]; k < nb->start[r1]; k++) {
            size_t q = (size_t)nb->j[k];
            lo = q < lo ? q : lo;
            hi = q + 1 > hi ? q + 1 : hi;
        }
        j->span_lo[w] = lo;
        j->span_hi[w] = hi;
    }
    j->span_build = nb->builds;
    j->span_nw = j->nw;
    j->span_ok = true;
}

static void targets_of(gr_sim *sim, int w, range_out *o)
{
    gr_particles *p = &sim->p;
    memset(o, 0, sizeof *o);
    if (w == 0) {
        own_targets(sim, o);
        return;
    }
    /* the private arrays are all zero here: the reduction zeroes what it adds */
    for (int a = 0; a < 3; a++) {
        o->f[a] = a < sim->dim ? sim->wf[w][a] : NULL;
        o->t[a] = p->rot && (sim->dim == 3 || a == 2) ? sim->wt[w][a] : NULL;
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
    /* worker 0 owns the particle arrays, so it adds the walls' forces while the others
     * finish their pairs: the walls cost no pass of their own */
    if (w == 0 && !j->rc[0] && sim->nwalls)
        j->rc[0] = gr_walls_compute(sim, &j->dg[0]);
}

/* each worker adds a slice of particles, the other workers' arrays in fixed order, and
 * zeroes what it added, so the arrays are zero again for the next pass */
static void reduce_job(void *arg, int w)
{
    par_job *j = arg;
    size_t n = j->sim->p.n, lo = n * (size_t)w / (size_t)j->nw;
    size_t hi = n * (size_t)(w + 1) / (size_t)j->nw;
    range_out *o0 = &j->out[0];
    for (int q = 1; q < j->nw; q++) {
        size_t a0 = lo > j->span_lo[q] ? lo : j->span_lo[q];
        size_t a1 = hi < j->span_hi[q] ? hi : j->span_hi[q];
        for (int a = 0; a < 3; a++) {
            double *restrict f = o0->f[a], *restrict t = o0->t[a];
            double *restrict fq = j->out[q].f[a], *restrict tq = j->out[q].t[a];
            for (size_t i = a0; f && i < a1; i++) {
                f[i] += fq[i];
                fq[i] = 0;
            }
            for (size_t i = a0; t && i < a1; i++) {
                t[i] += tq[i];
                tq[i] = 0;
            }
        }
    }
    if (j->kick_h != 0)   /* the slice's forces are complete: the closing half kick */
        gr_kick_slice(&j->sim->p, j->sim->dim, j->kick_h, lo, hi);
}

size_t gr_pair_job_size(void) { return sizeof(par_job); }

static int pairs_parallel(gr_sim *sim, double kick_h, gr_diag *d)
{
    if (gr_workers_reserve(sim, sim->p.n))
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory for %d threads", sim->nthreads);
    par_job *j = sim->job;
    j->sim = sim;
    j->nw = sim->nthreads;
    j->kick_h = kick_h;
    if (!j->span_ok || j->span_build != sim->nb.builds || j->span_nw != j->nw ||
        sim->wdirty)
        find_spans(sim, j);
    if (sim->wdirty) {   /* a failed pass left sums behind: start from zero */
        for (int w = 1; w < j->nw; w++)
            for (int a = 0; a < 3; a++) {
                if (sim->wf[w][a])
                    memset(sim->wf[w][a], 0, sim->wcap * sizeof(double));
                if (sim->wt[w][a])
                    memset(sim->wt[w][a], 0, sim->wcap * sizeof(double));
            }
        sim->wdirty = false;
    }
    gr_pool_run(sim->pool, pair_job, j);
    sim->ncontacts = 0;
    int rc = GR_OK;
    for (int w = 0; w < j->nw; w++) {
        sim->ncontacts += j->out[w].ncontact;
        if (j->rc[w] && !rc) {
            rc = j->rc[w];
            *d = j->dg[w];
        }
    }
    sim->wdirty = rc != GR_OK;
    if (!rc)
        gr_pool_run(sim->pool, reduce_job, j);
    return rc;
}

int gr_contact_forces(gr_sim *sim, double kick_h, gr_diag *d)
{
    if (sim->pool && sim->nb.npairs > 4096)
        return pairs_parallel(sim, kick_h, d);
    range_out o = {0};
    own_targets(sim, &o);
    int rc = pairs_range(sim, sim->bb, 0, sim->nb.nrows, &o, d);
    sim->ncontacts = o.ncontact;
    if (!rc && sim->nwalls)
        rc = gr_walls_compute(sim, d);
    if (!rc && kick_h != 0)
        gr_kick_slice(&sim->p, sim->dim, kick_h, 0, sim->p.n);
    return rc;
}
