/* Rolling resistance "a": constant directional torque (CDT).
 *
 *   M = -w_hat * mu_r * r* * |F_n|,   w = rolling part of w_i - w_j
 *
 * Ai, Chen, Rotter & Ooi, "Assessment of rolling resistance models in discrete element
 * simulations", Powder Technology 206 (2011) 269-282, model type A; the reference problem's
 * eq. (3) (after Zhou et al. 1999). LIGGGHTS ("rolling_friction cdt") uses the same law and,
 * as here, drops the twisting part (w.n) n before taking the direction.
 *
 * The raw law is a sign function of w: at rest it flips every step and makes the particle
 * jitter. The optional clamp caps each contact's torque so that the capped torques alone
 * never add rotational energy, for any number of contacts. For contact c between i and j
 * with relative rolling w_c, the cap is
 *
 *   |M_c| <= ieff_c |w_c| / (z_c dt),   z_c = max(z_i, z_j),
 *
 * z_i an upper bound on particle i's contacts in this force evaluation (the engine's
 * GR_NEED_CONTACTS: its neighbour-list pairs, plus two for each wall it is near). Why: where
 * the cap binds, M_c = -l_c w_c with l_c <= ieff_c / (z_c dt); elsewhere the raw torque is
 * smaller, l_c smaller still. One step is then w' = (1 - dt J^-1 L) w, L the graph Laplacian
 * of the l_c (a positive semi-definite block per contact: the rolling projection in 3D), J
 * the inertias. By Gershgorin the eigenvalues of dt J^-1/2 L J^-1/2 lie in
 * [0, 2 max_i dt sum_c l_c / I_i], and dt sum_c l_c <= sum_c ieff_c / z_c <= I_i because
 * ieff_c <= I_i and i has at most z_i <= z_c contacts. So every eigenvalue of the step's
 * matrix 1 - dt J^-1 L lies in [-1, 1]: the inertia-weighted norm of the spins, sum I w^2,
 * never grows under these torques, and a patch at rest stays at rest. (Between two equal
 * spheres ieff = I / 2, so there the eigenvalues stay in [0, 1]: no overshoot either.)
 * Capping each contact at ieff |w| / dt alone (earlier versions) let a particle with k
 * contacts change its spin by up to k / 2 of itself per step: an overshoot for k > 2 and
 * growth for k > 4.
 *
 * The price is a creep under a steady holding torque T: the cap binds at w = z dt T / ieff,
 * proportional to dt (model C's spring holds without it).
 */
#include <granite/plugin_util.h>

#include <math.h>
#include <stdbool.h>
#include <string.h>

/* a plain copy of the parameters, in spec order */
typedef struct model {
    double mu_r;
    double clamp;   /* 0 or 1 */
} model;

/* A rolling part below this fraction of |w| is round-off of the projection of a pure twist;
 * its direction is noise, so it gets no torque. */
#define ROLL_EPS2 1e-24

static const gr_param_spec params[] = {
    {"mu_r", GR_PARAM_DOUBLE, "1", 0.364, NULL, 0.0, GR_UNBOUNDED,
     "rolling resistance coefficient, tan of the steepest incline a sphere rests on "
     "(0.364 = tan 20 deg, the reference problem). The torque magnitude is "
     "mu_r * r* * |F_n| with r* = r_i r_j / (r_i + r_j) (r_i at a wall); 0 turns the law off.",
     0},
    {"clamp", GR_PARAM_BOOL, "1", 1.0, NULL, 0.0, 1.0,
     "true: cap |M| at ieff |w_roll| / (z dt), z a bound on the contacts of the pair's "
     "busier particle, so the torques alone never add rotational energy for any number of "
     "contacts and a particle at rest stays at rest. false: the raw law of Ai et al. "
     "model A; at rest its torque flips sign every step, so the relative spin of a resting "
     "pair oscillates about zero with a step of about mu_r r* |F_n| dt / ieff. That is the "
     "documented behaviour of the raw law, not a bug.",
     0},
    {NULL, GR_PARAM_DOUBLE, NULL, 0.0, NULL, 0.0, 0.0, NULL, 0},
};

static int create(const gr_params *p, void **self, gr_diag *d)
{
    return gr_params_copy(p, sizeof(model), self, d);
}

/* GR_EXT_NEEDS: the raw law (clamp = false) reads neither ieff nor the contact bounds, so
 * a scene with it pays for neither (the bounds are a count per neighbour build and two
 * gathers a contact, ieff two gathers and a division) */
#define NEEDS_RAW (GR_NEED_OMEGA | GR_NEED_FN)
#define NEEDS_CLAMPED (NEEDS_RAW | GR_NEED_INERTIA | GR_NEED_CONTACTS)

static const void *extension(void *self, const char *name)
{
    static const uint32_t raw = NEEDS_RAW, clamped = NEEDS_CLAMPED;
    const model *m = self;
    if (name && strcmp(name, GR_EXT_NEEDS) == 0)
        return m->clamp ? &clamped : &raw;
    return NULL;
}

/* The core promises these from our needs; a missing one is a core bug, reported, not hit. */
static int check_batch(const model *m, const gr_contact_batch *b, gr_diag *d)
{
    int ok = b->fn && b->reff && b->wr[2] && b->mr[2];
    if (b->dim == 3)
        ok = ok && b->wr[0] && b->wr[1] && b->mr[0] && b->mr[1] && b->nrm[0] && b->nrm[1] &&
             b->nrm[2];
    ok = ok && (!m->clamp || (b->ieff && b->zi && b->zj));
    if (!ok)
        return gr_diag_set(d, GR_ERR_PLUGIN, "rolling 'a': batch lacks an input or output array "
                           "(dim %d)", b->dim);
    if (m->clamp && !(b->dt > 0.0))
        return gr_diag_set(d, GR_ERR_INVALID, "rolling 'a': clamp needs dt > 0 (got %g)", b->dt);
    return GR_OK;
}

