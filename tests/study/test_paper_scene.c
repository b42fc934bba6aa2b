/* The paper's scene end to end, reduced (studies/belt_vortex/scenarios/belt_vortex_small.cfg: ~800 particles):
 * every stage runs through the CLI and every output file appears, with the stress CSV
 * parseable and the pictures PNGs of the stated size; a second run reuses the settled
 * packing and reproduces the first run's loading stage bit for bit. */
#include "support.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define SMALL GR_SOURCE_DIR "/studies/belt_vortex/scenarios/belt_vortex_small.cfg"
/* short loading, fewer samples: seconds of CPU */
#define SETS "--set stages.[1].duration=0.3 --set output.every=0.03 --set study.picture_size=[640,360] "

static void png_size(const char *path, unsigned *w, unsigned *h)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        fail_msg("missing picture %s", path);
    unsigned char b[24];
    size_t n = fread(b, 1, sizeof b, f);
    fclose(f);
    assert_int_equal(n, 24);
    assert_memory_equal(b + 1, "PNG", 3);
    assert_memory_equal(b + 12, "IHDR", 4);
    *w = (unsigned)b[16] << 24 | (unsigned)b[17] << 16 | (unsigned)b[18] << 8 | b[19];
    *h = (unsigned)b[20] << 24 | (unsigned)b[21] << 16 | (unsigned)b[22] << 8 | b[23];
}

static char *loading_rows(const char *csv)
{
    char *all = t_read(csv), *out = calloc(strlen(all) + 1, 1);
    for (char *line = strtok(all, "\n"); line; line = strtok(NULL, "\n"))
        if (strstr(line, ",loading,")) {
            strcat(out, line);
            strcat(out, "\n");
        }
    free(all);
    return out;
}

static void check_csv(const char *csv)
{
    char *text = t_read(csv);
    assert_non_null(text);
    assert_non_null(strstr(text, "time_s,stage,wall,contacts,fn_sum_N,ft_sum_N"));
    assert_non_null(strstr(text, "sigma_n_N_per_m,tau_N_per_m"));
    int rows = 0, walls_seen = 0;
    for (char *line = strtok(text, "\n"); line; line = strtok(NULL, "\n")) {
        if (line[0] == '#' || line[0] == 't')
            continue;
        double t, v[8];
        char stage[32], wall[32];
        int c;
        int got = sscanf(line, "%lf,%31[^,],%31[^,],%d,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf", &t,
                         stage, wall, &c, &v[0], &v[1], &v[2], &v[3], &v[4], &v[5], &v[6],
                         &v[7]);
        if (got != 12)
            fail_msg("unparseable walls.csv row: %s", line);
        rows++;
        walls_seen |= (strcmp(wall, "AB") == 0) | (strcmp(wall, "BC") == 0) << 1 |
                      (strcmp(wall, "CD") == 0) << 2;
    }
    print_message("walls.csv: %d rows\n", rows);
    assert_true(rows > 30);
    assert_int_equal(walls_seen, 7);
    free(text);
}

/* summary.csv holds the report's numbers: the CD/AB row's mean is the one report.md prints */
static void check_summary(const char *dir)
{
    char path[600], want[64];
    snprintf(path, sizeof path, "%s/summary.csv", dir);
    char *csv = t_read(path);
    if (!csv)
        fail_msg("missing %s", path);
    assert_true(strncmp(csv, "quantity,mean,half_95,unit,batches,", 35) == 0);
    const char *row = strstr(csv, "\nsigma_n_CD_over_AB,");
    assert_non_null(row);
    double q = strtod(row + strlen("\nsigma_n_CD_over_AB,"), NULL);
    assert_true(isfinite(q) && q > 0);
    assert_null(strstr(csv, "nan"));
    snprintf(path, sizeof path, "%s/report.md", dir);
    char *md = t_read(path);
    snprintf(want, sizeof want, "| %.3f ", q);
    if (!md || !strstr(md, want))
        fail_msg("report.md does not print the CD/AB ratio %s of summary.csv", want);
    free(md);
    free(csv);
}

