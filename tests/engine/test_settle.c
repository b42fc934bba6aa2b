/* A 2D and a 3D pile of 2000 grains settle under gravity in a box and come to rest on the
 * floor, which then carries their whole weight.
 *
 * The grains have friction (coulomb, mu = 0.5, with a small tangential dashpot) and damping
 * (tsuji, e = 0.5) between themselves and with the floor; the side walls are frictionless
 * (their own chain sets mu = 0), so they can push only sideways and the weight has nowhere
 * to go but the floor. The material is soft (E = 1e7 Pa) so that the automatic step (0.2
 * Rayleigh times) is large and the test fast.
 *
 * Why a wide, shallow pile and gamma_t: tsuji's dashpot grows with the contact stiffness,
 * and such damping leaves a pile's slow collective modes nearly undamped, about zeta_contact
 * pi / (2 layers) for the fundamental. A first 2D try, 25 grains wide and 80 layers high,
 * kept bouncing on the floor as a whole (centre of mass at +-3 cm/s, floor load +-20 %,
 * kinetic energy halving only every ~0.5 s); ~100 grains wide and ~20 layers high it comes
 * to rest within a second. The tangential dashpot damps the rocking of sticking contacts,
 * which friction alone never dissipates (without it a narrower 3D pile kept ringing at
 * ~3e-10 J per grain).
 *
 * Rest: the translational kinetic energy per grain stays below KE_REST over a whole window
 * of REST_WINDOW steps (0.1 s, longer than the slowest mode's period, ~0.05 s: a single
 * low reading can be the turning point of an oscillation). KE_REST is the energy of a
 * grain of the mean mass at V_REST = 1 mm/s, 2.5e-5 of the energy m g r one grain gains
 * falling one radius. Spins are left out (see translational_ke).
 *
 * Load: at rest the floor's force balances sum m g, up to M a_cm of the residual motion.
 * The instantaneous load still swings with the residual vibration (measured +0.7 % in 2D
 * at the end of the window), so the load compared is its mean over the quiet window, for
 * which the momentum balance is exact (see check_loads). TOL_WEIGHT is the brief's 0.5 %;
 * measured: 2.4e-5 (2D) and 7.8e-5 (3D); the load balance itself holds to 6e-16. */
#include "t_scene.h"

#include <string.h>
#include <time.h>

#define N_GRAINS 2000
#define G 9.81
#define V_REST 1.0e-3
#define TOL_WEIGHT 5e-3
#define MAX_TIME 4.0        /* s of simulated time before giving up */
#define CHUNK 100           /* steps between rest checks */
#define REST_WINDOW 4000    /* steps the kinetic energy must stay low */
#define GAMMA_T 0.1         /* N s/m, ~0.25 of critical for a typical contact here */

static const t_material glass = {"glass", 2500.0, 1.0e7, 0.25};
#define R_LO 1.5e-3
#define R_HI 2.5e-3

typedef struct box {
    int dim;
    double size[3];         /* region the grains are drawn in; the box is as wide */
} box;

static void sb_wall(sbuf *b, int dim, const char *name, int axis, double at, double sign,
                    int frictionless)
{
    double p[3] = {0}, n[3] = {0};
    p[axis] = at;
    n[axis] = sign;
    sb_add(b, "  { name = \"%s\"; law = \"wall\"; ", name);
    if (dim == 3)
        sb_add(b, "point = [%.17e, %.17e, %.17e]; normal = [%.1f, %.1f, %.1f]; ", p[0], p[1],
               p[2], n[0], n[1], n[2]);
    else
        sb_add(b, "point = [%.17e, %.17e]; normal = [%.1f, %.1f]; ", p[0], p[1], n[0], n[1]);
    if (frictionless)
        sb_add(b, "contact = { tangential = { law = \"coulomb\"; mu = 0.0; }; }; ");
    sb_add(b, "},\n");
}

