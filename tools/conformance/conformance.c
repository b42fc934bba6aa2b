/* The plugin conformance harness (granite plugin-check, and a library for third-party CI):
 * load one plugin file through the loader's validation and run each plugin in it on
 * canonical inputs, so an author learns before any scenario runs whether the plugin keeps
 * the contract of include/granite/plugin.h.
 *
 * Contact laws (normal, damping, tangential, rolling), in 2D and 3D:
 *   zero overlap      delta = 0, vn = 0 (with sliding and spin): no force, no torque
 *   swap i <-> j      the mirrored contact (nrm, vt, wr negated; vn, delta, reff unchanged)
 *                     gives the opposite force and torque on i, over several steps of history
 *   extreme inputs    tiny and whole-radius overlaps, 1 um and 1 m radii, speeds 0 to 1e3,
 *                     particle and wall contacts: every output finite
 *   needs/provides    inputs the plugin does not declare in `needs` are NaN, so reading one
 *                     shows as a non-finite output; outputs it does not `provide` stay as the
 *                     earlier slots left them
 * Parameters: every bounded one, given just outside its range through the core's parser,
 *   must be refused; every default must lie inside its own range.
 * Boundaries: the extension exists, contacts are finite with unit normals and positive
 *   overlaps, and a particle far away on the material side has no contact.
 *
 * Earlier-slot inputs (fn, kn, ft) are those of a Hertz spring and a Coulomb-like friction
 * computed from the batch geometry, so a damping or friction law is checked on its own. */
#include "granite_conformance.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define CAP 128            /* contacts per check batch */
#define STEPS 3            /* steps per batch, so history-carrying laws use their state */
#define DT 1e-6            /* s: a typical DEM step */
#define FAR 1e6            /* m: "far away" for a boundary */
#define MAX_ITEMS 64       /* parameter assignments */

/* Round-off allowances, relative to the largest magnitude of the same output in the batch:
 * a sign-symmetric law gives exact mirror images and exact zeros; 1e-9 leaves room for a
 * law that re-associates sums differently for mirrored inputs, far below any real error. */
#define SWAP_TOL 1e-9
#define ZERO_TOL 1e-12

static const gr_material materials[2] = {
    {"soft", 2500.0, 1.0e7, 0.25},
    {"stiff", 7800.0, 2.0e11, 0.30},
};

typedef struct checker {
    int checks, failed;
    FILE *out;                 /* one line per check */
} checker;

