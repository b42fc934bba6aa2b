/* Boundaries: each wall is a boundary plugin that finds its contacts, plus a contact chain
 * (the scene's, or the wall's own). Contact history is keyed by (particle id, wall part) and
 * kept from one step to the next. Forces on each wall are summed (gr_wall_stats) for a
 * reader of wall loads, such as the stresses of walls.csv. */
#include "engine/internal.h"

#include <math.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

typedef struct emit_ctx {
    gr_sim *sim;
    gr_wall *w;
    int widx;
    const int32_t *map;    /* view index -> particle index; NULL when the view is all */
    size_t nview;
    size_t used;           /* entries in the batch */
    size_t cur;            /* where the last lookup in the old list ended (old_history) */
    uint64_t *nkeys;       /* this step's contacts */
    unsigned char *nhist;
    size_t nn, ncap;
    size_t *bidx;          /* batch entry -> index in the new list */
    gr_diag *d;
    int rc;
    double *const *f, *const *t;   /* where the particles' forces and torques go */
} emit_ctx;

/* the first of the n sorted keys that is not below key */
static size_t lower_bound(const uint64_t *keys, size_t n, uint64_t key)
{
    size_t lo = 0;
    while (n > 0) {
        size_t half = n / 2;
        bool below = keys[lo + half] < key;
        lo = below ? lo + half + 1 : lo;
        n = below ? n - half - 1 : half;
    }
    return lo;
}

/* Where key's history of the last step lies, or NULL. The list is sorted by key, and the
 * contacts of a step arrive mostly in the order of the last step's, so the search starts
 * where the one before ended (*cur) and looks a few entries on before it bisects the list
 * (a bisection a contact was a third of the wall pass on the 3D column). */
static unsigned char *old_history(const gr_wall *w, uint64_t key, size_t S, size_t *cur)
{
    const uint64_t *keys = w->keys;
    size_t n = w->nkeys, k = *cur, end = k + 4 < n ? k + 4 : n;
    if (k <= n && (k == 0 || keys[k - 1] < key)) {
        while (k < end && keys[k] < key)
            k++;
        if (k == n || keys[k] >= key)
            goto found;
    }
    k = lower_bound(keys, n, key);
found:
    if (k < n && keys[k] == key) {
        *cur = k + 1;
        return w->hist + k * S;
    }
    *cur = k;
    return NULL;
}

static void note_hit(gr_sim *sim, int32_t i)
{
    if (sim->ws.nhit == sim->ws.caphit) {
        size_t cap = sim->ws.caphit ? 2 * sim->ws.caphit : 1024;
        int32_t *h = realloc(sim->ws.hit, cap * sizeof *h);
        if (!h) {
            sim->ws.all = true;   /* the reduction then adds every particle's entry */
            return;
        }
        sim->ws.hit = h;
        sim->ws.caphit = cap;
    }
    sim->ws.hit[sim->ws.nhit++] = i;
}

