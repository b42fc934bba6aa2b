/* granite ab: the parts of a comparison, shared by the files of the command.
 *
 *   ab.c        the command line, validation of everything before anything is written
 *   ab_jobs.c   the jobs (a packing per seed, a run per variant and seed), the worker
 *               processes, the progress line, the result files a resume reuses
 *   ab_run.c    one job inside its worker: the packing, the run, the samples of the last
 *               stage and the observables computed from them
 *   ab_table.c  the statistics over seeds and the Markdown and CSV tables
 *   ab_plot.c   the PNG: each observable's means and intervals side by side */
#ifndef GRANITE_AB_H
#define GRANITE_AB_H

#include "cli.h"

#include <limits.h>
#include <stdint.h>

#define AB_MAX_VARIANTS 16
#define AB_MAX_SETS 128
#define AB_MAX_SEEDS 1000
#define AB_MAX_WALLS 16
#define AB_MAX_SPECS 32    /* observable names asked for */
#define AB_MAX_ROWS 64     /* concrete observables one run reports */
#define AB_NAME_MAX 32
#define AB_OBS_NAME 96

typedef struct ab_variant {
    char name[AB_NAME_MAX];
    const char *sets[AB_MAX_SETS];
    int nsets;
    int own_packing;             /* packs itself instead of taking the shared packing */
    char why[300];               /* the table's reason for it */
} ab_variant;

typedef struct ab_config {
    /* the command line */
    const char *scenario, *out_dir;
    char packings[4200];         /* out_dir/packings: the runs keep pointing at it */
    const char *common[AB_MAX_SETS];   /* --set: every variant, the packing too */
    int ncommon;
    ab_variant v[AB_MAX_VARIANTS];
    int nv;
    int seeds, jobs, threads;
    const char *observe;         /* the names asked for (comma-separated), NULL: by scene */
    int pack_per_variant, force, quiet;
    double steady_from;          /* the share of the last stage before the steady window */
    int samples;                 /* sampling instants over the last stage */
    double settle_ke;            /* J per particle; <= 0: 1e-5 m g d */
    int up;                      /* the heap's vertical axis */
    /* what validation found in the scene */
    char scenario_abs[PATH_MAX];
    uint64_t scenario_hash;      /* of the file's bytes: an edited file is not resumed */
    int nstages, packing_stage;  /* packing_stage -1: none (the generators' placement) */
    char stage_name[2][64];      /* the packing stage's and the last stage's names */
    double last_duration;
    int dim, nwalls;
    char wall[AB_MAX_WALLS][64];
    char specs[AB_MAX_SPECS][AB_OBS_NAME];   /* observable names, some standing for several */
    int nspecs;
    char sample_set[64];         /* output.every = the sampling interval */
} ab_config;

/* one concrete observable of one run: a value and its within-run interval */
typedef struct ab_value {
    char name[AB_OBS_NAME];
    double value, half;          /* half NaN: no within-run interval */
    int nb;                      /* batches behind half */
} ab_value;

typedef struct ab_result {
    int done;                    /* a complete file was read */
    int rc;                      /* the job's exit code */
    char error[GR_DIAG_MSG];
    double wall_s, cpu_s, psteps, steps, pack_s;
    ab_value val[AB_MAX_ROWS];
    int nval;
} ab_result;

/* ab.c */
void ab_sets(const ab_config *c, const ab_variant *v, const char **sets, int *n);

/* ab_jobs.c: runs what is left of the comparison in c->jobs worker processes; fills res
 * [variant * seeds + seed] and packs[seed] (the shared packings' cost) from the result
 * files; returns 0, or 130/143 when interrupted */
int ab_run_jobs(const ab_config *c, gr_registry *reg, ab_result *res, ab_result *packs);
uint64_t ab_hash(uint64_t h, const void *p, size_t n);

/* ab_run.c: one job in its worker; writes its result file and returns its exit code */
int ab_job_pack(const ab_config *c, gr_registry *reg, int seed, const char *marker,
                uint64_t key);
int ab_job_run(const ab_config *c, gr_registry *reg, int variant, int seed, const char *path,
               uint64_t key);
int ab_read_result(const char *path, uint64_t key, ab_result *r);
/* the observable names a scene offers (for --observe list and the checks of names) */
int ab_check_specs(ab_config *c);
void ab_list_observables(const ab_config *c, FILE *f);
/* label and unit of a concrete observable name */
void ab_obs_label(const ab_config *c, const char *name, char *label, size_t n,
                  const char **unit);

/* ab_table.c: the tables to stdout and DIR/ab.md, DIR/ab.csv, DIR/runs.csv, DIR/cost.csv,
 * and the picture DIR/ab.png */
int ab_write_tables(const ab_config *c, const ab_result *res, const ab_result *packs);

/* ab_plot.c: DIR/ab.png */
typedef struct ab_series {
    char label[160];
    const char *unit;
    int nv;
    const char *vname[AB_MAX_VARIANTS];
    double mean[AB_MAX_VARIANTS], half[AB_MAX_VARIANTS];   /* half NaN: none */
    const double *points[AB_MAX_VARIANTS];                 /* the seeds' values */
    int npoints[AB_MAX_VARIANTS];
} ab_series;
int ab_plot(const char *path, const ab_series *s, int ns, const char *title);

#endif
