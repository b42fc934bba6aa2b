/* A run that starts from another's packing (gr_run_execute_until, gr_run_adopt), the way
 * granite ab gives every variant the same packing, and replicates by seed
 * (gr_scenario_shift_seeds):
 * - the same scenario, packed, then adopted by a fresh run, ends bit for bit where one
 *   uninterrupted run ends (the adopted state, its contact history and forces are the ones
 *   the stage loop would have continued with);
 * - another law (no rolling resistance: a different history layout) adopts the packing and
 *   runs on from the same particles;
 * - a scene with another wall, a run that has started, and a packing with no stage left are
 *   refused with a message saying why;
 * - replicate 1 is another packing, replicate 0 the scenario itself. */
#include "support.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static const char *scene =
    "dimension = 2; gravity = [0.0, -9.81];\n"
    "materials = ( { name = \"g\"; density = 2500.0; E = 1.0e7; nu = 0.25; } );\n"
    "contact = { normal = { law = \"hertz\"; }; damping = { law = \"tsuji\"; e = 0.5; };\n"
    "  tangential = { law = \"coulomb\"; mu = 0.5; }; rolling = { law = \"a\"; mu_r = 0.3; }; };\n"
    "walls = (\n"
    "  { name = \"AB\"; law = \"belt\"; point = [-0.04, 0.0]; normal = [1.0, 0.0]; speed = 0.05; },\n"
    "  { name = \"BC\"; law = \"belt\"; point = [0.0, 0.0]; normal = [0.0, 1.0]; speed = 0.05; },\n"
    "  { name = \"CD\"; law = \"belt\"; point = [0.04, 0.0]; normal = [-1.0, 0.0]; speed = 0.05; }\n"
    "%s);\n"
    "particles = ( { generator = \"random\"; count = 150; min = [-0.04, 0.0]; max = [0.04, 0.08];\n"
    "  radius = [0.002, 0.003]; seed = 5; material = \"g\"; } );\n"
    "time = { step = \"auto\"; fraction = 0.2; };\n"
    "output = { every = 0.02; };\n"
    "stages = (\n"
    "  { name = \"packing\"; duration = 0.12; cache = true;\n"
    "    walls = { AB = { speed = 0.0; }; BC = { speed = 0.0; }; CD = { speed = 0.0; }; }; },\n"
    "  { name = \"loading\"; duration = 0.06; } );\n";

typedef struct opened {
    gr_registry *reg;
    gr_scenario *sc;
    gr_run *run;
} opened;

static void open_run(opened *o, const char *extra_wall, const char *set, long seed,
                     const char *cache)
{
    char text[4096];
    snprintf(text, sizeof text, scene, extra_wall ? extra_wall : "");
    gr_diag d = {0};
    memset(o, 0, sizeof *o);
    assert_int_equal(gr_registry_open(NULL, &o->reg, &d), 0);
    const char *sets[1] = {set};
    if (gr_scenario_load("adopt.cfg", text, sets, set ? 1 : 0, &o->sc, &d) ||
        gr_scenario_shift_seeds(o->sc, seed, &d))
        fail_msg("%s", d.msg);
    gr_run_options opt = {.threads = 1, .cache_dir = cache, .log = stderr};
    if (gr_run_create(o->sc, o->reg, &opt, &o->run, &d))
        fail_msg("%s", d.msg);
}

static void close_run(opened *o)
{
    gr_run_destroy(o->run);
    gr_scenario_free(o->sc);
    gr_registry_close(o->reg);
}

/* x, y by particle id (ids are 0..n-1 here) */
static double *positions(gr_run *run, size_t *n)
{
    gr_sim *sim = gr_run_sim(run);
    *n = gr_sim_count(sim);
    double *xy = calloc(2 * (*n + 150), sizeof *xy);
    const int32_t *id = gr_sim_ids(sim);
    for (size_t i = 0; i < *n; i++)
        for (int a = 0; a < 2; a++)
            xy[2 * id[i] + a] = gr_sim_field(sim, GR_FIELD_POSITION, a)[i];
    return xy;
}

static void execute(gr_run *run)
{
    gr_diag d = {0};
    if (gr_run_execute(run, &d))
        fail_msg("%s", d.msg);
}

