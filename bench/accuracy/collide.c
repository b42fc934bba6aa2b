/* Single head-on collisions of two equal glass spheres (r = 2.5 mm, the scenes' mean, 2D,
 * no gravity) at the impact speed v, against closed forms:
 *   - elastic (normal law only): peak overlap and contact duration of Hertz,
 *     delta_max = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5), t_c = 2.9432 delta_max / v,
 *     at the run's own E (the numerical error) and at E = 10 GPa (what softening costs);
 *   - damped (tsuji, e = 0.5): the restitution, which tsuji makes exactly e for any exponent.
 * The linear law gets k_n = m* (pi / t_c)^2, so its undamped contact lasts exactly as long as
 * Hertz's at v; its peak overlap is then v t_c / pi instead of v t_c / 2.9432 (-6.3 %), the
 * error of the law itself, which no time step removes.
 *
 * Measurement, one step at a time: the overlap -gap is read from the positions; contact start
 * and end are interpolated linearly between steps (uniform motion before, a vanishing force
 * at the end) and the peak is the vertex of the parabola through the three samples around
 * the largest, so the numbers measure the integrator, not the sampling. */
#include "accuracy.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct impact {
    double delta_max, t_c, e, cpu, steps;
    int ok;
} impact;

typedef struct collide_cfg {
    double E, fraction;
    const char *law, *integrator;
    int damped;
} collide_cfg;

static double rayleigh(double E, double r)
{
    double G = E / (2 * (1 + ACC_NU));
    return M_PI * r * sqrt(ACC_RHO / G) / (0.1631 * ACC_NU + 0.8766);
}

static char *scene_text(const collide_cfg *c, double v)
{
    double r = ACC_R_MEAN, dt = c->fraction * rayleigh(c->E, r);
    double gap = 1.5 * v * dt;   /* contact starts in the second step */
    char normal[160], *s = malloc(4096);
    if (!s)
        return NULL;
    if (!strcmp(c->law, "linear"))
        snprintf(normal, sizeof normal, "law = \"linear\"; k_n = %.17e;",
                 acc_matched_kn(c->E, r, v));
    else
        snprintf(normal, sizeof normal, "law = \"hertz\";");
    snprintf(s, 4096,
             "dimension = 2;\ngravity = [0.0, 0.0];\n"
             "materials = ( { name = \"glass\"; density = %.17e; E = %.17e; nu = %.17e; } );\n"
             "contact = { normal = { %s }; %s };\n"
             "particles = ( { generator = \"points\"; x = [%.17e, 0.0, %.17e, 0.0]; "
             "r = [%.17e, %.17e]; v = [%.17e, 0.0, %.17e, 0.0]; } );\n"
             "time = { fraction = %.17e; integrator = \"%s\"; };\n",
             ACC_RHO, c->E, ACC_NU, normal,
             c->damped ? "damping = { law = \"tsuji\"; e = 0.5; };" : "", -(r + 0.5 * gap),
             r + 0.5 * gap, r, r, 0.5 * v, -0.5 * v, c->fraction, c->integrator);
    return s;
}

static double overlap(const gr_sim *sim)
{
    const double *x = gr_sim_field(sim, GR_FIELD_POSITION, 0);
    const double *y = gr_sim_field(sim, GR_FIELD_POSITION, 1);
    const double *r = gr_sim_field(sim, GR_FIELD_RADIUS, 0);
    return r[0] + r[1] - hypot(x[1] - x[0], y[1] - y[0]);
}

/* vertex of the parabola through (-1, a), (0, b), (1, c); b when they are collinear */
static double peak3(double a, double b, double c)
{
    double den = a - 2 * b + c;
    if (!isfinite(a) || !(den < 0))
        return b;
    double p = 0.5 * (a - c) / den;
    return b - 0.25 * (a - c) * p;
}

