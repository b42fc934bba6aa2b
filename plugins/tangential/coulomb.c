/* Coulomb friction with a history spring (Cundall-Strack), optionally Mindlin-stiffened.
 *
 * The per-contact state is the tangential spring elongation s (3 doubles in 3D; in 2D one
 * signed length along the in-plane tangent)
 * and, for Mindlin contacts, the stiffness of the previous step. Each step:
 *   0. (Mindlin) if kt has grown since the last step, scale s by kt_old / kt so that the
 *      force kt s does not change (see "Loading" below);
 *   1. rotate s into the current tangent plane, keeping its length, so that a contact
 *      which rolls round a grain keeps its stored elastic energy instead of shedding the
 *      normal component of s;
 *   2. s += vt dt;
 *   3. ft = -kt s - gamma_t vt;
 *   4. if |ft| > mu |fn|, scale ft onto the cone and move s to the spring length that,
 *      with the dashpot, gives exactly that force: s = -(ft + gamma_t vt) / kt. Keeping
 *      the dashpot part out of s means the spring is never charged with viscous force, so
 *      it does not spring back once the sliding stops (the LAMMPS granular update).
 *
 * Stiffness: a constant kt > 0, or kt = 0 for Mindlin's kt = 8 G* sqrt(R* delta) with
 * 1/G* = 2 (2 - nu_i)(1 + nu_i) / E_i + 2 (2 - nu_j)(1 + nu_j) / E_j from the materials.
 * 'E' and 'nu' override every material's values there, as in hertz, so the two laws can be
 * switched together in stiffness studies; with a constant kt they would be ignored, so they
 * are refused.
 *
 * Loading (step 0): with F = -kt(delta) s alone, a growing overlap at a fixed elongation
 * raises the force and charges the spring with (1/2) s^2 d(kt) of energy that no work paid
 * for. A passive contact then creates energy: an elastic, sticking oblique impact left the
 * contact point ~1 % faster than it came (tests/test_oblique.c). Mindlin & Deresiewicz
 * (1953): the rim that a normal-load increase adds to the contact area carries no traction,
 * so the tangential force stays as it was; the scaling does exactly that, and stored energy
 * (1/2) kt s^2 = F^2 / (2 kt) can only fall with it. On unloading s is kept and the force
 * falls with kt, which releases energy to the microslip at the shrinking rim (LAMMPS's
 * mindlin_rescale/force treats both directions the same way).
 */
#include <granite/plugin_util.h>

#include <float.h>
#include <math.h>
#include <stdbool.h>
#include <stdlib.h>

enum { P_MU, P_KT, P_GAMMA_T, P_E, P_NU };

static const gr_param_spec spec[] = {
    {"mu", GR_PARAM_DOUBLE, "1", 0.5, NULL, 0.0, GR_UNBOUNDED, "sliding friction coefficient",
     0},
    {"kt", GR_PARAM_DOUBLE, "N/m", 0.0, "Mindlin 8 G* sqrt(R* delta)", 0.0, GR_UNBOUNDED,
     "tangential spring stiffness; 0 = Mindlin 8 G* sqrt(R* delta) from the materials", 0},
    {"gamma_t", GR_PARAM_DOUBLE, "N s/m", 0.0, NULL, 0.0, GR_UNBOUNDED, "tangential dashpot",
     0},
    {"E", GR_PARAM_DOUBLE, "Pa", 0.0, "the materials' E", 0.0, GR_UNBOUNDED,
     "Young's modulus for every material in Mindlin's G* (only with kt = 0)", 0},
    {"nu", GR_PARAM_DOUBLE, "1", 0.0, "the materials' nu", -1.0, 0.5,
     "Poisson's ratio for every material in Mindlin's G* (only with kt = 0)",
     GR_PARAM_MIN_EXCLUSIVE},
    {NULL, 0, NULL, 0.0, NULL, 0.0, 0.0, NULL, 0}
};

typedef struct coulomb {
    double mu, kt, gamma_t;
    gr_pair_table g8;   /* no table (v NULL) for constant kt, else 8 G* per material pair */
} coulomb;

static int invalid(const gr_params *p, gr_diag *d, const char *what, double value,
                   const char *must)
{
    return gr_params_refuse(p, d, GR_ERR_INVALID, "tangential 'coulomb': '%s' = %g (must be %s)",
                            what, value, must);
}

