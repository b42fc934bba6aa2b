/* Belts: a sphere set down on a running belt slides with the acceleration Coulomb friction
 * gives (mu g) until its contact point runs with the belt, then rolls at 2/7 of the belt
 * speed (solid sphere from rest); the ramp and piecewise profiles drive a rolling sphere at
 * 2/7 of the speed the profile gives at each instant. */
#include "support.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define G 9.81
#define R 0.01

/* One sphere (r = 1 cm, E = 1 GPa, so the overlap is 1e-4 r and the lever arm r - delta is r
 * to that accuracy) resting on a belt floor; tsuji damping removes the settling bounce.
 * %s: the belt's speed parameters. */
static const char *belt_fmt =
    "dimension = 2;\n"
    "gravity = [0.0, -9.81];\n"
    "materials = ( { name = \"m\"; density = 2500.0; E = 1.0e9; nu = 0.25; } );\n"
    "contact = { normal = { law = \"hertz\"; }; damping = { law = \"tsuji\"; e = 0.3; };\n"
    "            tangential = { law = \"coulomb\"; mu = %g; }; };\n"
    "walls = ( { name = \"BC\"; law = \"belt\"; point = [0.0, 0.0]; normal = [0.0, 1.0];\n"
    "            %s } );\n"
    "particles = ( { generator = \"points\"; x = [0.0, 0.01]; r = [0.01]; } );\n"
    "boundary = { check_every = 1; };\n"
    "time = { step = \"auto\"; };\n";

typedef struct probe {
    t_sim t;
    const double *x, *v, *w;
} probe;

static void probe_open(probe *p, double mu, const char *speed)
{
    char text[4096];
    snprintf(text, sizeof text, belt_fmt, mu, speed);
    t_sim_open(&p->t, text, NULL, 0);
    p->x = gr_sim_field(p->t.sim, GR_FIELD_POSITION, 0);
    p->v = gr_sim_field(p->t.sim, GR_FIELD_VELOCITY, 0);
    p->w = gr_sim_field(p->t.sim, GR_FIELD_OMEGA, 2);
    assert_non_null(p->w);
}

/* advance to time t (to the nearest step) */
static void probe_to(probe *p, double t)
{
    gr_diag d = {0};
    long n = lround((t - gr_sim_time(p->t.sim)) / gr_sim_dt(p->t.sim));
    if (n > 0 && gr_sim_step(p->t.sim, n, &d))
        fail_msg("belt: %s", d.msg);
}

/* speed of the sphere's lowest point: v + w r (z spin, contact at -r y) */
static double contact_speed(const probe *p)
{
    return p->v[0] + p->w[0] * R;
}

static void sphere_on_belt(void **state)
{
    (void)state;
    const double mu = 0.3, vb = 0.5;
    probe p;
    probe_open(&p, mu, "speed = 0.5;");
    /* sliding ends at t* = 2 vb / (7 mu g) = 48.5 ms; fit the slope well inside it, after
     * the ~1 ms the tangential spring needs to load */
    double ts = 2 * vb / (7 * mu * G), t1 = 0.2 * ts, t2 = 0.8 * ts;
    probe_to(&p, t1);
    double a1 = gr_sim_time(p.t.sim), v1 = p.v[0];
    probe_to(&p, t2);
    double a2 = gr_sim_time(p.t.sim), v2 = p.v[0];
    double acc = (v2 - v1) / (a2 - a1);
    print_message("dt %.3g s; sliding until %.4g s (theory); v(%.4f) = %.6g, v(%.4f) = %.6g\n",
                  gr_sim_dt(p.t.sim), ts, a1, v1, a2, v2);
    /* 1%: the normal force settles to m g within the first step-bounce, so only the 1e-4
     * relative overlap and the spring's loading are left */
    t_close_rel("sliding acceleration / (mu g)", acc, mu * G, 0.01);
    /* rolling: the tangential spring, undamped, rings about the rolling state when the
     * sliding stops, so average over many of its periods (~0.3 ms) */
    probe_to(&p, 2 * ts);
    double vsum = 0, csum = 0;
    long n = lround(2 * ts / gr_sim_dt(p.t.sim));
    gr_diag d = {0};
    for (long k = 0; k < n; k++) {
        assert_int_equal(gr_sim_step(p.t.sim, 1, &d), GR_OK);
        vsum += p.v[0];
        csum += contact_speed(&p);
    }
    print_message("t = %.4f s: v = %.6g m/s, w = %.6g 1/s, contact point %.6g m/s; means over "
                  "the last %ld steps: v %.6g, contact point %.6g\n", gr_sim_time(p.t.sim),
                  p.v[0], p.w[0], contact_speed(&p), n, vsum / n, csum / n);
    t_close_rel("rolling speed / (2/7 vb)", vsum / n, 2.0 / 7.0 * vb, 0.01);
    t_close_rel("contact point speed / vb", csum / n, vb, 0.01);
    t_sim_close(&p.t);
}

/* the speed of each profile, by hand */
static double ramp_speed(double t)
{
    const double t0 = 0.05, T = 0.2, v = 0.5;
    return t <= t0 ? 0 : t >= t0 + T ? v : v * (t - t0) / T;
}

static double piecewise_speed(double t)
{
    const double ts[] = {0.0, 0.1, 0.2, 0.3}, vs[] = {0.0, 0.3, 0.3, -0.2};
    if (t >= ts[3])
        return vs[3];
    int k = 1;
    while (ts[k] < t)
        k++;
    return vs[k - 1] + (t - ts[k - 1]) / (ts[k] - ts[k - 1]) * (vs[k] - vs[k - 1]);
}

/* A sphere rolling on a belt whose speed u(t) changes slowly enough (|du/dt| below
 * 7/2 mu g = 17 m/s^2 with mu = 0.5) never slips: its contact point runs at u(t) and its
 * centre at 2/7 u(t). Sampling both at given times reads the belt's profile through the
 * particle it drags. */
static void check_profile(const char *name, const char *params, double (*u)(double),
                          const double *times, int n)
{
    probe p;
    probe_open(&p, 0.5, params);
    for (int k = 0; k < n; k++) {
        probe_to(&p, times[k]);
        double t = gr_sim_time(p.t.sim), want = u(t);
        print_message("%s t = %.4f s: belt %.6g m/s, contact point %.6g m/s, centre %.6g m/s\n",
                      name, t, want, contact_speed(&p), p.v[0]);
        /* 1% of the top speed: the spring's lag behind a changing drive is a few 1e-4 */
        assert_true(fabs(contact_speed(&p) - want) <= 0.01 * 0.5);
        assert_true(fabs(p.v[0] - 2.0 / 7.0 * want) <= 0.01 * 0.5 * 2.0 / 7.0);
    }
    t_sim_close(&p.t);
}

static void belt_ramp_profile(void **state)
{
    (void)state;
    const double times[] = {0.04, 0.1, 0.15, 0.2, 0.3, 0.4};
    check_profile("ramp", "profile = \"ramp\"; speed = 0.5; t0 = 0.05; ramp_time = 0.2;",
                  ramp_speed, times, 6);
}

static void belt_piecewise_profile(void **state)
{
    (void)state;
    const double times[] = {0.05, 0.1, 0.15, 0.25, 0.3, 0.4};
    check_profile("piecewise", "profile = \"piecewise\"; times = [0.0, 0.1, 0.2, 0.3]; "
                  "speeds = [0.0, 0.3, 0.3, -0.2];", piecewise_speed, times, 6);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(sphere_on_belt),
        cmocka_unit_test(belt_ramp_profile),
        cmocka_unit_test(belt_piecewise_profile),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
