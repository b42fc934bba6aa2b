/* Tsuji-type normal damping with a restitution coefficient that does not depend on speed.
 *
 * F_n += -alpha sqrt(m* kn) vn, then F_n = max(F_n, 0).
 *
 * Why sqrt(m* kn): for a normal law F = k delta^p the tangent stiffness is
 * kn = p k delta^{p-1}. Scaling delta = L x and t = T s with k L^{p-1} T^2 = m* and L/T = v0
 * (the impact speed) turns m* delta'' = -F into
 *
 *     x'' = -x^p - alpha sqrt(p x^{p-1}) x',   x(0) = 0, x'(0) = 1,
 *
 * in which v0, k and m* no longer appear: the restitution is a function of alpha and p only.
 * A constant dashpot, by contrast, leaves a v0 in the equation when p != 1.
 *
 * Why not the closed form: LIGGGHTS uses alpha = -2 sqrt(5/6) ln e / sqrt(ln^2 e + pi^2).
 * The -2 ln e / sqrt(ln^2 e + pi^2) part is the linear oscillator whose contact ends when
 * delta returns to 0, its force turning attractive on the way out. The sqrt(5/6) is not the
 * approximate part: with z = sqrt(2/(p+1)) x^{(p+1)/2} the phase-plane curve v(z) obeys
 * v dv/dz = -z - alpha sqrt(2p/(p+1)) v, the linear one, so alpha_p = alpha_1
 * sqrt((p+1)/(2p)) exactly (sqrt(5/6) for Hertz), clamp or no clamp. What the closed form misses
 * is the no-tension clamp: the grains part when the total force first reaches zero on the
 * way out, where their outgoing speed peaks, before delta returns to 0. With the clamp the
 * closed form's alpha gives e = 0.55 for 0.5 and 0.32 for 0.2, for Hertz and linear alike.
 * Here the scaled equation is integrated at create time (GSL rk8pd, tolerance 1e-11) up to
 * that first zero of the force and alpha(e) is found by Brent's method. The result meets the
 * clamped linear closed form (Schwager and Poeschel 2007) and the exact p-scaling above to
 * ~1e-10. The integration is kept rather than those two formulas because it leans on
 * neither derivation, so their agreement tests all three.
 */
#include <granite/plugin_util.h>

#include <math.h>
#include <stdlib.h>

#include <gsl/gsl_errno.h>
#include <gsl/gsl_odeiv2.h>
#include <gsl/gsl_roots.h>

enum { P_E };

static const gr_param_spec spec[] = {
    {"e", GR_PARAM_DOUBLE, "1", 0.5, NULL, 0.01, 1.0,
     "normal coefficient of restitution, independent of impact speed", 0},
    {NULL, 0, NULL, 0.0, NULL, 0.0, 0.0, NULL, 0}
};

typedef struct tsuji {
    double alpha;
} tsuji;

#define ODE_TOL 1e-11
#define T_MAX 1e4          /* scaled time; a contact lasts O(1) in it */
#define ALPHA_MAX 1e4      /* far beyond what e >= 0.01 needs */
#define MAX_ITER 200

typedef struct ode_par {
    double p;
    double c;              /* alpha sqrt(p) */
} ode_par;

static int rhs(double t, const double y[], double f[], void *par)
{
    (void)t;
    const ode_par *q = par;
    double x = fmax(y[0], 0.0);
    f[0] = y[1];
    f[1] = -(pow(x, q->p) + q->c * pow(x, 0.5 * (q->p - 1.0)) * y[1]);
    return GSL_SUCCESS;
}

/* The scaled force divided by x^{(p-1)/2}, continued oddly to x < 0: it has the sign of
 * the force where that is positive, but crosses zero linearly rather than with the
 * x^{(p-1)/2} cusp, which keeps the root bracketing well-behaved. */
static double gap(const ode_par *q, const double y[2])
{
    double a = pow(fabs(y[0]), 0.5 * (q->p + 1.0));
    return copysign(a, y[0]) + q->c * y[1];
}

typedef struct flow {
    gsl_odeiv2_system sys;
    gsl_odeiv2_driver *drv;
    ode_par par;
    double t0, y0[2];      /* state at the start of the step in which the force hit zero */
    int status;
} flow;

