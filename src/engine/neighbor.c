/* Neighbour search: cell lists feeding a Verlet list with a skin. Rebuilt when some particle
 * has moved more than half the skin since the last build. The cell edge comes from the
 * largest radius, so polydisperse packings are searched correctly. Each pair owns a block of
 * contact history, carried across rebuilds by looking the pair up in the old list. Pairs
 * are oriented by particle id (i has the lower id), which survives the periodic spatial
 * sort of the particle arrays (gr_neigh_sort) that keeps neighbours close in memory. */
#include "internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef struct grid {
    double lo[3], h;
    long nc[3];
    size_t ncells;
    size_t *start;   /* ncells + 1 */
    int32_t *item;
} grid;

static long cell_coord(const grid *g, double x, int a)
{
    double c = (x - g->lo[a]) / g->h;   /* clamped in double: NaN or far off never overflows */
    return !(c >= 0) ? 0 : c >= (double)g->nc[a] ? g->nc[a] - 1 : (long)c;
}

static size_t cell_of(const grid *g, const gr_particles *p, size_t i)
{
    size_t c = 0;
    for (int a = p->dim - 1; a >= 0; a--)
        c = c * (size_t)g->nc[a] + (size_t)cell_coord(g, p->x[a][i], a);
    return c;
}

static int grid_build(grid *g, const gr_particles *p, double cut)
{
    double hi[3] = {0};
    for (int a = 0; a < p->dim; a++) {
        g->lo[a] = INFINITY;
        hi[a] = -INFINITY;
        for (size_t i = 0; i < p->n; i++) {
            g->lo[a] = fmin(g->lo[a], p->x[a][i]);
            hi[a] = fmax(hi[a], p->x[a][i]);
        }
        if (!isfinite(hi[a] - g->lo[a]))   /* no particles, or one at infinity: one row */
            g->lo[a] = hi[a] = 0;
    }
    /* a scattered gas would ask for too many cells: coarsen until the grid is O(N); counted
     * in double, so a far-flung particle cannot overflow the count */
    /* no particles (or none with a radius) give a cut of 0: any edge will do for an empty
     * or one-cell grid, while 0 would make every count NaN and the loop below endless */
    g->h = cut > 0 && isfinite(cut) ? cut : 1.0;
    for (;;) {
        double cells = 1, nc[3];
        for (int a = 0; a < p->dim; a++)
            cells *= nc[a] = floor((hi[a] - g->lo[a]) / g->h) + 1;
        if (cells <= (double)(4 * p->n + 64)) {
            for (int a = 0; a < p->dim; a++)
                g->nc[a] = (long)nc[a];
            g->ncells = (size_t)cells;
            break;
        }
        g->h *= 1.5;
    }
    g->start = calloc(g->ncells + 1, sizeof *g->start);
    g->item = malloc((p->n + 1) * sizeof *g->item);
    size_t *cellof = malloc((p->n + 1) * sizeof *cellof);
    if (!g->start || !g->item || !cellof) {
        free(cellof);
        return GR_ERR_NOMEM;
    }
    for (size_t i = 0; i < p->n; i++)
        g->start[(cellof[i] = cell_of(g, p, i)) + 1]++;
    for (size_t c = 0; c < g->ncells; c++)
        g->start[c + 1] += g->start[c];
    size_t *fill = malloc((g->ncells + 1) * sizeof *fill);
    if (!fill) {
        free(cellof);
        return GR_ERR_NOMEM;
    }
    memcpy(fill, g->start, (g->ncells + 1) * sizeof *fill);
    for (size_t i = 0; i < p->n; i++)
        g->item[fill[cellof[i]]++] = (int32_t)i;
    free(fill);
    free(cellof);
    return GR_OK;
}

static int push_pair(gr_neigh *nb, int32_t j)
{
    if (nb->npairs == nb->cap_pairs) {
        size_t cap = nb->cap_pairs ? 2 * nb->cap_pairs : 1024;
        int32_t *jj = realloc(nb->j, cap * sizeof *jj);
        if (!jj)
            return GR_ERR_NOMEM;
        nb->j = jj;
        nb->cap_pairs = cap;
    }
    nb->j[nb->npairs++] = j;
    return GR_OK;
}

static void sort_row(int32_t *a, size_t n)
{
    for (size_t k = 1; k < n; k++) {
        int32_t v = a[k];
        size_t m = k;
        for (; m > 0 && a[m - 1] > v; m--)
            a[m] = a[m - 1];
        a[m] = v;
    }
}