static int check_scalars(const gr_params *p, gr_diag *d)
{
    const gr_value *v = p->v;
    if (!(v[P_MU].num >= 0.0))
        return invalid(p, d, "mu", v[P_MU].num, ">= 0");
    if (!(v[P_KT].num >= 0.0))
        return invalid(p, d, "kt", v[P_KT].num, ">= 0 (0 = Mindlin)");
    if (!(v[P_GAMMA_T].num >= 0.0))
        return invalid(p, d, "gamma_t", v[P_GAMMA_T].num, ">= 0");
    if (v[P_KT].num > 0.0 && v[P_E].given)
        return invalid(p, d, "E", v[P_E].num, "unset when 'kt' > 0");
    if (v[P_KT].num > 0.0 && v[P_NU].given)
        return invalid(p, d, "nu", v[P_NU].num, "unset when 'kt' > 0");
    if (v[P_E].given && !(v[P_E].num > 0.0))
        return invalid(p, d, "E", v[P_E].num, "> 0");
    if (v[P_NU].given && !(v[P_NU].num > -1.0 && v[P_NU].num <= 0.5))
        return invalid(p, d, "nu", v[P_NU].num, "in (-1, 0.5]");
    return GR_OK;
}

/* Shear compliance c = 2 (2 - nu)(1 + nu) / E, so that 1/G* = c_i + c_j. */
static double shear_compliance(double e, double nu)
{
    return 2.0 * (2.0 - nu) * (1.0 + nu) / e;
}

static int mindlin_table(const gr_params *p, coulomb *c, gr_diag *d)
{
    if (p->n_materials < 1 && !(p->v[P_E].given && p->v[P_NU].given))
        return gr_params_refuse(p, d, GR_ERR_INVALID, "tangential 'coulomb': 'kt' = 0 "
                                "(Mindlin) needs materials, or both 'E' and 'nu'");
    return gr_pair_table_create(&c->g8, p, "tangential 'coulomb'", P_E, P_NU, shear_compliance,
                                8.0, d);
}

static void destroy(void *self)
{
    coulomb *c = self;
    if (c)
        gr_pair_table_free(&c->g8);
    free(c);
}

static int create(const gr_params *p, void **self, gr_diag *d)
{
    int rc = check_scalars(p, d);
    if (rc != GR_OK)
        return rc;
    coulomb *c = calloc(1, sizeof *c);
    if (!c)
        return gr_diag_set(d, GR_ERR_NOMEM, "tangential 'coulomb': out of memory");
    c->mu = p->v[P_MU].num;
    c->kt = p->v[P_KT].num;
    c->gamma_t = p->v[P_GAMMA_T].num;
    if (c->kt == 0.0 && (rc = mindlin_table(p, c, d)) != GR_OK) {
        destroy(c);
        return rc;
    }
    *self = c;
    return GR_OK;
}

/* One contact's update (steps 1-4 above) on 3-vectors; 2D callers pass zero z parts,
 * which stay zero. Written without branches (selects only, divisions done up front) so
 * that the loops calling it can be if-converted and vectorised. */
static inline void slide(double s[3], const double nv[3], const double v[3], double kt,
                         double mu_fn, double gt, double dt, double f[3])
{
    double old2 = s[0] * s[0] + s[1] * s[1] + s[2] * s[2];
    double sn = s[0] * nv[0] + s[1] * nv[1] + s[2] * nv[2];
    for (int a = 0; a < 3; a++)
        s[a] -= sn * nv[a];
    double new2 = s[0] * s[0] + s[1] * s[1] + s[2] * s[2];
    /* DBL_MIN keeps 0/0 out when s lay along the new normal: then s is 0 and stays 0 */
    double keep = sqrt(old2 / (new2 + DBL_MIN));
    for (int a = 0; a < 3; a++) {
        s[a] = s[a] * keep + v[a] * dt;
        f[a] = -kt * s[a] - gt * v[a];
    }
    double f2 = f[0] * f[0] + f[1] * f[1] + f[2] * f[2];
    double r = mu_fn / sqrt(f2 + DBL_MIN);
    double scale = r < 1.0 ? r : 1.0;
    /* s = -(scale f + gt v) / kt, written so that s stays bit-identical while sticking;
     * kt is 0 only for a Mindlin contact at zero overlap, where there is no spring */
    double inv_kt = 1.0 / kt;
    double back = kt > 0.0 ? (scale - 1.0) * gt * inv_kt : 0.0;
    for (int a = 0; a < 3; a++) {
        f[a] *= scale;
        s[a] = scale * s[a] + back * v[a];
    }
}

