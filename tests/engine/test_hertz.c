/* Elastic Hertz impacts against their closed forms (Chung & Ooi 2011, tests 1 and 2):
 * two spheres head-on and a sphere on a rigid wall, no damping, no friction, no gravity.
 *
 * For F = (4/3) E* sqrt(R*) delta^{3/2} and approach speed v the energy balance gives
 *     delta_max = (15 m* v^2 / (16 E* sqrt(R*)))^{2/5}
 * and the contact lasts
 *     t_c = 2 (delta_max / v) int_0^1 dx / sqrt(1 - x^{5/2})
 *         = (delta_max / v) (4/5) B(2/5, 1/2) = 2.9432 delta_max / v,
 * which is the familiar 2.868 (m*^2 / (R* E*^2 v))^{1/5}; the exact constant is used here so
 * that the tolerance measures the simulation, not a rounded coefficient.
 *
 * Measurement: one step at a time, the gap (distance between surfaces) is read from the
 * positions. The instants it crosses zero are interpolated linearly between steps: before
 * the contact the motion is uniform and at the exit the force ~ delta^{3/2} has vanished, so
 * the interpolation error is far below a step. The step is t_c / 2000, so velocity Verlet's
 * global error, O((dt / t_c)^2), is ~ 1e-7 (measured: 1.2e-7 on delta_max and t_c, the same
 * in every case because the scaled problem is the same) and the sampled maximum of delta
 * misses the true peak by ~ (pi / 2000)^2 / 8 ~ 3e-7. The brief asks for 1 %; TOL (1e-5)
 * keeps a factor ~50 over the expected error and fails on any wrong factor (E*, R*, m*,
 * the 4/3, a contact that starts or ends one step late: 1 / 2000 = 5e-4). */
#include "t_scene.h"

#include <string.h>

#define TOL 1e-5
#define STEPS_PER_CONTACT 2000.0

/* Chung & Ooi (2011) test 1 (alumina, cast iron) and test 2 (aluminium alloy) */
static const t_material alumina = {"alumina", 4000.0, 3.8e11, 0.23};
static const t_material cast_iron = {"iron", 7000.0, 1.0e11, 0.25};
static const t_material al_alloy = {"al", 2700.0, 7.0e10, 0.33};

typedef struct analytic {
    double delta_max, t_c;
} analytic;

static analytic hertz_analytic(double mstar, double rstar, double estar, double v)
{
    analytic a = {t_hertz_delta_max(mstar, rstar, estar, v),
                  t_hertz_duration(mstar, rstar, estar, v)};
    return a;
}

/* ---- stepping and watching the gap ---- */
typedef double (*gap_fn)(const gr_sim *sim);

static double pair_gap(const gr_sim *sim)
{
    int dim = gr_sim_dim(sim);
    const double *r = gr_sim_field(sim, GR_FIELD_RADIUS, 0);
    double d2 = 0;
    for (int a = 0; a < dim; a++) {
        const double *x = gr_sim_field(sim, GR_FIELD_POSITION, a);
        d2 += (x[0] - x[1]) * (x[0] - x[1]);
    }
    return sqrt(d2) - r[0] - r[1];
}

/* the wall is the plane z = 0 (y = 0 in 2D) */
static double wall_gap(const gr_sim *sim)
{
    int up = gr_sim_dim(sim) - 1;
    return gr_sim_field(sim, GR_FIELD_POSITION, up)[0] - gr_sim_field(sim, GR_FIELD_RADIUS, 0)[0];
}

typedef struct measured {
    double t_in, t_out, delta_max;
    int contact_steps;
} measured;

/* Step until the gap has closed and opened again; at most max_steps. */
static measured watch_impact(gr_sim *sim, gap_fn gap, long max_steps)
{
    measured m = {NAN, NAN, 0.0, 0};
    double g_prev = gap(sim), t_prev = gr_sim_time(sim);
    assert_true(g_prev > 0);
    for (long k = 0; k < max_steps; k++) {
        t_step(sim, 1);
        double g = gap(sim), t = gr_sim_time(sim);
        if (g < 0) {
            m.contact_steps++;
            m.delta_max = fmax(m.delta_max, -g);
        }
        if (g_prev >= 0 && g < 0 && isnan(m.t_in))
            m.t_in = t_prev + (t - t_prev) * g_prev / (g_prev - g);
        if (g_prev < 0 && g >= 0) {
            m.t_out = t_prev + (t - t_prev) * g_prev / (g_prev - g);
            return m;
        }
        g_prev = g;
        t_prev = t;
    }
    fail_msg("the impact did not end within %ld steps", max_steps);
    return m;
}