/* State a time h after (t0, y0). */
static int advance(flow *f, double h, double y[2])
{
    y[0] = f->y0[0];
    y[1] = f->y0[1];
    if (h <= 0.0)
        return GSL_SUCCESS;
    double t = f->t0;
    gsl_odeiv2_driver_reset_hstart(f->drv, h);
    return gsl_odeiv2_driver_apply(f->drv, &t, f->t0 + h, y);
}

static double gap_after(double h, void *ctx)
{
    flow *f = ctx;
    double y[2];
    int rc = advance(f, h, y);
    if (rc != GSL_SUCCESS) {
        f->status = rc;
        return NAN;
    }
    return gap(&f->par, y);
}

/* March until the force is zero while moving apart; leave the bracketing step in f. */
static int march(flow *f, double *dt)
{
    gsl_odeiv2_driver *d = f->drv;
    double t = 0.0, h = 1e-6, y[2] = {0.0, 1.0};
    while (t < T_MAX) {
        f->t0 = t;
        f->y0[0] = y[0];
        f->y0[1] = y[1];
        int rc = gsl_odeiv2_evolve_apply(d->e, d->c, d->s, &f->sys, &t, T_MAX, &h, y);
        if (rc != GSL_SUCCESS)
            return rc;
        if (y[1] < 0.0 && gap(&f->par, y) <= 0.0) {
            *dt = t - f->t0;
            return GSL_SUCCESS;
        }
    }
    return GSL_EMAXITER;
}

/* Brent on F(t) = 0 in [t0, t0 + dt]; fills e = outgoing / incoming speed. */
static int separate(flow *f, double dt, double *e)
{
    double y[2] = {0.0, 0.0};
    if (gap_after(dt, f) == 0.0) {
        int rc = advance(f, dt, y);
        *e = -y[1];
        return rc;
    }
    gsl_root_fsolver *s = gsl_root_fsolver_alloc(gsl_root_fsolver_brent);
    if (!s)
        return GSL_ENOMEM;
    gsl_function fn = {gap_after, f};
    int rc = gsl_root_fsolver_set(s, &fn, 0.0, dt);
    for (int it = 0; rc == GSL_SUCCESS && it < MAX_ITER; it++) {
        rc = gsl_root_fsolver_iterate(s);
        if (rc != GSL_SUCCESS)
            break;
        /* dv/dt = -F vanishes at the root, so e barely moves with an error in time */
        rc = gsl_root_test_interval(gsl_root_fsolver_x_lower(s),
                                    gsl_root_fsolver_x_upper(s), 1e-12, 1e-10);
        if (rc == GSL_SUCCESS)
            break;
        if (rc == GSL_CONTINUE)
            rc = GSL_SUCCESS;
    }
    double h = gsl_root_fsolver_root(s);
    gsl_root_fsolver_free(s);
    if (rc == GSL_SUCCESS)
        rc = f->status ? f->status : advance(f, h, y);
    *e = -y[1];
    return rc;
}

/* Restitution of the scaled, clamped collision for damping constant alpha. */
static int restitution(double p, double alpha, double *e)
{
    flow f = {.par = {p, alpha * sqrt(p)}, .status = GSL_SUCCESS};
    f.sys = (gsl_odeiv2_system){rhs, NULL, 2, &f.par};
    f.drv = gsl_odeiv2_driver_alloc_y_new(&f.sys, gsl_odeiv2_step_rk8pd, 1e-6, ODE_TOL,
                                          ODE_TOL);
    if (!f.drv)
        return GSL_ENOMEM;
    double dt = 0.0;
    int rc = march(&f, &dt);
    if (rc == GSL_SUCCESS)
        rc = separate(&f, dt, e);
    gsl_odeiv2_driver_free(f.drv);
    return rc;
}

typedef struct target {
    double p, e;
    int status;
} target;

static double miss(double alpha, void *ctx)
{
    target *t = ctx;
    double e = 0.0;
    int rc = restitution(t->p, alpha, &e);
    if (rc != GSL_SUCCESS) {
        t->status = rc;
        return NAN;
    }
    return e - t->e;
}