/* forces on the particle, and the wall's totals: f.n and f.t of the force ON the wall */
static void apply_walls(emit_ctx *c, size_t n)
{
    gr_sim *sim = c->sim;
    gr_particles *p = &sim->p;
    gr_batch_buf *bb = sim->bb;
    gr_wall_stats *st = &c->w->stats;
    int dim = sim->dim, up = dim - 1;
    /* the totals feed walls.csv, the figures and gr_sim_wall_stats: skipped in a run whose
     * output asks for neither (the run sets measure_walls, gr_sim_measure_walls) */
    bool measure = sim->measure_walls;
    bool listed = c->f != p->f;   /* the parallel pass's own arrays: note who was hit */
    for (size_t k = 0; k < n; k++) {
        int32_t i = bb->i[k];
        double F[3] = {0};
        for (int a = 0; a < dim; a++) {
            F[a] = bb->fn[k] * bb->nrm[a][k] + bb->ft[a][k];
            c->f[a][i] += F[a];
        }
        if (listed)
            note_hit(sim, i);
        if (measure) {
            double ftt = 0, fN = 0, fT = 0;
            for (int a = 0; a < dim; a++) {
                st->force[a] -= F[a];
                ftt += bb->ft[a][k] * bb->tan_[a][k];
                fN += F[a] * c->w->mnormal[a];
                fT += F[a] * bb->tan_[a][k];
            }
            st->contacts++;
            /* a plane: the part's normal is the wall's, and fn, ft its own components; a
             * tilted part (a rough floor's disc): the whole force on the mean surface */
            st->fn += c->w->has_mnormal ? fN : bb->fn[k];
            st->ft -= c->w->has_mnormal ? fT : ftt;
            st->height = fmax(st->height, bb->cp[up][k] - c->w->floor_level);
            /* z torque of the force on the wall about the moment point, at the contact point */
            double rx = bb->cp[0][k] - sim->moment_point[0];
            double ry = bb->cp[1][k] - sim->moment_point[1];
            st->torque += rx * (-F[1]) - ry * (-F[0]);
        }
        if (!p->rot)
            continue;
        const double nx = bb->nrm[0][k], ny = bb->nrm[1][k];
        const double fx = bb->ft[0][k], fy = bb->ft[1][k];
        if (dim == 2) {
            c->t[2][i] += -bb->arm_i[k] * (nx * fy - ny * fx) + bb->mr[2][k];
            continue;
        }
        double cr[3];
        gr_cross(cr, (double[3]){nx, ny, bb->nrm[2][k]}, (double[3]){fx, fy, bb->ft[2][k]});
        for (int a = 0; a < 3; a++)
            c->t[a][i] += -bb->arm_i[k] * cr[a] + bb->mr[a][k];
    }
}

static int flush(emit_ctx *c)
{
    if (!c->used)
        return GR_OK;
    gr_batch_buf *bb = c->sim->bb;
    size_t S = c->w->chain.state_size;
    for (size_t k = 0; k < c->used; k++)
        bb->home[k] = c->nhist + c->bidx[k] * S;
    int rc = gr_batch_run(c->sim, bb, &c->w->chain, c->used, c->d);
    if (rc)
        return gr_diag_prefix(c->d, "wall '%s'", c->w->name);
    apply_walls(c, c->used);
    c->used = 0;
    return GR_OK;
}

static int grow_new(emit_ctx *c, size_t S)
{
    size_t cap = c->ncap ? 2 * c->ncap : 256;
    uint64_t *k = realloc(c->nkeys, cap * sizeof *k);
    if (k)
        c->nkeys = k;
    unsigned char *h = realloc(c->nhist, cap * S + 1);
    if (h)
        c->nhist = h;
    if (!k || !h)
        return gr_diag_set(c->d, GR_ERR_NOMEM, "out of memory in wall '%s'", c->w->name);
    c->ncap = cap;
    return GR_OK;
}

