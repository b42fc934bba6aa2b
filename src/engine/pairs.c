/* The pair pass: the engine computes geometry and relative velocities of the touching
 * neighbour pairs, packs them into structure-of-arrays batches, runs the contact chain once
 * per batch (chain.c) and scatters the forces and torques; then the walls (walls.c).
 *
 * The pair path is the hot loop of a run, in three passes per batch of 256 contacts (see
 * docs/performance.md for what each change measured): a scan of the neighbour list that
 * keeps touching pairs without branching on the test; the geometry, a straight loop with
 * literal flags that GCC vectorises; then history in, the chain, history out, and the
 * scatter of forces. */
#include "engine/internal.h"

#include <math.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>

/* Where a pass adds its pairs' forces. Alone, everything goes to the particle arrays f and
 * t. In a chunk of the parallel pass (halo != NULL) only the chunk's own rows [r0, r1) go
 * there; a partner outside them goes to the chunk's halo, entry j - lo below r0 and
 * (r0 - lo) + (j - r1) above r1, hs doubles each (force, then torque), which the
 * reduction adds in chunk order. */
typedef struct range_out {
    double *f[3], *t[3];
    double *halo;
    size_t r0, r1, lo;
    int hs;
    size_t ncontact;
} range_out;

static inline double *halo_entry(const range_out *o, size_t j)
{
    size_t e = j < o->r0 ? j - o->lo : (o->r0 - o->lo) + (j - o->r1);
    return o->halo + e * (size_t)o->hs;
}

static inline bool own_row(const range_out *o, size_t j)
{
    return !o->halo || (j >= o->r0 && j < o->r1);
}

/* Forces and torques of n pair contacts into f and t: i gets F and j -F; the torque of the
 * tangential force is -arm (n x ft). 2D keeps only its z component. */
static void apply_pairs2(const gr_batch_buf *bb, size_t n, bool rot, const range_out *o)
{
    double *restrict fx = o->f[0], *restrict fy = o->f[1], *restrict tz = rot ? o->t[2] : NULL;
    for (size_t k = 0; k < n; k++) {
        int32_t i = bb->i[k], j = bb->j[k];
        double nx = bb->nrm[0][k], ny = bb->nrm[1][k];
        double ftx = bb->ft[0][k], fty = bb->ft[1][k];
        double Fx = bb->fn[k] * nx + ftx, Fy = bb->fn[k] * ny + fty;
        double ti = 0, tj = 0;
        if (tz) {
            double c = nx * fty - ny * ftx, mr = bb->mr[2][k];
            ti = -bb->arm_i[k] * c + mr;
            tj = -bb->arm_j[k] * c - mr;
        }
        fx[i] += Fx;
        fy[i] += Fy;
        if (tz)
            tz[i] += ti;
        if (own_row(o, (size_t)j)) {
            fx[j] -= Fx;
            fy[j] -= Fy;
            if (tz)
                tz[j] += tj;
        } else {
            double *h = halo_entry(o, (size_t)j);
            h[0] -= Fx;
            h[1] -= Fy;
            h[2] += tj;
        }
    }
}

/* 3D: the same, with the arrays in locals (the stores through o->f[a] made the compiler
 * load them again for every component) and rotation a literal (apply_pairs3) */
__attribute__((always_inline)) static inline void
apply_pairs3_lit(const gr_batch_buf *restrict bb, size_t n, const bool rot, const bool alone,
                 const range_out *o)
{
    double *fx = o->f[0], *fy = o->f[1], *fz = o->f[2];
    double *tx = rot ? o->t[0] : NULL, *ty = rot ? o->t[1] : NULL, *tz = rot ? o->t[2] : NULL;
    for (size_t k = 0; k < n; k++) {
        int32_t i = bb->i[k], j = bb->j[k];
        double nx = bb->nrm[0][k], ny = bb->nrm[1][k], nz = bb->nrm[2][k], fn = bb->fn[k];
        double ftx = bb->ft[0][k], fty = bb->ft[1][k], ftz = bb->ft[2][k];
        double Fx = fn * nx + ftx, Fy = fn * ny + fty, Fz = fn * nz + ftz;
        fx[i] += Fx;
        fy[i] += Fy;
        fz[i] += Fz;
        double tix = 0, tiy = 0, tiz = 0, tjx = 0, tjy = 0, tjz = 0;
        if (rot) {   /* the torques of the tangential force, -arm (n x ft), and mr */
            double cx = ny * ftz - nz * fty, cy = nz * ftx - nx * ftz, cz = nx * fty - ny * ftx;
            double ai = bb->arm_i[k], aj = bb->arm_j[k];
            double mx = bb->mr[0][k], my = bb->mr[1][k], mz = bb->mr[2][k];
            tix = -ai * cx + mx;
            tiy = -ai * cy + my;
            tiz = -ai * cz + mz;
            tjx = -aj * cx - mx;
            tjy = -aj * cy - my;
            tjz = -aj * cz - mz;
            tx[i] += tix;
            ty[i] += tiy;
            tz[i] += tiz;
        }
        if (alone || own_row(o, (size_t)j)) {
            fx[j] -= Fx;
            fy[j] -= Fy;
            fz[j] -= Fz;
            if (rot) {
                tx[j] += tjx;
                ty[j] += tjy;
                tz[j] += tjz;
            }
        } else {
            double *h = halo_entry(o, (size_t)j);
            h[0] -= Fx;
            h[1] -= Fy;
            h[2] -= Fz;
            if (rot) {
                h[3] += tjx;
                h[4] += tjy;
                h[5] += tjz;
            }
        }
    }
}

