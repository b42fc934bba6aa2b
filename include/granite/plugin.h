/* granite plugin ABI: the only header a plugin needs.
 *
 * A plugin shared object exports one function, gr_plugin_query(index), that returns
 * descriptors by index until NULL, so one .so may hold several plugins (after LADSPA).
 *
 * Versioning: a descriptor opens with abi_major, abi_minor and struct_size. The core refuses
 * another major, or a minor newer than its own. A minor bump only ever appends fields at the
 * end of a struct; the core reads a later field only when struct_size says it is there
 * (after SQLite's iVersion and LV2's size checks). A major bump may change anything.
 *
 * Data flow: the core computes contact geometry and relative velocities, packs contacts into
 * a structure-of-arrays batch and calls each slot's compute once per batch, in the order
 * normal -> damping -> tangential -> rolling. Plugins never touch particle arrays; they read
 * the batch inputs and write the batch outputs, so their loops are alias-free.
 *
 * Threads (ABI 1.2 writes down what every 1.x core has done):
 *  - create, destroy, extension and every boundary op except contacts are called from one
 *    thread, never concurrently with anything else of the same plugin;
 *  - compute of a contact law may run on several worker threads at once with the SAME self,
 *    each on its own batch (the parallel pair pass; a wall whose chain is the scene's runs
 *    its batches on worker 0 while the other workers run pair batches). So compute treats
 *    self as read-only after create, and keeps all per-contact memory in the batch's state;
 *  - a boundary's contacts is called from one thread at a time (possibly another thread
 *    each step), never concurrently with itself, so it may update its own self.
 *
 * Failures: a function that fails returns a nonzero gr_status and says why in its gr_diag.
 * A compute that returns nonzero without a message still stops the run; the core then
 * writes a default message naming the plugin.
 */
#ifndef GRANITE_PLUGIN_H
#define GRANITE_PLUGIN_H

#include <math.h>
#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define GR_ABI_MAJOR 1
#define GR_ABI_MINOR 2

#if defined(_WIN32)
#define GR_EXPORT __declspec(dllexport)
#else
#define GR_EXPORT __attribute__((visibility("default")))
#endif

/* ---- status and diagnostics ------------------------------------------------------------ */

typedef enum gr_status {
    GR_OK = 0,
    GR_ERR_INVALID = 1,   /* bad input: scenario value, parameter, file contents */
    GR_ERR_IO = 2,        /* a file could not be read or written */
    GR_ERR_PLUGIN = 3,    /* a plugin could not be loaded or refused its inputs */
    GR_ERR_NUMERIC = 4,   /* NaN, runaway energy, excessive overlap */
    GR_ERR_NOMEM = 5,
    GR_ERR_INTERRUPTED = 6
} gr_status;

#define GR_DIAG_MSG 1024
/* Where a plugin or the core puts the reason for a failure. Plugins never print. */
typedef struct gr_diag {
    int status;
    char msg[GR_DIAG_MSG];
} gr_diag;

/* ---- kinds and parameters -------------------------------------------------------------- */

typedef enum gr_kind {
    GR_KIND_NORMAL = 0,
    GR_KIND_DAMPING = 1,
    GR_KIND_TANGENTIAL = 2,
    GR_KIND_ROLLING = 3,
    GR_KIND_BOUNDARY = 4,
    GR_KIND_COUNT
} gr_kind;

typedef enum gr_param_type {
    GR_PARAM_DOUBLE = 0,
    GR_PARAM_INT = 1,
    GR_PARAM_BOOL = 2,
    GR_PARAM_STRING = 3,
    GR_PARAM_VECTOR = 4   /* a list of doubles, up to GR_PARAM_VEC_MAX */
} gr_param_type;

#define GR_PARAM_VEC_MAX 64

/* "No bound" in a gr_param_spec (ABI 1.2): min = -GR_UNBOUNDED for no lower bound,
 * max = GR_UNBOUNDED for no upper one. The conventions of 1.0 and 1.1 keep working, so
 * plugins built with them load unchanged: min > max means no bound on either side, and a
 * bound at or beyond +-1e300 (DBL_MAX, INFINITY) is an open end. */
#define GR_UNBOUNDED HUGE_VAL

/* The bits of gr_param_spec.required (ABI 1.2; until 1.1 the word was a yes/no). */
#define GR_PARAM_REQUIRED 1       /* the scenario must give it (def is ignored) */
#define GR_PARAM_MIN_EXCLUSIVE 2  /* min itself is refused: values must be > min */
#define GR_PARAM_MAX_EXCLUSIVE 4  /* max itself is refused: values must be < max */