static void fill_wall(emit_ctx *c, size_t k, const gr_wall_hit *h, int32_t i)
{
    gr_sim *sim = c->sim;
    const gr_particles *p = &sim->p;
    gr_batch_buf *bb = sim->bb;
    int dim = sim->dim;
    double r = p->r[i], arm = h->r_elem > 0 ? r - 0.5 * h->delta : r - h->delta;
    bb->i[k] = i;
    bb->j[k] = -1 - c->widx;
    bb->mi[k] = p->mat[i];
    bb->mj[k] = c->w->mat;
    bb->delta[k] = h->delta;
    bb->arm_i[k] = arm;
    bb->reff[k] = h->r_elem > 0 ? r * h->r_elem / (r + h->r_elem) : r;
    bb->meff[k] = p->m[i];
    if (p->rot)
        bb->ieff[k] = 1.0 / p->inv_i[i];
    for (int a = 0; a < dim; a++) {
        bb->nrm[a][k] = h->nrm[a];
        bb->tan_[a][k] = h->tangent[a];
    }
    for (int a = 0; a < 3; a++)
        bb->cp[a][k] = h->cpoint[a];
    const double *n = h->nrm;
    /* the relative velocity in named scalars, not a small array: GCC paired an array's
     * two scalar stores into one 16-byte load, which the store forwarding cannot serve
     * (a fifth of on_hit's time on the 3D column) */
    double dv0 = p->v[0][i] - h->vsurf[0], dv1 = p->v[1][i] - h->vsurf[1];
    if (dim == 2) {
        double vn = 0.0 + dv0 * n[0] + dv1 * n[1];   /* 0 + first: the old sum's bits */
        bb->vn[k] = vn;
        double s = p->rot ? arm * p->w[2][i] : 0;
        if (p->rot)
            bb->wr[2][k] = p->w[2][i];
        bb->vt[0][k] = dv0 + s * n[1] - vn * n[0];
        bb->vt[1][k] = dv1 - s * n[0] - vn * n[1];
        return;
    }
    double dv2 = p->v[2][i] - h->vsurf[2];
    double vn = 0.0 + dv0 * n[0] + dv1 * n[1] + dv2 * n[2];   /* as the old sum from 0 */
    bb->vn[k] = vn;
    double s0 = 0, s1 = 0, s2 = 0;
    if (p->rot) {
        s0 = arm * p->w[0][i];
        s1 = arm * p->w[1][i];
        s2 = arm * p->w[2][i];
        bb->wr[0][k] = p->w[0][i];
        bb->wr[1][k] = p->w[1][i];
        bb->wr[2][k] = p->w[2][i];
    }
    bb->vt[0][k] = dv0 - (s1 * n[2] - s2 * n[1]) - vn * n[0];
    bb->vt[1][k] = dv1 - (s2 * n[0] - s0 * n[2]) - vn * n[1];
    bb->vt[2][k] = dv2 - (s0 * n[1] - s1 * n[0]) - vn * n[2];
}

static int on_hit(void *ctx, const gr_wall_hit *h)
{
    emit_ctx *c = ctx;
    size_t S = c->w->chain.state_size;
    if (h->p < 0 || (size_t)h->p >= c->nview || !(h->delta > 0) || h->elem < 0)
        return gr_diag_set(c->d, GR_ERR_PLUGIN, "wall '%s': boundary reported a bad contact "
                           "(particle %d, element %d, overlap %g)", c->w->name, h->p, h->elem,
                           h->delta);
    int32_t pi = c->map ? c->map[h->p] : h->p;
    if (c->nn == c->ncap) {
        /* flush first: the batch points into the list that realloc may move */
        int rc = flush(c);
        if (rc || (rc = grow_new(c, S)))
            return rc;
    }
    uint64_t key = gr_wall_key(c->sim->p.id[pi], h->elem);
    c->nkeys[c->nn] = key;
    unsigned char *old = S ? old_history(c->w, key, S, &c->cur) : NULL;
    if (old)
        gr_copy_words(c->nhist + c->nn * S, old, S);
    else if (S)
        memset(c->nhist + c->nn * S, 0, S);
    fill_wall(c, c->used, h, pi);
    /* the force and torque lines this contact adds to at its batch's end: a wall's grains
     * lie far apart in memory, and the additions waited for each line */
    for (int a = 0; a < 3; a++) {
        if (a < c->sim->dim)
            __builtin_prefetch(c->f[a] + pi, 1);
        if (c->t[a])
            __builtin_prefetch(c->t[a] + pi, 1);
    }
    c->bidx[c->used++] = c->nn++;
    return c->used == GR_BATCH ? flush(c) : GR_OK;
}

/* Sorts this step's list by key. Keys arrive in candidate (particle index) order, which is
 * id order until a spatial sort moves particles in memory; then the insertion sort that
 * suits a nearly sorted list would cost the square of the contacts, so a list with more
 * than a few descents is sorted through a permutation instead. */
typedef struct key_at {
    uint64_t key;
    size_t at;
} key_at;

