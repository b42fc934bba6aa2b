/* "rough-floor": a rigid rough profile, the laboratory analogue of SPEC (a bottomless box
 * sliding over a rough profile). Seen from the box the profile slides underneath, so the
 * whole profile may translate: x_k(t) = x_k0 + velocity * t, surface velocity = velocity.
 *
 * profile "spheres": fixed spheres (discs in 2D) of radius `radius`, centres on a regular
 * grid x_min, x_min + spacing, ... <= x_max at height y (plus an optional jitter), and in 3D
 * also z_min ... <= z_max. Element k (2D) or m * nx + k (3D, m the z index).
 *
 * profile "sawtooth": teeth of length `spacing` and height `tooth_height` from x_min; each
 * rises linearly towards +x to its tip, then drops vertically. Every segment is a flat
 * part: element 2k is the ramp of tooth k, 2k + 1 its vertical face. The tip is convex, so
 * a particle beyond both segments' ends still touches the tip; that contact belongs to the
 * ramp (2k), so a particle rolling over the tip keeps one contact history. In 3D the teeth
 * are ridges along z from z_min to z_max (no rounding at the z ends).
 *
 * Only the few elements whose x (and z) range can reach a particle are examined: the grid
 * is regular, so their indices follow from the particle's position relative to the shifted
 * origin.
 *
 * Escape (outside): the centre lies below the profile's lowest point, which is the bottom
 * of the lowest sphere, or the sawtooth's base line. A particle that slipped through a gap
 * wider than its diameter falls until then. The profile's position is that of the latest
 * contacts() call, since outside() receives no time.
 */
#include <granite/plugin_util.h>

#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

#define NAME "rough-floor"
#define MAX_ELEMENTS 100000000.0   /* keeps elem in int32 and the jitter table in memory */

enum { PROFILE_SPHERES, PROFILE_SAWTOOTH };

typedef struct rough {
    int dim, profile;
    double radius, spacing, x_min, y, z_min, z_max, tooth, measure;
    double v[3];
    int nx, nz;             /* spheres: grid size; sawtooth: nx teeth, nz = 1 */
    double *dy;             /* jitter per sphere, NULL when there is none */
    double dy_min, dy_max;
    double time;            /* of the latest contacts() call */
} rough;

/* ---- parameters ------------------------------------------------------------------------ */

enum { P_RADIUS, P_SPACING, P_XMIN, P_XMAX, P_Y, P_ZMIN, P_ZMAX, P_JITTER, P_SEED, P_VELOCITY,
       P_PROFILE, P_TOOTH, P_MEASURE, P_COUNT };

