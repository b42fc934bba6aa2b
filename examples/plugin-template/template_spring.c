/* "template-spring": a power-law normal spring, F_n = k delta^p, as a starting point for
 * your own contact law. Copy this folder, rename the plugin, change compute().
 *
 * Everything a plugin needs comes from <granite/plugin.h> (the ABI) and
 * <granite/plugin_util.h> (header-only helpers for the parts every plugin repeats); it links
 * against nothing of granite. The host finds the file on GRANITE_PLUGIN_PATH, calls
 * gr_plugin_query(0, 1, ...) until NULL, checks each descriptor's ABI version and size, and
 * indexes it by kind and name, so a scenario selects it with
 *     contact = { normal = { law = "template-spring"; }; }
 */
#include <granite/plugin_util.h>

#include <math.h>
#include <string.h>

/* Parameters are declared, not parsed: the core checks types and ranges against this table
 * and reports errors in the scenario's words ("x.cfg:7: normal 'template-spring': 'p' must
 * be in [1, 2] (got 3)"). create() receives the values in table order. Bounds are
 * inclusive; GR_UNBOUNDED (or -GR_UNBOUNDED for min) leaves that side open, and the last
 * field takes GR_PARAM_* bits (GR_PARAM_REQUIRED: the scenario must give the value). */
enum { P_K, P_EXPONENT };

static const gr_param_spec spec[] = {
    {"k", GR_PARAM_DOUBLE, "N/m^p", 1.0e5, NULL, 0.0, GR_UNBOUNDED,
     "stiffness: F = k delta^p (> 0)", GR_PARAM_MIN_EXCLUSIVE},
    {"p", GR_PARAM_DOUBLE, "1", 1.0, NULL, 1.0, 2.0,
     "exponent: 1 a linear spring, 1.5 the Hertz exponent", 0},
    {NULL, 0, NULL, 0.0, NULL, 0.0, 0.0, NULL, 0}
};

/* One instance per use in a scenario (the particle chain, each wall's own chain). Its
 * first members are the parameters in table order, so gr_params_copy can fill them. */
typedef struct spring {
    double k, p;
    gr_normal_info info;      /* tells damping laws (tsuji) how F scales with delta */
} spring;

static int create(const gr_params *prm, void **self, gr_diag *d)
{
    double k = prm->v[P_K].num;
    /* the table already says k > 0 (GR_PARAM_MIN_EXCLUSIVE), which a 1.2 core enforces;
     * checking again costs nothing and keeps the refusal where an older core lets k = 0
     * through. gr_params_refuse starts the message with prm->where, the scenario line. */
    if (!(k > 0.0))
        return gr_params_refuse(prm, d, GR_ERR_INVALID,
                                "normal 'template-spring': 'k' must be > 0 (got %g)", k);
    int rc = gr_params_copy(prm, sizeof(spring), self, d);   /* k and p; info zeroed */
    if (rc == GR_OK) {
        spring *s = *self;
        s->info.exponent = s->p;
    }
    return rc;
}

/* Called once per batch of contacts (structure of arrays, see plugin.h). A normal law reads
 * the overlap and writes the force magnitude along the normal (> 0 pushes i away from j)
 * and the tangent stiffness dF/ddelta, which damping laws scale with. Plugins never print:
 * a failure goes into d with a nonzero return. */
static int compute(void *self, gr_contact_batch *b, gr_diag *d)
{
    (void)d;
    const spring *s = self;
    const double k = s->k, p = s->p;
    const size_t n = b->n;
    const double *restrict delta = b->delta;
    double *restrict fn = b->fn;
    double *restrict kn = b->kn;
    for (size_t c = 0; c < n; c++) {
        double f = k * pow(delta[c], p);   /* delta = 0 gives 0: the contact just begins */
        fn[c] = f;
        /* p k delta^(p-1), written so that delta = 0 with p = 1 gives k, not 0/0 */
        kn[c] = p == 1.0 ? k : p * k * pow(delta[c], p - 1.0);
    }
    return GR_OK;
}

/* Optional interfaces, asked for by name; NULL for anything unknown. */
static const void *extension(void *self, const char *name)
{
    const spring *s = self;
    if (s && name && strcmp(name, GR_EXT_NORMAL_INFO) == 0)
        return &s->info;
    return NULL;
}

/* The descriptor. GR_PLUGIN_INIT fills the ABI version and size of these headers, kind,
 * name, version and summary; what is left out is 0 or NULL ("none"). */
static const gr_plugin plugin = {
    GR_PLUGIN_INIT(GR_KIND_NORMAL, "template-spring", "1.0",
                   "template: power-law spring F = k delta^p"),
    .params = spec,
    .state_size = 0,                /* no history per contact */
    .needs = 0,                     /* only the always-present geometry: delta */
    .provides = GR_PROVIDE_FN | GR_PROVIDE_KN,
    .create = create,
    .destroy = gr_self_free,        /* self is one malloc'd block */
    .compute = compute,
    .extension = extension,
};

/* The one exported symbol, gr_plugin_query, over this file's descriptors (the build gives
 * everything else hidden visibility). */
GR_PLUGIN_EXPORT(&plugin);
