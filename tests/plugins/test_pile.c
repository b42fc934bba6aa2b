/* Piles: grains released as a column onto a rough floor spread into a heap that comes to
 * rest under rolling resistance, with an angle of repose that grows with mu_r; models A
 * (clamped) and C, 2D and 3D.
 *
 * The scene. Polydisperse spheres (radius 4-6 mm, density 2500 kg/m^3, soft: E = 1e6 Pa so
 * the automatic step is large) are placed at random in a column about as tall as it is wide
 * (2D: 500 grains in 0.3 m x 0.3 m; 3D: 300 grains in an 8.4 cm cube) standing on the floor,
 * and let go; there are no side walls. Taller, narrower columns were tried first: their
 * collapse turns the fall into a long run-out, and the deposit's slope (4-12 deg for
 * mu_r = 0.05-0.5) then measures the run-out, not the repose. The floor is a "rough-floor"
 * of fixed touching spheres of the mean radius, so the base layer can neither slide nor roll
 * away freely. Gravity is -y in 2D and 3D (the rough-floor's height axis). Coulomb mu = 0.5
 * and Tsuji e = 0.3 everywhere; the rolling law acts between grains and at the floor.
 *
 * Rest: the translational kinetic energy per grain below 1e-5 m g d (mean mass and diameter;
 * a grain moving at 0.45% of sqrt(g d), 1.4 mm/s, has that much), at the end of a run of at
 * most 5 s; the stage stops early once the total kinetic energy per grain is below that.
 * Translational, because in 3D no law here resists twisting (spin about the contact normal),
 * so a grain may keep spinning in place on a heap that has stopped.
 *
 * Angle of repose: the top of the highest grain in radial bins one mean diameter wide about
 * the median centre (2D: |x - x_c|, so both flanks pool; 3D: the horizontal distance),
 * measured from the lowest grain's bottom; a least-squares line through the bins between
 * 20% and 80% of the heap height, so the rounded top and the toe of runaway grains are left
 * out: gr_observe_repose_angle, the measurement `granite ab` reports. Over three seeds the
 * angle scatters by about 1.5 deg for one mu_r, while the steps between mu_r = 0.05, 0.2
 * and 0.5 are 1-7 deg: the test asserts the order of the means of three pours.
 */
#include "support.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define G 9.81
#define REST 1e-5           /* of m g d, translational kinetic energy per grain */
#define DURATION 5.0        /* s: model A heaps take up to ~4 s to come to rest */
/* The stage ends early once the total kinetic energy per grain is below 1e-6 m g d (in J
 * with the nominal mean mass, radius uniform in 4-6 mm: <r^3> = 130 mm^3, and diameter
 * 10 mm): ten times below REST, because a spreading heap passes through brief lulls near
 * REST between avalanches (stopping at REST ended some 2D runs at 1 s on a moving heap). */
#define UNTIL_KE (1e-6 * 2500.0 * 4.0 / 3.0 * M_PI * 130e-9 * G * 0.01)
#define AFTER 1.0           /* s watched after rest */

typedef struct pile_case {
    int dim;
    const char *law;        /* "a" (clamped) or "c" */
    double mu_r;
    int seed;
} pile_case;

static void scene_text(const pile_case *pc, char *text, size_t n)
{
    char rolling[160];
    if (!strcmp(pc->law, "a"))
        snprintf(rolling, sizeof rolling, "law = \"a\"; mu_r = %#.6g; clamp = true;", pc->mu_r);
    else
        snprintf(rolling, sizeof rolling, "law = \"c\"; mu_r = %#.6g;", pc->mu_r);
    int d3 = pc->dim == 3;
    snprintf(text, n,
             "dimension = %d;\n"
             "gravity = %s;\n"
             "materials = ( { name = \"g\"; density = 2500.0; E = 1.0e6; nu = 0.25; } );\n"
             "contact = {\n"
             "  normal = { law = \"hertz\"; };\n"
             "  damping = { law = \"tsuji\"; e = 0.3; };\n"
             "  tangential = { law = \"coulomb\"; mu = 0.5; };\n"
             "  rolling = { %s };\n"
             "};\n"
             "walls = ( { name = \"floor\"; law = \"rough-floor\"; radius = 0.005;"
             " spacing = 0.01; x_min = %s; x_max = %s; y = -0.005; %s } );\n"
             "particles = ( { generator = \"random\"; count = %d; min = %s; max = %s;"
             " radius = [0.004, 0.006]; seed = %d; } );\n"
             "time = { step = \"auto\"; fraction = 0.2; };\n"
             "stages = ( { name = \"pour\"; duration = %#g; until_ke = %.6e; min_time = 0.5; } );\n",
             pc->dim, d3 ? "[0.0, -9.81, 0.0]" : "[0.0, -9.81]", rolling,
             d3 ? "-0.5" : "-1.0", d3 ? "0.5" : "1.0", d3 ? "z_min = -0.5; z_max = 0.5;" : "",
             d3 ? 300 : 500, d3 ? "[-0.042, 0.0, -0.042]" : "[-0.15, 0.0]",
             d3 ? "[0.042, 0.084, 0.042]" : "[0.15, 0.3]", pc->seed, DURATION, UNTIL_KE);
}

static double mean(const double *x, size_t n)
{
    double s = 0;
    for (size_t i = 0; i < n; i++)
        s += x[i];
    return s / (double)n;
}


/* the step hook: when the translational energy per grain last went below the threshold */
typedef struct settle_track {
    double threshold, since;   /* J per grain; start of the stretch below it (NaN: above) */
} settle_track;

