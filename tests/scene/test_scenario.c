/* Scenario errors: every mistake in a scenario file is reported as "FILE:LINE: what" (with
 * the value that was wrong, and the names that would have been right), and the CLI exits
 * non-zero. Each case changes one line of a valid base scene, so the line the message must
 * name is known by construction. */
#include "support.h"
#include "cli.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* A valid 2D scene, one setting per line so that each case replaces exactly one line. */
enum {
    L_DIM, L_GRAVITY, L_MATERIALS, L_CONTACT, L_NORMAL, L_ROLLING, L_CONTACT_END, L_WALLS,
    L_PARTICLES, L_TIME, L_STAGES, L_COUNT
};
static const char *const base[L_COUNT] = {
    [L_DIM] = "dimension = 2;",
    [L_GRAVITY] = "gravity = [0.0, -9.81];",
    [L_MATERIALS] = "materials = ( { name = \"glass\"; density = 2500.0; E = 1.0e7; nu = 0.25; "
                    "} );",
    [L_CONTACT] = "contact = {",
    [L_NORMAL] = "  normal = { law = \"hertz\"; };",
    [L_ROLLING] = "  rolling = { law = \"a\"; mu_r = 0.3; };",
    [L_CONTACT_END] = "};",
    [L_WALLS] = "walls = ( { name = \"AB\"; law = \"belt\"; point = [0.0, 0.0]; normal = [0.0, "
                "1.0]; speed = 0.05; } );",
    [L_PARTICLES] = "particles = ( { generator = \"points\"; x = [0.0, 0.01, 0.03, 0.01]; "
                    "r = [0.005, 0.005]; material = \"glass\"; } );",
    [L_TIME] = "time = { step = \"auto\"; duration = 0.001; };",
    [L_STAGES] = "stages = ( { name = \"settle\"; duration = 0.001; } );",
};

/* the base scene with line `line` replaced by `text` (NULL: unchanged); static buffer */
static const char *scene(int line, const char *text)
{
    static char buf[8192];
    size_t len = 0;
    for (int k = 0; k < L_COUNT; k++)
        len += (size_t)snprintf(buf + len, sizeof buf - len, "%s\n",
                                k == line && text ? text : base[k]);
    return buf;
}

static void assert_has(const char *text, const char *part)
{
    if (!strstr(text, part))
        fail_msg("expected \"%s\" in:\n%s", part, text);
}

/* `granite check` on text: returns the exit code, fills out; path receives the file */
static int check_text(const char *text, char *path, size_t n, char **out)
{
    snprintf(path, n, "%s", t_write("scene.cfg", text));
    char args[1200];
    snprintf(args, sizeof args, "check %s", path);
    return t_cli(NULL, args, out);
}

typedef struct error_case {
    int line;              /* which base line changes, and the line the message must name */
    const char *text;      /* its new text */
    const char *expect;    /* what the message must say after "FILE:LINE: " */
} error_case;

