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

/* ---- integers checked on their true value --------------------------------------------- */

static const char *base_random(void)
{
    return scene_with("particles = ( { generator = \"random\"; count = 20; min = [-0.05, 0.0];"
                      " max = [0.05, 0.05]; radius = 0.002; seed = 3; } );", NULL);
}

static void wide_integers_keep_their_value(void **state)
{
    (void)state;
    char *out;
    /* --set: 4294967297 used to wrap to 1 particle */
    int rc = cli_on("check", "wide.cfg", base_random(), "--set particles.[0].count=4294967297",
                    &out);
    print_message("--set count: exit %d: %s", rc, out);
    assert_int_equal(rc, EXIT_INPUT);
    assert_has(out, "'count' must be in [1, 100000000] (got 4294967297)");
    free(out);
    /* the same number in the file (libconfig alone reads its low 32 bits) */
    char text[4096];
    snprintf(text, sizeof text, "%s", base_random());
    char *c = strstr(text, "count = 20;");
    assert_non_null(c);
    memmove(c + 18, c + 10, strlen(c + 10) + 1);
    memcpy(c, "count = 4294967297", 18);
    rc = cli_on("check", "wide.cfg", text, NULL, &out);
    print_message("file count: exit %d: %s", rc, out);
    assert_int_equal(rc, EXIT_INPUT);
    assert_has(out, "wide.cfg:6: 'count' must be in [1, 100000000] (got 4294967297)");
    free(out);
    /* beyond 64 bits: named with its line and column */
    rc = cli_on("check", "wide.cfg", base_random(), NULL, &out);
    free(out);
    assert_int_equal(rc, EXIT_OK);
    rc = cli_on("check", "wide.cfg", "dimension = 2;\nseedy = 99999999999999999999;\n", NULL,
                &out);
    assert_int_equal(rc, EXIT_INPUT);
    assert_has(out, "wide.cfg:2:9: integer 99999999999999999999 is beyond the 64-bit range");
    free(out);
    /* a seed past 32 bits and a count that is no whole number */
    rc = cli_on("check", "wide.cfg", base_random(), "--set particles.[0].seed=4294967296", &out);
    assert_int_equal(rc, EXIT_INPUT);
    assert_has(out, "'seed' must be in [0, 4294967295] (got 4294967296)");
    free(out);
    rc = cli_on("check", "wide.cfg", base_random(), "--set particles.[0].count=2.5", &out);
    assert_int_equal(rc, EXIT_INPUT);
    assert_has(out, "'count' is an integer there, the value is a number");
    free(out);
    snprintf(text, sizeof text, "%s", base_random());
    c = strstr(text, "count = 20;");
    memcpy(c, "count = 2.5", 11);
    rc = cli_on("check", "wide.cfg", text, NULL, &out);
    assert_int_equal(rc, EXIT_INPUT);
    assert_has(out, "wide.cfg:6: 'count' must be a whole number (got 2.5)");
    free(out);
}

/* "auto" and a number replace each other where the key takes both; other mismatches say
 * both types */
static void set_auto_and_types(void **state)
{
    (void)state;
    char *out;
    const char *text = scene_with("particles = ( { generator = \"points\"; x = [0.0, 0.01]; "
                                  "r = [0.005]; } );",
                                  "time = { step = \"auto\"; duration = 0.001; };");
    assert_int_equal(cli_on("check", "auto.cfg", text, "--set time.step=1e-6", &out), EXIT_OK);
    assert_has(out, "time step  1e-06 s");
    free(out);
    const char *fixed = scene_with("particles = ( { generator = \"points\"; x = [0.0, 0.01]; "
                                   "r = [0.005]; } );",
                                   "time = { step = 1.0e-6; duration = 0.001; };");
    assert_int_equal(cli_on("check", "auto.cfg", fixed, "--set time.step=auto", &out), EXIT_OK);
    assert_has(out, "(0.200 of the Rayleigh time");
    free(out);
    assert_int_equal(cli_on("check", "auto.cfg", text, "--set time.duration=abc", &out),
                     EXIT_INPUT);
    assert_has(out, "auto.cfg:7: --set 'time.duration=abc': value 'abc' does not fit the "
                    "setting's type: 'duration' is a number there, the value is a string");
    free(out);
    assert_int_equal(cli_on("check", "auto.cfg", text, "--set dimension=true", &out),
                     EXIT_INPUT);
    assert_has(out, "'dimension' is an integer there, the value is true or false");
    free(out);
    assert_int_equal(cli_on("check", "auto.cfg", text, "--set materials.[0].density=heavy",
                            &out), EXIT_INPUT);
    assert_has(out, "'density' is a number there, the value is a string");
    free(out);
}

