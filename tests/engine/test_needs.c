/* Only the physics a scene calls for: the union of the loaded laws' needs decides what the
 * core allocates and which passes run. Everything here goes through the embedding API.
 *
 * - A frictionless, rolling-free scene (hertz + tsuji, a floor, gravity) has no spin, no
 *   torque and no contact history: gr_sim_has_field says 0 and the field pointers are NULL,
 *   also after the neighbour list and the wall contacts exist. 2D stores no z.
 * - Each law that needs them brings them back: coulomb (tangential force: spin, torque,
 *   history), rolling a (spin and torque, no history), rolling c (history), and a wall whose
 *   own chain has friction while the pairs have none (history and spin, kept per wall).
 * - Loading coulomb and rolling a inert (mu = 0, mu_r = 0) costs spin and history but no
 *   physics: positions and velocities stay bit-identical to the frictionless scene.
 * - `granite check` (gr_run_describe) prints the same fields and passes.
 * - rolling "a" without its clamp asks for no contact bounds (GR_EXT_NEEDS): no
 *   contact-bounds pass, where the clamped law has one.
 * - Wall totals are summed only when an output reads them: with output.walls = false and no
 *   figures the totals stay zero while the floor still holds the particles up. */
#include "t_scene.h"

#include <string.h>

/* 2D: a 6 x 3 lattice of 2 mm grains resting on a floor, walls from line 2 on */
static const char *scene_head =
    "dimension = 2;\n"
    "gravity = [0.0, -9.81];\n"
    "materials = ( { name = \"glass\"; density = 2500.0; E = 1.0e7; nu = 0.25; } );\n";
static const char *scene_body =
    "walls = ( { name = \"floor\"; law = \"wall\"; point = [0.0, 0.0]; normal = [0.0, 1.0];%s } );\n"
    "particles = ( { generator = \"lattice\"; min = [-0.012, 0.0]; max = [0.012, 0.012];\n"
    "                radius = [0.0019, 0.002]; jitter = 0.1; seed = 3; } );\n"
    "time = { fraction = 0.2; duration = 0.02; };\n"
    "output = { vtk = false; figures = false; walls = %s; every = 0.01; };\n";

#define FRICTIONLESS "normal = { law = \"hertz\"; }; damping = { law = \"tsuji\"; e = 0.5; };"

static char *scene(const char *chain, const char *wall_extra, const char *walls_out)
{
    sbuf b = {0};
    sb_add(&b, "%scontact = { %s };\n", scene_head, chain);
    sb_add(&b, scene_body, wall_extra ? wall_extra : "", walls_out ? walls_out : "true");
    return b.s;
}

static t_sim open_scene(const char *chain, const char *wall_extra)
{
    char *text = scene(chain, wall_extra, NULL);
    t_sim t;
    t_sim_open(&t, text, NULL, 0);
    free(text);
    return t;
}

/* the fields the scene allocated, with the pointer the API hands out for each axis */
static void expect_spin(const gr_sim *sim, int want)
{
    int dim = gr_sim_dim(sim);
    assert_int_equal(gr_sim_has_field(sim, GR_FIELD_OMEGA) != 0, want);
    assert_int_equal(gr_sim_has_field(sim, GR_FIELD_TORQUE) != 0, want);
    for (int a = 0; a < 3; a++) {
        /* 2D keeps the z component only */
        int exists = want && (dim == 3 || a == 2);
        assert_int_equal(gr_sim_field(sim, GR_FIELD_OMEGA, a) != NULL, exists);
        assert_int_equal(gr_sim_field(sim, GR_FIELD_TORQUE, a) != NULL, exists);
    }
}

static void expect_translation(const gr_sim *sim)
{
    int dim = gr_sim_dim(sim);
    for (int a = 0; a < 3; a++) {
        assert_int_equal(gr_sim_field(sim, GR_FIELD_POSITION, a) != NULL, a < dim);
        assert_int_equal(gr_sim_field(sim, GR_FIELD_VELOCITY, a) != NULL, a < dim);
        assert_int_equal(gr_sim_field(sim, GR_FIELD_FORCE, a) != NULL, a < dim);
    }
    assert_non_null(gr_sim_field(sim, GR_FIELD_RADIUS, 0));
    assert_non_null(gr_sim_field(sim, GR_FIELD_MASS, 0));
}

