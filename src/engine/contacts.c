/* Contacts between particles for the outputs: how many each particle touches (from the
 * neighbour list's touch flags, after the pass, never inside it) and the touching pairs
 * with their forces. The pair pass records a batch's forces only while a reader asked for
 * them (gr_sim_record_pair_forces): with recording off it tests one pointer a batch. */
#include "engine/internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void gr_sim_contact_counts(const gr_sim *sim, int32_t *out)
{
    const gr_neigh *nb = &sim->nb;
    size_t n = sim->p.n;
    memset(out, 0, n * sizeof *out);
    if (!nb->start || nb->nrows != n)   /* no list for these particles: no contacts known */
        return;
    for (size_t i = 0; i < n; i++)
        for (size_t k = nb->start[i]; k < nb->start[i + 1]; k++)
            if (nb->touch[k]) {
                out[i]++;
                out[nb->j[k]]++;
            }
}

void gr_sim_record_pair_forces(gr_sim *sim, int on)
{
    sim->rec_on = on != 0;
}

/* the pass binds each worker's batch buffer to its record, emptied */
void gr_pair_rec_open(gr_sim *sim)
{
    for (int w = 0; w < GR_MAX_THREADS; w++) {
        gr_batch_buf *bb = w == 0 ? sim->bb : sim->wbb[w];
        if (bb)
            bb->rec = sim->rec_on ? &sim->rec[w] : NULL;
        sim->rec[w].n = 0;
    }
}

void gr_pair_rec_close(gr_sim *sim, int rc)
{
    sim->force_pass++;
    if (sim->rec_on && rc == GR_OK)
        sim->rec_pass = sim->force_pass;
}

static int rec_reserve(gr_pair_rec *r, size_t need)
{
    if (need <= r->cap)
        return GR_OK;
    size_t cap = need + need / 2 + GR_BATCH;
    int32_t *a = realloc(r->id_i, cap * sizeof *a);
    if (a)
        r->id_i = a;
    int32_t *b = a ? realloc(r->id_j, cap * sizeof *b) : NULL;
    if (b)
        r->id_j = b;
    double *c = b ? realloc(r->fn, cap * sizeof *c) : NULL;
    if (c)
        r->fn = c;
    double *e = c ? realloc(r->ft, cap * sizeof *e) : NULL;
    if (!e)
        return GR_ERR_NOMEM;
    r->ft = e;
    r->cap = cap;
    return GR_OK;
}

int gr_pair_rec_add(gr_pair_rec *r, const gr_sim *sim, const gr_batch_buf *bb, size_t n)
{
    if (rec_reserve(r, r->n + n))
        return GR_ERR_NOMEM;
    const int32_t *id = sim->p.id;
    for (size_t k = 0; k < n; k++) {
        double t2 = 0;
        for (int a = 0; a < sim->dim; a++)
            t2 += bb->ft[a][k] * bb->ft[a][k];
        r->id_i[r->n + k] = id[bb->i[k]];
        r->id_j[r->n + k] = id[bb->j[k]];
        r->fn[r->n + k] = bb->fn[k];
        r->ft[r->n + k] = sqrt(t2);
    }
    r->n += n;
    return GR_OK;
}

void gr_pair_rec_free(gr_sim *sim)
{
    for (int w = 0; w < GR_MAX_THREADS; w++) {
        gr_pair_rec *r = &sim->rec[w];
        free(r->id_i);
        free(r->id_j);
        free(r->fn);
        free(r->ft);
        memset(r, 0, sizeof *r);
    }
    free(sim->pairs);
    sim->pairs = NULL;
    sim->npairs_out = sim->cap_pairs_out = 0;
}

static int by_pair(const void *a, const void *b)
{
    const gr_pair_force *x = a, *y = b;
    if (x->i != y->i)
        return x->i < y->i ? -1 : 1;
    return x->j < y->j ? -1 : x->j > y->j;
}