/* 'alone' (no halo: every partner is the pass's own) a literal too, so that the serial
 * pass has no test per contact */
static void apply_pairs3(const gr_batch_buf *bb, size_t n, bool rot, const range_out *o)
{
    if (rot && !o->halo)
        apply_pairs3_lit(bb, n, true, true, o);
    else if (rot)
        apply_pairs3_lit(bb, n, true, false, o);
    else if (!o->halo)
        apply_pairs3_lit(bb, n, false, true, o);
    else
        apply_pairs3_lit(bb, n, false, false, o);
}

/* Geometry of the n pairs (bb->i, bb->j) of a 2D batch: unit normal j -> i, overlap,
 * lever arms, effective radius and mass, and relative velocities. Branch-free (selects
 * only) so that the compiler can vectorise it. 'rot' and 'vt' are literals at the call
 * sites, so each variant folds its tests away. */
__attribute__((always_inline)) static inline void geom2(const gr_particles *p,
                                                       gr_batch_buf *restrict bb, size_t n, bool rot,
                         bool vt, bool inertia, bool mats)
{
    const double *restrict x = p->x[0], *restrict y = p->x[1];
    const double *restrict vx = p->v[0], *restrict vy = p->v[1];
    const double *restrict r = p->r, *restrict im = p->inv_m;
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
        if (mats) {
            bb->mi[k] = mat[i];
            bb->mj[k] = mat[j];
        }
        bb->nrm[0][k] = nx;
        bb->nrm[1][k] = ny;
        bb->delta[k] = delta;
        bb->arm_i[k] = ai;
        bb->arm_j[k] = aj;
        bb->reff[k] = ri * rj / (ri + rj);
        bb->meff[k] = 1.0 / (im[i] + im[j]);   /* m_i m_j / (m_i + m_j) */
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

/* Whether the pairs' batches need the particles' materials gathered: not in a scene of one
 * material, where every index is 0 and the batch buffers (zeroed when made, and given only
 * zeros by the walls then) already hold it. */
static bool pair_materials(const gr_sim *sim)
{
    return sim->nmats > 1;
}

static void geom2_any(const gr_sim *sim, gr_batch_buf *bb, size_t n)
{
    const gr_particles *p = &sim->p;
    uint32_t needs = sim->chain.needs;
    bool vt = needs & GR_NEED_VT, inertia = p->rot && (needs & GR_NEED_INERTIA);
    bool mats = pair_materials(sim);
    /* every combination with literal flags, so each copy is a straight vectorisable loop */
#define GEOM2(R, V, I) (mats ? geom2(p, bb, n, R, V, I, true) : geom2(p, bb, n, R, V, I, false))
    switch ((p->rot ? 4 : 0) | (vt ? 2 : 0) | (inertia ? 1 : 0)) {
    case 7: GEOM2(true, true, true); break;
    case 6: GEOM2(true, true, false); break;
    case 5: GEOM2(true, false, true); break;
    case 4: GEOM2(true, false, false); break;
    case 2: GEOM2(false, true, false); break;
    default: GEOM2(false, false, false); break;
    }
#undef GEOM2
}

/* 3D: the same quantities with a 3-component spin, written like geom2 (restrict locals,
 * selects, literal flags) so that it vectorises too; each contact gets the same operations
 * in the same order as the scalar loop it replaced, so the bits are unchanged */
__attribute__((always_inline)) static inline void geom3(const gr_particles *p,
                                                       gr_batch_buf *restrict bb, size_t n,
                                                       bool rot, bool vt, bool inertia,
                                                       bool mats)
{
    const double *restrict vx = p->v[0], *restrict vy = p->v[1], *restrict vz = p->v[2];
    const double *restrict wx = rot ? p->w[0] : NULL, *restrict wy = rot ? p->w[1] : NULL;
    const double *restrict wz = rot ? p->w[2] : NULL;
    const double *restrict im = p->inv_m, *restrict ii = p->inv_i;
    const int32_t *restrict mat = p->mat;
    for (size_t k = 0; k < n; k++) {
        int32_t i = bb->i[k], j = bb->j[k];
        /* the scan left the separation and the radii in nrm and arm_i, arm_j */
        double dx = bb->nrm[0][k], dy = bb->nrm[1][k], dz = bb->nrm[2][k];
        double dist = sqrt(dx * dx + dy * dy + dz * dz);
        double inv = 1.0 / (dist > 0 ? dist : 1.0);
        /* coincident centres: push apart along "up" */
        double nx = dist > 0 ? dx * inv : 0.0, ny = dist > 0 ? dy * inv : 0.0;
        double nz = dist > 0 ? dz * inv : 1.0;
        double ri = bb->arm_i[k], rj = bb->arm_j[k], delta = ri + rj - dist;
        double ai = ri - 0.5 * delta, aj = rj - 0.5 * delta;
        if (mats) {
            bb->mi[k] = mat[i];
            bb->mj[k] = mat[j];
        }
        bb->delta[k] = delta;
        bb->arm_i[k] = ai;
        bb->arm_j[k] = aj;
        bb->reff[k] = ri * rj / (ri + rj);
        bb->meff[k] = 1.0 / (im[i] + im[j]);
        bb->nrm[0][k] = nx;
        bb->nrm[1][k] = ny;
        bb->nrm[2][k] = nz;
        double dvx = vx[i] - vx[j], dvy = vy[i] - vy[j], dvz = vz[i] - vz[j];
        double vn = dvx * nx + dvy * ny + dvz * nz;
        bb->vn[k] = vn;
        if (inertia)
            bb->ieff[k] = 1.0 / (ii[i] + ii[j]);
        double sx = 0, sy = 0, sz = 0;
        if (rot) {
            sx = ai * wx[i] + aj * wx[j];
            sy = ai * wy[i] + aj * wy[j];
            sz = ai * wz[i] + aj * wz[j];
            bb->wr[0][k] = wx[i] - wx[j];
            bb->wr[1][k] = wy[i] - wy[j];
            bb->wr[2][k] = wz[i] - wz[j];
        }
        if (vt) {   /* v_rel = dv - s x n, minus its normal part */
            bb->vt[0][k] = dvx - (sy * nz - sz * ny) - vn * nx;
            bb->vt[1][k] = dvy - (sz * nx - sx * nz) - vn * ny;
            bb->vt[2][k] = dvz - (sx * ny - sy * nx) - vn * nz;
        }
    }
}

GR_SIMD_CLONES static void geom3_any(const gr_sim *sim, gr_batch_buf *bb, size_t n)
{
    const gr_particles *p = &sim->p;
    uint32_t needs = sim->chain.needs;
    bool vt = needs & GR_NEED_VT, inertia = p->rot && (needs & GR_NEED_INERTIA);
    bool mats = pair_materials(sim);
#define GEOM3(R, V, I) (mats ? geom3(p, bb, n, R, V, I, true) : geom3(p, bb, n, R, V, I, false))
    switch ((p->rot ? 4 : 0) | (vt ? 2 : 0) | (inertia ? 1 : 0)) {
    case 7: GEOM3(true, true, true); break;
    case 6: GEOM3(true, true, false); break;
    case 5: GEOM3(true, false, true); break;
    case 4: GEOM3(true, false, false); break;
    case 2: GEOM3(false, true, false); break;
    default: GEOM3(false, false, false); break;
    }
#undef GEOM3
}

/* kept out of line: inlined, it crowded the scan loop's registers */
__attribute__((noinline)) static int flush_pairs(gr_sim *sim, gr_batch_buf *bb, size_t n, range_out *o, gr_diag *d)
{
    if (!n)
        return GR_OK;
    if (sim->dim == 2)
        geom2_any(sim, bb, n);
    else
        geom3_any(sim, bb, n);
    int rc = gr_batch_run(sim, bb, &sim->chain, n, d);
    if (rc)
        return rc;
    if (bb->rec && gr_pair_rec_add(bb->rec, sim, bb, n))   /* an output reads this pass */
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory recording %zu pair forces",
                           bb->rec->n + n);
    if (sim->dim == 2)
        apply_pairs2(bb, n, sim->p.rot, o);
    else
        apply_pairs3(bb, n, sim->p.rot, o);
    return GR_OK;
}