/* One parameter a plugin accepts. The core parses scenario values against these, so all
 * plugins report errors alike. min/max bound doubles, ints and each vector element,
 * inclusively unless a GR_PARAM_*_EXCLUSIVE bit says otherwise. A table of specs ends with
 * an entry whose name is NULL. */
typedef struct gr_param_spec {
    const char *name;
    gr_param_type type;
    const char *unit;       /* "Pa", "1", "m/s" ... ; "1" for dimensionless */
    double def;             /* default for DOUBLE/INT/BOOL */
    /* default for STRING. For a number (ABI 1.2), what its default means when the default
     * stands for a value from elsewhere ("the materials' E"): `granite check` and reports
     * print it instead of the number. */
    const char *def_str;
    double min, max;        /* -GR_UNBOUNDED / GR_UNBOUNDED: no bound on that side */
    const char *doc;
    /* GR_PARAM_* bits (1.2). The name is 1.0's, when the word only said "required": kept,
     * and kept a plain int, so tables written then, positional or designated, compile
     * unchanged. Read it through gr_param_flags(), which knows what an older minor meant. */
    int required;
} gr_param_spec;

typedef struct gr_value {
    double num;             /* DOUBLE, INT, BOOL (0/1) */
    const char *str;        /* STRING */
    const double *vec;      /* VECTOR */
    int vec_len;
    int given;              /* nonzero when the scenario set it (not a default) */
} gr_value;

/* A material, as the scenario defines it. Plugins that need per-pair properties (Hertz's E*)
 * read this table at create time and index it with the batch's material ids. */
typedef struct gr_material {
    const char *name;
    double density;         /* kg/m^3 */
    double young;           /* Pa */
    double poisson;         /* 1 */
} gr_material;

/* What create() receives: the resolved parameter values in the order of the plugin's spec,
 * plus the scene context. */
typedef struct gr_params {
    const gr_param_spec *spec;
    const gr_value *v;       /* v[k] belongs to spec[k] */
    int n;
    int dim;                 /* 2 or 3 */
    const gr_material *materials;
    int n_materials;
    double normal_exponent;  /* for damping laws: F_n ~ delta^p of the chain's normal law */
    const char *where;       /* "scenarios/x.cfg:14" for messages */
} gr_params;

/* ---- needs and provides ---------------------------------------------------------------- */
/* Inputs a slot reads beyond the always-present geometry (normal, overlap, normal velocity,
 * effective radius and mass). The core checks at load time that every need is met by the
 * core or an earlier slot, and computes only what some slot needs. */
enum {
    GR_NEED_OMEGA = 1u << 0,     /* relative angular velocity wr (needs spin integration) */
    GR_NEED_VT = 1u << 1,        /* tangential relative velocity at the contact point */
    GR_NEED_FN = 1u << 2,        /* normal force from the normal (and damping) slot */
    GR_NEED_KN = 1u << 3,        /* normal tangent stiffness from the normal slot */
    GR_NEED_MATERIAL = 1u << 4,  /* per-contact material ids mi, mj */
    GR_NEED_FT = 1u << 5,        /* tangential force from the tangential slot */
    GR_NEED_INERTIA = 1u << 6,   /* effective moment of inertia ieff */
    GR_NEED_CONTACTS = 1u << 7   /* ABI 1.2: zi, zj, bounds on each particle's contacts */
};
enum {
    GR_PROVIDE_FN = 1u << 0,     /* writes fn */
    GR_PROVIDE_KN = 1u << 1,     /* writes kn */
    GR_PROVIDE_FT = 1u << 2,     /* writes ft (force on i, tangent plane) */
    GR_PROVIDE_TORQUE = 1u << 3  /* writes mr (rolling torque on i; j gets -mr) */
};

/* ---- the contact batch ----------------------------------------------------------------- */
/* Structure of arrays, n contacts. Component arrays are indexed [axis][contact]; in 2D the
 * plane is (x, y), axis 2 of vectors is NULL, and rotation is about z, so angular
 * quantities use only axis 2 (wr[0], wr[1], mr[0], mr[1] are NULL).
 * Sign conventions: nrm points from j to i (towards i); overlap delta > 0; vn = (v_i - v_j).n
 * (negative while approaching); vt, wr are i relative to j; forces and torques are those on
 * i; the core applies the opposite to j. For a wall contact j < 0 and the wall moves with
 * its surface velocity, already folded into vn and vt. */
