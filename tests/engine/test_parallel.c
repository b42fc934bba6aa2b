/* What the fast paths of issue 7 must not change. Two threads give the same result on every
 * run (chunks of rows are taken by whichever worker is free, but each chunk's sums for
 * particles outside its rows are kept apart and added in chunk order) and agree with one
 * thread to round-off; so do four threads on this 2-core machine, where workers are
 * preempted and the chunks each one takes differ from run to run; fixed walls asked only about their candidates (particles within a
 * skin at the last neighbour build) give exactly the result of asking about every particle
 * every step (gr_run_options.wall_full_scan). The scene: 5400 grains on a lattice with a little
 * room, dropped onto a moving belt between two walls, with friction and rolling resistance,
 * so that many neighbour lists are rebuilt while contacts form and slide. */
#include "support.h"
#include "t_scene.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *scene =
    "dimension = 2;\ngravity = [0.0, -9.81];\n"
    "materials = ( { name = \"glass\"; density = 2500.0; E = 1.0e7; nu = 0.25; } );\n"
    "contact = { normal = { law = \"hertz\"; }; damping = { law = \"tsuji\"; e = 0.5; };\n"
    "  tangential = { law = \"coulomb\"; mu = 0.5; };\n"
    "  rolling = { law = \"a\"; mu_r = 0.2; }; };\n"
    "walls = ( { name = \"floor\"; law = \"belt\"; point = [0.0, 0.0]; normal = [0.0, 1.0];\n"
    "            speed = 0.05; },\n"
    "  { name = \"left\"; law = \"wall\"; point = [-0.15, 0.0]; normal = [1.0, 0.0]; },\n"
    "  { name = \"right\"; law = \"wall\"; point = [0.15, 0.0]; normal = [-1.0, 0.0]; } );\n"
    "particles = ( { generator = \"lattice\"; min = [-0.15, 0.0]; max = [0.15, 0.18];\n"
    "  spacing = 0.0033; radius = [0.0014, 0.0016]; jitter = 0.5; seed = 4; } );\n"
    "time = { step = \"auto\"; };\n";

/* the same in 3D, a smaller box of grains falling onto a belt: the 3D pair pass and its
 * six-value halo entries (force and torque vectors) */
static const char *scene3 =
    "dimension = 3;\ngravity = [0.0, 0.0, -9.81];\n"
    "materials = ( { name = \"glass\"; density = 2500.0; E = 1.0e7; nu = 0.25; } );\n"
    "contact = { normal = { law = \"hertz\"; }; damping = { law = \"tsuji\"; e = 0.5; };\n"
    "  tangential = { law = \"coulomb\"; mu = 0.5; };\n"
    "  rolling = { law = \"a\"; mu_r = 0.2; }; };\n"
    "walls = ( { name = \"floor\"; law = \"belt\"; point = [0.0, 0.0, 0.0]; normal = [0.0, 0.0, 1.0];\n"
    "            speed = 0.05; },\n"
    "  { name = \"left\"; law = \"wall\"; point = [-0.03, 0.0, 0.0]; normal = [1.0, 0.0, 0.0]; },\n"
    "  { name = \"right\"; law = \"wall\"; point = [0.03, 0.0, 0.0]; normal = [-1.0, 0.0, 0.0]; },\n"
    "  { name = \"front\"; law = \"wall\"; point = [0.0, -0.03, 0.0]; normal = [0.0, 1.0, 0.0]; },\n"
    "  { name = \"back\"; law = \"wall\"; point = [0.0, 0.03, 0.0]; normal = [0.0, -1.0, 0.0]; } );\n"
    "particles = ( { generator = \"lattice\"; min = [-0.03, -0.03, 0.0]; max = [0.03, 0.03, 0.04];\n"
    "  spacing = 0.0033; radius = [0.0014, 0.0016]; jitter = 0.5; seed = 4; } );\n"
    "time = { step = \"auto\"; };\n";

#define STEPS 5000

typedef struct state {
    size_t n;
    int dim;
    double *x, *v;
} state;

/* gr_run_options.wall_full_scan for the next runs (the candidates test) */
static int full_scan;