/* the packing of `cache`, up to the end of its stage */
static void packed(opened *base, const char *cache)
{
    gr_diag d = {0};
    open_run(base, NULL, NULL, 0, cache);
    assert_int_equal(gr_run_packing_stage(base->run), 0);
    if (gr_run_execute_until(base->run, gr_run_packing_stage(base->run) + 1, &d))
        fail_msg("%s", d.msg);
}

static void same_scene_same_end(void **state)
{
    (void)state;
    const char *cache = t_tmpdir();
    opened plain, base, v;
    open_run(&plain, NULL, NULL, 0, cache);
    execute(plain.run);   /* packs, saves the packing, loads */
    packed(&base, cache);
    open_run(&v, NULL, NULL, 0, NULL);
    gr_diag d = {0};
    if (gr_run_adopt(v.run, base.run, &d))
        fail_msg("%s", d.msg);
    t_close_rel("time at the adoption", gr_sim_time(gr_run_sim(v.run)),
                gr_sim_time(gr_run_sim(base.run)), 0);
    execute(v.run);
    size_t na, nb;
    double *a = positions(plain.run, &na), *b = positions(v.run, &nb);
    assert_int_equal(na, nb);
    assert_true(gr_sim_steps(gr_run_sim(plain.run)) == gr_sim_steps(gr_run_sim(v.run)));
    if (memcmp(a, b, 2 * na * sizeof *a))
        fail_msg("the adopted run did not end where the uninterrupted one did");
    free(a);
    free(b);
    close_run(&v);
    close_run(&base);
    close_run(&plain);
}

static void other_law_same_start(void **state)
{
    (void)state;
    const char *cache = t_tmpdir();
    opened base, v;
    packed(&base, cache);
    size_t n0, n1;
    double *p0 = positions(base.run, &n0);
    open_run(&v, NULL, "contact.rolling.law=none", 0, NULL);
    gr_diag d = {0};
    if (gr_run_adopt(v.run, base.run, &d))
        fail_msg("%s", d.msg);
    double *p1 = positions(v.run, &n1);
    assert_int_equal(n0, n1);
    assert_memory_equal(p0, p1, 2 * n0 * sizeof *p0);
    execute(v.run);
    assert_int_equal(gr_sim_count(gr_run_sim(v.run)), n0);
    free(p0);
    free(p1);
    close_run(&v);
    close_run(&base);
}

static void refusals(void **state)
{
    (void)state;
    const char *cache = t_tmpdir();
    opened base, v;
    packed(&base, cache);
    gr_diag d = {0};
    open_run(&v, ",\n  { name = \"top\"; law = \"wall\"; point = [0.0, 0.3]; "
             "normal = [0.0, -1.0]; }", NULL, 0, NULL);
    assert_int_not_equal(gr_run_adopt(v.run, base.run, &d), 0);
    assert_non_null(strstr(d.msg, "number of walls"));
    close_run(&v);
    open_run(&v, NULL, NULL, 0, NULL);   /* a run that has started */
    assert_int_equal(gr_run_execute_until(v.run, 1, &d), 0);
    assert_int_not_equal(gr_run_adopt(v.run, base.run, &d), 0);
    assert_non_null(strstr(d.msg, "before it starts"));
    close_run(&v);
    execute(base.run);   /* nothing left to continue from */
    open_run(&v, NULL, NULL, 0, NULL);
    assert_int_not_equal(gr_run_adopt(v.run, base.run, &d), 0);
    assert_non_null(strstr(d.msg, "has run every stage"));
    close_run(&v);
    close_run(&base);
}

static void replicates(void **state)
{
    (void)state;
    opened a, b, c;
    open_run(&a, NULL, NULL, 0, NULL);
    open_run(&b, NULL, NULL, 1, NULL);
    open_run(&c, NULL, "particles.[0].seed=5", 0, NULL);
    size_t na, nb, nc;
    double *pa = positions(a.run, &na), *pb = positions(b.run, &nb), *pc = positions(c.run, &nc);
    assert_true(na == nb && na == nc);
    if (!memcmp(pa, pb, 2 * na * sizeof *pa))
        fail_msg("replicate 1 placed the particles as replicate 0 did");
    assert_memory_equal(pa, pc, 2 * na * sizeof *pa);
    free(pa);
    free(pb);
    free(pc);
    close_run(&a);
    close_run(&b);
    close_run(&c);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(same_scene_same_end),
        cmocka_unit_test(other_law_same_start),
        cmocka_unit_test(refusals),
        cmocka_unit_test(replicates),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