/* what gr_run_describe (granite check) prints, in a malloc'd string */
static char *describe(const gr_run *run)
{
    FILE *f = tmpfile();
    assert_non_null(f);
    gr_run_describe(run, f);
    long len = ftell(f);
    assert_true(len > 0);
    char *buf = malloc((size_t)len + 1);
    assert_non_null(buf);
    rewind(f);
    assert_int_equal(fread(buf, 1, (size_t)len, f), (size_t)len);
    buf[len] = 0;
    fclose(f);
    return buf;
}

static const char *line_of(const char *text, const char *head)
{
    const char *l = strstr(text, head);
    if (!l)
        fail_msg("no '%s' line in:\n%s", head, text);
    return l;
}

static void print_line(const char *text, const char *head)
{
    const char *l = line_of(text, head);
    print_message("%.*s\n", (int)strcspn(l, "\n"), l);
}

/* does the line starting with head contain what? */
static int line_has(const char *text, const char *head, const char *what)
{
    const char *l = line_of(text, head), *end = strchr(l, '\n');
    const char *hit = strstr(l, what);
    return hit && (!end || hit < end);
}

static void frictionless_allocates_nothing(void **state)
{
    (void)state;
    t_sim t = open_scene(FRICTIONLESS, NULL);
    expect_translation(t.sim);
    expect_spin(t.sim, 0);
    assert_false(gr_sim_has_field(t.sim, GR_FIELD_HISTORY));
    t_step(t.sim, 200);   /* the pair list and the floor contacts now exist */
    print_message("frictionless: %zu particles, %zu pair contacts after 200 steps\n",
                  gr_sim_count(t.sim), gr_sim_contact_count(t.sim));
    assert_true(gr_sim_contact_count(t.sim) > 0);   /* contacts, yet no history for them */
    expect_spin(t.sim, 0);
    assert_false(gr_sim_has_field(t.sim, GR_FIELD_HISTORY));
    char *out = describe(t.run);
    print_line(out, "fields");
    assert_false(line_has(out, "fields", "omega"));
    assert_false(line_has(out, "fields", "history"));
    assert_false(line_has(out, "passes", "spin-integration"));
    assert_true(line_has(out, "passes", "gravity"));
    assert_true(line_has(out, "passes", "wall-contacts"));
    assert_true(line_has(out, "passes", "wall-measurement(walls.csv)"));
    free(out);
    t_sim_close(&t);
}

typedef struct law_case {
    const char *what, *chain, *wall_extra;
    int spin, history;
} law_case;

static void laws_bring_their_fields(void **state)
{
    (void)state;
    const law_case cases[] = {
        {"coulomb", FRICTIONLESS " tangential = { law = \"coulomb\"; mu = 0.5; };", NULL, 1, 1},
        {"rolling a", FRICTIONLESS " rolling = { law = \"a\"; mu_r = 0.3; };", NULL, 1, 0},
        {"rolling c", FRICTIONLESS " rolling = { law = \"c\"; mu_r = 0.3; };", NULL, 1, 1},
        /* the pairs are frictionless; only the floor's own chain has friction */
        {"wall-only coulomb", FRICTIONLESS,
         " contact = { normal = { law = \"hertz\"; }; tangential = { law = \"coulomb\"; "
         "mu = 0.5; }; };", 1, 1},
    };
    for (size_t k = 0; k < sizeof cases / sizeof *cases; k++) {
        const law_case *c = &cases[k];
        t_sim t = open_scene(c->chain, c->wall_extra);
        t_step(t.sim, 50);
        print_message("%s: omega %d torque %d history %d\n", c->what,
                      gr_sim_has_field(t.sim, GR_FIELD_OMEGA),
                      gr_sim_has_field(t.sim, GR_FIELD_TORQUE),
                      gr_sim_has_field(t.sim, GR_FIELD_HISTORY));
        expect_translation(t.sim);
        expect_spin(t.sim, c->spin);
        assert_int_equal(gr_sim_has_field(t.sim, GR_FIELD_HISTORY) != 0, c->history);
        char *out = describe(t.run);
        assert_int_equal(line_has(out, "fields", "omega[1] torque[1]"), c->spin);
        assert_int_equal(line_has(out, "fields", "history"), c->history);
        assert_int_equal(line_has(out, "passes", "spin-integration"), c->spin);
        /* ABI 1.1 state_size_2d: the 2D spring is one signed length and the last kt, 16
         * bytes per pair, where 3D keeps 32 (spin_in_3d) */
        if (!strcmp(c->what, "coulomb"))
            assert_true(line_has(out, "fields", "history[16 B/contact]"));
        free(out);
        t_sim_close(&t);
    }
}