typedef struct gr_contact_batch {
    size_t n;
    int dim;
    double dt;
    double time;
    const int32_t *i, *j;
    const double *nrm[3];
    const double *delta;
    const double *vn;
    const double *vt[3];      /* GR_NEED_VT */
    const double *wr[3];      /* GR_NEED_OMEGA: w_i - w_j */
    const double *reff;       /* r_i r_j / (r_i + r_j); r_i for a wall */
    const double *meff;       /* m_i m_j / (m_i + m_j); m_i for a wall */
    const double *ieff;       /* GR_NEED_INERTIA: I_i I_j / (I_i + I_j); I_i for a wall */
    const int32_t *mi, *mj;   /* GR_NEED_MATERIAL */
    /* per-contact state of this slot: state + k * state_stride bytes, state_size bytes each,
     * zeroed when a contact starts; the core keeps it across steps and neighbour rebuilds */
    void *state;
    size_t state_stride;
    /* outputs, zeroed by the core before the chain runs */
    double *fn;               /* normal force magnitude on i along nrm (>0 repulsive) */
    double *kn;               /* dFn/ddelta, for damping laws */
    double *ft[3];            /* tangential force on i */
    double *mr[3];            /* rolling torque on i */
    /* ABI 1.2, GR_NEED_CONTACTS (NULL otherwise): an upper bound on the number of contacts
     * particle i (zi) and j (zj; 1 for a wall) can have in this force evaluation, >= 1:
     * its neighbour-list pairs plus two per wall. A law that must share something among a
     * particle's contacts (model A's clamp) divides by it. */
    const int32_t *zi, *zj;
} gr_contact_batch;

/* ---- boundaries ------------------------------------------------------------------------ */
/* A boundary plugin (kind GR_KIND_BOUNDARY) returns, from extension(GR_EXT_BOUNDARY), a
 * gr_boundary_ops. Its compute entry is unused (may be NULL); the core asks it for contacts
 * with a batch of particles each step. The contact forces then go through the wall's own
 * contact chain, with the surface velocity folded into the relative velocity. */
#define GR_EXT_BOUNDARY "gr.boundary.v1"
#define GR_EXT_NORMAL_INFO "gr.normal_info.v1"
/* A law whose inputs depend on its parameters (rolling "a" needs the contact bounds and
 * ieff only with its clamp) may return, from extension(GR_EXT_NEEDS), a const uint32_t of
 * this instance's needs. The core computes the descriptor's needs ANDed with it, so the
 * descriptor's stay the upper bound checked at load time; without the extension (or from
 * a core that does not ask) the descriptor's apply. The array of an input left out is NULL
 * in the batch. Added within ABI 1.2 without a minor bump: either side may lack it and the
 * law still runs, with the descriptor's needs. */
#define GR_EXT_NEEDS "gr.needs.v1"

typedef struct gr_normal_info {
    double exponent;          /* F ~ delta^exponent (1 linear, 1.5 Hertz) */
} gr_normal_info;

typedef struct gr_particle_view {
    size_t n;
    int dim;
    const double *x[3];
    const double *r;
    double time;
} gr_particle_view;

/* One particle-wall contact found by a boundary. elem distinguishes the parts of a
 * boundary (the fixed spheres of a rough floor) so each keeps its own contact history; it
 * may be any non-negative int32 (since 1.2 the core no longer keeps only its low 24 bits). */
typedef struct gr_wall_hit {
    int32_t p;                /* particle index in the view */
    int32_t elem;             /* 0 .. INT32_MAX */
    double nrm[3];            /* unit normal from the wall towards the particle centre */
    double delta;             /* overlap > 0 */
    double vsurf[3];          /* velocity of the wall surface at the contact point */
    double tangent[3];        /* unit vector along the wall, for shear stress measurement */
    double r_elem;            /* radius of curvature of the wall part, 0 for flat */
    double cpoint[3];         /* contact point */
} gr_wall_hit;

typedef int (*gr_wall_emit)(void *ctx, const gr_wall_hit *hit);