/* step until the spheres part; fills delta_max, t_c, e and the steps taken */
static int watch(gr_sim *sim, double v, impact *m, gr_diag *d)
{
    double prev2 = -INFINITY, prev = overlap(sim), t_prev = gr_sim_time(sim), t_in = NAN;
    double best = -INFINITY;
    int rising = 1;
    for (long k = 0; k < 1000000; k++) {
        int rc = gr_sim_step(sim, 1, d);
        if (rc)
            return rc;
        double ov = overlap(sim), t = gr_sim_time(sim);
        if (prev <= 0 && ov > 0 && isnan(t_in))
            t_in = t_prev + (t - t_prev) * (-prev) / (ov - prev);
        if (rising && ov < prev && prev > 0) {   /* prev was the largest sample */
            best = peak3(prev2, prev, ov);
            rising = 0;
        }
        if (!isnan(t_in) && prev > 0 && ov <= 0) {
            m->t_c = t_prev + (t - t_prev) * prev / (prev - ov) - t_in;
            m->delta_max = best;
            const double *vx = gr_sim_field(sim, GR_FIELD_VELOCITY, 0);
            m->e = (vx[1] - vx[0]) / v;
            m->steps = (double)gr_sim_steps(sim);
            return GR_OK;
        }
        prev2 = prev, prev = ov, t_prev = t;
    }
    return gr_diag_set(d, GR_ERR_NUMERIC, "the collision did not end");
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* one configuration, reps times for the CPU time (median); the physics is deterministic */
static int collide(gr_registry *reg, const collide_cfg *c, double v, int reps, impact *m)
{
    double cpu[32];
    reps = reps < 1 ? 1 : reps > 32 ? 32 : reps;
    memset(m, 0, sizeof *m);
    for (int k = 0; k < reps; k++) {
        gr_diag d = {0};
        char *text = scene_text(c, v);
        gr_scenario *sc = NULL;
        gr_run *run = NULL;
        gr_sim *sim = NULL;
        gr_run_options ro = {.threads = 1};
        int rc = text ? gr_scenario_load("collision.cfg", text, NULL, 0, &sc, &d) : GR_ERR_NOMEM;
        free(text);
        if (!rc && !(rc = gr_run_create(sc, reg, &ro, &run, &d)))
            sim = gr_run_sim(run);
        double c0 = acc_cpu_s();
        if (!rc)
            rc = watch(sim, v, m, &d);
        cpu[k] = acc_cpu_s() - c0;
        gr_run_destroy(run);
        gr_scenario_free(sc);
        if (rc) {
            fprintf(stderr, "bench_accuracy: collision E=%g fraction=%g %s %s: %s\n", c->E,
                    c->fraction, c->law, c->integrator, d.msg);
            return rc;
        }
    }
    qsort(cpu, (size_t)reps, sizeof *cpu, cmp_double);
    m->cpu = cpu[reps / 2];
    m->ok = 1;
    return GR_OK;
}

static void measure(const acc_opts *o, gr_registry *reg, acc_table *t, const char *knob,
                    const char *label, const collide_cfg *base)
{
    acc_row *r = acc_add(t, knob, label);
    if (!r)
        return;
    r->E = base->E;
    r->fraction = base->fraction;
    snprintf(r->law, sizeof r->law, "%s", base->law);
    snprintf(r->rolling, sizeof r->rolling, "-");
    snprintf(r->integrator, sizeof r->integrator, "%s", base->integrator);
    collide_cfg el = *base, dm = *base;
    el.damped = 0;
    dm.damped = 1;
    impact a, b;
    for (int k = 0; k < ACC_NM; k++)
        r->m[k] = r->err[k] = NAN;
    if (collide(reg, &el, o->v_impact, o->reps, &a) || collide(reg, &dm, o->v_impact, 1, &b)) {
        r->ok = 0;
        return;
    }
    double ms, rs, es, mp, rp, ep, v = o->v_impact;
    acc_pair(base->E, ACC_R_MEAN, &ms, &rs, &es);
    acc_pair(ACC_E_PAPER, ACC_R_MEAN, &mp, &rp, &ep);
    double dh = acc_hertz_delta_max(ms, rs, es, v), th = acc_hertz_duration(ms, rs, es, v);
    double dp = acc_hertz_delta_max(mp, rp, ep, v), tp = acc_hertz_duration(mp, rp, ep, v);
    r->ok = 1;
    r->cost = a.cpu;
    r->steps = a.steps;
    r->m[0] = a.delta_max, r->m[1] = a.t_c, r->m[2] = b.e, r->m[3] = a.e, r->m[4] = a.cpu;
    r->err[0] = fabs(a.delta_max / dh - 1);
    r->err[1] = fabs(a.t_c / th - 1);
    r->err[2] = fabs(b.e / 0.5 - 1);
    r->err[3] = fabs(a.delta_max / dp - 1);
    r->err[4] = fabs(a.t_c / tp - 1);
    r->err[5] = fabs(a.e - 1);   /* elastic rebound: energy kept by the integrator */
    printf("collision  %-12s %-8s E=%-7.0e f=%-5.2f %-6s %-6s %5.0f steps  %.2e CPU s measured  "
           "err: delta %.2e  t_c %.2e  e %.2e\n", knob, label, base->E, base->fraction,
           base->law, base->integrator, a.steps, a.cpu, r->err[0], r->err[1], r->err[2]);
    fflush(stdout);
}

/* Two spheres cost the same per step whatever the knob (the per-step overhead dominates at
 * this size), and a collision takes microseconds, so single timings are mostly noise on a
 * shared machine. The cost of a collision is therefore its steps times the median CPU time
 * of one step over all the runs; the measured time of each run stays in the CSV. */
static void robust_costs(acc_table *t, int first)
{
    double per[ACC_MAX_ROWS];
    int n = 0;
    for (int i = first; i < t->n; i++)
        if (t->row[i].ok && t->row[i].steps > 0)
            per[n++] = t->row[i].m[4] / t->row[i].steps;
    if (!n)
        return;
    qsort(per, (size_t)n, sizeof *per, cmp_double);
    double step = per[n / 2];
    for (int i = first; i < t->n; i++)
        if (t->row[i].ok)
            t->row[i].cost = t->row[i].steps * step;
    printf("collision  cost = steps x %.3g CPU s per step (median of %d runs)\n", step, n);
}

int acc_collisions(const acc_opts *o, gr_registry *reg, acc_table *t)
{
    int first = t->n;
    static const double fr[] = {0.05, 0.1, 0.2, 0.3, 0.4, 0.5};
    char lab[32];
    collide_cfg def = {ACC_E_DEFAULT, ACC_F_DEFAULT, "hertz", "verlet", 0};
    measure(o, reg, t, "default", "default", &def);
    for (size_t k = 0; k < sizeof fr / sizeof *fr; k++) {
        collide_cfg c = def;
        c.fraction = fr[k];
        snprintf(lab, sizeof lab, "%g", fr[k]);
        if (fr[k] != ACC_F_DEFAULT)
            measure(o, reg, t, "time step", lab, &c);
        c.integrator = "euler";
        measure(o, reg, t, "time step (euler)", lab, &c);
        c.integrator = "verlet";
        c.law = "linear";
        measure(o, reg, t, "time step (linear)", lab, &c);
    }
    for (double E = o->e_ref; E > 0.9e-3 * o->e_ref; E /= 10) {
        if (fabs(E / ACC_E_DEFAULT - 1) < 1e-9)
            continue;   /* the default */
        collide_cfg c = def;
        c.E = E;
        snprintf(lab, sizeof lab, "%.0e", E);
        measure(o, reg, t, "E", lab, &c);
    }
    robust_costs(t, first);
    return GR_OK;
}