static void on_step(const gr_sim *sim, void *user)
{
    settle_track *st = user;
    if (gr_sim_steps(sim) % 20)
        return;
    double ke = gr_observe_translational_ke(sim) / (double)gr_sim_count(sim);
    if (ke >= st->threshold)
        st->since = NAN;
    else if (isnan(st->since))
        st->since = gr_sim_time(sim);
}

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* largest translational energy per grain (J) over the next `span` seconds */
static double watch_ke(gr_sim *sim, double span)
{
    gr_diag d = {0};
    long chunks = (long)(span / gr_sim_dt(sim) / 20.0);
    double most = 0;
    for (long k = 0; k < chunks; k++) {
        if (gr_sim_step(sim, 20, &d))
            fail_msg("step failed: %s", d.msg);
        most = fmax(most, gr_observe_translational_ke(sim) / (double)gr_sim_count(sim));
    }
    return most;
}

/* runs one heap, asserts that it came to rest, returns its angle of repose (deg) */
static double run_pile(const pile_case *pc)
{
    char text[4096];
    scene_text(pc, text, sizeof text);
    gr_registry *reg;
    gr_scenario *sc = NULL;
    gr_run *run = NULL;
    gr_sim *sim = NULL;
    gr_diag d = {0};
    settle_track st = {.since = NAN};
    gr_run_options opt = {.on_step = on_step, .user = &st};
    if (gr_registry_open(NULL, &reg, &d) || gr_scenario_load("pile.cfg", text, NULL, 0, &sc, &d) ||
        t_run_create(sc, reg, &opt, &run, &sim, &d))
        fail_msg("pile scene: %s", d.msg);
    size_t n = gr_sim_count(sim);
    double mgd = mean(gr_sim_field(sim, GR_FIELD_MASS, 0), n) * G * 2.0 *
                 mean(gr_sim_field(sim, GR_FIELD_RADIUS, 0), n);
    st.threshold = REST * mgd;
    double t0 = now();
    if (gr_run_execute(run, &d))
        fail_msg("%dD model %s mu_r = %g: run failed: %s", pc->dim, pc->law, pc->mu_r, d.msg);
    double wall = now() - t0, t_rest = gr_sim_time(sim);
    long steps = gr_sim_steps(sim);
    double ket = gr_observe_translational_ke(sim) / (double)n / mgd;
    double ke = gr_sim_kinetic_energy(sim) / (double)n / mgd;
    double angle = gr_observe_repose_angle(sim, 1);
    double after = watch_ke(sim, AFTER) / mgd;
    print_message("%dD model %s mu_r = %.2f: %zu grains, quiet at %.2f s (%ld steps, %.1f s "
                  "wall; translational KE below REST since %.2f s), KE per grain %.2g m g d "
                  "(translational %.2g), angle of repose %.1f deg; over the next %g s the "
                  "translational KE per grain peaks at %.2g m g d\n", pc->dim, pc->law,
                  pc->mu_r, n, t_rest, steps, wall, st.since, ke, ket, angle, AFTER,
                  after);
    gr_run_destroy(run);
    gr_scenario_free(sc);
    gr_registry_close(reg);
    /* At rest by the translational energy (a grain may keep spinning about its contact
     * normal in 3D, which no law here resists, and hold the stage's total-energy end off
     * until DURATION): below REST before the end, and still at the end. */
    if (!(st.since < DURATION - 1e-3 && ket < REST))
        fail_msg("%dD model %s mu_r = %g: not at rest after %g s (translational KE per grain "
                 "%g m g d, limit %g)", pc->dim, pc->law, pc->mu_r, t_rest, ket, REST);
    /* Model C holds a heap statically (its spring carries the load), so the heap must stay at
     * rest. Clamped model A only slows a held grain to a creep of w = z dt T / I (see
     * test_rolling's incline case), so an A heap keeps creeping and now and then sheds a
     * grain: printed above, not asserted. */
    if (!strcmp(pc->law, "c") && !(after < REST))
        fail_msg("%dD model c mu_r = %g: moved again after rest (%g m g d)", pc->dim, pc->mu_r,
                 after);
    return angle;
}

/* The angle of each mu_r as the mean over SEEDS packings: one chaotic pour per mu_r cannot
 * tell a step of 1-2 deg from the scatter between pours (~1.5 deg), the mean of three can. */
#define SEEDS 3
static void piles(int dim, const char *law)
{
    const double mu_r[3] = {0.05, 0.2, 0.5};
    double angle[3];
    for (int k = 0; k < 3; k++) {
        double sum = 0;
        for (int s = 0; s < SEEDS; s++) {
            pile_case pc = {dim, law, mu_r[k], 7 + s};
            sum += run_pile(&pc);
        }
        angle[k] = sum / SEEDS;
        print_message("%dD model %s mu_r = %.2f: mean angle of repose %.2f deg over %d "
                      "pours\n", dim, law, mu_r[k], angle[k], SEEDS);
    }
    for (int k = 0; k + 1 < 3; k++)
        if (!(angle[k + 1] > angle[k]))
            fail_msg("%dD model %s: angle of repose %.2f deg at mu_r = %g is not above %.2f deg "
                     "at mu_r = %g (means of %d pours)", dim, law, angle[k + 1], mu_r[k + 1],
                     angle[k], mu_r[k], SEEDS);
}

static void pile_2d_a(void **state) { (void)state; piles(2, "a"); }
static void pile_2d_c(void **state) { (void)state; piles(2, "c"); }
static void pile_3d_a(void **state) { (void)state; piles(3, "a"); }
static void pile_3d_c(void **state) { (void)state; piles(3, "c"); }

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(pile_2d_a),
        cmocka_unit_test(pile_2d_c),
        cmocka_unit_test(pile_3d_a),
        cmocka_unit_test(pile_3d_c),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