static int key_at_cmp(const void *a, const void *b)
{
    uint64_t x = ((const key_at *)a)->key, y = ((const key_at *)b)->key;
    return (x > y) - (x < y);
}

static void insertion_sort(emit_ctx *c, size_t S)
{
    for (size_t k = 1; k < c->nn; k++) {
        if (c->nkeys[k - 1] <= c->nkeys[k])
            continue;
        unsigned char tmp[GR_MAX_STATE];
        uint64_t key = c->nkeys[k];
        if (S)
            memcpy(tmp, c->nhist + k * S, S);
        size_t m = k;
        for (; m > 0 && c->nkeys[m - 1] > key; m--) {
            c->nkeys[m] = c->nkeys[m - 1];
            if (S)
                memcpy(c->nhist + m * S, c->nhist + (m - 1) * S, S);
        }
        c->nkeys[m] = key;
        if (S)
            memcpy(c->nhist + m * S, tmp, S);
    }
}

/* the permutation sort; false when it finds no memory (the caller then sorts in place) */
static bool permutation_sort(emit_ctx *c, size_t S)
{
    key_at *ka = malloc(c->nn * sizeof *ka);
    unsigned char *h = malloc(c->nn * S + 1);
    if (!ka || !h) {
        free(ka);
        free(h);
        return false;
    }
    for (size_t k = 0; k < c->nn; k++)
        ka[k] = (key_at){c->nkeys[k], k};
    qsort(ka, c->nn, sizeof *ka, key_at_cmp);
    for (size_t k = 0; k < c->nn; k++) {
        c->nkeys[k] = ka[k].key;
        if (S)
            memcpy(h + k * S, c->nhist + ka[k].at * S, S);
    }
    if (S)
        memcpy(c->nhist, h, c->nn * S);
    free(ka);
    free(h);
    return true;
}

static void sort_new(emit_ctx *c, size_t S)
{
    size_t descents = 0;
    for (size_t k = 1; k < c->nn; k++)
        descents += c->nkeys[k - 1] > c->nkeys[k];
    if (descents == 0)
        return;
    if (descents > 16 && permutation_sort(c, S))
        return;
    insertion_sort(c, S);
}

static void finish_stats(const gr_sim *sim, gr_wall *w)
{
    gr_wall_stats *st = &w->stats;
    double L = w->ops->measure_length ? w->ops->measure_length(w->slot.self) : 0;
    double len = L > 0 ? L : st->height;
    st->sigma_n = len > 0 ? st->fn / len : 0;
    st->tau = len > 0 ? st->ft / len : 0;
    (void)sim;
}

/* ---- candidates of fixed walls ------------------------------------------------------- */
/* A fixed boundary is asked once per neighbour build which particles it touches with their
 * radii grown by the skin. Until the next build no particle moves more than half the skin
 * (that is what triggers a build), so no other particle can reach the wall; each step then
 * asks only about these. They are kept in id order (order_by_id), which is index order until
 * a spatial sort moves the particles: each particle's contacts, and so its sums, are those
 * of a scan of every particle, to the bit. */

typedef struct cand_ctx {
    unsigned char *mark;       /* n entries: 1 for a candidate */
    size_t n;
    const gr_wall *w;
    gr_diag *d;
} cand_ctx;

static int on_candidate(void *ctx, const gr_wall_hit *h)
{
    cand_ctx *c = ctx;
    if (h->p < 0 || (size_t)h->p >= c->n)   /* as on_hit checks: never write past mark */
        return gr_diag_set(c->d, GR_ERR_PLUGIN, "wall '%s': boundary reported a bad contact "
                           "(particle %d of %zu)", c->w->name, h->p, c->n);
    c->mark[h->p] = 1;
    return GR_OK;
}