static void all_outputs(void **state)
{
    (void)state;
    const char *cache = t_tmpdir();
    char dir1[300], dir2[300], args[1200], env[400], path[600], *out;
    snprintf(dir1, sizeof dir1, "%s/run1", cache);
    snprintf(dir2, sizeof dir2, "%s/run2", cache);
    snprintf(env, sizeof env, "GRANITE_CACHE_DIR=%s/cache", cache);
    snprintf(args, sizeof args, "run %s " SETS "-o %s", SMALL, dir1);
    int rc = t_cli(env, args, &out);
    if (rc)
        fail_msg("run failed (%d):\n%s", rc, out);
    assert_non_null(strstr(out, "saved the settled packing"));
    free(out);
    const char *pngs[] = {"fig3_layers_0.png", "fig3_layers_5.png", "fig4_trajectories.png"};
    for (size_t k = 0; k < 3; k++) {
        unsigned w, h;
        snprintf(path, sizeof path, "%s/%s", dir1, pngs[k]);
        png_size(path, &w, &h);
        assert_int_equal(w, 640);
        assert_int_equal(h, 360);
    }
    unsigned w, h;
    snprintf(path, sizeof path, "%s/fig5_stresses.png", dir1);
    png_size(path, &w, &h);
    assert_int_equal(w, 640);
    const char *files[] = {"report.md", "tracks.csv", "particles.pvd", "particles_00000.vtp",
                           "contacts.pvd", "contacts_00000.vtp", "walls.vtp", "walls.json",
                           "open_in_paraview.py"};
    for (size_t k = 0; k < sizeof files / sizeof *files; k++) {
        snprintf(path, sizeof path, "%s/%s", dir1, files[k]);
        char *text = t_read(path);
        if (!text || !text[0])
            fail_msg("missing or empty %s", path);
        if (k == 0) {   /* the report carries the checks with measured values */
            assert_non_null(strstr(text, "sigma_n(CD) / sigma_n(AB)"));
            assert_non_null(strstr(text, "floor normal force / weight"));
            assert_non_null(strstr(text, "vortex"));
            assert_non_null(strstr(text, "hertz"));
        }
        free(text);
    }
    snprintf(path, sizeof path, "%s/walls.csv", dir1);
    check_csv(path);
    check_summary(dir1);

    /* second run: the packing comes from the cache, and the loading is the same run */
    snprintf(args, sizeof args, "run %s " SETS "-o %s", SMALL, dir2);
    rc = t_cli(env, args, &out);
    if (rc)
        fail_msg("second run failed (%d):\n%s", rc, out);
    assert_non_null(strstr(out, "reusing the settled packing"));
    free(out);
    char p1[600], p2[600];
    snprintf(p1, sizeof p1, "%s/walls.csv", dir1);
    snprintf(p2, sizeof p2, "%s/walls.csv", dir2);
    char *a = loading_rows(p1), *b = loading_rows(p2);
    assert_true(strlen(a) > 100);
    assert_string_equal(a, b);
    free(a);
    free(b);
}

/* the embedded default is the paper's scene; check resolves it without running */
static void default_is_paper_scene(void **state)
{
    (void)state;
    char *out;
    assert_int_equal(t_cli(NULL, "check " GR_SOURCE_DIR "/studies/belt_vortex/scenarios/belt_vortex.cfg", &out), 0);
    assert_non_null(strstr(out, "belt"));
    assert_non_null(strstr(out, "packing"));
    free(out);
    assert_int_equal(t_cli(NULL, "check " GR_SOURCE_DIR "/studies/belt_vortex/scenarios/belt_vortex_psi0.cfg", &out),
                     0);
    free(out);
    assert_int_equal(t_cli(NULL, "check " GR_SOURCE_DIR "/studies/belt_vortex/scenarios/lab_container.cfg", &out),
                     0);
    assert_non_null(strstr(out, "rough-floor"));
    free(out);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(all_outputs),
        cmocka_unit_test(default_is_paper_scene),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
