/* The files a run writes for people and programs to open: walls.csv with its header line
 * first and walls.json beside it; the snapshots and contact networks as VTK PolyData
 * (binary compressed by default, ASCII on request, a wrong format refused naming file and
 * value); the walls and the ParaView script once. The pair-force API behind the contact
 * network: recorded for every output instant, consistent with the per-particle counts.
 * (tests/python reads the same files with VTK and numpy.) */
#include "support.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"

/* a small 2D box: 150 grains dropped between three walls, settled for 0.15 s */
static const char *scene =
    "dimension = 2; gravity = [0.0, -9.81];\n"
    "materials = ( { name = \"g\"; density = 2500.0; E = 1.0e7; nu = 0.25; } );\n"
    "contact = { normal = { law = \"hertz\"; }; damping = { law = \"tsuji\"; e = 0.5; };\n"
    "  tangential = { law = \"coulomb\"; mu = 0.5; }; rolling = { law = \"a\"; mu_r = 0.2; }; };\n"
    "walls = ( { name = \"L\"; law = \"wall\"; point = [-0.03, 0.0]; normal = [1.0, 0.0]; },\n"
    "  { name = \"F\"; law = \"wall\"; point = [0.0, 0.0]; normal = [0.0, 1.0]; },\n"
    "  { name = \"R\"; law = \"wall\"; point = [0.03, 0.0]; normal = [-1.0, 0.0]; } );\n"
    "particles = ( { generator = \"random\"; count = 150; min = [-0.03, 0.0];\n"
    "  max = [0.03, 0.08]; radius = [0.0015, 0.002]; seed = 3; material = \"g\"; } );\n"
    "time = { step = \"auto\"; fraction = 0.2; duration = 0.15; };\n"
    "output = { every = 0.05; };\n";

static char *read_file_in(const char *dir, const char *name)
{
    char path[800];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    return t_read(path);
}

static void run_scene(const char *dir, const char *sets)
{
    const char *cfg = t_write("outputs.cfg", scene);
    char args[1400], *out;
    snprintf(args, sizeof args, "run %s -o %s --quiet %s", cfg, dir, sets);
    int rc = t_cli(NULL, args, &out);
    if (rc != EXIT_OK)
        fail_msg("granite run failed (%d):\n%s", rc, out);
    free(out);
}

static void walls_csv_header_first(void **state)
{
    (void)state;
    const char *dir = t_tmpdir();
    run_scene(dir, "");
    char *csv = read_file_in(dir, "walls.csv"), *meta = read_file_in(dir, "walls.json");
    assert_non_null(csv);
    assert_non_null(meta);
    /* numpy.genfromtxt(names=True) and pandas take the first line as the names */
    assert_int_equal(strncmp(csv, "time_s,stage,wall,contacts,fn_sum_N,", 36), 0);
    assert_null(strchr(csv, '#'));
    assert_non_null(strstr(meta, "\"time_base\": \"run time"));
    assert_non_null(strstr(meta, "{\"name\": \"sigma_n_N_per_m\", \"unit\": \"N/m\""));
    assert_non_null(strstr(meta, "{\"name\": \"F\", \"measure_length_m\": 0}"));
    free(csv);
    free(meta);
}

static void snapshots_binary_by_default(void **state)
{
    (void)state;
    const char *dir = t_tmpdir();
    run_scene(dir, "");
    const char *files[] = {"particles_00000.vtp", "particles_00003.vtp", "contacts_00003.vtp",
                           "walls.vtp"};
    for (size_t k = 0; k < sizeof files / sizeof *files; k++) {
        char *v = read_file_in(dir, files[k]);
        if (!v)
            fail_msg("%s/%s missing", dir, files[k]);
        assert_non_null(strstr(v, "<VTKFile type=\"PolyData\""));
        assert_non_null(strstr(v, "compressor=\"vtkZLibDataCompressor\""));
        assert_non_null(strstr(v, "<AppendedData encoding=\"raw\">"));
        free(v);
    }
    char *p = read_file_in(dir, "particles_00003.vtp");
    /* every particle a vertex cell, and the arrays the brief lists */
    assert_non_null(strstr(p, "NumberOfPoints=\"150\" NumberOfVerts=\"150\""));
    const char *arrays[] = {"id", "radius", "mass", "material", "layer", "contacts",
                            "velocity", "force", "spin", "torque"};
    for (size_t k = 0; k < sizeof arrays / sizeof *arrays; k++) {
        char key[80];
        snprintf(key, sizeof key, "Name=\"%s\"", arrays[k]);
        if (!strstr(p, key))
            fail_msg("particles_00003.vtp has no array %s", arrays[k]);
    }
    free(p);
    char *pvd = read_file_in(dir, "contacts.pvd"), *py = read_file_in(dir, "open_in_paraview.py");
    assert_non_null(strstr(pvd, "file=\"contacts_00003.vtp\""));
    assert_non_null(strstr(py, "Glyph("));
    assert_non_null(strstr(py, "'layer'"));
    free(pvd);
    free(py);
}

