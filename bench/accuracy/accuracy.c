/* bench_accuracy: work-precision diagrams for granite (docs/accuracy.md).
 *
 *   bench_accuracy [--quick] [--out DIR] [--only collisions|scene] [--plot-only]
 *                  [--scenario FILE] [--loading S] [--reps N] [--e-ref PA] [--jobs N]
 *                  [--floors N]
 *
 * Writes DIR/collisions.csv, DIR/scene.csv (the numbers), DIR/collisions.png,
 * DIR/scene.png (the diagrams) and DIR/summary.md (tables, and whether the default preset
 * is on the measured front). --plot-only redraws the PNGs and the summary from the CSVs.
 * Single versus double precision is not a knob: the core computes in double only. */
#include "accuracy.h"
#include "wplot.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

#ifndef GR_SOURCE_DIR
#define GR_SOURCE_DIR "."
#endif

/* ---- shared helpers --------------------------------------------------------------------- */

double acc_cpu_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

acc_row *acc_add(acc_table *t, const char *knob, const char *label)
{
    if (t->n >= ACC_MAX_ROWS)
        return NULL;
    acc_row *r = &t->row[t->n++];
    memset(r, 0, sizeof *r);
    snprintf(r->knob, sizeof r->knob, "%s", knob);
    snprintf(r->label, sizeof r->label, "%s", label);
    return r;
}

void acc_pair(double E, double r, double *mstar, double *rstar, double *estar)
{
    double m = 4.0 / 3.0 * M_PI * ACC_RHO * r * r * r;
    *mstar = 0.5 * m;
    *rstar = 0.5 * r;
    *estar = 1.0 / (2 * (1 - ACC_NU * ACC_NU) / E);
}

double acc_hertz_delta_max(double mstar, double rstar, double estar, double v)
{
    return pow(15.0 * mstar * v * v / (16.0 * estar * sqrt(rstar)), 0.4);
}

/* t_c = (delta_max / v) (4/5) B(2/5, 1/2) */
double acc_hertz_duration(double mstar, double rstar, double estar, double v)
{
    double c = 0.8 * tgamma(0.4) * tgamma(0.5) / tgamma(0.9);
    return c * acc_hertz_delta_max(mstar, rstar, estar, v) / v;
}

double acc_matched_kn(double E, double r, double v)
{
    double ms, rs, es;
    acc_pair(E, r, &ms, &rs, &es);
    double tc = acc_hertz_duration(ms, rs, es, v);
    return ms * (M_PI / tc) * (M_PI / tc);
}

/* ---- CSV -------------------------------------------------------------------------------- */

static const char *coll_m[] = {"delta_max_m", "t_c_s", "e_damped", "e_elastic",
                               "cpu_s_measured", NULL};
static const char *coll_e[] = {"err_delta_max", "err_t_c", "err_e", "err_delta_max_vs_10GPa",
                               "err_t_c_vs_10GPa", "err_e_elastic", NULL};
static const char *scene_m[] = {"sigma_AB_N_per_m", "sigma_BC_N_per_m", "sigma_CD_N_per_m",
                                "ratio_CD_AB", "particles", "cpu_s_per_sim_s_of_the_run", NULL};
static const char *scene_e[] = {"err_AB", "err_BC", "err_CD", "err_walls_max", "err_ratio",
                                "err_velocity_L2", "err_walls_L2", NULL};

static int count(const char *const *names)
{
    int n = 0;
    while (names[n])
        n++;
    return n;
}