static const gr_param_spec rough_spec[] = {
    /* The defaults make a floor of the paper's box (1 m wide) of touching 3 mm discs, so the
     * plugin runs (and plugin-check passes) without parameters; scenes give their own. */
    [P_RADIUS] = {"radius", GR_PARAM_DOUBLE, "m", 0.003, NULL, 0, GR_UNBOUNDED,
                  "spheres: radius of the fixed spheres (> 0)", 0},
    [P_SPACING] = {"spacing", GR_PARAM_DOUBLE, "m", 0.006, NULL, 0, GR_UNBOUNDED,
                   "distance between sphere centres, or tooth length (> 0)",
                   GR_PARAM_MIN_EXCLUSIVE},
    [P_XMIN] = {"x_min", GR_PARAM_DOUBLE, "m", -0.5, NULL, GR_NO_BOUNDS,
                "first sphere / tooth start", 0},
    [P_XMAX] = {"x_max", GR_PARAM_DOUBLE, "m", 0.5, NULL, GR_NO_BOUNDS,
                "end of the profile (the last whole sphere or tooth that fits)", 0},
    [P_Y] = {"y", GR_PARAM_DOUBLE, "m", 0, NULL, GR_NO_BOUNDS,
             "height of the sphere centres, or the sawtooth's base line", 0},
    [P_ZMIN] = {"z_min", GR_PARAM_DOUBLE, "m", 0, NULL, GR_NO_BOUNDS, "3D only: start along z", 0},
    [P_ZMAX] = {"z_max", GR_PARAM_DOUBLE, "m", 0, NULL, GR_NO_BOUNDS, "3D only: end along z", 0},
    [P_JITTER] = {"jitter", GR_PARAM_DOUBLE, "m", 0, NULL, 0, GR_UNBOUNDED,
                  "spheres: each height offset uniformly in [-jitter, jitter]", 0},
    [P_SEED] = {"seed", GR_PARAM_INT, "1", 1, NULL, 0, 9007199254740991.0,
                "seed of the jitter (splitmix64, deterministic)", 0},
    [P_VELOCITY] = {"velocity", GR_PARAM_VECTOR, "m/s", 0, "", GR_NO_BOUNDS,
                    "the whole profile translates at this velocity (dim components)", 0},
    [P_PROFILE] = {"profile", GR_PARAM_STRING, "1", 0, "spheres", GR_NO_BOUNDS,
                   "spheres or sawtooth", 0},
    [P_TOOTH] = {"tooth_height", GR_PARAM_DOUBLE, "m", 0, NULL, 0, GR_UNBOUNDED,
                 "sawtooth: height of each tooth (> 0)", 0},
    [P_MEASURE] = {"measure_length", GR_PARAM_DOUBLE, "m", 0, NULL, 0, GR_UNBOUNDED,
                   "length the normal force is spread over for stresses; default "
                   "x_max - x_min", 0},
    [P_COUNT] = {0},
};

static int refuse(const gr_params *p, gr_diag *d, const char *fmt, ...)
{
    char what[GR_DIAG_MSG / 2];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(what, sizeof what, fmt, ap);
    va_end(ap);
    return gr_params_refuse(p, d, GR_ERR_INVALID, "boundary '" NAME "': %s", what);
}

/* A parameter of the other profile, or of 3D in 2D, is a scenario mistake. */
static int refuse_given(const gr_params *p, int k, const char *why, gr_diag *d)
{
    if (p->v[k].given)
        return refuse(p, d, "'%s' has no effect %s (got %g)", p->spec[k].name, why,
                      p->v[k].num);
    return GR_OK;
}

static int read_velocity(const gr_params *p, rough *f, gr_diag *d)
{
    const gr_value *v = &p->v[P_VELOCITY];
    if (v->vec_len == 0)
        return GR_OK;
    if (v->vec_len != p->dim || !v->vec)
        return refuse(p, d, "'velocity' must have %d components in %dD (got %d)", p->dim,
                      p->dim, v->vec_len);
    for (int i = 0; i < p->dim; i++) {
        if (!isfinite(v->vec[i]))
            return refuse(p, d, "'velocity' component %d is not finite (got %g)", i,
                          v->vec[i]);
        f->v[i] = v->vec[i];
    }
    return GR_OK;
}

/* Grid count along one axis: how many steps of `spacing` fit in `len` (plus `extra`). */
static int grid_count(const gr_params *p, const char *axis, double len, double spacing,
                      int extra, gr_diag *d, int *out)
{
    if (!(len >= 0.0) || !isfinite(len))
        return refuse(p, d, "'%s_max' must not be below '%s_min' (length %g)", axis, axis, len);
    /* a hair of slack so that a range of exactly n spacings keeps its last element */
    double n = floor(len / spacing * (1.0 + 1e-12)) + extra;
    if (n < 1.0)
        return refuse(p, d, "the %s range %g is shorter than one tooth ('spacing' %g)", axis,
                      len, spacing);
    if (n > MAX_ELEMENTS)
        return refuse(p, d, "'spacing' %g gives %.0f elements along %s (at most %.0f)",
                      spacing, n, axis, MAX_ELEMENTS);
    *out = (int)n;
    return GR_OK;
}

