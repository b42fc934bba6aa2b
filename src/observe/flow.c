/* The velocity field of a 2D flow on a regular grid: sampled at instants (the mean velocity
 * of the particles in each cell, none where a cell holds fewer than three), averaged over a
 * window of samples, and analysed: the stream function, the circulation, the vortex centre
 * and the strain rate inside and outside its core. */
#include <granite/granite.h>

#include <math.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

struct gr_flow_field {
    double box[4];
    int gx, gy;
    double *u, *v;             /* [sample][cell]; NaN where a cell had no mean */
    int nsamp, cap;
};

int gr_flow_field_new(const double box[4], double cell, gr_flow_field **out, gr_diag *d)
{
    *out = NULL;
    gr_flow_field *ff = calloc(1, sizeof *ff);
    if (!ff)
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
    memcpy(ff->box, box, sizeof ff->box);
    /* at least 8 cells across and 4 up so the gradients have interior cells; at most 200 */
    double w = box[2] - box[0], h = box[3] - box[1];
    ff->gx = (int)fmax(8, fmin(200, w / cell));
    ff->gy = (int)fmax(4, fmin(200, h / cell));
    *out = ff;
    return GR_OK;
}

void gr_flow_field_free(gr_flow_field *ff)
{
    if (!ff)
        return;
    free(ff->u);
    free(ff->v);
    free(ff);
}

int gr_flow_field_samples(const gr_flow_field *ff) { return ff->nsamp; }

void gr_flow_field_grid(const gr_flow_field *ff, int *gx, int *gy, double *hx)
{
    *gx = ff->gx;
    *gy = ff->gy;
    *hx = (ff->box[2] - ff->box[0]) / ff->gx;
}

/* room for cap samples */
static int reserve(gr_flow_field *ff, int cap)
{
    if (cap <= ff->cap)
        return GR_OK;
    size_t cells = (size_t)ff->gx * (size_t)ff->gy;
    double *u = realloc(ff->u, (size_t)cap * cells * sizeof *u);
    if (u)
        ff->u = u;
    double *v = realloc(ff->v, (size_t)cap * cells * sizeof *v);
    if (v)
        ff->v = v;
    if (!u || !v)
        return GR_ERR_NOMEM;
    ff->cap = cap;
    return GR_OK;
}

static int grow(gr_flow_field *ff)
{
    return ff->nsamp < ff->cap ? GR_OK : reserve(ff, ff->cap ? 2 * ff->cap : 64);
}

/* layout: box (4 doubles), int32 gx, gy, nsamp, then u and v (nsamp * gx * gy doubles) */
#define FF_HEAD (4 * sizeof(double) + 3 * sizeof(int32_t))

int gr_flow_field_save(const gr_flow_field *ff, void **data, size_t *n, gr_diag *d)
{
    size_t cells = (size_t)ff->gx * (size_t)ff->gy * (size_t)ff->nsamp;
    size_t len = FF_HEAD + 2 * cells * sizeof(double);
    unsigned char *p = malloc(len);
    if (!p)
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory saving the flow field");
    int32_t g[3] = {ff->gx, ff->gy, ff->nsamp};
    memcpy(p, ff->box, sizeof ff->box);
    memcpy(p + sizeof ff->box, g, sizeof g);
    if (cells) {
        memcpy(p + FF_HEAD, ff->u, cells * sizeof(double));
        memcpy(p + FF_HEAD + cells * sizeof(double), ff->v, cells * sizeof(double));
    }
    *data = p;
    *n = len;
    return GR_OK;
}