static int write_csv(const char *path, const acc_table *t, const char *cost, const char *steps,
                     const char *const *mn, const char *const *en)
{
    FILE *f = fopen(path, "w");
    if (!f) {
        fprintf(stderr, "bench_accuracy: cannot write %s: %s\n", path, strerror(errno));
        return -1;
    }
    fprintf(f, "knob,label,E_Pa,fraction,law,rolling,integrator,ok,%s,%s", cost, steps);
    for (int k = 0; mn[k]; k++)
        fprintf(f, ",%s", mn[k]);
    for (int k = 0; en[k]; k++)
        fprintf(f, ",%s", en[k]);
    fprintf(f, "\n");
    for (int i = 0; i < t->n; i++) {
        const acc_row *r = &t->row[i];
        fprintf(f, "%s,%s,%.6g,%.9g,%s,%s,%s,%d,%.6g,%.6g", r->knob, r->label, r->E,
                r->fraction, r->law, r->rolling, r->integrator, r->ok, r->cost, r->steps);
        for (int k = 0; mn[k]; k++)
            fprintf(f, ",%.9g", r->m[k]);
        for (int k = 0; en[k]; k++)
            fprintf(f, ",%.6g", r->err[k]);
        fprintf(f, "\n");
    }
    fclose(f);
    return 0;
}

/* strings cut to fit, without the format-truncation warnings of snprintf("%s") */
static void copy(char *dst, size_t n, const char *src)
{
    size_t l = strlen(src);
    l = l < n ? l : n - 1;
    memcpy(dst, src, l);
    dst[l] = 0;
}

/* the next comma-separated field of *s (NUL-terminated in place) */
static char *field(char **s)
{
    char *b = *s, *e = b ? strpbrk(b, ",\n") : NULL;
    if (!b)
        return "";
    if (e) {
        *e = 0;
        *s = e + 1;
    } else {
        *s = NULL;
    }
    return b;
}

static int read_csv(const char *path, acc_table *t, const char *const *mn,
                    const char *const *en)
{
    int nm = count(mn), ne = count(en);
    FILE *f = fopen(path, "r");
    if (!f) {
        fprintf(stderr, "bench_accuracy: cannot read %s: %s\n", path, strerror(errno));
        return -1;
    }
    char line[2048];
    t->n = 0;
    int head = 1;
    while (fgets(line, sizeof line, f)) {
        if (head) {
            head = 0;
            continue;
        }
        char *s = line;
        acc_row *r = acc_add(t, "", "");
        if (!r)
            break;
        copy(r->knob, sizeof r->knob, field(&s));
        copy(r->label, sizeof r->label, field(&s));
        r->E = strtod(field(&s), NULL);
        r->fraction = strtod(field(&s), NULL);
        copy(r->law, sizeof r->law, field(&s));
        copy(r->rolling, sizeof r->rolling, field(&s));
        copy(r->integrator, sizeof r->integrator, field(&s));
        r->ok = atoi(field(&s));
        r->cost = strtod(field(&s), NULL);
        r->steps = strtod(field(&s), NULL);
        for (int k = 0; k < nm; k++)
            r->m[k] = strtod(field(&s), NULL);
        for (int k = 0; k < ne; k++)
            r->err[k] = strtod(field(&s), NULL);
    }
    fclose(f);
    return 0;
}

/* ---- the front and the diagrams ---------------------------------------------------------- */

static const acc_row *find(const acc_table *t, const char *knob)
{
    for (int i = 0; i < t->n; i++)
        if (!strcmp(t->row[i].knob, knob))
            return &t->row[i];
    return NULL;
}

static int measured(const acc_row *r)
{
    return r->ok && strcmp(r->knob, "reference") && strcmp(r->knob, "floor");
}

/* is row r dominated (another point no dearer and no worse, and better in one) on error m? */
static const acc_row *dominated_by(const acc_table *t, const acc_row *r, int m)
{
    for (int i = 0; i < t->n; i++) {
        const acc_row *q = &t->row[i];
        if (q == r || !measured(q) || !isfinite(q->err[m]))
            continue;
        if (q->cost <= r->cost && q->err[m] <= r->err[m] &&
            (q->cost < r->cost || q->err[m] < r->err[m]))
            return q;
    }
    return NULL;
}

/* RMS of the floor rows' errors (the default against itself with the step 1e-6 off): the
 * chaotic spread of the metric; 0 without floor rows */