static int read_extent(const gr_params *p, rough *f, gr_diag *d)
{
    f->spacing = p->v[P_SPACING].num;
    f->x_min = p->v[P_XMIN].num;
    f->y = p->v[P_Y].num;
    if (!(f->spacing > 0.0) || !isfinite(f->spacing))
        return refuse(p, d, "'spacing' must be > 0 (got %g)", f->spacing);
    if (!isfinite(f->x_min) || !isfinite(f->y))
        return refuse(p, d, "'x_min' and 'y' must be finite (got %g, %g)", f->x_min, f->y);
    int extra = f->profile == PROFILE_SPHERES ? 1 : 0;   /* n spheres vs n - 1 gaps */
    int rc = grid_count(p, "x", p->v[P_XMAX].num - f->x_min, f->spacing, extra, d, &f->nx);
    f->nz = 1;
    if (rc)
        return rc;
    if (p->dim == 2) {
        rc = refuse_given(p, P_ZMIN, "in 2D", d);
        return rc ? rc : refuse_given(p, P_ZMAX, "in 2D", d);
    }
    if (!p->v[P_ZMIN].given || !p->v[P_ZMAX].given)
        return refuse(p, d, "3D needs 'z_min' and 'z_max'");
    f->z_min = p->v[P_ZMIN].num;
    f->z_max = p->v[P_ZMAX].num;
    if (f->profile == PROFILE_SAWTOOTH) {
        if (!(f->z_max > f->z_min))
            return refuse(p, d, "'z_max' must be above 'z_min' (got %g, %g)", f->z_max,
                          f->z_min);
        return GR_OK;
    }
    rc = grid_count(p, "z", f->z_max - f->z_min, f->spacing, 1, d, &f->nz);
    if (!rc && (double)f->nx * f->nz > MAX_ELEMENTS)
        return refuse(p, d, "'spacing' %g gives %d x %d spheres (at most %.0f)", f->spacing,
                      f->nx, f->nz, MAX_ELEMENTS);
    return rc;
}