static void check_impact(const char *what, const measured *m, const analytic *a)
{
    char name[160];
    print_message("%s: %d steps in contact\n", what, m->contact_steps);
    /* what is a short literal; the precision keeps -Wformat-truncation (at -O3) quiet */
    snprintf(name, sizeof name, "%.120s: peak overlap (m)", what);
    t_close_rel(name, m->delta_max, a->delta_max, TOL);
    snprintf(name, sizeof name, "%.120s: contact duration (s)", what);
    t_close_rel(name, m->t_out - m->t_in, a->t_c, TOL);
}

/* Two spheres (radii r1, r2, materials m1, m2) approaching along x at relative speed v. */
static void pair_impact(int dim, const t_material *m1, double r1, const t_material *m2, double r2,
                        double v)
{
    double m_1 = t_mass(m1, r1), m_2 = t_mass(m2, r2);
    double mstar = m_1 * m_2 / (m_1 + m_2), rstar = r1 * r2 / (r1 + r2);
    double estar = 1.0 / (t_compliance(m1) + t_compliance(m2));
    analytic a = hertz_analytic(mstar, rstar, estar, v);
    double dt = a.t_c / STEPS_PER_CONTACT;
    double gap0 = 20 * v * dt;   /* contact starts after ~20 steps */
    /* centre of mass at rest at the origin */
    double x[6] = {0}, vel[6] = {0}, r[2] = {r1, r2};
    x[0] = -(r1 + 0.5 * gap0);
    x[dim] = r2 + 0.5 * gap0;
    vel[0] = v * m_2 / (m_1 + m_2);
    vel[dim] = -v * m_1 / (m_1 + m_2);
    sbuf b = {0};
    sb_add(&b, "dimension = %d;\n", dim);
    t_material mats[2] = {*m1, *m2};
    sb_materials(&b, mats, m1 == m2 ? 1 : 2);
    sb_add(&b, "contact = { normal = { law = \"hertz\"; }; };\n");
    sb_add(&b, "particles = ( { generator = \"points\"; material = \"%s\"; ", m1->name);
    sb_list(&b, "x", x, dim);
    sb_list(&b, "r", r, 1);
    sb_list(&b, "v", vel, dim);
    sb_add(&b, "}, { generator = \"points\"; material = \"%s\"; ", m2->name);
    sb_list(&b, "x", x + dim, dim);
    sb_list(&b, "r", r + 1, 1);
    sb_list(&b, "v", vel + dim, dim);
    sb_add(&b, "} );\ntime = { step = %.17e; };\n", dt);
    t_sim t;
    t_sim_open(&t, b.s, NULL, 0);
    free(b.s);
    assert_false(gr_sim_has_field(t.sim, GR_FIELD_OMEGA));   /* no tangential law: no spin */
    measured m = watch_impact(t.sim, pair_gap, 10 * (long)STEPS_PER_CONTACT);
    char what[160];
    snprintf(what, sizeof what, "%dD %s r=%g / %s r=%g, v=%g m/s", dim, m1->name, r1, m2->name,
             r2, v);
    check_impact(what, &m, &a);
    /* no damping: the relative speed comes back whole (Verlet conserves energy to O(dt^2)) */
    const double *vx = gr_sim_field(t.sim, GR_FIELD_VELOCITY, 0);
    char name[200];
    snprintf(name, sizeof name, "%s: rebound speed (m/s)", what);
    t_close_rel(name, vx[1] - vx[0], v, TOL);
    t_sim_close(&t);
}

static void pair_equal_3d(void **state)
{
    (void)state;
    const double speeds[] = {0.2, 2.0, 20.0};   /* relative approach speeds */
    for (int k = 0; k < 3; k++)
        pair_impact(3, &alumina, 0.01, &alumina, 0.01, speeds[k]);
}

