/* The engine as the layers above it see it: how a simulation is assembled (dimension,
 * gravity, materials, contact chains, walls, particles, tuning), stepped one deferred step at
 * a time by a stage loop, changed between stages (wall parameters, deletions, reordering),
 * described, and saved or restored as a stream of bytes. struct gr_sim itself stays inside
 * src/engine (internal.h): nothing above reaches into its fields. The public part of the
 * engine's API (gr_sim_step, fields, energies, wall totals) is in include/granite/granite.h.
 * Nothing here reads a file, a scenario or the environment. */
#ifndef GR_ENGINE_SIM_H
#define GR_ENGINE_SIM_H

#include <granite/granite.h>
#include <stdbool.h>
#include <stdio.h>

#include "engine/chain.h"

#define GR_MAX_MATERIALS 16
#define GR_MAX_THREADS 16

/* ---- diagnostics helpers shared by every layer ---------------------------------------- */
int gr_diag_prefix(gr_diag *d, const char *fmt, ...);   /* prepends "fmt: " to d->msg */
void *gr_xcalloc(size_t n, size_t size);                 /* NULL only on overflow/OOM */
void gr_values_free(gr_value *v, int n);                 /* parsed parameter values */

/* ---- assembly -------------------------------------------------------------------------- */

/* a wall as the scene hands it over: its boundary plugin and, when the wall has a contact
 * group of its own, its own chain (sharing the unset slots with the scene's) */
typedef struct gr_wall_def {
    const char *name;
    gr_slot slot;              /* moved in */
    bool own_chain;
    gr_chain chain;            /* moved in when own_chain */
    int mat;
} gr_wall_def;

typedef struct gr_sim_def {
    int dim;
    double gravity[3];
    gr_material mats[GR_MAX_MATERIALS];
    int nmats;
    gr_chain chain;            /* moved in */
    gr_wall_def *walls;        /* their slots and chains are moved in */
    int nwalls;
    double floor_level;        /* h' of a side wall is measured from here */
    double moment_point[3];    /* wall torques are taken about it */
    FILE *log;                 /* warnings (escaped particles); stderr when NULL */
} gr_sim_def;

/* Creates a simulation without particles. Takes ownership of every slot and chain in def,
 * also when it fails. Spin is integrated when some chain reads or makes it. */
int gr_sim_new(gr_sim_def *def, gr_sim **out, gr_diag *d);
void gr_sim_destroy(gr_sim *sim);
/* Appends a particle (v, w may be NULL: at rest). Until gr_sim_start. */
int gr_sim_add_particle(gr_sim *sim, const double *x, double r, int mat, int layer,
                        const double *v, const double *w, gr_diag *d);
/* Rayleigh time of the smallest particle (INFINITY without particles) and the largest
 * radius (0 without particles), for the time step and the skin */
double gr_sim_rayleigh_time(const gr_sim *sim);
double gr_sim_max_radius(const gr_sim *sim);

typedef struct gr_sim_tuning {
    double dt;
    int integrator;            /* 0 velocity Verlet, 1 symplectic Euler */
    double skin;               /* neighbour skin, m */
    double near_margin;        /* gap of the pairs the scan walks, m (<= skin); 0: all */
    int threads;               /* worker threads; <= 0: the cores this process may use */
    long check_every;          /* escape check period in steps; 0 never */
    bool escape_delete;        /* an escaped particle is deleted instead of stopping the run */
    long guard_every;          /* guard period in steps; 0 off */
    double max_overlap, max_travel, max_ke_jump, ke_floor;   /* ke_floor < 0: M |g| r_max */
    bool wall_full_scan;       /* diagnosis: fixed walls see every particle every step */
} gr_sim_tuning;

/* Last step of the assembly: buffers, worker threads, the first neighbour list. */
int gr_sim_start(gr_sim *sim, const gr_sim_tuning *t, gr_diag *d);

/* ---- the state before the first step (initial.c) -------------------------------------- */

typedef struct gr_initial_limits {
    double max_overlap;        /* of the smaller radius, between particles */
} gr_initial_limits;

/* what a refusal is about: particle ids (-1: none) and a wall index (-1: none) */
typedef struct gr_initial_fault {
    int32_t id[2];
    int wall;
} gr_initial_fault;

/* After gr_sim_start, before any step: refuses (GR_ERR_INVALID, naming the particles) a
 * state no run should start from: non-finite values or unusable radii, two particles at one
 * centre, pairs overlapping by more than max_overlap of the smaller radius, a centre outside
 * a wall (the boundary's outside()), and a speed that crosses the neighbour skin (or
 * guards.max_travel of the radius) in one step. Reads only. */
int gr_sim_check_initial(const gr_sim *sim, const gr_initial_limits *lim, gr_initial_fault *f,
                         gr_diag *d);

/* ---- what a stage loop does ----------------------------------------------------------- */

