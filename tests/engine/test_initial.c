/* The state before step 0 (src/engine/initial.c, issue #21): particles overlapping by more
 * than checks.max_overlap of the smaller radius, two at one centre, one outside a wall, one
 * that crosses the neighbour skin in a step, and absurd radii are input errors (exit 3)
 * naming the particles and, from a particle file, its lines; checks.initial = false runs
 * such a scene anyway. Through the API and the CLI. */
#include "support.h"
#include "cli.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static void assert_has(const char *text, const char *part)
{
    if (!strstr(text, part))
        fail_msg("expected \"%s\" in:\n%s", part, text);
}

/* a 2D box floor at y = 0 and a left wall at x = -0.05; PARTICLES and EXTRA spliced in */
static const char *scene(const char *particles, const char *extra)
{
    static char buf[4096];
    snprintf(buf, sizeof buf,
             "dimension = 2;\n"
             "gravity = [0.0, -9.81];\n"
             "materials = ( { name = \"glass\"; density = 2500.0; E = 1.0e7; nu = 0.25; } );\n"
             "contact = { normal = { law = \"hertz\"; }; };\n"
             "walls = ( { name = \"floor\"; law = \"wall\"; point = [0.0, 0.0]; "
             "normal = [0.0, 1.0]; },\n"
             "  { name = \"left\"; law = \"wall\"; point = [-0.05, 0.0]; normal = [1.0, 0.0]; } );\n"
             "%s\n"
             "time = { step = \"auto\"; duration = 0.001; };\n%s\n", particles,
             extra ? extra : "");
    return buf;
}

static const char *points(const char *x, const char *r, const char *v)
{
    static char buf[1024];
    snprintf(buf, sizeof buf, "particles = ( { generator = \"points\"; x = [%s]; r = [%s];%s%s%s"
             " } );", x, r, v ? " v = [" : "", v ? v : "", v ? "];" : "");
    return buf;
}

/* the API refuses with GR_ERR_INVALID and a message naming both particles */
static void overlap_refused_through_api(void **state)
{
    (void)state;
    t_sim t;
    gr_diag d = {0};
    /* half a radius: the case */
    const char *text = scene(points("0.0, 0.01, 0.003, 0.01, 0.02, 0.01", "0.002, 0.002, 0.002",
                                    NULL), NULL);
    int rc = t_sim_try(&t, text, &d);
    print_message("%s\n", d.msg);
    assert_int_equal(rc, GR_ERR_INVALID);
    assert_has(d.msg, "test.cfg: initial state: particles 0 and 1 overlap by 0.5 of the smaller "
                      "radius (0.001 m; limit checks.max_overlap = 0.1)");
    assert_has(d.msg, "particle 0 from test.cfg particles.[0] point 0, particle 1 from test.cfg "
                      "particles.[0] point 1");
    t_sim_close(&t);
    /* the opt-out, and a larger stated limit */
    memset(&d, 0, sizeof d);
    assert_int_equal(t_sim_try(&t, scene(points("0.0, 0.01, 0.003, 0.01", "0.002, 0.002", NULL),
                                         "checks = { initial = false; };"), &d), GR_OK);
    t_sim_close(&t);
    assert_int_equal(t_sim_try(&t, scene(points("0.0, 0.01, 0.003, 0.01", "0.002, 0.002", NULL),
                                         "checks = { max_overlap = 0.6; };"), &d), GR_OK);
    t_sim_close(&t);
    /* touching within the limit is a packing, not a mistake */
    assert_int_equal(t_sim_try(&t, scene(points("0.0, 0.01, 0.0039, 0.01", "0.002, 0.002", NULL),
                                         NULL), &d), GR_OK);
    t_sim_close(&t);
}

/* from a CSV file: each particle named with its file and line; check and run agree */
static int check_csv(const char *csv, const char *cmd, char **out)
{
    char part[800], args[1600];
    snprintf(part, sizeof part, "particles = ( { generator = \"file\"; path = \"%s\"; } );",
             t_write("grains.csv", csv));
    const char *cfg = t_write("csv.cfg", scene(part, NULL));
    if (!strcmp(cmd, "run"))
        snprintf(args, sizeof args, "run %s -o %s/out -q", cfg, t_tmpdir());
    else
        snprintf(args, sizeof args, "check %s", cfg);
    return t_cli(NULL, args, out);
}

