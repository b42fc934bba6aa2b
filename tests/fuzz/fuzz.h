/* Shared by the fuzz harnesses (tests/fuzz/fuzz_*.c) and by the regression test that
 * replays their inputs without libFuzzer (tests/test_fuzz_regressions.c, which includes the
 * harness sources with GR_FUZZ_NO_MAIN). White-box: the harnesses see the scene layer's
 * header (src/scene/scene.h) and link the static library with every symbol. */
#ifndef GR_FUZZ_H
#define GR_FUZZ_H

#include "scene/scene.h"

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

/* the plugins of the build tree, opened once for the whole process */
static inline gr_registry *fuzz_registry(void)
{
    static gr_registry *reg;
    if (!reg) {
        gr_diag d = {0};
        setenv("GRANITE_PLUGIN_PATH", "", 1);
        setenv("LTDL_LIBRARY_PATH", "", 1);
        if (gr_registry_open(NULL, &reg, &d)) {
            fprintf(stderr, "fuzz: no plugins: %s\n", d.msg);
            abort();
        }
    }
    return reg;
}

/* warnings of the core go nowhere: the fuzzer's output stays readable */
static inline FILE *fuzz_log(void)
{
    static FILE *f;
    if (!f)
        f = fopen("/dev/null", "w");
    return f;
}

/* a file of this process for inputs the core reads from a path */
static inline const char *fuzz_path(const char *name)
{
    static char path[8][256];
    static int next;
    char *p = path[next++ % 8];
    snprintf(p, sizeof path[0], "%s/granite-fuzz-%ld-%s", getenv("TMPDIR") ? getenv("TMPDIR")
             : "/tmp", (long)getpid(), name);
    return p;
}

static inline int fuzz_write(const char *path, const uint8_t *data, size_t size)
{
    FILE *f = fopen(path, "wb");
    if (!f)
        return -1;
    size_t n = size ? fwrite(data, 1, size, f) : 0;
    return fclose(f) || n != size ? -1 : 0;
}

/* options every harness builds with: quiet, one thread, no output folder */
static inline gr_run_options fuzz_options(void)
{
    gr_run_options opt = {.progress = 0, .log = fuzz_log(), .threads = 1};
    return opt;
}

#endif