static double *slot(const gr_contact_batch *b, size_t k)
{
    return (double *)((char *)b->state + k * b->state_stride);
}

/* Step 0, Mindlin only: st[3] holds last step's kt (0 for a new contact, whose s is 0) */
static inline void keep_force_on_loading(double st[4], double kt)
{
    double kp = st[3];
    double keep = kt > kp && kp > 0.0 ? kp / kt : 1.0;
    for (int a = 0; a < 3; a++)
        st[a] *= keep;
    st[3] = kt;
}

/* kt for contact k: constant, or Mindlin from the pair table. 'mindlin' is a literal at
 * each call site, so the test folds away in each copy of the loops. */
static inline double stiffness(const coulomb *c, const gr_contact_batch *b, size_t k,
                               int mindlin)
{
    if (!mindlin)
        return c->kt;
    return c->g8.v[b->mi[k] * c->g8.n + b->mj[k]] * sqrt(b->reff[k] * b->delta[k]);
}

static inline void compute3(const coulomb *c, gr_contact_batch *b, int mindlin)
{
    const size_t n = b->n;
    const double mu = c->mu, gt = c->gamma_t, dt = b->dt;
    const double *restrict n0 = b->nrm[0], *restrict n1 = b->nrm[1], *restrict n2 = b->nrm[2];
    const double *restrict v0 = b->vt[0], *restrict v1 = b->vt[1], *restrict v2 = b->vt[2];
    const double *restrict fn = b->fn;
    double *restrict f0 = b->ft[0], *restrict f1 = b->ft[1], *restrict f2 = b->ft[2];
    for (size_t k = 0; k < n; k++) {
        double nv[3] = {n0[k], n1[k], n2[k]}, v[3] = {v0[k], v1[k], v2[k]}, f[3];
        double *st = slot(b, k), kt = stiffness(c, b, k, mindlin);
        if (mindlin)
            keep_force_on_loading(st, kt);
        slide(st, nv, v, kt, mu * fabs(fn[k]), gt, dt, f);
        f0[k] = f[0];
        f1[k] = f[1];
        f2[k] = f[2];
    }
}

/* Steps 0-3 of a 3D contact, shared by the two loops below (inlined, so each stays one
 * vectorised loop): kt, the force kept as the overlap grows (keep_force_on_loading), the
 * spring turned into the tangent plane with its length kept, and the step's increment.
 * The spring goes to s, kt to the history's fourth double. */
__attribute__((always_inline)) static inline double
spring3(double g8, double dt, double reff, double delta, double *restrict st, double nx,
        double ny, double nz, double vx, double vy, double vz, double s[3])
{
    double kt = g8 * sqrt(reff * delta), kp = st[3];
    double load = ((kt > kp) & (kp > 0.0)) ? kp / (kt > 0.0 ? kt : 1.0) : 1.0;
    double s0 = st[0] * load, s1 = st[1] * load, s2 = st[2] * load;
    st[3] = kt;
    double old2 = s0 * s0 + s1 * s1 + s2 * s2;
    double sn = s0 * nx + s1 * ny + s2 * nz;
    s0 -= sn * nx;
    s1 -= sn * ny;
    s2 -= sn * nz;
    double new2 = s0 * s0 + s1 * s1 + s2 * s2;
    double keep = sqrt(old2 / (new2 + DBL_MIN));
    s[0] = s0 * keep + vx * dt;
    s[1] = s1 * keep + vy * dt;
    s[2] = s2 * keep + vz * dt;
    return kt;
}

/* The common 3D case as its own loops, like compute2_fast: one material (g8 a constant),
 * Mindlin kt, coulomb the only slot with history (a literal stride of 4 doubles: s and the
 * last kt), only locals and restrict arrays, selects instead of branches, so GCC
 * vectorises the update (its square roots and divisions two contacts at a time with
 * SSE2). Each contact gets the operations of keep_force_on_loading and slide in their
 * order, so the bits are theirs. This loop is the one with a dashpot; compute3_nodash
 * below the one without. */
