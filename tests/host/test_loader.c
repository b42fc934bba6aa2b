/* The plugin loader: plugins are found by (kind, name) on the search path, their parameters
 * parsed from a scenario reach create(), and a module that breaks the ABI contract is refused
 * with a message naming its file (and, for version mismatches, both versions).
 *
 * Each fixture in tests/fixtures/plugins/<stem>.c is built alone into
 * GR_TEST_PLUGIN_DIR/<stem>/, so a test puts exactly the modules it wants on the path. */
#include "support.h"
#include "cli.h"

#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* the folder of one fixture (static buffer, one of four in turn) */
static const char *fx_dir(const char *stem)
{
    static char buf[4][PATH_MAX];
    static int next;
    char *b = buf[next++ % 4];
    snprintf(b, PATH_MAX, "%s/%s", GR_TEST_PLUGIN_DIR, stem);
    return b;
}

/* the file as the loader names it: it resolves links, so compare against realpath */
static const char *fx_file(const char *stem)
{
    static char buf[4][PATH_MAX];
    static int next;
    char path[PATH_MAX], *b = buf[next++ % 4];
    snprintf(path, sizeof path, "%s/%s.so", fx_dir(stem), stem);
    if (!realpath(path, b))
        fail_msg("fixture %s is not built (%s)", stem, path);
    return b;
}

static void assert_has(const char *text, const char *part)
{
    if (!strstr(text, part))
        fail_msg("expected \"%s\" in:\n%s", part, text);
}

/* ---- found by name ----------------------------------------------------------------------- */

static void good_found_by_kind_and_name(void **state)
{
    (void)state;
    gr_diag d = {0};
    gr_registry *reg;
    assert_int_equal(gr_registry_open(fx_dir("fx_good"), &reg, &d), GR_OK);
    const char *fn = NULL, *fr = NULL, *fh = NULL;
    const gr_plugin *n = gr_registry_find(reg, GR_KIND_NORMAL, "fx-good", &fn);
    const gr_plugin *r = gr_registry_find(reg, GR_KIND_ROLLING, "fx-good", &fr);
    assert_non_null(n);
    assert_non_null(r);
    /* one module, two descriptors, one name under two kinds */
    assert_ptr_not_equal(n, r);
    assert_string_equal(fn, fx_file("fx_good"));
    assert_string_equal(fr, fx_file("fx_good"));
    assert_string_equal(n->version, "0.7.1");
    assert_int_equal(n->kind, GR_KIND_NORMAL);
    assert_int_equal(r->kind, GR_KIND_ROLLING);
    assert_null(gr_registry_find(reg, GR_KIND_DAMPING, "fx-good", NULL));
    /* extra folders add to the bundled plugins, they do not replace them */
    assert_non_null(gr_registry_find(reg, GR_KIND_NORMAL, "hertz", &fh));
    assert_null(strstr(fh, GR_TEST_PLUGIN_DIR));
    print_message("fx-good (normal, rolling) from %s; hertz from %s; %zu plugins indexed\n", fn,
                  fh, gr_registry_count(reg));
    gr_registry_close(reg);

    /* without the folder it is not there: the path, not luck, made it visible */
    assert_int_equal(gr_registry_open(NULL, &reg, &d), GR_OK);
    assert_null(gr_registry_find(reg, GR_KIND_NORMAL, "fx-good", NULL));
    gr_registry_close(reg);
}

/* Two particles overlapping by delta, no gravity: the force fx-good gives must be
 * factor * k * delta with the scenario's k and factor, not the defaults (k = 1000, factor
 * = 1). The first step moves them apart a little; the force is evaluated at the new positions,
 * so delta is recomputed from them. Tolerance 1e-12: the same arithmetic, only round-off. */
static const char *good_scene =
    "dimension = 2;\n"
    "gravity = [0.0, 0.0];\n"
    "materials = ( { name = \"glass\"; density = 2500.0; E = 1.0e7; nu = 0.25; } );\n"
    "contact = { normal = { law = \"fx-good\"; k = 250.0; factor = 3; }; };\n"
    "particles = ( { generator = \"points\"; x = [0.0, 0.0, 0.009, 0.0];\n"
    "                r = [0.005, 0.005]; material = \"glass\"; } );\n"
    "checks = { initial = false; };\n"   /* the overlap of 0.2 r is the contact tested */
    "time = { step = 1.0e-6; duration = 1.0e-5; };\n";

