/* Particle storage, structure of arrays. Only the fields a scene needs are allocated: no z
 * in 2D, no spin or torque when no law reads angular velocity. Storage holds no global state
 * so that ghost copies (domain decomposition) can live in a second instance. */
#include "internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static int grow(double **a, size_t cap)
{
    double *b = realloc(*a, cap * sizeof *b);
    if (!b)
        return GR_ERR_NOMEM;
    *a = b;
    return GR_OK;
}

static int grow_i(int32_t **a, size_t cap)
{
    int32_t *b = realloc(*a, cap * sizeof *b);
    if (!b)
        return GR_ERR_NOMEM;
    *a = b;
    return GR_OK;
}

/* every allocated double array, for growing and freeing in one place */
static int arrays(gr_particles *p, double **list[32])
{
    int n = 0;
    for (int a = 0; a < p->dim; a++) {
        list[n++] = &p->x[a];
        list[n++] = &p->v[a];
        list[n++] = &p->f[a];
        list[n++] = &p->x0[a];
    }
    if (p->rot) {
        int a0 = p->dim == 2 ? 2 : 0;
        for (int a = a0; a < 3; a++) {
            list[n++] = &p->w[a];
            list[n++] = &p->t[a];
        }
    }
    list[n++] = &p->r;
    list[n++] = &p->m;
    list[n++] = &p->inv_m;
    if (p->rot)
        list[n++] = &p->inv_i;
    return n;
}

/* every array to exactly cap entries */
static int resize_all(gr_particles *p, size_t cap)
{
    double **list[32];
    int n = arrays(p, list);
    for (int k = 0; k < n; k++)
        if (grow(list[k], cap))
            return GR_ERR_NOMEM;
    if (grow_i(&p->id, cap) || grow_i(&p->mat, cap) || grow_i(&p->layer, cap))
        return GR_ERR_NOMEM;
    p->cap = cap;
    return GR_OK;
}

int gr_particles_reserve(gr_particles *p, size_t cap)
{
    return cap <= p->cap ? GR_OK : resize_all(p, cap);
}

/* capacity down to the count, once a scene's particles are all made: growth by doubling
 * would otherwise keep up to twice the memory for the whole run */
int gr_particles_shrink(gr_particles *p)
{
    size_t cap = p->n > 0 ? p->n : 1;
    return cap >= p->cap ? GR_OK : resize_all(p, cap);
}

int gr_particles_init(gr_particles *p, int dim, bool rot, size_t cap)
{
    memset(p, 0, sizeof *p);
    p->dim = dim;
    p->rot = rot;
    return gr_particles_reserve(p, cap ? cap : 64);
}

int gr_particles_add(gr_particles *p, const double *x, double r, double density, int mat,
                     int layer)
{
    if (p->n == p->cap && gr_particles_reserve(p, 2 * p->cap))
        return GR_ERR_NOMEM;
    size_t k = p->n++;
    for (int a = 0; a < p->dim; a++) {
        p->x[a][k] = p->x0[a][k] = x[a];
        p->v[a][k] = p->f[a][k] = 0;
    }
    /* spheres in 2D too, as in the paper: the plane problem keeps 3D mass and inertia */
    double m = 4.0 / 3.0 * M_PI * r * r * r * density;
    p->r[k] = r;
    p->m[k] = m;
    p->inv_m[k] = 1.0 / m;
    if (p->rot) {
        for (int a = p->dim == 2 ? 2 : 0; a < 3; a++)
            p->w[a][k] = p->t[a][k] = 0;
        p->inv_i[k] = 1.0 / (0.4 * m * r * r);
    }
    p->id[k] = (int32_t)k;
    p->mat[k] = mat;
    p->layer[k] = layer;
    return GR_OK;
}

/* Compact the arrays, keeping order; ids travel with the particles. */
void gr_particles_remove_if(gr_particles *p, const unsigned char *kill)
{
    double **list[32];
    int n = arrays(p, list);
    size_t out = 0;
    for (size_t k = 0; k < p->n; k++) {
        if (kill[k])
            continue;
        if (out != k) {
            for (int a = 0; a < n; a++)
                (*list[a])[out] = (*list[a])[k];
            p->id[out] = p->id[k];
            p->mat[out] = p->mat[k];
            p->layer[out] = p->layer[k];
        }
        out++;
    }
    p->n = out;
}

void gr_particles_free(gr_particles *p)
{
    double **list[32];
    int n = arrays(p, list);
    for (int k = 0; k < n; k++)
        free(*list[k]);
    free(p->id);
    free(p->mat);
    free(p->layer);
    memset(p, 0, sizeof *p);
}

/* place k receives the particle that was at order[k] */
int gr_particles_permute(gr_particles *p, const int32_t *order)
{
    double **list[32];
    int n = arrays(p, list);
    double *tmp = malloc((p->n + 1) * sizeof *tmp);
    int32_t *itmp = malloc((p->n + 1) * sizeof *itmp);
    if (!tmp || !itmp) {
        free(tmp);
        free(itmp);
        return GR_ERR_NOMEM;
    }
    for (int a = 0; a < n; a++) {
        double *arr = *list[a];
        for (size_t k = 0; k < p->n; k++)
            tmp[k] = arr[order[k]];
        memcpy(arr, tmp, p->n * sizeof *tmp);
    }
    int32_t *ia[3] = {p->id, p->mat, p->layer};
    for (int a = 0; a < 3; a++) {
        for (size_t k = 0; k < p->n; k++)
            itmp[k] = ia[a][order[k]];
        memcpy(ia[a], itmp, p->n * sizeof *itmp);
    }
    free(tmp);
    free(itmp);
    return GR_OK;
}
