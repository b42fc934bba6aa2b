/* Internal structures of the core. Only core/ includes this. */
#ifndef GRANITE_INTERNAL_H
#define GRANITE_INTERNAL_H

#include <granite/granite.h>
#include <libconfig.h>
#include <stdbool.h>
#include <stdio.h>

#define GR_MAX_MATERIALS 16
#define GR_BATCH 256
#define GR_MAX_STATE 512     /* bytes of history per contact, all slots together */
#define GR_MAX_THREADS 16
#define GR_SLOTS 4            /* normal, damping, tangential, rolling */

/* c = a x b */
static inline void gr_cross(double c[3], const double a[3], const double b[3])
{
    c[0] = a[1] * b[2] - a[2] * b[1];
    c[1] = a[2] * b[0] - a[0] * b[2];
    c[2] = a[0] * b[1] - a[1] * b[0];
}

int gr_diag_prefix(gr_diag *d, const char *fmt, ...);   /* prepends "fmt: " to d->msg */
void *gr_xcalloc(size_t n, size_t size);                 /* NULL only on overflow/OOM */

/* ---- scenario ------------------------------------------------------------------------ */
struct gr_scenario {
    config_t cfg;
    char *path;
    char **sets;
    int nsets;
};
/* "file:line" of a setting (or "file (--set)" for values the command line created) */
const char *gr_scenario_where(const gr_scenario *sc, const config_setting_t *s, char *buf,
                              size_t n);
int gr_scenario_number(const config_setting_t *s, double *out);

/* ---- plugins: a resolved slot --------------------------------------------------------- */
typedef struct gr_slot {
    const gr_plugin *desc;
    const char *file;
    void *self;
    gr_value *values;          /* owned, one per spec entry */
    int nvalues;
    size_t state_offset;       /* offset of this slot's state inside a contact's history */
} gr_slot;

/* parse a slot group {law = "..."; params...} against the registry; kind fixed by caller */
int gr_slot_resolve(gr_slot *slot, gr_kind kind, const config_setting_t *group,
                    const gr_scenario *sc, gr_registry *reg, const gr_params *ctx, gr_diag *d);
void gr_slot_release(gr_slot *slot);
int gr_params_parse(const gr_param_spec *spec, const config_setting_t *group,
                    const char *skip_key, const gr_scenario *sc, const char *who,
                    gr_value **out, int *nout, gr_diag *d);
int gr_params_parse_partial(const gr_param_spec *spec, const config_setting_t *group,
                            const gr_scenario *sc, const char *who, gr_value **out, int *nout,
                            gr_diag *d);
void gr_params_free(gr_value *v, int n);

/* a full contact chain */
typedef struct gr_chain {
    gr_slot slot[GR_SLOTS];    /* desc NULL when the slot is empty */
    size_t state_size;         /* sum of slots' state sizes, 8-byte aligned */
    uint32_t needs;            /* union of slot needs */
    uint32_t provides;
} gr_chain;
int gr_chain_build(gr_chain *ch, const config_setting_t *contact, const gr_chain *inherit,
                   const gr_scenario *sc, gr_registry *reg, const gr_params *ctx,
                   const char *who, gr_diag *d);
void gr_chain_release(gr_chain *ch, bool owns_all, const gr_chain *inherit);

/* ---- particles (structure of arrays) --------------------------------------------------- */
typedef struct gr_particles {
    size_t n, cap;
    int dim;
    bool rot;                  /* spin integrated (some law needs omega) */
    double *x[3], *v[3], *f[3];
    double *w[3], *t[3];       /* only axis 2 in 2D; NULL without rotation */
    double *r, *m, *inv_m, *inv_i;
    int32_t *id, *mat, *layer;
    double *x0[3];             /* position at the last neighbour build */
} gr_particles;
int gr_particles_init(gr_particles *p, int dim, bool rot, size_t cap);
int gr_particles_reserve(gr_particles *p, size_t cap);
int gr_particles_shrink(gr_particles *p);
int gr_particles_add(gr_particles *p, const double *x, double r, double density, int mat,
                     int layer);
void gr_particles_remove_if(gr_particles *p, const unsigned char *kill);
void gr_particles_free(gr_particles *p);
int gr_particles_permute(gr_particles *p, const int32_t *order);

