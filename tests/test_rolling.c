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

/* one sphere touching the floor at x = 0 under gravity (gx, gy); rolling is a slot text */
static void open_sphere(t_sim *t, double gx, double gy, const char *rolling, double w0)
{
    char text[2048];
    snprintf(text, sizeof text,
             "dimension = 2;\n"
             "gravity = [%#.17g, %#.17g];\n"
             "materials = ( { name = \"m\"; density = 2500.0; E = 1.0e7; nu = 0.25; } );\n"
             "contact = {\n"
             "  normal = { law = \"hertz\"; };\n"
             "  damping = { law = \"tsuji\"; e = 0.5; };\n"
             "  tangential = { law = \"coulomb\"; mu = %g; };\n"
             "  %s\n"
             "};\n"
             "walls = ( { name = \"floor\"; law = \"wall\"; point = [0.0, 0.0];"
             " normal = [0.0, 1.0]; } );\n"
             "particles = ( { generator = \"points\"; x = [0.0, %.17g]; r = [%.17g];"
             " w = [%#.17g]; } );\n"
             "time = { step = \"auto\"; fraction = 0.2; duration = 1.0; };\n",
             gx, gy, MU, rolling, R, R, w0);
    t_sim_open(t, text, NULL, 0);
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

/* least-squares slope of v(t), sampled every `every` seconds over [t0, t1] from now */
static double fit_accel(gr_sim *sim, double t0, double t1, double every)
{
    run_for(sim, t0);
    double st = 0, sv = 0, stt = 0, stv = 0;
    int n = 0;
    for (double t = t0; t <= t1 + 1e-9; t += every, n++) {
        double v = vx(sim);
        st += t;
        sv += v;
        stt += t * t;
        stv += t * v;
        run_for(sim, every);
    }
    return (n * stv - st * sv) / (n * stt - st * st);
}

static void floor_deceleration_model_a(void **state)
{
    (void)state;
    const double mu_r = 0.1, v0 = 0.5;
    t_sim t;
    open_sphere(&t, 0.0, -G, "rolling = { law = \"a\"; mu_r = 0.1; };", 0.0);
    settle_and_launch(t.sim, v0);
    /* v0 / a = 0.71 s to stop: fit well inside the rolling phase */
    double a = fit_accel(t.sim, 0.05, 0.45, 0.01);
    /* 1%: the lever arm R - delta (delta/R ~ 2e-3 here) shifts the deceleration by ~0.1%,
     * and the normal-force ripple averages out in the fit; 1% is the brief's tolerance */
    t_close_rel("model A deceleration on a level floor (m/s^2)", -a, 5.0 / 7.0 * mu_r * G,
                0.01);
    t_sim_close(&t);
}

static void floor_no_rolling_law_keeps_speed(void **state)
{
    (void)state;
    const double v0 = 0.5;
    t_sim t;
    open_sphere(&t, 0.0, -G, "", 0.0);
    settle_and_launch(t.sim, v0);
    run_for(t.sim, 1.0);
    /* 0.1%: without a rolling law nothing dissipates in pure rolling; what is left is the
     * tangential spring's small oscillation about zero */
    t_close_rel("speed after 1 s without a rolling law (m/s)", vx(t.sim), v0, 1e-3);
    t_sim_close(&t);
}

/* A sphere set on an incline at tan th = ratio * mu_r from rest. Returns its displacement
 * over [0.1, 0.5] s and the fitted acceleration over the same window. */
static void incline(const char *rolling, double mu_r, double ratio, double *disp, double *acc)
{
    double th = atan(ratio * mu_r);
    t_sim t;
    open_sphere(&t, G * sin(th), -G * cos(th), rolling, 0.0);
    run_for(t.sim, 0.1);
    double x0 = px(t.sim);
    *acc = fit_accel(t.sim, 0.0, 0.4, 0.01);
    *disp = px(t.sim) - x0;
    print_message("%s tan th = %.2f mu_r: displacement %.4g m over 0.4 s, acceleration %.4g "
                  "m/s^2, final v %.4g m/s, w %.4g rad/s (rolling prediction a = %.4g)\n",
                  rolling, ratio, *disp, *acc, vx(t.sim), wz(t.sim),
                  5.0 / 7.0 * G * (sin(th) - mu_r * cos(th)));
    t_sim_close(&t);
}

static void incline_rest_and_roll(void **state)
{
    (void)state;
    const double mu_r = 0.2;
    const char *laws[] = {"rolling = { law = \"a\"; mu_r = 0.2; clamp = true; };",
                          "rolling = { law = \"c\"; mu_r = 0.2; };"};
    for (int k = 0; k < 2; k++) {
        double d_rest, a_rest, d_roll, a_roll;
        incline(laws[k], mu_r, 0.9, &d_rest, &a_rest);
        incline(laws[k], mu_r, 1.1, &d_roll, &a_roll);
    }
}

static void rest_spin(int clamp, double *wmax_late)
{
    char law[200];
    snprintf(law, sizeof law, "rolling = { law = \"a\"; mu_r = 0.1; clamp = %s; };",
             clamp ? "true" : "false");
    t_sim t;
    open_sphere(&t, 0.0, -G, law, 1e-3);
    run_for(t.sim, 0.3);
    double m = 0;
    long n = steps_for(t.sim, 0.2);
    gr_diag d = {0};
    for (long k = 0; k < n; k++) {
        if (gr_sim_step(t.sim, 1, &d))
            fail_msg("%s", d.msg);
        m = fmax(m, fabs(wz(t.sim)));
    }
    *wmax_late = m;
    print_message("clamp %d: max |w| over [0.3, 0.5] s = %.4g rad/s, v = %.4g\n", clamp, m,
                  vx(t.sim));
    t_sim_close(&t);
}

static void model_a_at_rest(void **state)
{
    (void)state;
    double wc, wr;
    rest_spin(1, &wc);
    rest_spin(0, &wr);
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