static const error_case cases[] = {
    /* unknown keys, at the top level and inside groups, list the known ones */
    {L_DIM, "dimension = 2; frob = 1;",
     "scenario: unknown key 'frob' (known: dimension gravity materials"},
    {L_TIME, "time = { step = \"auto\"; duration = 0.001; bogus = 1; };",
     "time: unknown key 'bogus' (known: step fraction integrator duration force)"},
    {L_MATERIALS, "materials = ( { name = \"glass\"; density = 2500.0; colour = 1; } );",
     "material: unknown key 'colour' (known: name density E nu)"},
    {L_STAGES, "stages = ( { name = \"settle\"; duration = 0.001; speed = 2; } );",
     "stage: unknown key 'speed'"},
    {L_CONTACT_END, "  twist = { law = \"a\"; };  };",
     "unknown contact slot 'twist' (known: normal, damping, tangential, rolling)"},
    {L_WALLS, "walls = ( { name = \"AB\"; law = \"belt\"; point = [0.0, 0.0]; normal = [0.0, "
              "1.0]; contact = { twirl = { law = \"a\"; }; }; } );",
     "unknown contact slot 'twirl'"},
    /* plugin parameters are checked by the core against the plugin's spec */
    {L_ROLLING, "  rolling = { law = \"a\"; mu = 0.3; };",
     "rolling 'a': unknown parameter 'mu' (known: mu_r, clamp)"},
    {L_ROLLING, "  rolling = { law = \"a\"; mu_r = \"high\"; };",
     "rolling 'a': 'mu_r' must be a number"},
    {L_ROLLING, "  rolling = { law = \"a\"; mu_r = 0.3; clamp = 1; };",
     "rolling 'a': 'clamp' must be true or false"},
    {L_ROLLING, "  rolling = { law = \"a\"; mu_r = -0.2; };",
     "rolling 'a': 'mu_r' must be >= 0 (got -0.2)"},
    {L_WALLS, "walls = ( { name = \"AB\"; law = \"belt\"; point = [0.0, 0.0]; normal = [0.0, "
              "1.0]; sped = 0.05; } );",
     "boundary 'belt': unknown parameter 'sped'"},
    /* core values: type and range */
    {L_MATERIALS, "materials = ( { name = \"glass\"; density = 2500.0; E = 1.0e7; nu = 0.7; } );",
     "'nu' must be in [-1, 0.5] (got 0.7)"},
    {L_MATERIALS, "materials = ( { name = \"glass\"; density = \"heavy\"; } );",
     "'density' must be a number"},
    {L_DIM, "dimension = 4;", "dimension must be 2 or 3"},
    {L_GRAVITY, "gravity = [0.0, -9.81, 0.0];", "'gravity' must be a list of 2 numbers"},
    {L_TIME, "time = { step = \"auto\"; duration = 0.001; integrator = \"rk4\"; };",
     "unknown integrator 'rk4' (known: verlet, euler)"},
    /* materials by name */
    {L_PARTICLES, "particles = ( { generator = \"points\"; x = [0.0, 0.01]; r = [0.005]; "
                  "material = \"steel\"; } );",
     "unknown material 'steel' (defined: glass)"},
    {L_WALLS, "walls = ( { name = \"AB\"; law = \"belt\"; point = [0.0, 0.0]; normal = [0.0, "
              "1.0]; material = \"rubber\"; } );",
     "unknown material 'rubber' (defined: glass)"},
    {L_PARTICLES, "particles = ( { generator = \"poisson\"; r = [0.005]; } );",
     "unknown generator 'poisson' (known: random, lattice, points, file)"},
    /* libconfig's own syntax errors keep their line, and gain the column and token */
    {L_ROLLING, "  rolling = { law = \"a\"; mu_r = ; };",
     ":33: syntax error at ';' (expected a value)"},
    {L_GRAVITY, "gravity = [0.0, -9.81;", ":22: syntax error at ';' (expected ',' or ']')"},
};

static void errors_name_file_and_line(void **state)
{
    (void)state;
    for (size_t k = 0; k < sizeof cases / sizeof *cases; k++) {
        const error_case *c = &cases[k];
        char path[1024], want[2048], *out;
        int rc = check_text(scene(c->line, c->text), path, sizeof path, &out);
        print_message("line %d -> exit %d: %s", c->line + 1, rc, out);
        assert_int_equal(rc, EXIT_INPUT);
        snprintf(want, sizeof want, "granite: error: %s:%d:", path, c->line + 1);
        assert_has(out, want);
        assert_has(out, c->expect);
        /* named once: a message that repeats its file is noise */
        const char *first = strstr(out, path);
        assert_null(strstr(first + 1, path));
        assert_null(strstr(out, "\nok\n"));
        free(out);
    }
}

/* the base itself is valid, or every case above would prove nothing */
static void base_scene_is_valid(void **state)
{
    (void)state;
    char path[1024], *out;
    assert_int_equal(check_text(scene(-1, NULL), path, sizeof path, &out), EXIT_OK);
    assert_has(out, "\nok\n");
    free(out);
}

/* an unknown law lists exactly the names of that kind the registry holds */
static void unknown_plugin_lists_names_of_its_kind(void **state)
{
    (void)state;
    static const struct {
        int line;
        const char *text;
        gr_kind kind;
        const char *law;
    } laws[] = {
        {L_ROLLING, "  rolling = { law = \"hertz\"; };", GR_KIND_ROLLING, "hertz"},
        {L_NORMAL, "  normal = { law = \"hooke\"; };", GR_KIND_NORMAL, "hooke"},
        {L_WALLS, "walls = ( { name = \"AB\"; law = \"conveyor\"; } );", GR_KIND_BOUNDARY,
         "conveyor"},
    };
    gr_diag d = {0};
    gr_registry *reg;
    char names[1024];
    assert_int_equal(gr_registry_open(NULL, &reg, &d), GR_OK);
    for (size_t k = 0; k < sizeof laws / sizeof *laws; k++) {
        char path[1024], want[4096], *out;
        int rc = check_text(scene(laws[k].line, laws[k].text), path, sizeof path, &out);
        print_message("exit %d: %s", rc, out);
        assert_int_equal(rc, EXIT_INPUT);
        snprintf(want, sizeof want, "%s:%d: unknown %s plugin '%s' (available: %s)", path,
                 laws[k].line + 1, gr_kind_name(laws[k].kind), laws[k].law,
                 gr_registry_names(reg, laws[k].kind, names, sizeof names));
        assert_has(out, want);
        free(out);
    }
    /* "hertz" exists, but as a normal law: the rolling list must not offer it */
    assert_null(strstr(gr_registry_names(reg, GR_KIND_ROLLING, names, sizeof names), "hertz"));
    gr_registry_close(reg);
}

