/* The granite command line: shared helpers of the subcommands. */
#ifndef GRANITE_CLI_H
#define GRANITE_CLI_H

#include <granite/granite.h>

/* Exit codes (documented in README.md and `granite --help`) */
enum {
    EXIT_OK = 0,
    EXIT_USAGE = 2,      /* bad command line */
    EXIT_INPUT = 3,      /* bad scenario, particle file or parameter */
    EXIT_PLUGIN = 4,     /* a plugin could not be loaded or refused its inputs */
    EXIT_IO = 5,         /* a file could not be read or written */
    EXIT_NUMERIC = 6,    /* numerical failure, or a time step refused as unstable */
    EXIT_NOMEM = 7,
    EXIT_INTERRUPTED = 130,   /* SIGINT: a checkpoint was saved, granite run --resume DIR */
    EXIT_TERMINATED = 143     /* SIGTERM: likewise */
};

extern const char gr_default_scenario[];

int cli_exit_code(int status);
int cli_fail(const gr_diag *d);
/* run options the library leaves to its caller (environment, studies) */
void cli_options(gr_run_options *opt);
void cli_report_problems(const gr_registry *reg);
/* outdir.c: a folder holding an earlier run's files is refused (EXIT_USAGE, the message
 * says --overwrite) unless overwrite; cli_outdir_clear removes those files (EXIT_IO when
 * one cannot be) */
int cli_outdir_check(const char *cmd, const char *dir, int overwrite);
int cli_outdir_clear(const char *dir);
/* mkdir -p: 0, or -1 with errno when dir cannot be made */
int cli_mkdir_p(const char *dir);
/* the --set a stiffness preset stands for ("fast", "stiff", "paper"), NULL for another name */
const char *cli_preset_set(const char *name);
int cmd_run(int argc, char **argv);
int cmd_check(int argc, char **argv);
int cmd_plugins(int argc, char **argv);
int cmd_compare(int argc, char **argv);
int cmd_plugin_check(int argc, char **argv);   /* plugin_check.c */
int cmd_ab(int argc, char **argv);

#endif
