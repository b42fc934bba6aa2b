/* The neighbour search finds every contact: for polydisperse random packings (radius ratio
 * 10, overlaps allowed) in 2D and 3D, the number of pairs in contact that the simulation
 * reports equals a brute-force count over all pairs, after the first step and again at
 * many steps while the particles stream through each other and the Verlet list is rebuilt.
 *
 * The comparison is exact (an integer): the brute force repeats the core's test
 * (|x_i - x_j|^2 < (r_i + r_j)^2, summed over the axes in the same order), so no tolerance
 * is needed. The material is so soft (E = 1 Pa) that contact forces change no velocity
 * noticeably: the particles move on straight lines, which makes sure they really travel
 * several skins (the list's skin is 0.5 r_max = 0.5 mm; a particle that moves half of it
 * forces a rebuild) while the contacts keep changing. */
#include "t_scene.h"

#include <stdbool.h>
#include <stdint.h>
#include <string.h>

#define N_PARTICLES 2000
#define R_MIN 1.0e-4
#define R_MAX 1.0e-3
#define V_MAX 1.0          /* m/s per component */
#define DT 1.0e-5          /* s: 10 um a step at V_MAX */
#define N_CHECKS 30
#define STEPS_BETWEEN 10   /* 100 um between checks; 3 mm, 12 skins, over the run */

static const t_material jelly = {"jelly", 2500.0, 1.0, 0.25};

static uint64_t rng_state;
static double uniform(double lo, double hi)
{
    uint64_t z = (rng_state += 0x9e3779b97f4a7c15u);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9u;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebu;
    z ^= z >> 31;
    return lo + (hi - lo) * (double)(z >> 11) * 0x1.0p-53;
}

static size_t brute_force_contacts(const gr_sim *sim)
{
    int dim = gr_sim_dim(sim);
    size_t n = gr_sim_count(sim), count = 0;
    const double *x[3] = {NULL}, *r = gr_sim_field(sim, GR_FIELD_RADIUS, 0);
    for (int a = 0; a < dim; a++)
        x[a] = gr_sim_field(sim, GR_FIELD_POSITION, a);
    for (size_t i = 0; i < n; i++)
        for (size_t j = i + 1; j < n; j++) {
            double r2 = 0, rs = r[i] + r[j];
            for (int a = 0; a < dim; a++) {
                double dx = x[a][i] - x[a][j];
                r2 += dx * dx;
            }
            count += r2 < rs * rs;
        }
    return count;
}

/* largest distance any particle moved from where it started */
static double max_travel(const gr_sim *sim, const double *x0)
{
    int dim = gr_sim_dim(sim);
    double worst = 0;
    for (size_t i = 0; i < gr_sim_count(sim); i++) {
        double d2 = 0;
        for (int a = 0; a < dim; a++) {
            double d = gr_sim_field(sim, GR_FIELD_POSITION, a)[i] - x0[i * (size_t)dim + a];
            d2 += d * d;
        }
        worst = fmax(worst, sqrt(d2));
    }
    return worst;
}

/* side: edge of the region the centres are drawn in; outliers: particles put 10 m away,
 * so the bounding box is huge and the cell grid has to coarsen */
static void packing(int dim, double side, int outliers, uint64_t seed, int threads)
{
    rng_state = seed;
    size_t n = N_PARTICLES;
    double *x = malloc(n * (size_t)dim * sizeof *x), *v = malloc(n * (size_t)dim * sizeof *v);
    double *r = malloc(n * sizeof *r);
    assert_true(x && v && r);
    for (size_t i = 0; i < n; i++) {
        r[i] = uniform(R_MIN, R_MAX);
        for (int a = 0; a < dim; a++) {
            double far = (int)i < outliers ? 10.0 * (a + 1) : 0.0;
            x[i * (size_t)dim + a] = uniform(0.0, side) + far;
            v[i * (size_t)dim + a] = uniform(-V_MAX, V_MAX);
        }
    }
    sbuf b = {0};
    sb_add(&b, "dimension = %d;\n", dim);
    sb_materials(&b, &jelly, 1);
    sb_add(&b, "contact = { normal = { law = \"hertz\"; }; };\n");
    /* overlaps of up to 11 small radii are the point here, not a numerical accident */
    sb_add(&b, "guards = { check_every = 0; };\n");
    sb_add(&b, "checks = { initial = false; };\n");   /* so is the initial overlap */
    sb_add(&b, "particles = ( { generator = \"points\"; ");
    sb_list(&b, "x", x, n * (size_t)dim);
    sb_list(&b, "r", r, n);
    sb_list(&b, "v", v, n * (size_t)dim);
    sb_add(&b, "} );\ntime = { step = %.17e; };\n", DT);
    t_sim t;
    t_sim_open_threads(&t, b.s, threads);
    free(b.s);
    size_t min_seen = SIZE_MAX, max_seen = 0;
    for (int c = 0; c <= N_CHECKS; c++) {
        t_step(t.sim, c == 0 ? 1 : STEPS_BETWEEN);
        size_t got = gr_sim_contact_count(t.sim), want = brute_force_contacts(t.sim);
        if (c % 10 == 0)
            print_message("%dD, %d outliers, %d thread(s), step %ld: %zu pairs in contact "
                          "(brute force %zu), largest travel %.2f mm\n", dim, outliers, threads,
                          gr_sim_steps(t.sim), got, want, 1e3 * max_travel(t.sim, x));
        if (got != want)
            fail_msg("%dD step %ld: the simulation sees %zu contacts, brute force %zu", dim,
                     gr_sim_steps(t.sim), got, want);
        min_seen = want < min_seen ? want : min_seen;
        max_seen = want > max_seen ? want : max_seen;
    }
    /* the check means something only with many contacts, and contacts that changed */
    assert_true(min_seen > n / 4);
    assert_true(max_seen != min_seen);
    /* several skins travelled: the list must have been rebuilt along the way */
    assert_true(max_travel(t.sim, x) > 4 * 0.5 * R_MAX);
    t_sim_close(&t);
    free(x);
    free(v);
    free(r);
}