/* candidates of i: particles j > i in the 3^dim cells around i's cell */
static int scan_row(gr_neigh *nb, const grid *g, const gr_particles *p, size_t i)
{
    long c[3] = {0}, lo[3] = {0}, hi[3] = {0};
    for (int a = 0; a < 3; a++) {
        c[a] = a < p->dim ? cell_coord(g, p->x[a][i], a) : 0;
        lo[a] = a < p->dim && c[a] > 0 ? c[a] - 1 : c[a];
        hi[a] = a < p->dim && c[a] + 1 < g->nc[a] ? c[a] + 1 : c[a];
    }
    for (long cz = lo[2]; cz <= hi[2]; cz++)
        for (long cy = lo[1]; cy <= hi[1]; cy++)
            for (long cx = lo[0]; cx <= hi[0]; cx++) {
                size_t cell = (size_t)cx + (size_t)g->nc[0] * ((size_t)cy +
                              (size_t)(p->dim == 3 ? g->nc[1] : 1) * (size_t)cz);
                for (size_t q = g->start[cell]; q < g->start[cell + 1]; q++) {
                    int32_t j = g->item[q];
                    /* each pair once, oriented by id (not index), so that reordering the
                     * particles never flips a pair and its history stays valid */
                    if (p->id[j] <= p->id[i])
                        continue;
                    double r2 = 0, cut = p->r[i] + p->r[j] + nb->skin;
                    for (int a = 0; a < p->dim; a++) {
                        double dx = p->x[a][i] - p->x[a][j];
                        r2 += dx * dx;
                    }
                    if (r2 < cut * cut && push_pair(nb, j))
                        return GR_ERR_NOMEM;
                }
            }
    return GR_OK;
}

/* each pair's row, for the pair scan (pairs.c scan_pairs): a loop over rows paid a
 * mispredicted exit for every row of four pairs or so */
static int fill_rows(gr_neigh *nb)
{
    int32_t *row = realloc(nb->row, (nb->npairs + 1) * sizeof *row);
    if (!row)
        return GR_ERR_NOMEM;
    nb->row = row;
    for (size_t i = 0; i < nb->nrows; i++)
        for (size_t k = nb->start[i]; k < nb->start[i + 1]; k++)
            row[k] = (int32_t)i;
    return GR_OK;
}

/* copy the history of pairs that were in the old list */
static void carry_history(gr_neigh *nb, const size_t *ostart, const int32_t *oj,
                          const unsigned char *ohist, const unsigned char *otouch,
                          size_t orows, size_t state_size)
{
    for (size_t i = 0; i < nb->nrows && i < orows; i++) {
        size_t a = ostart[i], b = ostart[i + 1];
        for (size_t k = nb->start[i]; k < nb->start[i + 1]; k++) {
            while (a < b && oj[a] < nb->j[k])
                a++;
            if (a < b && oj[a] == nb->j[k] && otouch[a]) {
                nb->touch[k] = 1;
                memcpy(nb->hist + k * state_size, ohist + a * state_size, state_size);
            }
        }
    }
}

int gr_neigh_build(gr_neigh *nb, const gr_particles *p, size_t state_size, gr_diag *d)
{
    double rmax = 0;
    for (size_t i = 0; i < p->n; i++)
        rmax = fmax(rmax, p->r[i]);
    grid g = {0};
    nb->near_ok = false;
    if (grid_build(&g, p, 2 * rmax + nb->skin))
        goto nomem;
    size_t *ostart = nb->start, orows = nb->nrows;
    int32_t *oj = nb->j;
    unsigned char *ohist = nb->hist, *otouch = nb->touch;
    nb->start = malloc((p->n + 1) * sizeof *nb->start);
    nb->j = NULL;
    nb->npairs = nb->cap_pairs = 0;
    if (!nb->start)
        goto nomem;
    nb->start[0] = 0;
    for (size_t i = 0; i < p->n; i++) {
        if (scan_row(nb, &g, p, i))
            goto nomem;
        nb->start[i + 1] = nb->npairs;
        if (nb->npairs > nb->start[i])   /* nb->j is NULL until the first pair: no offset */
            sort_row(nb->j + nb->start[i], nb->npairs - nb->start[i]);
    }
    nb->nrows = p->n;
    nb->touch = calloc(nb->npairs + 1, 1);
    nb->hist = calloc(nb->npairs * state_size + 1, 1);
    if (!nb->touch || !nb->hist || fill_rows(nb))
        goto nomem;
    if (ostart)
        carry_history(nb, ostart, oj, ohist, otouch, orows, state_size);
    free(ostart);
    free(oj);
    free(ohist);
    free(otouch);
    free(g.start);
    free(g.item);
    for (int a = 0; a < p->dim; a++)
        memcpy(p->x0[a], p->x[a], p->n * sizeof(double));
    nb->builds++;
    return GR_OK;
nomem:
    free(g.start);
    free(g.item);
    return gr_diag_set(d, GR_ERR_NOMEM, "out of memory building the neighbour list (%zu "
                       "particles)", p->n);
}

