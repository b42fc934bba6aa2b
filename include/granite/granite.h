/* granite's public API: plugins (the registry), scenarios, a run a scenario composes
 * (stages, outputs, checkpoints, observers), the simulation it steps (fields, energies,
 * wall totals), and generic observables. Every function that can fail returns a gr_status
 * and fills a gr_diag; none exits, none prints except to the log a run is given.
 *
 * Layers (docs/architecture.md): gr_sim is the engine (src/engine), gr_registry the plugin
 * host (src/host), gr_scenario and gr_run the scene (src/scene), gr_observe_* the generic
 * observables (src/observe). libgranite exports exactly the functions declared here and in
 * plugin.h's inline helpers' companions; everything else is hidden. */
#ifndef GRANITE_GRANITE_H
#define GRANITE_GRANITE_H

#include <granite/plugin.h>
#include <signal.h>
#include <stdio.h>

#ifdef __cplusplus
extern "C" {
#endif

#define GRANITE_VERSION "0.1.0"

#if defined(_WIN32)
#define GR_API __declspec(dllexport)
#else
#define GR_API __attribute__((visibility("default")))
#endif

typedef struct gr_registry gr_registry;
typedef struct gr_scenario gr_scenario;
typedef struct gr_sim gr_sim;
typedef struct gr_run gr_run;

/* ---- plugins ---------------------------------------------------------------------------
 * The search path, in order of precedence (the first plugin of a kind and name wins, later
 * ones are shadowed): extra_dirs (colon-separated, may be NULL), GRANITE_PLUGIN_PATH,
 * LTDL_LIBRARY_PATH, then the bundled plugins (build tree or install prefix). These two
 * variables are the only environment the library reads. A file that cannot be used is
 * skipped and listed among the problems; only running out of memory fails the open. After
 * the open a registry is read-only and may be shared between threads. The first open turns
 * GSL's abort-on-error handler off for the process (plugins read GSL's status codes); a
 * program that wants its own handler sets it afterwards. */
GR_API int gr_registry_open(const char *extra_dirs, gr_registry **out, gr_diag *d);
GR_API void gr_registry_close(gr_registry *reg);
GR_API size_t gr_registry_count(const gr_registry *reg);
GR_API const gr_plugin *gr_registry_plugin(const gr_registry *reg, size_t k, const char **file);
/* the files whose plugin of the same kind and name entry k shadows, or NULL */
GR_API const char *gr_registry_shadows(const gr_registry *reg, size_t k);
GR_API const gr_plugin *gr_registry_find(const gr_registry *reg, gr_kind kind,
                                         const char *name, const char **file);
/* the files (or descriptors) skipped, each message naming the file and why */
GR_API size_t gr_registry_problem_count(const gr_registry *reg);
GR_API const char *gr_registry_problem(const gr_registry *reg, size_t k);
/* "a, b, c": the names of one kind, into buf */
GR_API const char *gr_registry_names(const gr_registry *reg, gr_kind kind, char *buf, size_t n);
GR_API const char *gr_kind_name(gr_kind kind);
GR_API int gr_kind_parse(const char *s, gr_kind *out);
/* A registry holding only the plugins of one file (no search path), through the same
 * checks as a scan; any problem with the file fails it. For tools that test a plugin. */
GR_API int gr_registry_open_file(const char *file, gr_registry **out, gr_diag *d);
/* a parameter's range in words: "> 0", "[0, 1]", "(0, 1]", ">= 0", "any" (into buf);
 * desc says what the spec's flags mean (gr_param_flags), NULL: this ABI */
GR_API const char *gr_param_range_text(const gr_plugin *desc, const gr_param_spec *s,
                                       char *buf, size_t n);

/* One plugin instance outside a simulation. params is the body of a scenario slot group
 * without the law ("k_n = 2e5; e = 0.3;", may be NULL), parsed against desc->params exactly
 * as a scenario would be, so out-of-range values are refused in the same words. ctx gives
 * the scene context (dim, materials, normal_exponent; where names the source in messages);
 * its spec, v and n are ignored. NULL ctx: 3D, no materials, exponent 1.5. The instance
 * owns the parsed values; gr_instance_self is what the plugin's create returned. */
typedef struct gr_instance gr_instance;
GR_API int gr_plugin_instantiate(const gr_plugin *desc, const char *params,
                                 const gr_params *ctx, gr_instance **out, gr_diag *d);
GR_API void *gr_instance_self(const gr_instance *in);
GR_API void gr_instance_destroy(gr_instance *in);

/* ---- scenarios ------------------------------------------------------------------------- */
/* path names the file for messages; text, when non-NULL, is parsed instead of reading path.
 * sets are "key.path=value" overrides applied before validation. */
GR_API int gr_scenario_load(const char *path, const char *text, const char *const *sets,
                            int nsets, gr_scenario **out, gr_diag *d);
GR_API void gr_scenario_free(gr_scenario *sc);
GR_API const char *gr_scenario_path(const gr_scenario *sc);
/* Replicate k of the scene: every particle generator's seed moved by k (a generator without
 * a seed has 1 + its index), modulo 2^32. The seed is a scenario value, so the packing
 * cache keeps replicates apart. k = 0 leaves the scenario as it is. */
GR_API int gr_scenario_shift_seeds(gr_scenario *sc, long k, gr_diag *d);
/* a canonical hash of the whole scenario after its --set overrides (names, types, values;
 * not formatting or comments) */
GR_API uint64_t gr_scenario_hash(const gr_scenario *sc);
/* A value of the scenario (its --set overrides applied) by libconfig path, "walls.[0].speed":
 * gr_scenario_numbers stores up to n numbers (a number, or a list or array of numbers) in
 * out and returns how many the value holds, 0 when it is absent or not numeric;
 * gr_scenario_string returns a string value, NULL when absent or not a string. */
GR_API int gr_scenario_numbers(const gr_scenario *sc, const char *path, double *out, int n);
GR_API const char *gr_scenario_string(const gr_scenario *sc, const char *path);
/* docs/scenario.md: every scenario key with its type, unit, default, range and meaning, from
 * the table the validator checks scenarios against */
GR_API int gr_scenario_keys_markdown(FILE *f);

/* ---- the simulation (the engine) -------------------------------------------------------- */
/* advance nsteps steps */
GR_API int gr_sim_step(gr_sim *sim, long nsteps, gr_diag *d);

/* fields a scene may or may not allocate */
typedef enum gr_field {
    GR_FIELD_POSITION, GR_FIELD_VELOCITY, GR_FIELD_FORCE, GR_FIELD_OMEGA, GR_FIELD_TORQUE,
    GR_FIELD_HISTORY, GR_FIELD_RADIUS, GR_FIELD_MASS, GR_FIELD_COUNT
} gr_field;
/* nonzero when the simulation allocated that field */
GR_API int gr_sim_has_field(const gr_sim *sim, gr_field f);
GR_API size_t gr_sim_count(const gr_sim *sim);
GR_API int gr_sim_dim(const gr_sim *sim);
GR_API double gr_sim_time(const gr_sim *sim);
/* worker threads: gr_run_options.threads when given, else one below
 * GR_THREADS_MIN_PARTICLES particles (measured: docs/performance.md), else the cores */
#define GR_THREADS_MIN_PARTICLES 10000
GR_API int gr_sim_threads(const gr_sim *sim);
GR_API double gr_sim_dt(const gr_sim *sim);
GR_API long gr_sim_steps(const gr_sim *sim);
/* gravity (3 components, z 0 in 2D) and the floor level wall heights are measured from */
GR_API void gr_sim_gravity(const gr_sim *sim, double g[3]);
GR_API double gr_sim_floor_level(const gr_sim *sim);
/* neighbour list work: how often the list was built (since the run began, a resume
 * included), and on how many steps since this simulation was created or resumed every
 * position was compared with its reference at the last build (on the others a bound on
 * the displacements showed that none could have moved half the skin) */
GR_API void gr_sim_neighbour_stats(const gr_sim *sim, long *builds, long *checks);
/* the near pairs (neighbor.near): how often they were refreshed since this simulation was
 * created or resumed, and at the last refresh how many of the listed pairs were near
 * (all zero when the scan walks every listed pair) */
GR_API void gr_sim_near_stats(const gr_sim *sim, long *refreshes, long *near, long *listed);
/* component axis of a field (NULL when not allocated); OMEGA/TORQUE in 2D: axis 2 only.
 * The pointers are the engine's own arrays (no copy), valid until particles are added or
 * removed; a write through the _mut form is what the next step sees. */
GR_API const double *gr_sim_field(const gr_sim *sim, gr_field f, int axis);
GR_API double *gr_sim_field_mut(gr_sim *sim, gr_field f, int axis);
/* per particle: its id (stable across reordering), material index, colour layer */
GR_API const int32_t *gr_sim_ids(const gr_sim *sim);
GR_API const int32_t *gr_sim_materials(const gr_sim *sim);
GR_API int32_t *gr_sim_layers(gr_sim *sim);
/* Contacts between particles at the last force evaluation. counts: for each particle the
 * particles it touches (walls not counted), into out (gr_sim_count entries). */
GR_API void gr_sim_contact_counts(const gr_sim *sim, int32_t *out);
/* One touching pair: particle indices (gr_sim_ids gives their ids), the normal force
 * magnitude on i along the line of centres (N, > 0 repulsive; damping included) and the
 * magnitude of the tangential force (N). */
typedef struct gr_pair_force {
    int32_t i, j;
    double fn, ft;
} gr_pair_force;
/* on: every force pass from now on records its pairs' forces (off by default: the pass
 * then does no extra work); a reader switches it on before the steps it will read */
GR_API void gr_sim_record_pair_forces(gr_sim *sim, int on);
/* The touching pairs of the current state, sorted by (i, j), in *out (owned by sim, valid
 * until the next step or change of the particles) and *n. *recorded (may be NULL): 1 when
 * the forces are those the last force pass applied; 0 when that pass was not recorded (a
 * state loaded from a checkpoint or the packing cache, recording off), and then the pairs
 * come from the neighbour list with fn and ft NaN. Fails only for want of memory. */
GR_API int gr_sim_pair_forces(gr_sim *sim, const gr_pair_force **out, size_t *n,
                              int *recorded, gr_diag *d);
GR_API double gr_sim_kinetic_energy(const gr_sim *sim);
GR_API double gr_sim_potential_energy(const gr_sim *sim);   /* gravity only */
GR_API size_t gr_sim_contact_count(const gr_sim *sim);

/* boundaries: totals of the last force evaluation */
typedef struct gr_wall_stats {
    const char *name;
    int contacts;
    double force[3];          /* total force of the particles on the wall */
    double fn, ft;            /* sum f.n and sum f.t (n into the material, t the wall tangent) */
    double torque;            /* about the scenario's moment point (z component) */
    double height;            /* h': highest contact above the floor level */
    double sigma_n, tau;      /* fn and ft over the measure length (or h') */
    long escaped;             /* particles deleted so far after tunnelling through this wall
                               * (boundary.escape = "delete"), whole run */
} gr_wall_stats;
GR_API int gr_sim_wall_count(const gr_sim *sim);
GR_API int gr_sim_wall_stats(const gr_sim *sim, int w, gr_wall_stats *out);
/* the boundary's measure length (m); 0: the stresses use h' */
GR_API double gr_sim_wall_measure_length(const gr_sim *sim, int w);

/* ---- runs: a scenario's stages, outputs, checkpoints and observers ---------------------- */

/* An observer follows a run through callbacks (each may be NULL): a stage begins (resumed:
 * re-entered from a checkpoint), an output instant passes, a stage ends (before its
 * deletions and colouring). It returns a status; a failure stops the run. end_tick: nonzero
 * when the observer wants a stage's end to be an output instant. A study (studies/) is an
 * observer the scenario names in its `study` group. */
typedef struct gr_observer {
    const char *name;
    int (*stage_begin)(void *self, gr_run *run, int stage, int resumed, gr_diag *d);
    int (*tick)(void *self, gr_run *run, gr_diag *d);
    int (*stage_end)(void *self, gr_run *run, int stage, gr_diag *d);
    int (*end_tick)(void *self, int stage);
    void (*destroy)(void *self);
    int needs_wall_totals;    /* wall totals are summed for it even without walls.csv */
    /* Appended (may be NULL): its state into every checkpoint and back on --resume, so a
     * record of a resumed run equals an uninterrupted run's. save gives malloc'd bytes
     * (*data, *n); restore gets them back, on a fresh observer, before the resumed stage's
     * stage_begin (resumed = 1). */
    int (*save)(void *self, gr_run *run, void **data, size_t *n, gr_diag *d);
    int (*restore)(void *self, gr_run *run, const void *data, size_t n, gr_diag *d);
} gr_observer;

/* A study: a named observer with parameters, which a scenario selects with
 * study = { name = "NAME"; ...its parameters... }; parsed against params like a plugin's. */
typedef struct gr_study {
    const char *name;
    const char *summary;
    const gr_param_spec *params;   /* NULL-name terminated; may be NULL */
    int (*create)(const gr_params *p, gr_run *run, void **self, gr_diag *d);
    const gr_observer *observer;
} gr_study;

typedef struct gr_run_options {
    const char *out_dir;      /* NULL: no files written */
    int progress;             /* 0 quiet, 1 one line per interval, 2 live terminal line */
    int force;                /* run even when the time step is far above the critical one */
    FILE *log;                /* where warnings and progress go (stderr if NULL) */
    int threads;              /* worker threads; 0: chosen by the scene's size (gr_sim_threads) */
    /* called after every step of gr_run_execute (NULL: none), so a caller can record
     * observables over the whole run while the run keeps the stage logic (granite ab) */
    void (*on_step)(const gr_sim *sim, void *user);
    void *user;
    /* NULL, or a flag a signal handler sets (to the signal's number): gr_run_execute
     * finishes the step, writes out_dir/checkpoint.ckpt and returns GR_ERR_INTERRUPTED */
    volatile sig_atomic_t *stop;
    /* the settled-packing cache's folder (stages with cache = true save their state there);
     * NULL: no cache. cache_refresh: pack again even when a saved packing exists. The run
     * keeps this pointer (and out_dir's) as it is: the string must outlive the run. */
    const char *cache_dir;
    int cache_refresh;
    /* the studies a scenario may name */
    const gr_study *const *studies;
    int nstudies;
    int wall_full_scan;       /* diagnosis: fixed walls see every particle every step */
    /* Appended. The run's id (gr_run_identity), or 0 for a fresh one; gr_run_resume then
     * refuses a checkpoint of another run. accept_changes: resume even when the scenario
     * or a plugin version changed since the checkpoint (gr_run_accepted_changes says how). */
    uint64_t run_id;
    int accept_changes;
} gr_run_options;

GR_API int gr_run_create(gr_scenario *sc, const gr_registry *reg, const gr_run_options *opt,
                         gr_run **out, gr_diag *d);
GR_API void gr_run_destroy(gr_run *run);
/* What gr_run_execute would refuse for an input reason, said before anything is written
 * (granite run and check call it after gr_run_create): a scenario with neither
 * time.duration nor stages has nothing to run. A program that steps the simulation itself
 * (gr_sim_step) needs neither. */
GR_API int gr_run_validate(const gr_run *run, gr_diag *d);
GR_API gr_sim *gr_run_sim(gr_run *run);
/* Runs every stage to its end (or, after gr_run_resume, from where the checkpoint was
 * saved). With out_dir it writes out_dir/checkpoint.ckpt every output.checkpoint_every
 * seconds of simulated time (default a tenth of each stage), at the end, and on *stop. */
GR_API int gr_run_execute(gr_run *run, gr_diag *d);
/* Runs the stages before stage `stages` that are left (loading the packing cache first, as
 * gr_run_execute does) and returns without the final output and checkpoint; a later
 * gr_run_execute continues with the rest. E.g. the packing alone: the stages up to
 * gr_run_packing_stage(run) + 1. */
GR_API int gr_run_execute_until(gr_run *run, int stages, gr_diag *d);
/* the last stage with cache = true (the packing), or -1 */
GR_API int gr_run_packing_stage(const gr_run *run);
/* Starts a run that has not run yet from the state `from` has reached between two stages
 * (after gr_run_execute_until): particles, contacts, walls, time; the run continues with
 * from's next stage under its own laws. Both scenarios have the same stages, dimension and
 * walls; they may differ in the contact laws and their parameters. A contact's history
 * carries over for the slots whose plugin (name and version) is the same in both; the
 * others start at zero, as at a first touch. The forces of from's last evaluation are kept
 * (evaluating them again would advance the history springs twice), so the new laws act
 * from the first step's force pass on. This is how granite ab gives every variant the same
 * packing. */
GR_API int gr_run_adopt(gr_run *run, const gr_run *from, gr_diag *d);
/* load a checkpoint gr_run_execute wrote for this scenario; the next gr_run_execute
 * continues it (walls.csv appended from where the checkpoint left it, frame numbering
 * continued) and gives the same result, bit for bit, as the run that was never stopped
 * (same threads). A truncated, corrupt or foreign file is refused and the run left
 * untouched. */
GR_API int gr_run_resume(gr_run *run, const char *path, gr_diag *d);
/* "key value" lines: id (the run's, hex), scenario_hash, granite (version), seed (each
 * random or lattice fill's), plugin (slot or wall, name, version, file); valid while the
 * run lives. granite run keeps them in DIR/run.args; every checkpoint carries them. */
GR_API const char *gr_run_identity(const gr_run *run);
/* after a gr_run_resume that accept_changes let through: what changed ("key: old -> new"
 * items separated by "; "); NULL when nothing did */
GR_API const char *gr_run_accepted_changes(const gr_run *run);
/* the plugin chain, fields and passes (what `granite check` prints) */
GR_API void gr_run_describe(const gr_run *run, FILE *f);
/* time spent in the stepping loops so far (outputs and checkpoints written inside the loop
 * included, set-up excluded): wall and CPU seconds (CPU of all threads), and the
 * particle-steps taken in them */
GR_API void gr_run_loop_time(const gr_run *run, double *wall, double *cpu, double *psteps);
/* adds an observer; the run destroys self with ops->destroy when it is destroyed */
GR_API int gr_run_observe(gr_run *run, const gr_observer *ops, void *self, gr_diag *d);
/* what an observer may ask of the run it follows */
GR_API const gr_scenario *gr_run_scenario(const gr_run *run);
GR_API const char *gr_run_title(const gr_run *run);      /* the scenario's title or path */
GR_API const char *gr_run_out_dir(const gr_run *run);    /* NULL: no files */
/* the files (fnmatch patterns, NULL-terminated) a run writes into its output folder, with
 * their temporaries; a study lists its own (gr_belt_vortex_files) */
GR_API const char *const *gr_run_output_files(void);
GR_API FILE *gr_run_log(const gr_run *run);
GR_API int gr_run_stage_count(const gr_run *run);
GR_API const char *gr_run_stage_name(const gr_run *run, int k);
GR_API double gr_run_stage_duration(const gr_run *run, int k);
GR_API double gr_run_stage_start(const gr_run *run);     /* simulated time the stage began */

/* ---- generic observables (src/observe) -------------------------------------------------- */

/* mean of x[a..b) (NaN when empty) */
GR_API double gr_observe_mean(const double *x, int a, int b);

/* A mean and the half-width of its 95 % confidence interval (Student's t over n values);
 * half is NaN with fewer than two values. For a slope (gr_observe_trend): per unit of t. */
typedef struct gr_interval {
    double mean, half;
    int n;
} gr_interval;
/* integrated autocorrelation time of x[0..n) in samples (1: uncorrelated) */
GR_API double gr_observe_correlation_time(const double *x, int n);
/* how many batches of at least min_len samples a window of n holds, 4 to 20; 0: too short */
GR_API int gr_observe_batch_count(int n, double min_len);
/* the means of nbatch consecutive batches of x[0..n) into means; returns nbatch (0: too
 * few samples) */
GR_API int gr_observe_batch_means(const double *x, int n, int nbatch, double *means);
/* mean and 95 % interval of n (independent) values, e.g. batch means or replicate runs */
GR_API gr_interval gr_observe_interval(const double *v, int n);
/* least-squares slope of x against t and its 95 % interval (t with n - 2 dof) */
GR_API gr_interval gr_observe_trend(const double *t, const double *x, int n);
/* A steady window of a run's samples t[0..nsamp): those at t >= t_from, cut into nb
 * batches at least twice the longest integrated correlation time (tau, samples) of the given
 * series over the window, 4 to 20 of them; nb = 0 when the window is too short for 4. */
typedef struct gr_window {
    int from, n;              /* samples [from, from + n) */
    int nb;                   /* batches (0: no intervals) */
    double tau, len;          /* correlation time and batch length, samples */
} gr_window;
GR_API gr_window gr_observe_window(const double *t, int nsamp, double t_from,
                                   const double *const *series, int nseries);
/* batch b's samples [lo, hi) (the whole window when nb = 0) */
GR_API void gr_observe_window_batch(const gr_window *w, int b, int *lo, int *hi);
/* the window's mean of x and its interval over the batch means (half NaN without batches) */
GR_API gr_interval gr_observe_window_mean(const gr_window *w, const double *x);
/* num / den of the batch means, per batch, and their interval */
GR_API gr_interval gr_observe_window_ratio(const gr_window *w, const double *num,
                                           const double *den);

/* Paired comparison of n replicates (b[k] and a[k] from the same packing k): the mean of
 * b - a with its 95 % interval (Student's t, n - 1 dof; 0 when every difference is the
 * same), the two-sided p of the paired t-test (1 when every difference is 0, 0 when all are
 * the same non-zero value) and of the exact sign-flip permutation test over all 2^n sign
 * patterns (n <= 20; it cannot go below 2^-(n-1)). NaN where a value does not exist (no
 * interval or t-test for n < 2). */
typedef struct gr_paired {
    int n;
    double mean, half, p_t, p_perm;
} gr_paired;
GR_API gr_paired gr_observe_paired(const double *a, const double *b, int n);
/* translational kinetic energy (no spin) */
GR_API double gr_observe_translational_ke(const gr_sim *sim);
/* the mean particle's m g d, the scale of a settle threshold (J) */
GR_API double gr_observe_settle_scale(const gr_sim *sim, double g);
/* Angle of repose (deg) of a heap on a floor: the top of the highest particle in radial
 * bins of one mean diameter about the median centre (2D: |x - x_c|; 3D: the horizontal
 * distance), from the lowest particle's bottom, fitted by least squares between 20 % and
 * 80 % of the heap's height. up: the vertical axis. NaN when there is no heap to fit. */
GR_API double gr_observe_repose_angle(const gr_sim *sim, int up);

/* A velocity field on a regular grid of a 2D box, sampled at instants and analysed over a
 * window of them: the mean field, its stream function (u = dpsi/dy, integrated from the
 * box's floor), circulation, the vortex centre (stream-function extremum), and the mean
 * strain rate inside a core (the closed streamline at core_level of the extremum) and
 * outside it, leaving out the cells within `edge` cells of the box's sides and floor (the
 * shear layers along driving walls). */
typedef struct gr_flow_field gr_flow_field;
typedef struct gr_vortex {
    int valid;
    int sense;                /* +1 counter-clockwise, -1 clockwise */
    double cx, cy, psi_max, circulation, d_in, d_out;
} gr_vortex;
/* box: x0, y0, x1, y1; cell: the cell size (m) */
GR_API int gr_flow_field_new(const double box[4], double cell, gr_flow_field **out,
                             gr_diag *d);
GR_API int gr_flow_field_sample(gr_flow_field *ff, const gr_sim *sim, gr_diag *d);
GR_API int gr_flow_field_samples(const gr_flow_field *ff);
/* over samples [from, to) */
GR_API gr_vortex gr_flow_field_vortex(const gr_flow_field *ff, int from, int to,
                                      double core_level, int edge);
/* the grid: cells across and up, and the cell size along x (m) */
GR_API void gr_flow_field_grid(const gr_flow_field *ff, int *gx, int *gy, double *hx);
GR_API void gr_flow_field_free(gr_flow_field *ff);
/* the whole field as bytes (malloc'd *data, *n: its box, grid and every sample), so an
 * observer can keep it in a checkpoint; gr_flow_field_load makes the field back from them
 * (GR_ERR_INVALID, naming `what`, for bytes that are not such a field) */
GR_API int gr_flow_field_save(const gr_flow_field *ff, void **data, size_t *n, gr_diag *d);
GR_API int gr_flow_field_load(const void *data, size_t n, const char *what,
                              gr_flow_field **out, gr_diag *d);

#ifdef __cplusplus
}
#endif
#endif
