/* The study's figures (PLplot): ten layer colours far apart, pictures of the size asked
 * for, a figure that cannot be written is an error the run reports (PLplot would exit the
 * process), and the scenario values the pictures' belt arrows are read through. */
#include "support.h"
#include "belt_vortex.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* any two of the first ten layers differ by more than 0.25 in RGB (0..1 each): the old
 * palette repeated two colours and had two others 0.05 apart */
static void layer_colours_distinct(void **state)
{
    (void)state;
    double c[10][3], least = INFINITY;
    for (int k = 0; k < 10; k++)
        bv_layer_colour(k, c[k]);
    for (int a = 0; a < 10; a++)
        for (int b = a + 1; b < 10; b++)
            least = fmin(least, sqrt(pow(c[a][0] - c[b][0], 2) + pow(c[a][1] - c[b][1], 2) +
                                     pow(c[a][2] - c[b][2], 2)));
    print_message("closest two layer colours: %.3f apart\n", least);
    assert_true(least > 0.25);
    double again[3];   /* above ten layers the colours repeat, in order */
    bv_layer_colour(13, again);
    assert_memory_equal(again, c[3], sizeof again);
}

static void png_size(const char *path, unsigned *w, unsigned *h)
{
    unsigned char b[24] = {0};
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    assert_int_equal(fread(b, 1, sizeof b, f), sizeof b);
    fclose(f);
    assert_memory_equal(b + 1, "PNG", 3);
    *w = (unsigned)b[16] << 24 | (unsigned)b[17] << 16 | (unsigned)b[18] << 8 | b[19];
    *h = (unsigned)b[20] << 24 | (unsigned)b[21] << 16 | (unsigned)b[22] << 8 | b[23];
}

static void stresses_png(void **state)
{
    (void)state;
    double t[5], a[5], b[5];
    for (int k = 0; k < 5; k++)
        t[k] = 1.0 + 0.1 * k, a[k] = 3 + k, b[k] = -1 - 0.1 * k;
    const double *sn[2] = {a, b}, *tau[2] = {b, a};
    const char *names[2] = {"BC", "AB"};
    char path[600];
    snprintf(path, sizeof path, "%s/fig5.png", t_tmpdir());
    gr_diag d = {0};
    assert_int_equal(bv_fig_stresses(t, 5, sn, tau, names, 2, 4.0, path, 700, 480, &d), GR_OK);
    unsigned w, h;
    png_size(path, &w, &h);
    assert_int_equal(w, 700);
    assert_int_equal(h, 480);
    /* a folder that does not exist: an error naming the file, and the process lives on */
    int rc = bv_fig_stresses(t, 5, sn, tau, names, 2, 4.0, "/nonexistent/granite/fig5.png",
                             700, 480, &d);
    assert_int_equal(rc, GR_ERR_IO);
    assert_non_null(strstr(d.msg, "/nonexistent/granite/fig5.png"));
}

/* gr_scenario_numbers and gr_scenario_string: the values the belts are drawn from */
static void scenario_values(void **state)
{
    (void)state;
    const char *text =
        "dimension = 2;\n"
        "walls = ( { name = \"AB\"; law = \"belt\"; point = [-0.5, 0.0]; normal = [1, 0];\n"
        "            speed = 0.05; } );\n"
        "stages = ( { name = \"s\"; duration = 1.0; walls = { AB = { speed = -2; }; }; } );\n";
    const char *sets[] = {"walls.[0].speed=0.25"};
    gr_scenario *sc = NULL;
    gr_diag d = {0};
    assert_int_equal(gr_scenario_load("x.cfg", text, sets, 1, &sc, &d), GR_OK);
    double v[3] = {0};
    assert_int_equal(gr_scenario_numbers(sc, "walls.[0].speed", v, 1), 1);
    assert_true(v[0] == 0.25);   /* the --set override, not the file's 0.05 */
    assert_int_equal(gr_scenario_numbers(sc, "walls.[0].normal", v, 3), 2);
    assert_true(v[0] == 1 && v[1] == 0);
    assert_int_equal(gr_scenario_numbers(sc, "stages.[0].walls.AB.speed", v, 1), 1);
    assert_true(v[0] == -2);
    assert_int_equal(gr_scenario_numbers(sc, "walls.[0].direction", v, 3), 0);
    assert_int_equal(gr_scenario_numbers(sc, "walls.[0].law", v, 1), 0);   /* a string */
    assert_string_equal(gr_scenario_string(sc, "walls.[0].law"), "belt");
    assert_null(gr_scenario_string(sc, "walls.[0].speed"));
    assert_null(gr_scenario_string(sc, "walls.[3].law"));
    gr_scenario_free(sc);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(layer_colours_distinct),
        cmocka_unit_test(stresses_png),
        cmocka_unit_test(scenario_values),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
