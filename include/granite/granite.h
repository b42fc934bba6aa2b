/* granite embedding API: load a scenario, build a simulation, step it, read its state.
 * Every function that can fail returns a gr_status and fills a gr_diag; none exits. */
#ifndef GRANITE_GRANITE_H
#define GRANITE_GRANITE_H

#include <granite/plugin.h>
#include <signal.h>

#ifdef __cplusplus
extern "C" {
#endif

#define GRANITE_VERSION "0.1.0"

typedef struct gr_registry gr_registry;
typedef struct gr_scenario gr_scenario;
typedef struct gr_sim gr_sim;

/* ---- plugins ---- */
/* Scan the default search path (build tree or install prefix, then GRANITE_PLUGIN_PATH and
 * LTDL_LIBRARY_PATH) plus extra_dirs (colon-separated, may be NULL) and index the plugins. */
int gr_registry_open(const char *extra_dirs, gr_registry **out, gr_diag *d);
void gr_registry_close(gr_registry *reg);
size_t gr_registry_count(const gr_registry *reg);
const gr_plugin *gr_registry_plugin(const gr_registry *reg, size_t k, const char **file);
const gr_plugin *gr_registry_find(const gr_registry *reg, gr_kind kind, const char *name,
                                  const char **file);
/* "a, b, c": the names of one kind, for error messages (static buffer owned by reg) */
const char *gr_registry_names(gr_registry *reg, gr_kind kind);
const char *gr_kind_name(gr_kind kind);
int gr_kind_parse(const char *s, gr_kind *out);
/* A registry holding only the plugins of one file (no search path), validated like a scan:
 * ABI version, struct_size, required entries. For tools that test a plugin (plugin-check). */
int gr_registry_open_file(const char *file, gr_registry **out, gr_diag *d);

/* One plugin instance outside a simulation. params is the body of a scenario slot group
 * without the law ("k_n = 2e5; e = 0.3;", may be NULL), parsed against desc->params exactly
 * as a scenario would be, so out-of-range values are refused in the same words. ctx gives
 * the scene context (dim, materials, normal_exponent; where names the source in messages);
 * its spec, v and n are ignored. NULL ctx: 3D, no materials, exponent 1.5. The instance
 * owns the parsed values; gr_instance_self is what the plugin's create returned. */
typedef struct gr_instance gr_instance;
int gr_plugin_instantiate(const gr_plugin *desc, const char *params, const gr_params *ctx,
                          gr_instance **out, gr_diag *d);
void *gr_instance_self(const gr_instance *in);
void gr_instance_destroy(gr_instance *in);

/* ---- scenarios ---- */
/* path names the file for messages; text, when non-NULL, is parsed instead of reading path.
 * sets are "key.path=value" overrides applied before validation. */
int gr_scenario_load(const char *path, const char *text, const char *const *sets, int nsets,
                     gr_scenario **out, gr_diag *d);
void gr_scenario_free(gr_scenario *sc);

/* ---- simulation ---- */
typedef struct gr_run_options {
    const char *out_dir;      /* NULL: no files written */
    int progress;             /* 0 quiet, 1 one line per interval, 2 live terminal line */
    int force;                /* run even when the time step is far above the critical one */
    FILE *log;                /* where warnings and progress go (stderr if NULL) */
    int threads;              /* worker threads; 0: GRANITE_THREADS or OpenMP's default */
    /* called by gr_sim_run after every step (NULL: none), so a caller can record
     * observables over the whole run while the core keeps the stage logic (granite ab) */
    void (*on_step)(const gr_sim *sim, void *user);
    void *user;
    /* NULL, or a flag a signal handler sets (to the signal's number): gr_sim_run finishes
     * the step, writes out_dir/checkpoint.ckpt and returns GR_ERR_INTERRUPTED */
    volatile sig_atomic_t *stop;
} gr_run_options;

int gr_sim_create(gr_scenario *sc, gr_registry *reg, const gr_run_options *opt, gr_sim **out,
                  gr_diag *d);
void gr_sim_destroy(gr_sim *sim);
/* run every stage to its end (or, after gr_sim_resume, from where the checkpoint was
 * saved). With out_dir it writes out_dir/checkpoint.ckpt every output.checkpoint_every
 * seconds of simulated time (default a tenth of each stage), at the end, and on *stop. */
int gr_sim_run(gr_sim *sim, gr_diag *d);
/* load a checkpoint gr_sim_run wrote for this scenario; the next gr_sim_run continues it
 * (walls.csv appended from where the checkpoint left it, frame numbering continued) and
 * gives the same result, bit for bit, as the run that was never stopped (same threads).
 * A truncated, corrupt or foreign file is refused and the simulation left untouched. */
int gr_sim_resume(gr_sim *sim, const char *path, gr_diag *d);
/* advance nsteps steps of the current stage */
int gr_sim_step(gr_sim *sim, long nsteps, gr_diag *d);
/* write the plugin chain, fields and passes to f (what `granite check` prints) */
void gr_sim_describe(const gr_sim *sim, FILE *f);

/* fields a scene may or may not allocate */
typedef enum gr_field {
    GR_FIELD_POSITION, GR_FIELD_VELOCITY, GR_FIELD_FORCE, GR_FIELD_OMEGA, GR_FIELD_TORQUE,
    GR_FIELD_HISTORY, GR_FIELD_RADIUS, GR_FIELD_MASS, GR_FIELD_COUNT
} gr_field;
/* nonzero when the simulation allocated that field */
int gr_sim_has_field(const gr_sim *sim, gr_field f);
size_t gr_sim_count(const gr_sim *sim);
int gr_sim_dim(const gr_sim *sim);
double gr_sim_time(const gr_sim *sim);
double gr_sim_dt(const gr_sim *sim);
long gr_sim_steps(const gr_sim *sim);
/* time spent in gr_sim_run's stepping loops so far (outputs and checkpoints written inside
 * the loop included, set-up excluded): wall and CPU seconds (CPU of all threads), and the
 * particle-steps taken in them */
void gr_sim_loop_time(const gr_sim *sim, double *wall, double *cpu, double *psteps);
/* neighbour list work: how often the list was built (since the run began, a resume
 * included), and on how many steps since this simulation was created or resumed every
 * position was compared with its reference at the last build (on the others a bound on
 * the displacements showed that none could have moved half the skin) */
void gr_sim_neighbour_stats(const gr_sim *sim, long *builds, long *checks);
/* component axis of a field (NULL when not allocated); OMEGA/TORQUE in 2D: axis 2 only */
const double *gr_sim_field(const gr_sim *sim, gr_field f, int axis);
double *gr_sim_field_mut(gr_sim *sim, gr_field f, int axis);
double gr_sim_kinetic_energy(const gr_sim *sim);
double gr_sim_potential_energy(const gr_sim *sim);   /* gravity only */
size_t gr_sim_contact_count(const gr_sim *sim);

/* boundaries: totals of the last force evaluation */
typedef struct gr_wall_stats {
    const char *name;
    int contacts;
    double force[3];          /* total force of the particles on the wall */
    double fn, ft;            /* sum f.n and sum f.t (n into the material, t the wall tangent) */
    double torque;            /* about the scenario's moment point (z component) */
    double height;            /* h': highest contact above the floor level */
    double sigma_n, tau;      /* the paper's stresses */
    long escaped;             /* particles deleted so far after tunnelling through this wall
                               * (boundary.escape = "delete"), whole run */
} gr_wall_stats;
int gr_sim_wall_count(const gr_sim *sim);
int gr_sim_wall_stats(const gr_sim *sim, int w, gr_wall_stats *out);

#ifdef __cplusplus
}
#endif
#endif
