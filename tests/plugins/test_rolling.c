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
            /* Clamped model A holds the sphere only up to a creep: the cap I |w| / (z dt)
             * (z = 2, the bound for a sphere near one wall: no neighbours, two per wall) is
             * taken at the half-step spin of velocity Verlet, so under a steady holding
             * torque T = arm m g sin th the spin settles at w = -z dt T / I instead of 0, a
             * constant rolling speed proportional to dt (1.5e-3 m/s here, 0.06 R over the
             * window). Asserted to 2% so the artefact stays documented, not hidden. */
            double th = atan(0.9 * mu_r), m_over_i = 1.0 / (0.4 * R * R), z = 2;
            double w_creep = -z * rest.dt * rest.arm * G * sin(th) * m_over_i;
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

/* ---- model A's clamp in a dense patch ------------------------------------------------- */

/* A central sphere touching k others (2D: a row (2), a square (4), a hexagon (6); 3D: the
 * 12 of a face-centred cubic shell), all overlapping by 1e-3 of their radius, no gravity, no
 * friction: the only torques are model A's. Every sphere starts with a spin; the clamped
 * torques alone must never add rotational energy (sum I w^2), whatever k is (the proof is
 * at the head of plugins/rolling/a.c), and they stop the relative rolling. The clamp that capped each
 * contact at ieff |w| / dt gave the centre k/2 of its own spin per step: it overshot for
 * k > 2 and grew for k > 4. */
static double spin_energy(const gr_sim *sim)
{
    const double *m = gr_sim_field(sim, GR_FIELD_MASS, 0), *r = gr_sim_field(sim, GR_FIELD_RADIUS, 0);
    int d3 = gr_sim_dim(sim) == 3;
    double e = 0;
    for (size_t i = 0; i < gr_sim_count(sim); i++)
        for (int a = d3 ? 0 : 2; a < 3; a++) {
            double w = gr_sim_field(sim, GR_FIELD_OMEGA, a)[i];
            e += 0.4 * m[i] * r[i] * r[i] * w * w;
        }
    return e;
}

/* The largest relative rolling left between touching spheres: w_i - w_j less its part
 * along the contact normal (the twist, which model A does not resist). */
static double relative_roll(const gr_sim *sim)
{
    const double *r = gr_sim_field(sim, GR_FIELD_RADIUS, 0);
    int dim = gr_sim_dim(sim);
    double worst = 0;
    for (size_t i = 0; i < gr_sim_count(sim); i++)
        for (size_t j = i + 1; j < gr_sim_count(sim); j++) {
            double n[3] = {0}, w[3] = {0}, d2 = 0;
            for (int a = 0; a < dim; a++) {
                n[a] = gr_sim_field(sim, GR_FIELD_POSITION, a)[i] -
                       gr_sim_field(sim, GR_FIELD_POSITION, a)[j];
                d2 += n[a] * n[a];
            }
            if (d2 >= (r[i] + r[j]) * (r[i] + r[j]))
                continue;
            double wn = 0;
            for (int a = dim == 3 ? 0 : 2; a < 3; a++) {
                w[a] = gr_sim_field(sim, GR_FIELD_OMEGA, a)[i] -
                       gr_sim_field(sim, GR_FIELD_OMEGA, a)[j];
                wn += w[a] * n[a] / sqrt(d2);
            }
            double roll2 = 0;
            for (int a = 0; a < 3; a++) {
                double c = w[a] - wn * n[a] / sqrt(d2);
                roll2 += c * c;
            }
            worst = fmax(worst, sqrt(roll2));
        }
    return worst;
}