/* the same errors through the embedding API: a status and the message, no exit */
static void api_reports_status_and_where(void **state)
{
    (void)state;
    t_sim t;
    gr_diag d = {0};
    int rc = t_sim_try(&t, scene(L_ROLLING, "  rolling = { law = \"a\"; mu = 0.3; };"), &d);
    assert_int_equal(rc, GR_ERR_INVALID);
    assert_int_equal(d.status, GR_ERR_INVALID);
    char want[256];
    snprintf(want, sizeof want, "test.cfg:%d: rolling 'a': unknown parameter 'mu'",
             L_ROLLING + 1);
    assert_has(d.msg, want);
    t_sim_close(&t);

    memset(&d, 0, sizeof d);
    rc = t_sim_try(&t, scene(L_GRAVITY, "gravity = [0.0, -9.81;"), &d);
    assert_int_equal(rc, GR_ERR_INVALID);
    snprintf(want, sizeof want, "test.cfg:%d:22: syntax error at ';' (expected ',' or ']')",
             L_GRAVITY + 1);
    assert_has(d.msg, want);
    t_sim_close(&t);
}

/* ---- particle CSV files ------------------------------------------------------------------ */

static void csv_errors_name_file_and_line(void **state)
{
    (void)state;
    static const struct {
        const char *csv;
        int line;
        const char *expect;
    } csvs[] = {
        {"x,y,r\n0.0,0.01,0.005\n0.02,abc,0.005\n", 3, "column 2: 'abc' is not a number"},
        {"# a comment\n\n0.0,0.01\n", 3, "expected 3 numbers (x,y,r), got 2"},
        {"0.0,0.01,0.005\n0.02,0.01,0.005,glass,9\n", 2, "too many columns"},
        {"0.0,0.01,0.005,steel\n", 1, "unknown material 'steel'"},
        {"0.0,0.01,0.005\n0.0,0.03,-0.001\n", 2, "radius must be > 0 (got -0.001)"},
    };
    for (size_t k = 0; k < sizeof csvs / sizeof *csvs; k++) {
        char csv[1024], line[1280], path[1024], want[2048], *out;
        snprintf(csv, sizeof csv, "%s", t_write("grains.csv", csvs[k].csv));
        snprintf(line, sizeof line, "particles = ( { generator = \"file\"; path = \"%s\"; "
                 "material = \"glass\"; } );", csv);
        int rc = check_text(scene(L_PARTICLES, line), path, sizeof path, &out);
        print_message("exit %d: %s", rc, out);
        assert_int_equal(rc, EXIT_INPUT);
        snprintf(want, sizeof want, "%s:%d: %s", csv, csvs[k].line, csvs[k].expect);
        assert_has(out, want);
        free(out);
    }
}

/* a well-formed CSV (header, comment, material column) loads, relative to the scenario */
static void csv_good_file_loads(void **state)
{
    (void)state;
    t_write("grains.csv", "x,y,r,material\n# two grains\n0.0,0.01,0.005,glass\n"
                          "0.03, 0.01, 0.004\n");
    char path[1024], *out;
    int rc = check_text(scene(L_PARTICLES, "particles = ( { generator = \"file\"; "
                                           "path = \"grains.csv\"; } );"),
                        path, sizeof path, &out);
    assert_int_equal(rc, EXIT_OK);
    assert_has(out, "particles  2\n");
    free(out);
}

/* a scenario that cannot be read is an I/O error, not an input error */
static void missing_file_is_io_error(void **state)
{
    (void)state;
    char *out;
    assert_int_equal(t_cli(NULL, "check /nonexistent/granite/none.cfg", &out), EXIT_IO);
    assert_has(out, "/nonexistent/granite/none.cfg: cannot read scenario");
    free(out);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(base_scene_is_valid),
        cmocka_unit_test(errors_name_file_and_line),
        cmocka_unit_test(unknown_plugin_lists_names_of_its_kind),
        cmocka_unit_test(api_reports_status_and_where),
        cmocka_unit_test(csv_errors_name_file_and_line),
        cmocka_unit_test(csv_good_file_loads),
        cmocka_unit_test(missing_file_is_io_error),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
