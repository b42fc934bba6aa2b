/* What reaches a run's folder (issue #21): no non-finite value or guard-tripping state in
 * walls.csv, the frames or the checkpoint, even with --force and a step far too large; and
 * never the files of two runs: a used folder is refused unless --overwrite, which removes
 * the earlier run's files once the new scenario has passed. */
#include "support.h"
#include "cli.h"

#include <ctype.h>
#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

static void assert_has(const char *text, const char *part)
{
    if (!strstr(text, part))
        fail_msg("expected \"%s\" in:\n%s", part, text);
}

/* 200 grains falling into a box with a step 5.8 times the Rayleigh time, forced: they blow
 * up within a few dozen steps; an output every 2 steps and a checkpoint every 4 */
static const char *BLOW =
    "dimension = 2;\n"
    "gravity = [0.0, -9.81];\n"
    "materials = ( { name = \"glass\"; density = 2500.0; E = 1.0e7; nu = 0.25; } );\n"
    "contact = { normal = { law = \"hertz\"; }; damping = { law = \"tsuji\"; e = 0.5; }; };\n"
    "walls = ( { name = \"AB\"; law = \"wall\"; point = [-0.05, 0.0]; normal = [1.0, 0.0]; },\n"
    "          { name = \"BC\"; law = \"wall\"; point = [0.0, 0.0]; normal = [0.0, 1.0]; },\n"
    "          { name = \"CD\"; law = \"wall\"; point = [0.05, 0.0]; normal = [-1.0, 0.0]; } );\n"
    "particles = ( { generator = \"random\"; count = 200; min = [-0.05, 0.0]; max = [0.05, 0.2];\n"
    "  radius = [0.002, 0.003]; seed = 7; } );\n"
    "time = { step = 1.0e-3; duration = 0.5; };\n"
    "output = { every = 0.002; checkpoint_every = 0.004; figures = false; };\n";

/* a token of letters that spells nan or inf (any case) */
static int has_non_finite(const char *text)
{
    for (const char *p = text; *p; p++) {
        if (!isalpha((unsigned char)*p) || (p > text && isalpha((unsigned char)p[-1])))
            continue;
        if (!strncasecmp(p, "nan", 3) || !strncasecmp(p, "inf", 3))
            return 1;
    }
    return 0;
}

/* the largest magnitude of the number columns of walls.csv (time to escaped) */
static double csv_max(const char *csv)
{
    double big = 0;
    for (const char *line = csv; line && *line; line = strchr(line, '\n') ? strchr(line, '\n') + 1
                                                                           : NULL) {
        if (*line == '#' || *line == 't')
            continue;
        const char *p = line;
        for (int col = 0; p && *p && *p != '\n'; col++) {
            if (col >= 4)
                big = fmax(big, fabs(atof(p)));
            p = strpbrk(p, ",\n");
            p = p && *p == ',' ? p + 1 : NULL;
        }
    }
    return big;
}

