/* Flat boundaries: "wall", a static plane (a line in 2D), and "belt", the same plane whose
 * surface runs along itself like a conveyor belt (SPEC "Loading: belt walls").
 *
 * Both share one geometry and one contacts routine; a wall is a belt that never moves, so
 * the two descriptors differ only in their parameter tables and create().
 *
 * Geometry: signed distance d = (x - point).n with n the unit normal into the material.
 * A particle of radius r touches when d < r, with overlap r - d. Its centre behind the
 * plane (d < 0) counts as tunnelled (outside). The geometry never moves; a belt only gives
 * the contact a surface velocity speed(t) * direction.
 *
 * Default tangent (the shear-stress direction) is n rotated by -90 deg about z:
 * (n_y, -n_x[, 0]). For the paper's box this gives AB (n = +x) t = -y, BC (n = +y) t = +x,
 * CD (n = -x) t = +y, which are exactly the belt directions of SPEC, so a belt with the
 * default direction and a positive speed runs the paper's way. In 3D, a normal along z has
 * no such rotation and gets t = (1, 0, 0).
 */
#include <granite/plugin_util.h>

#include <stdarg.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

enum { PROFILE_CONSTANT, PROFILE_RAMP, PROFILE_PIECEWISE };

typedef struct plane {
    const char *name;       /* "wall" or "belt", for messages */
    int dim;
    double point[3], n[3], t[3];
    double measure;
    /* surface motion; all zero for a wall */
    double dir[3];
    int profile;
    double speed, t0, ramp_time;
    int n_knots;
    double times[GR_PARAM_VEC_MAX], speeds[GR_PARAM_VEC_MAX];
} plane;

/* ---- parameters ------------------------------------------------------------------------ */

/* Optional vectors default to the empty list (def_str ""): NULL would make them required. */
enum { P_POINT, P_NORMAL, P_TANGENT, P_MEASURE, P_WALL_COUNT };
enum { P_DIRECTION = P_WALL_COUNT, P_SPEED, P_PROFILE, P_T0, P_RAMP, P_TIMES, P_SPEEDS,
       P_BELT_COUNT };

#define PLANE_SPECS                                                                          \
    [P_POINT] = {"point", GR_PARAM_VECTOR, "m", 0, NULL, GR_NO_BOUNDS,                       \
                 "a point of the plane (dim components)", 1},                                \
    [P_NORMAL] = {"normal", GR_PARAM_VECTOR, "1", 0, NULL, GR_NO_BOUNDS,                     \
                  "normal pointing into the material (dim components, normalised)", 1},      \
    [P_TANGENT] = {"tangent", GR_PARAM_VECTOR, "1", 0, "", GR_NO_BOUNDS,                     \
                   "shear-stress direction along the wall, projected onto the plane; "       \
                   "default (n_y, -n_x[, 0]), (1, 0, 0) for a 3D normal along z", 0},        \
    [P_MEASURE] = {"measure_length", GR_PARAM_DOUBLE, "m", 0, NULL, 0, GR_UNBOUNDED,              \
                   "length the normal force is spread over for stresses; 0: height of the "  \
                   "highest contact (side walls)", 0}

static const gr_param_spec wall_spec[] = {
    PLANE_SPECS,
    [P_WALL_COUNT] = {0},
};

static const gr_param_spec belt_spec[] = {
    PLANE_SPECS,
    [P_DIRECTION] = {"direction", GR_PARAM_VECTOR, "1", 0, "", GR_NO_BOUNDS,
                     "direction the surface runs, projected onto the plane and normalised; "
                     "default: tangent", 0},
    [P_SPEED] = {"speed", GR_PARAM_DOUBLE, "m/s", 0, NULL, GR_NO_BOUNDS,
                 "surface speed (constant profile) or final speed (ramp)", 0},
    [P_PROFILE] = {"profile", GR_PARAM_STRING, "1", 0, "constant", GR_NO_BOUNDS,
                   "speed over time: constant, ramp or piecewise", 0},
    [P_T0] = {"t0", GR_PARAM_DOUBLE, "s", 0, NULL, GR_NO_BOUNDS, "ramp: time the ramp starts", 0},
    [P_RAMP] = {"ramp_time", GR_PARAM_DOUBLE, "s", 0, NULL, 0, GR_UNBOUNDED,
                "ramp: time to reach speed (0: a step at t0)", 0},
    [P_TIMES] = {"times", GR_PARAM_VECTOR, "s", 0, "", GR_NO_BOUNDS,
                 "piecewise: strictly increasing knot times", 0},
    [P_SPEEDS] = {"speeds", GR_PARAM_VECTOR, "m/s", 0, "", GR_NO_BOUNDS,
                  "piecewise: speed at each knot; linear between, held outside", 0},
    [P_BELT_COUNT] = {0},
};