typedef struct gr_boundary_ops {
    uint32_t struct_size;
    /* report every contact of the view's particles with this boundary through emit */
    int (*contacts)(void *self, const gr_particle_view *pv, gr_wall_emit emit, void *ctx,
                    gr_diag *d);
    /* where a particle counts as escaped: 1 if centre x is on the outer side, else 0 */
    int (*outside)(void *self, const double *x, double r);
    /* Unused since 1.2 (1.1 called it `bounds`, and the core never read it); set to NULL.
     * It keeps its place, so the layout and the plugins built before are unchanged. */
    void (*reserved_bounds)(void *self, double lo[3], double hi[3]);
    /* stress measurement: length over which the normal force is spread, see SPEC; 0 means
     * "use the height of the highest contact" (side walls) */
    double (*measure_length)(void *self);
    /* ABI 1.1 (may be NULL): 1 when the boundary's geometry never moves in space (its
     * surface velocity may change, as a belt's does). The core then asks contacts() only
     * about the particles it found within a neighbour skin of the boundary at the last
     * neighbour-list build, instead of about every particle every step. */
    int (*fixed)(void *self);
    /* ABI 1.2 (may be NULL): the unit normal of the boundary's mean surface, into the
     * material, for a boundary whose parts are tilted (a rough floor's discs or teeth): wall
     * stresses then project the total contact force on this normal and on the hit's tangent,
     * so a grain resting in a pocket loads the floor by its weight. NULL: each part's own
     * normal is the wall's (a plane). */
    void (*measure_normal)(void *self, double n[3]);
} gr_boundary_ops;

/* ---- the descriptor -------------------------------------------------------------------- */
typedef struct gr_plugin {
    uint16_t abi_major, abi_minor;
    uint32_t struct_size;
    gr_kind kind;
    const char *name;
    const char *version;
    const char *summary;
    const gr_param_spec *params;   /* NULL-name terminated; may be NULL for none */
    size_t state_size;             /* bytes of history per contact, 0 if none */
    uint32_t needs, provides;
    int (*create)(const gr_params *p, void **self, gr_diag *d);
    void (*destroy)(void *self);
    /* once per batch; may run on several threads at once with this self (see the top) */
    int (*compute)(void *self, gr_contact_batch *b, gr_diag *d);
    const void *(*extension)(void *self, const char *name);   /* NULL or unknown: none */
    /* ABI 1.1: bytes of history per contact in 2D scenes, at most state_size (a 2D spring
     * can be one signed length instead of a 3-vector); 0 means state_size. The pair list
     * keeps this for every neighbour pair, so it is memory the whole run holds. */
    size_t state_size_2d;
} gr_plugin;

/* The history bytes a descriptor asks for in a scene of dimension dim (any minor). */
static inline size_t gr_plugin_state_bytes(const gr_plugin *p, int dim)
{
    size_t end = (size_t)((const char *)&p->state_size_2d - (const char *)p) +
                 sizeof p->state_size_2d;
    if (dim == 2 && p->struct_size >= end && p->state_size_2d > 0)
        return p->state_size_2d;
    return p->state_size;
}

/* The GR_PARAM_* bits of spec entry s of descriptor p, whatever minor p was built for:
 * until 1.1 any nonzero `required` meant required and nothing else. */
static inline int gr_param_flags(const gr_plugin *p, const gr_param_spec *s)
{
    if (p->abi_major == 1 && p->abi_minor < 2)
        return s->required ? GR_PARAM_REQUIRED : 0;
    return s->required;
}

/* Whether a spec bounds its values below / above, under every minor's convention (see
 * GR_UNBOUNDED): min > max is no bound at all, and +-1e300 or beyond is an open end. */
static inline int gr_param_has_min(const gr_param_spec *s)
{
    return s->min <= s->max && s->min > -1e300;
}

static inline int gr_param_has_max(const gr_param_spec *s)
{
    return s->min <= s->max && s->max < 1e300;
}

/* Whether value x lies within spec entry s of descriptor p, exclusive bounds included. */
static inline int gr_param_in_range(const gr_plugin *p, const gr_param_spec *s, double x)
{
    int f = gr_param_flags(p, s);
    if (gr_param_has_min(s) && !((f & GR_PARAM_MIN_EXCLUSIVE) ? x > s->min : x >= s->min))
        return 0;
    if (gr_param_has_max(s) && !((f & GR_PARAM_MAX_EXCLUSIVE) ? x < s->max : x <= s->max))
        return 0;
    return 1;
}

typedef const gr_plugin *(*gr_plugin_query_fn)(uint32_t index);
#define GR_QUERY_SYMBOL "gr_plugin_query"

/* Convenience for plugin authors: fills the first three fields with this header's version. */
#define GR_PLUGIN_HEADER GR_ABI_MAJOR, GR_ABI_MINOR, (uint32_t)sizeof(gr_plugin)

/* Convenience: write a formatted message into a diag (plugins never print). */
#include <stdio.h>
#include <stdarg.h>
static inline int gr_diag_set(gr_diag *d, int status, const char *fmt, ...)
{
    if (d) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(d->msg, sizeof d->msg, fmt, ap);
        va_end(ap);
        d->status = status;
    }
    return status;
}

#ifdef __cplusplus
}
#endif
#endif
