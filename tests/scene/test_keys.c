/* The scenario key table (src/scene/keys.c): a value of the wrong type is an error naming the
 * file, the line, the key and the type expected, also where the builder reads no such value;
 * the markdown of docs/scenario.md lists the keys the builder accepts; --set takes
 * "walls[1].speed" for "walls.[1].speed". (The ctest scenario_keys_doc compares
 * docs/scenario.md with `granite keys`.) */
#include "support.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define SCENE(extra)                                                                        \
    "dimension = 2;\n"                                                                      \
    "gravity = [0.0, -9.81];\n"                                                             \
    "materials = ( { name = \"g\"; density = 2500.0; E = 1.0e7; nu = 0.25; } );\n"        \
    "contact = { normal = { law = \"hertz\"; }; };\n"                                      \
    "walls = ( { name = \"AB\"; law = \"belt\"; point = [0.0, 0.0]; normal = [0.0, 1.0];\n" \
    "            speed = 0.05; },\n"                                                        \
    "          { name = \"CD\"; law = \"belt\"; point = [0.1, 0.0]; normal = [-1.0, 0.0];\n"\
    "            speed = 0.05; } );\n"                                                      \
    "particles = ( { generator = \"points\"; x = [0.05, 0.01]; r = [0.005]; } );\n"        \
    "stages = ( { name = \"s\"; duration = 0.001; } );\n" extra

static void expect_error(const char *text, const char *want)
{
    t_sim t;
    gr_diag d = {0};
    int rc = t_sim_try(&t, text, &d);
    if (rc != GR_ERR_INVALID || !strstr(d.msg, want))
        fail_msg("expected an error with \"%s\", got %d: %s", want, rc, d.msg);
    t_sim_close(&t);
}

static void wrong_types(void **state)
{
    (void)state;
    /* line 11 of the scene: a boolean written as a number */
    expect_error(SCENE("output = { vtk = 0; };\n"), "test.cfg:11: 'vtk' must be true or false");
    /* values no reader looks at are checked by the table: the title, a stage's cache */
    expect_error(SCENE("title = 5;\n"), "test.cfg:11: 'title' must be a string");
    expect_error(SCENE("output = { walls = \"yes\"; };\n"), "test.cfg:11: 'walls' must be true");
    t_sim t;   /* and the scene itself is valid */
    t_sim_open(&t, SCENE("output = { vtk = false; };\ntitle = \"x\";\n"), NULL, 0);
    t_sim_close(&t);
}

/* each key the markdown lists under output is one the builder accepts, and one it does not
 * list is refused */
static void markdown_lists_accepted_keys(void **state)
{
    (void)state;
    char *buf = NULL;
    size_t len = 0;
    FILE *f = open_memstream(&buf, &len);
    assert_int_equal(gr_scenario_keys_markdown(f), GR_OK);
    fclose(f);
    int seen = 0;
    for (char *row = strstr(buf, "| `output."); row; row = strstr(row + 1, "| `output.")) {
        char key[64], type[64], text[2048];
        assert_int_equal(sscanf(row, "| `output.%63[^`]` | %63[^|]", key, type), 2);
        const char *value = strstr(type, "true or false") ? "true"
                            : strstr(type, "string")       ? "\"ascii\""
                                                           : "0.5";
        snprintf(text, sizeof text, SCENE("output = { %s = %s; };\n"), key, value);
        t_sim t;
        gr_diag d = {0};
        if (t_sim_try(&t, text, &d))
            fail_msg("output.%s = %s (from the markdown) refused: %s", key, value, d.msg);
        t_sim_close(&t);
        seen++;
    }
    print_message("%d output keys in the markdown\n", seen);
    assert_true(seen >= 7);
    assert_null(strstr(buf, "`output.snapshots`"));
    expect_error(SCENE("output = { snapshots = 3; };\n"), "snapshots");
    free(buf);
}

static void set_index_forms(void **state)
{
    (void)state;
    const char *sets[] = {"walls[1].speed=0.125", "stages[0].duration=0.002"};
    gr_scenario *sc = NULL;
    gr_diag d = {0};
    assert_int_equal(gr_scenario_load("test.cfg", SCENE(""), sets, 2, &sc, &d), GR_OK);
    double v = 0;
    assert_int_equal(gr_scenario_numbers(sc, "walls.[1].speed", &v, 1), 1);
    assert_true(v == 0.125);
    assert_int_equal(gr_scenario_numbers(sc, "walls.[0].speed", &v, 1), 1);
    assert_true(v == 0.05);   /* the other wall untouched */
    assert_int_equal(gr_scenario_numbers(sc, "stages.[0].duration", &v, 1), 1);
    assert_true(v == 0.002);
    gr_scenario_free(sc);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(wrong_types),
        cmocka_unit_test(markdown_lists_accepted_keys),
        cmocka_unit_test(set_index_forms),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