/* 2D scenes keep spheres (m = 4/3 pi rho r^3), so the same closed forms hold */
static void pair_equal_2d(void **state)
{
    (void)state;
    const double speeds[] = {0.2, 2.0, 20.0};
    for (int k = 0; k < 3; k++)
        pair_impact(2, &cast_iron, 0.01, &cast_iron, 0.01, speeds[k]);
}

/* unequal radii and materials: checks R*, m* and the E* table between two materials */
static void pair_unequal_3d(void **state)
{
    (void)state;
    const double speeds[] = {0.5, 5.0, 10.0};
    for (int k = 0; k < 3; k++)
        pair_impact(3, &alumina, 0.01, &cast_iron, 0.004, speeds[k]);
}

/* the same in 2D, whose pair geometry gathers the materials only in a scene of several
 * (src/engine/pairs.c, pair_materials): with the gather left out both grains read as
 * alumina, and the peak overlap came out 29 % short */
static void pair_unequal_2d(void **state)
{
    (void)state;
    const double speeds[] = {0.5, 5.0, 10.0};
    for (int k = 0; k < 3; k++)
        pair_impact(2, &alumina, 0.01, &cast_iron, 0.004, speeds[k]);
}

/* A sphere dropping (no gravity) onto the plane z = 0 at speed v. The wall's material has
 * a modulus 1e15 times the sphere's, so E* = E / (1 - nu^2) to 1e-15: a rigid wall. */
static void wall_impact(int dim, const t_material *m1, double r, double v)
{
    t_material rigid = {"rigid", 1000.0, m1->E * 1e15, m1->nu};
    double mstar = t_mass(m1, r), estar = 1.0 / t_compliance(m1);
    analytic a = hertz_analytic(mstar, r, estar, v);
    double dt = a.t_c / STEPS_PER_CONTACT;
    double x[3] = {0}, vel[3] = {0};
    x[dim - 1] = r + 20 * v * dt;
    vel[dim - 1] = -v;
    sbuf b = {0};
    sb_add(&b, "dimension = %d;\n", dim);
    t_material mats[2] = {*m1, rigid};
    sb_materials(&b, mats, 2);
    sb_add(&b, "contact = { normal = { law = \"hertz\"; }; };\n");
    sb_add(&b, "walls = ( { name = \"floor\"; law = \"wall\"; material = \"rigid\"; "
               "point = %s; normal = %s; } );\n",
           t_origin(dim), t_up(dim));
    sb_add(&b, "particles = ( { generator = \"points\"; material = \"%s\"; ", m1->name);
    sb_list(&b, "x", x, dim);
    sb_list(&b, "r", &r, 1);
    sb_list(&b, "v", vel, dim);
    sb_add(&b, "} );\ntime = { step = %.17e; };\n", dt);
    t_sim t;
    t_sim_open(&t, b.s, NULL, 0);
    free(b.s);
    measured m = watch_impact(t.sim, wall_gap, 10 * (long)STEPS_PER_CONTACT);
    char what[160];
    snprintf(what, sizeof what, "%dD %s r=%g on a rigid wall, v=%g m/s", dim, m1->name, r, v);
    check_impact(what, &m, &a);
    char name[200];
    snprintf(name, sizeof name, "%s: rebound speed (m/s)", what);
    t_close_rel(name, gr_sim_field(t.sim, GR_FIELD_VELOCITY, dim - 1)[0], v, TOL);
    t_sim_close(&t);
}

static void wall_3d(void **state)
{
    (void)state;
    const double speeds[] = {0.2, 1.0, 5.0};   /* test 2 uses 0.2 m/s */
    for (int k = 0; k < 3; k++)
        wall_impact(3, &al_alloy, 0.1, speeds[k]);
}

static void wall_2d(void **state)
{
    (void)state;
    const double speeds[] = {0.2, 1.0, 5.0};
    for (int k = 0; k < 3; k++)
        wall_impact(2, &al_alloy, 0.1, speeds[k]);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(pair_equal_3d),
        cmocka_unit_test(pair_equal_2d),
        cmocka_unit_test(pair_unequal_3d),
        cmocka_unit_test(pair_unequal_2d),
        cmocka_unit_test(wall_3d),
        cmocka_unit_test(wall_2d),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