/* 3D: spin has three components */
static void spin_in_3d(void **state)
{
    (void)state;
    const char *text =
        "dimension = 3;\n"
        "materials = ( { name = \"glass\"; density = 2500.0; E = 1.0e7; nu = 0.25; } );\n"
        "contact = { normal = { law = \"hertz\"; }; tangential = { law = \"coulomb\"; }; };\n"
        "particles = ( { generator = \"points\"; x = [0.0, 0.0, 0.0, 0.01, 0.0, 0.0]; "
        "r = [0.004, 0.004]; } );\n"
        "time = { duration = 0.001; };\n";
    t_sim t;
    t_sim_open(&t, text, NULL, 0);
    expect_translation(t.sim);
    expect_spin(t.sim, 1);
    assert_true(gr_sim_has_field(t.sim, GR_FIELD_HISTORY));
    char *out = describe(t.run);
    assert_true(line_has(out, "fields", "history[32 B/contact]"));   /* the 3-vector spring */
    free(out);
    t_sim_close(&t);
}

/* Inert laws change no translation: with mu = 0 and mu_r = 0 the tangential force and the
 * rolling torque are exactly zero, so every sum of forces is the same sum in the same order
 * and the trajectories are equal to the last bit. */
static void inert_laws_same_physics(void **state)
{
    (void)state;
    t_sim bare = open_scene(FRICTIONLESS, NULL);
    t_sim inert = open_scene(FRICTIONLESS " tangential = { law = \"coulomb\"; mu = 0.0; };"
                             " rolling = { law = \"a\"; mu_r = 0.0; };", NULL);
    expect_spin(inert.sim, 1);
    assert_true(gr_sim_has_field(inert.sim, GR_FIELD_HISTORY));
    t_step(bare.sim, 400);
    t_step(inert.sim, 400);
    size_t n = gr_sim_count(bare.sim);
    assert_int_equal(gr_sim_count(inert.sim), n);
    size_t differ = 0;
    for (int a = 0; a < 2; a++) {
        const double *x0 = gr_sim_field(bare.sim, GR_FIELD_POSITION, a);
        const double *x1 = gr_sim_field(inert.sim, GR_FIELD_POSITION, a);
        const double *v0 = gr_sim_field(bare.sim, GR_FIELD_VELOCITY, a);
        const double *v1 = gr_sim_field(inert.sim, GR_FIELD_VELOCITY, a);
        for (size_t i = 0; i < n; i++)
            differ += memcmp(&x0[i], &x1[i], sizeof *x0) != 0 || memcmp(&v0[i], &v1[i],
                                                                         sizeof *v0) != 0;
    }
    print_message("inert coulomb + rolling a: %zu of %zu coordinates differ after 400 steps\n",
                  differ, 2 * n);
    assert_int_equal(differ, 0);
    /* the spin the inert laws carry stays zero: no torque ever acts */
    const double *w = gr_sim_field(inert.sim, GR_FIELD_OMEGA, 2);
    for (size_t i = 0; i < n; i++)
        assert_true(w[i] == 0.0);
    t_sim_close(&bare);
    t_sim_close(&inert);
}

