/* What laws a scene loads but does not use cost: a frictionless, rolling-free scene (hertz +
 * tsuji) against the same scene with coulomb and rolling "a" loaded but inert (mu = 0,
 * mu_r = 0). The physics is the same to the bit (tests/test_needs.c checks it), but the inert
 * laws bring spin and torque arrays, 32 bytes of history per contact, two more plugin calls
 * per batch and the spin update. The variants run interleaved (A B B A ...), each timed
 * over the same steps after the same warm-up, and the medians of CPU time per particle-step
 * are compared. docs/performance.md, "Only the physics a scene calls for", has the numbers.
 *
 *   bench_needs [--particles N] [--steps S] [--reps R] [--warmup W] [--csv FILE]
 */
#include <granite/granite.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

typedef struct opts {
    long particles, steps, reps, warmup;
    const char *csv;
} opts;

typedef struct variant {
    const char *name, *chain;
} variant;

#define BARE "normal = { law = \"hertz\"; }; damping = { law = \"tsuji\"; e = 0.5; };"
static const variant variants[2] = {
    {"frictionless", BARE},
    {"inert coulomb + rolling a", BARE " tangential = { law = \"coulomb\"; mu = 0.0; }; "
                                  "rolling = { law = \"a\"; mu_r = 0.0; };"},
};

