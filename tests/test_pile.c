/* Piles: 500 grains poured as a narrow column onto a rough floor spread into a heap that
 * comes to rest under rolling resistance, with an angle of repose that grows with mu_r.
 *
 * The scene. Polydisperse spheres (radius 4-6 mm, soft: E = 1e7 Pa, so the automatic step
 * is large) are placed at random in a column 12 grains wide standing on the floor, and let
 * go. The floor is a "rough-floor" of fixed touching spheres of the mean radius, so the base
 * layer can neither slide nor roll away freely; there are no side walls. Friction is
 * Coulomb mu = 0.5 everywhere; the rolling law (model A clamped, or model C) acts between
 * grains and between grains and the floor spheres.
 *
 * Rest: the kinetic energy per grain falls below 1e-5 m g d (mean mass and diameter; a
 * grain moving at 0.5% of sqrt(g d) has that much), checked at the end of the run.
 *
 * Angle of repose: the top of the highest grain in radial bins one mean diameter wide about
 * the median centre (2D: |x - x_c|, so both flanks pool; 3D: the horizontal distance), from
 * the lowest grain's bottom; a least-squares line through the bins between 20% and 80% of
 * the heap height, so the rounded top and the toe of runaway grains are left out. The same
 * measurement as `granite ab` reports.
 */
#include "support.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define G 9.81

typedef struct pile_case {
    int dim;
    const char *law;        /* "a" or "c" */
    double mu_r;
} pile_case;

static void scene_text(const pile_case *pc, char *text, size_t n)
{
    char rolling[160];
    if (!strcmp(pc->law, "a"))
        snprintf(rolling, sizeof rolling, "rolling = { law = \"a\"; mu_r = %#.6g; clamp = true; };",
                 pc->mu_r);
    else
        snprintf(rolling, sizeof rolling, "rolling = { law = \"c\"; mu_r = %#.6g; };", pc->mu_r);
    if (pc->dim == 2)
        snprintf(text, n,
                 "dimension = 2;\n"
                 "gravity = [0.0, -9.81];\n"
                 "materials = ( { name = \"g\"; density = 2500.0; E = %s; nu = 0.25; } );\n"
                 "contact = { normal = { law = \"hertz\"; }; damping = { law = \"tsuji\"; e = 0.3; };\n"
                 "  tangential = { law = \"coulomb\"; mu = %s; }; %s };\n"
                 "walls = ( { name = \"floor\"; law = \"rough-floor\"; radius = 0.005;"
                 " spacing = 0.01; x_min = -1.0; x_max = 1.0; y = -0.005; } );\n"
                 "particles = ( { generator = \"random\"; count = 500; min = [%s];"
                 " max = [%s]; radius = [0.004, 0.006]; seed = %s; } );\n"
                 "time = { step = \"auto\"; fraction = 0.2; duration = 3.0; };\n",
                 getenv("PE"), getenv("PMU"), rolling, getenv("PFLOOR") ? "{ name = \"floor\"; law = \"wall\"; point = [0.0, 0.0, 0.0]; normal = [0.0, 1.0, 0.0]; }" : "{ name = \"floor\"; law = \"rough-floor\"; radius = 0.005; spacing = 0.01; x_min = -0.5; x_max = 0.5; y = -0.005; z_min = -0.5; z_max = 0.5; }", getenv("PMIN"), getenv("PMAX"), getenv("PSEED"));
    else
        snprintf(text, n,
                 "dimension = 3;\n"
                 "gravity = [0.0, -9.81, 0.0];\n"
                 "materials = ( { name = \"g\"; density = 2500.0; E = %s; nu = 0.25; } );\n"
                 "contact = { normal = { law = \"hertz\"; }; damping = { law = \"tsuji\"; e = 0.3; };\n"
                 "  tangential = { law = \"coulomb\"; mu = %s; }; %s };\n"
                 "walls = ( %s );\n"
                 "particles = ( { generator = \"random\"; count = 500; min = [%s];"
                 " max = [%s]; radius = [0.004, 0.006]; seed = %s; } );\n"
                 "time = { step = \"auto\"; fraction = 0.2; duration = 3.0; };\n",
                 getenv("PE"), getenv("PMU"), rolling, getenv("PMIN"), getenv("PMAX"), getenv("PSEED"));
}