/* ---- messages that used to be weak ----------------------------------------------------- */

static void syntax_errors_name_column_and_token(void **state)
{
    (void)state;
    static const struct {
        const char *text, *expect;
    } bad[] = {
        {"dimension = 2;\ntime = { step = ; };\n", "syn.cfg:2:17: syntax error at ';' (expected a "
                                                  "value)"},
        {"dimension = 2;\ngravity = [0.0 -9.81];\n", "syn.cfg:2:16: syntax error at '-9.81' "
                                                    "(expected ',' or ']')"},
        {"dimension = 2;\ncontact = { normal = { law = \"hertz\"; };\n",
         "syn.cfg:3:1: syntax error at the end of the file (expected '}')"},
        {"dimension = 2;\ntitle = \"open\n", "syn.cfg:2:9: syntax error at '\"open' (expected "
                                            "a closing '\"')"},
        {"dimension = 2; 3 = x;\n", "syn.cfg:1:16: syntax error at '3' (expected a setting "
                                    "name)"},
    };
    for (size_t k = 0; k < sizeof bad / sizeof *bad; k++) {
        char *out;
        int rc = cli_on("check", "syn.cfg", bad[k].text, NULL, &out);
        print_message("exit %d: %s", rc, out);
        assert_int_equal(rc, EXIT_INPUT);
        assert_has(out, bad[k].expect);
        assert_lacks(out, "syntax error: syntax error");
        free(out);
    }
}

/* a folder, binary data and an @include of a folder (libconfig's scanner exits the process on
 * that one) are named for what they are */
static void unreadable_scenarios_said_plainly(void **state)
{
    (void)state;
    char args[700], *out;
    const char *dir = t_tmpdir();
    snprintf(args, sizeof args, "check %s", dir);
    assert_int_equal(t_cli(NULL, args, &out), EXIT_IO);
    assert_has(out, "cannot read scenario: it is a folder, not a scenario file");
    assert_lacks(out, "Invalid argument");
    free(out);
    assert_int_equal(cli_on("check", "bin.cfg", "dimension = 2;\n\x01\x02\x7f", NULL, &out),
                     EXIT_INPUT);
    free(out);
    char text[900];
    snprintf(text, sizeof text, "@include \"%s\"\ndimension = 2;\n", dir);
    assert_int_equal(cli_on("check", "inc.cfg", text, NULL, &out), EXIT_INPUT);
    assert_has(out, "inc.cfg:1: @include \"");
    assert_has(out, "\": it is a folder");
    free(out);
}

/* an option given without its value is named as such, not as unknown */
static void option_without_value(void **state)
{
    (void)state;
    static const char *const cases[][2] = {
        {"run --set", "option '--set' needs a value (key.path=value)"},
        {"run x.cfg -o", "option '-o' needs a value (an output folder)"},
        {"check x.cfg --threads", "option '--threads' needs a value"},
        {"run --resume", "option '--resume' needs a value (a run folder)"},
        {"run x.cfg --threads two", "--threads needs a number from 1 to 1024 (got 'two')"},
    };
    for (size_t k = 0; k < sizeof cases / sizeof *cases; k++) {
        char *out;
        assert_int_equal(t_cli(NULL, cases[k][0], &out), EXIT_USAGE);
        assert_has(out, cases[k][1]);
        assert_lacks(out, "unknown option");
        free(out);
    }
}

/* dimension has no silent default, and a scenario must say how long it runs; run writes
 * nothing for either */
static void dimension_and_duration_required(void **state)
{
    (void)state;
    char *out, args[700];
    const char *nodim = "contact = { normal = { law = \"hertz\"; }; };\n"
                        "time = { step = 1.0e-5; duration = 0.001; };\n";
    assert_int_equal(cli_on("check", "nodim.cfg", nodim, NULL, &out), EXIT_INPUT);
    assert_has(out, "nodim.cfg: 'dimension' is missing: give dimension = 2;");
    free(out);
    const char *nodur = scene_with(NULL, "time = { step = 1.0e-5; };");
    assert_int_equal(cli_on("check", "nodur.cfg", nodur, NULL, &out), EXIT_INPUT);
    assert_has(out, "nodur.cfg: nothing to run: give time.duration (s) or a stages list");
    free(out);
    char empty[4200];
    snprintf(empty, sizeof empty, "%sstages = ();\n", nodur);
    const char *dir = t_tmpdir();
    snprintf(args, sizeof args, "-o %s/out -q", dir);
    assert_int_equal(cli_on("run", "nodur.cfg", empty, args, &out), EXIT_INPUT);
    assert_has(out, "nothing to run: give time.duration (s) or a stages list (stages is empty)");
    free(out);
    snprintf(args, sizeof args, "%s/out", dir);
    assert_null(t_read(args));   /* not even the folder */
    FILE *f = fopen(args, "r");
    assert_null(f);
}

