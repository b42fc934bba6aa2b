/* Rolling resistance "b": viscous.
 *
 *   M = -w_hat * mu_r * r* * |F_n| * |v_w|,   |v_w| = r* |w_roll|
 *     = -mu_r * r*^2 * |F_n| * w_roll
 *
 * Ai, Chen, Rotter & Ooi, Powder Technology 206 (2011) 269-282, model type B: the torque
 * grows with the relative velocity v_w of the contact points due to rotation. Ai et al. leave
 * v_w to the particle pair; here it is taken as r* |w_roll| (r* = r_i r_j / (r_i + r_j)), the
 * speed at which the contact point of a particle of radius r* rolling at w_roll would move.
 * That choice makes mu_r a coefficient in s/m, not the dimensionless mu_r of models a and c.
 *
 * Because M is linear in w the law needs no direction and no guard at rest: w = 0 gives 0.
 */
#include <granite/plugin_util.h>

#include <math.h>

/* a plain copy of the parameters */
typedef struct model {
    double mu_r;
} model;

static const gr_param_spec params[] = {
    {"mu_r", GR_PARAM_DOUBLE, "s/m", 0.0, NULL, 0.0, GR_UNBOUNDED,
     "viscous rolling resistance coefficient. Torque M = -mu_r r*^2 |F_n| w_roll, i.e. "
     "mu_r r* |F_n| |v_w| against the rolling direction with |v_w| = r* |w_roll| the speed of "
     "the contact point due to rotation (r* = r_i r_j / (r_i + r_j), r_i at a wall); hence "
     "the unit s/m, and no default: unlike tan(psi) of models a and c it has no geometric "
     "meaning. The explicit update damps monotonically while mu_r r*^2 |F_n| dt / ieff < 1.",
     GR_PARAM_REQUIRED},
    {NULL, GR_PARAM_DOUBLE, NULL, 0.0, NULL, 0.0, 0.0, NULL, 0},
};

static int create(const gr_params *p, void **self, gr_diag *d)
{
    return gr_params_copy(p, sizeof(model), self, d);
}

/* The core promises these from our needs; a missing one is a core bug, reported, not hit. */
static int check_batch(const gr_contact_batch *b, gr_diag *d)
{
    int ok = b->fn && b->reff && b->wr[2] && b->mr[2];
    if (b->dim == 3)
        ok = ok && b->wr[0] && b->wr[1] && b->mr[0] && b->mr[1] && b->nrm[0] && b->nrm[1] &&
             b->nrm[2];
    if (!ok)
        return gr_diag_set(d, GR_ERR_PLUGIN, "rolling 'b': batch lacks an input or output array "
                           "(dim %d)", b->dim);
    return GR_OK;
}

/* 2D: rotation is about z, always perpendicular to the in-plane normal: all of it rolls. */
static void run_2d(const model *m, gr_contact_batch *b)
{
    const size_t n = b->n;
    const double mu = m->mu_r;
    const double *restrict w = b->wr[2];
    const double *restrict fn = b->fn;
    const double *restrict r = b->reff;
    double *restrict mz = b->mr[2];

    for (size_t k = 0; k < n; k++)
        mz[k] = -mu * r[k] * r[k] * fabs(fn[k]) * w[k];
}

/* 3D: the part of w along the normal is twisting, which this law does not resist. */
static void run_3d(const model *m, gr_contact_batch *b)
{
    const size_t n = b->n;
    const double mu = m->mu_r;
    const double *restrict wx = b->wr[0], *restrict wy = b->wr[1], *restrict wz = b->wr[2];
    const double *restrict nx = b->nrm[0], *restrict ny = b->nrm[1], *restrict nz = b->nrm[2];
    const double *restrict fn = b->fn;
    const double *restrict r = b->reff;
    double *restrict mx = b->mr[0], *restrict my = b->mr[1], *restrict mz = b->mr[2];

    for (size_t k = 0; k < n; k++) {
        const double wn = wx[k] * nx[k] + wy[k] * ny[k] + wz[k] * nz[k];
        const double c = mu * r[k] * r[k] * fabs(fn[k]);
        mx[k] = -c * (wx[k] - wn * nx[k]);
        my[k] = -c * (wy[k] - wn * ny[k]);
        mz[k] = -c * (wz[k] - wn * nz[k]);
    }
}

static int compute(void *self, gr_contact_batch *b, gr_diag *d)
{
    const model *m = self;
    int rc = check_batch(b, d);
    if (rc != GR_OK)
        return rc;
    if (b->dim == 2)
        run_2d(m, b);
    else
        run_3d(m, b);
    return GR_OK;
}

static const gr_plugin descriptor = {
    GR_PLUGIN_INIT(GR_KIND_ROLLING, "b", "1.0.0",
                   "viscous rolling torque, M = -mu_r r*^2 |F_n| w_roll (Ai et al. 2011 model "
                   "B, |v_w| = r* |w_roll|; mu_r in s/m)"),
    .params = params,
    .needs = GR_NEED_OMEGA | GR_NEED_FN,
    .provides = GR_PROVIDE_TORQUE,
    .create = create,
    .destroy = gr_self_free,
    .compute = compute,
};

GR_PLUGIN_EXPORT(&descriptor);