/* ---- the near pairs ------------------------------------------------------------------ */

static int near_reserve(gr_neigh *nb, size_t need)
{
    if (need <= nb->cap_near)
        return GR_OK;
    size_t cap = need + need / 2 + 64;
    int32_t **a[3] = {&nb->near_i, &nb->near_j, &nb->near_k};
    for (int q = 0; q < 3; q++) {
        int32_t *g = realloc(*a[q], cap * sizeof *g);
        if (!g)
            return GR_ERR_NOMEM;
        *a[q] = g;
    }
    nb->cap_near = cap;
    return GR_OK;
}

/* The pairs whose gap is below margin now. A pair left out is not touching now, so what
 * the scan would do to it this step is done here: a contact that ended forgets its
 * history. */
int gr_neigh_near(gr_neigh *nb, const gr_particles *p, double margin, size_t state_size,
                  gr_diag *d)
{
    const double *x = p->x[0], *y = p->x[1], *z = p->dim == 3 ? p->x[2] : NULL;
    size_t m = 0;
    nb->near_ok = false;
    if (near_reserve(nb, nb->npairs / 2 + 1))
        goto nomem;
    for (size_t k = 0; k < nb->npairs; k++) {
        int32_t i = nb->row[k], j = nb->j[k];
        double dx = x[i] - x[j], dy = y[i] - y[j], dz = z ? z[i] - z[j] : 0.0;
        double reach = p->r[i] + p->r[j] + margin;
        if (dx * dx + dy * dy + dz * dz < reach * reach) {
            if (m == nb->cap_near && near_reserve(nb, m + 1))
                goto nomem;
            nb->near_i[m] = i;
            nb->near_j[m] = j;
            nb->near_k[m++] = (int32_t)k;
        } else if (nb->touch[k]) {
            nb->touch[k] = 0;
            memset(nb->hist + k * state_size, 0, state_size);
        }
    }
    nb->nnear = m;
    nb->near_ok = true;
    nb->near_refreshes++;
    return GR_OK;
nomem:
    return gr_diag_set(d, GR_ERR_NOMEM, "out of memory listing the near pairs (%zu pairs)",
                       nb->npairs);
}

/* the first near pair whose list index is k or more */
size_t gr_neigh_near_first(const gr_neigh *nb, size_t k)
{
    size_t lo = 0, hi = nb->nnear;
    while (lo < hi) {
        size_t mid = (lo + hi) / 2;
        if ((size_t)nb->near_k[mid] < k)
            lo = mid + 1;
        else
            hi = mid;
    }
    return lo;
}

bool gr_neigh_stale(const gr_neigh *nb, const gr_particles *p)
{
    return !nb->start || nb->nrows != p->n;
}

void gr_neigh_free(gr_neigh *nb)
{
    free(nb->start);
    free(nb->j);
    free(nb->row);
    free(nb->hist);
    free(nb->touch);
    free(nb->near_i);
    free(nb->near_j);
    free(nb->near_k);
    memset(nb, 0, sizeof *nb);
}

/* Particles were removed (kill[i] != 0) and the rest renumbered in order: renumber the list
 * the same way so contact history survives the deletion. Order is kept, so rows stay
 * sorted and the list remains a valid "old list" for the next build. */
int gr_neigh_compact(gr_neigh *nb, const unsigned char *kill, size_t n_old, size_t state_size,
                     gr_diag *d)
{
    if (!nb->start || nb->nrows != n_old)
        return GR_OK;
    int32_t *map = malloc((n_old + 1) * sizeof *map);
    if (!map)
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
    int32_t next = 0;
    for (size_t i = 0; i < n_old; i++)
        map[i] = kill[i] ? -1 : next++;
    size_t out = 0, row = 0;
    for (size_t i = 0; i < n_old; i++) {
        size_t a = nb->start[i], b = nb->start[i + 1];
        if (kill[i])
            continue;
        nb->start[row] = out;
        for (size_t k = a; k < b; k++) {
            if (map[nb->j[k]] < 0)
                continue;
            nb->j[out] = map[nb->j[k]];
            nb->touch[out] = nb->touch[k];
            memmove(nb->hist + out * state_size, nb->hist + k * state_size, state_size);
            out++;
        }
        row++;
    }
    nb->start[row] = out;
    nb->nrows = row;
    nb->npairs = out;
    nb->near_ok = false;
    free(map);
    return fill_rows(nb) ? gr_diag_set(d, GR_ERR_NOMEM, "out of memory") : GR_OK;
}

