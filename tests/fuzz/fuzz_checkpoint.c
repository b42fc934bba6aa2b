/* Fuzz harness: the checkpoint reader (gr_run_resume, which is gr_checkpoint_read plus the
 * output state). The first input byte picks the mode: even, the rest is the file as it is
 * (the checksum must stop almost everything); odd, the harness recomputes the FNV-1a
 * checksum after the mutation, so mutated counts, lengths and values reach the validation
 * behind it. An accepted file is stepped, so a state that passed validation but cannot be
 * run shows up too. The scene is fixed (fuzz_checkpoint_scene below, also the seed corpus's
 * scene: tests/fuzz/corpus/checkpoint/ holds checkpoints granite wrote for it). */
#include "fuzz.h"

const char *fuzz_checkpoint_scene =
    "dimension = 2;\n"
    "gravity = [0.0, -9.81];\n"
    "materials = ( { name = \"glass\"; density = 2500.0; E = 1.0e7; nu = 0.25; } );\n"
    "contact = { normal = { law = \"hertz\"; }; damping = { law = \"tsuji\"; e = 0.5; };\n"
    "  tangential = { law = \"coulomb\"; mu = 0.5; }; rolling = { law = \"a\"; mu_r = 0.2; }; };\n"
    "walls = ( { name = \"floor\"; law = \"belt\"; point = [0.0, 0.0]; normal = [0.0, 1.0];\n"
    "            speed = 0.01; },\n"
    "          { name = \"left\"; law = \"wall\"; point = [-0.02, 0.0]; normal = [1.0, 0.0]; } );\n"
    "particles = ( { generator = \"random\"; count = 24; min = [-0.02, 0.0]; max = [0.02, 0.04];\n"
    "  radius = [0.002, 0.003]; seed = 5; material = \"glass\"; } );\n"
    "time = { step = \"auto\"; };\n"
    "output = { every = 0.01; figures = false; checkpoint_every = 0.01; };\n"
    "stages = ( { name = \"fall\"; duration = 0.03; }, { name = \"drive\"; duration = 0.01; } );\n";

static void reseal(uint8_t *p, size_t n)
{
    uint64_t h = 1469598103934665603ull;
    for (size_t k = 0; k + 8 < n; k++)
        h = (h ^ p[k]) * 1099511628211ull;
    memcpy(p + n - 8, &h, 8);
}

/* returns 1 when the checkpoint was accepted */
int gr_fuzz_checkpoint(const uint8_t *data, size_t size)
{
    if (size < 1)
        return 0;
    size_t n = size - 1;
    uint8_t *body = malloc(n + 1);
    if (!body)
        return 0;
    memcpy(body, data + 1, n);
    if ((data[0] & 1) && n >= 16)
        reseal(body, n);
    const char *path = fuzz_path("input.ckpt");
    int wrote = fuzz_write(path, body, n);
    free(body);
    if (wrote)
        return 0;
    gr_diag d = {0};
    gr_scenario *sc = NULL;
    gr_run *run = NULL;
    int ok = 0;
    if (gr_scenario_load("fuzz_checkpoint.cfg", fuzz_checkpoint_scene, NULL, 0, &sc, &d)) {
        fprintf(stderr, "fuzz: the fixed scene failed: %s\n", d.msg);
        abort();
    }
    gr_run_options opt = fuzz_options();
    if (gr_run_create(sc, fuzz_registry(), &opt, &run, &d)) {
        fprintf(stderr, "fuzz: the fixed scene failed: %s\n", d.msg);
        abort();
    }
    if (!gr_run_resume(run, path, &d)) {
        ok = 1;
        gr_sim_step(gr_run_sim(run), 3, &d);   /* may fail (a guard): that is an answer, not a crash */
    }
    gr_run_destroy(run);
    gr_scenario_free(sc);
    unlink(path);
    return ok;
}

#ifndef GR_FUZZ_NO_MAIN
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    gr_fuzz_checkpoint(data, size);
    return 0;
}
#endif
