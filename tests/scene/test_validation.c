/* Issue #21: a scenario is checked whole before anything is written, and a mistake gives a
 * clear message and a non-zero exit instead of a hang, a wrapped value or a late failure.
 * Each case here is one item of the list, run through the CLI (every command under
 * t_cli's timeout) or the embedding API. */
#include "support.h"
#include "cli.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void assert_has(const char *text, const char *part)
{
    if (!strstr(text, part))
        fail_msg("expected \"%s\" in:\n%s", part, text);
}

static void assert_lacks(const char *text, const char *part)
{
    if (strstr(text, part))
        fail_msg("did not expect \"%s\" in:\n%s", part, text);
}

/* `granite CMD FILE ARGS` on scenario text written to NAME; returns the exit code */
static int cli_on(const char *cmd, const char *name, const char *text, const char *args,
                  char **out)
{
    char line[4096];
    snprintf(line, sizeof line, "%s %s %s", cmd, t_write(name, text), args ? args : "");
    return t_cli(NULL, line, out);
}

/* a 2D box floor with room for a few grains; PARTICLES and TIME are spliced in */
static const char *scene_with(const char *particles, const char *time)
{
    static char buf[4096];
    snprintf(buf, sizeof buf,
             "dimension = 2;\n"
             "gravity = [0.0, -9.81];\n"
             "materials = ( { name = \"glass\"; density = 2500.0; E = 1.0e7; nu = 0.25; } );\n"
             "contact = { normal = { law = \"hertz\"; }; };\n"
             "walls = ( { name = \"floor\"; law = \"wall\"; point = [0.0, 0.0]; "
             "normal = [0.0, 1.0]; } );\n"
             "%s\n%s\n", particles ? particles : "",
             time ? time : "time = { step = 1.0e-5; duration = 0.001; };");
    return buf;
}

/* ---- no particles: the neighbour grid's cell was 0 and its set-up never ended --------- */

static void no_particles_with_explicit_step_runs(void **state)
{
    (void)state;
    char *out, args[600];
    const char *text = scene_with(NULL, NULL);
    assert_int_equal(cli_on("check", "empty.cfg", text, NULL, &out), EXIT_OK);
    assert_has(out, "particles  0\n");
    assert_has(out, "(no particles: no Rayleigh time)");
    free(out);
    snprintf(args, sizeof args, "-o %s -q", t_tmpdir());
    assert_int_equal(cli_on("run", "empty.cfg", text, args, &out), EXIT_OK);
    free(out);
    /* and through the API, stepping an empty scene */
    t_sim t;
    gr_diag d = {0};
    assert_int_equal(t_sim_try(&t, text, &d), GR_OK);
    assert_int_equal(gr_sim_step(t.sim, 50, &d), GR_OK);
    assert_int_equal(gr_sim_steps(t.sim), 50);
    assert_int_equal(gr_sim_count(t.sim), 0);
    t_sim_close(&t);
}

/* an empty or header-only particle file is refused, naming it (it used to hang) */
static void empty_particle_file_refused(void **state)
{
    (void)state;
    static const char *const files[] = {"", "x,y,r\n", "# nothing\n\n"};
    for (size_t k = 0; k < sizeof files / sizeof *files; k++) {
        char csv[600], part[900], *out;
        snprintf(csv, sizeof csv, "%s", t_write("none.csv", files[k]));
        snprintf(part, sizeof part, "particles = ( { generator = \"file\"; path = \"%s\"; } );",
                 csv);
        int rc = cli_on("check", "csv.cfg", scene_with(part, NULL), NULL, &out);
        print_message("file %zu: exit %d: %s", k, rc, out);
        assert_int_equal(rc, EXIT_INPUT);
        assert_has(out, "csv.cfg:6: particle file ");
        assert_has(out, "holds no particles");
        assert_lacks(out, "\nok\n");
        free(out);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(no_particles_with_explicit_step_runs),
        cmocka_unit_test(empty_particle_file_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
