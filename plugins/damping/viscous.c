/* Linear viscous dashpot in the normal direction: F_n += -gamma_n vn.
 *
 * A constant dashpot on a Hertz spring gives a restitution that falls with impact speed,
 * which some experiments show; use tsuji for a speed-independent coefficient instead.
 * With no_tension the sum is clamped at zero, since dry grains do not pull each other
 * back while they separate; turning it off gives the textbook (attractive) damped
 * oscillator, for comparison with closed forms.
 */
#include <granite/plugin_util.h>

#include <math.h>

enum { P_GAMMA, P_NO_TENSION };

static const gr_param_spec spec[] = {
    {"gamma_n", GR_PARAM_DOUBLE, "N s/m", 0.0, NULL, 0.0, GR_UNBOUNDED,
     "normal dashpot coefficient (>= 0)", 0},
    {"no_tension", GR_PARAM_BOOL, "1", 1.0, NULL, 0.0, 1.0,
     "clamp the normal force at >= 0 (never attractive)", 0},
    {NULL, 0, NULL, 0.0, NULL, 0.0, 0.0, NULL, 0}
};

/* a plain copy of the parameters, in spec order */
typedef struct viscous {
    double gamma;
    double no_tension;   /* 0 or 1 */
} viscous;

static int create(const gr_params *p, void **self, gr_diag *d)
{
    double g = p->v[P_GAMMA].num;
    if (!(g >= 0.0))
        return gr_params_refuse(p, d, GR_ERR_INVALID,
                                "damping 'viscous': 'gamma_n' = %g (must be >= 0)", g);
    return gr_params_copy(p, sizeof(viscous), self, d);
}

/* Two loops rather than a test per contact, so each vectorises on its own. */
static int compute(void *self, gr_contact_batch *b, gr_diag *d)
{
    (void)d;
    const viscous *v = self;
    const double g = v->gamma;
    const size_t n = b->n;
    const double *restrict vn = b->vn;
    double *restrict fn = b->fn;
    if (v->no_tension) {
        for (size_t k = 0; k < n; k++)
            fn[k] = fmax(fn[k] - g * vn[k], 0.0);
    } else {
        for (size_t k = 0; k < n; k++)
            fn[k] -= g * vn[k];
    }
    return GR_OK;
}

static const gr_plugin plugin = {
    GR_PLUGIN_INIT(GR_KIND_DAMPING, "viscous", "1.0",
                   "linear normal dashpot: F_n += -gamma_n vn, optionally clamped at 0"),
    .params = spec,
    .needs = GR_NEED_FN,
    .provides = GR_PROVIDE_FN,
    .create = create,
    .destroy = gr_self_free,
    .compute = compute,
};

GR_PLUGIN_EXPORT(&plugin);
