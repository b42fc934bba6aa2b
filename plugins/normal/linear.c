/* Linear (Hooke) normal law: F_n = k_n delta, kn = k_n.
 *
 * The reference law for analytic checks: its contact time and, with a damping law, its
 * restitution have closed forms, so tests can tell a wrong chain from a wrong integrator.
 */
#include <granite/plugin_util.h>

#include <string.h>

enum { P_KN };

static const gr_param_spec spec[] = {
    {"k_n", GR_PARAM_DOUBLE, "N/m", 1e5, NULL, 0.0, GR_UNBOUNDED,
     "normal spring stiffness (> 0)", GR_PARAM_MIN_EXCLUSIVE},
    {NULL, 0, NULL, 0.0, NULL, 0.0, 0.0, NULL, 0}
};

typedef struct linear {
    double k;   /* k_n: self is a plain copy of the parameters */
} linear;

static const gr_normal_info info = {1.0};

static int create(const gr_params *p, void **self, gr_diag *d)
{
    double k = p->v[P_KN].num;
    if (!(k > 0.0))
        return gr_params_refuse(p, d, GR_ERR_INVALID,
                                "normal 'linear': 'k_n' = %g (must be > 0)", k);
    return gr_params_copy(p, sizeof(linear), self, d);
}

static int compute(void *self, gr_contact_batch *b, gr_diag *d)
{
    (void)d;
    const double k = ((const linear *)self)->k;
    const size_t n = b->n;
    const double *restrict delta = b->delta;
    double *restrict fn = b->fn;
    double *restrict kn = b->kn;
    for (size_t c = 0; c < n; c++) {
        fn[c] = k * delta[c];
        kn[c] = k;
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
    GR_PLUGIN_INIT(GR_KIND_NORMAL, "linear", "1.0", "linear spring: F = k_n delta"),
    .params = spec,
    .provides = GR_PROVIDE_FN | GR_PROVIDE_KN,
    .create = create,
    .destroy = gr_self_free,
    .compute = compute,
    .extension = extension,
};

GR_PLUGIN_EXPORT(&plugin);