/* ---- spatial sort ------------------------------------------------------------------------ */

typedef struct key_idx {
    uint64_t key;
    int32_t idx;
} key_idx;

static int cmp_key(const void *a, const void *b)
{
    const key_idx *x = a, *y = b;
    return x->key < y->key ? -1 : x->key > y->key ? 1 : x->idx - y->idx;
}

/* order[k] = old index of the particle that goes to place k: cells of a coarse grid in
 * row-major order, so particles that touch sit close in every array */
static int sort_order(const gr_particles *p, double cell, int32_t *order)
{
    key_idx *ki = malloc((p->n + 1) * sizeof *ki);
    if (!ki)
        return GR_ERR_NOMEM;
    double lo[3] = {INFINITY, INFINITY, INFINITY};
    for (int a = 0; a < p->dim; a++)
        for (size_t i = 0; i < p->n; i++)
            lo[a] = fmin(lo[a], p->x[a][i]);
    for (size_t i = 0; i < p->n; i++) {
        uint64_t key = 0;
        for (int a = p->dim - 1; a >= 0; a--) {
            double c = floor((p->x[a][i] - lo[a]) / cell);
            key = key * 2097152u + (uint64_t)(c < 0 ? 0 : c > 2097151 ? 2097151 : c);
        }
        ki[i].key = key;
        ki[i].idx = (int32_t)i;
    }
    qsort(ki, p->n, sizeof *ki, cmp_key);
    for (size_t k = 0; k < p->n; k++)
        order[k] = ki[k].idx;
    free(ki);
    return GR_OK;
}

typedef struct pair_rec {
    int32_t i, j;
    size_t old;
} pair_rec;

static int cmp_pair(const void *a, const void *b)
{
    const pair_rec *x = a, *y = b;
    return x->i != y->i ? (x->i < y->i ? -1 : 1) : (x->j < y->j ? -1 : x->j > y->j);
}

/* renumber the list to the new particle order: rows and columns through where[] */
static int permute_list(gr_neigh *nb, const int32_t *where, size_t state_size, gr_diag *d)
{
    size_t np = nb->npairs;
    pair_rec *pr = malloc((np + 1) * sizeof *pr);
    unsigned char *hist = malloc(np * state_size + 1), *touch = malloc(np + 1);
    int32_t *jj = malloc((np + 1) * sizeof *jj);
    size_t *start = calloc(nb->nrows + 1, sizeof *start);
    if (!pr || !hist || !touch || !jj || !start) {
        free(pr), free(hist), free(touch), free(jj), free(start);
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory sorting particles");
    }
    for (size_t i = 0; i < nb->nrows; i++)
        for (size_t k = nb->start[i]; k < nb->start[i + 1]; k++)
            pr[k] = (pair_rec){where[i], where[nb->j[k]], k};
    qsort(pr, np, sizeof *pr, cmp_pair);
    for (size_t k = 0; k < np; k++) {
        start[pr[k].i + 1]++;
        jj[k] = pr[k].j;
        touch[k] = nb->touch[pr[k].old];
        memcpy(hist + k * state_size, nb->hist + pr[k].old * state_size, state_size);
    }
    for (size_t i = 0; i < nb->nrows; i++)
        start[i + 1] += start[i];
    free(pr);
    free(nb->start), free(nb->j), free(nb->hist), free(nb->touch);
    nb->start = start;
    nb->j = jj;
    nb->hist = hist;
    nb->touch = touch;
    nb->cap_pairs = np;
    nb->near_ok = false;
    return fill_rows(nb) ? gr_diag_set(d, GR_ERR_NOMEM, "out of memory sorting particles")
                         : GR_OK;
}

int gr_neigh_sort(gr_neigh *nb, gr_particles *p, size_t state_size, gr_diag *d)
{
    if (p->n < 2)
        return GR_OK;
    double rmax = 0;
    for (size_t i = 0; i < p->n; i++)
        rmax = fmax(rmax, p->r[i]);
    int32_t *order = malloc(p->n * sizeof *order), *where = malloc(p->n * sizeof *where);
    int rc = order && where ? sort_order(p, 2 * rmax + nb->skin, order) : GR_ERR_NOMEM;
    if (!rc) {
        for (size_t k = 0; k < p->n; k++)
            where[order[k]] = (int32_t)k;
        rc = gr_particles_permute(p, order);
    }
    if (!rc && nb->start && nb->nrows == p->n)
        rc = permute_list(nb, where, state_size, d);
    free(order);
    free(where);
    nb->sorts++;
    return rc == GR_ERR_NOMEM ? gr_diag_set(d, rc, "out of memory sorting particles") : rc;
}
