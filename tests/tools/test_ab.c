/* `granite ab`: one scenario, several variants of --set overrides, a side-by-side table.
 * The demo heap (scenarios/pile_rolling.cfg) under no rolling law, model A at three mu_r,
 * model B and model C: every variant runs, the table lists them all, and the angle of
 * repose grows with model A's mu_r. */
#include "support.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define SCENE GR_SOURCE_DIR "/scenarios/pile_rolling.cfg"

static void help_and_usage_errors(void **state)
{
    (void)state;
    char *out;
    assert_int_equal(t_cli(NULL, "ab --help", &out), 0);
    assert_non_null(strstr(out, "usage: granite ab SCENARIO"));
    free(out);
    assert_int_equal(t_cli(NULL, "--help", &out), 0);
    assert_non_null(strstr(out, "  ab SCENARIO"));
    free(out);
    /* one variant is no comparison */
    assert_int_equal(t_cli(NULL, "ab " SCENE " --a contact.rolling.mu_r=0.1", &out), 2);
    assert_non_null(strstr(out, "at least two variants"));
    free(out);
    assert_int_equal(t_cli(NULL, "ab " SCENE " --a mu_r --b x=1", &out), 2);
    assert_non_null(strstr(out, "expected key=value"));
    free(out);
    assert_int_equal(t_cli(NULL, "ab " SCENE " --variant :x=1 --b x=1", &out), 2);
    free(out);
}

/* law = "none" leaves the slot empty, also when --set turns off a law the file names */
static void none_empties_a_slot(void **state)
{
    (void)state;
    char *out;
    assert_int_equal(t_cli(NULL, "check " SCENE " --set contact.rolling.law=none", &out), 0);
    if (!strstr(out, "rolling    (none)"))
        fail_msg("rolling slot not empty:\n%s", out);
    free(out);
    assert_int_equal(t_cli(NULL, "check " SCENE, &out), 0);
    assert_non_null(strstr(out, "rolling    a "));
    free(out);
}

/* the values of one CSV row, by its label; returns how many were read */
static int csv_row(const char *csv, const char *label, double *v, int nmax)
{
    char key[128];
    snprintf(key, sizeof key, "\n\"%s\",", label);
    const char *p = strstr(csv, key);
    if (!p)
        return -1;
    p = strchr(p + strlen(key), ',');   /* skip the unit */
    int n = 0;
    while (p && *p == ',' && n < nmax) {
        char *end;
        double x = strtod(p + 1, &end);
        v[n++] = end == p + 1 ? NAN : x;
        p = end;
    }
    return n;
}

static void rolling_laws_side_by_side(void **state)
{
    (void)state;
    const char *dir = t_tmpdir();
    char args[2048], path[600], *out;
    /* a, b, c: model A (the file's law) at mu_r = 0, 0.2, 0.5; then no law, model B
     * (viscous; 1 s/m keeps its explicit update stable under the impacts of the collapse),
     * and model C at the file's mu_r = 0.2 */
    snprintf(args, sizeof args,
             "ab " SCENE " --a contact.rolling.mu_r=0.0 --b contact.rolling.mu_r=0.2"
             " --c contact.rolling.mu_r=0.5 --none contact.rolling.law=none"
             " --variant B:contact.rolling.law=b --variant B:contact.rolling.mu_r=1"
             " --C contact.rolling.law=c --quiet -o %s", dir);
    int rc = t_cli(NULL, args, &out);
    for (char *line = out, *nl; line && *line; line = nl ? nl + 1 : NULL) {
        nl = strchr(line, '\n');   /* line by line: print_message truncates long text */
        print_message("%.*s\n", nl ? (int)(nl - line) : (int)strlen(line), line);
    }
    assert_int_equal(rc, 0);
    const char *names[] = {"| a |", "| b |", "| c |", "| none |", "| B |", "| C |",
                           "| b - a |", "| C - a |", "`contact.rolling.law=none`",
                           "`contact.rolling.mu_r=1`", "| angle of repose | deg |",
                           "| settle time | s |", "| wall floor normal force sum | N |"};
    for (size_t k = 0; k < sizeof names / sizeof *names; k++)
        if (!strstr(out, names[k]))
            fail_msg("table lacks '%s'", names[k]);
    free(out);

    snprintf(path, sizeof path, "%s/ab.md", dir);
    char *md = t_read(path);
    assert_non_null(md);
    assert_non_null(strstr(md, "| observable | unit | a | b | c | none | B | C |"));
    free(md);
    snprintf(path, sizeof path, "%s/ab.csv", dir);
    char *csv = t_read(path);
    assert_non_null(csv);
    double angle[6], n[6], settle[6];
    /* 6 values, then 5 differences and 5 ratios */
    assert_int_equal(csv_row(csv, "angle of repose", angle, 6), 6);
    assert_int_equal(csv_row(csv, "particles", n, 6), 6);
    assert_int_equal(csv_row(csv, "settle time", settle, 6), 6);
    free(csv);
    print_message("angle of repose: A mu_r 0 / 0.2 / 0.5: %.2f / %.2f / %.2f deg, no law %.2f, "
                  "B %.2f, C %.2f; settle times %.2f %.2f %.2f %.2f %.2f %.2f s\n", angle[0],
                  angle[1], angle[2], angle[3], angle[4], angle[5], settle[0], settle[1],
                  settle[2], settle[3], settle[4], settle[5]);
    for (int k = 0; k < 6; k++) {
        if (n[k] != 400)
            fail_msg("variant %d: %g particles, expected 400", k, n[k]);
        if (!isfinite(angle[k]))
            fail_msg("variant %d: no angle of repose", k);
    }
    if (!(angle[0] < angle[1] && angle[1] < angle[2]))
        fail_msg("angle of repose does not grow with mu_r: %g, %g, %g deg", angle[0], angle[1],
                 angle[2]);
}

/* a variant's folder that holds an earlier run is refused before any variant runs, and
 * --overwrite replaces it (the pile cut to a few steps: the folders are what is tested) */
static void used_variant_folder_refused(void **state)
{
    (void)state;
    const char *dir = t_tmpdir();
    char args[2048], path[700], *out;
    const char *quick = " --set stages.[0].duration=0.002 --set stages.[0].min_time=0.001 --set output.every=0.001 --quiet";
    snprintf(args, sizeof args, "ab " SCENE " --a contact.rolling.mu_r=0.0 --b "
             "contact.rolling.mu_r=0.2%s -o %s", quick, dir);
    int rc = t_cli(NULL, args, &out);
    print_message("first: exit %d\n", rc);
    assert_int_equal(rc, 0);
    free(out);
    snprintf(path, sizeof path, "%s/b/walls.csv", dir);
    char *first = t_read(path);
    assert_non_null(first);
    rc = t_cli(NULL, args, &out);
    print_message("again: exit %d: %s", rc, out);
    assert_int_equal(rc, 2);
    assert_non_null(strstr(out, "already holds a run"));
    assert_non_null(strstr(out, "--overwrite"));
    free(out);
    char *kept = t_read(path);
    assert_string_equal(first, kept);
    free(kept);
    free(first);
    size_t n = strlen(args);
    snprintf(args + n, sizeof args - n, " --overwrite");
    rc = t_cli(NULL, args, &out);
    print_message("--overwrite: exit %d\n", rc);
    assert_int_equal(rc, 0);
    free(out);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(help_and_usage_errors),
        cmocka_unit_test(used_variant_folder_refused),
        cmocka_unit_test(none_empties_a_slot),
        cmocka_unit_test(rolling_laws_side_by_side),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
