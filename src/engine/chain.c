/* Running a contact chain on a batch: the batch's arrays bound to its buffers, history
 * gathered in, each slot's compute in the order normal -> damping -> tangential -> rolling,
 * history scattered back. Particle pairs (pairs.c) and wall contacts (walls.c) share it. */
#include "engine/internal.h"

#include <stdlib.h>
#include <string.h>

static const char *slot_names[GR_SLOTS] = {"normal", "damping", "tangential", "rolling"};

const char *gr_slot_name(int slot)
{
    return slot >= 0 && slot < GR_SLOTS ? slot_names[slot] : "?";
}

void gr_values_free(gr_value *v, int n)
{
    for (int k = 0; v && k < n; k++)
        free((void *)v[k].vec);
    free(v);
}

void gr_slot_release(gr_slot *slot)
{
    if (slot->desc && slot->self)
        slot->desc->destroy(slot->self);
    gr_values_free(slot->values, slot->nvalues);
    memset(slot, 0, sizeof *slot);
}

void gr_chain_release(gr_chain *ch, const gr_chain *inherit)
{
    for (int s = 0; s < GR_SLOTS; s++) {
        if (inherit && ch->slot[s].self == inherit->slot[s].self)
            continue;
        gr_slot_release(&ch->slot[s]);
    }
}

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

/* GR_NEED_CONTACTS: each contact's particles' bounds (a wall's side: 1) */
static void fill_bounds(const gr_sim *sim, gr_batch_buf *bb, const gr_chain *ch, size_t n)
{
    gr_contact_batch *b = &bb->b;
    if (!(ch->needs & GR_NEED_CONTACTS)) {
        b->zi = b->zj = NULL;
        return;
    }
    for (size_t k = 0; k < n; k++) {
        bb->zi[k] = sim->deg[bb->i[k]];
        bb->zj[k] = bb->j[k] >= 0 ? sim->deg[bb->j[k]] : 1;
    }
    b->zi = bb->zi;
    b->zj = bb->zj;
}

/* A law that fails stops the run, with or without a message of its own (ABI 1.2): the
 * status is the plugin's when it is one of gr_status, else GR_ERR_PLUGIN. */
static int compute_failed(const gr_sim *sim, const gr_slot *sl, int s, int rc, gr_diag *d)
{
    int status = rc > 0 && rc <= GR_ERR_INTERRUPTED ? rc : GR_ERR_PLUGIN;
    if (!d->msg[0])
        gr_diag_set(d, status, "compute failed (status %d) without a message", rc);
    d->status = status;
    return gr_diag_prefix(d, "step %ld: %s '%s' (%s)", sim->step, gr_slot_name(s),
                          sl->desc->name, sl->file);
}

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
    fill_bounds(sim, bb, ch, n);
    /* guard steps only (guards.c): inputs sane, and which slot made a non-finite value */
    if (sim->guard.now && gr_guard_inputs(sim, bb, n, d))
        return d->status;
    for (int s = 0; s < GR_SLOTS; s++) {
        const gr_slot *sl = &ch->slot[s];
        if (!sl->desc)
            continue;
        b->state = bb->hist + sl->state_offset;
        b->state_stride = S;
        d->msg[0] = 0;
        int rc = sl->desc->compute(sl->self, b, d);
        if (rc)
            return compute_failed(sim, sl, s, rc, d);
        if (sim->guard.now && gr_guard_outputs(sim, bb, sl, s, n, d))
            return d->status;
    }
    if (S)
        gr_hist_scatter(bb, n, S);
    return GR_OK;
}

void gr_hist_gather(gr_batch_buf *bb, size_t n, size_t S)
{
    for (size_t k = 0; k < n; k++)
        gr_copy_words(bb->hist + k * S, bb->home[k], S);
}

void gr_hist_scatter(const gr_batch_buf *bb, size_t n, size_t S)
{
    for (size_t k = 0; k < n; k++)
        gr_copy_words(bb->home[k], bb->hist + k * S, S);
}