void gr_wall_candidates_free(gr_wall *w)
{
    free(w->cand);
    free(w->cr);
    for (int a = 0; a < 3; a++)
        free(w->cx[a]);
    w->cand = NULL;
    w->cr = NULL;
    memset(w->cx, 0, sizeof w->cx);
    w->ncand = 0;
    w->cand_ok = false;
}

void gr_sim_layout_changed(gr_sim *sim)
{
    for (int k = 0; k < sim->nwalls; k++)
        sim->walls[k].cand_ok = false;
    sim->ws.dirty = true;
    sim->deg_ok = false;   /* indices moved, or another list: the bounds are recounted */
}

void gr_wall_measure_normal(gr_wall *w)
{
    size_t end = offsetof(gr_boundary_ops, measure_normal) + sizeof w->ops->measure_normal;
    w->has_mnormal = w->ops->struct_size >= end && w->ops->measure_normal;
    if (w->has_mnormal)
        w->ops->measure_normal(w->slot.self, w->mnormal);
}

/* the boundary's geometry never moves (ABI 1.1 fixed) */
static bool boundary_fixed(const gr_wall *w)
{
    size_t end = offsetof(gr_boundary_ops, fixed) + sizeof w->ops->fixed;
    return w->ops->struct_size >= end && w->ops->fixed && w->ops->fixed(w->slot.self) == 1;
}

/* asked only about its candidates (unless the diagnosis switch asks about all) */
static bool wall_fixed(const gr_wall *w)
{
    return boundary_fixed(w) && !w->full_scan;
}

/* The candidates in particle id order, so that a step's contacts arrive in the order of the
 * wall's history keys (id, element) and its list needs no sort. In index order, which is
 * id order until a spatial sort moves particles, every step after such a sort sorted its
 * list through a permutation: 4.5 % of the 3D column's step at a sort cell other than its
 * packing's. The order of the contacts does not change a particle's sums (each gets at
 * most one contact per element of a wall, in the boundary's order). */
typedef struct id_at {
    int32_t id, at;
} id_at;

static int id_at_cmp(const void *a, const void *b)
{
    int32_t x = ((const id_at *)a)->id, y = ((const id_at *)b)->id;
    return (x > y) - (x < y);
}

static int order_by_id(int32_t *cand, size_t n, const int32_t *id)
{
    size_t k = 1;
    while (k < n && id[cand[k - 1]] < id[cand[k]])
        k++;
    if (k >= n)
        return GR_OK;   /* already in id order: no sort has moved the particles */
    id_at *ia = malloc(n * sizeof *ia);
    if (!ia)
        return GR_ERR_NOMEM;
    for (size_t q = 0; q < n; q++)
        ia[q] = (id_at){id[cand[q]], cand[q]};
    qsort(ia, n, sizeof *ia, id_at_cmp);
    for (size_t q = 0; q < n; q++)
        cand[q] = ia[q].at;
    free(ia);
    return GR_OK;
}

static int find_candidates(gr_sim *sim, gr_wall *w, gr_diag *d)
{
    const gr_particles *p = &sim->p;
    size_t n = p->n;
    gr_wall_candidates_free(w);
    double *grown = malloc((n + 1) * sizeof *grown);
    cand_ctx c = {.mark = calloc(n + 1, 1), .n = n, .w = w, .d = d};
    int rc = grown && c.mark ? GR_OK : GR_ERR_NOMEM;
    if (!rc) {
        for (size_t i = 0; i < n; i++)
            grown[i] = p->r[i] + sim->nb.skin;
        gr_particle_view pv = {.n = n, .dim = sim->dim, .r = grown, .time = sim->time};
        for (int a = 0; a < sim->dim; a++)
            pv.x[a] = p->x[a];
        rc = w->ops->contacts(w->slot.self, &pv, on_candidate, &c, d);
        if (rc && !d->msg[0])
            gr_diag_set(d, rc, "wall '%s': boundary failed", w->name);
    }
    free(grown);
    size_t m = 0;
    for (size_t i = 0; !rc && i < n; i++)
        m += c.mark[i];
    /* sized to the candidates: a few rows of grains per wall, not the whole scene */
    if (!rc) {
        bool ok = (w->cand = malloc((m + 1) * sizeof *w->cand)) != NULL &&
                  (w->cr = malloc((m + 1) * sizeof *w->cr)) != NULL;
        for (int a = 0; ok && a < sim->dim; a++)
            ok = (w->cx[a] = malloc((m + 1) * sizeof(double))) != NULL;
        if (!ok)
            rc = GR_ERR_NOMEM;
    }
    for (size_t i = 0; !rc && i < n; i++)
        if (c.mark[i])
            w->cand[w->ncand++] = (int32_t)i;
    free(c.mark);
    if (!rc)
        rc = order_by_id(w->cand, w->ncand, p->id);
    if (rc == GR_ERR_NOMEM)
        gr_diag_set(d, rc, "out of memory in wall '%s'", w->name);
    if (rc)
        gr_wall_candidates_free(w);
    w->cand_ok = rc == GR_OK;
    w->cand_build = sim->nb.builds;
    return rc;
}