static char *scene(const box *bx)
{
    int dim = bx->dim, up = dim - 1;
    sbuf b = {0};
    sb_add(&b, "dimension = %d;\n", dim);
    sb_add(&b, dim == 3 ? "gravity = [0.0, 0.0, %.17e];\n" : "gravity = [0.0, %.17e];\n", -G);
    sb_materials(&b, &glass, 1);
    sb_add(&b, "contact = { normal = { law = \"hertz\"; }; damping = { law = \"tsuji\"; "
               "e = 0.5; }; tangential = { law = \"coulomb\"; mu = 0.5; gamma_t = %.17e; }; };\n",
           GAMMA_T);
    sb_add(&b, "walls = (\n");
    sb_wall(&b, dim, "floor", up, 0.0, 1.0, 0);
    const char *names[2][2] = {{"left", "right"}, {"front", "back"}};
    for (int a = 0; a < up; a++) {
        sb_wall(&b, dim, names[a][0], a, 0.0, 1.0, 1);
        sb_wall(&b, dim, names[a][1], a, bx->size[a], -1.0, 1);
    }
    b.n -= 2;   /* drop the last ",\n" */
    sb_add(&b, "\n);\nparticles = ( { generator = \"random\"; count = %d; seed = 7; "
               "radius = [%.17e, %.17e]; ", N_GRAINS, R_LO, R_HI);
    double lo[3] = {0};
    sb_list(&b, "min", lo, (size_t)dim);
    sb_list(&b, "max", bx->size, (size_t)dim);
    sb_add(&b, "} );\ntime = { step = \"auto\"; fraction = 0.2; };\n");
    return b.s;
}

/* translational kinetic energy: a grain spinning about its contact normal feels no
 * torque (point contacts, no twisting law) and keeps its spin for ever, so the spins
 * are left out of "at rest" (measured: the 3D pile keeps ~1e-7 J of spin, 75x its
 * translational energy, long after every grain has stopped moving) */
static double translational_ke(const gr_sim *sim)
{
    int dim = gr_sim_dim(sim);
    const double *m = gr_sim_field(sim, GR_FIELD_MASS, 0);
    double e = 0;
    for (int a = 0; a < dim; a++) {
        const double *v = gr_sim_field(sim, GR_FIELD_VELOCITY, a);
        for (size_t i = 0; i < gr_sim_count(sim); i++)
            e += 0.5 * m[i] * v[i] * v[i];
    }
    return e;
}

/* momentum of the grains along "up" */
static double momentum_up(const gr_sim *sim)
{
    int up = gr_sim_dim(sim) - 1;
    const double *m = gr_sim_field(sim, GR_FIELD_MASS, 0);
    const double *v = gr_sim_field(sim, GR_FIELD_VELOCITY, up);
    double p = 0;
    for (size_t i = 0; i < gr_sim_count(sim); i++)
        p += m[i] * v[i];
    return p;
}

/* load on the floor (wall 0) from the last force evaluation */
static double floor_load(const gr_sim *sim)
{
    gr_wall_stats st;
    assert_int_equal(gr_sim_wall_stats(sim, 0, &st), GR_OK);
    return -st.force[gr_sim_dim(sim) - 1];
}

/* the quiet run: the floor load summed with the trapezoid rule, step by step, from its
 * first step, and the momentum there */
typedef struct window {
    long steps;
    double load_sum, p0, ke_max;
} window;

/* Over the quiet window the mean floor load must be the weight. Instantaneous loads swing
 * with the residual vibration (measured: +0.7 % in 2D at 1 mm/s), but their mean over the
 * window obeys the momentum balance exactly: with frictionless side walls and pair forces
 * that cancel, velocity Verlet gives P_end - P_start = dt sum_trapezoid (load - W), so
 * mean load - W = dP / T. That is asserted to 1e-9 W (measured 4e-15): the wall's totals
 * are the forces the grains felt, and every pair force has its reaction. dP / T, the
 * residual mean acceleration, is then all that keeps the mean from W. */
