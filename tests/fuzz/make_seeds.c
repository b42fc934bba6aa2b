/* Writes the checkpoint harness's seeds (tests/fuzz/corpus/checkpoint/) for the harness's
 * fixed scene with the granite of this build: a checkpoint from the start of the second
 * stage, one from the middle of the first, the final one, each raw (first byte 0: the
 * checksum must stop mutations) and resealed (1), plus a header alone and a truncated
 * file. Rerun it when the checkpoint contents change (format, history sizes), or the
 * seeds stop being valid and test_fuzz_regressions says so:
 *   build/tests/fuzz_make_seeds tests/fuzz/corpus/checkpoint */
#define GR_FUZZ_NO_MAIN
#include "fuzz_checkpoint.c"

#include <signal.h>

typedef struct stopper {
    double at;                     /* stop after the first step at or past this time */
    volatile sig_atomic_t flag;
} stopper;

static void on_step(const gr_sim *sim, void *user)
{
    stopper *s = user;
    if (s->at > 0 && gr_sim_time(sim) >= s->at)
        s->flag = 1;
}

/* the checkpoint of the fuzz scene run until time `at` (0: to the end), into buf */
static size_t checkpoint_at(double at, const char *dir, uint8_t *buf, size_t cap)
{
    gr_scenario *sc;
    gr_run *run;
    gr_diag d = {0};
    stopper s = {.at = at};
    if (gr_scenario_load("fuzz_checkpoint.cfg", fuzz_checkpoint_scene, NULL, 0, &sc, &d))
        goto fail;
    gr_run_options opt = fuzz_options();
    opt.out_dir = dir;
    opt.threads = 1;
    opt.on_step = on_step;
    opt.user = &s;
    opt.stop = &s.flag;
    if (gr_run_create(sc, fuzz_registry(), &opt, &run, &d))
        goto fail;
    int rc = gr_run_execute(run, &d);
    gr_run_destroy(run);
    gr_scenario_free(sc);
    if (rc && rc != GR_ERR_INTERRUPTED)
        goto fail;
    char path[700];
    snprintf(path, sizeof path, "%s/checkpoint.ckpt", dir);
    FILE *f = fopen(path, "rb");
    size_t n = f ? fread(buf, 1, cap, f) : 0;
    if (f)
        fclose(f);
    if (n == 0 || n == cap) {
        fprintf(stderr, "make_seeds: no usable checkpoint at %s\n", path);
        exit(1);
    }
    return n;
fail:
    fprintf(stderr, "make_seeds: the fuzz scene failed: %s\n", d.msg);
    exit(1);
}

static void put(const char *dir, const char *name, int mode, const uint8_t *ck, size_t n)
{
    char path[700];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    uint8_t *b = malloc(n + 1);
    if (!b)
        exit(1);
    b[0] = (uint8_t)mode;
    memcpy(b + 1, ck, n);
    if (mode == 1)
        reseal(b + 1, n);
    FILE *f = fopen(path, "wb");
    if (!f || fwrite(b, 1, n + 1, f) != n + 1 || fclose(f)) {
        fprintf(stderr, "make_seeds: cannot write %s\n", path);
        exit(1);
    }
    printf("%-20s %6zu bytes: %s\n", name, n + 1,
           gr_fuzz_checkpoint(b, n + 1) ? "accepted" : "refused");
    free(b);
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: %s DIR (tests/fuzz/corpus/checkpoint)\n", argv[0]);
        return 2;
    }
    static uint8_t ck[1 << 20];
    char tmp[] = "/tmp/granite-seeds.XXXXXX";
    if (!mkdtemp(tmp))
        return 1;
    size_t n = checkpoint_at(0.03 + 1e-9, tmp, ck, sizeof ck);   /* stage 2 has begun */
    put(argv[1], "stage_start_seal", 1, ck, n);
    n = checkpoint_at(0.015, tmp, ck, sizeof ck);
    put(argv[1], "mid_stage_raw", 0, ck, n);
    put(argv[1], "mid_stage_seal", 1, ck, n);
    n = checkpoint_at(0, tmp, ck, sizeof ck);
    put(argv[1], "final_raw", 0, ck, n);
    put(argv[1], "final_seal", 1, ck, n);
    put(argv[1], "header_only_seal", 1, ck, 144 < n ? 144 : n);
    put(argv[1], "truncated_raw", 0, ck, n / 2);
    return 0;
}
