/* "template-spring": a power-law normal spring, F_n = k delta^p, as a starting point for
 * your own contact law. Copy this folder, rename the plugin, change compute().
 *
 * Everything a plugin needs comes from <granite/plugin.h>; it links against nothing of
 * granite. The host finds the file on GRANITE_PLUGIN_PATH, calls gr_plugin_query(0, 1, ...)
 * until NULL, checks each descriptor's ABI version and size, and indexes it by kind and
 * name, so a scenario selects it with  contact = { normal = { law = "template-spring"; }; }.
 */
#include <granite/plugin.h>

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Parameters are declared, not parsed: the core checks types and ranges against this table
 * and reports errors in the scenario's words ("x.cfg:7: normal 'template-spring': 'p' must
 * be in [1, 2] (got 3)"). create() receives the values in table order. min > max would mean
 * "no bound"; INFINITY is an open upper end. */
enum { P_K, P_EXPONENT };

static const gr_param_spec spec[] = {
    {"k", GR_PARAM_DOUBLE, "N/m^p", 1.0e5, NULL, 0.0, INFINITY,
     "stiffness: F = k delta^p (> 0)", 0},
    {"p", GR_PARAM_DOUBLE, "1", 1.0, NULL, 1.0, 2.0,
     "exponent: 1 a linear spring, 1.5 the Hertz exponent", 0},
    {NULL, 0, NULL, 0.0, NULL, 0.0, 0.0, NULL, 0}
};

/* One instance per use in a scenario (the particle chain, each wall's own chain). */
typedef struct spring {
    double k, p;
    gr_normal_info info;      /* tells damping laws (tsuji) how F scales with delta */
} spring;

static int create(const gr_params *prm, void **self, gr_diag *d)
{
    double k = prm->v[P_K].num;
    /* the range in the table allows k = 0; a spring without stiffness is still a mistake.
     * Messages start with prm->where so the user sees the scenario line. */
    if (!(k > 0.0))
        return gr_diag_set(d, GR_ERR_INVALID, "%s: normal 'template-spring': 'k' must be > 0 "
                           "(got %g)", prm->where ? prm->where : "?", k);
    spring *s = malloc(sizeof *s);
    if (!s)
        return gr_diag_set(d, GR_ERR_NOMEM, "normal 'template-spring': out of memory");
    s->k = k;
    s->p = prm->v[P_EXPONENT].num;
    s->info.exponent = s->p;
    *self = s;
    return GR_OK;
}

static void destroy(void *self)
{
    free(self);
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

static const gr_plugin plugin = {
    GR_PLUGIN_HEADER,               /* abi_major, abi_minor, struct_size of these headers */
    .kind = GR_KIND_NORMAL,
    .name = "template-spring",
    .version = "1.0",
    .summary = "template: power-law spring F = k delta^p",
    .params = spec,
    .state_size = 0,                /* no history per contact */
    .needs = 0,                     /* only the always-present geometry: delta */
    .provides = GR_PROVIDE_FN | GR_PROVIDE_KN,
    .create = create,
    .destroy = destroy,
    .compute = compute,
    .extension = extension,
};

/* The one exported symbol (the build gives everything else hidden visibility). */
GR_EXPORT const gr_plugin *gr_plugin_query(uint32_t index)
{
    return index == 0 ? &plugin : NULL;
}
