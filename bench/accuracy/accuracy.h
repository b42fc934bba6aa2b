/* The accuracy study (docs/accuracy.md): what each knob costs in CPU time and buys in error,
 * for single collisions against the Hertz closed forms and for the belt-vortex scene against
 * a stiff, finely stepped reference run. */
#ifndef GR_BENCH_ACCURACY_H
#define GR_BENCH_ACCURACY_H

#include <granite/granite.h>

#define ACC_MAX_ROWS 64
#define ACC_NM 8

/* one measured configuration */
typedef struct acc_row {
    char knob[32];        /* reference, default, time step, E, normal law, rolling, ... */
    char label[32];       /* what the knob was set to, e.g. "0.05", "1e8", "linear" */
    double E, fraction;
    char law[16], rolling[8], integrator[8];
    double cost;          /* CPU s per collision, or per simulated second of loading */
    double steps;         /* steps per collision, or per simulated second */
    double m[ACC_NM];     /* measured values (see the CSV headers) */
    double err[ACC_NM];   /* their errors against the reference */
    int ok;               /* 0: the run failed (blew up, tunnelled); errors are NAN */
} acc_row;

typedef struct acc_table {
    acc_row row[ACC_MAX_ROWS];
    int n;
} acc_table;

typedef struct acc_opts {
    const char *out;          /* results folder */
    const char *scenario;     /* the proxy scene (studies/belt_vortex/scenarios/belt_vortex_small.cfg) */
    int quick;                /* reduced pass: reference at E = 1e9 instead of 1e10 */
    int collisions, scene;    /* which studies to run */
    double e_ref;             /* stiffest modulus: reference run and top of the E ladder */
    double f_ref;             /* time.fraction of the reference run */
    double loading;           /* seconds of loading simulated per run */
    double v_impact;          /* collision study: relative impact speed (m/s) */
    double v_match;           /* speed at which linear k_n and rolling b's mu_r are matched */
    int reps;                 /* collision study: timing repetitions (median) */
    int jobs;                 /* scene runs at a time (forked workers) */
    int floors;               /* replicas of the default that measure the noise floor */
} acc_opts;

/* the study's base variant: the fast preset of `granite run` (--preset fast; the belt-vortex
 * scenario files themselves are the stiff one, E = 1e9) */
#define ACC_E_DEFAULT 1.0e7
#define ACC_F_DEFAULT 0.2
#define ACC_MU_R_A 0.364
#define ACC_E_PAPER 1.0e10

/* glass, both studies: the scenes' material and mean radius */
#define ACC_RHO 2500.0
#define ACC_NU 0.25
#define ACC_R_MEAN 0.0025

double acc_cpu_s(void);
acc_row *acc_add(acc_table *t, const char *knob, const char *label);
/* effective Hertz contact of two equal glass spheres of radius r: m*, R*, E* */
void acc_pair(double E, double r, double *mstar, double *rstar, double *estar);
double acc_hertz_delta_max(double mstar, double rstar, double estar, double v);
double acc_hertz_duration(double mstar, double rstar, double estar, double v);
/* linear k_n whose contact lasts as long as Hertz's at impact speed v */
double acc_matched_kn(double E, double r, double v);

int acc_collisions(const acc_opts *o, gr_registry *reg, acc_table *t);
int acc_scene(const acc_opts *o, gr_registry *reg, acc_table *t);

#endif