/* Region sizes give a dense, heavily overlapping packing (solid fraction ~0.4 in 3D,
 * ~0.6 in 2D, counting overlaps twice): ~2000 contacts and, with the skin, more than the
 * 4096 listed pairs above which two threads split the pair pass, so the runs with two
 * threads check the contacts counted by the parallel pass too. */
static void packing_3d(void **state)
{
    (void)state;
    packing(3, 0.018, 0, 1, 1);
    packing(3, 0.018, 0, 1, 2);
}

static void packing_2d(void **state)
{
    (void)state;
    packing(2, 0.06, 0, 2, 1);
    packing(2, 0.06, 0, 2, 2);
}

static void packing_3d_outliers(void **state)
{
    (void)state;
    packing(3, 0.018, 20, 3, 1);
}

static void packing_2d_outliers(void **state)
{
    (void)state;
    packing(2, 0.06, 20, 4, 1);
}

/* A scene of n random points in [0, side]^dim: radii U[R_MIN, R_MAX], velocity components
 * U[-vmax, vmax], scaled by 'slow' for all but every 50th particle; 'contact' the laws.
 * Returns the text (the caller frees it). */
static char *random_points(int dim, size_t n, double side, double vmax, double slow,
                           const char *contact)
{
    sbuf b = {0};
    sb_add(&b, "dimension = %d;\n", dim);
    sb_materials(&b, &jelly, 1);
    sb_add(&b, "contact = { %s };\n", contact);
    sb_add(&b, "guards = { check_every = 0; };\n");
    sb_add(&b, "checks = { initial = false; };\n");   /* random points overlap */
    sb_add(&b, "particles = ( { generator = \"points\"; ");
    size_t nd = n * (size_t)dim;
    double *x = malloc(nd * sizeof *x), *v = malloc(nd * sizeof *v), *r = malloc(n * sizeof *r);
    assert_true(x && v && r);
    for (size_t i = 0; i < n; i++) {
        r[i] = uniform(R_MIN, R_MAX);
        for (int a = 0; a < dim; a++) {
            x[i * (size_t)dim + a] = uniform(0.0, side);
            v[i * (size_t)dim + a] = uniform(-vmax, vmax) * (i % 50 == 0 ? 1.0 : slow);
        }
    }
    sb_list(&b, "x", x, nd);
    sb_list(&b, "r", r, n);
    sb_list(&b, "v", v, nd);
    sb_add(&b, "} );\ntime = { step = %.17e; };\n", DT);
    free(x);
    free(v);
    free(r);
    return b.s;
}

/* The step compares every position with the list's reference only when a bound on the
 * displacements (the largest speed of each step times dt, summed) says that one might have
 * moved half the skin. Rebuilding must happen at exactly the steps where comparing every
 * step would: one call of 400 steps (the bound at work) and 400 calls of one step (each
 * call starts by comparing) give the same bits and the same number of builds, while the
 * long call compares on far fewer steps. */