static state run_scene(const char *text, int dim, int threads, long steps)
{
    t_sim t;
    gr_run_options opt = {.threads = threads, .wall_full_scan = full_scan};
    t_sim_open_opt(&t, text, &opt);
    t_step(t.sim, steps);
    state s = {.n = gr_sim_count(t.sim), .dim = dim};
    s.x = malloc((size_t)dim * s.n * sizeof(double));
    s.v = malloc((size_t)dim * s.n * sizeof(double));
    assert_non_null(s.x);
    assert_non_null(s.v);
    for (int a = 0; a < dim; a++) {
        memcpy(s.x + a * s.n, gr_sim_field(t.sim, GR_FIELD_POSITION, a), s.n * sizeof(double));
        memcpy(s.v + a * s.n, gr_sim_field(t.sim, GR_FIELD_VELOCITY, a), s.n * sizeof(double));
    }
    print_message("%d thread(s): %zu grains, %zu contacts after %ld steps (%.3g s)\n", threads,
                  s.n, gr_sim_contact_count(t.sim), steps, gr_sim_time(t.sim));
    t_sim_close(&t);
    return s;
}

static state run_for(int threads, long steps)
{
    return run_scene(scene, 2, threads, steps);
}

static state run(int threads)
{
    return run_for(threads, STEPS);
}

static void state_free(state *s)
{
    free(s->x);
    free(s->v);
}

static double max_diff(const double *a, const double *b, size_t n)
{
    double m = 0;
    for (size_t i = 0; i < n; i++)
        m = fmax(m, fabs(a[i] - b[i]));
    return m;
}

static void same_bits(const state *a, const state *b, const char *what)
{
    assert_int_equal(a->n, b->n);
    size_t m = (size_t)a->dim * a->n;
    if (memcmp(a->x, b->x, m * sizeof(double)) ||
        memcmp(a->v, b->v, m * sizeof(double)))
        fail_msg("%s: not bit-identical (max |dx| %.3g m, |dv| %.3g m/s)", what,
                 max_diff(a->x, b->x, m), max_diff(a->v, b->v, m));
}

static void repeat_bits(int threads)
{
    state a = run(threads), b = run(threads);
    char what[64];
    snprintf(what, sizeof what, "two runs with %d threads", threads);
    same_bits(&a, &b, what);
    state_free(&a);
    state_free(&b);
}

static void two_threads_repeat(void **st)
{
    (void)st;
    repeat_bits(2);
}

static void four_threads_repeat(void **st)
{
    (void)st;
    repeat_bits(4);
}

/* The sums differ only in the order of additions, and the grains' collisions amplify that
 * round-off exponentially: measured on this scene, the largest position difference between
 * one and two threads is 0 up to step 1000, 2.8e-17 m at step 2000, 2.7e-7 m at 3000 and
 * 1.6e-3 m at 5000 (as two serial runs started 1e-17 m apart would part). So agreement is
 * checked at step 2000, with 2546 contacts formed and the parallel pass in use, while the
 * difference is still round-off: 1e-12 m. A force lost or counted twice for one step moves a
 * grain by F dt^2 / m, above 1e-9 m here. */
static void one_and_two_threads_agree(void **st)
{
    (void)st;
    state a = run_for(1, 2000), b = run_for(2, 2000);
    assert_int_equal(a.n, b.n);
    double dx = max_diff(a.x, b.x, 2 * a.n), dv = max_diff(a.v, b.v, 2 * a.n);
    print_message("1 vs 2 threads: max |dx| %.3g m, max |dv| %.3g m/s\n", dx, dv);
    assert_true(dx < 1e-12);
    state_free(&a);
    state_free(&b);
}

/* 3D: two threads bit-identical run to run, and against one thread within round-off at a
 * step before the collisions have amplified it (measured below in the message) */
static void three_d_threads(void **st)
{
    (void)st;
    state a = run_scene(scene3, 3, 2, 1500), b = run_scene(scene3, 3, 2, 1500);
    same_bits(&a, &b, "3D, two runs with 2 threads");
    state c = run_scene(scene3, 3, 1, 1500);
    double dx = max_diff(a.x, c.x, 3 * a.n);
    print_message("3D, 1 vs 2 threads: max |dx| %.3g m\n", dx);
    assert_true(dx < 1e-12);
    state_free(&a);
    state_free(&b);
    state_free(&c);
}

