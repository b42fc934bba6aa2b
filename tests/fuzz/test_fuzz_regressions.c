/* The fuzz harnesses' logic without libFuzzer: every input under tests/fuzz/regressions/
 * (what the fuzzers once crashed on, each fixed in core; see docs/stability.md) and under
 * tests/fuzz/corpus/ (the seeds) goes through the same entry functions, in the normal and
 * the ASan + UBSan build, so a fixed bug that comes back fails an ordinary test run. Any
 * refusal is fine; a crash, a sanitizer report or a leak is not. Plus: a checkpoint that
 * granite writes now for the checkpoint harness's scene is accepted by that harness (so the
 * fuzzer's seeds stay meaningful when the format changes), and every committed seed that
 * names itself valid still is. */
#define GR_FUZZ_NO_MAIN
#include "fuzz_checkpoint.c"
#include "fuzz_csv.c"
#include "fuzz_initial.c"
#include "fuzz_scenario.c"
#include "fuzz_stages.c"

#include "support.h"

#include <dirent.h>

typedef int (*entry_fn)(const uint8_t *data, size_t size);

/* every file of dir through fn; returns how many were accepted, counts them in *files */
static int replay(const char *dir, entry_fn fn, int *files)
{
    DIR *dd = opendir(dir);
    if (!dd)
        return 0;
    int accepted = 0;
    struct dirent *e;
    while ((e = readdir(dd))) {
        if (e->d_name[0] == '.')
            continue;
        char path[1200];
        snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
        FILE *f = fopen(path, "rb");
        if (!f)
            continue;
        fseek(f, 0, SEEK_END);
        long n = ftell(f);
        fseek(f, 0, SEEK_SET);
        uint8_t *data = malloc((size_t)n + 1);
        size_t got = fread(data, 1, (size_t)n, f);
        fclose(f);
        int ok = fn(data, got);
        print_message("  %-40s %6zu bytes: %s\n", e->d_name, got, ok ? "accepted" : "refused");
        accepted += ok;
        (*files)++;
        free(data);
    }
    closedir(dd);
    return accepted;
}

static void replay_all(const char *name, entry_fn fn, int min_accepted)
{
    char dir[600];
    int files = 0, accepted = 0;
    snprintf(dir, sizeof dir, GR_SOURCE_DIR "/tests/fuzz/regressions/%s", name);
    print_message("%s regressions:\n", name);
    replay(dir, fn, &files);
    snprintf(dir, sizeof dir, GR_SOURCE_DIR "/tests/fuzz/corpus/%s", name);
    print_message("%s seeds:\n", name);
    accepted = replay(dir, fn, &files);
    print_message("%s: %d files replayed, %d seeds accepted\n", name, files, accepted);
    assert_true(files > 0);
    /* the valid seeds must still be valid, or the fuzzer starts from refusals only */
    assert_true(accepted >= min_accepted);
}

static void scenario_inputs(void **state)
{
    (void)state;
    replay_all("scenario", gr_fuzz_scenario, 4);
}

static void csv_inputs(void **state)
{
    (void)state;
    replay_all("csv", gr_fuzz_csv, 3);
}

static void stages_inputs(void **state)
{
    (void)state;
    replay_all("stages", gr_fuzz_stages, 3);
}

static void initial_inputs(void **state)
{
    (void)state;
    replay_all("initial", gr_fuzz_initial, 2);
}

static void checkpoint_inputs(void **state)
{
    (void)state;
    replay_all("checkpoint", gr_fuzz_checkpoint, 4);
}

/* a checkpoint granite writes today for the harness's scene passes the harness, raw and
 * resealed: the reader and writer agree, and the seeds can be regenerated from this */
static void fresh_checkpoint_accepted(void **state)
{
    (void)state;
    char dir[400], args[1200], path[600], *out;
    snprintf(dir, sizeof dir, "%s/run", t_tmpdir());
    snprintf(args, sizeof args, "run %s -o %s -q", t_write("fuzz_scene.cfg",
             fuzz_checkpoint_scene), dir);
    int rc = t_cli("GRANITE_THREADS=1 GRANITE_NO_CACHE=1", args, &out);
    if (rc)
        fail_msg("run failed (%d): %s", rc, out);
    free(out);
    snprintf(path, sizeof path, "%s/checkpoint.ckpt", dir);
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    uint8_t buf[1 << 16];
    size_t n = fread(buf + 1, 1, sizeof buf - 1, f);
    fclose(f);
    for (int mode = 0; mode < 2; mode++) {
        buf[0] = (uint8_t)mode;
        int ok = gr_fuzz_checkpoint(buf, n + 1);
        print_message("fresh checkpoint (%zu bytes), mode %d: %s\n", n, mode,
                      ok ? "accepted" : "refused");
        assert_true(ok);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(scenario_inputs),
        cmocka_unit_test(csv_inputs),
        cmocka_unit_test(checkpoint_inputs),
        cmocka_unit_test(stages_inputs),
        cmocka_unit_test(initial_inputs),
        cmocka_unit_test(fresh_checkpoint_accepted),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
