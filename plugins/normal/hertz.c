/* Hertz normal law: F_n = (4/3) E* sqrt(R*) delta^{3/2}.
 *
 * E* depends on the pair of materials, so it is worked out once per pair at create time
 * and looked up per contact; the hot loop then costs one sqrt per contact. kn is the
 * tangent stiffness dF/ddelta = 2 E* sqrt(R* delta), which damping laws scale with.
 */
#include <granite/plugin.h>

#include <math.h>
#include <stdlib.h>
#include <string.h>

enum { P_E, P_NU };

static const gr_param_spec spec[] = {
    {"E", GR_PARAM_DOUBLE, "Pa", 0.0, NULL, 0.0, -1.0,
     "Young's modulus for every material (overrides the material table; for A/B runs)", 0},
    {"nu", GR_PARAM_DOUBLE, "1", 0.0, NULL, -1.0, 0.5,
     "Poisson's ratio for every material (overrides the material table)", 0},
    {NULL, 0, NULL, 0.0, NULL, 0.0, 0.0, NULL, 0}
};

typedef struct hertz {
    int n_mat;
    double *estar;   /* n_mat x n_mat, row-major: estar[mi * n_mat + mj] */
} hertz;

static const gr_normal_info info = {1.5};

static int invalid(const gr_params *p, gr_diag *d, const char *what, const char *name,
                   double value, const char *must)
{
    const char *w = p->where ? p->where : "";
    const char *sep = p->where ? ": " : "";
    if (name)
        return gr_diag_set(d, GR_ERR_INVALID, "%s%snormal 'hertz': material '%s' has %s = %g "
                           "(must be %s)", w, sep, name, what, value, must);
    return gr_diag_set(d, GR_ERR_INVALID, "%s%snormal 'hertz': '%s' = %g (must be %s)",
                       w, sep, what, value, must);
}

/* Resolve each material's (E, nu), with the overrides applied, into compliances
 * c = (1 - nu^2) / E, so that 1/E* = c_i + c_j. */
static int compliances(const gr_params *p, double *c, int n, gr_diag *d)
{
    const gr_value *v = p->v;
    if (v[P_E].given && !(v[P_E].num > 0.0))
        return invalid(p, d, "E", NULL, v[P_E].num, "> 0");
    if (v[P_NU].given && !(v[P_NU].num > -1.0 && v[P_NU].num <= 0.5))
        return invalid(p, d, "nu", NULL, v[P_NU].num, "in (-1, 0.5]");
    for (int m = 0; m < n; m++) {
        const gr_material *mat = m < p->n_materials ? &p->materials[m] : NULL;
        const char *name = mat && mat->name ? mat->name : "?";
        double e = v[P_E].given ? v[P_E].num : mat->young;
        double nu = v[P_NU].given ? v[P_NU].num : mat->poisson;
        if (!(e > 0.0))
            return invalid(p, d, "E", name, e, "> 0");
        if (!(nu > -1.0 && nu <= 0.5))
            return invalid(p, d, "nu", name, nu, "in (-1, 0.5]");
        c[m] = (1.0 - nu * nu) / e;
    }
    return GR_OK;
}

static void destroy(void *self)
{
    hertz *h = self;
    if (h)
        free(h->estar);
    free(h);
}

static int create(const gr_params *p, void **self, gr_diag *d)
{
    /* Without materials the overrides alone define the one pair there is. */
    int both = p->v[P_E].given && p->v[P_NU].given;
    if (p->n_materials < 1 && !both)
        return gr_diag_set(d, GR_ERR_INVALID, "%s%snormal 'hertz': no materials defined "
                           "(give materials, or both 'E' and 'nu')",
                           p->where ? p->where : "", p->where ? ": " : "");
    int n = p->n_materials > 0 ? p->n_materials : 1;
    hertz *h = calloc(1, sizeof *h);
    double *c = malloc((size_t)n * sizeof *c);
    if (h)
        h->estar = malloc((size_t)n * (size_t)n * sizeof *h->estar);
    if (!h || !c || !h->estar) {
        free(c);
        destroy(h);
        return gr_diag_set(d, GR_ERR_NOMEM, "normal 'hertz': out of memory");
    }
    int rc = compliances(p, c, n, d);
    if (rc != GR_OK) {
        free(c);
        destroy(h);
        return rc;
    }
    h->n_mat = n;
    for (int a = 0; a < n; a++)
        for (int b = 0; b < n; b++)
            h->estar[a * n + b] = 1.0 / (c[a] + c[b]);
    free(c);
    *self = h;
    return GR_OK;
}

static int compute(void *self, gr_contact_batch *b, gr_diag *d)
{
    (void)d;
    const hertz *h = self;
    const size_t n = b->n;
    const int nm = h->n_mat;
    const double *restrict estar = h->estar;
    const double *restrict delta = b->delta;
    const double *restrict reff = b->reff;
    const int32_t *restrict mi = b->mi;
    const int32_t *restrict mj = b->mj;
    double *restrict fn = b->fn;
    double *restrict kn = b->kn;
    /* one material: no table lookup, so the loop is pure arithmetic */
    const int one = nm == 1;
    const double e0 = estar[0];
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
    GR_PLUGIN_HEADER,
    GR_KIND_NORMAL,
    "hertz",
    "1.0",
    "Hertz elastic spheres: F = 4/3 E* sqrt(R*) delta^1.5, E* per material pair",
    spec,
    0,
    GR_NEED_MATERIAL,
    GR_PROVIDE_FN | GR_PROVIDE_KN,
    create,
    destroy,
    compute,
    extension,
    0     /* state_size_2d (ABI 1.1): as state_size */
};

GR_EXPORT const gr_plugin *gr_plugin_query(uint32_t index)
{
    return index == 0 ? &plugin : NULL;
}