/* Removing grains between steps (a stage's delete_above) leaves the pair pass's chunks cut
 * for the old count; the next step's first pass, which walks the rows of the chunks each
 * worker ran (gr_first_pass_range), must then fall back to equal slices of the particles
 * that remain. The same stages with one and with two threads agree to round-off (the 1e-12
 * m of one_and_two_threads_agree, reached here at step 1600 with the parallel pass in use
 * on both sides of the removal); a particle skipped or walked twice in a step after the
 * removal would be off by more than 1e-9 m. */
static void threads_after_removal(void **st)
{
    (void)st;
    char text[4096];
    state s[2];
    t_sim t;
    t_sim_open_threads(&t, scene, 1);   /* the step and the count before the removal */
    double dt = gr_sim_dt(t.sim);
    size_t n0 = gr_sim_count(t.sim);
    t_sim_close(&t);
    snprintf(text, sizeof text,
             "%sstages = ( { name = \"fall\"; duration = %.17g; delete_above = 0.1; },\n"
             "  { name = \"after\"; duration = %.17g; } );\n",
             scene, 800 * dt, 800 * dt);
    for (int k = 0; k < 2; k++) {
        t_sim_open_threads(&t, text, k + 1);
        gr_diag d = {0};
        if (gr_run_execute(t.run, &d))
            fail_msg("run failed: %s", d.msg);
        s[k].n = gr_sim_count(t.sim);
        s[k].dim = 2;
        s[k].x = malloc(2 * s[k].n * sizeof(double));
        s[k].v = malloc(2 * s[k].n * sizeof(double));
        assert_non_null(s[k].x);
        assert_non_null(s[k].v);
        for (int a = 0; a < 2; a++) {
            memcpy(s[k].x + a * s[k].n, gr_sim_field(t.sim, GR_FIELD_POSITION, a),
                   s[k].n * sizeof(double));
            memcpy(s[k].v + a * s[k].n, gr_sim_field(t.sim, GR_FIELD_VELOCITY, a),
                   s[k].n * sizeof(double));
        }
        print_message("%d thread(s): %zu of %zu grains left, %zu contacts\n", k + 1, s[k].n, n0,
                      gr_sim_contact_count(t.sim));
        assert_true(s[k].n < n0);   /* the removal happened */
        t_sim_close(&t);
    }
    assert_int_equal(s[0].n, s[1].n);
    double dx = max_diff(s[0].x, s[1].x, 2 * s[0].n);
    print_message("after the removal, 1 vs 2 threads: max |dx| %.3g m\n", dx);
    assert_true(dx < 1e-12);
    state_free(&s[0]);
    state_free(&s[1]);
}

static void wall_candidates_exact(void **st)
{
    (void)st;
    state a = run(1);
    full_scan = 1;
    state b = run(1);
    full_scan = 0;
    same_bits(&a, &b, "candidates against a full scan of every wall");
    state_free(&a);
    state_free(&b);
}

/* Wall contacts looked up by key after a spatial sort: ROW discs of different radii side by
 * side on a moving belt, too far apart ever to touch, listed in a shuffled order, so that the
 * sort at the stage's start leaves index order unlike id order and the floor's contacts
 * arrive out of key order every step (src/engine/walls.c sorts them through a permutation
 * and bisects for each). A disc's motion then depends on its own floor contact and its
 * tangential spring alone, so each disc must match, to the bit, the same disc run alone: a
 * history lost or given to another disc would change its velocity. */
