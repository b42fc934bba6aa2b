/* The tsuji damping law keeps its promise: the measured coefficient of restitution equals
 * the requested e, whatever the impact speed, for Hertz and for linear springs, between two
 * spheres and against a wall.
 *
 * e is measured as (outgoing relative normal speed) / (incoming), read once the grains have
 * parted: with the no-tension clamp the force is zero from the instant it first reaches zero
 * on the way out, so the outgoing speed is constant from then on.
 *
 * Tolerance: the law solves its damping constant to ~1e-10 (see plugins/damping/tsuji.c);
 * what is left is the time step, and it is first order: velocity Verlet hands the dashpot
 * the half-step velocity v(t + dt/2) together with the positions at t + dt. Measured with
 * 1000 steps per contact and the contact starting mid-step, Hertz: -1.1e-3 (e = 0.2),
 * -2.3e-4 (0.5), -7.9e-6 (0.9); linear: -1.3e-3, -2.4e-4, -5.9e-6; the same at 0.1 and
 * 5 m/s and between pairs and walls, because the scaled collision is the same. With 4000
 * steps the Hertz errors are 4x smaller (hertz_converges asserts the shrinking), so they
 * are the step's, not the law's. Where the contact starts inside its first step matters
 * too: starting exactly on a step moved the Hertz error to -6.7e-4 and the linear one to
 * between -3.6e-3 and +1.0e-3 (linear + tsuji has a force jump alpha sqrt(m* k) |vn| at
 * delta = 0). So TOL_HERTZ is 3e-3 and TOL_LINEAR the brief's 1 %, about 3x the worst.
 * Both still fail for a law that ignores its exponent (the closed-form Tsuji alpha gives
 * 0.55 for e = 0.5 once the clamp acts: +10 %) or a speed-dependent e (with a constant
 * dashpot and Hertz, 1 - e grows as v^{1/5}: 2.2x over the factor 50 in speed used here).
 * With 50 steps per contact, a coarse production step, the errors measured 0.5 % (Hertz,
 * e = 0.2) and 2 % (linear). */
#include "t_scene.h"

#include <string.h>

#define TOL_HERTZ 3e-3
#define TOL_LINEAR 1e-2
#define STEPS_PER_CONTACT 1000.0

static const t_material glass = {"glass", 2500.0, 7.0e10, 0.22};

typedef enum law { HERTZ, LINEAR } law;

#define K_LINEAR 2.0e5   /* N/m, for the linear runs */

/* the elastic contact time, to size the step (damping lengthens it by < 2x) */
static double elastic_time(law l, double mstar, double rstar, double estar, double v)
{
    if (l == LINEAR)
        return M_PI * sqrt(mstar / K_LINEAR);
    return t_hertz_duration(mstar, rstar, estar, v);
}

static void sb_chain(sbuf *b, law l, double e)
{
    if (l == LINEAR)
        sb_add(b, "contact = { normal = { law = \"linear\"; k_n = %.17e; }; ", K_LINEAR);
    else
        sb_add(b, "contact = { normal = { law = \"hertz\"; }; ");
    sb_add(b, "damping = { law = \"tsuji\"; e = %.17e; }; };\n", e);
}

/* outgoing / incoming relative normal speed, stepping until the gap has opened again */
static double bounce(gr_sim *sim, int wall, long max_steps)
{
    int dim = gr_sim_dim(sim), up = dim - 1;
    const double *r = gr_sim_field(sim, GR_FIELD_RADIUS, 0);
    const double *x = gr_sim_field(sim, GR_FIELD_POSITION, wall ? up : 0);
    const double *v = gr_sim_field(sim, GR_FIELD_VELOCITY, wall ? up : 0);
    double v_in = wall ? -v[0] : v[0] - v[1];
    int touched = 0;
    for (long k = 0; k < max_steps; k++) {
        t_step(sim, 1);
        double gap = wall ? x[0] - r[0] : x[1] - x[0] - r[0] - r[1];
        touched |= gap < 0;
        if (touched && gap >= 0)
            return (wall ? v[0] : v[1] - v[0]) / v_in;
    }
    fail_msg("the grains did not part within %ld steps", max_steps);
    return NAN;
}

static const char *law_name(law l) { return l == LINEAR ? "linear" : "hertz"; }

static double tolerance(law l) { return l == LINEAR ? TOL_LINEAR : TOL_HERTZ; }

/* two equal spheres along x, relative approach speed v, steps steps per elastic contact;
 * returns the measured restitution */
