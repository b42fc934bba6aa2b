/* Fuzz harness: the stages list, with its per-stage wall overrides, of a fixed belt scene.
 * The input is the text inside `stages = ( ... );`. gr_run_create checks every stage's
 * overrides (names, values, each boundary plugin's create) before anything runs; what it
 * accepts must then apply at each stage's start without an input error, which the harness
 * asserts (abort), so a check that lets an override through that a stage start refuses is
 * a crash the fuzzer reports. Accepted scenes step twice per stage. */
#include "fuzz.h"

static const char *STAGES_SCENE =
    "dimension = 2;\n"
    "materials = ( { name = \"glass\"; density = 2500.0; E = 1.0e7; nu = 0.25; } );\n"
    "contact = { normal = { law = \"hertz\"; }; tangential = { law = \"coulomb\"; mu = 0.5; }; };\n"
    "walls = (\n"
    "  { name = \"AB\"; law = \"belt\"; point = [-0.05, 0.0]; normal = [1.0, 0.0]; speed = 0.05; },\n"
    "  { name = \"BC\"; law = \"belt\"; point = [0.0, 0.0]; normal = [0.0, 1.0]; speed = 0.05; },\n"
    "  { name = \"CD\"; law = \"wall\"; point = [0.05, 0.0]; normal = [-1.0, 0.0]; } );\n"
    "particles = ( { generator = \"points\"; x = [0.0, 0.01, 0.01, 0.01, -0.01, 0.01];\n"
    "  r = [0.003, 0.003, 0.003]; } );\n"
    "time = { step = \"auto\"; };\n"
    "stages = (\n%s\n);\n";

/* returns 1 when the scene was accepted */
int gr_fuzz_stages(const uint8_t *data, size_t size)
{
    size_t cap = strlen(STAGES_SCENE) + size + 1;
    char *body = malloc(size + 1), *text = malloc(cap);
    if (!body || !text) {
        free(body);
        free(text);
        return 0;
    }
    memcpy(body, data, size);
    body[size] = 0;
    snprintf(text, cap, STAGES_SCENE, body);
    gr_diag d = {0};
    gr_scenario *sc = NULL;
    gr_run *run = NULL;
    int ok = 0;
    if (!gr_scenario_load("fuzz_stages.cfg", text, NULL, 0, &sc, &d)) {
        gr_run_options opt = fuzz_options();
        if (!gr_run_create(sc, fuzz_registry(), &opt, &run, &d)) {
            ok = 1;
            for (int k = 0; k < run->nstages; k++) {
                gr_diag e = {0};
                if (gr_run_apply_stage_walls(run, run->stages[k].walls, &e)) {
                    fprintf(stderr, "fuzz_stages: stage %d was accepted at creation but "
                            "refused at its start: %s\n", k, e.msg);
                    abort();
                }
                gr_sim_step(gr_run_sim(run), 2, &e);
            }
            gr_run_destroy(run);
        }
    }
    gr_scenario_free(sc);
    free(text);
    free(body);
    return ok;
}

#ifndef GR_FUZZ_NO_MAIN
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    gr_fuzz_stages(data, size);
    return 0;
}
#endif
