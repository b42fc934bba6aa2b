/* granite: run, check and inspect DEM scenarios. */
#include "cli.h"

#include <stdio.h>
#include <string.h>

static void usage(FILE *f)
{
    fprintf(f,
            "usage: granite COMMAND [options]\n"
            "\n"
            "commands:\n"
            "  run [SCENARIO] [--set key=value]... [-o DIR]   run a scenario (default: the\n"
            "                                                 embedded belt-vortex scene)\n"
            "  run --resume DIR                               continue a stopped run from\n"
            "                                                 DIR/checkpoint.ckpt\n"
            "  check SCENARIO [--set key=value]...            validate and print the plugin\n"
            "                                                 chain, fields and passes\n"
            "  compare DIR_A DIR_B                            compare two runs' stresses\n"
            "                                                 and trajectories\n"
            "  plugins [--kind KIND] [NAME]                   list plugins, or show one's\n"
            "                                                 parameters\n"
            "  plugin-check FILE.so [--params TEXT]           test a plugin file against the ABI\n"
            "  ab SCENARIO NAME:key=value... [--seeds N]      compare variants on paired\n"
            "                                                 seeds, with intervals and tests\n"
            "  keys                                           every scenario key as markdown\n"
            "                                                 (docs/scenario.md)\n"
            "\n"
            "every command takes --help; granite --version prints the version.\n"
            "\n"
            "exit codes: 0 success, 2 usage error, 3 invalid input (scenario, particle file,\n"
            "parameter), 4 plugin error, 5 I/O error, 6 numerical failure or refused time\n"
            "step (a numerical guard: NaN, overlap, runaway speed or energy), 7 out of\n"
            "memory, 130 interrupted by SIGINT, 143 by SIGTERM (both after saving\n"
            "DIR/checkpoint.ckpt: continue with granite run --resume DIR).\n");
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        usage(stderr);
        return EXIT_USAGE;
    }
    const char *cmd = argv[1];
    if (!strcmp(cmd, "--help") || !strcmp(cmd, "-h") || !strcmp(cmd, "help")) {
        usage(stdout);
        return EXIT_OK;
    }
    if (!strcmp(cmd, "--version")) {
        printf("granite %s (plugin ABI %d.%d)\n", GRANITE_VERSION, GR_ABI_MAJOR, GR_ABI_MINOR);
        return EXIT_OK;
    }
    if (!strcmp(cmd, "run"))
        return cmd_run(argc - 1, argv + 1);
    if (!strcmp(cmd, "check"))
        return cmd_check(argc - 1, argv + 1);
    if (!strcmp(cmd, "plugins"))
        return cmd_plugins(argc - 1, argv + 1);
    if (!strcmp(cmd, "compare"))
        return cmd_compare(argc - 1, argv + 1);
    if (!strcmp(cmd, "plugin-check"))
        return cmd_plugin_check(argc - 1, argv + 1);
    if (!strcmp(cmd, "ab"))
        return cmd_ab(argc - 1, argv + 1);
    if (!strcmp(cmd, "keys"))   /* the validator's key table (src/scene/keys.c) */
        return gr_scenario_keys_markdown(stdout) || fflush(stdout) ? EXIT_IO : EXIT_OK;
    fprintf(stderr, "granite: unknown command '%s' (try granite --help)\n", cmd);
    return EXIT_USAGE;
}