static double noise_floor(const acc_table *t, int m)
{
    double s = 0;
    int n = 0;
    for (int i = 0; i < t->n; i++)
        if (!strcmp(t->row[i].knob, "floor") && t->row[i].ok && isfinite(t->row[i].err[m]))
            s += t->row[i].err[m] * t->row[i].err[m], n++;
    return n ? sqrt(s / n) : 0;
}

/* Resolution of a metric: twice its noise floor. The floor is the RMS difference between
 * replicas of the default, and two errors measured against the same reference differ by
 * about that much already when the runs are replicas of each other (euler, which is the
 * same scheme, shows it), so only a difference beyond twice the floor is a finding. */
static double resolution(const acc_table *t, int m)
{
    return 2 * noise_floor(t, m);
}

typedef struct curve_def {
    const char *knob, *name;
    int lines, with_default;
} curve_def;

static void add_curve(wp_panel *p, const acc_table *t, const curve_def *c, int m)
{
    wp_series *s = &p->s[p->nseries++];
    memset(s, 0, sizeof *s);
    snprintf(s->name, sizeof s->name, "%s", c->name);
    s->lines = c->lines;
    /* the sweep in order of cost, the default among them */
    const acc_row *pts[WP_MAX_POINTS];
    int n = 0;
    for (int i = 0; i < t->n && n < WP_MAX_POINTS; i++) {
        const acc_row *r = &t->row[i];
        if (r->ok && (!strcmp(r->knob, c->knob) || (c->with_default && !strcmp(r->knob,
                                                                                "default"))))
            pts[n++] = r;
    }
    for (int a = 1; a < n; a++)
        for (int b = a; b > 0 && pts[b - 1]->cost > pts[b]->cost; b--) {
            const acc_row *tmp = pts[b];
            pts[b] = pts[b - 1];
            pts[b - 1] = tmp;
        }
    for (int k = 0; k < n; k++) {
        s->x[k] = pts[k]->cost;
        s->y[k] = pts[k]->err[m];
        copy(s->label[k], sizeof s->label[k], strcmp(pts[k]->knob, "default") ? pts[k]->label
                                                                               : "");
    }
    s->n = n;
}

static void make_panel(wp_panel *p, const acc_table *t, const curve_def *cs, int nc, int m,
                       const char *title, const char *xlabel, const char *ylabel)
{
    memset(p, 0, sizeof *p);
    snprintf(p->title, sizeof p->title, "%s", title);
    snprintf(p->xlabel, sizeof p->xlabel, "%s", xlabel);
    snprintf(p->ylabel, sizeof p->ylabel, "%s", ylabel);
    for (int c = 0; c < nc; c++)
        add_curve(p, t, &cs[c], m);
    const acc_row *def = find(t, "default");
    if (def && def->ok)
        p->hx = def->cost, p->hy = def->err[m];
    double fl = noise_floor(t, m);
    if (fl > 0) {
        p->floor = fl;
        snprintf(p->floor_label, sizeof p->floor_label, "noise floor (RMS, default vs itself, "
                 "step +-1e-6..)");
    }
}

static int plot_collisions(const acc_table *t, const char *dir)
{
    static const curve_def cs[] = {
        {"time step", "time step, verlet (fraction)", 1, 1},
        {"time step (euler)", "time step, euler (same positions as verlet)", 1, 0},
        {"time step (linear)", "time step, linear law (k_n matched on t_c)", 1, 0},
        {"E", "Young's modulus, fraction 0.2", 1, 1},
    };
    wp_panel p[3];
    const char *xl = "CPU seconds per collision (1 thread)";
    make_panel(&p[0], t, cs, 4, 0, "peak overlap vs Hertz", xl, "relative error");
    make_panel(&p[1], t, cs, 4, 1, "contact duration vs Hertz", xl, "relative error");
    make_panel(&p[2], t, cs, 4, 2, "restitution (tsuji, e = 0.5)", xl, "relative error");
    char path[4200];
    snprintf(path, sizeof path, "%s/collisions.png", dir);
    return wp_draw(p, 3, "single head-on collisions, 2 glass spheres r = 2.5 mm, closed forms at "
                   "the run's own E", path, 1800, 620);
}