static void good_params_reach_create(void **state)
{
    (void)state;
    gr_diag d = {0};
    gr_registry *reg;
    gr_scenario *sc;
    gr_run *run;
    gr_sim *sim;
    gr_run_options opt = {0};
    assert_int_equal(gr_registry_open(fx_dir("fx_good"), &reg, &d), GR_OK);
    assert_int_equal(gr_scenario_load("good.cfg", good_scene, NULL, 0, &sc, &d), GR_OK);
    if (t_run_create(sc, reg, &opt, &run, &sim, &d))
        fail_msg("%s", d.msg);
    assert_int_equal(gr_sim_step(sim, 1, &d), GR_OK);
    const double *x = gr_sim_field(sim, GR_FIELD_POSITION, 0);
    const double *f = gr_sim_field(sim, GR_FIELD_FORCE, 0);
    double delta = 0.010 - (x[1] - x[0]);
    assert_true(delta > 0);
    /* particle 1 sits at +x of particle 0, so the repulsion pushes it towards +x */
    t_close_rel("force on particle 1 (N)", f[1], 3 * 250.0 * delta, 1e-12);
    t_close_rel("force on particle 0 (N)", f[0], -3 * 250.0 * delta, 1e-12);
    /* no law needs spin: none is allocated */
    assert_false(gr_sim_has_field(sim, GR_FIELD_OMEGA));
    gr_run_destroy(run);
    gr_scenario_free(sc);
    gr_registry_close(reg);
}

static void good_params_shown_by_check(void **state)
{
    (void)state;
    char env[PATH_MAX + 32], args[PATH_MAX + 16], *out;
    snprintf(env, sizeof env, "GRANITE_PLUGIN_PATH=%s", fx_dir("fx_good"));
    snprintf(args, sizeof args, "check %s", t_write("good.cfg", good_scene));
    assert_int_equal(t_cli(env, args, &out), EXIT_OK);
    char line[PATH_MAX + 64];
    snprintf(line, sizeof line, "normal     fx-good 0.7.1  %s", fx_file("fx_good"));
    assert_has(out, line);
    assert_has(out, "k = 250 N/m\n");
    assert_has(out, "factor = 3 1\n");
    assert_has(out, "label = \"plain\" 1 (default)\n");
    free(out);
}

/* the core checks a fixture's parameters exactly as a bundled plugin's */
static void good_param_errors(void **state)
{
    (void)state;
    static const struct {
        const char *from, *to, *expect;
    } cases[] = {
        {"factor = 3;", "factor = 2.5;", "good.cfg:4: normal 'fx-good': 'factor' must be an "
                                         "integer"},
        {"factor = 3;", "factor = 11;", "good.cfg:4: normal 'fx-good': 'factor' must be in "
                                        "[1, 10] (got 11)"},
        {"k = 250.0;", "kk = 250.0;", "good.cfg:4: normal 'fx-good': unknown parameter 'kk' "
                                      "(known: k, factor, label)"},
        {"k = 250.0;", "label = 7;", "good.cfg:4: normal 'fx-good': 'label' must be a string"},
    };
    char env[PATH_MAX + 32], args[PATH_MAX + 16], text[2048], *out;
    snprintf(env, sizeof env, "GRANITE_PLUGIN_PATH=%s", fx_dir("fx_good"));
    for (size_t k = 0; k < sizeof cases / sizeof *cases; k++) {
        const char *at = strstr(good_scene, cases[k].from);
        assert_non_null(at);
        snprintf(text, sizeof text, "%.*s%s%s", (int)(at - good_scene), good_scene, cases[k].to,
                 at + strlen(cases[k].from));
        const char *path = t_write("good.cfg", text);
        snprintf(args, sizeof args, "check %s", path);
        int rc = t_cli(env, args, &out);
        print_message("%s -> exit %d: %s", cases[k].to, rc, out);
        assert_int_equal(rc, EXIT_INPUT);
        char want[PATH_MAX + 200];
        snprintf(want, sizeof want, "%.*s%s", (int)(strlen(path) - strlen("good.cfg")), path,
                 cases[k].expect);
        assert_has(out, want);
        free(out);
    }
}

/* ---- search path ------------------------------------------------------------------------- */