int gr_flow_field_load(const void *data, size_t n, const char *what, gr_flow_field **out,
                       gr_diag *d)
{
    const unsigned char *p = data;
    int32_t g[3];
    *out = NULL;
    if (n < FF_HEAD)
        return gr_diag_set(d, GR_ERR_INVALID, "%s: the flow field is truncated (%zu bytes)",
                           what, n);
    memcpy(g, p + 4 * sizeof(double), sizeof g);
    /* the grid's own bounds (8..200 by 4..200) before any size is computed from it */
    if (g[0] < 8 || g[0] > 200 || g[1] < 4 || g[1] > 200 || g[2] < 0 ||
        n != FF_HEAD + 2 * (size_t)g[0] * (size_t)g[1] * (size_t)g[2] * sizeof(double))
        return gr_diag_set(d, GR_ERR_INVALID, "%s: not a flow field (grid %d x %d, %d samples, "
                           "%zu bytes)", what, g[0], g[1], g[2], n);
    gr_flow_field *ff = calloc(1, sizeof *ff);
    if (!ff)
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
    memcpy(ff->box, p, sizeof ff->box);
    ff->gx = g[0];
    ff->gy = g[1];
    size_t cells = (size_t)g[0] * (size_t)g[1] * (size_t)g[2];
    if (reserve(ff, g[2] > 64 ? g[2] : 64)) {
        gr_flow_field_free(ff);
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
    }
    ff->nsamp = g[2];
    if (cells) {
        memcpy(ff->u, p + FF_HEAD, cells * sizeof(double));
        memcpy(ff->v, p + FF_HEAD + cells * sizeof(double), cells * sizeof(double));
    }
    *out = ff;
    return GR_OK;
}

int gr_flow_field_sample(gr_flow_field *ff, const gr_sim *sim, gr_diag *d)
{
    if (grow(ff))
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory sampling the flow field");
    size_t cells = (size_t)ff->gx * (size_t)ff->gy;
    double *u = ff->u + (size_t)ff->nsamp * cells, *v = ff->v + (size_t)ff->nsamp * cells;
    int *cnt = calloc(cells, sizeof *cnt);
    memset(u, 0, cells * sizeof *u);
    memset(v, 0, cells * sizeof *v);
    const double *x = gr_sim_field(sim, GR_FIELD_POSITION, 0);
    const double *y = gr_sim_field(sim, GR_FIELD_POSITION, 1);
    const double *vx = gr_sim_field(sim, GR_FIELD_VELOCITY, 0);
    const double *vy = gr_sim_field(sim, GR_FIELD_VELOCITY, 1);
    double hx = (ff->box[2] - ff->box[0]) / ff->gx, hy = (ff->box[3] - ff->box[1]) / ff->gy;
    for (size_t i = 0; cnt && i < gr_sim_count(sim); i++) {
        int cx = (int)((x[i] - ff->box[0]) / hx), cy = (int)((y[i] - ff->box[1]) / hy);
        if (cx < 0 || cy < 0 || cx >= ff->gx || cy >= ff->gy)
            continue;
        size_t c = (size_t)cy * ff->gx + (size_t)cx;
        u[c] += vx[i];
        v[c] += vy[i];
        cnt[c]++;
    }
    for (size_t c = 0; c < cells; c++) {   /* a cell with few particles has no mean */
        u[c] = cnt && cnt[c] >= 3 ? u[c] / cnt[c] : NAN;
        v[c] = cnt && cnt[c] >= 3 ? v[c] / cnt[c] : NAN;
    }
    free(cnt);
    ff->nsamp++;
    return GR_OK;
}

/* the mean over samples [from, to), NaN in a cell empty in more than half of them */
static void mean_field(const gr_flow_field *ff, int from, int to, double *U, double *V)
{
    size_t cells = (size_t)ff->gx * (size_t)ff->gy;
    for (size_t c = 0; c < cells; c++) {
        double su = 0, sv = 0;
        int n = 0;
        for (int k = from; k < to; k++) {
            double u = ff->u[(size_t)k * cells + c], v = ff->v[(size_t)k * cells + c];
            if (!isnan(u)) {
                su += u;
                sv += v;
                n++;
            }
        }
        int need = (to - from + 1) / 2;
        U[c] = n >= need && n > 0 ? su / n : NAN;
        V[c] = n >= need && n > 0 ? sv / n : NAN;
    }
}