static int plot_scene(const acc_table *t, const char *dir)
{
    static const curve_def cs[] = {
        {"time step", "time step (fraction of t_R)", 1, 1},
        {"E", "Young's modulus (fraction 0.2)", 1, 1},
        {"normal law", "normal law: linear (matched)", 0, 0},
        {"rolling", "rolling model: none / b / c", 0, 0},
        {"integrator", "integrator: euler", 0, 0},
    };
    wp_panel p[3];
    const char *xl = "CPU seconds per simulated second (1 thread)";
    make_panel(&p[0], t, cs, 5, 6, "mean wall stresses AB, BC, CD", xl, "relative L2 error");
    make_panel(&p[1], t, cs, 5, 4, "stress ratio CD / AB", xl, "relative error");
    make_panel(&p[2], t, cs, 5, 5, "velocity field, 2 cm grid", xl, "relative L2 error");
    const acc_row *ref = find(t, "reference");
    char path[4200], cap[300];
    snprintf(path, sizeof path, "%s/scene.png", dir);
    snprintf(cap, sizeof cap, "belt vortex, 0.2 m box (belt_vortex_small.cfg), averages over "
             "the second half of loading, against E = %.0e Pa at fraction %g", ref ? ref->E
             : NAN, ref ? ref->fraction : NAN);
    return wp_draw(p, 3, cap, path, 1800, 660);
}

/* ---- summary.md ------------------------------------------------------------------------- */

static void front_lines(FILE *f, const acc_table *t, const char *const *names, const int *ms,
                        int nm)
{
    const acc_row *def = find(t, "default");
    if (!def || !def->ok)
        return;
    for (int k = 0; k < nm; k++) {
        const acc_row *q = dominated_by(t, def, ms[k]);
        double fl = resolution(t, ms[k]);
        char why[96] = "";
        if (q && fl > 0)
            snprintf(why, sizeof why, " (%s twice the noise floor, %.3g)",
                     def->err[ms[k]] - q->err[ms[k]] > fl ? "better by more than"
                                                          : "a gain within", fl);
        if (q)
            fprintf(f, "- %s: the default (%.3g CPU s, error %.3g) is NOT on the front: %s %s "
                    "costs %.3g and errs %.3g%s\n", names[k], def->cost, def->err[ms[k]],
                    q->knob, q->label, q->cost, q->err[ms[k]], why);
        else
            fprintf(f, "- %s: the default (%.3g CPU s, error %.3g) is on the front (no measured "
                    "point is both cheaper and more accurate)\n", names[k], def->cost,
                    def->err[ms[k]]);
    }
}

/* All metrics at once, at the measurement's resolution: q beats the default if it costs
 * no more, is not worse beyond the resolution in any metric and better beyond it in one; q
 * matches it if it is cheaper and within the resolution in every metric. */
static void joint_lines(FILE *f, const acc_table *t, const int *ms, int nm)
{
    const acc_row *def = find(t, "default");
    if (!def || !def->ok)
        return;
    int beaten = 0;
    for (int i = 0; i < t->n; i++) {
        const acc_row *q = &t->row[i];
        if (q == def || !measured(q) || q->cost > def->cost)
            continue;
        int worse = 0, better = 0, same = 1;
        for (int k = 0; k < nm; k++) {
            double fl = resolution(t, ms[k]), dq = q->err[ms[k]], dd = def->err[ms[k]];
            if (!isfinite(dq) || dq > dd + fl)
                worse = 1;
            if (dq < dd - fl)
                better = 1;
            if (!(fabs(dq - dd) <= fl))
                same = 0;
        }
        if (!worse && better) {
            fprintf(f, "- all metrics: %s %s (%.3g CPU s) beats the default beyond twice the "
                    "noise floor\n", q->knob, q->label, q->cost);
            beaten = 1;
        } else if (same && q->cost < def->cost) {
            fprintf(f, "- all metrics: %s %s (%.3g CPU s, %.0f%% cheaper) is within twice the "
                    "noise floor of the default in every metric\n", q->knob, q->label, q->cost,
                    100 * (1 - q->cost / def->cost));
        }
    }
    if (!beaten)
        fprintf(f, "- all metrics: no measured point beats the default at its cost or less "
                "(beyond twice the noise floor): it is on the joint front\n");
}