static void ltdl_library_path_honoured(void **state)
{
    (void)state;
    char env[PATH_MAX + 32], *out;
    assert_int_not_equal(t_cli(NULL, "plugins fx-good", &out), EXIT_OK);
    free(out);
    snprintf(env, sizeof env, "LTDL_LIBRARY_PATH=%s", fx_dir("fx_good"));
    assert_int_equal(t_cli(env, "plugins fx-good", &out), EXIT_OK);
    char want[PATH_MAX + 16];
    snprintf(want, sizeof want, "file: %s", fx_file("fx_good"));
    assert_has(out, want);
    assert_has(out, "normal plugin 'fx-good' 0.7.1");
    assert_has(out, "rolling plugin 'fx-good' 0.7.1");
    free(out);
}

/* a missing folder on the path is no error; the same folder twice is not a duplicate */
static void plugin_path_lists(void **state)
{
    (void)state;
    char env[3 * PATH_MAX], *out;
    snprintf(env, sizeof env, "GRANITE_PLUGIN_PATH=/nonexistent/granite:%s:%s",
             fx_dir("fx_good"), fx_dir("fx_good"));
    assert_int_equal(t_cli(env, "plugins --kind normal", &out), EXIT_OK);
    assert_has(out, "fx-good");
    free(out);
    /* both variables at once, the same module through each */
    snprintf(env, sizeof env, "GRANITE_PLUGIN_PATH=%s LTDL_LIBRARY_PATH=%s", fx_dir("fx_good"),
             fx_dir("fx_good"));
    assert_int_equal(t_cli(env, "plugins fx-good", &out), EXIT_OK);
    free(out);
}

/* ---- refused modules --------------------------------------------------------------------- */

/* stem's folder alone on the path: the file is skipped, not fatal. The CLI warns naming the
 * file and why (exit 0, the other plugins listed); the embedding API opens the registry and
 * lists the same words among its problems; a scenario that asks for the plugin the file
 * would have provided (law) fails with EXIT_PLUGIN and the reason. */
static void expect_refused(const char *stem, const char *law, const char *const *parts,
                           int nparts)
{
    char env[PATH_MAX + 32], *out;
    snprintf(env, sizeof env, "GRANITE_PLUGIN_PATH=%s", fx_dir(stem));
    int rc = t_cli(env, "plugins", &out);
    print_message("%s: exit %d: %s", stem, rc, out);
    assert_int_equal(rc, EXIT_OK);
    assert_has(out, "warning: skipped");
    assert_has(out, fx_file(stem));
    assert_has(out, "hertz");
    for (int k = 0; k < nparts; k++)
        assert_has(out, parts[k]);
    free(out);

    gr_diag d = {0};
    gr_registry *reg = NULL;
    assert_int_equal(gr_registry_open(fx_dir(stem), &reg, &d), GR_OK);
    assert_true(gr_registry_problem_count(reg) >= 1);
    const char *msg = gr_registry_problem(reg, 0);
    assert_has(msg, fx_file(stem));
    for (int k = 0; k < nparts; k++)
        assert_has(msg, parts[k]);
    gr_registry_close(reg);

    /* asked for by name: refused with the file's reason */
    char text[1024];
    char contact[256];
    if (strcmp(stem, "fx_state2d"))   /* a normal law, but fx_state2d's is tangential */
        snprintf(contact, sizeof contact, "normal = { law = \"%s\"; };", law);
    else
        snprintf(contact, sizeof contact, "normal = { law = \"hertz\"; }; "
                 "tangential = { law = \"%s\"; };", law);
    snprintf(text, sizeof text, "dimension = 2;\ncontact = { %s };\n"
             "particles = ( { generator = \"points\"; x = [0.0, 0.0]; r = [0.01]; } );\n"
             "time = { step = 1.0e-6; duration = 1.0e-5; };\n", contact);
    char args[PATH_MAX + 64];
    snprintf(args, sizeof args, "check '%s'", t_write("asks.cfg", text));
    rc = t_cli(env, args, &out);
    print_message("asking for '%s': exit %d: %s", law, rc, out);
    assert_int_equal(rc, EXIT_PLUGIN);
    assert_has(out, fx_file(stem));
    for (int k = 0; k < nparts; k++)
        assert_has(out, parts[k]);
    free(out);
}

static void refuses_other_major(void **state)
{
    (void)state;
    char plugin[32], core[48];
    snprintf(plugin, sizeof plugin, "ABI %d.0", GR_ABI_MAJOR + 1);
    snprintf(core, sizeof core, "this granite has ABI %d.%d", GR_ABI_MAJOR, GR_ABI_MINOR);
    const char *parts[] = {plugin, core};
    expect_refused("fx_abi_major", "fx-abi-major", parts, 2);
}