/* ---- neighbour list (CSR, j > i, history per pair) ----------------------------------- */
typedef struct gr_neigh {
    size_t *start;             /* n + 1 */
    int32_t *j;
    unsigned char *hist;       /* state_size bytes per pair */
    unsigned char *touch;      /* 1 while the pair is in contact (history live) */
    size_t npairs, cap_pairs;
    size_t nrows;
    double skin;
    size_t builds;
    size_t sorts;
} gr_neigh;
int gr_neigh_build(gr_neigh *nb, const gr_particles *p, size_t state_size, gr_diag *d);
int gr_neigh_compact(gr_neigh *nb, const unsigned char *kill, size_t n_old, size_t state_size,
                     gr_diag *d);
int gr_neigh_sort(gr_neigh *nb, gr_particles *p, size_t state_size, gr_diag *d);
/* true when the list does not fit the particles (none yet, another count); whether they
 * have moved too far is tested by the step's first pass (core/sim.c, advance_job) */
bool gr_neigh_stale(const gr_neigh *nb, const gr_particles *p);
void gr_neigh_free(gr_neigh *nb);

/* ---- walls ---------------------------------------------------------------------------- */
typedef struct gr_wall_contact {
    uint64_t key;              /* particle id << 20 | elem */
    unsigned char *hist;
} gr_wall_contact;

typedef struct gr_wall {
    char *name;
    gr_slot slot;              /* the boundary plugin */
    const config_setting_t *group;   /* its scenario group, for stage overrides */
    const gr_boundary_ops *ops;
    gr_chain chain;
    bool own_chain;
    int mat;
    /* history of the particle-wall contacts, keyed by (particle id, elem) */
    uint64_t *keys;
    unsigned char *hist;
    size_t nkeys, capkeys;
    gr_wall_stats stats;
    double floor_level;
    long escaped;              /* particles deleted after escaping through it, whole run */
    /* a fixed boundary (ops->fixed) is asked only about its candidates: the particles
     * within a skin of it at the neighbour build numbered cand_build (core/walls.c) */
    bool full_scan;            /* GRANITE_WALL_FULL_SCAN set at creation: never candidates */
    bool cand_ok;
    size_t cand_build;
    int32_t *cand;
    size_t ncand;
    double *cx[3], *cr;        /* the candidates' positions and radii, gathered each step */
} gr_wall;

/* ---- the simulation ------------------------------------------------------------------- */
typedef struct gr_batch_buf {
    gr_contact_batch b;
    int32_t i[GR_BATCH], j[GR_BATCH], mi[GR_BATCH], mj[GR_BATCH];
    double nrm[3][GR_BATCH], delta[GR_BATCH], vn[GR_BATCH], vt[3][GR_BATCH], wr[3][GR_BATCH];
    double reff[GR_BATCH], meff[GR_BATCH], ieff[GR_BATCH];
    double fn[GR_BATCH], kn[GR_BATCH], ft[3][GR_BATCH], mr[3][GR_BATCH];
    double arm_i[GR_BATCH], arm_j[GR_BATCH];
    unsigned char *hist;       /* GR_BATCH * state_size */
    unsigned char *home[GR_BATCH];   /* where each contact's history lives */
    int wall;                  /* -1 for particle pairs */
    double cp[3][GR_BATCH];    /* wall contact point, for heights and torques */
    double tan_[3][GR_BATCH];
} gr_batch_buf;

typedef struct gr_record gr_record;
typedef struct gr_pool gr_pool;

typedef struct gr_stage {
    char *name;
    double duration;
    double until_ke;           /* stop early when kinetic energy per particle < this (J); 0 off */
    double min_time;           /* until_ke is checked only after this */
    bool has_delete_above;
    double delete_above;
    int layers;                /* colour in this many horizontal layers after the stage; 0 off */
    int cache;                 /* save the state at the end; reuse it while unchanged */
    const config_setting_t *walls;   /* per-wall overrides applied at the stage start */
} gr_stage;