static void no_bad_state_in_any_file(void **state)
{
    (void)state;
    char dir[600], args[1400], path[1200], *out;
    snprintf(dir, sizeof dir, "%s/blow", t_tmpdir());
    const char *cfg = t_write("blow.cfg", BLOW);
    snprintf(args, sizeof args, "run %s -o %s -q --force", cfg, dir);
    int rc = t_cli(NULL, args, &out);
    print_message("exit %d: %s", rc, out);
    assert_int_equal(rc, EXIT_NUMERIC);
    assert_has(out, "guard: ");
    const char *kept = strstr(out, "the last good checkpoint (t = ");
    assert_non_null(kept);
    double t_kept = atof(kept + strlen("the last good checkpoint (t = "));
    free(out);
    /* every file but the checkpoint is text: no nan or inf in any, no wild force */
    DIR *dd = opendir(dir);
    assert_non_null(dd);
    int files = 0;
    for (struct dirent *e; (e = readdir(dd));) {
        if (e->d_name[0] == '.' || strstr(e->d_name, ".ckpt"))
            continue;
        snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
        char *text = t_read(path);
        assert_non_null(text);
        if (has_non_finite(text))
            fail_msg("%s holds a non-finite value", e->d_name);
        if (!strcmp(e->d_name, "walls.csv")) {
            print_message("walls.csv: largest value %g\n", csv_max(text));
            assert_true(csv_max(text) < 1e3);   /* N, N/m, m: a sound state's scale */
        }
        free(text);
        files++;
    }
    closedir(dd);
    assert_true(files >= 3);
    /* the checkpoint kept is a good state: finite, and every grain within the travel guard */
    gr_diag d = {0};
    gr_registry *reg;
    gr_scenario *sc;
    gr_run *run;
    gr_sim *sim;
    assert_int_equal(gr_registry_open(NULL, &reg, &d), GR_OK);
    assert_int_equal(gr_scenario_load(cfg, NULL, NULL, 0, &sc, &d), GR_OK);
    gr_run_options opt = {.log = fopen("/dev/null", "w"), .force = 1};
    assert_int_equal(t_run_create(sc, reg, &opt, &run, &sim, &d), GR_OK);
    snprintf(path, sizeof path, "%s/checkpoint.ckpt", dir);
    if (gr_run_resume(run, path, &d))
        fail_msg("the kept checkpoint does not load: %s", d.msg);
    print_message("checkpoint at t = %g s (named %g s)\n", gr_sim_time(sim), t_kept);
    assert_true(fabs(gr_sim_time(sim) - t_kept) < 1e-9);
    const double *r = gr_sim_field(sim, GR_FIELD_RADIUS, 0);
    double worst = 0;
    for (size_t i = 0; i < gr_sim_count(sim); i++) {
        double v2 = 0;
        for (int a = 0; a < 2; a++) {
            double v = gr_sim_field(sim, GR_FIELD_VELOCITY, a)[i];
            assert_true(isfinite(v));
            v2 += v * v;
        }
        worst = fmax(worst, sqrt(v2) * gr_sim_dt(sim) / r[i]);
    }
    print_message("largest travel per step in the kept checkpoint: %.3g radii\n", worst);
    assert_true(worst <= 0.5);
    gr_run_destroy(run);
    gr_scenario_free(sc);
    gr_registry_close(reg);
    fclose(opt.log);
    /* a run stopped by its guard did not finish: granite compare refuses it by name */
    snprintf(args, sizeof args, "compare %s %s", dir, dir);
    rc = t_cli(NULL, args, &out);
    print_message("compare with an unfinished run: exit %d: %s", rc, out);
    assert_int_equal(rc, EXIT_INPUT);
    assert_has(out, "did not finish");
    assert_has(out, dir);
    free(out);
}

/* 40 grains settling for DURATION s, a frame every 2 ms */
static const char *settle_scene(const char *name, double duration)
{
    static char text[2000];
    snprintf(text, sizeof text,
             "dimension = 2;\n"
             "gravity = [0.0, -9.81];\n"
             "materials = ( { name = \"glass\"; density = 2500.0; E = 1.0e7; nu = 0.25; } );\n"
             "contact = { normal = { law = \"hertz\"; }; damping = { law = \"tsuji\"; e = 0.5; "
             "}; };\n"
             "walls = ( { name = \"BC\"; law = \"wall\"; point = [0.0, 0.0]; normal = [0.0, "
             "1.0]; } );\n"
             "particles = ( { generator = \"random\"; count = 40; min = [-0.05, 0.0]; max = "
             "[0.05, 0.05];\n  radius = [0.002, 0.003]; seed = 3; } );\n"
             "time = { duration = %g; };\n"
             "output = { every = 0.002; figures = false; };\n", duration);
    return t_write(name, text);
}

/* "name cksum" of every file of dir, sorted: equal images, untouched files */
static char *folder_image(const char *dir)
{
    char cmd[1600], path[700];
    snprintf(path, sizeof path, "%.600s.image", dir);
    snprintf(cmd, sizeof cmd, "cd '%s' && for f in $(ls | sort); do echo \"$f $(cksum < "
             "\"$f\")\"; done > '%s'", dir, path);
    assert_int_equal(system(cmd), 0);
    char *text = t_read(path);
    assert_non_null(text);
    return text;
}

static int exists(const char *dir, const char *name)
{
    char path[900];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    FILE *f = fopen(path, "r");
    if (f)
        fclose(f);
    return f != NULL;
}

/* the number of particles_*.vtp files in dir */
static int count_frames(const char *dir)
{
    int n = 0;
    DIR *dd = opendir(dir);
    assert_non_null(dd);
    for (struct dirent *e; (e = readdir(dd));)
        n += !strncmp(e->d_name, "particles_", 10) && strstr(e->d_name, ".vtp");
    closedir(dd);
    return n;
}