static void bound_rebuilds_when_comparing_would(void **state)
{
    (void)state;
    rng_state = 5;
    size_t n = 600;
    /* a few fast particles set the bound; the rest are slow */
    char *text = random_points(2, n, 0.04, V_MAX, 0.1, "normal = { law = \"hertz\"; };");
    t_sim one, many;
    t_sim_open_threads(&one, text, 1);
    t_sim_open_threads(&many, text, 1);
    free(text);
    const long steps = 400;
    t_step(one.sim, steps);
    for (long k = 0; k < steps; k++)
        t_step(many.sim, 1);
    long b1, c1, bm, cm;
    gr_sim_neighbour_stats(one.sim, &b1, &c1);
    gr_sim_neighbour_stats(many.sim, &bm, &cm);
    print_message("one call: %ld builds, %ld comparisons; one step a call: %ld builds, %ld "
                  "comparisons (%ld steps)\n", b1, c1, bm, cm, steps);
    assert_int_equal(b1, bm);
    assert_true(b1 >= 4);          /* 4 mm at 1 m/s: several half skins */
    assert_true(cm >= steps);      /* every call compared */
    assert_true(c1 < steps / 4);   /* the bound spared most comparisons */
    /* one step a call resets the near pairs' bound too: refreshed at most three times a
     * build, not every call (each refresh costs about two scans) */
    long rm, nm, lm;
    gr_sim_near_stats(many.sim, &rm, &nm, &lm);
    print_message("one step a call: near pairs refreshed %ld times\n", rm);
    assert_true(rm > 0 && rm <= 3 * bm + 1);
    for (int a = 0; a < 2; a++)
        assert_memory_equal(gr_sim_field(one.sim, GR_FIELD_POSITION, a),
                            gr_sim_field(many.sim, GR_FIELD_POSITION, a), n * sizeof(double));
    assert_int_equal(gr_sim_contact_count(one.sim), brute_force_contacts(one.sim));
    t_sim_close(&one);
    t_sim_close(&many);
}

/* The pair scan walks only the near pairs (neighbor.near, a fraction of the skin), refreshed
 * when some particle may have moved half their margin: the contacts are the same pairs in
 * the same order as a scan of every listed pair, so the runs agree to the bit, with one
 * thread and two. At 0.1 m/s against a margin of 0.05 mm the near pairs last about 14
 * steps, and the list about 150. At 1 m/s they would last one or two: the step gives them
 * up until the next build (a refresh costs about two scans), with the same bits. */
static void near_run(const char *text, int threads, const char *near, long steps, t_sim *t)
{
    sbuf b = {0};
    sb_add(&b, "%sneighbor = { near = %s; };\n", text, near);
    t_sim_open_threads(t, b.s, threads);
    free(b.s);
    t_step(t->sim, steps);
}

static void near_same_bits(double vmax, long steps, bool given_up)
{
    size_t n = 1500;
    char *text = random_points(3, n, 0.016, vmax, 1.0, "normal = { law = \"hertz\"; }; "
                               "tangential = { law = \"coulomb\"; mu = 0.5; kt = 1.0; };");
    for (int threads = 1; threads <= 2; threads++) {
        t_sim all, near;
        near_run(text, threads, "0.0", steps, &all);
        near_run(text, threads, "0.1", steps, &near);
        long ra, na, la, rn, nn, ln, builds, checks;
        gr_sim_near_stats(all.sim, &ra, &na, &la);
        gr_sim_near_stats(near.sim, &rn, &nn, &ln);
        gr_sim_neighbour_stats(near.sim, &builds, &checks);
        print_message("%.1f m/s, %d thread(s): near pairs refreshed %ld times, %ld of %ld "
                      "listed; %ld builds; %zu contacts\n", vmax, threads, rn, nn, ln, builds,
                      gr_sim_contact_count(near.sim));
        assert_int_equal(ra, 0);          /* near = 0: every listed pair scanned */
        if (given_up)                     /* one refresh a build, or two when given up */
            assert_true(rn <= 2 * builds + 1);
        else                              /* refreshed between builds, not only at them */
            assert_true(rn > 4 * builds);
        assert_true(nn < ln);
        assert_true(gr_sim_contact_count(near.sim) > n / 4);
        assert_int_equal(gr_sim_contact_count(near.sim), brute_force_contacts(near.sim));
        for (int a = 0; a < 3; a++) {
            assert_memory_equal(gr_sim_field(all.sim, GR_FIELD_POSITION, a),
                                gr_sim_field(near.sim, GR_FIELD_POSITION, a), n * sizeof(double));
            assert_memory_equal(gr_sim_field(all.sim, GR_FIELD_VELOCITY, a),
                                gr_sim_field(near.sim, GR_FIELD_VELOCITY, a), n * sizeof(double));
        }
        t_sim_close(&all);
        t_sim_close(&near);
    }
    free(text);
}

static void near_pairs_same_bits(void **state)
{
    (void)state;
    rng_state = 6;
    near_same_bits(0.1, 600, false);
}

static void near_pairs_given_up_when_outrun(void **state)
{
    (void)state;
    rng_state = 7;
    near_same_bits(V_MAX, 150, true);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(packing_3d),
        cmocka_unit_test(packing_2d),
        cmocka_unit_test(packing_3d_outliers),
        cmocka_unit_test(packing_2d_outliers),
        cmocka_unit_test(bound_rebuilds_when_comparing_would),
        cmocka_unit_test(near_pairs_same_bits),
        cmocka_unit_test(near_pairs_given_up_when_outrun),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