struct gr_sim {
    gr_scenario *sc;
    gr_registry *reg;
    gr_run_options opt;
    FILE *log;
    int dim;
    gr_material mats[GR_MAX_MATERIALS];
    int nmats;
    double gravity[3];
    bool has_gravity;
    gr_particles p;
    gr_chain chain;
    gr_neigh nb;
    gr_wall *walls;
    int nwalls;
    gr_batch_buf *bb;
    int nthreads;
    gr_batch_buf *wbb[GR_MAX_THREADS];         /* per worker; wbb[0] == bb */
    /* the walls' forces and torques during the parallel pass, added by its reduction
     * (core/contacts.c); wdirty: a failed pass may have left them nonzero */
    double *wall_f[3], *wall_t[3];
    size_t wcap;
    bool wdirty;
    /* the particles they touched, for the reduction; wall_all: the list overflowed, add
     * every particle */
    int32_t *wall_hit;
    size_t nwall_hit, cap_wall_hit;
    bool wall_all;
    gr_pool *pool;             /* NULL with one thread */
    struct par_job *job;       /* the pool's job record (core/contacts.c) */
    double dt, time, rayleigh;
    long step;
    int integrator;            /* 0 velocity Verlet, 1 symplectic Euler */
    gr_stage *stages;
    int nstages, stage;
    double stage_t0;
    size_t ncontacts;
    bool measure_walls;
    double moment_point[3];
    double floor_level;
    /* output */
    double out_every, next_out;
    double prog_every;
    FILE *wall_csv;
    int frame;
    double *frame_time;
    int vtk;
    double wall_start;
    bool interrupted;
    gr_record *rec;            /* figures and report of the recorded stage */
    bool any_stage_walls;      /* some stage overrides wall parameters */
    bool forces_valid;         /* f and t belong to the current state */
    double skin;               /* absolute neighbour skin (m) */
    double drift_bound;        /* no particle moved more since the last build (core/sim.c) */
    long skin_checks;          /* steps that compared the positions with the reference */
    /* tunnelling: every check_every steps (0 never) particles outside a wall stop the run,
     * or with escape_delete are removed (scenario group boundary = {escape; check_every;}) */
    long check_every;
    bool escape_delete;
    bool wrote_out;            /* an output instant was written, at last_out */
    double last_out;
    /* checkpoints (output.checkpoint_every) and --resume */
    double ckpt_every;         /* s of simulated time; <0: a tenth of each stage; 0: off */
    double next_ckpt;
    double last_ckpt;          /* time of the last checkpoint written; <0 none */
    int begun;                 /* 1 + the stage whose start (overrides, output) has run */
    bool resumed;              /* state read by gr_sim_resume: continue, do not start over */
    long resume_csv;           /* walls.csv length when the resumed checkpoint was saved */
    int resume_threads;
    /* numerical guards (scenario group guards), checked every guard_every steps */
    long guard_every;
    double max_overlap;        /* of the smaller radius */
    double max_travel;         /* |v| dt of the radius */
    double max_ke_jump;        /* 0 off */
    bool guard_now;            /* this step's force pass checks every batch */
    bool guard_have;           /* guard_ke/pe hold the last check's energies */
    double guard_ke, guard_pe, guard_floor;
    long guard_step;           /* the last clean check */
    double loop_wall, loop_cpu, loop_psteps;   /* gr_sim_loop_time */
    /* left pending by gr_contact_forces(defer): the parallel reduction, a kick by pend_h */
    bool pend_reduce, pend_kick;
    double pend_h;
};

int gr_check_keys(const gr_sim *sim, const config_setting_t *g, const char *known,
                  const char *who, gr_diag *d);
int gr_get_number(const gr_sim *sim, const config_setting_t *g, const char *key, double lo,
                  double hi, double *out, gr_diag *d);
int gr_get_vector(const gr_sim *sim, const config_setting_t *g, const char *key, int n,
                  double *out, gr_diag *d);
int gr_material_index(const gr_sim *sim, const config_setting_t *g, int *out, gr_diag *d);
int gr_sim_compute_forces(gr_sim *sim, gr_diag *d);
int gr_walls_create(gr_sim *sim, gr_diag *d);
int gr_walls_compute(gr_sim *sim, gr_diag *d);
/* the same, adding the particles' forces and torques to f and t instead of the particle
 * arrays (the parallel pass keeps them apart until its reduction) */
int gr_walls_compute_into(gr_sim *sim, double *const f[3], double *const t[3], gr_diag *d);
/* the particles changed wholesale (removal, a loaded state, a stage's wall overrides):
 * fixed walls find their candidates again before the next contacts, and the workers'
 * chunks and wall sums are set up again (core/contacts.c) */