static void table(FILE *f, const acc_table *t, const char *cost, const char *const *en,
                  const int *ms, int nm)
{
    fprintf(f, "| knob | value | E (Pa) | fraction | %s |", cost);
    for (int k = 0; k < nm; k++)
        fprintf(f, " %s |", en[ms[k]]);
    fprintf(f, "\n|---|---|---|---|---|");
    for (int k = 0; k < nm; k++)
        fprintf(f, "---|");
    fprintf(f, "\n");
    for (int i = 0; i < t->n; i++) {
        const acc_row *r = &t->row[i];
        char cost_s[32];
        snprintf(cost_s, sizeof cost_s, r->ok ? "%.3g" : "failed", r->cost);
        fprintf(f, "| %s | %s | %.0e | %.3g | %s |", r->knob, r->label, r->E, r->fraction,
                cost_s);
        for (int k = 0; k < nm; k++)
            fprintf(f, " %.2e |", r->err[ms[k]]);
        fprintf(f, "\n");
    }
}

static void summary(const char *dir, const acc_table *ct, const acc_table *st)
{
    char path[4200];
    snprintf(path, sizeof path, "%s/summary.md", dir);
    FILE *f = fopen(path, "w");
    if (!f)
        return;
    fprintf(f, "# bench_accuracy summary\n\n");
    if (ct->n) {
        static const int ms[] = {0, 1, 2, 3};
        static const char *names[] = {"peak overlap", "contact duration", "restitution"};
        fprintf(f, "## Collisions (errors against the closed forms at the run's own E)\n\n");
        table(f, ct, "CPU s / collision", coll_e, ms, 4);
        fprintf(f, "\n");
        front_lines(f, ct, names, ms, 3);
        joint_lines(f, ct, ms, 3);
        fprintf(f, "\n");
    }
    if (st->n) {
        static const int ms[] = {0, 1, 2, 6, 4, 5};
        static const int fm[] = {6, 4, 5};
        static const char *names[] = {"wall stresses", "CD/AB ratio", "velocity field"};
        fprintf(f, "## Scene (errors against the reference row)\n\n");
        table(f, st, "CPU s / simulated s", scene_e, ms, 6);
        fprintf(f, "\n");
        front_lines(f, st, names, fm, 3);
        joint_lines(f, st, fm, 3);
        fprintf(f, "\nNoise floor (RMS of the floor rows; the resolution is twice it):");
        for (int k = 0; k < 3; k++)
            fprintf(f, " %s %.3g;", names[k], noise_floor(st, fm[k]));
        fprintf(f, "\n");
    }
    fclose(f);
}

/* ---- main ------------------------------------------------------------------------------- */

static int usage(void)
{
    fprintf(stderr,
            "usage: bench_accuracy [--quick] [--out DIR] [--only collisions|scene] [--plot-only]\n"
            "                      [--scenario FILE] [--loading S] [--reps N] [--e-ref PA] [--jobs N]\n"
            "                      [--floors N]\n"
            "  --quick      reduced pass: reference and top of the E ladder at 1e9 Pa (not 1e10)\n"
            "  --e-ref PA   the reference modulus and top of the E ladder (default 1e10)\n"
            "  --loading S  seconds of loading per scene run (default 3; the averages take the\n"
            "               second half)\n"
            "  --jobs N     scene runs at a time, as forked processes (default 2)\n"
            "  --floors N   replicas of the default for the noise floor (default 6)\n"
            "  --out DIR    results folder (default: bench-accuracy-results)\n");
    return 2;
}

