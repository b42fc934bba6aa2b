/* Rolling resistance "c": elastic-plastic spring-dashpot (EPSD).
 *
 * Ai, Chen, Rotter & Ooi, "Assessment of rolling resistance models in discrete element
 * simulations", Powder Technology 206 (2011) 269-282, model type C (after Iwashita & Oda 1998):
 *
 *   M_k += -k_r w_roll dt                 spring on the incremental relative rolling rotation
 *   |M_k| <= M_m = mu_r r* |F_n|          full mobilisation: the spring slides at M_m
 *   M_d = -C_r w_roll  below M_m, 0 at M_m  (Ai's f = 0 in model C)
 *   M   = M_k + M_d
 *   k_r = kr_factor * k_n * mu_r^2 * r*^2  (Ai et al.: kr_factor = 2.25, stated for 3D)
 *
 * k_n is the secant normal stiffness F_n / delta: Ai et al. state the law for a linear
 * spring (F_n = k_n delta, where secant and tangent agree), and LIGGGHTS's epsd takes the
 * k_n of its Hertz model, F_n = k_n delta with k_n = 4/3 E* sqrt(R* delta). The batch's
 * kn is the tangent dF_n/ddelta (2 E* sqrt(R* delta) for Hertz), so k_n = kn / p for a
 * normal law F_n ~ delta^p (p from the chain: 1.5 for Hertz, 1 for linear).
 *   C_r = damping * 2 sqrt(I_r k_r)
 *
 * The same law as LIGGGHTS "rolling_friction epsd" (2.25 fixed, k_n its Hertz secant) and
 * "epsd3" (the prefactor is the user's coeffRollingStiffness).
 *
 * 2D. I found no 2D prefactor in the sources I could check: LIGGGHTS applies 2.25 in 2D as
 * well, and Iwashita & Oda's disc model (LIGGGHTS "epsd2") ties k_r to the tangential
 * stiffness, k_r = k_t r*^2, which a rolling slot cannot see. So the prefactor is the
 * parameter kr_factor, 2.25 by default in both dimensions.
 *
 * I_r. Ai et al. take the moment of inertia about the contact point,
 * I_r = [1/(I_i + m_i r_i^2) + 1/(I_j + m_j r_j^2)]^-1 (LIGGGHTS: 1.4 m r^2 per sphere).
 * The batch carries ieff = I_i I_j / (I_i + I_j). For solid spheres I + m r^2 = 3.5 I, so
 * I_r = 3.5 ieff exactly, for any two radii and at walls; granite's particles are solid
 * spheres in 2D and 3D, so that is what is used. For other bodies it is an approximation
 * (discs: I_r = 3 ieff, so C_r comes out sqrt(3.5/3) = 8% high).
 *
 * 3D state. The stored spring torque must stay a rolling torque when the contact normal turns
 * (the pair rolls round each other), so each step it is projected onto the current tangent
 * plane and rescaled to its old length, as LAMMPS "rolling sds" does with its rolling
 * displacement; LIGGGHTS epsd keeps the vector unrotated.
 */
#include <granite/plugin_util.h>

#include <math.h>

/* a plain copy of the parameters, in spec order, then the normal law's exponent */
typedef struct model {
    double mu_r, damping, kr_factor;
    double exponent;   /* F_n ~ delta^p: the secant stiffness is the batch's kn / p */
} model;

/* I_r / ieff for solid spheres, see the head of the file */
#define IR_PER_IEFF 3.5