GR_SIMD_CLONES static void compute3_dash(size_t n, double g8, double mu, double gt, double dt,
                          const double *restrict reff, const double *restrict delta,
                          const double *restrict fn, const double *restrict n0,
                          const double *restrict n1, const double *restrict n2,
                          const double *restrict v0, const double *restrict v1,
                          const double *restrict v2, double *restrict f0,
                          double *restrict f1, double *restrict f2, double *restrict st)
{
    for (size_t k = 0; k < n; k++) {
        double vx = v0[k], vy = v1[k], vz = v2[k], sp[3];
        double kt = spring3(g8, dt, reff[k], delta[k], st + 4 * k, n0[k], n1[k], n2[k], vx, vy,
                            vz, sp);
        double s0 = sp[0], s1 = sp[1], s2 = sp[2];
        double fx = -kt * s0 - gt * vx, fy = -kt * s1 - gt * vy, fz = -kt * s2 - gt * vz;
        /* step 4: onto the cone */
        double ff = fx * fx + fy * fy + fz * fz;
        double r = mu * fabs(fn[k]) / sqrt(ff + DBL_MIN);
        double scale = r < 1.0 ? r : 1.0;
        f0[k] = fx * scale;
        f1[k] = fy * scale;
        f2[k] = fz * scale;
        double back = kt > 0.0 ? (scale - 1.0) * gt * (1.0 / (kt > 0.0 ? kt : 1.0)) : 0.0;
        st[4 * k] = scale * s0 + back * vx;
        st[4 * k + 1] = scale * s1 + back * vy;
        st[4 * k + 2] = scale * s2 + back * vz;
    }
}

/* Without a dashpot a contact that sticks (the most, in a pack at rest) needs no third
 * square root and division, and no division by kt: its force is inside the cone whenever |f|^2 is below
 * (mu |fn|)^2 by a margin that covers their rounding. So the update runs in passes over
 * up to C3_BLOCK contacts: the vectorised update up to f (pre), which also marks the
 * contacts that may slide; r = mu |fn| / |f| for those alone; the vectorised scaling of
 * f and s by the result (1 for the others). A contact gets the operations and bits of
 * compute3_lit either way (the margin: a marked contact computes r exactly, an unmarked
 * one has r >= 1 for certain, so scale = 1 as there; with gt = 0 the term (scale - 1) gt
 * / kt of s is a zero of the sign (scale - 1) gt has). Against one vectorised loop that
 * computes r for every contact: 5 % less CPU time on the 3D peer column, where a few per
 * cent of the contacts slide (docs/performance.md). */
#define C3_BLOCK 256

GR_SIMD_CLONES static void compute3_stick(size_t n, double g8, double mu, double dt,
                           const double *restrict reff, const double *restrict delta,
                           const double *restrict fn, const double *restrict n0,
                           const double *restrict n1, const double *restrict n2,
                           const double *restrict v0, const double *restrict v1,
                           const double *restrict v2, double *restrict f0,
                           double *restrict f1, double *restrict f2, double *restrict st,
                           double *restrict ff, double *restrict mufn, double *restrict scale,
                           double *restrict maybe)
{
    for (size_t k = 0; k < n; k++) {
        double vx = v0[k], vy = v1[k], vz = v2[k], sp[3];
        double kt = spring3(g8, dt, reff[k], delta[k], st + 4 * k, n0[k], n1[k], n2[k], vx, vy,
                            vz, sp);
        double s0 = sp[0], s1 = sp[1], s2 = sp[2];
        /* gt = 0: the dashpot term - 0 v kept for its bits (the sign of a zero force) */
        double fx = -kt * s0 - 0.0 * vx, fy = -kt * s1 - 0.0 * vy, fz = -kt * s2 - 0.0 * vz;
        double q = fx * fx + fy * fy + fz * fz + DBL_MIN, m = mu * fabs(fn[k]);
        f0[k] = fx;
        f1[k] = fy;
        f2[k] = fz;
        st[4 * k] = s0;
        st[4 * k + 1] = s1;
        st[4 * k + 2] = s2;
        ff[k] = q;
        mufn[k] = m;
        scale[k] = 1.0;
        /* strict, so an infinite or NaN |f| is marked too */
        maybe[k] = q < m * m * (1.0 - 0x1p-30) ? 0.0 : 1.0;
    }
}

