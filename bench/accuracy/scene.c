/* The scene study: studies/belt_vortex/scenarios/belt_vortex_small.cfg (0.2 m box, ~800 grains after packing),
 * the proxy for the paper's scene, which is far too expensive at E = 10 GPa here.
 *
 * One packing is settled at the stiffest modulus of the study (the file's own packing stage
 * with E set to e_ref) and written as a particle file; every variant starts its loading
 * stage from that file, at rest (the "file" generator reads positions and radii, not
 * velocities), so all variants load the same grains in the same places. Settling at the
 * stiffest E matters: a soft packing's overlaps would blow a stiff variant apart, while a
 * stiff packing only sinks a little in a soft variant (in the first half of loading, which
 * the averages leave out).
 *
 * What is compared, over the second half of the loading stage, sampled through the embedding
 * API's per-step hook (no files, nothing added to the core):
 *   - the mean normal stress sigma_n on AB, BC and CD (the walls.csv column, every step),
 *   - the ratio CD / AB of those means,
 *   - the velocity field: particle velocities binned on a 10 x 5 grid of 2 cm cells, averaged
 *     over samples every 5 ms; error = relative L2 norm of the difference of the fields.
 * The reference is e_ref at time.fraction f_ref; the noise floor is the default preset
 * against itself with the step changed by a few parts in a million, o->floors times
 * (granular flow is chaotic, so any change of the step decorrelates the grains: errors below
 * that floor say nothing). */
#include "accuracy.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#define GX 10
#define GY 5
#define NCELL (GX * GY)
#define FIELD_EVERY 0.005   /* s between velocity samples */

typedef struct field {
    double u[NCELL], v[NCELL], n[NCELL];
} field;

typedef struct result {
    double sn[3];   /* mean sigma_n on AB, BC, CD (N/m) */
    field f;        /* sums, then means */
    double cpu, steps, n;
    double step_cpu;   /* CPU s per step, timed apart (time_all) */
    int ok;
} result;

typedef struct sampler {
    double t_from, next;
    int widx[3];
    double sum[3];
    long nsn;
    field *f;
    const double *box;   /* x0, y0, x1, y1 of the grid */
} sampler;

static const char *wall_names[3] = {"AB", "BC", "CD"};

static void bin_velocities(const gr_sim *sim, sampler *s)
{
    size_t n = gr_sim_count(sim);
    const double *x = gr_sim_field(sim, GR_FIELD_POSITION, 0);
    const double *y = gr_sim_field(sim, GR_FIELD_POSITION, 1);
    const double *u = gr_sim_field(sim, GR_FIELD_VELOCITY, 0);
    const double *v = gr_sim_field(sim, GR_FIELD_VELOCITY, 1);
    const double *b = s->box;
    for (size_t i = 0; i < n; i++) {
        int cx = (int)floor((x[i] - b[0]) / (b[2] - b[0]) * GX);
        int cy = (int)floor((y[i] - b[1]) / (b[3] - b[1]) * GY);
        if (cx < 0 || cx >= GX || cy < 0 || cy >= GY)
            continue;
        int c = cy * GX + cx;
        s->f->u[c] += u[i];
        s->f->v[c] += v[i];
        s->f->n[c] += 1;
    }
}

static void on_step(const gr_sim *sim, void *user)
{
    sampler *s = user;
    double t = gr_sim_time(sim);
    if (t < s->t_from)
        return;
    for (int w = 0; w < 3; w++) {
        gr_wall_stats st;
        if (gr_sim_wall_stats(sim, s->widx[w], &st) == GR_OK)
            s->sum[w] += st.sigma_n;
    }
    s->nsn++;
    if (t >= s->next) {
        bin_velocities(sim, s);
        s->next += FIELD_EVERY;
    }
}

static int find_walls(const gr_sim *sim, int widx[3], gr_diag *d)
{
    for (int w = 0; w < 3; w++) {
        widx[w] = -1;
        for (int k = 0; k < gr_sim_wall_count(sim); k++) {
            gr_wall_stats st;
            if (gr_sim_wall_stats(sim, k, &st) == GR_OK && st.name &&
                !strcmp(st.name, wall_names[w]))
                widx[w] = k;
        }
        if (widx[w] < 0)
            return gr_diag_set(d, GR_ERR_INVALID, "the scene has no wall '%s'", wall_names[w]);
    }
    return GR_OK;
}

typedef struct variant {
    const char *knob;
    char label[32];
    double E, fraction;
    const char *law, *rolling, *integrator;
} variant;