static const gr_param_spec params[] = {
    {"mu_r", GR_PARAM_DOUBLE, "1", 0.364, NULL, 0.0, GR_UNBOUNDED,
     "rolling resistance coefficient, tan of the steepest incline a sphere rests on "
     "(0.364 = tan 20 deg). The spring torque saturates at the full-mobilisation torque "
     "mu_r r* |F_n| (r* = r_i r_j / (r_i + r_j), r_i at a wall), and it sets the rolling "
     "stiffness k_r = kr_factor k_n mu_r^2 r*^2 (k_n: secant stiffness F_n / delta of the "
     "normal law, as LIGGGHTS epsd). "
     "0 turns the law off.",
     0},
    {"damping", GR_PARAM_DOUBLE, "1", 0.3, NULL, 0.0, 1.0,
     "rolling viscous damping ratio eta_r: C_r = eta_r 2 sqrt(I_r k_r), damping torque "
     "-C_r w_roll while the spring is below full mobilisation, none once it slides (Ai et al. "
     "model C). I_r = 3.5 ieff, the moment of inertia about the contact point of Ai et al., "
     "exact for solid spheres.",
     0},
    {"kr_factor", GR_PARAM_DOUBLE, "1", 2.25, NULL, 0.0, GR_UNBOUNDED,
     "prefactor of the rolling stiffness k_r = kr_factor k_n mu_r^2 r*^2. 2.25 is Ai et al.'s "
     "value, stated for 3D (LIGGGHTS epsd uses it in 2D too); no 2D value was found in the "
     "literature checked, so set it here for discs if you have one.",
     0},
    {NULL, GR_PARAM_DOUBLE, NULL, 0.0, NULL, 0.0, 0.0, NULL, 0},
};

static int create(const gr_params *p, void **self, gr_diag *d)
{
    int rc = gr_params_copy(p, sizeof(model), self, d);
    if (rc == GR_OK)
        ((model *)*self)->exponent = p->normal_exponent > 0.0 ? p->normal_exponent : 1.0;
    return rc;
}

/* The core promises these from our needs; a missing one is a core bug, reported, not hit. */
static int check_batch(const gr_contact_batch *b, gr_diag *d)
{
    int ok = b->fn && b->kn && b->reff && b->ieff && b->wr[2] && b->mr[2];
    if (b->dim == 3)
        ok = ok && b->wr[0] && b->wr[1] && b->mr[0] && b->mr[1] && b->nrm[0] && b->nrm[1] &&
             b->nrm[2];
    if (!ok)
        return gr_diag_set(d, GR_ERR_PLUGIN, "rolling 'c': batch lacks an input or output array "
                           "(dim %d)", b->dim);
    if (b->n > 0 && (!b->state || b->state_stride < 3 * sizeof(double)))
        return gr_diag_set(d, GR_ERR_PLUGIN, "rolling 'c': contact state missing or too small "
                           "(stride %zu bytes, need %zu)", b->state_stride, 3 * sizeof(double));
    if (!(b->dt > 0.0))
        return gr_diag_set(d, GR_ERR_INVALID, "rolling 'c': needs dt > 0 (got %g)", b->dt);
    return GR_OK;
}

static double *state_at(const gr_contact_batch *b, size_t k)
{
    return (double *)((char *)b->state + k * b->state_stride);
}

/* Rolling stiffness and damping coefficient of one contact, from the secant normal
 * stiffness F_n / delta = kn / p (the batch's kn is the tangent dF_n/ddelta). A softening
 * normal law may report k_n < 0; the spring then has no stiffness rather than a NaN
 * damping. */
static void coefficients(const model *m, double kn, double r, double ie, double *kr,
                         double *cr)
{
    const double ks = (kn > 0.0 ? kn : 0.0) / m->exponent;
    *kr = m->kr_factor * ks * m->mu_r * m->mu_r * r * r;
    *cr = m->damping * 2.0 * sqrt(IR_PER_IEFF * ie * *kr);
}