GR_SIMD_CLONES static void compute3_scale(size_t n, double gt, const double *restrict v0,
                           const double *restrict v1, const double *restrict v2,
                           double *restrict f0, double *restrict f1, double *restrict f2,
                           double *restrict st, const double *restrict scale)
{
    for (size_t k = 0; k < n; k++) {
        double sc = scale[k], kt = st[4 * k + 3];
        f0[k] *= sc;
        f1[k] *= sc;
        f2[k] *= sc;
        double back = kt > 0.0 ? (sc - 1.0) * gt * 1.0 : 0.0;
        st[4 * k] = sc * st[4 * k] + back * v0[k];
        st[4 * k + 1] = sc * st[4 * k + 1] + back * v1[k];
        st[4 * k + 2] = sc * st[4 * k + 2] + back * v2[k];
    }
}

static void compute3_nodash(const coulomb *c, gr_contact_batch *b)
{
    const double g8 = c->g8.v[0], gt = c->gamma_t;
    double ff[C3_BLOCK], mufn[C3_BLOCK], scale[C3_BLOCK];
    double maybe[C3_BLOCK];   /* 1 or 0, a double: SSE2 selects no 64-bit integers */
    uint16_t idx[C3_BLOCK];
    for (size_t k0 = 0; k0 < b->n; k0 += C3_BLOCK) {
        size_t m = b->n - k0 < C3_BLOCK ? b->n - k0 : C3_BLOCK;
        double *st = (double *)b->state + 4 * k0;
        compute3_stick(m, g8, c->mu, b->dt, b->reff + k0, b->delta + k0, b->fn + k0,
                       b->nrm[0] + k0, b->nrm[1] + k0, b->nrm[2] + k0, b->vt[0] + k0,
                       b->vt[1] + k0, b->vt[2] + k0, b->ft[0] + k0, b->ft[1] + k0,
                       b->ft[2] + k0, st, ff, mufn, scale, maybe);
        size_t nm = 0;
        for (size_t k = 0; k < m; k++) {   /* the marked ones, without a branch */
            idx[nm] = (uint16_t)k;
            nm += maybe[k] > 0.0;
        }
        for (size_t q = 0; q < nm; q++) {
            size_t k = idx[q];
            double r = mufn[k] / sqrt(ff[k]);
            scale[k] = r < 1.0 ? r : 1.0;
        }
        compute3_scale(m, gt, b->vt[0] + k0, b->vt[1] + k0, b->vt[2] + k0, b->ft[0] + k0,
                       b->ft[1] + k0, b->ft[2] + k0, st, scale);
    }
}

static void compute3_fast(const coulomb *c, gr_contact_batch *b)
{
    if (c->gamma_t > 0.0)
        compute3_dash(b->n, c->g8.v[0], c->mu, c->gamma_t, b->dt, b->reff, b->delta, b->fn,
                      b->nrm[0], b->nrm[1], b->nrm[2], b->vt[0], b->vt[1], b->vt[2],
                      b->ft[0], b->ft[1], b->ft[2], b->state);
    else
        compute3_nodash(c, b);
}

/* 2D: the tangent of a contact in the plane is t = z x n = (-n_y, n_x), so the spring is
 * one signed length along t (state[0], and state[1] the last Mindlin kt: 16 bytes, the
 * descriptor's state_size_2d); it needs no rotation as the contact turns, which saves the
 * two square roots and divisions of the 3D projection. Written with selects instead of
 * branches: whether a contact loads, unloads or slides changes from one contact to the
 * next, and the mispredicted branches cost more than computing both sides.
 *
 * spring2 is one contact: the spring s (in: last step's, out: this step's) along the
 * tangent t = (tx, ty) at stiffness kt; kp the last Mindlin kt (kp < 0: constant kt, no
 * loading rescale). Returns the tangential force along t. */