static void report(checker *ck, int ok, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

static void report(checker *ck, int ok, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fprintf(ck->out, "  %-5s ", ok ? "ok" : "FAIL");
    vfprintf(ck->out, fmt, ap);
    fprintf(ck->out, "\n");
    va_end(ap);
    ck->checks++;
    ck->failed += !ok;
}

/* ---- parameter text: "key = value;" items, so one key can be replaced ------------------- */

typedef struct items {
    char *key[MAX_ITEMS], *val[MAX_ITEMS];
    int n;
} items;

static char *trim(char *s)
{
    while (*s == ' ' || *s == '\t' || *s == '\n')
        s++;
    char *e = s + strlen(s);
    while (e > s && (e[-1] == ' ' || e[-1] == '\t' || e[-1] == '\n'))
        *--e = 0;
    return s;
}

static void items_set(items *it, const char *key, const char *val)
{
    for (int k = 0; k < it->n; k++)
        if (!strcmp(it->key[k], key)) {
            free(it->val[k]);
            it->val[k] = strdup(val);
            return;
        }
    if (it->n < MAX_ITEMS) {
        it->key[it->n] = strdup(key);
        it->val[it->n++] = strdup(val);
    }
}

/* "a = 1; b = [1.0, 2.0];" (';' ends an item; values hold no ';') */
static int items_parse(items *it, const char *text)
{
    char *copy = strdup(text), *save = NULL;
    int rc = 0;
    for (char *tok = strtok_r(copy, ";", &save); tok; tok = strtok_r(NULL, ";", &save)) {
        char *eq = strpbrk(tok, "=:");
        if (!eq) {
            if (*trim(tok))
                rc = -1;
            continue;
        }
        *eq = 0;
        items_set(it, trim(tok), trim(eq + 1));
    }
    free(copy);
    return rc;
}

static char *items_text(const items *it)
{
    size_t len = 1;
    for (int k = 0; k < it->n; k++)
        len += strlen(it->key[k]) + strlen(it->val[k]) + 6;
    char *s = malloc(len), *p = s;
    *p = 0;
    for (int k = 0; k < it->n; k++)
        p += sprintf(p, "%s = %s; ", it->key[k], it->val[k]);
    return s;
}

static void items_free(items *it)
{
    for (int k = 0; k < it->n; k++) {
        free(it->key[k]);
        free(it->val[k]);
    }
    it->n = 0;
}

static void items_copy(items *dst, const items *src)
{
    dst->n = 0;
    for (int k = 0; k < src->n; k++)
        items_set(dst, src->key[k], src->val[k]);
}

/* ---- parameter ranges ------------------------------------------------------------------ */

static int bounded(const gr_param_spec *s)
{
    return s->type == GR_PARAM_DOUBLE || s->type == GR_PARAM_INT || s->type == GR_PARAM_VECTOR;
}
/* the bounds as the core's parser reads them (plugin.h: GR_UNBOUNDED, the old spellings) */
static int has_min(const gr_param_spec *s) { return bounded(s) && gr_param_has_min(s); }
static int has_max(const gr_param_spec *s) { return bounded(s) && gr_param_has_max(s); }

/* A value inside the range for a required parameter nobody gave. */
static double inside(const gr_param_spec *s, int ordinal)
{
    double x = ordinal + 1.0;   /* distinct values: x_min = 1, x_max = 2 stay ordered */
    if (has_min(s) && has_max(s))
        x = 0.5 * (s->min + s->max);   /* inside either way, exclusive or not */
    else if (has_min(s) && x < s->min)
        x = s->min + 1.0;
    else if (has_max(s) && x > s->max)
        x = s->max - 1.0;
    return s->type == GR_PARAM_INT ? floor(x) : x;
}

static void format_value(const gr_param_spec *s, double x, int dim, char *buf, size_t n)
{
    if (s->type != GR_PARAM_VECTOR) {
        snprintf(buf, n, s->type == GR_PARAM_INT ? "%.0f" : "%.15g", x);
        if (s->type == GR_PARAM_INT && fabs(x) > 2147483647.0)
            strncat(buf, "L", n - strlen(buf) - 1);
        return;
    }
    size_t len = (size_t)snprintf(buf, n, "[");
    for (int a = 0; a < dim && len < n; a++)
        len += (size_t)snprintf(buf + len, n - len, "%s%.15g", a ? ", " : "", x);
    if (len < n)
        snprintf(buf + len, n - len, "]");
}

/* Required parameters nobody gave: in-range numbers, and vectors pointing along the last
 * axis (a valid point and a valid normal). Strings cannot be guessed. */
static void synthesize(const gr_plugin *p, int dim, const items *given, items *out)
{
    items_copy(out, given);
    int ordinal = 0;
    for (int k = 0; p->params && p->params[k].name; k++) {
        const gr_param_spec *s = &p->params[k];
        int have = 0;
        for (int m = 0; m < given->n; m++)
            have |= !strcmp(given->key[m], s->name);
        if (!(gr_param_flags(p, s) & GR_PARAM_REQUIRED) || have)
            continue;
        char buf[256];
        if (s->type == GR_PARAM_VECTOR)
            snprintf(buf, sizeof buf, dim == 2 ? "[0.0, 1.0]" : "[0.0, 0.0, 1.0]");
        else if (s->type == GR_PARAM_BOOL)
            snprintf(buf, sizeof buf, "false");
        else
            format_value(s, inside(s, ordinal++), dim, buf, sizeof buf);
        items_set(out, s->name, buf);
    }
}

static int instantiate(const gr_plugin *p, const items *it, int dim, gr_instance **out,
                       gr_diag *d)
{
    char *text = items_text(it);
    gr_params ctx = {.dim = dim, .materials = materials, .n_materials = 2,
                     .normal_exponent = 1.5, .where = "plugin-check"};
    memset(d, 0, sizeof *d);
    int rc = gr_plugin_instantiate(p, text, &ctx, out, d);
    free(text);
    return rc;
}

static void try_outside(checker *ck, const gr_plugin *p, const items *base, int dim,
                        const gr_param_spec *s, double x, const char *side)
{
    items it = {0};
    items_copy(&it, base);
    char buf[512];
    format_value(s, x, dim, buf, sizeof buf);
    items_set(&it, s->name, buf);
    gr_instance *in = NULL;
    gr_diag d;
    int rc = instantiate(p, &it, dim, &in, &d);
    /* the refusal must be about this parameter, not some other complaint */
    char quoted[300];
    snprintf(quoted, sizeof quoted, "'%s'", s->name);
    if (!rc)
        report(ck, 0, "param '%s' = %s (%s the range) was accepted", s->name, buf, side);
    else
        report(ck, strstr(d.msg, quoted) != NULL, "param '%s' = %s (%s the range) refused: %s",
               s->name, buf, side, d.msg);
    gr_instance_destroy(in);
    items_free(&it);
}

static void check_params(checker *ck, const gr_plugin *p, const items *base, int dim)
{
    int any = 0;
    for (int k = 0; p->params && p->params[k].name; k++) {
        const gr_param_spec *s = &p->params[k];
        int num = s->type == GR_PARAM_DOUBLE || s->type == GR_PARAM_INT;
        int f = gr_param_flags(p, s);
        char range[96];
        if (num && !(f & GR_PARAM_REQUIRED) && !gr_param_in_range(p, s, s->def)) {
            report(ck, 0, "param '%s': default %g lies outside its range %s", s->name, s->def,
                   gr_param_range_text(p, s, range, sizeof range));
            any = 1;
        }
        /* step out by at least 1 (a whole number, for integers) or the bound's magnitude;
         * an exclusive bound is itself outside */
        if (has_min(s)) {
            try_outside(ck, p, base, dim, s, s->min - fmax(1.0, fabs(s->min)), "below");
            if (f & GR_PARAM_MIN_EXCLUSIVE)
                try_outside(ck, p, base, dim, s, s->min, "at the exclusive minimum");
            any = 1;
        }
        if (has_max(s)) {
            try_outside(ck, p, base, dim, s, s->max + fmax(1.0, fabs(s->max)), "above");
            if (f & GR_PARAM_MAX_EXCLUSIVE)
                try_outside(ck, p, base, dim, s, s->max, "at the exclusive maximum");
            any = 1;
        }
    }
    if (!any)
        fprintf(ck->out, "  -     params: none has a finite range to check\n");
}

/* ---- contact batches ------------------------------------------------------------------- */

typedef struct contact_in {
    double n[3], delta, vn, vt[3], wr[3], ri, rj;
    int mi, mj, wall;
} contact_in;

typedef struct batch {
    gr_contact_batch b;
    int32_t i[CAP], j[CAP], mi[CAP], mj[CAP], zi[CAP], zj[CAP];
    double nrm[3][CAP], delta[CAP], vn[CAP], vt[3][CAP], wr[3][CAP];
    double reff[CAP], meff[CAP], ieff[CAP];
    double fn[CAP], kn[CAP], ft[3][CAP], mr[3][CAP];
    double in_fn[CAP], in_kn[CAP], in_ft[3][CAP];   /* what earlier slots left */
    unsigned char *state;
} batch;

static double mass_of(double r, int mat)
{
    return 4.0 / 3.0 * M_PI * materials[mat].density * r * r * r;
}

static double estar_of(int a, int b)
{
    double ca = (1.0 - materials[a].poisson * materials[a].poisson) / materials[a].young;
    double cb = (1.0 - materials[b].poisson * materials[b].poisson) / materials[b].young;
    return 1.0 / (ca + cb);
}

static void bind(batch *bt, int dim, size_t n, size_t stride, uint32_t needs)
{
    gr_contact_batch *b = &bt->b;
    memset(b, 0, sizeof *b);
    b->n = n;
    b->dim = dim;
    b->dt = DT;
    b->i = bt->i;
    b->j = bt->j;
    b->mi = bt->mi;
    b->mj = bt->mj;
    b->delta = bt->delta;
    b->vn = bt->vn;
    b->reff = bt->reff;
    b->meff = bt->meff;
    b->ieff = bt->ieff;
    b->fn = bt->fn;
    b->kn = bt->kn;
    b->state = bt->state;
    b->state_stride = stride;
    /* contact bounds only where declared (ints cannot carry NaN: undeclared, NULL) */
    b->zi = needs & GR_NEED_CONTACTS ? bt->zi : NULL;
    b->zj = needs & GR_NEED_CONTACTS ? bt->zj : NULL;
    for (int a = 0; a < 3; a++) {
        int ang = dim == 3 || a == 2;   /* 2D: only spin about z */
        b->nrm[a] = a < dim ? bt->nrm[a] : NULL;
        b->vt[a] = a < dim ? bt->vt[a] : NULL;
        b->ft[a] = a < dim ? bt->ft[a] : NULL;
        b->wr[a] = ang ? bt->wr[a] : NULL;
        b->mr[a] = ang ? bt->mr[a] : NULL;
    }
}

/* Earlier slots' outputs from the geometry alone: Hertz fn and kn, and a friction force
 * of 0.3 fn against the sliding, so mirrored contacts get mirrored inputs. */
static void earlier_slots(batch *bt, size_t k, const contact_in *c, int dim)
{
    double es = estar_of(bt->mi[k], bt->mj[k]);
    double a = es * sqrt(bt->reff[k] * bt->delta[k]);
    bt->in_fn[k] = 4.0 / 3.0 * a * bt->delta[k];
    bt->in_kn[k] = 2.0 * a;
    double s = 0.0;
    for (int a = 0; a < dim; a++)
        s += c->vt[a] * c->vt[a];
    s = sqrt(s);
    for (int a = 0; a < 3; a++)
        bt->in_ft[a][k] = s > 0.0 && a < dim ? -0.3 * bt->in_fn[k] * c->vt[a] / s : 0.0;
}

static void put_contact(batch *bt, size_t k, const contact_in *c, int dim, uint32_t needs)
{
    bt->i[k] = (int32_t)(2 * k);
    bt->j[k] = c->wall ? -1 : (int32_t)(2 * k + 1);
    bt->zi[k] = 1 + (int32_t)(k % 12);   /* a dozen coordinations, as a packing has */
    bt->zj[k] = c->wall ? 1 : 1 + (int32_t)((k + 5) % 12);
    bt->mi[k] = needs & GR_NEED_MATERIAL ? c->mi : 0;
    bt->mj[k] = needs & GR_NEED_MATERIAL ? (c->wall ? c->mi : c->mj) : 0;
    double mi = mass_of(c->ri, c->mi), ii = 0.4 * mi * c->ri * c->ri;
    double mj = mass_of(c->rj, c->mj), ij = 0.4 * mj * c->rj * c->rj;
    bt->reff[k] = c->wall ? c->ri : c->ri * c->rj / (c->ri + c->rj);
    bt->meff[k] = c->wall ? mi : mi * mj / (mi + mj);
    /* inputs nobody asked for are NaN: a plugin that reads one shows it in its outputs */
    bt->ieff[k] = !(needs & GR_NEED_INERTIA) ? NAN : c->wall ? ii : ii * ij / (ii + ij);
    bt->delta[k] = c->delta;
    bt->vn[k] = c->vn;
    for (int a = 0; a < 3; a++) {
        bt->nrm[a][k] = c->n[a];
        bt->vt[a][k] = needs & GR_NEED_VT ? c->vt[a] : NAN;
        bt->wr[a][k] = needs & GR_NEED_OMEGA ? c->wr[a] : NAN;
    }
    earlier_slots(bt, k, c, dim);   /* from the true sliding, declared or not */
}

/* Zero the outputs, then lay down what the earlier slots of a chain would have written. */
static void reset_outputs(batch *bt, size_t n)
{
    for (size_t k = 0; k < n; k++) {
        bt->fn[k] = bt->in_fn[k];
        bt->kn[k] = bt->in_kn[k];
        for (int a = 0; a < 3; a++) {
            bt->ft[a][k] = bt->in_ft[a][k];
            bt->mr[a][k] = 0.0;
        }
    }
}

static uint64_t rng_state = 0x9E3779B97F4A7C15ull;
static double urand(void)   /* splitmix64: reproducible across platforms */
{
    uint64_t z = (rng_state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return (double)((z ^ (z >> 31)) >> 11) * 0x1.0p-53;
}
static double urange(double lo, double hi) { return lo + (hi - lo) * urand(); }

/* random unit normal and a sliding velocity perpendicular to it, of size speed */
static void random_frame(contact_in *c, int dim, double speed)
{
    double t[3] = {0};
    if (dim == 2) {
        double phi = urange(0.0, 2.0 * M_PI);
        c->n[0] = cos(phi), c->n[1] = sin(phi), c->n[2] = 0.0;
        t[0] = -c->n[1], t[1] = c->n[0];
    } else {
        double z = urange(-1.0, 1.0), phi = urange(0.0, 2.0 * M_PI), s = sqrt(1.0 - z * z);
        c->n[0] = s * cos(phi), c->n[1] = s * sin(phi), c->n[2] = z;
        double psi = urange(0.0, 2.0 * M_PI);
        double e1[3] = {-sin(phi), cos(phi), 0.0};
        double e2[3] = {c->n[1] * e1[2] - c->n[2] * e1[1], c->n[2] * e1[0] - c->n[0] * e1[2],
                        c->n[0] * e1[1] - c->n[1] * e1[0]};
        for (int a = 0; a < 3; a++)
            t[a] = cos(psi) * e1[a] + sin(psi) * e2[a];
    }
    for (int a = 0; a < 3; a++)
        c->vt[a] = speed * t[a];
}

static void random_spin(contact_in *c, int dim, double w)
{
    for (int a = 0; a < 3; a++)
        c->wr[a] = (dim == 3 || a == 2) ? w * urange(-1.0, 1.0) : 0.0;
}

static contact_in typical_contact(int dim)
{
    contact_in c = {0};
    random_frame(&c, dim, urange(-1.0, 1.0));
    random_spin(&c, dim, 100.0);
    c.ri = urange(1e-3, 1e-2);
    c.rj = urange(1e-3, 1e-2);
    c.delta = urange(1e-4, 1e-2) * c.ri * c.rj / (c.ri + c.rj);
    c.vn = urange(-1.0, 1.0);
    c.mi = urand() < 0.5;
    c.mj = urand() < 0.5;
    return c;
}

static contact_in mirrored(const contact_in *c)
{
    contact_in m = *c;
    for (int a = 0; a < 3; a++) {
        m.n[a] = -c->n[a];
        m.vt[a] = -c->vt[a];
        m.wr[a] = -c->wr[a];
    }
    m.ri = c->rj, m.rj = c->ri;
    m.mi = c->mj, m.mj = c->mi;
    return m;
}

/* ---- running a contact law ------------------------------------------------------------- */

typedef struct law {
    const gr_plugin *p;
    void *self;
    int dim;
    size_t stride;
} law;

static int run_steps(const law *lw, batch *bt, size_t n, int steps, gr_diag *d)
{
    bind(bt, lw->dim, n, lw->stride, lw->p->needs);
    if (bt->state)
        memset(bt->state, 0, CAP * lw->stride);   /* every contact starts fresh */
    for (int s = 0; s < steps; s++) {
        reset_outputs(bt, n);
        bt->b.time = s * DT;
        memset(d, 0, sizeof *d);
        int rc = lw->p->compute(lw->self, &bt->b, d);
        if (rc)
            return rc;
    }
    return GR_OK;
}

/* total force on i (normal plus tangential) and torque, as the core would apply them */
static void force_of(const batch *bt, size_t k, double f[3], double m[3])
{
    for (int a = 0; a < 3; a++) {
        f[a] = bt->fn[k] * bt->nrm[a][k] + bt->ft[a][k];
        m[a] = bt->mr[a][k];
    }
}

static double max_abs_force(const batch *bt, size_t n, int torque)
{
    double mx = 0.0;
    for (size_t k = 0; k < n; k++) {
        double f[3], m[3];
        force_of(bt, k, f, m);
        for (int a = 0; a < 3; a++)
            mx = fmax(mx, fabs(torque ? m[a] : f[a]));
    }
    return mx;
}

static const char *dim_tag(int dim) { return dim == 2 ? "2D" : "3D"; }

static void fill(batch *bt, const contact_in *c, size_t n, const law *lw)
{
    for (size_t k = 0; k < n; k++)
        put_contact(bt, k, &c[k], lw->dim, lw->p->needs);
}

static void check_zero(checker *ck, const law *lw, batch *bt, const contact_in *typ, size_t n,
                       double fref, double mref)
{
    contact_in c[CAP];
    for (size_t k = 0; k < n; k++) {
        c[k] = typ[k];
        c[k].delta = 0.0;
        c[k].vn = 0.0;
    }
    fill(bt, c, n, lw);
    gr_diag d;
    if (run_steps(lw, bt, n, STEPS, &d)) {
        report(ck, 0, "%s zero overlap: compute failed: %s", dim_tag(lw->dim), d.msg);
        return;
    }
    double f = max_abs_force(bt, n, 0), m = max_abs_force(bt, n, 1);
    int ok = f <= ZERO_TOL * fref && m <= ZERO_TOL * mref;
    report(ck, ok, "%s zero overlap (vn = 0, sliding and spinning): max |F| = %g N, |M| = %g "
           "N m (at typical overlaps: %g N, %g N m)", dim_tag(lw->dim), f, m, fref, mref);
}

static double swap_deviation(const batch *a, const batch *b, size_t n, double fref,
                             double mref)
{
    double dev = 0.0;
    for (size_t k = 0; k < n; k++) {
        double fa[3], ma[3], fb[3], mb[3];
        force_of(a, k, fa, ma);
        force_of(b, k, fb, mb);
        for (int c = 0; c < 3; c++) {
            if (fref > 0.0)
                dev = fmax(dev, fabs(fa[c] + fb[c]) / fref);
            if (mref > 0.0)
                dev = fmax(dev, fabs(ma[c] + mb[c]) / mref);
        }
        if (!(isfinite(fa[0] + fa[1] + fa[2] + ma[0] + ma[1] + ma[2])))
            dev = INFINITY;
    }
    return dev;
}

static void check_swap(checker *ck, const law *lw, batch *bt, batch *sw, const contact_in *typ,
                       size_t n, double fref, double mref)
{
    contact_in c[CAP];
    for (size_t k = 0; k < n; k++)
        c[k] = mirrored(&typ[k]);
    fill(sw, c, n, lw);
    gr_diag d;
    if (run_steps(lw, sw, n, STEPS, &d)) {
        report(ck, 0, "%s swap i<->j: compute failed: %s", dim_tag(lw->dim), d.msg);
        return;
    }
    double dev = swap_deviation(bt, sw, n, fref, mref);
    report(ck, dev <= SWAP_TOL, "%s swap i<->j: force and torque on i flip (max |F + F'| = %.3g "
           "of max |F|, tolerance %g, %d steps)", dim_tag(lw->dim), dev, SWAP_TOL, STEPS);
}

/* Every output finite, and outputs the plugin does not provide left as they came in. */
static int outputs_sane(const law *lw, const batch *bt, size_t n, char *why, size_t nwhy)
{
    uint32_t pr = lw->p->provides;
    for (size_t k = 0; k < n; k++) {
        static const char *out_name[8] = {"fn", "kn", "ft[0]", "ft[1]", "ft[2]", "mr[0]",
                                          "mr[1]", "mr[2]"};
        double v[8] = {bt->fn[k], bt->kn[k], bt->ft[0][k], bt->ft[1][k], bt->ft[2][k],
                       bt->mr[0][k], bt->mr[1][k], bt->mr[2][k]};
        for (int c = 0; c < 8; c++)
            if (!isfinite(v[c])) {
                snprintf(why, nwhy, "contact %zu (delta %g m, r* %g m, vn %g m/s, %s): %s = %g "
                         "(inputs not declared in needs are NaN here)", k, bt->delta[k],
                         bt->reff[k], bt->vn[k], bt->j[k] < 0 ? "wall" : "pair", out_name[c],
                         v[c]);
                return 0;
            }
        int touched = (!(pr & GR_PROVIDE_FN) && bt->fn[k] != bt->in_fn[k]) ? 1
                    : (!(pr & GR_PROVIDE_KN) && bt->kn[k] != bt->in_kn[k]) ? 2 : 0;
        for (int a = 0; a < 3 && !touched; a++) {
            if (!(pr & GR_PROVIDE_FT) && bt->ft[a][k] != bt->in_ft[a][k])
                touched = 3;
            if (!(pr & GR_PROVIDE_TORQUE) && bt->mr[a][k] != 0.0)
                touched = 4;
        }
        if (touched) {
            static const char *nm[] = {"", "fn", "kn", "ft", "mr"};
            snprintf(why, nwhy, "contact %zu: wrote %s, which it does not declare in provides",
                     k, nm[touched]);
            return 0;
        }
    }
    return 1;
}

static size_t extreme_contacts(contact_in *c, int dim)
{
    static const double radius[3][2] = {{1e-6, 1e-6}, {1e-6, 1.0}, {1.0, 1.0}};
    static const double frac[3] = {1e-12, 1e-3, 1.0};   /* overlap / reff */
    static const double speed[3] = {0.0, 1e-12, 1e3};
    size_t n = 0;
    for (int r = 0; r < 3; r++)
        for (int f = 0; f < 3; f++)
            for (int s = 0; s < 3; s++)
                for (int w = 0; w < 4; w++) {   /* w: approaching/separating, pair/wall */
                    contact_in x = {0};
                    random_frame(&x, dim, speed[s]);
                    random_spin(&x, dim, speed[s]);
                    x.ri = radius[r][0];
                    x.rj = radius[r][1];
                    x.wall = w >= 2;
                    double re = x.wall ? x.ri : x.ri * x.rj / (x.ri + x.rj);
                    x.delta = frac[f] * re;
                    x.vn = (w % 2 ? 1.0 : -1.0) * speed[s];
                    x.mi = (r + s) % 2;
                    x.mj = (r + f) % 2;
                    c[n++] = x;
                }
    return n;
}

static void check_extreme(checker *ck, const law *lw, batch *bt)
{
    contact_in c[CAP];
    size_t n = extreme_contacts(c, lw->dim);
    fill(bt, c, n, lw);
    gr_diag d;
    char why[256];
    if (run_steps(lw, bt, n, STEPS, &d))
        report(ck, 0, "%s extreme inputs: compute refused valid inputs: %s", dim_tag(lw->dim),
               d.msg);
    else if (!outputs_sane(lw, bt, n, why, sizeof why))
        report(ck, 0, "%s extreme inputs: %s", dim_tag(lw->dim), why);
    else
        report(ck, 1, "%s extreme inputs: %zu contacts (radii 1e-6..1 m, overlap 1e-12..1 "
               "r*, speeds 0..1e3, walls) all finite", dim_tag(lw->dim), n);
}

static void check_law(checker *ck, const law *lw)
{
    batch *bt = calloc(1, sizeof *bt), *sw = calloc(1, sizeof *sw);
    if (lw->stride) {
        bt->state = calloc(CAP, lw->stride);
        sw->state = calloc(CAP, lw->stride);
    }
    contact_in typ[64];
    size_t n = sizeof typ / sizeof *typ;
    for (size_t k = 0; k < n; k++)
        typ[k] = typical_contact(lw->dim);
    fill(bt, typ, n, lw);
    gr_diag d;
    char why[256];
    if (run_steps(lw, bt, n, STEPS, &d)) {
        report(ck, 0, "%s typical contacts: compute failed: %s", dim_tag(lw->dim), d.msg);
    } else if (!outputs_sane(lw, bt, n, why, sizeof why)) {
        report(ck, 0, "%s needs/provides: %s", dim_tag(lw->dim), why);
    } else {
        report(ck, 1, "%s needs/provides: finite with undeclared inputs NaN, writes only what "
               "it provides", dim_tag(lw->dim));
        double fref = max_abs_force(bt, n, 0), mref = max_abs_force(bt, n, 1);
        check_swap(ck, lw, bt, sw, typ, n, fref, mref);
        check_zero(ck, lw, sw, typ, n, fref, mref);
    }
    check_extreme(ck, lw, bt);
    free(bt->state);
    free(sw->state);
    free(bt);
    free(sw);
}

/* ---- boundaries ------------------------------------------------------------------------ */

typedef struct hits {
    size_t n, bad, np;
    char why[256];
} hits;

static int count_hit(void *ctx, const gr_wall_hit *h)
{
    hits *hs = ctx;
    hs->n++;
    double len = sqrt(h->nrm[0] * h->nrm[0] + h->nrm[1] * h->nrm[1] + h->nrm[2] * h->nrm[2]);
    int ok = h->p >= 0 && (size_t)h->p < hs->np && h->delta > 0.0 && isfinite(h->delta) &&
             fabs(len - 1.0) < 1e-9;   /* unit normal to round-off */
    for (int a = 0; a < 3; a++)
        ok = ok && isfinite(h->vsurf[a]) && isfinite(h->cpoint[a]) && isfinite(h->tangent[a]);
    if (!ok && !hs->bad++)
        snprintf(hs->why, sizeof hs->why, "particle %d: delta %g, |n| %g, vsurf (%g, %g, %g)",
                 h->p, h->delta, len, h->vsurf[0], h->vsurf[1], h->vsurf[2]);
    return GR_OK;
}

typedef struct cloud {
    size_t n;
    double x[3][CAP], r[CAP];
} cloud;

static int view_hits(const gr_boundary_ops *ops, void *self, const cloud *c, int dim,
                     double t, hits *hs, gr_diag *d)
{
    gr_particle_view pv = {.n = c->n, .dim = dim, .r = c->r, .time = t};
    for (int a = 0; a < dim; a++)
        pv.x[a] = c->x[a];
    memset(hs, 0, sizeof *hs);
    hs->np = c->n;
    memset(d, 0, sizeof *d);
    return ops->contacts(self, &pv, count_hit, hs, d);
}

/* particles spread over a 4 m box about the origin */
static void near_cloud(const gr_boundary_ops *ops, void *self, int dim, cloud *c)
{
    (void)ops;
    (void)self;
    double lo[3] = {-2.0, -2.0, -2.0}, hi[3] = {2.0, 2.0, 2.0};
    c->n = CAP;
    for (size_t k = 0; k < c->n; k++) {
        for (int a = 0; a < dim; a++)
            c->x[a][k] = urange(lo[a] - 0.1, hi[a] + 0.1);
        c->r[k] = k % 3 == 0 ? 1e-6 : urange(0.01, 0.2);
    }
}

static void check_far(checker *ck, const gr_boundary_ops *ops, void *self, int dim)
{
    cloud c = {0};
    int inside = 0;
    for (int a = 0; a < dim; a++)
        for (int s = -1; s <= 1; s += 2) {
            double x[3] = {0.0, 0.0, 0.0};
            x[a] = s * FAR;
            if (ops->outside(self, x, 0.01))
                continue;   /* behind the boundary: escaped, not "far away" */
            for (int b = 0; b < 3; b++)
                c.x[b][c.n] = x[b];
            c.r[c.n++] = 0.01;
            inside++;
        }
    hits hs;
    gr_diag d;
    if (!inside) {
        report(ck, 0, "%s far away: every point %g m out counts as outside", dim_tag(dim), FAR);
        return;
    }
    if (view_hits(ops, self, &c, dim, 0.0, &hs, &d))
        report(ck, 0, "%s far away: contacts failed: %s", dim_tag(dim), d.msg);
    else
        report(ck, hs.n == 0, "%s far away: %zu contacts for %d particles %g m out on the "
               "material side (expect 0)", dim_tag(dim), hs.n, inside, FAR);
}

static void check_boundary(checker *ck, const gr_plugin *p, void *self, int dim)
{
    const gr_boundary_ops *ops = p->extension ? p->extension(self, GR_EXT_BOUNDARY) : NULL;
    if (!ops || ops->struct_size < offsetof(gr_boundary_ops, measure_length) + sizeof(void *)
        || !ops->contacts || !ops->outside) {
        report(ck, 0, "%s extension \"%s\": missing, too small or without contacts/outside",
               dim_tag(dim), GR_EXT_BOUNDARY);
        return;
    }
    report(ck, 1, "%s extension \"%s\" (%u bytes)", dim_tag(dim), GR_EXT_BOUNDARY,
           ops->struct_size);
    cloud c;
    near_cloud(ops, self, dim, &c);
    hits hs;
    gr_diag d;
    for (int t = 0; t < 2; t++) {
        if (view_hits(ops, self, &c, dim, t * 1.0, &hs, &d)) {
            report(ck, 0, "%s contacts (t = %d s): failed: %s", dim_tag(dim), t, d.msg);
            continue;
        }
        report(ck, hs.bad == 0, "%s contacts (t = %d s): %zu hits of %zu particles, finite, "
               "unit normals, overlap > 0%s%s", dim_tag(dim), t, hs.n, c.n, hs.bad ? ": " : "",
               hs.why);
    }
    check_far(ck, ops, self, dim);
    if (ops->measure_length) {
        double L = ops->measure_length(self);
        report(ck, isfinite(L) && L >= 0.0, "%s measure_length = %g m (finite, >= 0)",
               dim_tag(dim), L);
    }
}

/* ---- one plugin ------------------------------------------------------------------------ */

static void check_plugin(checker *ck, const gr_plugin *p, const items *given)
{
    fprintf(ck->out, "%s '%s' %s: %s\n", gr_kind_name(p->kind), p->name, p->version,
            p->summary);
    int created = 0, pdim = 0;
    items base = {0};
    for (int dim = 2; dim <= 3; dim++) {
        items it = {0};
        synthesize(p, dim, given, &it);
        gr_instance *in = NULL;
        gr_diag d;
        char *text = items_text(&it);
        if (instantiate(p, &it, dim, &in, &d)) {
            fprintf(ck->out, "  -     %s create refused (%s): %s\n", dim_tag(dim), *text ? text :
                   "defaults", d.msg);
        } else {
            report(ck, 1, "%s create (%s)", dim_tag(dim), *text ? text : "defaults");
            created++;
            if (!pdim) {
                pdim = dim;
                items_copy(&base, &it);
            }
            if (p->kind == GR_KIND_BOUNDARY) {
                check_boundary(ck, p, gr_instance_self(in), dim);
            } else {
                law lw = {p, gr_instance_self(in), dim,
                          (gr_plugin_state_bytes(p, dim) + 7) & ~(size_t)7};
                check_law(ck, &lw);
            }
        }
        free(text);
        gr_instance_destroy(in);
        items_free(&it);
    }
    if (!created)
        report(ck, 0, "create: refused in 2D and 3D (give parameters with --params)");
    else
        check_params(ck, p, &base, pdim);
    items_free(&base);
}

int grc_check_file(const char *file, const char *params, FILE *out, grc_result *res,
                   gr_diag *d)
{
    items given = {0};
    *res = (grc_result){0};
    if (params && items_parse(&given, params)) {
        items_free(&given);
        return gr_diag_set(d, GR_ERR_INVALID, "parameters '%s': expected KEY = VALUE; ...",
                           params);
    }
    gr_registry *reg = NULL;
    if (gr_registry_open_file(file, &reg, d)) {
        fprintf(out, "  FAIL  load: %s\n", d->msg);
        items_free(&given);
        return d->status;
    }
    size_t n = gr_registry_count(reg);
    const char *path;
    gr_registry_plugin(reg, 0, &path);
    fprintf(out, "%s: %zu plugin%s, loaded and validated against ABI %d.%d\n", path, n,
            n == 1 ? "" : "s", GR_ABI_MAJOR, GR_ABI_MINOR);
    checker ck = {.out = out};
    for (size_t k = 0; k < n; k++)
        check_plugin(&ck, gr_registry_plugin(reg, k, NULL), &given);
    items_free(&given);
    gr_registry_close(reg);
    fprintf(out, "plugin-check: %d checks, %d failed\n", ck.checks, ck.failed);
    res->checks = ck.checks;
    res->failed = ck.failed;
    return GR_OK;
}