/* The arrays a pair reads of its partner j (the scan and the geometry): positions, radius,
 * velocity, spin, inverse mass and inertia, material (in a scene of several). In the sort's
 * cell order a row's partners lie in its own cell row and the next; the next row's particles
 * are first read as partners, far enough ahead in memory that the hardware does not fetch
 * them in time once the scene is larger than the caches. The scan starts them a few dozen
 * pairs early (docs/performance.md, "Large scenes"). */
typedef struct partner_lines {
    const char *base[16];      /* 3D with spin: 13 */
    unsigned char size[16];
    int n;
} partner_lines;

static void partner_add(partner_lines *pl, const void *a, size_t size)
{
    if (a) {
        pl->base[pl->n] = a;
        pl->size[pl->n++] = (unsigned char)size;
    }
}

static void partner_arrays(const gr_sim *sim, partner_lines *pl)
{
    const gr_particles *p = &sim->p;
    pl->n = 0;
    for (int a = 0; a < sim->dim; a++) {
        partner_add(pl, p->x[a], sizeof(double));
        partner_add(pl, p->v[a], sizeof(double));
    }
    if (p->rot)
        for (int a = sim->dim == 2 ? 2 : 0; a < 3; a++)
            partner_add(pl, p->w[a], sizeof(double));
    partner_add(pl, p->r, sizeof(double));
    partner_add(pl, p->inv_m, sizeof(double));
    if (p->rot && (sim->chain.needs & GR_NEED_INERTIA))
        partner_add(pl, p->inv_i, sizeof(double));
    if (pair_materials(sim))
        partner_add(pl, p->mat, sizeof(int32_t));
}