/* run A, with the study's files and a user's file beside it, then attempts of run B into
 * the same folder */
static void used_folder_refused(void **state)
{
    (void)state;
    char dir[600], args[1400], cmd[1400], *out;
    snprintf(dir, sizeof dir, "%s/used", t_tmpdir());
    snprintf(args, sizeof args, "run %s -o %s -q", settle_scene("a.cfg", 0.04), dir);
    assert_int_equal(t_cli(NULL, args, &out), 0);
    free(out);
    int frames_a = count_frames(dir);
    snprintf(cmd, sizeof cmd, "cd %s && echo old > report.md && echo old > tracks.csv && "
             "echo old > fig4_trajectories.png && echo old > fig3_layers_0.png && "
             "echo mine > notes.txt", dir);
    assert_int_equal(system(cmd), 0);
    char *before = folder_image(dir);
    const char *cfg_b = settle_scene("b.cfg", 0.01);

    snprintf(args, sizeof args, "run %s -o %s -q", cfg_b, dir);
    int rc = t_cli(NULL, args, &out);
    print_message("into a used folder: exit %d: %s", rc, out);
    assert_int_equal(rc, EXIT_USAGE);
    assert_has(out, dir);
    assert_has(out, "already holds a run");
    assert_has(out, "--overwrite");
    free(out);
    char *after = folder_image(dir);
    assert_string_equal(before, after);
    free(after);

    /* --overwrite with a scenario that does not pass: the earlier run stays whole */
    snprintf(args, sizeof args, "run %s -o %s -q --overwrite --set time.duration=-1", cfg_b,
             dir);
    rc = t_cli(NULL, args, &out);
    print_message("--overwrite, a bad scenario: exit %d: %s", rc, out);
    assert_int_equal(rc, EXIT_INPUT);
    free(out);
    after = folder_image(dir);
    assert_string_equal(before, after);
    free(after);
    free(before);

    /* --overwrite: only B's files, the user's file kept */
    snprintf(args, sizeof args, "run %s -o %s -q --overwrite", cfg_b, dir);
    assert_int_equal(t_cli(NULL, args, &out), 0);
    free(out);
    int frames_b = count_frames(dir);
    print_message("frames: run A %d, run B %d after --overwrite\n", frames_a, frames_b);
    assert_true(frames_b > 0 && frames_b < frames_a);
    char path[900];
    snprintf(path, sizeof path, "%s/particles.pvd", dir);
    char *pvd = t_read(path);
    int listed = 0;
    for (const char *p = pvd; (p = strstr(p, "<DataSet")); p++)
        listed++;
    free(pvd);
    assert_int_equal(listed, frames_b);   /* no frame the .pvd does not list */
    assert_false(exists(dir, "report.md") || exists(dir, "tracks.csv") ||
                 exists(dir, "fig4_trajectories.png") || exists(dir, "fig3_layers_0.png"));
    assert_true(exists(dir, "notes.txt") && exists(dir, "walls.csv"));
    snprintf(path, sizeof path, "%s/run.args", dir);
    char *args_b = t_read(path);
    assert_has(args_b, "b.cfg");
    assert_has(args_b, "\nfinished t = ");
    free(args_b);
}

/* a folder without a run's files (empty, or a user's files only) is used as it is; and
 * --overwrite belongs to a new run, not to --resume */
static void unused_folder_accepted(void **state)
{
    (void)state;
    char dir[600], args[1400], *out;
    snprintf(dir, sizeof dir, "%s", t_tmpdir());   /* exists, empty */
    snprintf(args, sizeof args, "run %s -o %s -q", settle_scene("c.cfg", 0.004), dir);
    int rc = t_cli(NULL, args, &out);
    print_message("an empty folder: exit %d: %s", rc, out);
    assert_int_equal(rc, 0);
    free(out);
    assert_true(exists(dir, "walls.csv"));
    snprintf(args, sizeof args, "run --resume %s -q --overwrite", dir);
    rc = t_cli(NULL, args, &out);
    print_message("--resume --overwrite: exit %d: %s", rc, out);
    assert_int_equal(rc, EXIT_USAGE);
    assert_has(out, "--overwrite");
    free(out);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(no_bad_state_in_any_file),
        cmocka_unit_test(used_folder_refused),
        cmocka_unit_test(unused_folder_accepted),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
