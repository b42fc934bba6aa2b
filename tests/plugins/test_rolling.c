/* Rolling resistance, verified against closed-form single-sphere results (2D scene, sphere
 * of radius R on the floor wall, Hertz + Tsuji normal, Coulomb friction that never slides).
 *
 * Sign conventions. The plane is x-y with y up; spin w is about +z. The floor's normal is +y,
 * so the contact point sits at -R y (R - delta, strictly: the lever arm the core uses). Its
 * velocity is v + w z x (-R y) = (v_x + w R) x, so rolling without slip towards +x means
 * w = -v_x / R < 0. Model A's torque -w_hat mu_r r* |F_n| is then +z (it opposes the spin);
 * r* = R at a wall. Friction F (x) at the contact point gives the torque +R F z. Hence, with
 * I = 2/5 m R^2 and a = -R dw/dt:
 *   m a = F,   I dw/dt = mu_r R m g + R F   =>   a = -(5/7) mu_r g,
 * and on an incline (gravity g (sin th, -cos th), downhill = +x) the sphere rests as long as
 * the torque that holds it, R m g sin th, fits under mu_r R m g cos th, i.e. tan th <= mu_r;
 * beyond it a = (5/7) g (sin th - mu_r cos th).
 */
#include "support.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define R 0.01      /* m */
#define G 9.81      /* m/s^2 */
#define MU 0.6      /* sliding friction: needs mu > (5/7) mu_r on the floor, > tan th on the
                     * incline; 0.6 leaves a wide margin for every case below */

/* one sphere touching the floor at x = 0 under gravity (gx, gy), spin w0 about z; rolling is
 * a slot text. 3D: the same scene with z added (gravity and spin keep their axes). */
static void open_sphere_dim(t_sim *t, int dim, double gx, double gy, const char *rolling,
                            double w0)
{
    char text[2048];
    int d3 = dim == 3;
    snprintf(text, sizeof text,
             "dimension = %d;\n"
             "gravity = [%#.17g, %#.17g%s];\n"
             "materials = ( { name = \"m\"; density = 2500.0; E = 1.0e7; nu = 0.25; } );\n"
             "contact = {\n"
             "  normal = { law = \"hertz\"; };\n"
             "  damping = { law = \"tsuji\"; e = 0.5; };\n"
             "  tangential = { law = \"coulomb\"; mu = %g; };\n"
             "  %s\n"
             "};\n"
             "walls = ( { name = \"floor\"; law = \"wall\"; point = [0.0, 0.0%s];"
             " normal = [0.0, 1.0%s]; } );\n"
             "particles = ( { generator = \"points\"; x = [0.0, %.17g%s]; r = [%.17g];"
             " w = [%s%#.17g]; } );\n"
             "time = { step = \"auto\"; fraction = 0.2; duration = 1.0; };\n",
             dim, gx, gy, d3 ? ", 0.0" : "", MU, rolling, d3 ? ", 0.0" : "",
             d3 ? ", 0.0" : "", R, d3 ? ", 0.0" : "", R, d3 ? "0.0, 0.0, " : "", w0);
    t_sim_open(t, text, NULL, 0);
}

static void open_sphere(t_sim *t, double gx, double gy, const char *rolling, double w0)
{
    open_sphere_dim(t, 2, gx, gy, rolling, w0);
}

static long steps_for(const gr_sim *sim, double t)
{
    return (long)floor(t / gr_sim_dt(sim) + 0.5);
}

static void run_for(gr_sim *sim, double t)
{
    gr_diag d = {0};
    if (gr_sim_step(sim, steps_for(sim, t), &d))
        fail_msg("step failed: %s", d.msg);
}

static double vx(const gr_sim *sim) { return gr_sim_field(sim, GR_FIELD_VELOCITY, 0)[0]; }
static double px(const gr_sim *sim) { return gr_sim_field(sim, GR_FIELD_POSITION, 0)[0]; }
static double wz(const gr_sim *sim) { return gr_sim_field(sim, GR_FIELD_OMEGA, 2)[0]; }

/* Let the sphere drop onto its equilibrium overlap and the bounce die out, then give it
 * the velocity v0 and the spin of rolling without slip about the actual lever arm
 * R - delta (the arm the core uses), so no slip transient starts the run. */
static void settle_and_launch(gr_sim *sim, double v0)
{
    run_for(sim, 0.2);
    double y = gr_sim_field(sim, GR_FIELD_POSITION, 1)[0];
    gr_sim_field_mut(sim, GR_FIELD_VELOCITY, 0)[0] = v0;
    gr_sim_field_mut(sim, GR_FIELD_VELOCITY, 1)[0] = 0.0;
    gr_sim_field_mut(sim, GR_FIELD_OMEGA, 2)[0] = -v0 / y;
}