static void patch_spin(int k)
{
    int dim = k == 12 ? 3 : 2;
    double pts[13][3] = {{0}};
    int n = 1;
    const double dist = 2 * R * (1 - 1e-3);
    if (k == 12) {   /* the cuboctahedron: (+-1, +-1, 0) and its permutations, / sqrt 2 */
        for (int a = 0; a < 3; a++)
            for (int s1 = -1; s1 <= 1; s1 += 2)
                for (int s2 = -1; s2 <= 1; s2 += 2) {
                    pts[n][a] = s1 * dist / sqrt(2.0);
                    pts[n][(a + 1) % 3] = s2 * dist / sqrt(2.0);
                    n++;
                }
    } else {
        for (int q = 0; q < k; q++, n++) {
            pts[n][0] = dist * cos(2 * M_PI * q / k);
            pts[n][1] = dist * sin(2 * M_PI * q / k);
        }
    }
    char x[2048] = "", r[512] = "", w[1024] = "", buf[160];
    for (int q = 0; q < n; q++) {
        for (int a = 0; a < dim; a++) {
            snprintf(buf, sizeof buf, "%s%.17e", q || a ? ", " : "", pts[q][a]);
            strcat(x, buf);
        }
        snprintf(buf, sizeof buf, "%s%.17e", q ? ", " : "", R);
        strcat(r, buf);
        /* spins up to 1e-4 rad/s, varied signs: small enough that the cap binds (the raw
         * torque would stop 6e-4 rad/s in one step), where the old clamp amplified */
        for (int a = 0; a < (dim == 3 ? 3 : 1); a++) {
            snprintf(buf, sizeof buf, "%s%.3e", q || a ? ", " : "",
                     ((q * 7 + a * 3) % 5 - 2) * 0.5e-4);
            strcat(w, buf);
        }
    }
    char *text = malloc(8192);
    assert_non_null(text);
    snprintf(text, 8192,
             "dimension = %d;\nmaterials = ( { name = \"m\"; density = 2500.0; E = 1.0e7; "
             "nu = 0.25; } );\ncontact = { normal = { law = \"hertz\"; };\n"
             "  rolling = { law = \"a\"; mu_r = 0.3; clamp = true; }; };\n"
             "particles = ( { generator = \"points\"; x = [%s]; r = [%s]; w = [%s]; } );\n"
             "time = { step = 2.0e-6; duration = 1.0; };\n", dim, x, r, w);
    t_sim t;
    t_sim_open(&t, text, NULL, 0);
    free(text);
    double e0 = spin_energy(t.sim), prev = e0, worst = 0;
    gr_diag d = {0};
    int steps = dim == 3 ? 6000 : 2000;   /* the 3D centre shares its cap among 12+ */
    for (int q = 0; q < steps; q++) {
        if (gr_sim_step(t.sim, 1, &d))
            fail_msg("%s", d.msg);
        double e = spin_energy(t.sim);
        worst = fmax(worst, (e - prev) / e0);
        prev = e;
    }
    print_message("model A clamp, %d neighbours (%dD): spin energy %.3g -> %.3g J in %d steps, "
                  "largest rise %.3g of the start\n", k, dim, e0, prev, steps, worst);
    /* round-off only: the energy is a sum of 13 terms each known to ~1e-16 of itself */
    if (!(worst <= 1e-12))
        fail_msg("%d neighbours: the clamped torques added rotational energy (%.3g of the "
                 "start in one step)", k, worst);
    /* They stop the relative rolling of every touching pair (a twist about the normal, in
     * 3D, is no rolling and stays): to 1e-6 of the spins' scale, 1e-4 rad/s. */
    double roll = relative_roll(t.sim);
    print_message("  largest relative rolling between touching spheres at the end %.3g rad/s\n",
                  roll);
    if (!(roll < 1e-6 * 1e-4))
        fail_msg("%d neighbours: relative rolling %.3g rad/s left after %d steps", k, roll,
                 steps);
    t_sim_close(&t);
}

static void model_a_dense_patch(void **state)
{
    (void)state;
    const int ks[] = {2, 4, 6, 12};
    for (int q = 0; q < 4; q++)
        patch_spin(ks[q]);
}

/* ---- model C's stiffness ---------------------------------------------------------------- */

/* k_r = 2.25 k_n mu_r^2 r*^2 with k_n the secant normal stiffness F_n / delta, as LIGGGHTS's
 * epsd (its Hertz k_n = 4/3 E* sqrt(R* delta)): one contact of one step, damping off, so the
 * torque is the spring's first increment -k_r w dt. The batch gives the tangent kn = dF/ddelta
 * = 2 E* sqrt(R* delta) (Hertz, p = 1.5); the old code took it for k_n, 1.5 times stiffer.
 * Tolerance 1e-12: one product of doubles. */
static void model_c_stiffness(void **state)
{
    (void)state;
    gr_diag d = {0};
    gr_registry *reg;
    assert_int_equal(gr_registry_open(NULL, &reg, &d), GR_OK);
    const gr_plugin *c = gr_registry_find(reg, GR_KIND_ROLLING, "c", NULL);
    assert_non_null(c);
    gr_params ctx = {.dim = 2, .normal_exponent = 1.5};
    gr_instance *in;
    if (gr_plugin_instantiate(c, "mu_r = 0.3; damping = 0.0;", &ctx, &in, &d))
        fail_msg("%s", d.msg);
    const double Es = 5e6, rs = 0.005, delta = 1e-5, w = 0.2, dt = 1e-6;
    double a = Es * sqrt(rs * delta);
    double fn = 4.0 / 3.0 * a * delta, kn = 2.0 * a, ie = 1e-9, mz = 0, state3[4] = {0};
    double nx = 1, ny = 0, wz = w;
    int32_t i = 0, j = 1, z = 1;
    double zero = 0;
    gr_contact_batch b = {.n = 1, .dim = 2, .dt = dt, .i = &i, .j = &j, .nrm = {&nx, &ny, NULL},
                          .delta = &delta, .vn = &zero, .wr = {NULL, NULL, &wz}, .reff = &rs,
                          .meff = &zero, .ieff = &ie, .state = state3,
                          .state_stride = sizeof state3, .fn = &fn, .kn = &kn,
                          .mr = {NULL, NULL, &mz}, .zi = &z, .zj = &z};
    assert_int_equal(c->compute(gr_instance_self(in), &b, &d), GR_OK);
    double ks = 4.0 / 3.0 * a, kr = 2.25 * ks * 0.3 * 0.3 * rs * rs;
    t_close_rel("model C spring torque after one step (N m)", mz, -kr * w * dt, 1e-12);
    gr_instance_destroy(in);
    gr_registry_close(reg);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(floor_deceleration_model_a),
        cmocka_unit_test(floor_no_rolling_law_keeps_speed),
        cmocka_unit_test(incline_rest_and_roll),
        cmocka_unit_test(model_a_at_rest),
        cmocka_unit_test(model_a_dense_patch),
        cmocka_unit_test(model_c_stiffness),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