#define MAX_SETS 24
typedef struct sets {
    char buf[MAX_SETS][320];
    const char *p[MAX_SETS];
    int n;
} sets;

static void add_set(sets *s, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void add_set(sets *s, const char *fmt, ...)
{
    if (s->n >= MAX_SETS)
        return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(s->buf[s->n], sizeof s->buf[s->n], fmt, ap);
    va_end(ap);
    s->p[s->n] = s->buf[s->n];
    s->n++;
}

/* rolling b is viscous (mu_r in s/m): its torque mu_r r*^2 |F_n| w equals model a's
 * mu_r r* |F_n| at the rolling rate w = v_match / r of a grain rolling along a belt */
static double matched_mu_r_b(const acc_opts *o)
{
    double rstar = 0.5 * ACC_R_MEAN, w = o->v_match / ACC_R_MEAN;
    return ACC_MU_R_A / (rstar * w);
}

static void variant_sets(const acc_opts *o, const variant *v, const char *packing, sets *s)
{
    s->n = 0;
    add_set(s, "particles.[0].generator=file");
    add_set(s, "particles.[0].path=%s", packing);
    add_set(s, "stages.packing.duration=0");
    add_set(s, "stages.packing.cache=false");
    add_set(s, "stages.loading.duration=%.17g", o->loading);
    add_set(s, "materials.glass.E=%.17g", v->E);
    add_set(s, "time.fraction=%.17g", v->fraction);
    add_set(s, "output.vtk=false");
    add_set(s, "output.figures=false");
    if (strcmp(v->integrator, "verlet"))
        add_set(s, "time.integrator=%s", v->integrator);
    if (!strcmp(v->law, "linear")) {
        add_set(s, "contact.normal.law=linear");
        add_set(s, "contact.normal.k_n=%.17g", acc_matched_kn(v->E, ACC_R_MEAN, o->v_match));
    }
    if (!strcmp(v->rolling, "none"))
        add_set(s, "contact.rolling.mu_r=0");
    else if (!strcmp(v->rolling, "b")) {
        add_set(s, "contact.rolling.law=b");
        add_set(s, "contact.rolling.mu_r=%.17g", matched_mu_r_b(o));
    } else if (!strcmp(v->rolling, "c"))
        add_set(s, "contact.rolling.law=c");
}

/* the core's remarks (deleted particles, warnings) go to DIR/runs.log, not the table */
static FILE *run_log(const acc_opts *o)
{
    static FILE *f;
    if (!f) {
        char path[4200];
        snprintf(path, sizeof path, "%s/runs.log", o->out);
        f = fopen(path, "w");
    }
    return f ? f : stderr;
}

static int open_sim(const acc_opts *o, gr_registry *reg, const sets *s, gr_run_options *ro,
                    gr_scenario **sc, gr_run **run, gr_sim **sim, gr_diag *d)
{
    ro->log = run_log(o);
    int rc = gr_scenario_load(o->scenario, NULL, s->p, s->n, sc, d);
    if (!rc)
        rc = gr_run_create(*sc, reg, ro, run, d);
    *sim = rc ? NULL : gr_run_sim(*run);
    return rc;
}

static int run_variant(const acc_opts *o, gr_registry *reg, const variant *v,
                       const char *packing, const double box[4], result *res)
{
    sets s;
    variant_sets(o, v, packing, &s);
    memset(res, 0, sizeof *res);
    sampler sm = {.t_from = 0.5 * o->loading, .next = 0.5 * o->loading, .f = &res->f,
                  .box = box};
    gr_run_options ro = {.threads = 1, .on_step = on_step, .user = &sm};
    gr_diag d = {0};
    gr_scenario *sc = NULL;
    gr_run *run = NULL;
    gr_sim *sim = NULL;
    int rc = open_sim(o, reg, &s, &ro, &sc, &run, &sim, &d);
    if (!rc)
        rc = find_walls(sim, sm.widx, &d);
    double c0 = acc_cpu_s();
    if (!rc)
        rc = gr_run_execute(run, &d);
    res->cpu = acc_cpu_s() - c0;
    if (!rc) {
        res->steps = (double)gr_sim_steps(sim);
        res->n = (double)gr_sim_count(sim);
        for (int w = 0; w < 3; w++)
            res->sn[w] = sm.nsn ? sm.sum[w] / (double)sm.nsn : NAN;
        for (int c = 0; c < NCELL; c++)
            if (res->f.n[c] > 0) {
                res->f.u[c] /= res->f.n[c];
                res->f.v[c] /= res->f.n[c];
            }
        res->ok = 1;
    } else {
        fprintf(stderr, "bench_accuracy: scene %s %s: %s\n", v->knob, v->label, d.msg);
    }
    gr_run_destroy(run);
    gr_scenario_free(sc);
    return rc;
}

/* Settle the file's packing stage at e_ref, write the grains as x,y,r,material */
static int make_packing(const acc_opts *o, gr_registry *reg, const char *path, double box[4])
{
    sets s = {.n = 0};
    add_set(&s, "materials.glass.E=%.17g", o->e_ref);
    add_set(&s, "stages.loading.duration=0");
    add_set(&s, "stages.packing.cache=false");
    add_set(&s, "output.vtk=false");
    add_set(&s, "output.figures=false");
    gr_run_options ro = {.threads = 1};
    gr_diag d = {0};
    gr_scenario *sc = NULL;
    gr_run *run = NULL;
    gr_sim *sim = NULL;
    double c0 = acc_cpu_s();
    int rc = open_sim(o, reg, &s, &ro, &sc, &run, &sim, &d);
    if (!rc)
        rc = gr_run_execute(run, &d);
    FILE *f = rc ? NULL : fopen(path, "w");
    if (!rc && !f)
        rc = gr_diag_set(&d, GR_ERR_IO, "cannot write %s", path);
    if (!rc) {
        size_t n = gr_sim_count(sim);
        const double *x = gr_sim_field(sim, GR_FIELD_POSITION, 0);
        const double *y = gr_sim_field(sim, GR_FIELD_POSITION, 1);
        const double *r = gr_sim_field(sim, GR_FIELD_RADIUS, 0);
        box[0] = box[1] = INFINITY, box[2] = box[3] = -INFINITY;
        fprintf(f, "# packing of %s settled at E = %g Pa (bench_accuracy)\nx,y,r,material\n",
                o->scenario, o->e_ref);
        for (size_t i = 0; i < n; i++) {
            fprintf(f, "%.17g,%.17g,%.17g,glass\n", x[i], y[i], r[i]);
            box[0] = fmin(box[0], x[i] - r[i]), box[2] = fmax(box[2], x[i] + r[i]);
            box[1] = fmin(box[1], y[i] - r[i]), box[3] = fmax(box[3], y[i] + r[i]);
        }
        fclose(f);
        printf("packing    %zu grains settled at E = %g Pa in %.1f s of packing, %.0f CPU s; "
               "grid box [%.4f, %.4f] x [%.4f, %.4f]\n", n, o->e_ref, gr_sim_time(sim),
               acc_cpu_s() - c0, box[0], box[2], box[1], box[3]);
    } else {
        fprintf(stderr, "bench_accuracy: packing: %s\n", d.msg);
    }
    gr_run_destroy(run);
    gr_scenario_free(sc);
    return rc;
}

static double rel(double a, double b)
{
    return fabs(a / b - 1);
}

/* relative L2 norm of (a - b) over the cells both runs visited */
static double field_l2(const field *a, const field *b)
{
    double num = 0, den = 0;
    for (int c = 0; c < NCELL; c++) {
        if (!(a->n[c] > 0) || !(b->n[c] > 0))
            continue;
        double du = a->u[c] - b->u[c], dv = a->v[c] - b->v[c];
        num += du * du + dv * dv;
        den += b->u[c] * b->u[c] + b->v[c] * b->v[c];
    }
    return den > 0 ? sqrt(num / den) : NAN;
}

static void fill_row(acc_row *r, const variant *v, const acc_opts *o, const result *x,
                     const result *ref)
{
    r->E = v->E;
    r->fraction = v->fraction;
    snprintf(r->law, sizeof r->law, "%s", v->law);
    snprintf(r->rolling, sizeof r->rolling, "%s", v->rolling);
    snprintf(r->integrator, sizeof r->integrator, "%s", v->integrator);
    for (int k = 0; k < ACC_NM; k++)
        r->m[k] = r->err[k] = NAN;
    r->ok = x->ok;
    r->steps = x->steps / o->loading;
    r->cost = r->steps * x->step_cpu;
    r->m[5] = x->cpu / o->loading;
    if (!x->ok)
        return;
    double worst = 0, num = 0, den = 0;
    for (int w = 0; w < 3; w++) {
        r->m[w] = x->sn[w];
        r->err[w] = rel(x->sn[w], ref->sn[w]);
        worst = fmax(worst, r->err[w]);
        num += (x->sn[w] - ref->sn[w]) * (x->sn[w] - ref->sn[w]);
        den += ref->sn[w] * ref->sn[w];
    }
    r->m[3] = x->sn[2] / x->sn[0];
    r->m[4] = x->n;
    r->err[3] = worst;
    r->err[4] = rel(r->m[3], ref->sn[2] / ref->sn[0]);
    r->err[5] = field_l2(&x->f, &ref->f);
    r->err[6] = sqrt(num / den);
}

static void report(const acc_row *r)
{
    printf("scene      %-12s %-10s E=%-7.0e f=%-9.7g %-6s %-4s %-6s %7.0f steps/s %7.2f CPU s "
           "per s (run: %.2f)  sigma AB %.4g BC %.4g CD %.4g N/m  err: walls %.2e (worst "
           "%.2e)  CD/AB %.2e  v %.2e\n", r->knob, r->label, r->E, r->fraction, r->law,
           r->rolling, r->integrator, r->steps, r->cost, r->m[5], r->m[0], r->m[1], r->m[2],
           r->err[6], r->err[3], r->err[4], r->err[5]);
    fflush(stdout);
}

/* ---- the runs: a pool of forked workers, each writing its result to a file ---------------- */

static void result_path(const acc_opts *o, int k, char *buf, size_t n)
{
    snprintf(buf, n, "%s/run-%02d.bin", o->out, k);
}

static void run_child(const acc_opts *o, gr_registry *reg, const variant *v, int k,
                      const char *packing, const double box[4])
{
    static result res;
    char path[4200];
    run_variant(o, reg, v, packing, box, &res);
    result_path(o, k, path, sizeof path);
    FILE *f = fopen(path, "wb");
    if (f) {
        fwrite(&res, sizeof res, 1, f);
        fclose(f);
    }
    printf("scene      ran %-12s %-10s in %.0f CPU s%s\n", v->knob, v->label, res.cpu,
           res.ok ? "" : " (FAILED)");
    fflush(NULL);   /* a worker leaves by _exit, which flushes nothing */
}

/* every variant, o->jobs at a time (the costliest first, so the reference starts at once) */
static int run_all(const acc_opts *o, gr_registry *reg, const variant *vs, int nv,
                   const char *packing, const double box[4], result *res)
{
    int running = 0;
    fflush(NULL);   /* nothing buffered may be copied into the workers */
    for (int k = 0; k < nv || running; ) {
        if (k < nv && running < o->jobs) {
            if (o->jobs <= 1) {
                run_child(o, reg, &vs[k], k, packing, box);
                k++;
                continue;
            }
            pid_t pid = fork();
            if (pid == 0) {
                run_child(o, reg, &vs[k], k, packing, box);
                _exit(0);
            }
            if (pid < 0)
                return gr_diag_set(&(gr_diag){0}, GR_ERR_NOMEM, "fork failed");
            running++, k++;
            continue;
        }
        int st;
        if (wait(&st) > 0)
            running--;
        else
            running = 0;
    }
    for (int k = 0; k < nv; k++) {
        char path[4200];
        result_path(o, k, path, sizeof path);
        FILE *f = fopen(path, "rb");
        memset(&res[k], 0, sizeof res[k]);
        if (f) {
            if (fread(&res[k], sizeof res[k], 1, f) != 1)
                res[k].ok = 0;
            fclose(f);
        }
        remove(path);
    }
    return GR_OK;
}

/* ---- cost: CPU per step, timed apart ---------------------------------------------------- */

/* CPU seconds of `steps` steps of variant v from the packing (after a short warm-up) */
static double time_steps(const acc_opts *o, gr_registry *reg, const variant *v,
                         const char *packing, long warm, long steps)
{
    sets s;
    variant_sets(o, v, packing, &s);
    gr_run_options ro = {.threads = 1};
    gr_diag d = {0};
    gr_scenario *sc = NULL;
    gr_run *run = NULL;
    gr_sim *sim = NULL;
    double cpu = NAN;
    int rc = open_sim(o, reg, &s, &ro, &sc, &run, &sim, &d);
    if (!rc)
        rc = gr_sim_step(sim, warm, &d);
    double c0 = acc_cpu_s();
    if (!rc && !(rc = gr_sim_step(sim, steps, &d)))
        cpu = (acc_cpu_s() - c0) / (double)steps;
    gr_run_destroy(run);
    gr_scenario_free(sc);
    return cpu;
}

/* A long run's CPU time on a shared machine says as much about the neighbours as about the
 * run (the same work measured 2.3 and 3.3 CPU s here). The cost of a variant is therefore
 * its steps per simulated second times its CPU time per step, the median of TIMING_REPS
 * short segments timed round-robin over all variants, alone, after the runs. */
#define TIMING_REPS 3
#define TIMING_WARM 200
#define TIMING_STEPS 1500
static void time_all(const acc_opts *o, gr_registry *reg, const variant *vs, int nv,
                     const char *packing, result *res)
{
    double t[64][TIMING_REPS];
    for (int r = 0; r < TIMING_REPS; r++)
        for (int k = 0; k < nv; k++)
            t[k][r] = res[k].ok ? time_steps(o, reg, &vs[k], packing, TIMING_WARM, TIMING_STEPS)
                                : NAN;
    for (int k = 0; k < nv; k++) {
        double *a = t[k];
        for (int i = 1; i < TIMING_REPS; i++)
            for (int j = i; j > 0 && a[j - 1] > a[j]; j--) {
                double x = a[j];
                a[j] = a[j - 1], a[j - 1] = x;
            }
        res[k].step_cpu = a[TIMING_REPS / 2];
    }
}

/* ---- the study ---------------------------------------------------------------------------- */

static int build_variants(const acc_opts *o, variant *vs)
{
    int nv = 0;
    vs[nv] = (variant){"reference", "", o->e_ref, o->f_ref, "hertz", "a", "verlet"};
    snprintf(vs[nv++].label, sizeof vs->label, "%.0e/%g", o->e_ref, o->f_ref);
    variant def = {"default", "default", ACC_E_DEFAULT, ACC_F_DEFAULT, "hertz", "a", "verlet"};
    vs[nv++] = def;
    /* one knob at a time away from the default; the stiff (costly) ones first */
    for (double E = o->e_ref; E > 0.9e-3 * o->e_ref; E /= 10) {
        if (fabs(E / ACC_E_DEFAULT - 1) < 1e-9)
            continue;
        vs[nv] = def, vs[nv].knob = "E", vs[nv].E = E;
        snprintf(vs[nv++].label, sizeof vs->label, "%.0e", E);
    }
    static const double fr[] = {0.05, 0.1, 0.3, 0.4, 0.5};
    for (size_t k = 0; k < sizeof fr / sizeof *fr; k++) {
        vs[nv] = def, vs[nv].knob = "time step", vs[nv].fraction = fr[k];
        snprintf(vs[nv++].label, sizeof vs->label, "%g", fr[k]);
    }
    vs[nv] = def, vs[nv].knob = "normal law", vs[nv].law = "linear";
    snprintf(vs[nv++].label, sizeof vs->label, "linear");
    static const char *rolls[] = {"none", "b", "c"};
    for (int k = 0; k < 3; k++) {
        vs[nv] = def, vs[nv].knob = "rolling", vs[nv].rolling = rolls[k];
        snprintf(vs[nv++].label, sizeof vs->label, "%s", rolls[k]);
    }
    vs[nv] = def, vs[nv].knob = "integrator", vs[nv].integrator = "euler";
    snprintf(vs[nv++].label, sizeof vs->label, "euler");
    /* the floor: the default against itself with the step a few parts in a million off;
     * each replica is one sample of the chaotic spread, so several are taken */
    for (int k = 0; k < o->floors && nv < 60; k++) {
        double d = 1e-6 * (k / 2 + 1) * (k % 2 ? -1 : 1);
        vs[nv] = def, vs[nv].knob = "floor";
        vs[nv].fraction = ACC_F_DEFAULT * (1 + d);
        snprintf(vs[nv++].label, sizeof vs->label, "dt%+.0e", d);
    }
    return nv;
}

int acc_scene(const acc_opts *o, gr_registry *reg, acc_table *t)
{
    char packing[4200];
    double box[4];
    snprintf(packing, sizeof packing, "%s/packing.csv", o->out);
    int rc = make_packing(o, reg, packing, box);
    if (rc)
        return rc;
    static variant vs[64];
    static result res[64];
    int nv = build_variants(o, vs);
    if ((rc = run_all(o, reg, vs, nv, packing, box, res)))
        return rc;
    if (!res[0].ok || !res[1].ok) {
        fprintf(stderr, "bench_accuracy: the reference or the default run failed\n");
        return GR_ERR_NUMERIC;
    }
    time_all(o, reg, vs, nv, packing, res);
    for (int k = 0; k < nv; k++) {
        acc_row *row = acc_add(t, vs[k].knob, vs[k].label);
        if (!row)
            break;
        /* the floor rows compare the default with itself */
        fill_row(row, &vs[k], o, &res[k], strcmp(vs[k].knob, "floor") ? &res[0] : &res[1]);
        report(row);
    }
    return GR_OK;
}