/* Least-squares slope of v(t) over [t0, t1] from now, sampled every step: the undamped
 * tangential spring rings at a few ms period, and sparser samples would alias it into a
 * bias of the slope. */
static double fit_accel(gr_sim *sim, double t0, double t1)
{
    run_for(sim, t0);
    double st = 0, sv = 0, stt = 0, stv = 0, dt = gr_sim_dt(sim);
    long n = steps_for(sim, t1 - t0);
    gr_diag d = {0};
    for (long k = 0; k <= n; k++) {
        double t = t0 + (double)k * dt, v = vx(sim);
        st += t;
        sv += v;
        stt += t * t;
        stv += t * v;
        if (k < n && gr_sim_step(sim, 1, &d))
            fail_msg("step failed: %s", d.msg);
    }
    double m = (double)(n + 1);
    return (m * stv - st * sv) / (m * stt - st * st);
}

static void floor_deceleration(int dim)
{
    const double mu_r = 0.1, v0 = 0.5;
    t_sim t;
    open_sphere_dim(&t, dim, 0.0, -G, "rolling = { law = \"a\"; mu_r = 0.1; };", 0.0);
    settle_and_launch(t.sim, v0);
    /* v0 / a = 0.71 s to stop: fit well inside the rolling phase */
    double a = fit_accel(t.sim, 0.05, 0.45);
    /* 1%: the lever arm R - delta (delta/R ~ 3e-3 here) raises the deceleration by ~0.1%
     * over the textbook value, and the normal-force ripple averages out in the fit */
    char what[96];
    snprintf(what, sizeof what, "%dD model A deceleration on a level floor (m/s^2)", dim);
    t_close_rel(what, -a, 5.0 / 7.0 * mu_r * G, 0.01);
    t_sim_close(&t);
}

/* 2D, and 3D where the law first removes the twisting part (here none) of the spin */
static void floor_deceleration_model_a(void **state)
{
    (void)state;
    floor_deceleration(2);
    floor_deceleration(3);
}

static void floor_no_rolling_law_keeps_speed(void **state)
{
    (void)state;
    const double v0 = 0.5;
    t_sim t;
    open_sphere(&t, 0.0, -G, "", 0.0);
    settle_and_launch(t.sim, v0);
    run_for(t.sim, 1.0);
    /* 0.1% (the brief's bound): launched with the exact no-slip spin, the contact point
     * stands still, so friction never acts and nothing can dissipate (measured: exact).
     * Launched with w = -v/R instead, the slip delta/R v is taken up by the friction spring
     * and the speed drops by 0.16%: the test would see that. */
    t_close_rel("speed after 1 s without a rolling law (m/s)", vx(t.sim), v0, 1e-3);
    t_sim_close(&t);
}

/* The lever arm of the friction force is R - delta (the contact point), while the rolling
 * torque uses r* = R: on an incline near tan th = mu_r, where the rolling acceleration is a
 * small difference, that 0.3% shortening moves a by about 3%, so the prediction keeps it:
 *   a = g (arm sin th - mu_r R cos th) / (I / (m arm) + arm),   I / m = 2/5 R^2. */
static double incline_prediction(double th, double mu_r, double arm)
{
    return G * (arm * sin(th) - mu_r * R * cos(th)) / (0.4 * R * R / arm + arm);
}

typedef struct incline_run {
    double disp, acc, v, w, arm, dt;
} incline_run;

/* A sphere set on the floor at tan th = ratio * mu_r from rest; after 0.1 s for the drop
 * onto the floor to ring out, displacement and fitted acceleration over the next 0.4 s. */
static incline_run incline(const char *rolling, double mu_r, double ratio)
{
    double th = atan(ratio * mu_r);
    incline_run out;
    t_sim t;
    open_sphere(&t, G * sin(th), -G * cos(th), rolling, 0.0);
    run_for(t.sim, 0.1);
    double x0 = px(t.sim);
    out.arm = gr_sim_field(t.sim, GR_FIELD_POSITION, 1)[0];
    out.dt = gr_sim_dt(t.sim);
    out.acc = fit_accel(t.sim, 0.0, 0.4);
    out.disp = px(t.sim) - x0;
    out.v = vx(t.sim);
    out.w = wz(t.sim);
    print_message("%s tan th = %.1f mu_r: displacement %.4g m (%.3g R) over 0.4 s, "
                  "acceleration %.5g m/s^2 (rolling prediction %.5g), final v %.4g m/s, "
                  "w %.4g rad/s\n", rolling, ratio, out.disp, out.disp / R, out.acc,
                  incline_prediction(th, mu_r, out.arm), out.v, out.w);
    t_sim_close(&t);
    return out;
}

/* "At rest" means: no acceleration (|a| below 1% of the magnitude the rolling case has,
 * 0.14 m/s^2 here, so a hold that slowly gave way would fail) and a displacement over the
 * 0.4 s below 1e-3 R, except for model A's creep (below). "Rolls": the fitted acceleration
 * matches the rolling prediction within 0.5% (the normal force rings after the drop and the
 * tangential spring rings undamped; both average out in the per-step fit to ~2e-4). */