/* a stiff scene's ETA (years of wall time) is printed in days, not as overflowed hours */
static void eta_of_a_stiff_scene(void **state)
{
    (void)state;
    char cmd[2048], log[700];
    const char *cfg = t_write("stiff.cfg", scene_with(
        "particles = ( { generator = \"points\"; x = [0.0, 0.01, 0.03, 0.01]; "
        "r = [0.005, 0.005]; } );", "time = { step = \"auto\"; duration = 1.0e6; };"));
    snprintf(log, sizeof log, "%s/stiff.log", t_tmpdir());
    /* SIGINT after 2 s: the run stops, saying where it stood with a last progress line
     * (--foreground: only granite gets the signal, once; a second would stop it at once) */
    snprintf(cmd, sizeof cmd, "env GRANITE_PLUGIN_PATH= LTDL_LIBRARY_PATH= timeout --foreground -s INT -k 60 2 "
             "%s run %s -o %s/out --set output.vtk=false --set materials.[0].E=1.0e25 > %s 2>&1",
             GR_CLI, cfg, t_tmpdir(),
             log);
    int st = system(cmd);
    char *out = t_read(log);
    print_message("exit %d: %s", st, out);
    assert_has(out, "ETA > 10000 days");
    assert_has(out, "interrupted (signal 2)");
    assert_lacks(out, "ETA -");
    free(out);
}

/* a random fill that cannot fit is refused at once; a long one shows its progress */
static void impossible_fill_refused(void **state)
{
    (void)state;
    char *out;
    const char *big = scene_with("particles = ( { generator = \"random\"; count = 1000000; "
                                 "min = [0.0, 0.0]; max = [0.1, 0.1]; radius = 0.001; } );",
                                 NULL);
    assert_int_equal(cli_on("check", "fill.cfg", big, NULL, &out), EXIT_INPUT);
    assert_has(out, "fill.cfg:6: 1000000 particles of radius 0.001 to 0.001 m would fill 314 of "
                    "the region's area; a random fill jams below 0.56");
    free(out);
    /* 0.555 of the area with a million attempts a grain: slow, and said to be going on */
    char cmd[2048], log[700];
    const char *cfg = t_write("slow.cfg", scene_with(
        "particles = ( { generator = \"random\"; count = 28250; min = [0.0, 0.0]; "
        "max = [0.2, 0.2]; radius = 0.0005; attempts = 1000000; } );", NULL));
    snprintf(log, sizeof log, "%s/slow.log", t_tmpdir());
    snprintf(cmd, sizeof cmd, "env GRANITE_PLUGIN_PATH= LTDL_LIBRARY_PATH= timeout -s KILL 4 "
             "%s run %s -o %s/out > %s 2>&1", GR_CLI, cfg, t_tmpdir(), log);
    int st = system(cmd);
    out = t_read(log);
    print_message("exit %d: %s", st, out);
    assert_has(out, "granite: placing particles: ");
    assert_has(out, " of 28250 after ");
    free(out);
}

/* ---- the whole scenario before the first byte --------------------------------------- */

/* every file of a folder, concatenated with its name (malloc'd): equal strings, equal
 * folders */
static char *folder_image(const char *dir)
{
    char cmd[2400], path[700];
    snprintf(path, sizeof path, "%.600s.image", dir);
    snprintf(cmd, sizeof cmd, "cd '%s' && for f in $(ls | sort); do echo \"== $f\"; "
             "od -An -tx1 \"$f\"; done > '%s'", dir, path);
    assert_int_equal(system(cmd), 0);
    return t_read(path);
}

