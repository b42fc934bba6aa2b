/* Helpers shared by the tests: run the CLI, write scenario files, build simulations from
 * scenario text through the embedding API. */
#ifndef GR_TEST_SUPPORT_H
#define GR_TEST_SUPPORT_H

#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <granite/granite.h>

/* run `granite ARGS` (a shell-quoted string) with extra environment ENV (may be NULL, e.g.
 * "GRANITE_PLUGIN_PATH=/x"); returns the exit code and fills out (stdout+stderr, malloc'd) */
int t_cli(const char *env, const char *args, char **out);
/* write text to a fresh file in a per-test temporary folder; returns its path (static) */
const char *t_write(const char *name, const char *text);
/* a fresh temporary folder (static buffer) */
const char *t_tmpdir(void);
/* read a whole file (malloc'd, NULL if missing) */
char *t_read(const char *path);

/* a simulation built from scenario text; fails the test on error */
typedef struct t_sim {
    gr_registry *reg;
    gr_scenario *sc;
    gr_run *run;
    gr_sim *sim;            /* gr_run_sim(run) */
} t_sim;
void t_sim_open(t_sim *t, const char *text, const char *const *sets, int nsets);
/* like t_sim_open but returns the status and the diagnostic instead of failing */
int t_sim_try(t_sim *t, const char *text, gr_diag *d);
void t_sim_close(t_sim *t);
/* t_sim_open, then gr_run_execute to the end of the scene's stages (fails the test on an error) */
void t_sim_run(t_sim *t, const char *text);

/* gr_run_create, with *sim its simulation (NULL when it fails) */
int t_run_create(gr_scenario *sc, const gr_registry *reg, const gr_run_options *opt,
                 gr_run **run, gr_sim **sim, gr_diag *d);

/* |a - b| <= rel * |b|, with a message naming what */
void t_close_rel(const char *what, double a, double b, double rel);

#endif