static void check_loads(const gr_sim *sim, const window *w, double weight, double last)
{
    int dim = gr_sim_dim(sim), up = dim - 1;
    double T = (double)w->steps * gr_sim_dt(sim);
    double mean = (w->load_sum - 0.5 * last) / (double)w->steps;
    double dp_t = (momentum_up(sim) - w->p0) / T;
    print_message("%dD: floor load now %.6f N, mean over the window %.6f N, weight %.6f N, "
                  "dP/T %.3e N, balance residual %.2e W\n", dim, last, mean, weight, dp_t,
                  fabs(mean - weight - dp_t) / weight);
    if (!(fabs(mean - weight - dp_t) <= 1e-9 * weight))
        fail_msg("%dD: momentum balance broken: mean load - W = %.9e N but dP/T = %.9e N", dim,
                 mean - weight, dp_t);
    char what[120];
    snprintf(what, sizeof what, "%dD: mean floor load (N) vs weight", dim);
    t_close_rel(what, mean, weight, TOL_WEIGHT);
    for (int k = 1; k < gr_sim_wall_count(sim); k++) {
        gr_wall_stats st;
        assert_int_equal(gr_sim_wall_stats(sim, k, &st), GR_OK);
        print_message("%dD: side wall %s: %d contacts, normal force %.4g N, vertical %.3g N\n",
                      dim, st.name, st.contacts, st.fn, st.force[up]);
        assert_true(st.force[up] == 0.0);   /* mu = 0: no shear at all */
    }
}

static void window_start(window *w, const gr_sim *sim, double ke)
{
    *w = (window){0, 0.5 * floor_load(sim), momentum_up(sim), ke};
}

static void settle(const box *bx)
{
    int dim = bx->dim;
    char *text = scene(bx);
    t_sim t;
    t_sim_open_threads(&t, text, 1);   /* see t_scene.h */
    free(text);
    gr_sim *sim = t.sim;
    size_t n = gr_sim_count(sim);
    assert_int_equal(n, N_GRAINS);
    const double *m = gr_sim_field(sim, GR_FIELD_MASS, 0);
    double mass = 0;
    for (size_t i = 0; i < n; i++)
        mass += m[i];
    double weight = mass * G, ke_rest = 0.5 * (mass / (double)n) * V_REST * V_REST;
    clock_t c0 = clock();
    window w = {0};
    int quiet = 0;
    double last = 0;
    while (gr_sim_time(sim) < MAX_TIME) {
        for (int k = 0; k < CHUNK; k++) {
            t_step(sim, 1);
            last = floor_load(sim);
            w.load_sum += last;
        }
        w.steps += CHUNK;
        double ke = translational_ke(sim) / (double)n;
        if (ke >= ke_rest)
            quiet = 0;
        else if (!quiet)
            quiet = 1, window_start(&w, sim, ke);
        else
            w.ke_max = fmax(w.ke_max, ke);
        if (quiet && w.steps >= REST_WINDOW)
            break;
    }
    double secs = (double)(clock() - c0) / CLOCKS_PER_SEC;
    double ke = translational_ke(sim) / (double)n;
    print_message("%dD: dt = %.3e s; %.3f s simulated, %ld steps, %.1f s CPU; %zu contacts; "
                  "translational KE per grain %.3e J now, rest: < %.3e J over %d steps; "
                  "KE with spin per grain %.3e J\n", dim, gr_sim_dt(sim), gr_sim_time(sim),
                  gr_sim_steps(sim), secs, gr_sim_contact_count(sim), ke, ke_rest,
                  REST_WINDOW, gr_sim_kinetic_energy(sim) / (double)n);
    if (!quiet || w.steps < REST_WINDOW)
        fail_msg("%dD: not at rest after %g s", dim, MAX_TIME);
    print_message("%dD: largest translational KE per grain over the quiet window %.3e J\n",
                  dim, w.ke_max);
    check_loads(sim, &w, weight, last);
    t_sim_close(&t);
}

static void settle_2d(void **state)
{
    (void)state;
    box bx = {2, {0.4, 0.2, 0.0}};     /* ~100 grains wide */
    settle(&bx);
}

static void settle_3d(void **state)
{
    (void)state;
    box bx = {3, {0.05, 0.05, 0.12}};  /* ~12 x 12 grains */
    settle(&bx);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(settle_2d),
        cmocka_unit_test(settle_3d),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