/* Every refusal names where, the plugin and what was wrong. */
static int refuse(const gr_params *p, const char *name, gr_diag *d, const char *fmt, ...)
{
    char what[GR_DIAG_MSG / 2];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(what, sizeof what, fmt, ap);
    va_end(ap);
    return gr_params_refuse(p, d, GR_ERR_INVALID, "boundary '%s': %s", name, what);
}

static double dot3(const double a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

/* Copies a vector parameter that must have dim components. */
static int read_vec(const gr_params *p, const char *name, int k, double out[3], gr_diag *d)
{
    const gr_value *v = &p->v[k];
    out[0] = out[1] = out[2] = 0.0;
    if (v->vec_len != p->dim || !v->vec)
        return refuse(p, name, d, "'%s' must have %d components in %dD (got %d)",
                      p->spec[k].name, p->dim, p->dim, v->vec_len);
    for (int i = 0; i < p->dim; i++) {
        if (!isfinite(v->vec[i]))
            return refuse(p, name, d, "'%s' component %d is not finite (got %g)",
                          p->spec[k].name, i, v->vec[i]);
        out[i] = v->vec[i];
    }
    return GR_OK;
}

/* Removes the normal component of a vector and normalises it; refuses one along n. */
static int in_plane_unit(const gr_params *p, const char *name, int k, const double n[3],
                         double out[3], gr_diag *d)
{
    double raw[3];
    int rc = read_vec(p, name, k, raw, d);
    if (rc)
        return rc;
    double len0 = sqrt(dot3(raw, raw)), dn = dot3(raw, n);
    for (int i = 0; i < 3; i++)
        out[i] = raw[i] - dn * n[i];
    double len = sqrt(dot3(out, out));
    /* relative test: a vector within ~1e-6 rad of the normal has no usable direction */
    if (!(len > 1e-6 * len0))
        return refuse(p, name, d, "'%s' (%g, %g, %g) has no component along the plane",
                      p->spec[k].name, raw[0], raw[1], raw[2]);
    for (int i = 0; i < 3; i++)
        out[i] /= len;
    return GR_OK;
}

static void default_tangent(const double n[3], double t[3])
{
    double len = hypot(n[0], n[1]);
    t[2] = 0.0;
    if (len > 1e-12) {
        t[0] = n[1] / len;
        t[1] = 0.0 - n[0] / len;   /* +0, not -0, for a normal along y */
    } else {
        t[0] = 1.0;
        t[1] = 0.0;
    }
}

static int read_geometry(const gr_params *p, plane *w, gr_diag *d)
{
    int rc = read_vec(p, w->name, P_POINT, w->point, d);
    if (!rc)
        rc = read_vec(p, w->name, P_NORMAL, w->n, d);
    if (rc)
        return rc;
    double len = sqrt(dot3(w->n, w->n));
    if (!(len > 0.0))
        return refuse(p, w->name, d, "'normal' must not be zero");
    for (int i = 0; i < 3; i++)
        w->n[i] /= len;
    if (p->v[P_TANGENT].vec_len > 0) {
        rc = in_plane_unit(p, w->name, P_TANGENT, w->n, w->t, d);
        if (rc)
            return rc;
    } else {
        default_tangent(w->n, w->t);
    }
    w->measure = p->v[P_MEASURE].num;
    if (!(w->measure >= 0.0) || !isfinite(w->measure))
        return refuse(p, w->name, d, "'measure_length' must be >= 0 (got %g)", w->measure);
    return GR_OK;
}

static int check_count(const gr_params *p, const char *name, int want, gr_diag *d)
{
    if (p->dim != 2 && p->dim != 3)
        return refuse(p, name, d, "dimension must be 2 or 3 (got %d)", p->dim);
    if (p->n != want)
        return gr_params_refuse(p, d, GR_ERR_PLUGIN, "boundary '%s': expected %d parameter "
                                "values, got %d", name, want, p->n);
    return GR_OK;
}

static int create_common(const gr_params *p, const char *name, int count, void **self,
                         gr_diag *d, plane **out)
{
    int rc = check_count(p, name, count, d);
    if (rc)
        return rc;
    plane *w = calloc(1, sizeof *w);
    if (!w)
        return gr_diag_set(d, GR_ERR_NOMEM, "boundary '%s': out of memory", name);
    w->name = name;
    w->dim = p->dim;
    w->profile = PROFILE_CONSTANT;
    rc = read_geometry(p, w, d);
    if (rc) {
        free(w);
        return rc;
    }
    *self = w;
    *out = w;
    return GR_OK;
}

static int wall_create(const gr_params *p, void **self, gr_diag *d)
{
    plane *w;
    return create_common(p, "wall", P_WALL_COUNT, self, d, &w);
}

/* ---- belt speed profile ---------------------------------------------------------------- */

/* A parameter set for another profile is a mistake in the scenario, not something to ignore. */
static int refuse_unused(const gr_params *p, const char *profile, const int *ks, int nk,
                         gr_diag *d)
{
    for (int i = 0; i < nk; i++)
        if (p->v[ks[i]].given)
            return refuse(p, "belt", d, "'%s' has no effect with profile '%s'",
                          p->spec[ks[i]].name, profile);
    return GR_OK;
}

static int read_piecewise(const gr_params *p, plane *b, gr_diag *d)
{
    const gr_value *tv = &p->v[P_TIMES], *sv = &p->v[P_SPEEDS];
    if (tv->vec_len < 1)
        return refuse(p, "belt", d, "profile 'piecewise' needs 'times' (got none)");
    if (sv->vec_len != tv->vec_len)
        return refuse(p, "belt", d, "'speeds' must have as many values as 'times' (%d, got %d)",
                      tv->vec_len, sv->vec_len);
    for (int i = 0; i < tv->vec_len; i++) {
        if (!isfinite(tv->vec[i]) || !isfinite(sv->vec[i]))
            return refuse(p, "belt", d, "'times'/'speeds' value %d is not finite (got %g, %g)",
                          i, tv->vec[i], sv->vec[i]);
        if (i > 0 && !(tv->vec[i] > tv->vec[i - 1]))
            return refuse(p, "belt", d, "'times' must increase strictly (value %d: %g after %g)",
                          i, tv->vec[i], tv->vec[i - 1]);
        b->times[i] = tv->vec[i];
        b->speeds[i] = sv->vec[i];
    }
    b->n_knots = tv->vec_len;
    return GR_OK;
}

static int read_profile(const gr_params *p, plane *b, gr_diag *d)
{
    static const int ramp_only[] = {P_T0, P_RAMP}, knots[] = {P_TIMES, P_SPEEDS};
    static const int not_piecewise[] = {P_SPEED, P_T0, P_RAMP};
    const char *s = p->v[P_PROFILE].str ? p->v[P_PROFILE].str : "constant";
    b->speed = p->v[P_SPEED].num;
    b->t0 = p->v[P_T0].num;
    b->ramp_time = p->v[P_RAMP].num;
    if (!isfinite(b->speed) || !isfinite(b->t0) || !(b->ramp_time >= 0.0))
        return refuse(p, "belt", d, "'speed', 't0' must be finite and 'ramp_time' >= 0 "
                      "(got %g, %g, %g)", b->speed, b->t0, b->ramp_time);
    if (strcmp(s, "constant") == 0) {
        b->profile = PROFILE_CONSTANT;
        int rc = refuse_unused(p, s, ramp_only, 2, d);
        return rc ? rc : refuse_unused(p, s, knots, 2, d);
    }
    if (strcmp(s, "ramp") == 0) {
        b->profile = PROFILE_RAMP;
        return refuse_unused(p, s, knots, 2, d);
    }
    if (strcmp(s, "piecewise") == 0) {
        b->profile = PROFILE_PIECEWISE;
        int rc = refuse_unused(p, s, not_piecewise, 3, d);
        return rc ? rc : read_piecewise(p, b, d);
    }
    return refuse(p, "belt", d, "'profile' must be constant, ramp or piecewise (got '%s')", s);
}

static int belt_create(const gr_params *p, void **self, gr_diag *d)
{
    plane *b = NULL;   /* set by create_common when it returns GR_OK */
    int rc = create_common(p, "belt", P_BELT_COUNT, self, d, &b);
    if (rc)
        return rc;
    if (p->v[P_DIRECTION].vec_len > 0)
        rc = in_plane_unit(p, "belt", P_DIRECTION, b->n, b->dir, d);
    else
        memcpy(b->dir, b->t, sizeof b->dir);
    if (!rc)
        rc = read_profile(p, b, d);
    if (rc) {
        free(b);
        *self = NULL;
    }
    return rc;
}

static double piecewise_speed(const plane *b, double t)
{
    const double *ts = b->times, *vs = b->speeds;
    int n = b->n_knots;
    if (t <= ts[0])
        return vs[0];
    if (t >= ts[n - 1])
        return vs[n - 1];
    int k = 1;
    while (ts[k] < t)   /* at most 64 knots, once per step: a scan is enough */
        k++;
    double f = (t - ts[k - 1]) / (ts[k] - ts[k - 1]);
    return vs[k - 1] + f * (vs[k] - vs[k - 1]);
}

static double speed_at(const plane *b, double t)
{
    switch (b->profile) {
    case PROFILE_RAMP:
        if (t <= b->t0)
            return 0.0;
        if (t >= b->t0 + b->ramp_time)
            return b->speed;
        return b->speed * (t - b->t0) / b->ramp_time;
    case PROFILE_PIECEWISE:
        return piecewise_speed(b, t);
    default:
        return b->speed;
    }
}

/* ---- boundary ops ---------------------------------------------------------------------- */

static int plane_contacts(void *self, const gr_particle_view *pv, gr_wall_emit emit,
                          void *ctx, gr_diag *d)
{
    (void)d;
    const plane *w = self;
    double v = speed_at(w, pv->time);
    gr_wall_hit h;
    memset(&h, 0, sizeof h);
    for (int k = 0; k < 3; k++) {
        h.nrm[k] = w->n[k];
        h.tangent[k] = w->t[k];
        h.vsurf[k] = v * w->dir[k];
    }
    int dim = w->dim;   /* the view has the scene's dim; x[2] is NULL in 2D */
    for (size_t i = 0; i < pv->n; i++) {
        double x[3] = {pv->x[0][i], pv->x[1][i], dim == 3 ? pv->x[2][i] : 0.0};
        double dist = 0.0;
        for (int k = 0; k < dim; k++)
            dist += (x[k] - w->point[k]) * w->n[k];
        if (!(dist < pv->r[i]))
            continue;
        h.p = (int32_t)i;
        h.delta = pv->r[i] - dist;
        for (int k = 0; k < 3; k++)
            h.cpoint[k] = x[k] - dist * w->n[k];
        int rc = emit(ctx, &h);
        if (rc)
            return rc;
    }
    return GR_OK;
}

static int plane_outside(void *self, const double *x, double r)
{
    (void)r;
    const plane *w = self;
    double dist = 0.0;
    for (int k = 0; k < w->dim; k++)
        dist += (x[k] - w->point[k]) * w->n[k];
    return dist < 0.0;
}

static double plane_measure_length(void *self)
{
    return ((const plane *)self)->measure;
}

/* a wall never moves and a belt moves only along its own surface */
static int plane_fixed(void *self)
{
    (void)self;
    return 1;
}

static const gr_boundary_ops plane_ops = {
    .struct_size = (uint32_t)sizeof(gr_boundary_ops),
    .contacts = plane_contacts,
    .outside = plane_outside,
    .measure_length = plane_measure_length,
    .fixed = plane_fixed,
};

static const void *plane_extension(void *self, const char *name)
{
    (void)self;
    if (name && strcmp(name, GR_EXT_BOUNDARY) == 0)
        return &plane_ops;
    return NULL;
}

static const gr_plugin wall_plugin = {
    GR_PLUGIN_INIT(GR_KIND_BOUNDARY, "wall", "1.0.0", "static plane (a line in 2D)"),
    .params = wall_spec,
    .create = wall_create,
    .destroy = gr_self_free,
    .extension = plane_extension,
};

static const gr_plugin belt_plugin = {
    GR_PLUGIN_INIT(GR_KIND_BOUNDARY, "belt", "1.0.0",
                   "fixed plane whose surface runs along itself (constant, ramp, piecewise "
                   "speed)"),
    .params = belt_spec,
    .create = belt_create,
    .destroy = gr_self_free,
    .extension = plane_extension,
};

GR_PLUGIN_EXPORT(&wall_plugin, &belt_plugin);