/* the bytes a particle has in those arrays */
static size_t partner_bytes(const gr_sim *sim)
{
    partner_lines pl;
    partner_arrays(sim, &pl);
    size_t b = 0;
    for (int q = 0; q < pl.n; q++)
        b += pl.size[q];
    return b;
}

/* How many pairs ahead the scan looks for partners to prefetch (32, 64 and 128 measured
 * the same at 680k grains), the particles a prefetch covers (a cache line of doubles), and
 * the size of those arrays above which prefetching pays: below it the data stays in the
 * caches and the extra instructions cost 1-3 ns per particle-step at 10k-42k grains; it
 * broke even at 85k grains (7.5 MB) and saved 1.3 ns at 170k and 4-5 ns at 680k. */
#define GR_PF_AHEAD 32
#define GR_PF_SPAN 8
#define GR_PF_MIN_BYTES (8u << 20)
/* 3D pairs read more of each partner (12 doubles, not 8) and keep 32 bytes of history each
 * for 4-5 pairs a grain: on the 3D peer column prefetching gained 4.2 % at 23 000 grains
 * (2.1 MB of partner arrays), broke even at 11 700 (1.1 MB) and lost 2.7 % at 5 900 */
#define GR_PF_MIN_BYTES_3D (3u << 19)

/* 'near': the scan walks the near pairs (nb->near_*, each with its list index k) instead
 * of every listed pair */