/* GR_NEED_CONTACTS: two contacts per wall a particle can reach (a plane gives one, a grain
 * in a rough floor's pocket two): the candidates of a fixed wall, every particle of one
 * that moves */
int gr_walls_add_bounds(gr_sim *sim, int32_t *deg, gr_diag *d)
{
    for (int k = 0; k < sim->nwalls; k++) {
        gr_wall *w = &sim->walls[k];
        if (!boundary_fixed(w)) {   /* the same bounds whether or not it scans everything */
            for (size_t i = 0; i < sim->p.n; i++)
                deg[i] += 2;
            continue;
        }
        if (!w->cand_ok || w->cand_build != sim->nb.builds) {
            int rc = find_candidates(sim, w, d);
            if (rc)
                return rc;
        }
        for (size_t q = 0; q < w->ncand; q++)
            deg[w->cand[q]] += 2;
    }
    return GR_OK;
}

/* the particles wall w is asked about this step: its candidates, or all */
static int wall_view(gr_sim *sim, gr_wall *w, gr_particle_view *pv, emit_ctx *c, gr_diag *d)
{
    gr_particles *p = &sim->p;
    *pv = (gr_particle_view){.n = p->n, .dim = sim->dim, .r = p->r, .time = sim->time};
    for (int a = 0; a < sim->dim; a++)
        pv->x[a] = p->x[a];
    c->map = NULL;
    c->nview = p->n;
    if (!wall_fixed(w))
        return GR_OK;
    if (!w->cand_ok || w->cand_build != sim->nb.builds) {
        int rc = find_candidates(sim, w, d);
        if (rc)
            return rc;
    }
    for (size_t q = 0; q < w->ncand; q++) {
        int32_t i = w->cand[q];
        w->cr[q] = p->r[i];
        for (int a = 0; a < sim->dim; a++)
            w->cx[a][q] = p->x[a][i];
    }
    pv->n = w->ncand;
    pv->r = w->cr;
    for (int a = 0; a < sim->dim; a++)
        pv->x[a] = w->cx[a];
    c->map = w->cand;
    c->nview = w->ncand;
    return GR_OK;
}

int gr_walls_compute(gr_sim *sim, gr_diag *d)
{
    return gr_walls_compute_into(sim, sim->p.f, sim->p.t, d);
}