static void refuses_newer_minor(void **state)
{
    (void)state;
    char plugin[32], core[48];
    snprintf(plugin, sizeof plugin, "ABI %d.%d", GR_ABI_MAJOR, GR_ABI_MINOR + 1);
    snprintf(core, sizeof core, "newer than this granite's ABI %d.%d", GR_ABI_MAJOR,
             GR_ABI_MINOR);
    const char *parts[] = {plugin, core};
    expect_refused("fx_abi_minor", "fx-abi-minor", parts, 2);
}

/* An older minor with a shorter descriptor cannot exist while the ABI is 1.0; what can be
 * checked is that a descriptor shorter than 1.0's is refused, not read past its end. */
static void refuses_short_descriptor(void **state)
{
    (void)state;
    char size[64];
    snprintf(size, sizeof size, "struct_size %zu is too small", offsetof(gr_plugin, extension));
    const char *parts[] = {size};
    expect_refused("fx_short", "fx-short", parts, 1);
}

/* ABI 1.1: the 2D history may be smaller than the 3D one, never larger */
static void refuses_larger_2d_state(void **state)
{
    (void)state;
    const char *parts[] = {"plugin 'fx-state2d'", "state_size_2d 16 is larger than state_size 8"};
    expect_refused("fx_state2d", "fx-state2d", parts, 2);
}

static void refuses_missing_query_symbol(void **state)
{
    (void)state;
    const char *parts[] = {"no 'gr_plugin_query' symbol"};
    expect_refused("fx_nosym", "fx-nosym", parts, 1);
}

static void refuses_null_create(void **state)
{
    (void)state;
    const char *parts[] = {"'fx-null'", "required entry 'create' is NULL"};
    expect_refused("fx_null", "fx-null", parts, 2);
}

static void refuses_null_compute(void **state)
{
    (void)state;
    const char *parts[] = {"'fx-nocompute'", "required entry 'compute' is NULL"};
    expect_refused("fx_nocompute", "fx-nocompute", parts, 2);
}

/* Two files with a plugin of one kind and name: the first on the search path wins and the
 * other is shadowed, which `granite plugins` and `granite check` show; the order of the
 * folders decides, so swapping them swaps the winner. */
static void shadowing_by_path_order(void **state)
{
    (void)state;
    for (int swap = 0; swap < 2; swap++) {
        const char *first = swap ? "fx_dup_b" : "fx_dup_a", *second = swap ? "fx_dup_a" : "fx_dup_b";
        char env[2 * PATH_MAX + 32], want[2 * PATH_MAX + 64], *out;
        snprintf(env, sizeof env, "GRANITE_PLUGIN_PATH=%s:%s", fx_dir(first), fx_dir(second));
        int rc = t_cli(env, "plugins fx-dup", &out);
        print_message("exit %d: %s", rc, out);
        assert_int_equal(rc, EXIT_OK);
        snprintf(want, sizeof want, "file: %s\n  shadows: %s", fx_file(first), fx_file(second));
        assert_has(out, want);
        free(out);
        const char *scene = "dimension = 2;\ncontact = { normal = { law = \"fx-dup\"; }; };\n"
                            "particles = ( { generator = \"points\"; x = [0.0, 0.0]; "
                            "r = [0.01]; } );\ntime = { step = 1.0e-6; duration = 1.0e-5; };\n";
        char args[PATH_MAX + 64];
        snprintf(args, sizeof args, "check '%s'", t_write("dup.cfg", scene));
        assert_int_equal(t_cli(env, args, &out), EXIT_OK);
        snprintf(want, sizeof want, "fx-dup 1.0  %s", fx_file(first));
        assert_has(out, want);
        snprintf(want, sizeof want, "shadowing  normal 'fx-dup' from %s hides %s",
                 fx_file(first), fx_file(second));
        assert_has(out, want);
        free(out);
    }
    /* through the embedding API: extra_dirs come before GRANITE_PLUGIN_PATH */
    gr_diag d = {0};
    gr_registry *reg;
    const char *file;
    setenv("GRANITE_PLUGIN_PATH", fx_dir("fx_dup_a"), 1);
    assert_int_equal(gr_registry_open(fx_dir("fx_dup_b"), &reg, &d), GR_OK);
    unsetenv("GRANITE_PLUGIN_PATH");
    assert_non_null(gr_registry_find(reg, GR_KIND_NORMAL, "fx-dup", &file));
    assert_string_equal(file, fx_file("fx_dup_b"));
    gr_registry_close(reg);
}

