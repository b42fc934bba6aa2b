/* Fuzz harness: the CSV particle reader (generator = "file") on arbitrary bytes, in 2D or
 * 3D (the first byte picks) with two materials, so the x,y[,z],r[,material] columns, the
 * header and comment rules, number parsing and line lengths all see bad input. Accepted
 * files are stepped a little. */
#include "fuzz.h"

static const char *SCENE_FMT =
    "dimension = %d;\n"
    "materials = ( { name = \"glass\"; density = 2500.0; E = 1.0e7; nu = 0.25; },\n"
    "              { name = \"steel\"; density = 7800.0; E = 2.0e8; nu = 0.3; } );\n"
    "contact = { normal = { law = \"hertz\"; }; tangential = { law = \"coulomb\"; mu = 0.5; }; };\n"
    "particles = ( { generator = \"file\"; path = \"%s\"; material = \"glass\"; } );\n"
    "time = { step = \"auto\"; };\n";

/* returns 1 when the file was accepted */
int gr_fuzz_csv(const uint8_t *data, size_t size)
{
    if (size < 1)
        return 0;
    int dim = data[0] & 1 ? 3 : 2;
    const char *path = fuzz_path("particles.csv");
    if (fuzz_write(path, data + 1, size - 1))
        return 0;
    char text[2048];
    snprintf(text, sizeof text, SCENE_FMT, dim, path);
    gr_diag d = {0};
    gr_scenario *sc = NULL;
    gr_run *run = NULL;
    int ok = 0;
    if (!gr_scenario_load("fuzz_csv.cfg", text, NULL, 0, &sc, &d)) {
        gr_run_options opt = fuzz_options();
        if (!gr_run_create(sc, fuzz_registry(), &opt, &run, &d)) {
            ok = 1;
            gr_sim_step(gr_run_sim(run), 2, &d);
            gr_run_destroy(run);
        }
    }
    gr_scenario_free(sc);
    unlink(path);
    return ok;
}

#ifndef GR_FUZZ_NO_MAIN
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    gr_fuzz_csv(data, size);
    return 0;
}
#endif