static double clock_s(clockid_t id)
{
    struct timespec ts;
    clock_gettime(id, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* A square-ish box filled from the floor with a lattice of 2 mm grains that settles under
 * gravity during the warm-up: a dense pile, about two contacts per particle. */
static char *scene_text(const variant *v, long n)
{
    double spacing = 0.004;
    long cols = (long)ceil(sqrt((double)n));
    double w = cols * spacing, h = ((double)n / (double)cols + 1) * spacing;
    size_t cap = 4096;
    char *s = malloc(cap);
    if (!s)
        return NULL;
    snprintf(s, cap,
             "dimension = 2;\ngravity = [0.0, -9.81];\n"
             "materials = ( { name = \"glass\"; density = 2500.0; E = 1.0e7; nu = 0.25; } );\n"
             "contact = { %s };\n"
             "walls = ( { name = \"floor\"; law = \"wall\"; point = [0.0, 0.0]; normal = [0.0, 1.0]; },\n"
             "  { name = \"left\"; law = \"wall\"; point = [%.6f, 0.0]; normal = [1.0, 0.0]; },\n"
             "  { name = \"right\"; law = \"wall\"; point = [%.6f, 0.0]; normal = [-1.0, 0.0]; } );\n"
             "particles = ( { generator = \"lattice\"; min = [%.6f, 0.0]; max = [%.6f, %.6f];\n"
             "  radius = [0.00195, 0.002]; spacing = %.6f; count = %ld; jitter = 0.2; seed = 7; } );\n"
             "time = { fraction = 0.2; duration = 1.0; };\n",
             v->chain, -0.5 * w, 0.5 * w, -0.5 * w, 0.5 * w, h, spacing, n);
    return s;
}

typedef struct sample {
    double cpu_ns, wall_ns;   /* per particle-step */
    double contacts;          /* pair contacts at the end */
    double checksum;          /* sum of positions: equal for both variants */
    size_t n;
} sample;

static int run_one(gr_registry *reg, const variant *v, const opts *o, sample *out)
{
    gr_diag d = {0};
    char *text = scene_text(v, o->particles);
    gr_scenario *sc = NULL;
    gr_run *run = NULL;
    gr_sim *sim = NULL;
    gr_run_options ro = {.threads = 1};
    int rc = text ? gr_scenario_load("needs.cfg", text, NULL, 0, &sc, &d) : GR_ERR_NOMEM;
    free(text);
    if (!rc && !(rc = gr_run_create(sc, reg, &ro, &run, &d)))
        sim = gr_run_sim(run);
    if (!rc)
        rc = gr_sim_step(sim, o->warmup, &d);
    double c0 = clock_s(CLOCK_PROCESS_CPUTIME_ID), w0 = clock_s(CLOCK_MONOTONIC);
    if (!rc)
        rc = gr_sim_step(sim, o->steps, &d);
    double c1 = clock_s(CLOCK_PROCESS_CPUTIME_ID), w1 = clock_s(CLOCK_MONOTONIC);
    if (rc) {
        fprintf(stderr, "bench_needs: %s: %s\n", v->name, d.msg);
    } else {
        out->n = gr_sim_count(sim);
        double ps = (double)out->n * (double)o->steps;
        out->cpu_ns = 1e9 * (c1 - c0) / ps;
        out->wall_ns = 1e9 * (w1 - w0) / ps;
        out->contacts = (double)gr_sim_contact_count(sim);
        out->checksum = 0;
        for (int a = 0; a < 2; a++) {
            const double *x = gr_sim_field(sim, GR_FIELD_POSITION, a);
            for (size_t i = 0; i < out->n; i++)
                out->checksum += x[i];
        }
    }
    gr_run_destroy(run);
    gr_scenario_free(sc);
    return rc;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static double median(const double *v, long n)
{
    double *c = malloc((size_t)n * sizeof *c);
    if (!c)
        return NAN;
    memcpy(c, v, (size_t)n * sizeof *c);
    qsort(c, (size_t)n, sizeof *c, cmp_double);
    double m = n % 2 ? c[n / 2] : 0.5 * (c[n / 2 - 1] + c[n / 2]);
    free(c);
    return m;
}

static int parse(int argc, char **argv, opts *o)
{
    *o = (opts){.particles = 3000, .steps = 2000, .reps = 7, .warmup = 3000, .csv = NULL};
    for (int k = 1; k < argc; k++) {
        const char *a = argv[k], *val = k + 1 < argc ? argv[k + 1] : NULL;
        long *dst = !strcmp(a, "--particles") ? &o->particles : !strcmp(a, "--steps") ? &o->steps
                  : !strcmp(a, "--reps") ? &o->reps : !strcmp(a, "--warmup") ? &o->warmup : NULL;
        if (dst && val) {
            *dst = strtol(val, NULL, 10);
            k++;
        } else if (!strcmp(a, "--csv") && val) {
            o->csv = val;
            k++;
        } else {
            fprintf(stderr, "usage: bench_needs [--particles N] [--steps S] [--reps R] "
                    "[--warmup W] [--csv FILE]\n");
            return !strcmp(a, "--help") ? 1 : 2;
        }
    }
    if (o->particles < 4 || o->steps < 1 || o->reps < 1 || o->warmup < 0) {
        fprintf(stderr, "bench_needs: particles >= 4, steps >= 1, reps >= 1, warmup >= 0\n");
        return 2;
    }
    return 0;
}

int main(int argc, char **argv)
{
    opts o;
    int prc = parse(argc, argv, &o);
    if (prc)
        return prc == 1 ? 0 : 2;
    gr_diag d = {0};
    gr_registry *reg = NULL;
    if (gr_registry_open(NULL, &reg, &d)) {
        fprintf(stderr, "bench_needs: %s\n", d.msg);
        return 1;
    }
    double *cpu[2], *wall[2];
    sample last[2] = {{0}};
    for (int v = 0; v < 2; v++) {
        cpu[v] = calloc((size_t)o.reps, sizeof(double));
        wall[v] = calloc((size_t)o.reps, sizeof(double));
    }
    FILE *csv = o.csv ? fopen(o.csv, "w") : NULL;
    if (csv)
        fprintf(csv, "rep,variant,particles,steps,contacts,cpu_ns_per_particle_step,"
                "wall_ns_per_particle_step\n");
    int rc = 0;
    printf("%ld particles (requested), %ld steps timed after %ld warm-up, %ld interleaved reps, "
           "1 thread\n", o.particles, o.steps, o.warmup, o.reps);
    for (long r = 0; r < o.reps && !rc; r++)
        for (int q = 0; q < 2 && !rc; q++) {
            int v = r % 2 ? 1 - q : q;   /* A B, B A, ...: drift of the machine cancels */
            sample s;
            if ((rc = run_one(reg, &variants[v], &o, &s)))
                break;
            cpu[v][r] = s.cpu_ns;
            wall[v][r] = s.wall_ns;
            last[v] = s;
            printf("rep %ld  %-26s %5zu particles %6.0f contacts  %7.1f ns CPU  %7.1f ns wall "
                   "per particle-step\n", r, variants[v].name, s.n, s.contacts, s.cpu_ns,
                   s.wall_ns);
            if (csv)
                fprintf(csv, "%ld,%s,%zu,%ld,%.0f,%.3f,%.3f\n", r, variants[v].name, s.n, o.steps,
                        s.contacts, s.cpu_ns, s.wall_ns);
        }
    if (!rc) {
        double mb = median(cpu[0], o.reps), mi = median(cpu[1], o.reps);
        double wb = median(wall[0], o.reps), wi = median(wall[1], o.reps);
        printf("median CPU ns per particle-step: frictionless %.1f, inert laws %.1f: the inert "
               "laws cost %.1f%% more (wall clock: %.1f vs %.1f, %.1f%%)\n", mb, mi,
               100 * (mi / mb - 1), wb, wi, 100 * (wi / wb - 1));
        int faster = 0;
        for (long r = 0; r < o.reps; r++)
            faster += cpu[0][r] < cpu[1][r];
        printf("frictionless faster in %d of %ld reps; same trajectories: %s (position sums "
               "%.17g, %.17g)\n", faster, o.reps,
               last[0].checksum == last[1].checksum ? "yes" : "NO", last[0].checksum,
               last[1].checksum);
    }
    if (csv)
        fclose(csv);
    for (int v = 0; v < 2; v++) {
        free(cpu[v]);
        free(wall[v]);
    }
    gr_registry_close(reg);
    return rc ? 1 : 0;
}