/* 2D: rotation is about z only, and z is always perpendicular to the in-plane normal, so all
 * of wr[2] is rolling. 'clamp' a literal: the raw law's torque is the raw one (the clamped
 * copy with an infinite cap gave the same bits) and reads no ieff or bounds. */
__attribute__((always_inline)) static inline void run_2d_lit(const model *m,
                                                             gr_contact_batch *b,
                                                             const bool clamp)
{
    const size_t n = b->n;
    const double mu = m->mu_r, inv_dt = clamp ? 1.0 / b->dt : 0.0;
    const double *restrict w = b->wr[2];
    const double *restrict fn = b->fn;
    const double *restrict r = b->reff;
    const double *restrict ie = b->ieff;
    const int32_t *restrict zi = b->zi, *restrict zj = b->zj;
    double *restrict mz = b->mr[2];

    for (size_t k = 0; k < n; k++) {
        const double raw = mu * r[k] * fabs(fn[k]);
        double t = raw;
        if (clamp) {
            const double z = (double)(zi[k] > zj[k] ? zi[k] : zj[k]);
            const double cap = ie[k] * fabs(w[k]) * inv_dt / z;
            t = cap < raw ? cap : raw;   /* a select, not fmin: vectorises */
        }
        mz[k] = w[k] != 0.0 ? -copysign(t, w[k]) : 0.0;   /* none at exact rest */
    }
}

static void run_2d(const model *m, gr_contact_batch *b)
{
    if (m->clamp)
        run_2d_lit(m, b, true);
    else
        run_2d_lit(m, b, false);
}

/* 3D. The arrays come in as restrict parameters: as restrict locals GCC still wanted 30
 * run-time alias checks (three outputs against ten inputs), over its limit of 10, and left
 * the loop scalar; the same operations vectorised give the same bits (sqrt and division are
 * exact in both forms). 'clamp' a literal, as in 2D. */
__attribute__((always_inline)) static inline void
roll_3d(size_t n, double mu, double inv_dt, const double *restrict wx,
        const double *restrict wy, const double *restrict wz, const double *restrict nx,
        const double *restrict ny, const double *restrict nz, const double *restrict fn,
        const double *restrict r, const double *restrict ie, const int32_t *restrict zi,
        const int32_t *restrict zj, double *restrict mx, double *restrict my,
        double *restrict mz, const bool clamp)
{
    for (size_t k = 0; k < n; k++) {
        const double wn = wx[k] * nx[k] + wy[k] * ny[k] + wz[k] * nz[k];
        const double rx = wx[k] - wn * nx[k], ry = wy[k] - wn * ny[k], rz = wz[k] - wn * nz[k];
        const double roll2 = rx * rx + ry * ry + rz * rz;
        const double full2 = wx[k] * wx[k] + wy[k] * wy[k] + wz[k] * wz[k];
        const double len = sqrt(roll2);
        const double raw = mu * r[k] * fabs(fn[k]);
        double t = raw;
        if (clamp) {
            const double z = (double)(zi[k] > zj[k] ? zi[k] : zj[k]);
            const double cap = ie[k] * len * inv_dt / z;
            t = cap < raw ? cap : raw;
        }
        /* exact rest (0 > 0 is false) and twist round-off get no torque; selects, not a
         * guarded division, so the loop stays branch-free */
        const double tk = roll2 > ROLL_EPS2 * full2 ? t : 0.0;
        const double s = tk / (len > 0.0 ? len : 1.0);
        mx[k] = -s * rx;
        my[k] = -s * ry;
        mz[k] = -s * rz;
    }
}

GR_SIMD_CLONES static void roll_3d_clamped(const model *m, gr_contact_batch *b)
{
    roll_3d(b->n, m->mu_r, 1.0 / b->dt, b->wr[0], b->wr[1], b->wr[2], b->nrm[0], b->nrm[1],
            b->nrm[2], b->fn, b->reff, b->ieff, b->zi, b->zj, b->mr[0], b->mr[1], b->mr[2],
            true);
}

GR_SIMD_CLONES static void roll_3d_raw(const model *m, gr_contact_batch *b)
{
    roll_3d(b->n, m->mu_r, 0.0, b->wr[0], b->wr[1], b->wr[2], b->nrm[0], b->nrm[1],
            b->nrm[2], b->fn, b->reff, NULL, NULL, NULL, b->mr[0], b->mr[1], b->mr[2], false);
}

static int compute(void *self, gr_contact_batch *b, gr_diag *d)
{
    const model *m = self;
    int rc = check_batch(m, b, d);
    if (rc != GR_OK)
        return rc;
    if (b->dim == 2)
        run_2d(m, b);
    else if (m->clamp)
        roll_3d_clamped(m, b);
    else
        roll_3d_raw(m, b);
    return GR_OK;
}

static const gr_plugin descriptor = {
    GR_PLUGIN_INIT(GR_KIND_ROLLING, "a", "1.1.0",
                   "constant directional torque, M = -w_hat mu_r r* |F_n| (Ai et al. 2011 model "
                   "A; reference problem eq. 3), optionally clamped so it never adds rotational energy"),
    .params = params,
    .needs = GR_NEED_OMEGA | GR_NEED_FN | GR_NEED_INERTIA | GR_NEED_CONTACTS,
    .provides = GR_PROVIDE_TORQUE,
    .create = create,
    .destroy = gr_self_free,
    .compute = compute,
    .extension = extension,
};

GR_PLUGIN_EXPORT(&descriptor);