static void snapshots_ascii_on_request(void **state)
{
    (void)state;
    const char *dir = t_tmpdir();
    run_scene(dir, "--set output.vtk_format=ascii --set output.contacts=false");
    char *v = read_file_in(dir, "particles_00001.vtp");
    assert_non_null(v);
    assert_non_null(strstr(v, "format=\"ascii\""));
    assert_null(strstr(v, "AppendedData"));
    free(v);
    assert_null(read_file_in(dir, "contacts_00001.vtp"));
}

static void vtk_format_checked(void **state)
{
    (void)state;
    const char *cfg = t_write("outputs.cfg", scene);
    char args[1400], *out;
    snprintf(args, sizeof args, "check %s --set output.vtk_format=binray", cfg);
    assert_int_equal(t_cli(NULL, args, &out), EXIT_INPUT);
    assert_non_null(strstr(out, "outputs.cfg"));
    assert_non_null(strstr(out, "'vtk_format' must be \"binary\" or \"ascii\" (got \"binray\")"));
    free(out);
}

/* the pair forces an output reads were recorded by the pass that made them, and each
 * particle's contact count is its number of touching pairs */
static void pair_forces_recorded(void **state)
{
    (void)state;
    gr_diag d = {0};
    gr_registry *reg;
    gr_scenario *sc;
    gr_run *run;
    gr_sim *sim;
    assert_int_equal(gr_registry_open(NULL, &reg, &d), GR_OK);
    assert_int_equal(gr_scenario_load("outputs.cfg", scene, NULL, 0, &sc, &d), GR_OK);
    gr_run_options opt = {.out_dir = t_tmpdir(), .threads = 2};
    if (t_run_create(sc, reg, &opt, &run, &sim, &d) || gr_run_execute(run, &d))
        fail_msg("run failed: %s", d.msg);
    const gr_pair_force *pf;
    size_t np, n = gr_sim_count(sim);
    int recorded = 0;
    assert_int_equal(gr_sim_pair_forces(sim, &pf, &np, &recorded, &d), GR_OK);
    assert_int_equal(recorded, 1);
    assert_true(np > n / 2);
    int32_t *count = calloc(n, sizeof *count), *mine = calloc(n, sizeof *mine);
    gr_sim_contact_counts(sim, count);
    for (size_t k = 0; k < np; k++) {
        assert_true(pf[k].i < pf[k].j && (size_t)pf[k].j < n);
        assert_true(k == 0 || pf[k - 1].i < pf[k].i ||
                    (pf[k - 1].i == pf[k].i && pf[k - 1].j < pf[k].j));
        assert_true(isfinite(pf[k].fn) && pf[k].ft >= 0 && isfinite(pf[k].ft));
        mine[pf[k].i]++;
        mine[pf[k].j]++;
    }
    assert_memory_equal(count, mine, n * sizeof *count);
    print_message("%zu pairs among %zu particles, recorded by the last pass\n", np, n);
    /* a step without recording: the pairs stay known, their forces do not */
    gr_sim_record_pair_forces(sim, 0);
    assert_int_equal(gr_sim_step(sim, 1, &d), GR_OK);
    assert_int_equal(gr_sim_pair_forces(sim, &pf, &np, &recorded, &d), GR_OK);
    assert_int_equal(recorded, 0);
    assert_true(np > 0 && isnan(pf[0].fn));
    free(count);
    free(mine);
    gr_run_destroy(run);
    gr_scenario_free(sc);
    gr_registry_close(reg);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(walls_csv_header_first),
        cmocka_unit_test(snapshots_binary_by_default),
        cmocka_unit_test(snapshots_ascii_on_request),
        cmocka_unit_test(vtk_format_checked),
        cmocka_unit_test(pair_forces_recorded),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