void gr_sim_layout_changed(gr_sim *sim);
void gr_wall_candidates_free(gr_wall *w);
void gr_walls_free(gr_sim *sim);
int gr_walls_escapes(gr_sim *sim, long step, gr_diag *d);
int gr_sim_remove(gr_sim *sim, const unsigned char *kill, gr_diag *d);
int gr_walls_apply_stage(gr_sim *sim, const config_setting_t *over, gr_diag *d);
int gr_generate_particles(gr_sim *sim, gr_diag *d);
void gr_batch_bind(gr_batch_buf *bb, int dim);
/* Pair and wall forces for the current positions, then the closing half kick by kick_h (0:
 * none). With defer, what remains once the pairs are done (the parallel pass's reduction,
 * the kick) is left pending for the next step's first pass to do slice by slice, while the
 * slice is in cache; gr_sim_settle() does it for anything else that reads the state. */
int gr_contact_forces(gr_sim *sim, double kick_h, bool defer, gr_diag *d);
void gr_finish_slice(gr_sim *sim, size_t lo, size_t hi);   /* the pending work of a slice */
void gr_reduce_slice(gr_sim *sim, size_t lo, size_t hi);   /* its pending reduction alone */
void gr_sim_settle(gr_sim *sim);
void gr_kick_slice(gr_particles *p, int dim, double h, size_t lo, size_t hi);
/* worker w's slice [lo, hi) of n particles among nw, for the per-particle passes */
void gr_slice_of(size_t n, int w, int nw, size_t *lo, size_t *hi);
bool gr_first_pass_range(const gr_sim *sim, int w, int nw, size_t *it, size_t *lo, size_t *hi);
int gr_batch_run(gr_sim *sim, gr_batch_buf *bb, const gr_chain *ch, size_t n, gr_diag *d);
/* history of the n batch entries between bb->hist and where each lives (bb->home) */
void gr_hist_gather(gr_batch_buf *bb, size_t n, size_t S);
void gr_hist_scatter(const gr_batch_buf *bb, size_t n, size_t S);
int gr_output_open(gr_sim *sim, gr_diag *d);
int gr_output_write(gr_sim *sim, gr_diag *d);
void gr_output_close(gr_sim *sim);
void gr_cache_path(const gr_sim *sim, int stage, char *buf, size_t n);
int gr_cache_try_load(gr_sim *sim, gr_diag *d);
int gr_cache_save(gr_sim *sim, int stage, gr_diag *d);
int gr_record_begin(gr_sim *sim, gr_diag *d);
int gr_record_sample(gr_sim *sim, gr_diag *d);
int gr_record_finish(gr_sim *sim, gr_diag *d);
void gr_record_free(gr_sim *sim);
int gr_fig_layers(const gr_particles *p, const double box[4], const char *caption,
                  const char *path, int w, int h, gr_diag *d);
int gr_fig_tracks(const double *xy, int ntrack, int nsamp, const double box[4],
                  const char *caption, const char *path, int w, int h, gr_diag *d);
int gr_fig_stresses(const double *t, int n, const double *const *sn, const double *const *tau,
                    const char *const *names, int ns, double weight, const char *path, int w,
                    int h, gr_diag *d);
void gr_pool_run(gr_pool *pl, void (*fn)(void *, int), void *arg);
size_t gr_pair_job_size(void);
void gr_pair_job_free(struct par_job *j);
int gr_threads_default(int requested);
int gr_workers_init(gr_sim *sim);
int gr_workers_reserve(gr_sim *sim, size_t n);
void gr_workers_free(gr_sim *sim);
int gr_checkpoint_write(const gr_sim *sim, const char *path, gr_diag *d);
int gr_checkpoint_read(gr_sim *sim, const char *path, int *touched, gr_diag *d);
/* like gr_checkpoint_read, plus where the output stood (frame times, walls.csv length) */
int gr_checkpoint_resume(gr_sim *sim, const char *path, gr_diag *d);
/* guards (core/guards.c) */
int gr_guards_read(gr_sim *sim, gr_diag *d);
int gr_guard_inputs(const gr_sim *sim, const gr_batch_buf *bb, size_t n, gr_diag *d);
int gr_guard_outputs(const gr_sim *sim, const gr_batch_buf *bb, const gr_slot *sl, int slot,
                     size_t n, gr_diag *d);
int gr_guard_state(gr_sim *sim, bool full, gr_diag *d);
int gr_output_vtk(const gr_sim *sim, const char *path, gr_diag *d);

#endif