/* Brent on e(alpha) = e_target; e falls monotonically from 1 at alpha = 0. */
static int solve_alpha(double p, double e, double *alpha)
{
    target t = {p, e, GSL_SUCCESS};
    double lo = 0.0, hi = 1.0, fhi;
    while ((fhi = miss(hi, &t)) > 0.0 && hi < ALPHA_MAX) {
        lo = hi;
        hi *= 2.0;
    }
    if (t.status != GSL_SUCCESS || !(fhi <= 0.0))
        return t.status != GSL_SUCCESS ? t.status : GSL_EMAXITER;
    if (fhi == 0.0) {
        *alpha = hi;
        return GSL_SUCCESS;
    }
    gsl_root_fsolver *s = gsl_root_fsolver_alloc(gsl_root_fsolver_brent);
    if (!s)
        return GSL_ENOMEM;
    gsl_function fn = {miss, &t};
    int rc = gsl_root_fsolver_set(s, &fn, lo, hi);
    for (int it = 0; rc == GSL_SUCCESS && it < MAX_ITER; it++) {
        rc = gsl_root_fsolver_iterate(s);
        if (rc == GSL_SUCCESS)
            rc = gsl_root_test_interval(gsl_root_fsolver_x_lower(s),
                                        gsl_root_fsolver_x_upper(s), 1e-14, 1e-11);
        if (rc == GSL_SUCCESS)
            break;
        if (rc == GSL_CONTINUE)
            rc = GSL_SUCCESS;
    }
    *alpha = gsl_root_fsolver_root(s);
    gsl_root_fsolver_free(s);
    return t.status != GSL_SUCCESS ? t.status : rc;
}

static int create(const gr_params *p, void **self, gr_diag *d)
{
    double e = p->v[P_E].num, pe = p->normal_exponent;
    if (!(e >= 0.01 && e <= 1.0))
        return gr_params_refuse(p, d, GR_ERR_INVALID, "damping 'tsuji': 'e' = %g "
                                "(must be in [0.01, 1])", e);
    if (!(pe >= 1.0 && pe <= 2.0))
        return gr_params_refuse(p, d, GR_ERR_INVALID, "damping 'tsuji': the normal law's "
                                "exponent is %g (must be in [1, 2])", pe);
    double alpha = 0.0;
    if (e < 1.0) {
        /* GSL must report, never abort; the core turns the handler off too */
        gsl_error_handler_t *old = gsl_set_error_handler_off();
        int rc = solve_alpha(pe, e, &alpha);
        gsl_set_error_handler(old);
        if (rc != GSL_SUCCESS)
            return gr_params_refuse(p, d, GR_ERR_NUMERIC, "damping 'tsuji': no damping "
                                    "constant found for e = %g, exponent %g (GSL: %s)", e, pe,
                                    gsl_strerror(rc));
    }
    tsuji *t = malloc(sizeof *t);
    if (!t)
        return gr_diag_set(d, GR_ERR_NOMEM, "damping 'tsuji': out of memory");
    t->alpha = alpha;
    *self = t;
    return GR_OK;
}

/* one loop, built for AVX-512, AVX2 and the baseline (GR_SIMD_CLONES): the baseline's two
 * square roots at a time were 3 % of the 3D peer column, more than hertz */
GR_SIMD_CLONES static void damp(size_t n, double alpha, const double *restrict vn,
                                const double *restrict meff, const double *restrict kn,
                                double *restrict fn)
{
    for (size_t k = 0; k < n; k++) {
        double f = fn[k] - alpha * sqrt(meff[k] * kn[k]) * vn[k];
        fn[k] = f > 0.0 ? f : 0.0;   /* grains do not pull each other back while parting */
    }
}

static int compute(void *self, gr_contact_batch *b, gr_diag *d)
{
    (void)d;
    damp(b->n, ((const tsuji *)self)->alpha, b->vn, b->meff, b->kn, b->fn);
    return GR_OK;
}

static const gr_plugin plugin = {
    GR_PLUGIN_INIT(GR_KIND_DAMPING, "tsuji", "1.0",
                   "speed-independent restitution: F_n += -alpha sqrt(m* kn) vn, alpha solved "
                   "from e"),
    .params = spec,
    .needs = GR_NEED_FN | GR_NEED_KN,
    .provides = GR_PROVIDE_FN,
    .create = create,
    .destroy = gr_self_free,
    .compute = compute,
};

GR_PLUGIN_EXPORT(&plugin);