static double pair_run(int dim, law l, double e, double v, double steps)
{
    double r = 0.005, m = t_mass(&glass, r);
    double mstar = 0.5 * m, rstar = 0.5 * r, estar = 0.5 / t_compliance(&glass);
    double dt = elastic_time(l, mstar, rstar, estar, v) / steps;
    double gap0 = 10.5 * v * dt;   /* the contact starts inside a step, not on one */
    double x[6] = {0}, vel[6] = {0}, rr[2] = {r, r};
    x[0] = -(r + 0.5 * gap0);
    x[dim] = r + 0.5 * gap0;
    vel[0] = 0.5 * v;
    vel[dim] = -0.5 * v;
    sbuf b = {0};
    sb_add(&b, "dimension = %d;\n", dim);
    sb_materials(&b, &glass, 1);
    sb_chain(&b, l, e);
    sb_add(&b, "particles = ( { generator = \"points\"; ");
    sb_list(&b, "x", x, 2 * (size_t)dim);
    sb_list(&b, "r", rr, 2);
    sb_list(&b, "v", vel, 2 * (size_t)dim);
    sb_add(&b, "} );\ntime = { step = %.17e; };\n", dt);
    t_sim t;
    t_sim_open(&t, b.s, NULL, 0);
    free(b.s);
    double got = bounce(t.sim, 0, 20 * (long)steps);
    t_sim_close(&t);
    return got;
}

static void pair_case(int dim, law l, double e, double v)
{
    double got = pair_run(dim, l, e, v, STEPS_PER_CONTACT);
    char what[160];
    snprintf(what, sizeof what, "%dD pair, %s + tsuji, v = %g m/s: restitution", dim,
             law_name(l), v);
    t_close_rel(what, got, e, tolerance(l));
}

/* one sphere onto the plane y = 0 / z = 0 of a wall of the same glass */
static void wall_case(int dim, law l, double e, double v)
{
    double r = 0.005, m = t_mass(&glass, r);
    double estar = 0.5 / t_compliance(&glass);
    double dt = elastic_time(l, m, r, estar, v) / STEPS_PER_CONTACT;
    double x[3] = {0}, vel[3] = {0};
    x[dim - 1] = r + 10.5 * v * dt;
    vel[dim - 1] = -v;
    sbuf b = {0};
    sb_add(&b, "dimension = %d;\n", dim);
    sb_materials(&b, &glass, 1);
    sb_chain(&b, l, e);
    sb_add(&b, "walls = ( { name = \"floor\"; law = \"wall\"; point = %s; normal = %s; } );\n",
           t_origin(dim), t_up(dim));
    sb_add(&b, "particles = ( { generator = \"points\"; ");
    sb_list(&b, "x", x, (size_t)dim);
    sb_list(&b, "r", &r, 1);
    sb_list(&b, "v", vel, (size_t)dim);
    sb_add(&b, "} );\ntime = { step = %.17e; };\n", dt);
    t_sim t;
    t_sim_open(&t, b.s, NULL, 0);
    free(b.s);
    double got = bounce(t.sim, 1, 20 * (long)STEPS_PER_CONTACT);
    char what[160];
    snprintf(what, sizeof what, "%dD wall, %s + tsuji, v = %g m/s: restitution", dim,
             law_name(l), v);
    t_close_rel(what, got, e, tolerance(l));
    t_sim_close(&t);
}

static const double es[] = {0.2, 0.5, 0.9};
static const double speeds[] = {0.1, 5.0};   /* a factor 50: Hertz's stiffness grows ~2x */

static void hertz_pairs(void **state)
{
    (void)state;
    for (int i = 0; i < 3; i++)
        for (int k = 0; k < 2; k++) {
            pair_case(3, HERTZ, es[i], speeds[k]);
            pair_case(2, HERTZ, es[i], speeds[k]);
        }
}

static void linear_pairs(void **state)
{
    (void)state;
    for (int i = 0; i < 3; i++)
        for (int k = 0; k < 2; k++)
            pair_case(3, LINEAR, es[i], speeds[k]);
}

static void hertz_wall(void **state)
{
    (void)state;
    for (int i = 0; i < 3; i++)
        for (int k = 0; k < 2; k++) {
            wall_case(3, HERTZ, es[i], speeds[k]);
            wall_case(2, HERTZ, es[i], speeds[k]);
        }
}

static void linear_wall(void **state)
{
    (void)state;
    for (int i = 0; i < 3; i++)
        wall_case(3, LINEAR, es[i], 1.0);
}

/* The error above is the time step's: four times more steps shrink it at least twice
 * (measured: 4.1x at e = 0.2 and 0.5, 4.6x at 0.9: first order). A law whose alpha were wrong
 * would leave an offset that no step removes. */
static void hertz_converges(void **state)
{
    (void)state;
    for (int i = 0; i < 3; i++) {
        double coarse = fabs(pair_run(3, HERTZ, es[i], 1.0, STEPS_PER_CONTACT) / es[i] - 1);
        double fine = fabs(pair_run(3, HERTZ, es[i], 1.0, 4 * STEPS_PER_CONTACT) / es[i] - 1);
        print_message("e = %g: |rel. error| %.3g with %g steps per contact, %.3g with %g "
                      "(ratio %.3g)\n", es[i], coarse, STEPS_PER_CONTACT, fine,
                      4 * STEPS_PER_CONTACT, coarse / fine);
        if (!(fine < 0.5 * coarse))
            fail_msg("e = %g: the error does not shrink with the step (%.3g -> %.3g)", es[i],
                     coarse, fine);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(hertz_pairs),
        cmocka_unit_test(linear_pairs),
        cmocka_unit_test(hertz_wall),
        cmocka_unit_test(linear_wall),
        cmocka_unit_test(hertz_converges),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