__attribute__((always_inline)) static inline double
spring2(double *s, double kt, double kp, double tx, double ty, double v0, double v1,
        double mu_fn, double gt, double dt)
{
    /* kt = 0 only for a Mindlin contact at zero overlap, where there is no spring */
    double inv_kt = 1.0 / (kt > 0.0 ? kt : 1.0);   /* never divides by 0: vectorisable */
    inv_kt = kt > 0.0 ? inv_kt : 0.0;
    double s0 = *s * (((kt > kp) & (kp > 0.0)) ? kp * inv_kt : 1.0);   /* step 0; & not && */
    double vts = v0 * tx + v1 * ty;
    double sp = s0 + vts * dt;
    double f = -kt * sp - gt * vts;
    int slides = fabs(f) > mu_fn;
    double fs = copysign(mu_fn, f);
    *s = slides ? -(fs + gt * vts) * inv_kt : sp;
    return slides ? fs : f;
}

static void compute2(const coulomb *c, gr_contact_batch *b, int mindlin)
{
    const double mu = c->mu, gt = c->gamma_t, dt = b->dt;
    for (size_t k = 0; k < b->n; k++) {
        double *st = slot(b, k), kt = stiffness(c, b, k, mindlin);
        double kp = mindlin ? st[1] : -1.0;
        if (mindlin)
            st[1] = kt;
        double tx = -b->nrm[1][k], ty = b->nrm[0][k];
        double f = spring2(&st[0], kt, kp, tx, ty, b->vt[0][k], b->vt[1][k],
                           mu * fabs(b->fn[k]), gt, dt);
        b->ft[0][k] = f * tx;
        b->ft[1][k] = f * ty;
    }
}

/* The common 2D case as its own loop, so the compiler sees only locals and restrict arrays
 * and vectorises it: one material (g8 a constant), Mindlin kt, and coulomb the only slot
 * with history (a literal stride of 16 bytes). */
static void compute2_fast(size_t n, double g8, double mu, double gt, double dt,
                          const double *restrict reff, const double *restrict delta,
                          const double *restrict fn, const double *restrict n0,
                          const double *restrict n1, const double *restrict v0,
                          const double *restrict v1, double *restrict f0, double *restrict f1,
                          double *restrict st)
{
    for (size_t k = 0; k < n; k++) {
        double kt = g8 * sqrt(reff[k] * delta[k]), kp = st[2 * k + 1];
        st[2 * k + 1] = kt;
        double tx = -n1[k], ty = n0[k];
        double f = spring2(&st[2 * k], kt, kp, tx, ty, v0[k], v1[k], mu * fabs(fn[k]), gt, dt);
        f0[k] = f * tx;
        f1[k] = f * ty;
    }
}

static int compute(void *self, gr_contact_batch *b, gr_diag *d)
{
    (void)d;
    const coulomb *c = self;
    /* the common 2D case, one material and coulomb the only slot with history, gets a
     * literal stride: GCC vectorises that loop, not the one with a run-time stride */
    const size_t own = 2 * sizeof(double);
    if (b->dim == 2 && c->g8.v && c->g8.n == 1 && b->state_stride == own)
        compute2_fast(b->n, c->g8.v[0], c->mu, c->gamma_t, b->dt, b->reff, b->delta, b->fn,
                      b->nrm[0], b->nrm[1], b->vt[0], b->vt[1], b->ft[0], b->ft[1], b->state);
    else if (b->dim == 2 && c->g8.v)
        compute2(c, b, 1);
    else if (b->dim == 2)
        compute2(c, b, 0);
    else if (c->g8.v && c->g8.n == 1 && b->state_stride == 2 * own)
        compute3_fast(c, b);
    else if (c->g8.v)
        compute3(c, b, 1);
    else
        compute3(c, b, 0);
    return GR_OK;
}

static const gr_plugin plugin = {
    GR_PLUGIN_INIT(GR_KIND_TANGENTIAL, "coulomb", "1.2",
                   "Coulomb friction with a history spring (constant or Mindlin kt) and dashpot"),
    .params = spec,
    .state_size = 4 * sizeof(double),    /* s, and the last kt of a Mindlin contact */
    .needs = GR_NEED_VT | GR_NEED_FN | GR_NEED_MATERIAL,
    .provides = GR_PROVIDE_FT,
    .create = create,
    .destroy = destroy,
    .compute = compute,
    .state_size_2d = 2 * sizeof(double), /* 2D: the signed spring length and the last kt */
};

GR_PLUGIN_EXPORT(&plugin);
