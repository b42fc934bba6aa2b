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
    }
    for (size_t k = 0; k < n && S; k++)
        memcpy(bb->home[k], bb->hist + k * S, S);
    return GR_OK;
}

/* n x v for the torque of a tangential force; 2D keeps only the z component */
static void apply_pairs(gr_sim *sim, gr_batch_buf *bb, size_t n)
{
    gr_particles *p = &sim->p;
    int dim = sim->dim;
    for (size_t k = 0; k < n; k++) {
        int32_t i = bb->i[k], j = bb->j[k];
        double F[3] = {0};
        for (int a = 0; a < dim; a++) {
            F[a] = bb->fn[k] * bb->nrm[a][k] + bb->ft[a][k];
            p->f[a][i] += F[a];
            p->f[a][j] -= F[a];
        }
        if (!p->rot)
            continue;
        const double nx = bb->nrm[0][k], ny = bb->nrm[1][k];
        const double fx = bb->ft[0][k], fy = bb->ft[1][k];
        if (dim == 2) {
            double c = nx * fy - ny * fx;
            p->t[2][i] += -bb->arm_i[k] * c + bb->mr[2][k];
            p->t[2][j] += -bb->arm_j[k] * c - bb->mr[2][k];
            continue;
        }
        const double nz = bb->nrm[2][k], fz = bb->ft[2][k];
        double c[3] = {ny * fz - nz * fy, nz * fx - nx * fz, nx * fy - ny * fx};
        for (int a = 0; a < 3; a++) {
            p->t[a][i] += -bb->arm_i[k] * c[a] + bb->mr[a][k];
            p->t[a][j] += -bb->arm_j[k] * c[a] - bb->mr[a][k];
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

static int flush_pairs(gr_sim *sim, size_t n, gr_diag *d)
{
    if (!n)
        return GR_OK;
    int rc = gr_batch_run(sim, sim->bb, &sim->chain, n, d);
    if (!rc)
        apply_pairs(sim, sim->bb, n);
    return rc;
}

int gr_pairs_compute(gr_sim *sim, gr_diag *d)
{
    gr_particles *p = &sim->p;
    gr_neigh *nb = &sim->nb;
    gr_batch_buf *bb = sim->bb;
    size_t S = sim->chain.state_size, nb_used = 0, ncontact = 0;
    bb->wall = -1;
    for (size_t i = 0; i < p->n; i++)
        for (size_t k = nb->start[i]; k < nb->start[i + 1]; k++) {
            int32_t j = nb->j[k];
            double dx[3] = {0}, r2 = 0, rs = p->r[i] + p->r[j];
            for (int a = 0; a < sim->dim; a++) {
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
                n[sim->dim - 1] = 1;   /* coincident centres: push apart along "up" */
            fill_pair(sim, bb, nb_used, (int32_t)i, j, n, rs - dist);
            bb->home[nb_used++] = nb->hist + k * S;
            ncontact++;
            if (nb_used == GR_BATCH) {
                int rc = flush_pairs(sim, nb_used, d);
                if (rc)
                    return rc;
                nb_used = 0;
            }
        }
    sim->ncontacts = ncontact;
    return flush_pairs(sim, nb_used, d);
}