/* central difference of f along axis (0 x, 1 y) at cell (i, j); NaN at the field's edge */
static double diff(const gr_flow_field *ff, const double *f, int i, int j, int axis, double h)
{
    int i0 = axis ? i : i - 1, i1 = axis ? i : i + 1, j0 = axis ? j - 1 : j,
        j1 = axis ? j + 1 : j;
    if (i0 < 0 || j0 < 0 || i1 >= ff->gx || j1 >= ff->gy)
        return NAN;
    return (f[j1 * ff->gx + i1] - f[j0 * ff->gx + i0]) / (2 * h);
}

/* stream function from the floor up: u = dpsi/dy, so closed streamlines are its level sets
 * and the vortex centre is its extremum */
static void stream_function(const gr_flow_field *ff, const double *U, double hy, double *psi)
{
    for (int i = 0; i < ff->gx; i++) {
        double acc = 0;
        for (int j = 0; j < ff->gy; j++) {
            double u = U[j * ff->gx + i];
            acc += isnan(u) ? 0 : u * hy;
            psi[j * ff->gx + i] = isnan(u) ? NAN : acc;
        }
    }
}

/* the core: cells inside the closed streamline at `level` of the extremum; outside: the
 * others at least `edge` cells from the box's sides and floor (the walls' shear layers) */
static void core_strain(const gr_flow_field *ff, const double *psi, const double *D,
                        double level, int edge, gr_vortex *vx)
{
    double sin_ = 0, sout = 0;
    int nin = 0, nout = 0;
    for (int j = 0; j < ff->gy; j++)
        for (int i = 0; i < ff->gx; i++) {
            size_t c = (size_t)j * ff->gx + i;
            if (isnan(D[c]) || isnan(psi[c]))
                continue;
            bool inside = fabs(psi[c]) >= level * fabs(vx->psi_max) && psi[c] * vx->psi_max > 0;
            if (inside) {
                sin_ += D[c];
                nin++;
            } else if (i >= edge && i < ff->gx - edge && j >= edge) {
                sout += D[c];
                nout++;
            }
        }
    vx->d_in = nin ? sin_ / nin : NAN;
    vx->d_out = nout ? sout / nout : NAN;
}

gr_vortex gr_flow_field_vortex(const gr_flow_field *ff, int from, int to, double core_level,
                               int edge)
{
    gr_vortex vx = {0};
    size_t cells = (size_t)ff->gx * (size_t)ff->gy;
    double *U = malloc(cells * sizeof *U), *V = malloc(cells * sizeof *V);
    double *psi = malloc(cells * sizeof *psi), *D = malloc(cells * sizeof *D);
    to = to > ff->nsamp ? ff->nsamp : to;
    if (!U || !V || !psi || !D || from < 0 || from >= to)
        goto done;
    mean_field(ff, from, to, U, V);
    double hx = (ff->box[2] - ff->box[0]) / ff->gx, hy = (ff->box[3] - ff->box[1]) / ff->gy;
    stream_function(ff, U, hy, psi);
    for (int j = 0; j < ff->gy; j++)
        for (int i = 0; i < ff->gx; i++) {
            size_t c = (size_t)j * ff->gx + i;
            double ux = diff(ff, U, i, j, 0, hx), uy = diff(ff, U, i, j, 1, hy);
            double vxx = diff(ff, V, i, j, 0, hx), vy = diff(ff, V, i, j, 1, hy);
            D[c] = sqrt(ux * ux + vy * vy + 0.5 * (uy + vxx) * (uy + vxx));
            if (!isnan(vxx - uy))
                vx.circulation += (vxx - uy) * hx * hy;
            if (!isnan(psi[c]) && fabs(psi[c]) > fabs(vx.psi_max)) {
                vx.psi_max = psi[c];
                vx.cx = ff->box[0] + (i + 0.5) * hx;
                vx.cy = ff->box[1] + (j + 0.5) * hy;
                vx.valid = 1;
            }
        }
    core_strain(ff, psi, D, core_level, edge, &vx);
    vx.sense = vx.circulation > 0 ? 1 : -1;
done:
    free(U);
    free(V);
    free(psi);
    free(D);
    return vx;
}
