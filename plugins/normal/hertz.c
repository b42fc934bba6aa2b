/* Hertz normal law: F_n = (4/3) E* sqrt(R*) delta^{3/2}.
 *
 * E* depends on the pair of materials, so it is worked out once per pair at create time
 * and looked up per contact; the hot loop then costs one sqrt per contact. kn is the
 * tangent stiffness dF/ddelta = 2 E* sqrt(R* delta), which damping laws scale with.
 */
#include <granite/plugin_util.h>

#include <math.h>
#include <stdlib.h>
#include <string.h>

enum { P_E, P_NU };

static const gr_param_spec spec[] = {
    {"E", GR_PARAM_DOUBLE, "Pa", 0.0, "the materials' E", 0.0, GR_UNBOUNDED,
     "Young's modulus for every material (overrides the material table; for A/B runs)", 0},
    {"nu", GR_PARAM_DOUBLE, "1", 0.0, "the materials' nu", -1.0, 0.5,
     "Poisson's ratio for every material (overrides the material table)",
     GR_PARAM_MIN_EXCLUSIVE},
    {NULL, 0, NULL, 0.0, NULL, 0.0, 0.0, NULL, 0}
};

typedef struct hertz {
    gr_pair_table estar;   /* E* per material pair: estar.v[mi * estar.n + mj] */
} hertz;

static const gr_normal_info info = {1.5};

/* c = (1 - nu^2) / E, so that 1/E* = c_i + c_j */
static double compliance(double e, double nu)
{
    return (1.0 - nu * nu) / e;
}

static void destroy(void *self)
{
    hertz *h = self;
    if (h)
        gr_pair_table_free(&h->estar);
    free(h);
}

/* Without materials the overrides 'E' and 'nu' alone define the one pair there is. */
static int create(const gr_params *p, void **self, gr_diag *d)
{
    hertz *h = calloc(1, sizeof *h);
    if (!h)
        return gr_diag_set(d, GR_ERR_NOMEM, "normal 'hertz': out of memory");
    int rc = gr_pair_table_create(&h->estar, p, "normal 'hertz'", P_E, P_NU, compliance, 1.0,
                                  d);
    if (rc != GR_OK) {
        destroy(h);
        return rc;
    }
    *self = h;
    return GR_OK;
}

/* One material: pure arithmetic in its own function with restrict parameters, so GCC
 * vectorises it (the select on a table load below kept the shared loop scalar), and
 * GR_SIMD_CLONES widens it; the same operations per contact as the loop below */
GR_SIMD_CLONES static void hertz_one(size_t n, double e0, const double *restrict delta,
                                     const double *restrict reff, double *restrict fn,
                                     double *restrict kn)
{
    for (size_t k = 0; k < n; k++) {
        double a = e0 * sqrt(reff[k] * delta[k]);
        fn[k] = (4.0 / 3.0) * a * delta[k];
        kn[k] = 2.0 * a;
    }
}

static int compute(void *self, gr_contact_batch *b, gr_diag *d)
{
    (void)d;
    const hertz *h = self;
    const size_t n = b->n;
    const int nm = h->estar.n;
    const double *restrict estar = h->estar.v;
    const double *restrict delta = b->delta;
    const double *restrict reff = b->reff;
    const int32_t *restrict mi = b->mi;
    const int32_t *restrict mj = b->mj;
    double *restrict fn = b->fn;
    double *restrict kn = b->kn;
    /* one material: no table lookup, so the loop is pure arithmetic */
    const int one = nm == 1;
    const double e0 = estar[0];
    if (one) {
        hertz_one(n, e0, delta, reff, fn, kn);
        return GR_OK;
    }
    for (size_t k = 0; k < n; k++) {
        /* a = E* sqrt(R* delta): F = (4/3) a delta and kn = 2 a share it */
        double es = one ? e0 : estar[mi[k] * nm + mj[k]];
        double a = es * sqrt(reff[k] * delta[k]);
        fn[k] = (4.0 / 3.0) * a * delta[k];
        kn[k] = 2.0 * a;
    }
    return GR_OK;
}

static const void *extension(void *self, const char *name)
{
    (void)self;
    if (name && strcmp(name, GR_EXT_NORMAL_INFO) == 0)
        return &info;
    return NULL;
}

static const gr_plugin plugin = {
    GR_PLUGIN_INIT(GR_KIND_NORMAL, "hertz", "1.0",
                   "Hertz elastic spheres: F = 4/3 E* sqrt(R*) delta^1.5, E* per material pair"),
    .params = spec,
    .needs = GR_NEED_MATERIAL,
    .provides = GR_PROVIDE_FN | GR_PROVIDE_KN,
    .create = create,
    .destroy = destroy,
    .compute = compute,
    .extension = extension,
};

GR_PLUGIN_EXPORT(&plugin);