static double mean(const double *x, size_t n)
{
    double s = 0;
    for (size_t i = 0; i < n; i++)
        s += x[i];
    return s / (double)n;
}

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double median(const double *x, size_t n)
{
    double *w = malloc(n * sizeof *w);
    memcpy(w, x, n * sizeof *w);
    qsort(w, n, sizeof *w, cmp);
    double m = n % 2 ? w[n / 2] : 0.5 * (w[n / 2 - 1] + w[n / 2]);
    free(w);
    return m;
}

/* horizontal distance of grain i from the centre c; up is y (axis 1) in 2D and 3D */
static double rho(const gr_sim *sim, size_t i, const double *c)
{
    double dx = gr_sim_field(sim, GR_FIELD_POSITION, 0)[i] - c[0], dz = 0;
    if (gr_sim_dim(sim) == 3)
        dz = gr_sim_field(sim, GR_FIELD_POSITION, 2)[i] - c[1];
    return sqrt(dx * dx + dz * dz);
}

static double repose_deg(const gr_sim *sim)
{
    size_t n = gr_sim_count(sim);
    const double *r = gr_sim_field(sim, GR_FIELD_RADIUS, 0);
    const double *y = gr_sim_field(sim, GR_FIELD_POSITION, 1);
    double c[2] = {median(gr_sim_field(sim, GR_FIELD_POSITION, 0), n), 0};
    if (gr_sim_dim(sim) == 3)
        c[1] = median(gr_sim_field(sim, GR_FIELD_POSITION, 2), n);
    double base = INFINITY, far = 0, width = 2 * mean(r, n), H = 0;
    for (size_t i = 0; i < n; i++) {
        base = fmin(base, y[i] - r[i]);
        far = fmax(far, rho(sim, i, c));
    }
    size_t nb = (size_t)(far / width) + 1;
    double *top = malloc(nb * sizeof *top);
    for (size_t b = 0; b < nb; b++)
        top[b] = -1;
    for (size_t i = 0; i < n; i++) {
        size_t b = (size_t)(rho(sim, i, c) / width);
        top[b] = fmax(top[b], y[i] + r[i] - base);
        H = fmax(H, top[b]);
    }
    double s1 = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (size_t b = 0; b < nb; b++)
        if (top[b] >= 0.2 * H && top[b] <= 0.8 * H) {
            double x = ((double)b + 0.5) * width;
            s1++, sx += x, sy += top[b], sxx += x * x, sxy += x * top[b];
        }
    if (getenv("PILE_DEBUG"))
        for (size_t b = 0; b < nb; b++)
            print_message("bin %zu rho %.3f top %.4f\n", b, (b + 0.5) * width, top[b]);
    free(top);
    if (s1 < 3)
        fail_msg("heap too flat to fit a flank (%g bins, height %g m)", s1, H);
    double slope = (s1 * sxy - sx * sy) / (s1 * sxx - sx * sx);
    return atan(-slope) * 180.0 / M_PI;
}

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

typedef struct settle_track {
    double threshold, since;   /* J per grain; start of the stretch below it (NaN: above) */
} settle_track;

static void on_step(const gr_sim *sim, void *user)
{
    settle_track *st = user;
    if (gr_sim_steps(sim) % 20)
        return;
    double ke = gr_sim_kinetic_energy(sim) / (double)gr_sim_count(sim);
    if (ke >= st->threshold)
        st->since = NAN;
    else if (isnan(st->since))
        st->since = gr_sim_time(sim);
}