/* 2D: one axis (z), all of it rolling; the spring is the scalar state[2]. */
static void run_2d(const model *m, gr_contact_batch *b)
{
    const size_t n = b->n;
    const double dt = b->dt;
    const double *restrict w = b->wr[2];
    const double *restrict fn = b->fn;
    const double *restrict kn = b->kn;
    const double *restrict r = b->reff;
    const double *restrict ie = b->ieff;
    double *restrict mz = b->mr[2];

    for (size_t k = 0; k < n; k++) {
        double *restrict s = state_at(b, k);
        double kr, cr;
        coefficients(m, kn[k], r[k], ie[k], &kr, &cr);
        const double cap = m->mu_r * r[k] * fabs(fn[k]);
        double mk = s[2] - kr * w[k] * dt;
        const int full = fabs(mk) > cap;
        if (full)
            mk = copysign(cap, mk);
        s[2] = mk;
        mz[k] = mk - (full ? 0.0 : cr) * w[k];
    }
}

/* Turn the stored spring into the tangent plane of normal nv, keeping its length. */
static void carry_to_plane(double *restrict s, const double nv[3])
{
    const double sn = s[0] * nv[0] + s[1] * nv[1] + s[2] * nv[2];
    const double old2 = s[0] * s[0] + s[1] * s[1] + s[2] * s[2];
    double p[3];
    for (int a = 0; a < 3; a++)
        p[a] = s[a] - sn * nv[a];
    const double new2 = p[0] * p[0] + p[1] * p[1] + p[2] * p[2];
    /* a spring lying along the normal has no rolling direction left: it is dropped */
    const double scale = new2 > 0.0 ? sqrt(old2 / new2) : 0.0;
    for (int a = 0; a < 3; a++)
        s[a] = p[a] * scale;
}

static void run_3d(const model *m, gr_contact_batch *b)
{
    const size_t n = b->n;
    const double dt = b->dt;
    const double *restrict fn = b->fn;
    const double *restrict kn = b->kn;
    const double *restrict r = b->reff;
    const double *restrict ie = b->ieff;
    const double *restrict nx = b->nrm[0], *restrict ny = b->nrm[1], *restrict nz = b->nrm[2];
    const double *restrict wx = b->wr[0], *restrict wy = b->wr[1], *restrict wz = b->wr[2];
    double *restrict mx = b->mr[0], *restrict my = b->mr[1], *restrict mz = b->mr[2];

    for (size_t k = 0; k < n; k++) {
        double *restrict s = state_at(b, k);
        const double nv[3] = {nx[k], ny[k], nz[k]};
        const double w[3] = {wx[k], wy[k], wz[k]};
        const double wn = w[0] * nv[0] + w[1] * nv[1] + w[2] * nv[2];
        double wroll[3], mk[3];
        for (int a = 0; a < 3; a++)
            wroll[a] = w[a] - wn * nv[a];   /* the normal part is twisting */

        double kr, cr;
        coefficients(m, kn[k], r[k], ie[k], &kr, &cr);
        carry_to_plane(s, nv);
        for (int a = 0; a < 3; a++)
            mk[a] = s[a] - kr * wroll[a] * dt;

        const double cap = m->mu_r * r[k] * fabs(fn[k]);
        const double mag = sqrt(mk[0] * mk[0] + mk[1] * mk[1] + mk[2] * mk[2]);
        const int full = mag > cap;
        const double shrink = full ? cap / mag : 1.0;
        const double c = full ? 0.0 : cr;
        for (int a = 0; a < 3; a++)
            s[a] = mk[a] * shrink;
        mx[k] = s[0] - c * wroll[0];
        my[k] = s[1] - c * wroll[1];
        mz[k] = s[2] - c * wroll[2];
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
    GR_PLUGIN_INIT(GR_KIND_ROLLING, "c", "1.1.0",
                   "elastic-plastic spring-dashpot rolling torque (EPSD, Ai et al. 2011 model "
                   "C): spring k_r capped at mu_r r* |F_n|, viscous damping below the cap"),
    .params = params,
    .state_size = 3 * sizeof(double),
    .needs = GR_NEED_OMEGA | GR_NEED_FN | GR_NEED_KN | GR_NEED_INERTIA,
    .provides = GR_PROVIDE_TORQUE,
    .create = create,
    .destroy = gr_self_free,
    .compute = compute,
};

GR_PLUGIN_EXPORT(&descriptor);