/* two stages with belt overrides; the loading stage's text is spliced in */
static const char *staged(const char *loading_walls, const char *walls)
{
    static char buf[4096];
    snprintf(buf, sizeof buf,
             "dimension = 2;\n"
             "gravity = [0.0, -9.81];\n"
             "materials = ( { name = \"glass\"; density = 2500.0; E = 1.0e7; nu = 0.25; } );\n"
             "contact = { normal = { law = \"hertz\"; }; damping = { law = \"tsuji\"; e = 0.5; }; };\n"
             "walls = ( %s );\n"
             "particles = ( { generator = \"random\"; count = 20; min = [-0.05, 0.0];\n"
             "  max = [0.05, 0.05]; radius = 0.002; seed = 3; } );\n"
             "time = { step = \"auto\"; };\n"
             "output = { every = 0.002; figures = false; };\n"
             "stages = ( { name = \"settle\"; duration = 0.004;\n"
             "             walls = { floor = { speed = 0.0; }; }; },\n"
             "           { name = \"loading\"; duration = 0.004; %s } );\n",
             walls ? walls : "{ name = \"floor\"; law = \"belt\"; point = [0.0, 0.0]; "
                             "normal = [0.0, 1.0]; speed = 0.01; }",
             loading_walls ? loading_walls : "");
    return buf;
}

static void late_errors_found_before_writing(void **state)
{
    (void)state;
    static const struct {
        const char *loading, *walls, *expect;
    } bad[] = {
        {"walls = { floor = { sped = 1.0; }; };", NULL,
         "staged.cfg:12: boundary 'belt' (wall 'floor'): unknown parameter 'sped'"},
        {"walls = { flor = { speed = 1.0; }; };", NULL, "staged.cfg:12: stage names unknown "
                                                        "wall 'flor'"},
        {"walls = { floor = { speed = \"fast\"; }; };", NULL, "'speed' must be a number"},
        {"walls = { floor = { profile = \"zigzag\"; }; };", NULL, "staged.cfg:12: "},
        {NULL, "{ name = \"floor\"; law = \"belt\"; point = [0.0, 0.0]; normal = [0.0, 1.0]; },"
               " { name = \"floor\"; law = \"wall\"; point = [0.0, 0.1]; normal = [0.0, -1.0]; }",
         "staged.cfg:5: two walls are named 'floor'"},
    };
    char dir[600], args[1400], *out;
    snprintf(dir, sizeof dir, "%s/run", t_tmpdir());
    snprintf(args, sizeof args, "run %s -o %s -q", t_write("staged.cfg", staged(NULL, NULL)),
             dir);
    assert_int_equal(t_cli("GRANITE_NO_CACHE=1", args, &out), EXIT_OK);
    free(out);
    char *before = folder_image(dir);
    for (size_t k = 0; k < sizeof bad / sizeof *bad; k++) {
        const char *cfg = t_write("staged.cfg", staged(bad[k].loading, bad[k].walls));
        for (int run = 0; run < 2; run++) {
            if (run)   /* --overwrite: even told to replace it, a refused input keeps it */
                snprintf(args, sizeof args, "run %s -o %s -q --overwrite", cfg, dir);
            else
                snprintf(args, sizeof args, "check %s", cfg);
            int rc = t_cli("GRANITE_NO_CACHE=1", args, &out);
            print_message("%s %zu: exit %d: %s", run ? "run" : "check", k, rc, out);
            assert_int_equal(rc, EXIT_INPUT);
            assert_has(out, bad[k].expect);
            free(out);
        }
        char *after = folder_image(dir);
        assert_string_equal(before, after);   /* run.args, walls.csv, checkpoint untouched */
        free(after);
    }
    free(before);
}

/* a random fill whose region reaches behind a wall is refused as such */
static void region_outside_walls_refused(void **state)
{
    (void)state;
    char *out;
    const char *text = scene_with("particles = ( { generator = \"random\"; count = 20; "
                                  "min = [-0.05, -0.02]; max = [0.05, 0.05]; radius = 0.002; } );",
                                  NULL);
    assert_int_equal(cli_on("check", "region.cfg", text, NULL, &out), EXIT_INPUT);
    assert_has(out, "region.cfg:6: the region reaches outside wall 'floor' (a grain centred at "
                    "(-0.048, -0.018) would be behind it)");
    free(out);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(no_particles_with_explicit_step_runs),
        cmocka_unit_test(empty_particle_file_refused),
        cmocka_unit_test(wide_integers_keep_their_value),
        cmocka_unit_test(set_auto_and_types),
        cmocka_unit_test(syntax_errors_name_column_and_token),
        cmocka_unit_test(unreadable_scenarios_said_plainly),
        cmocka_unit_test(option_without_value),
        cmocka_unit_test(dimension_and_duration_required),
        cmocka_unit_test(eta_of_a_stiff_scene),
        cmocka_unit_test(impossible_fill_refused),
        cmocka_unit_test(late_errors_found_before_writing),
        cmocka_unit_test(region_outside_walls_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