/* A truncated shared object (the dynamic loader would map past its end and die of SIGBUS)
 * and files that are no granite plugin at all (not ELF; ELF without the query symbol) on the
 * path: each is reported by name and skipped; a run that does not need them succeeds. */
static void broken_files_skipped(void **state)
{
    (void)state;
    char dir[600], cmd[2 * PATH_MAX + 200], *out;
    snprintf(dir, sizeof dir, "%s/broken", t_tmpdir());
    snprintf(cmd, sizeof cmd, "mkdir -p '%s' && head -c 6000 '%s' > '%s/truncated.so' && "
             "echo 'not a plugin' > '%s/text.so' && cp '%s' '%s/nosym.so' && "
             "cp '%s' '%s/unresolved.so'", dir, fx_file("fx_good"), dir, dir,
             fx_file("fx_nosym"), dir, fx_file("fx_unresolved"), dir);
    assert_int_equal(system(cmd), 0);
    char env[700], args[PATH_MAX + 100];
    snprintf(env, sizeof env, "GRANITE_PLUGIN_PATH=%s", dir);
    snprintf(args, sizeof args, "run '%s' -q -o '%s/out' --set output.vtk=false", t_write(
             "ok.cfg", "dimension = 2;\ngravity = [0.0, -9.81];\ncontact = { normal = { law = "
             "\"hertz\"; }; };\nparticles = ( { generator = \"points\"; x = [0.0, 0.01]; "
             "r = [0.005]; } );\ntime = { step = 1.0e-6; duration = 1.0e-4; };\n"), dir);
    int rc = t_cli(env, args, &out);
    print_message("exit %d: %s", rc, out);
    assert_int_equal(rc, EXIT_OK);
    /* a file that exists but does not load says why, not libltdl's "file not found" */
    const char *files[] = {"truncated.so: cannot load: truncated", "text.so: cannot load: not "
                           "an ELF file", "nosym.so: not a granite plugin",
                           "unresolved.so: cannot load: undefined symbol: "
                           "gr_fixture_defined_nowhere"};
    for (int k = 0; k < 4; k++)
        assert_has(out, files[k]);
    assert_null(strstr(out, "file not found"));
    free(out);
}

/* A compute that fails without a word (fx_silent_fail) still stops the run: exit 4, and the
 * message names the slot, the plugin and its file (ABI 1.2; before, the failure was lost
 * and the run went on to exit 0). */
static void silent_failure_stops_the_run(void **state)
{
    (void)state;
    char env[PATH_MAX + 32], args[PATH_MAX + 100], want[PATH_MAX + 100], *out;
    snprintf(env, sizeof env, "GRANITE_PLUGIN_PATH=%s", fx_dir("fx_silent_fail"));
    const char *scene = "dimension = 2;\ncontact = { normal = { law = \"silent_fail\"; }; };\n"
                        "particles = ( { generator = \"points\"; x = [0.0, 0.0, 0.009, 0.0]; "
                        "r = [0.005, 0.005]; } );\ntime = { step = 1.0e-6; duration = 1.0e-5; };\n"
                        "checks = { initial = false; };\n";
    snprintf(args, sizeof args, "run '%s' -q -o '%s/out'", t_write("silent.cfg", scene),
             t_tmpdir());
    int rc = t_cli(env, args, &out);
    print_message("exit %d: %s", rc, out);
    assert_int_equal(rc, EXIT_PLUGIN);
    snprintf(want, sizeof want, "normal 'silent_fail' (%s)", fx_file("fx_silent_fail"));
    assert_has(out, want);
    assert_has(out, "without a message");
    free(out);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(good_found_by_kind_and_name),
        cmocka_unit_test(good_params_reach_create),
        cmocka_unit_test(good_params_shown_by_check),
        cmocka_unit_test(good_param_errors),
        cmocka_unit_test(ltdl_library_path_honoured),
        cmocka_unit_test(plugin_path_lists),
        cmocka_unit_test(refuses_other_major),
        cmocka_unit_test(refuses_newer_minor),
        cmocka_unit_test(refuses_short_descriptor),
        cmocka_unit_test(refuses_larger_2d_state),
        cmocka_unit_test(refuses_missing_query_symbol),
        cmocka_unit_test(refuses_null_create),
        cmocka_unit_test(refuses_null_compute),
        cmocka_unit_test(shadowing_by_path_order),
        cmocka_unit_test(broken_files_skipped),
        cmocka_unit_test(silent_failure_stops_the_run),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