/* One step whose closing work (the parallel reduction, the closing half kick) may wait for
 * the next step's first pass: gr_sim_settle() before anything reads the particles. */
int gr_sim_step_deferred(gr_sim *sim, gr_diag *d);
void gr_sim_settle(gr_sim *sim);
/* positions may have changed outside the step (a caller's hook, a stage start) */
void gr_sim_positions_changed(gr_sim *sim);
/* forces for the current state, unless they are already those of this state */
int gr_sim_ensure_forces(gr_sim *sim, gr_diag *d);
/* Before an output instant's files or a checkpoint are written (guards on): every particle
 * finite and within guards.max_travel per step, every pair within guards.max_overlap, the
 * wall totals finite; a failure is the guard's GR_ERR_NUMERIC, so a bad state never reaches
 * a file or replaces a good checkpoint. Reads only (no energy interval). */
int gr_sim_check_output(const gr_sim *sim, gr_diag *d);
/* a settled packing is reordered in space once at a stage start (large scenes only) */
int gr_sim_reorder(gr_sim *sim, gr_diag *d);
/* tunnelled particles now: stop or delete, as the escape setting says */
int gr_sim_check_escapes(gr_sim *sim, gr_diag *d);
/* deletes every particle whose centre is above level (on the vertical axis) */
int gr_sim_delete_above(gr_sim *sim, double level, size_t *deleted, gr_diag *d);
/* colours the particles in n horizontal layers of equal height */
void gr_sim_colour_layers(gr_sim *sim, int n);
/* wall totals are summed only when something reads them */
void gr_sim_measure_walls(gr_sim *sim, bool on);

/* a wall's boundary plugin, its name and its chain (shared slots included) */
const gr_plugin *gr_sim_wall_plugin(const gr_sim *sim, int w);
const char *gr_sim_wall_name(const gr_sim *sim, int w);
const gr_slot *gr_sim_wall_slot(const gr_sim *sim, int w);
const gr_chain *gr_sim_wall_chain(const gr_sim *sim, int w, bool *own);
const gr_chain *gr_sim_chain(const gr_sim *sim);
/* A stage changes a wall's parameters: the boundary's new instance and its values replace
 * the old ones (destroyed here); the wall then finds its candidates again. */
void gr_sim_wall_rebind(gr_sim *sim, int w, void *self, gr_value *values, int nvalues);

/* the "fields" and "passes" lines of `granite check` (measurement: what reads the walls) */
void gr_sim_describe_fields(const gr_sim *sim, FILE *f);
void gr_sim_describe_passes(const gr_sim *sim, const char *measurement, FILE *f);

/* ---- state as bytes (src/io/checkpoint.c owns the file around it) --------------------- */

typedef struct gr_byte_sink {
    void (*put)(void *ctx, const void *p, size_t n);
    void *ctx;
} gr_byte_sink;

typedef struct gr_byte_source {
    int (*get)(void *ctx, void *p, size_t n);   /* 0: not that many bytes left */
    size_t (*left)(void *ctx);
    void *ctx;
} gr_byte_source;

/* the engine's part of a checkpoint header */
typedef struct gr_state_info {
    uint32_t dim, rot, nwalls;
    uint64_t n, pair_state, npairs;
    double time, dt;
    int64_t step;
    uint64_t builds;           /* neighbour builds so far: what schedules the spatial sort */
} gr_state_info;

void gr_sim_state_info(const gr_sim *sim, gr_state_info *h);
/* particles, touching pairs with their history, walls with theirs */
void gr_sim_state_put(const gr_sim *sim, gr_byte_sink *out);

/* A state read and checked against this simulation before anything of it changes. version
 * is the file's (3: wall keys with 24-bit element ids, 4: 32-bit). */
typedef struct gr_state_image gr_state_image;
int gr_sim_state_check(const gr_sim *sim, const gr_state_info *h, const char *path,
                       gr_diag *d);
int gr_sim_state_read(const gr_sim *sim, const gr_state_info *h, int version,
                      gr_byte_source *in, const char *path, gr_state_image **out, gr_diag *d);
/* the neighbour list and pair history the image needs; may refuse it */
int gr_sim_state_prepare(const gr_sim *sim, gr_state_image *im, const char *path, gr_diag *d);
/* replaces the simulation's state with the prepared image (cannot fail; frees it) */
void gr_sim_state_commit(gr_sim *sim, gr_state_image *im);
void gr_state_image_free(gr_state_image *im);
/* Replaces sim's state with the one `from` has reached (a scene that differs at most in its
 * laws): particles, contacts, walls, time and step; a contact's history carries over for
 * the slots whose plugin is the same in both, the rest starts at zero. The forces stay
 * from's, so the next step's first half kick is from's and its force pass sim's. what
 * names the source in messages. */
int gr_sim_adopt(gr_sim *sim, const gr_sim *from, const char *what, gr_diag *d);

#endif
