/* The scene layer inside: the scenario (libconfig text plus --set overrides) with its
 * accessors, and the run a scenario composes: the engine it built, its stages, the output
 * and checkpoint schedule, and the observers (studies) that hook into it. */
#ifndef GR_SCENE_H
#define GR_SCENE_H

#include <libconfig.h>
#include <stdbool.h>
#include <stdio.h>

#include "engine/sim.h"
#include "host/host.h"
#include "io/io.h"

struct gr_scenario {
    config_t cfg;
    char *path;
};

/* ---- the scenario's text (text.c) ---------------------------------------------------- */
/* the whole file; a folder, a special file or binary data refused in words */
int gr_sc_text_read(const char *path, char **text, gr_diag *d);
/* every @include names a regular file (libconfig exits the process on a folder) */
int gr_sc_text_includes(const char *path, const char *text, gr_diag *d);
/* the text with an L after each integer beyond 32 bits, which libconfig would cut to its
 * low 32 bits; beyond 64 bits an error */
int gr_sc_text_widen(const char *path, const char *text, char **out, gr_diag *d);
/* "LINE:COL: syntax error at TOKEN (expected ...)" into buf when the grammar stops at
 * libconfig's line; false when it does not (buf untouched) */
bool gr_sc_syntax_where(const char *text, int line, char *buf, size_t n);

/* ---- accessors on the scenario: every value checked, its file and line in messages ---- */
const char *gr_sc_where(const gr_scenario *sc, const config_setting_t *s, char *buf, size_t n);
/* refuse keys a group does not know (known: comma-separated), listing those it does */
int gr_sc_keys(const gr_scenario *sc, const config_setting_t *g, const char *known,
               const char *who, gr_diag *d);
/* keys.c: gr_sc_keys with the keys the table (keys.c) gives the group (its path: "output",
 * "materials.[]", "" the top level); every value's type and range checked against it */
int gr_sc_keys_of(const gr_scenario *sc, const config_setting_t *g, const char *group,
                  const char *who, gr_diag *d);
int gr_sc_check_types(const gr_scenario *sc, gr_diag *d);
/* a number in group g under key, in the range the key table (keys.c) gives that key;
 * *out unchanged when absent */
int gr_sc_number(const gr_scenario *sc, const config_setting_t *g, const char *key,
                 double *out, gr_diag *d);
/* a whole number (counts, steps, seeds), checked on its true value, in the table's range */
int gr_sc_count(const gr_scenario *sc, const config_setting_t *g, const char *key,
                long long *out, gr_diag *d);
/* the same in [lo, hi]: a key whose range depends on where it is (a random generator's count) */
int gr_sc_count_in(const gr_scenario *sc, const config_setting_t *g, const char *key, double lo,
                   double hi, long long *out, gr_diag *d);
/* keys.c: key's range under group g (-inf, inf when unranged); false: not a table key */
bool gr_sc_key_range(const config_setting_t *g, const char *key, double *lo, double *hi);
/* a list of exactly n numbers */
int gr_sc_vector(const gr_scenario *sc, const config_setting_t *g, const char *key, int n,
                 double *out, gr_diag *d);
/* true or false; *out unchanged when absent */
int gr_sc_bool(const gr_scenario *sc, const config_setting_t *g, const char *key, bool *out,
               gr_diag *d);
/* the group's material (by name) among the scene's; 0 when it names none */
int gr_sc_material(const gr_scenario *sc, const config_setting_t *g, const gr_material *mats,
                   int nmats, int *out, gr_diag *d);

/* ---- particle generators (generate.c) ------------------------------------------------- */

/* radii a step can use: the mass r^3 rho stays a normal double, the neighbour grid sane */
#define GR_RADIUS_MIN 1e-9
#define GR_RADIUS_MAX 1e6
#define GR_COORD_MAX 1e12

/* where each particle came from, by id (the order they were made in): its group in the
 * particles list and, from a particle file, its line (from points, its index) */
typedef struct gr_psource {
    int32_t group;
    int32_t line;
} gr_psource;

typedef struct gr_sources {
    gr_psource *at;
    size_t n, cap;
    char **file;               /* per group: the particle file's path, or NULL */
    double *seed;              /* per group: the seed a random or lattice fill used; -1 */
    int ngroups;
    const char *scenario;
} gr_sources;
void gr_sources_free(gr_sources *s);
/* "grains.csv:14", "particles.[0] point 3", "particles.[1] (random)" into buf */
const char *gr_sources_where(const gr_sources *s, int32_t id, char *buf, size_t n);

/* log: where a long placement reports its progress (NULL: quiet); src receives each
 * particle's origin */