int gr_walls_compute_into(gr_sim *sim, double *const f[3], double *const t[3], gr_diag *d)
{
    size_t bidx[GR_BATCH];
    for (int wi = 0; wi < sim->nwalls; wi++) {
        gr_wall *w = &sim->walls[wi];
        size_t S = w->chain.state_size;
        const char *name = w->stats.name;
        memset(&w->stats, 0, sizeof w->stats);
        w->stats.name = name;
        w->stats.escaped = w->escaped;
        emit_ctx c = {.sim = sim, .w = w, .widx = wi, .bidx = bidx, .d = d, .f = f, .t = t};
        if (w->spare_S == S) {   /* last step's list before, as this step's room */
            c.nkeys = w->spare_keys;
            c.nhist = w->spare_hist;
            c.ncap = w->spare_cap;
        } else {
            free(w->spare_keys);
            free(w->spare_hist);
        }
        w->spare_keys = NULL;
        w->spare_hist = NULL;
        w->spare_cap = 0;
        sim->bb->wall = wi;
        gr_particle_view pv;
        int rc = wall_view(sim, w, &pv, &c, d);
        if (rc)
            return rc;
        rc = w->ops->contacts(w->slot.self, &pv, on_hit, &c, d);
        if (!rc)
            rc = flush(&c);
        if (rc) {
            free(c.nkeys);
            free(c.nhist);
            return d->msg[0] ? rc : gr_diag_set(d, rc, "wall '%s': boundary failed", w->name);
        }
        sort_new(&c, S);
        w->spare_keys = w->keys;
        w->spare_hist = w->hist;
        w->spare_cap = w->capkeys;
        w->spare_S = S;
        w->keys = c.nkeys;
        w->hist = c.nhist;
        w->nkeys = c.nn;
        w->capkeys = c.ncap;
        finish_stats(sim, w);
    }
    return GR_OK;
}

/* ---- tunnelling ----------------------------------------------------------------------- */

/* the first wall that has particle i on its outer side, or -1 */
static int escaped_through(const gr_sim *sim, size_t i)
{
    const gr_particles *p = &sim->p;
    double x[3] = {p->x[0][i], p->x[1][i], sim->dim == 3 ? p->x[2][i] : 0.0};
    for (int wi = 0; wi < sim->nwalls; wi++) {
        const gr_wall *w = &sim->walls[wi];
        if (w->ops->outside && w->ops->outside(w->slot.self, x, p->r[i]) == 1)
            return wi;
    }
    return -1;
}

static void where_str(const gr_sim *sim, size_t i, char *buf, size_t n)
{
    const gr_particles *p = &sim->p;
    if (sim->dim == 2)
        snprintf(buf, n, "(%.6g, %.6g)", p->x[0][i], p->x[1][i]);
    else
        snprintf(buf, n, "(%.6g, %.6g, %.6g)", p->x[0][i], p->x[1][i], p->x[2][i]);
}

/* A particle whose centre is outside a wall (the boundary's own outside()) has tunnelled:
 * left alone it falls for ever or is shot back by an overlap larger than its radius. Stop
 * with its id and step, or, with boundary.escape = "delete", remove it and count it on the
 * wall it crossed. One pass over the particles per wall: the caller runs it every
 * check_every steps. step is the step whose positions are checked. */
int gr_walls_escapes(gr_sim *sim, long step, gr_diag *d)
{
    gr_particles *p = &sim->p;
    unsigned char *kill = NULL;
    char at[128];
    for (size_t i = 0; i < p->n; i++) {
        int wi = escaped_through(sim, i);
        if (wi < 0)
            continue;
        gr_wall *w = &sim->walls[wi];
        where_str(sim, i, at, sizeof at);
        if (!sim->escape_delete) {
            free(kill);
            return gr_diag_set(d, GR_ERR_NUMERIC, "step %ld: particle %d escaped through wall "
                               "'%s' at %s (time step too large, or particles placed outside; "
                               "boundary.escape = \"delete\" removes them instead)", step,
                               p->id[i], w->name, at);
        }
        if (!kill && !(kill = calloc(p->n, 1)))
            return gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
        kill[i] = 1;
        w->stats.escaped = ++w->escaped;
        fprintf(sim->log, "granite: step %ld: particle %d escaped through wall '%s' at %s; "
                "deleted (%ld through '%s' so far)\n", step, p->id[i], w->name, at, w->escaped,
                w->name);
    }
    if (!kill)
        return GR_OK;
    int rc = gr_sim_remove(sim, kill, d);
    free(kill);
    return rc;
}