__attribute__((always_inline)) static inline int
scan_rows(gr_sim *sim, gr_batch_buf *bb, size_t r0, size_t r1, range_out *o, gr_diag *d,
          const bool d3, const bool pf, const bool near)
{
    const gr_particles *p = &sim->p;
    gr_neigh *nb = &sim->nb;
    const size_t S = sim->chain.state_size;
    const double *restrict x = p->x[0], *restrict y = p->x[1], *restrict z = p->x[2];
    const double *restrict r = p->r;
    const int32_t *restrict nj = near ? nb->near_j : nb->j;
    const int32_t *restrict row = near ? nb->near_i : nb->row;
    const int32_t *restrict nk = nb->near_k;
    unsigned char *restrict touch = nb->touch, *hist = nb->hist;
    size_t used = 0;
    partner_lines pl;
    partner_arrays(sim, &pl);
    size_t q0 = nb->start[r0], q1 = nb->start[r1], len = nb->npairs;
    if (near) {
        q0 = gr_neigh_near_first(nb, q0);
        q1 = gr_neigh_near_first(nb, q1);
        len = nb->nnear;
    }
    const size_t last = len ? len - 1 : 0;
    size_t front = 0;   /* partners below it have been prefetched or read */
    /* one loop over the rows' pairs, each with its row index: a loop over rows, then
     * their pairs, paid a mispredicted exit for each row of four pairs or so */
    for (size_t q = q0; q < q1; q++) {
        if (pf) {
            size_t ahead = (size_t)nj[q + GR_PF_AHEAD < last ? q + GR_PF_AHEAD : last];
            if (ahead >= front) {
                for (int a = 0; a < pl.n; a++)
                    __builtin_prefetch(pl.base[a] + ahead * pl.size[a]);
                front = ahead + GR_PF_SPAN;
            }
        }
        size_t k = near ? (size_t)nk[q] : q;
        int32_t i = row[q], j = nj[q];
        double dx = x[i] - x[j], dy = y[i] - y[j], dz = d3 ? z[i] - z[j] : 0;
        double ri = r[i], rj = r[j], rs = ri + rj;
        /* the whole list (and 2D) is written without a branch on the contact test, which
         * about half its pairs pass in a dense pack: the entry is always written and kept
         * only if touching; 3D near pairs branch below */
        unsigned char in = dx * dx + dy * dy + dz * dz < rs * rs;
        if (touch[k] > in && S)
            memset(hist + k * S, 0, S);   /* contact ended: history forgotten */
        touch[k] = in;
        /* 3D near pairs touch four times in five (the column: 47 000 of 59 800): there a
         * predicted branch lets the stores below go ahead of the test instead of waiting
         * for it through 'used' (1.012x on the 3D column; in 2D 0.987x, so not there) */
        if (d3 && near && !in)
            continue;
        /* the history is read after the batch's geometry: start its line on the way
         * now (a scene out of the caches waited for it in the gather) */
        if (pf && S)
            __builtin_prefetch(hist + k * S, 1);
        bb->i[used] = i;
        bb->j[used] = j;
        bb->home[used] = hist + k * S;
        if (d3) {   /* for the geometry, which then reads neither particle's x nor r */
            bb->nrm[0][used] = dx;
            bb->nrm[1][used] = dy;
            bb->nrm[2][used] = dz;
            bb->arm_i[used] = ri;
            bb->arm_j[used] = rj;
        }
        used += d3 && near ? 1 : in;
        if (used == GR_BATCH) {
            int rc = flush_pairs(sim, bb, used, o, d);
            if (rc)
                return rc;
            o->ncontact += used;
            used = 0;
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
    bool pf = sim->p.n * partner_bytes(sim) > (sim->dim == 3 ? GR_PF_MIN_BYTES_3D : GR_PF_MIN_BYTES);
    bool near = sim->nb.near_ok;
#define SCAN(D3, PF, NEAR) scan_rows(sim, bb, r0, r1, o, d, D3, PF, NEAR)
    switch ((sim->dim == 3) << 2 | pf << 1 | near) {
    case 0: return SCAN(false, false, false);
    case 1: return SCAN(false, false, true);
    case 2: return SCAN(false, true, false);
    case 3: return SCAN(false, true, true);
    case 4: return SCAN(true, false, false);
    case 5: return SCAN(true, false, true);
    case 6: return SCAN(true, true, false);
    default: return SCAN(true, true, true);
    }
#undef SCAN
}

/* The near pairs refreshed when some particle may have moved half their margin since the
 * last refresh (or the list changed): until then no other listed pair can touch. A refresh
 * walks the whole list and writes the near one, about two scans: in a flow fast enough to
 * need one every few steps it costs more than it saves (a belt at 2 m/s under the 3D column,
 * a refresh every 6 steps: 0.971x), so when the margin lasted fewer than GR_NEAR_MIN_STEPS
 * (or a caller reset the bound that soon twice in a row) the scan walks the whole list until
 * the next build, which tries again. */
#define GR_NEAR_MIN_STEPS 12
static int near_pairs(gr_sim *sim, gr_diag *d)
{
    gr_neigh *nb = &sim->nb;
    if (!(sim->near_margin > 0) || sim->near_off == nb->builds + 1) {
        nb->near_ok = false;
        return GR_OK;
    }
    if (nb->near_ok && sim->near_bound < 0.5 * sim->near_margin * (1 - 1e-9))
        return GR_OK;
    /* outrun by the flow, or twice in a row by a caller that resets the bound (moving
     * particles, or stepping one step a call) more often than that: once is a stage start */
    if (nb->near_ok) {
        bool shortly = sim->step - sim->near_step < GR_NEAR_MIN_STEPS;
        bool forced = !(sim->near_bound < INFINITY);
        sim->near_short = !shortly ? 0 : forced ? sim->near_short + 1 : 2;
        if (sim->near_short >= 2) {
            sim->near_short = 0;
            sim->near_off = nb->builds + 1;
            nb->near_ok = false;
            return GR_OK;
        }
    }
    int rc = gr_neigh_near(nb, &sim->p, sim->near_margin, sim->chain.state_size, d);
    sim->near_bound = rc ? INFINITY : 0;
    sim->near_step = sim->step;
    return rc;
}

/* ---- the parallel pass ---------------------------------------------------------------
 * The rows are cut into fixed chunks (by pair count, at each neighbour build). Workers take
 * chunks as they come free: each starts at the front of its own share and, when that is
 * done, takes chunks from the back of another's, so a slower core simply does fewer and
 * every worker's chunks stay contiguous in memory. A chunk adds forces directly only to
 * the particles of its own rows; its partners outside them go to its halo. The reduction
 * then adds the halos in chunk order, and the walls' forces after them, so each particle's
 * sum has the same terms in the same order whichever worker ran which chunk: a fixed thread
 * count gives bit-identical results run after run, however the work was shared. */

typedef struct gr_chunk {
    size_t r0, r1;             /* its rows */
    size_t lo, hi;             /* the particles its pairs touch */
    size_t h0;                 /* its halo's first entry in the job's halo array */
} gr_chunk;

typedef struct par_job {
    gr_sim *sim;
    int nw;
    gr_chunk *ch;
    unsigned char *owner;      /* the worker that ran each chunk in the last pass */
    size_t nch, capch;
    double *halo;              /* every chunk's halo, hs doubles an entry */
    size_t halo_cap;
    int hs;
    size_t ch_build;           /* the neighbour list (builds) the chunks were cut for */
    bool ch_ok;
    /* worker w's share of chunks: [front, back) packed as front << 32 | back; each on a
     * cache line of its own, so that one worker taking its next chunk does not take the
     * line holding another's share away from that worker's core */
    struct {
        _Atomic uint64_t v;
        char pad[56];
    } share[GR_MAX_THREADS];
    size_t ncontact[GR_MAX_THREADS];
    gr_diag dg[GR_MAX_THREADS];
    int rc[GR_MAX_THREADS];
} par_job;

static size_t halo_len(const gr_chunk *k) { return (k->r0 - k->lo) + (k->hi - k->r1); }

/* chunk boundaries: about 8 chunks a worker so that a slow core can hand work over, but
 * at least 2048 pairs each (a chunk's batches should fill), and at least as many rows as
 * the reach of its pairs so that the halos stay a fraction of the particles */
static int cut_chunks(gr_sim *sim, par_job *j)
{
    const gr_neigh *nb = &sim->nb;
    size_t reach = 1;
    for (size_t i = 0; i < nb->nrows; i++)
        for (size_t k = nb->start[i]; k < nb->start[i + 1]; k++) {
            size_t q = (size_t)nb->j[k], dq = q > i ? q - i : i - q;
            reach = dq > reach ? dq : reach;
        }
    size_t want = 8 * (size_t)j->nw, by_pairs = nb->npairs / 2048 + 1;
    size_t by_reach = nb->nrows / (2 * reach) + 1;
    size_t c = want < by_pairs ? want : by_pairs;
    c = c < by_reach ? c : by_reach;
    c = c < (size_t)j->nw ? (size_t)j->nw : c;   /* every worker owns a share */
    if (c > j->capch) {
        gr_chunk *nc = realloc(j->ch, c * sizeof *nc);
        if (!nc)
            return GR_ERR_NOMEM;
        j->ch = nc;
        unsigned char *no = realloc(j->owner, c);
        if (!no)
            return GR_ERR_NOMEM;
        j->owner = no;
        j->capch = c;
    }
    for (int w = 0; w < j->nw; w++) {   /* each share's own worker until a pass says */
        size_t q0, q1;
        gr_slice_of(c, w, j->nw, &q0, &q1);
        memset(j->owner + q0, w, q1 - q0);
    }
    size_t total = 0;
    for (size_t q = 0; q < c; q++) {
        gr_chunk *k = &j->ch[q];
        k->r0 = q ? j->ch[q - 1].r1 : 0;
        size_t target = nb->npairs * (q + 1) / c, lo = k->r0, hi = nb->nrows;
        while (lo < hi) {   /* first row whose pairs start at or after the target */
            size_t mid = (lo + hi) / 2;
            if (nb->start[mid] < target)
                lo = mid + 1;
            else
                hi = mid;
        }
        k->r1 = q + 1 == c ? nb->nrows : lo;
        k->lo = k->r0;
        k->hi = k->r1;
        for (size_t kk = nb->start[k->r0]; kk < nb->start[k->r1]; kk++) {
            size_t p = (size_t)nb->j[kk];
            k->lo = p < k->lo ? p : k->lo;
            k->hi = p + 1 > k->hi ? p + 1 : k->hi;
        }
        k->h0 = total;
        total += halo_len(k);
    }
    j->hs = sim->dim == 2 ? 3 : 6;
    if (total * (size_t)j->hs > j->halo_cap) {
        size_t cap = total * (size_t)j->hs + total * (size_t)j->hs / 4 + 64;
        double *h = realloc(j->halo, cap * sizeof *h);
        if (!h)
            return GR_ERR_NOMEM;
        j->halo = h;
        j->halo_cap = cap;
    }
    j->nch = c;
    j->ch_build = nb->builds;
    j->ch_ok = true;
    return GR_OK;
}

/* take a chunk: from the front of the worker's own share, else from the back of another's */
static bool take_chunk(par_job *j, int w, size_t *out)
{
    for (int s = 0; s < j->nw; s++) {
        int q = (w + s) % j->nw;
        uint64_t v = atomic_load_explicit(&j->share[q].v, memory_order_relaxed);
        for (;;) {
            uint64_t front = v >> 32, back = v & 0xffffffffu;
            if (front >= back)
                break;
            uint64_t nv = s == 0 ? (front + 1) << 32 | back : front << 32 | (back - 1);
            if (atomic_compare_exchange_weak_explicit(&j->share[q].v, &v, nv,
                                                      memory_order_acq_rel,
                                                      memory_order_relaxed)) {
                *out = s == 0 ? front : back - 1;
                return true;
            }
        }
    }
    return false;
}

static void own_targets(gr_sim *sim, range_out *o)
{
    gr_particles *p = &sim->p;
    memset(o, 0, sizeof *o);
    for (int a = 0; a < 3; a++) {
        o->f[a] = a < sim->dim ? p->f[a] : NULL;
        o->t[a] = p->rot && (sim->dim == 3 || a == 2) ? p->t[a] : NULL;
    }
}

/* The status and contact count are kept in locals and written to the job once at the end
 * (the job's small per-worker arrays share cache lines). */
static void pair_job(void *arg, int w)
{
    par_job *j = arg;
    gr_sim *sim = j->sim;
    j->dg[w].status = 0;
    j->dg[w].msg[0] = 0;
    int rc = GR_OK;
    size_t ncontact = 0;
    /* worker 0 holds the batch buffer the walls use, so it starts with them */
    if (w == 0 && sim->nwalls) {   /* into their own arrays: chunks write f meanwhile */
        sim->ws.nhit = 0;
        sim->ws.all = false;
        rc = gr_walls_compute_into(sim, sim->ws.f, sim->ws.t, &j->dg[0]);
    }
    size_t q;
    while (!rc && take_chunk(j, w, &q)) {
        const gr_chunk *k = &j->ch[q];
        j->owner[q] = (unsigned char)w;   /* for the next first pass (gr_first_pass_range) */
        range_out o;
        own_targets(sim, &o);
        o.halo = j->halo + k->h0 * (size_t)j->hs;
        o.r0 = k->r0;
        o.r1 = k->r1;
        o.lo = k->lo;
        o.hs = j->hs;
        memset(o.halo, 0, halo_len(k) * (size_t)j->hs * sizeof(double));
        rc = pairs_range(sim, sim->wbb[w], k->r0, k->r1, &o, &j->dg[w]);
        ncontact += o.ncontact;
    }
    j->rc[w] = rc;
    j->ncontact[w] = ncontact;
}

/* halo entries [e0, e0 + n) of a chunk onto particles [p0, p0 + n) */
static void add_halo(gr_sim *sim, const double *h, size_t p0, size_t n, int hs)
{
    gr_particles *p = &sim->p;
    int nf = sim->dim, t0 = sim->dim == 2 ? 2 : 0;
    for (size_t e = 0; e < n; e++) {
        const double *x = h + e * (size_t)hs;
        for (int a = 0; a < nf; a++)
            p->f[a][p0 + e] += x[a];
        if (p->rot)
            for (int a = t0; a < 3; a++)
                p->t[a][p0 + e] += x[nf + a - t0];
    }
}

static void clip_add(gr_sim *sim, const double *h, size_t a, size_t b, size_t lo, size_t hi,
                     int hs)
{
    size_t a0 = a > lo ? a : lo, a1 = b < hi ? b : hi;
    if (a0 < a1)
        add_halo(sim, h + (a0 - a) * (size_t)hs, a0, a1 - a0, hs);
}

/* the walls' sums of particles [lo, hi) onto their forces, zeroed as they are added (a
 * particle two walls touched is listed twice: its second addition adds zero) */
static void add_wall_entry(gr_sim *sim, size_t i)
{
    gr_particles *p = &sim->p;
    for (int a = 0; a < 3; a++) {
        if (a < sim->dim) {
            p->f[a][i] += sim->ws.f[a][i];
            sim->ws.f[a][i] = 0;
        }
        if (sim->ws.t[a]) {
            p->t[a][i] += sim->ws.t[a][i];
            sim->ws.t[a][i] = 0;
        }
    }
}

static void add_walls(gr_sim *sim, size_t lo, size_t hi)
{
    if (sim->ws.all) {
        for (size_t i = lo; i < hi; i++)
            add_wall_entry(sim, i);
        return;
    }
    for (size_t k = 0; k < sim->ws.nhit; k++) {
        size_t i = (size_t)sim->ws.hit[k];
        if (i >= lo && i < hi)
            add_wall_entry(sim, i);
    }
}

/* the parallel pass's reduction for particles [lo, hi): the chunks' halos in chunk order,
 * then the walls' forces (zeroed as they are added) */
static void reduce_slice(gr_sim *sim, const par_job *j, size_t lo, size_t hi)
{
    for (size_t q = 0; q < j->nch; q++) {
        const gr_chunk *k = &j->ch[q];
        const double *h = j->halo + k->h0 * (size_t)j->hs;
        clip_add(sim, h, k->lo, k->r0, lo, hi, j->hs);
        clip_add(sim, h + (k->r0 - k->lo) * (size_t)j->hs, k->r1, k->hi, lo, hi, j->hs);
    }
    if (sim->nwalls)
        add_walls(sim, lo, hi);
}

void gr_reduce_slice(gr_sim *sim, size_t lo, size_t hi)
{
    if (sim->pend_reduce)
        reduce_slice(sim, sim->job, lo, hi);
}

/* The particle ranges worker w of nw walks in a step's first pass: the rows of the chunks
 * it ran in the last parallel force pass, adjacent ones merged, so that the lines it wrote
 * there (forces, histories) and read (positions) are in its own cache, and a core that ran
 * fewer chunks (slower, or busy with the walls) walks fewer particles. Without usable
 * chunks (one thread, a serial pass, other n), the equal slice. Call with *it = 0 until it
 * returns false. Any partition of the particles gives the same bits: the pass is per
 * particle. */
bool gr_first_pass_range(const gr_sim *sim, int w, int nw, size_t *it, size_t *lo, size_t *hi)
{
    const par_job *j = sim->job;
    if (!j || !j->ch_ok || j->nw != nw || !j->nch || j->ch[j->nch - 1].r1 != sim->p.n) {
        if (*it)
            return false;
        *it = 1;
        gr_slice_of(sim->p.n, w, nw, lo, hi);
        return true;
    }
    while (*it < j->nch && j->owner[*it] != w)
        (*it)++;
    if (*it == j->nch)
        return false;
    *lo = j->ch[*it].r0;
    while (*it < j->nch && j->owner[*it] == w)
        *hi = j->ch[(*it)++].r1;
    return true;
}

void gr_finish_slice(gr_sim *sim, size_t lo, size_t hi)
{
    gr_reduce_slice(sim, lo, hi);
    if (sim->pend_kick)   /* the slice's forces are complete: the closing half kick */
        gr_kick_slice(&sim->p, sim->dim, sim->pend_h, lo, hi);
}

/* each worker finishes the slice the step's first pass gives it */
static void finish_job(void *arg, int w)
{
    par_job *j = arg;
    size_t lo, hi;
    gr_slice_of(j->sim->p.n, w, j->nw, &lo, &hi);
    gr_finish_slice(j->sim, lo, hi);
}

void gr_sim_settle(gr_sim *sim)
{
    if (!sim->pend_reduce && !sim->pend_kick)
        return;
    if (sim->pool && sim->pend_reduce)
        gr_pool_run(sim->pool, finish_job, sim->job);
    else
        gr_finish_slice(sim, 0, sim->p.n);
    sim->pend_reduce = sim->pend_kick = false;
}

size_t gr_pair_job_size(void) { return sizeof(par_job); }

void gr_pair_job_free(struct par_job *j)
{
    if (!j)
        return;
    free(j->ch);
    free(j->owner);
    free(j->halo);
}

static int pairs_parallel(gr_sim *sim, gr_diag *d)
{
    if (gr_workers_reserve(sim, sim->p.n))
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory for %d threads", sim->nthreads);
    par_job *j = sim->job;
    j->sim = sim;
    if (!j->ch_ok || j->ch_build != sim->nb.builds || j->nw != sim->nthreads || sim->ws.dirty) {
        j->nw = sim->nthreads;
        if (cut_chunks(sim, j))
            return gr_diag_set(d, GR_ERR_NOMEM, "out of memory for %d threads", sim->nthreads);
    }
    if (sim->ws.dirty) {   /* a failed pass left wall sums behind: start from zero */
        for (int a = 0; a < 3; a++) {
            if (sim->ws.f[a])
                memset(sim->ws.f[a], 0, sim->ws.cap * sizeof(double));
            if (sim->ws.t[a])
                memset(sim->ws.t[a], 0, sim->ws.cap * sizeof(double));
        }
        sim->ws.dirty = false;
    }
    for (int w = 0; w < j->nw; w++) {   /* the shares: the same split as the owners' */
        size_t front, back;
        gr_slice_of(j->nch, w, j->nw, &front, &back);
        atomic_store_explicit(&j->share[w].v, (uint64_t)front << 32 | back, memory_order_relaxed);
    }
    gr_pool_run(sim->pool, pair_job, j);
    sim->ncontacts = 0;
    int rc = GR_OK;
    for (int w = 0; w < j->nw; w++) {
        sim->ncontacts += j->ncontact[w];
        if (j->rc[w] && !rc) {
            rc = j->rc[w];
            *d = j->dg[w];
        }
    }
    sim->ws.dirty = rc != GR_OK;
    sim->pend_reduce = rc == GR_OK;
    return rc;
}

/* whether some chain (the pairs' or a wall's) shares something among contacts */
bool gr_sim_needs_bounds(const gr_sim *sim)
{
    uint32_t need = sim->chain.needs;
    for (int k = 0; k < sim->nwalls; k++)
        need |= sim->walls[k].chain.needs;
    return need & GR_NEED_CONTACTS;
}

int gr_contact_bounds(gr_sim *sim, gr_diag *d)
{
    const gr_neigh *nb = &sim->nb;
    size_t n = sim->p.n;
    if (n + 1 > sim->degcap) {
        int32_t *dg = realloc(sim->deg, (n + 1) * sizeof *dg);
        if (!dg)
            return gr_diag_set(d, GR_ERR_NOMEM, "out of memory for contact bounds");
        sim->deg = dg;
        sim->degcap = n + 1;
    }
    for (size_t i = 0; i < n; i++)
        sim->deg[i] = 0;
    for (size_t i = 0; i < nb->nrows; i++)
        for (size_t k = nb->start[i]; k < nb->start[i + 1]; k++) {
            sim->deg[i]++;
            sim->deg[nb->j[k]]++;
        }
    int rc = gr_walls_add_bounds(sim, sim->deg, d);
    if (rc)
        return rc;
    for (size_t i = 0; i < n; i++)
        sim->deg[i] = sim->deg[i] > 0 ? sim->deg[i] : 1;
    sim->deg_build = nb->builds;
    sim->deg_ok = true;
    return GR_OK;
}

int gr_contact_forces(gr_sim *sim, double kick_h, bool defer, gr_diag *d)
{
    int rc;   /* nothing is pending here: advance() or gr_sim_compute_forces() settled it */
    if (gr_sim_needs_bounds(sim) && (!sim->deg_ok || sim->deg_build != sim->nb.builds) &&
        (rc = gr_contact_bounds(sim, d)))
        return rc;
    if ((rc = near_pairs(sim, d)))
        return rc;
    gr_pair_rec_open(sim);
    if (sim->pool && sim->nb.npairs > 4096) {
        rc = pairs_parallel(sim, d);
    } else {
        range_out o;
        own_targets(sim, &o);
        rc = pairs_range(sim, sim->bb, 0, sim->nb.nrows, &o, d);
        sim->ncontacts = o.ncontact;
        if (!rc && sim->nwalls)
            rc = gr_walls_compute(sim, d);
    }
    gr_pair_rec_close(sim, rc);
    if (rc) {
        sim->pend_reduce = false;
        return rc;
    }
    sim->pend_kick = kick_h != 0;
    sim->pend_h = kick_h;
    if (!defer)
        gr_sim_settle(sim);
    return GR_OK;
}