static int pairs_reserve(gr_sim *sim, size_t n)
{
    if (n <= sim->cap_pairs_out)
        return GR_OK;
    gr_pair_force *p = realloc(sim->pairs, (n + n / 4 + 16) * sizeof *p);
    if (!p)
        return GR_ERR_NOMEM;
    sim->pairs = p;
    sim->cap_pairs_out = n + n / 4 + 16;
    return GR_OK;
}

/* the workers' records, ids turned back into today's indices (a pair whose particle was
 * deleted since is dropped) */
static int merge_records(gr_sim *sim, int32_t *index_of, size_t nid)
{
    size_t total = 0, m = 0;
    for (int w = 0; w < GR_MAX_THREADS; w++)
        total += sim->rec[w].n;
    if (pairs_reserve(sim, total))
        return GR_ERR_NOMEM;
    for (int w = 0; w < GR_MAX_THREADS; w++) {
        const gr_pair_rec *r = &sim->rec[w];
        for (size_t k = 0; k < r->n; k++) {
            size_t a = (size_t)r->id_i[k], b = (size_t)r->id_j[k];
            if (a >= nid || b >= nid || index_of[a] < 0 || index_of[b] < 0)
                continue;
            int32_t i = index_of[a], j = index_of[b];
            sim->pairs[m++] = (gr_pair_force){i < j ? i : j, i < j ? j : i, r->fn[k], r->ft[k]};
        }
    }
    sim->npairs_out = m;
    return GR_OK;
}

/* the touching pairs of the neighbour list, without forces */
static int touching_pairs(gr_sim *sim)
{
    const gr_neigh *nb = &sim->nb;
    size_t n = sim->p.n, m = 0;
    bool ok = nb->start && nb->nrows == n;
    if (ok && pairs_reserve(sim, nb->npairs))
        return GR_ERR_NOMEM;
    for (size_t i = 0; ok && i < n; i++)
        for (size_t k = nb->start[i]; k < nb->start[i + 1]; k++)
            if (nb->touch[k]) {
                int32_t j = nb->j[k];
                sim->pairs[m++] = (gr_pair_force){(int32_t)i < j ? (int32_t)i : j,
                                                  (int32_t)i < j ? j : (int32_t)i, NAN, NAN};
            }
    sim->npairs_out = m;
    return GR_OK;
}

static int pairs_from_records(gr_sim *sim)
{
    int32_t idmax = -1;
    for (size_t i = 0; i < sim->p.n; i++)
        idmax = sim->p.id[i] > idmax ? sim->p.id[i] : idmax;
    size_t nid = (size_t)idmax + 1;
    int32_t *index_of = malloc((nid ? nid : 1) * sizeof *index_of);
    if (!index_of)
        return GR_ERR_NOMEM;
    memset(index_of, 0xff, nid * sizeof *index_of);   /* -1: no such particle */
    for (size_t i = 0; i < sim->p.n; i++)
        index_of[sim->p.id[i]] = (int32_t)i;
    int rc = merge_records(sim, index_of, nid);
    free(index_of);
    return rc;
}

int gr_sim_pair_forces(gr_sim *sim, const gr_pair_force **out, size_t *n, int *recorded,
                       gr_diag *d)
{
    gr_sim_settle(sim);   /* a deferred reduction leaves the touch flags as they are */
    bool rec = sim->forces_valid && sim->rec_pass == sim->force_pass && sim->rec_pass;
    int rc = rec ? pairs_from_records(sim) : touching_pairs(sim);
    if (rc)
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory listing the %zu particles' "
                           "contacts", sim->p.n);
    /* workers' records come in the order their chunks were taken: sorted, the list is the
     * same whoever ran what */
    if (sim->npairs_out > 1)   /* (an empty list may have no buffer yet) */
        qsort(sim->pairs, sim->npairs_out, sizeof *sim->pairs, by_pair);
    sim->pairs_pass = sim->force_pass;
    *out = sim->pairs;
    *n = sim->npairs_out;
    if (recorded)
        *recorded = rec;
    return GR_OK;
}