static void incline_rest_and_roll(void **state)
{
    (void)state;
    const double mu_r = 0.2;
    const double a_scale = 5.0 / 7.0 * G * cos(atan(1.1 * mu_r)) * 0.1 * mu_r;
    const char *laws[] = {"rolling = { law = \"a\"; mu_r = 0.2; clamp = true; };",
                          "rolling = { law = \"c\"; mu_r = 0.2; };"};
    for (int k = 0; k < 2; k++) {
        incline_run rest = incline(laws[k], mu_r, 0.9);
        incline_run roll = incline(laws[k], mu_r, 1.1);
        if (!(fabs(rest.acc) < 0.01 * a_scale))
            fail_msg("%s: accelerates at tan th = 0.9 mu_r (%g m/s^2)", laws[k], rest.acc);
        if (k == 0) {
            /* Clamped model A holds the sphere only up to a creep: the cap I |w| / dt is
             * taken at the half-step spin of velocity Verlet, so under a steady holding
             * torque T = arm m g sin th the spin settles at w = -dt T / I instead of 0, a
             * constant rolling speed proportional to dt (7e-4 m/s here, 0.03 R over the
             * window). Asserted to 2% so the artefact stays documented, not hidden. */
            double th = atan(0.9 * mu_r), m_over_i = 1.0 / (0.4 * R * R);
            double w_creep = -rest.dt * rest.arm * G * sin(th) * m_over_i;
            t_close_rel("model A creep spin at tan th = 0.9 mu_r (rad/s)", rest.w, w_creep,
                        0.02);
        } else if (!(fabs(rest.disp) < 1e-3 * R)) {
            fail_msg("%s: moved %g m at tan th = 0.9 mu_r", laws[k], rest.disp);
        }
        double th = atan(1.1 * mu_r);
        t_close_rel("rolling acceleration at tan th = 1.1 mu_r (m/s^2)", roll.acc,
                    incline_prediction(th, mu_r, roll.arm), 0.005);
    }
}

/* max |w| over [0.8, 1.0] s and the number of sign changes of w there */
static void rest_spin(int clamp, double w0, double *wmax, int *flips)
{
    char law[200];
    snprintf(law, sizeof law, "rolling = { law = \"a\"; mu_r = 0.1; clamp = %s; };",
             clamp ? "true" : "false");
    t_sim t;
    open_sphere(&t, 0.0, -G, law, w0);
    run_for(t.sim, 0.8);
    long n = steps_for(t.sim, 0.2);
    double prev = wz(t.sim);
    gr_diag d = {0};
    *wmax = fabs(prev);
    *flips = 0;
    for (long k = 0; k < n; k++) {
        if (gr_sim_step(t.sim, 1, &d))
            fail_msg("%s", d.msg);
        double w = wz(t.sim);
        *wmax = fmax(*wmax, fabs(w));
        *flips += (w > 0 && prev < 0) || (w < 0 && prev > 0);
        prev = w;
    }
    print_message("model A clamp = %d, initial spin %g rad/s: max |w| over [0.8, 1.0] s = "
                  "%.4g rad/s, %d sign changes in %ld steps, final v %.3g m/s\n", clamp, w0,
                  *wmax, *flips, n, vx(t.sim));
    t_sim_close(&t);
}

static void model_a_at_rest(void **state)
{
    (void)state;
    const double w0 = 1e-3;   /* rad/s: a tiny spin, R w0 = 1e-5 m/s at the rim */
    double wc, wr;
    int fc, fr;
    rest_spin(1, w0, &wc, &fc);
    rest_spin(0, w0, &wr, &fr);
    /* clamped: the spin is stopped, not reversed, so it reaches zero and stays (1e-12 rad/s
     * is 1e-9 of the initial spin: round-off, not motion) */
    if (!(wc < 1e-12))
        fail_msg("clamped model A: |w| = %g rad/s after 0.8 s (tolerance 1e-12)", wc);
    /* raw law: at rest the torque flips every step, so the spin keeps oscillating about zero
     * with an amplitude of the order of the initial spin (the friction spring takes part,
     * so it is not a flip every step); asserted so the difference stays visible: still
     * above 10% of w0 after 0.8 s, with at least 20 sign changes in the 0.2 s window */
    if (!(wr > 0.1 * w0 && fr >= 20))
        fail_msg("raw model A: expected a lasting oscillation (max |w| %g rad/s, %d flips)", wr,
                 fr);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(floor_deceleration_model_a),
        cmocka_unit_test(floor_no_rolling_law_keeps_speed),
        cmocka_unit_test(incline_rest_and_roll),
        cmocka_unit_test(model_a_at_rest),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