static void csv_particles_named_by_line(void **state)
{
    (void)state;
    static const struct {
        const char *csv, *expect[2];
    } cases[] = {
        {"x,y,r\n0.0,0.01,0.002\n0.003,0.01,0.002\n",
         {"particles 0 and 1 overlap by 0.5 of the smaller radius", "grains.csv:2, particle 1 "
                                                                    "from "}},
        {"x,y,r\n0.0,0.01,0.002\n0.02,0.01,0.002\n# again\n0.0,0.01,0.002\n",
         {"particles 0 and 2 have the same centre (0, 0.01)", "grains.csv:5"}},
        {"x,y,r\n0.0,0.01,0.002\n0.01,-0.01,0.002\n",
         {"particle 1 at (0.01, -0.01) is outside wall 'floor' before the first step",
          "particle 1 from "}},
        {"x,y,r\n-0.06,0.01,0.002\n", {"particle 0 at (-0.06, 0.01) is outside wall 'left'",
                                       "grains.csv:2"}},
    };
    for (size_t k = 0; k < sizeof cases / sizeof *cases; k++)
        for (int run = 0; run < 2; run++) {
            char *out;
            int rc = check_csv(cases[k].csv, run ? "run" : "check", &out);
            print_message("%s %zu: exit %d: %s", run ? "run" : "check", k, rc, out);
            assert_int_equal(rc, EXIT_INPUT);
            assert_has(out, "csv.cfg: initial state: ");
            assert_has(out, cases[k].expect[0]);
            assert_has(out, cases[k].expect[1]);
            assert_has(out, "(checks = { initial = false; } runs it anyway)");
            free(out);
        }
}

/* absurd radii are refused at their CSV line (they used to fail after the start, exit 6) */
static void absurd_radii_refused_at_the_line(void **state)
{
    (void)state;
    static const char *const radii[] = {"1e30", "1e-300", "2e-10"};
    for (size_t k = 0; k < sizeof radii / sizeof *radii; k++) {
        char csv[200], want[200], *out;
        snprintf(csv, sizeof csv, "x,y,r\n0.0,0.01,0.002\n0.05,0.01,%s\n", radii[k]);
        int rc = check_csv(csv, "check", &out);
        print_message("r = %s: exit %d: %s", radii[k], rc, out);
        assert_int_equal(rc, EXIT_INPUT);
        snprintf(want, sizeof want, "grains.csv:3: radius %g m is out of range [1e-09, 1e+06] m",
                 atof(radii[k]));
        assert_has(out, want);
        free(out);
    }
    /* and from the scenario's own generators */
    char *out;
    char args[1200];
    snprintf(args, sizeof args, "check %s", t_write("r.cfg", scene(points("0.0, 0.01", "1e30",
                                                                           NULL), NULL)));
    assert_int_equal(t_cli(NULL, args, &out), EXIT_INPUT);
    assert_has(out, "point 0: radius 1e+30 m is out of range");
    free(out);
}

/* a grain at 100 m/s into the floor: refused before the first step, nothing written */
static void fast_grain_refused_before_step_0(void **state)
{
    (void)state;
    char args[1600], dir[600], *out;
    snprintf(dir, sizeof dir, "%s/out", t_tmpdir());
    const char *cfg = t_write("fast.cfg", scene(points("0.0, 0.01", "0.002", "0.0, -100.0"),
                                                NULL));
    snprintf(args, sizeof args, "run %s -o %s -q", cfg, dir);
    int rc = t_cli(NULL, args, &out);
    print_message("exit %d: %s", rc, out);
    assert_int_equal(rc, EXIT_INPUT);
    assert_has(out, "initial state: particle 0 starts at 100 m/s: ");
    assert_has(out, "more than the neighbour skin (0.001 m)");
    free(out);
    struct stat st;
    assert_int_not_equal(stat(dir, &st), 0);   /* not even the folder was made */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(overlap_refused_through_api),
        cmocka_unit_test(csv_particles_named_by_line),
        cmocka_unit_test(absurd_radii_refused_at_the_line),
        cmocka_unit_test(fast_grain_refused_before_step_0),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