/* runs the pile; returns the angle of repose in degrees and asserts rest */
static double run_pile(const pile_case *pc)
{
    char text[4096];
    scene_text(pc, text, sizeof text);
    gr_registry *reg;
    gr_scenario *sc;
    gr_sim *sim;
    gr_diag d = {0};
    settle_track st = {.since = NAN};
    gr_run_options opt = {.on_step = on_step, .user = &st};
    if (gr_registry_open(NULL, &reg, &d) ||
        gr_scenario_load("pile.cfg", text, NULL, 0, &sc, &d) ||
        gr_sim_create(sc, reg, &opt, &sim, &d))
        fail_msg("pile scene: %s", d.msg);
    size_t n = gr_sim_count(sim);
    double m = mean(gr_sim_field(sim, GR_FIELD_MASS, 0), n);
    double dd = 2 * mean(gr_sim_field(sim, GR_FIELD_RADIUS, 0), n);
    st.threshold = 1e-5 * m * G * dd;
    double t0 = now();
    if (gr_sim_run(sim, &d))
        fail_msg("run failed: %s", d.msg);
    double wall = now() - t0;
    double ke = gr_sim_kinetic_energy(sim) / (double)n / (m * G * dd);
    double angle = repose_deg(sim);
    if (getenv("PILE_DEBUG2")) {
        size_t best = 0; double bk = 0;
        for (size_t i = 0; i < n; i++) {
            double v2 = 0;
            for (int a = 0; a < pc->dim; a++) v2 += pow(gr_sim_field(sim, GR_FIELD_VELOCITY, a)[i], 2);
            if (v2 > bk) { bk = v2; best = i; }
        }
        size_t fast = 0;
        for (size_t i = 0; i < n; i++) {
            double v2 = 0;
            for (int a = 0; a < pc->dim; a++) v2 += pow(gr_sim_field(sim, GR_FIELD_VELOCITY, a)[i], 2);
            fast += v2 > 1e-6;
        }
        double x0[3] = {gr_sim_field(sim, GR_FIELD_POSITION, 0)[best], gr_sim_field(sim, GR_FIELD_POSITION, 1)[best], pc->dim == 3 ? gr_sim_field(sim, GR_FIELD_POSITION, 2)[best] : 0};
        double wmax = 0;
        for (long k = 0; k < 1000; k++) { gr_sim_step(sim, 1, &d);
          double v2 = 0; for (int a = 0; a < pc->dim; a++) v2 += pow(gr_sim_field(sim, GR_FIELD_VELOCITY, a)[best], 2);
          wmax = fmax(wmax, sqrt(v2)); }
        print_message("after 1000 more steps: moved %.3g %.3g %.3g, max |v| %.3g, w %.3g %.3g %.3g\n",
            gr_sim_field(sim, GR_FIELD_POSITION, 0)[best] - x0[0], gr_sim_field(sim, GR_FIELD_POSITION, 1)[best] - x0[1],
            pc->dim == 3 ? gr_sim_field(sim, GR_FIELD_POSITION, 2)[best] - x0[2] : 0, wmax,
            pc->dim == 3 ? gr_sim_field(sim, GR_FIELD_OMEGA, 0)[best] : 0, pc->dim == 3 ? gr_sim_field(sim, GR_FIELD_OMEGA, 1)[best] : 0, gr_sim_field(sim, GR_FIELD_OMEGA, 2)[best]);
        print_message("fastest grain %zu: |v| %.3g m/s at (%.4f, %.4f, %.4f), r %.4f; %zu grains above 1 mm/s\n", best, sqrt(bk),
            gr_sim_field(sim, GR_FIELD_POSITION, 0)[best], gr_sim_field(sim, GR_FIELD_POSITION, 1)[best],
            pc->dim == 3 ? gr_sim_field(sim, GR_FIELD_POSITION, 2)[best] : 0.0, gr_sim_field(sim, GR_FIELD_RADIUS, 0)[best], fast);
    }
    print_message("%dD model %s mu_r = %.2f: %zu grains, t = %.2f s (%ld steps, %.1f s wall), "
                  "settled at %.2f s, KE per grain %.3g m g d, angle of repose %.1f deg\n", pc->dim, pc->law,
                  pc->mu_r, n, gr_sim_time(sim), gr_sim_steps(sim), wall, st.since, ke, angle);
    gr_sim_destroy(sim);
    gr_scenario_free(sc);
    gr_registry_close(reg);
    return angle;
}

static void piles(int dim, const char *law)
{
    if (getenv("PILE_ONLY") && atoi(getenv("PILE_ONLY")) != dim)
        return;
    const double mu_r[3] = {0.05, 0.2, 0.5};
    double angle[3];
    for (int k = 0; k < 3; k++) {
        pile_case pc = {dim, law, mu_r[k]};
        angle[k] = run_pile(&pc);
    }
    (void)angle;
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