int gr_generate_particles(const gr_scenario *sc, gr_sim *sim, const gr_material *mats,
                          int nmats, int dim, FILE *log, gr_sources *src, gr_diag *d);

/* ---- the run -------------------------------------------------------------------------- */
typedef struct gr_stage {
    char *name;
    double duration;
    double until_ke;           /* stop early when kinetic energy per particle < this (J); 0 off */
    double min_time;           /* until_ke is checked only after this */
    bool has_delete_above;
    double delete_above;
    int layers;                /* colour in this many horizontal layers after the stage; 0 off */
    bool cache;                /* save the state at the end; reuse it while unchanged */
    const config_setting_t *walls;   /* per-wall overrides applied at the stage start */
} gr_stage;

typedef struct gr_obs {
    const gr_observer *ops;
    void *self;
} gr_obs;

#define GR_MAX_OBSERVERS 8

struct gr_run {
    gr_scenario *sc;
    const gr_registry *reg;
    gr_run_options opt;
    FILE *log;
    gr_sim *sim;
    int dim, nmats, integrator;
    gr_material mats[GR_MAX_MATERIALS];   /* the scene's, for describing it */
    double rayleigh, dt;
    const config_setting_t **wall_group;   /* each wall's group, for stage overrides */
    int nwalls;
    gr_stage *stages;
    int nstages, stage;
    double stage_t0;
    bool any_stage_walls;      /* some stage overrides wall parameters */
    bool no_plan;              /* neither time.duration nor stages: nothing to execute */
    /* output: read when the run is made, written as it goes */
    double out_every, next_out, last_out;
    bool wrote_out;            /* an output instant was written, at last_out */
    bool vtk, walls_csv, figures;
    gr_walls_csv *csv;
    gr_frames frames;
    /* checkpoints (output.checkpoint_every) and --resume */
    double ckpt_every;         /* s of simulated time; <0: a tenth of each stage; 0: off */
    double next_ckpt;
    double last_ckpt;          /* time of the last checkpoint written; <0 none */
    int begun;                 /* 1 + the stage whose start (overrides, output) has run */
    bool resumed;              /* state read by gr_run_resume: continue, do not start over */
    bool adopted;              /* state taken from another run (gr_run_adopt) */
    bool started;              /* gr_run_execute(_until) has loaded the cache, opened outputs */
    long resume_csv;           /* walls.csv length when the resumed checkpoint was saved */
    int resume_threads;
    double loop_wall, loop_cpu, loop_psteps;   /* gr_run_loop_time */
    gr_obs obs[GR_MAX_OBSERVERS];
    int nobs;
    gr_sources src;            /* where each particle came from, for messages */
    /* identity.c: who this run is, what it is made of, and what a resume accepted */
    uint64_t run_id;
    char *identity;            /* "key value" lines (gr_run_identity) */
    char *flat;                /* the scenario as "key = value" lines */
    char *accepted;            /* the changes a resume accepted, or NULL */
    const char *resume_path;   /* the checkpoint being resumed, for messages */
};

/* build.c: the whole scenario read and checked, the engine built */
int gr_run_build(gr_run *run, gr_diag *d);
/* stages.c: a stage's wall overrides on top of the walls' own values */
int gr_run_apply_stage_walls(gr_run *run, const config_setting_t *over, gr_diag *d);
/* every stage's overrides checked (names, values, the plugin's create) without applying them */
int gr_run_check_stage_walls(gr_run *run, gr_diag *d);
/* cache.c: the settled-packing cache of stages marked cache = true */
int gr_run_cache_load(gr_run *run, gr_diag *d);
int gr_run_cache_save(gr_run *run, int stage, gr_diag *d);
/* cache.c: the canonical walk of a setting (names, types, values) into an FNV-1a hash */
void gr_sc_hash_setting(uint64_t *h, const config_setting_t *s);
/* identity.c: the run's identity (after the build); its checkpoint record (malloc'd); the
 * gr_ckpt_accept of a resume (ctx: the run); the observers' state back from a record */
int gr_run_identity_make(gr_run *run, gr_diag *d);
int gr_run_record_make(gr_run *run, unsigned char **out, size_t *n, gr_diag *d);
int gr_run_record_accept(void *ctx, const unsigned char *rec, size_t n, gr_diag *d);
int gr_run_record_restore(gr_run *run, const unsigned char *rec, size_t n, gr_diag *d);
/* the run's clocks for a checkpoint, with the stage it resumes in */
void gr_run_clocks(const gr_run *run, int stage, gr_ckpt_run *c);

#endif