#define ROW 9000   /* above the sort's threshold, GR_SORT_MIN */
static const char *row_scene =
    "dimension = 2;\ngravity = [0.0, -9.81];\n"
    "materials = ( { name = \"glass\"; density = 2500.0; E = 1.0e7; nu = 0.25; } );\n"
    "contact = { normal = { law = \"hertz\"; }; damping = { law = \"tsuji\"; e = 0.5; };\n"
    "  tangential = { law = \"coulomb\"; mu = 0.5; }; };\n"
    "walls = ( { name = \"floor\"; law = \"belt\"; point = [0.0, 0.0]; normal = [0.0, 1.0];\n"
    "            speed = 0.05; } );\n"
    "particles = ( { generator = \"file\"; path = \"%s\"; material = \"glass\"; } );\n"
    "time = { step = 1.0e-5; duration = 0.004; };\n";

static double row_radius(int k) { return 0.001 + 0.001 * (double)((k * 7919) % 1000) / 1000.0; }

/* the scene with the discs ks[0..n) at x = 6 mm k, each sunk 2 % of its radius into the floor */
static void row_run(t_sim *t, const char *name, const int *ks, int n)
{
    size_t cap = 80 * (size_t)n + 16;   /* three %.17g numbers a line */
    char *csv = malloc(cap), *text = malloc(1024);
    assert_non_null(csv);
    assert_non_null(text);
    size_t len = (size_t)snprintf(csv, cap, "x,y,r\n");
    for (int q = 0; q < n; q++) {
        double r = row_radius(ks[q]);
        len += (size_t)snprintf(csv + len, cap - len, "%.17g,%.17g,%.17g\n", 0.006 * ks[q],
                                0.98 * r, r);
    }
    snprintf(text, 1024, row_scene, t_write(name, csv));
    t_sim_run(t, text);
    free(csv);
    free(text);
}

static void wall_history_after_sort(void **st)
{
    (void)st;
    int *ks = malloc(ROW * sizeof *ks);
    assert_non_null(ks);
    for (int k = 0; k < ROW; k++)
        ks[k] = k;
    unsigned long long s = 12345;
    for (int k = ROW - 1; k > 0; k--) {   /* Fisher-Yates with a fixed LCG */
        s = s * 6364136223846793005ull + 1442695040888963407ull;
        int q = (int)((s >> 33) % (unsigned long long)(k + 1)), tmp = ks[k];
        ks[k] = ks[q];
        ks[q] = tmp;
    }
    t_sim all;
    row_run(&all, "row_all.csv", ks, ROW);
    const int32_t *id = gr_sim_ids(all.sim);
    size_t moved = 0;   /* particles the sort moved: the test needs index order unlike id order */
    for (size_t i = 0; i < ROW; i++)
        moved += id[i] != (int32_t)i;
    assert_true(moved > ROW / 2);
    int checked = 0;
    for (size_t i = 0; i < ROW; i += ROW / 7) {
        int k = ks[id[i]];   /* the disc's place on the row */
        t_sim one;
        row_run(&one, "row_one.csv", &k, 1);
        for (gr_field f = GR_FIELD_POSITION; f <= GR_FIELD_VELOCITY; f++)
            for (int a = 0; a < 2; a++) {
                double x = gr_sim_field(all.sim, f, a)[i], y = gr_sim_field(one.sim, f, a)[0];
                if (memcmp(&x, &y, sizeof x))
                    fail_msg("disc %d (id %d), field %d axis %d: %.17g in the row, %.17g alone",
                             k, id[i], (int)f, a, x, y);
            }
        double wa = gr_sim_field(all.sim, GR_FIELD_OMEGA, 2)[i];
        double wo = gr_sim_field(one.sim, GR_FIELD_OMEGA, 2)[0];
        if (memcmp(&wa, &wo, sizeof wa) || wo == 0)   /* the belt set it spinning */
            fail_msg("disc %d: spin %.17g in the row, %.17g alone", k, wa, wo);
        t_sim_close(&one);
        checked++;
    }
    print_message("%d of %d discs, %zu moved by the sort: each as alone, to the bit\n", checked,
                  ROW, moved);
    t_sim_close(&all);
    free(ks);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(two_threads_repeat),
        cmocka_unit_test(four_threads_repeat),
        cmocka_unit_test(one_and_two_threads_agree),
        cmocka_unit_test(three_d_threads),
        cmocka_unit_test(threads_after_removal),
        cmocka_unit_test(wall_candidates_exact),
        cmocka_unit_test(wall_history_after_sort),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