static uint64_t splitmix64(uint64_t *s)
{
    uint64_t z = (*s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

static int make_jitter(const gr_params *p, rough *f, gr_diag *d)
{
    double jitter = p->v[P_JITTER].num;
    if (!(jitter >= 0.0) || !isfinite(jitter))
        return refuse(p, d, "'jitter' must be >= 0 (got %g)", jitter);
    if (jitter == 0.0)
        return GR_OK;
    size_t n = (size_t)f->nx * (size_t)f->nz;
    f->dy = malloc(n * sizeof *f->dy);
    if (!f->dy)
        return gr_diag_set(d, GR_ERR_NOMEM, "boundary '" NAME "': no memory for %zu heights",
                           n);
    uint64_t s = (uint64_t)p->v[P_SEED].num;
    f->dy_min = jitter;
    f->dy_max = -jitter;
    for (size_t e = 0; e < n; e++) {
        double u = (double)(splitmix64(&s) >> 11) * 0x1.0p-53;   /* [0, 1) */
        f->dy[e] = jitter * (2.0 * u - 1.0);
        f->dy_min = fmin(f->dy_min, f->dy[e]);
        f->dy_max = fmax(f->dy_max, f->dy[e]);
    }
    return GR_OK;
}

static int read_shape(const gr_params *p, rough *f, gr_diag *d)
{
    const char *s = p->v[P_PROFILE].str ? p->v[P_PROFILE].str : "spheres";
    if (strcmp(s, "sawtooth") == 0) {
        f->profile = PROFILE_SAWTOOTH;
        f->tooth = p->v[P_TOOTH].num;
        if (!(f->tooth > 0.0) || !isfinite(f->tooth))
            return refuse(p, d, "profile 'sawtooth' needs 'tooth_height' > 0 (got %g)",
                          f->tooth);
        int rc = refuse_given(p, P_RADIUS, "with profile 'sawtooth'", d);
        return rc ? rc : refuse_given(p, P_JITTER, "with profile 'sawtooth'", d);
    }
    if (strcmp(s, "spheres") != 0)
        return refuse(p, d, "'profile' must be spheres or sawtooth (got '%s')", s);
    f->profile = PROFILE_SPHERES;
    f->radius = p->v[P_RADIUS].num;
    if (!(f->radius > 0.0) || !isfinite(f->radius))
        return refuse(p, d, "profile 'spheres' needs 'radius' > 0 (got %g)", f->radius);
    return refuse_given(p, P_TOOTH, "with profile 'spheres'", d);
}

static int read_all(const gr_params *p, rough *f, gr_diag *d)
{
    int rc = read_shape(p, f, d);
    if (!rc)
        rc = read_extent(p, f, d);
    if (!rc)
        rc = read_velocity(p, f, d);
    if (!rc)
        rc = make_jitter(p, f, d);
    if (rc)
        return rc;
    f->measure = p->v[P_MEASURE].given ? p->v[P_MEASURE].num : p->v[P_XMAX].num - f->x_min;
    if (!(f->measure >= 0.0) || !isfinite(f->measure))
        return refuse(p, d, "'measure_length' must be >= 0 (got %g)", f->measure);
    return GR_OK;
}

static void rough_destroy(void *self)
{
    rough *f = self;
    if (f)
        free(f->dy);
    free(f);
}

static int rough_create(const gr_params *p, void **self, gr_diag *d)
{
    if (p->dim != 2 && p->dim != 3)
        return refuse(p, d, "dimension must be 2 or 3 (got %d)", p->dim);
    if (p->n != P_COUNT)
        return gr_params_refuse(p, d, GR_ERR_PLUGIN, "boundary '" NAME "': expected %d "
                                "parameter values, got %d", P_COUNT, p->n);
    rough *f = calloc(1, sizeof *f);
    if (!f)
        return gr_diag_set(d, GR_ERR_NOMEM, "boundary '" NAME "': out of memory");
    f->dim = p->dim;
    int rc = read_all(p, f, d);
    if (rc) {
        rough_destroy(f);
        return rc;
    }
    *self = f;
    return GR_OK;
}

/* ---- contacts -------------------------------------------------------------------------- */

/* What every hit of one contacts() call shares. */
typedef struct scan {
    const rough *f;
    double shift[3];        /* velocity * time */
    gr_wall_emit emit;
    void *ctx;
    gr_wall_hit h;
} scan;

/* Clamps the index range [a, b] (whole numbers as doubles) to [0, n - 1]. Done in floating
 * point first, so a far particle never overflows the int cast, and a NaN position (which
 * the core reports as a numeric failure) makes an empty range, not a scan of everything. */
static int index_range(double a, double b, int n, int *lo, int *hi)
{
    if (!(a <= b) || b < 0.0 || a > (double)(n - 1))
        return 0;
    *lo = (int)fmax(a, 0.0);
    *hi = (int)fmin(b, (double)(n - 1));
    return 1;
}

/* Grid points within reach of coordinate u (relative to the shifted origin). */
static int reach_range(double u, double reach, double spacing, int n, int *lo, int *hi)
{
    return index_range(ceil((u - reach) / spacing), floor((u + reach) / spacing), n, lo, hi);
}

static int emit_hit(scan *s, int32_t p, int32_t elem, const double nrm[3], double delta,
                    const double cp[3])
{
    for (int k = 0; k < 3; k++) {
        s->h.nrm[k] = nrm[k];
        s->h.cpoint[k] = cp[k];
    }
    s->h.p = p;
    s->h.elem = elem;
    s->h.delta = delta;
    return s->emit(s->ctx, &s->h);
}

static int sphere_hit(scan *s, int32_t p, const double x[3], double r, int k, int m)
{
    const rough *f = s->f;
    int e = m * f->nx + k;
    double c[3] = {f->x_min + k * f->spacing + s->shift[0],
                   f->y + (f->dy ? f->dy[e] : 0.0) + s->shift[1],
                   f->dim == 3 ? f->z_min + m * f->spacing + s->shift[2] : 0.0};
    double q[3] = {x[0] - c[0], x[1] - c[1], x[2] - c[2]};
    double reach = r + f->radius, d2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2];
    if (!(d2 < reach * reach))
        return GR_OK;
    double dist = sqrt(d2), nrm[3] = {0.0, 1.0, 0.0};   /* centre on centre: push up */
    if (dist > 0.0)
        for (int i = 0; i < 3; i++)
            nrm[i] = q[i] / dist;
    double cp[3] = {c[0] + f->radius * nrm[0], c[1] + f->radius * nrm[1],
                    c[2] + f->radius * nrm[2]};
    return emit_hit(s, p, e, nrm, reach - dist, cp);
}

static int spheres_particle(scan *s, int32_t p, const double x[3], double r)
{
    const rough *f = s->f;
    double reach = r + f->radius, yy = x[1] - f->y - s->shift[1];
    if (yy - f->dy_max >= reach || yy - f->dy_min <= -reach)
        return GR_OK;
    int klo, khi, mlo = 0, mhi = 0;
    if (!reach_range(x[0] - f->x_min - s->shift[0], reach, f->spacing, f->nx, &klo, &khi))
        return GR_OK;
    if (f->dim == 3 &&
        !reach_range(x[2] - f->z_min - s->shift[2], reach, f->spacing, f->nz, &mlo, &mhi))
        return GR_OK;
    for (int m = mlo; m <= mhi; m++)
        for (int k = klo; k <= khi; k++) {
            int rc = sphere_hit(s, p, x, r, k, m);
            if (rc)
                return rc;
        }
    return GR_OK;
}

/* Tooth k in local coordinates (u, w) = (x - tooth start, y - base): the ramp runs from
 * (0, 0) to the tip (s, h), the face from the tip down to (s, 0). Only centres in front of
 * a segment (0 <= distance) touch it: from behind, a particle on one tooth's ramp would
 * otherwise touch that tooth's face. */
static int tooth_hits(scan *s, int32_t p, const double x[3], double r, int k)
{
    const rough *f = s->f;
    double sp = f->spacing, h = f->tooth, len = hypot(sp, h);
    double a = f->x_min + k * sp + s->shift[0], base = f->y + s->shift[1];
    double u = x[0] - a, w = x[1] - base;
    double along = (u * sp + w * h) / len, off = (-u * h + w * sp) / len;
    int rc = GR_OK;
    if (along >= 0.0 && along < len && off >= 0.0 && off < r) {
        double nrm[3] = {-h / len, sp / len, 0.0};
        double cp[3] = {a + along * sp / len, base + along * h / len, x[2]};
        rc = emit_hit(s, p, 2 * k, nrm, r - off, cp);
    } else if (along >= len && w >= h) {   /* the tip's own region, owned by the ramp */
        double q[2] = {u - sp, w - h}, dist = hypot(q[0], q[1]);
        double nrm[3] = {0.0, 1.0, 0.0}, cp[3] = {a + sp, base + h, x[2]};
        if (dist > 0.0) {
            nrm[0] = q[0] / dist;
            nrm[1] = q[1] / dist;
        }
        if (dist < r)
            rc = emit_hit(s, p, 2 * k, nrm, r - dist, cp);
    }
    double off_face = u - sp;
    if (!rc && w > 0.0 && w < h && off_face >= 0.0 && off_face < r) {
        double nrm[3] = {1.0, 0.0, 0.0}, cp[3] = {a + sp, x[1], x[2]};
        rc = emit_hit(s, p, 2 * k + 1, nrm, r - off_face, cp);
    }
    return rc;
}

static int sawtooth_particle(scan *s, int32_t p, const double x[3], double r)
{
    const rough *f = s->f;
    double w = x[1] - f->y - s->shift[1];
    if (w < 0.0 || w >= f->tooth + r)
        return GR_OK;
    if (f->dim == 3) {
        double z = x[2] - s->shift[2];
        if (z < f->z_min || z > f->z_max)
            return GR_OK;
    }
    /* teeth cover [k s, (k + 1) s): the one under the centre and those within r */
    double u = x[0] - f->x_min - s->shift[0];
    int lo, hi;
    if (!index_range(floor((u - r) / f->spacing), floor((u + r) / f->spacing), f->nx, &lo, &hi))
        return GR_OK;
    for (int k = lo; k <= hi; k++) {
        int rc = tooth_hits(s, p, x, r, k);
        if (rc)
            return rc;
    }
    return GR_OK;
}

static int rough_contacts(void *self, const gr_particle_view *pv, gr_wall_emit emit,
                          void *ctx, gr_diag *d)
{
    (void)d;
    rough *f = self;
    f->time = pv->time;
    scan s = {.f = f, .emit = emit, .ctx = ctx};
    for (int k = 0; k < 3; k++) {
        s.shift[k] = f->v[k] * pv->time;
        s.h.vsurf[k] = f->v[k];
    }
    /* stresses on the floor are measured along its mean line, as for the paper's BC */
    s.h.tangent[0] = 1.0;
    s.h.r_elem = f->profile == PROFILE_SPHERES ? f->radius : 0.0;
    for (size_t i = 0; i < pv->n; i++) {
        double x[3] = {pv->x[0][i], pv->x[1][i], f->dim == 3 ? pv->x[2][i] : 0.0};
        int rc = f->profile == PROFILE_SPHERES ? spheres_particle(&s, (int32_t)i, x, pv->r[i])
                                               : sawtooth_particle(&s, (int32_t)i, x, pv->r[i]);
        if (rc)
            return rc;
    }
    return GR_OK;
}

/* ---- the rest of the ops --------------------------------------------------------------- */

static double lowest_point(const rough *f)
{
    double y = f->y + f->v[1] * f->time;
    return f->profile == PROFILE_SPHERES ? y + f->dy_min - f->radius : y;
}

static int rough_outside(void *self, const double *x, double r)
{
    (void)r;
    return x[1] < lowest_point(self);
}

static double rough_measure_length(void *self)
{
    return ((const rough *)self)->measure;
}

/* the profile's mean surface is horizontal, its material above (+y): the wall stresses project
 * the whole contact force on it, not on each disc's or tooth's tilted normal */
static void rough_measure_normal(void *self, double n[3])
{
    (void)self;
    n[0] = 0.0;
    n[1] = 1.0;
    n[2] = 0.0;
}

/* fixed unless the profile translates */
static int rough_fixed(void *self)
{
    const rough *f = self;
    return f->v[0] == 0.0 && f->v[1] == 0.0 && f->v[2] == 0.0;
}

static const gr_boundary_ops rough_ops = {
    .struct_size = (uint32_t)sizeof(gr_boundary_ops),
    .contacts = rough_contacts,
    .outside = rough_outside,
    .measure_length = rough_measure_length,
    .fixed = rough_fixed,
    .measure_normal = rough_measure_normal,
};

static const void *rough_extension(void *self, const char *name)
{
    (void)self;
    if (name && strcmp(name, GR_EXT_BOUNDARY) == 0)
        return &rough_ops;
    return NULL;
}

static const gr_plugin rough_plugin = {
    GR_PLUGIN_INIT(GR_KIND_BOUNDARY, NAME, "1.1.0",
                   "rigid rough profile (fixed spheres or sawtooth), optionally translating"),
    .params = rough_spec,
    .create = rough_create,
    .destroy = rough_destroy,
    .extension = rough_extension,
};

GR_PLUGIN_EXPORT(&rough_plugin);
