#include "support.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

char *t_read(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *s = malloc((size_t)n + 1);
    size_t got = fread(s, 1, (size_t)n, f);
    s[got] = 0;
    fclose(f);
    return s;
}

const char *t_tmpdir(void)
{
    static char dir[256];
    snprintf(dir, sizeof dir, "/tmp/granite-test-XXXXXX");
    if (!mkdtemp(dir))
        fail_msg("mkdtemp failed");
    return dir;
}

static const char *test_dir(void)
{
    static char dir[256];
    if (!dir[0]) {
        snprintf(dir, sizeof dir, "%s", t_tmpdir());
    }
    return dir;
}

const char *t_write(const char *name, const char *text)
{
    static char path[512];
    snprintf(path, sizeof path, "%s/%s", test_dir(), name);
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
    return path;
}

/* No CLI test may hang the suite (a scene that loops for ever, a prompt): each command runs
 * under timeout(1), which exits 124 when it had to stop it (KILL 10 s later if TERM is not
 * enough), and the test then fails on the exit code like on any other. */
#define T_CLI_TIMEOUT_S 120

int t_cli(const char *env, const char *args, char **out)
{
    char cmd[8192], outp[600];
    snprintf(outp, sizeof outp, "%s/cli-output.txt", test_dir());
    snprintf(cmd, sizeof cmd, "env GRANITE_PLUGIN_PATH= LTDL_LIBRARY_PATH= %s timeout -k 10 %d "
             "%s %s >%s 2>&1", env ? env : "", T_CLI_TIMEOUT_S, GR_CLI, args, outp);
    int st = system(cmd);
    char *text = t_read(outp);
    if (out)
        *out = text ? text : strdup("");
    else
        free(text);
    return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
}

int t_sim_try(t_sim *t, const char *text, gr_diag *d)
{
    memset(t, 0, sizeof *t);
    int rc = gr_registry_open(NULL, &t->reg, d);
    if (!rc)
        rc = gr_scenario_load("test.cfg", text, NULL, 0, &t->sc, d);
    gr_run_options opt = {.progress = 0};
    if (!rc)
        rc = gr_run_create(t->sc, t->reg, &opt, &t->run, d);
    if (!rc)
        t->sim = gr_run_sim(t->run);
    return rc;
}

void t_sim_open(t_sim *t, const char *text, const char *const *sets, int nsets)
{
    gr_diag d = {0};
    memset(t, 0, sizeof *t);
    int rc = gr_registry_open(NULL, &t->reg, &d);
    if (!rc)
        rc = gr_scenario_load("test.cfg", text, sets, nsets, &t->sc, &d);
    gr_run_options opt = {.progress = 0};
    if (!rc)
        rc = gr_run_create(t->sc, t->reg, &opt, &t->run, &d);
    if (rc)
        fail_msg("scenario failed: %s", d.msg);
    t->sim = gr_run_sim(t->run);
}

void t_sim_run(t_sim *t, const char *text)
{
    t_sim_open(t, text, NULL, 0);
    gr_diag d = {0};
    if (gr_run_execute(t->run, &d))
        fail_msg("run failed: %s", d.msg);
}

void t_sim_close(t_sim *t)
{
    gr_run_destroy(t->run);
    gr_scenario_free(t->sc);
    if (t->reg)
        gr_registry_close(t->reg);
    memset(t, 0, sizeof *t);
}

void t_close_rel(const char *what, double a, double b, double rel)
{
    double err = b != 0 ? (a - b) / b : a - b;
    print_message("%s: got %.9g, expected %.9g (rel. error %.3g, tolerance %.3g)\n", what, a, b,
                  err, rel);
    if (!(err <= rel && err >= -rel))
        fail_msg("%s: %.9g vs %.9g: relative error %.3g exceeds %.3g", what, a, b, err, rel);
}

int t_run_create(gr_scenario *sc, const gr_registry *reg, const gr_run_options *opt,
                 gr_run **run, gr_sim **sim, gr_diag *d)
{
    int rc = gr_run_create(sc, reg, opt, run, d);
    *sim = rc ? NULL : gr_run_sim(*run);
    return rc;
}