static int parse(int argc, char **argv, acc_opts *o, int *plot_only)
{
    static char scen[4096];
    snprintf(scen, sizeof scen, "%s/studies/belt_vortex/scenarios/belt_vortex_small.cfg", GR_SOURCE_DIR);
    *o = (acc_opts){.out = "bench-accuracy-results", .scenario = scen, .collisions = 1,
                    .scene = 1, .e_ref = ACC_E_PAPER, .f_ref = 0.05, .loading = 3.0,
                    .v_impact = 0.1, .v_match = 0.05, .reps = 5, .jobs = 2, .floors = 6};
    *plot_only = 0;
    for (int k = 1; k < argc; k++) {
        const char *a = argv[k], *v = k + 1 < argc ? argv[k + 1] : NULL;
        if (!strcmp(a, "--quick"))
            o->quick = 1, o->e_ref = 1e9;
        else if (!strcmp(a, "--plot-only"))
            *plot_only = 1;
        else if (!strcmp(a, "--out") && v)
            o->out = argv[++k];
        else if (!strcmp(a, "--scenario") && v)
            o->scenario = argv[++k];
        else if (!strcmp(a, "--loading") && v)
            o->loading = strtod(argv[++k], NULL);
        else if (!strcmp(a, "--e-ref") && v)
            o->e_ref = strtod(argv[++k], NULL);
        else if (!strcmp(a, "--floors") && v)
            o->floors = atoi(argv[++k]);
        else if (!strcmp(a, "--jobs") && v)
            o->jobs = atoi(argv[++k]);
        else if (!strcmp(a, "--reps") && v)
            o->reps = atoi(argv[++k]);
        else if (!strcmp(a, "--only") && v && !strcmp(v, "collisions"))
            o->scene = 0, k++;
        else if (!strcmp(a, "--only") && v && !strcmp(v, "scene"))
            o->collisions = 0, k++;
        else
            return usage();
    }
    return o->loading > 0 && o->e_ref > 0 && o->jobs >= 1 && o->floors >= 0 ? 0 : usage();
}

int main(int argc, char **argv)
{
    acc_opts o;
    int plot_only;
    if (parse(argc, argv, &o, &plot_only))
        return 2;
    mkdir(o.out, 0777);
    static acc_table ct, st;
    char cpath[4200], spath[4200];
    snprintf(cpath, sizeof cpath, "%s/collisions.csv", o.out);
    snprintf(spath, sizeof spath, "%s/scene.csv", o.out);
    if (!plot_only) {
        gr_diag d = {0};
        gr_registry *reg = NULL;
        if (gr_registry_open(NULL, &reg, &d)) {
            fprintf(stderr, "bench_accuracy: %s\n", d.msg);
            return 1;
        }
        double c0 = acc_cpu_s();
        printf("bench_accuracy: %s pass, reference E = %g Pa at fraction %g, %g s of loading "
               "per scene run, %d at a time, collisions at %g m/s\n",
               o.quick ? "reduced (--quick)" : "full", o.e_ref, o.f_ref, o.loading, o.jobs,
               o.v_impact);
        if (o.collisions && !acc_collisions(&o, reg, &ct))
            write_csv(cpath, &ct, "cpu_s_per_collision", "steps_per_collision", coll_m, coll_e);
        if (o.scene && !acc_scene(&o, reg, &st))
            write_csv(spath, &st, "cpu_s_per_sim_s", "steps_per_sim_s", scene_m, scene_e);
        printf("bench_accuracy: %.0f CPU s in this process (the workers' runs are in the "
               "lines above)\n", acc_cpu_s() - c0);
        gr_registry_close(reg);
    } else {
        if (o.collisions && read_csv(cpath, &ct, coll_m, coll_e))
            ct.n = 0;
        if (o.scene && read_csv(spath, &st, scene_m, scene_e))
            st.n = 0;
    }
    int rc = 0;
    if (ct.n)
        rc |= plot_collisions(&ct, o.out);
    if (st.n)
        rc |= plot_scene(&st, o.out);
    summary(o.out, &ct, &st);
    printf("bench_accuracy: results in %s/\n", o.out);
    return rc ? 1 : 0;
}