/* a run writing into a folder, with output.walls as given; returns the floor's totals */
static gr_wall_stats run_to_folder(const char *walls_out, double *ysum)
{
    char *text = scene(FRICTIONLESS, NULL, walls_out);
    gr_diag d = {0};
    gr_registry *reg = NULL;
    gr_scenario *sc = NULL;
    gr_run *run = NULL;
    gr_sim *sim = NULL;
    gr_run_options opt = {.out_dir = t_tmpdir()};
    int rc = gr_registry_open(NULL, &reg, &d);
    if (!rc)
        rc = gr_scenario_load("needs.cfg", text, NULL, 0, &sc, &d);
    if (!rc)
        rc = t_run_create(sc, reg, &opt, &run, &sim, &d);
    if (!rc)
        rc = gr_run_execute(run, &d);
    free(text);
    if (rc)
        fail_msg("run failed: %s", d.msg);
    gr_wall_stats st;
    assert_int_equal(gr_sim_wall_stats(sim, 0, &st), GR_OK);
    const double *y = gr_sim_field(sim, GR_FIELD_POSITION, 1);
    *ysum = 0;
    for (size_t i = 0; i < gr_sim_count(sim); i++)
        *ysum += y[i];
    gr_run_destroy(run);
    gr_scenario_free(sc);
    gr_registry_close(reg);
    return st;
}

static void wall_totals_only_when_asked(void **state)
{
    (void)state;
    double y_on, y_off;
    gr_wall_stats on = run_to_folder("true", &y_on);
    gr_wall_stats off = run_to_folder("false", &y_off);
    print_message("floor with walls.csv: %d contacts, sum f.n = %g N; without: %d, %g N\n",
                  on.contacts, on.fn, off.contacts, off.fn);
    assert_true(on.contacts > 0 && on.fn > 0);
    assert_int_equal(off.contacts, 0);
    assert_true(off.fn == 0.0);
    /* the floor pushed all the same: the particles end where the measured run left them */
    assert_true(y_on == y_off);
    char *text = scene(FRICTIONLESS, NULL, "false");
    t_sim t;
    t_sim_open(&t, text, NULL, 0);
    free(text);
    char *out = describe(t.run);
    print_line(out, "passes");
    assert_false(line_has(out, "passes", "wall-measurement"));
    free(out);
    t_sim_close(&t);
}

/* GR_EXT_NEEDS: rolling "a" asks for the contact bounds (and ieff) only with its clamp, so a
 * scene with the raw law has no contact-bounds pass; both still roll */
static void raw_rolling_skips_bounds(void **state)
{
    (void)state;
    for (int clamp = 0; clamp <= 1; clamp++) {
        char chain[256];
        snprintf(chain, sizeof chain, FRICTIONLESS " rolling = { law = \"a\"; mu_r = 0.3; "
                 "clamp = %s; };", clamp ? "true" : "false");
        t_sim t = open_scene(chain, NULL);
        t_step(t.sim, 50);
        expect_spin(t.sim, 1);
        char *out = describe(t.run);
        print_message("clamp %d:\n", clamp);
        print_line(out, "passes");
        assert_int_equal(line_has(out, "passes", "contact-bounds"), clamp);
        free(out);
        t_sim_close(&t);
    }
    t_sim t = open_scene(FRICTIONLESS, NULL);   /* and none without a law that asks */
    char *out = describe(t.run);
    assert_false(line_has(out, "passes", "contact-bounds"));
    free(out);
    t_sim_close(&t);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(frictionless_allocates_nothing),
        cmocka_unit_test(laws_bring_their_fields),
        cmocka_unit_test(spin_in_3d),
        cmocka_unit_test(inert_laws_same_physics),
        cmocka_unit_test(wall_totals_only_when_asked),
        cmocka_unit_test(raw_rolling_skips_bounds),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
