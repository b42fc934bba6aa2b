/* granite plugin-check FILE.so: the conformance harness (tools/conformance) on one file. */
#include "cli.h"
#include "granite_conformance.h"

#include <stdio.h>
#include <string.h>

static void help(void)
{
    printf("usage: granite plugin-check FILE.so [--params 'KEY = VALUE; ...']\n\n"
           "Loads FILE.so through the loader's validation (ABI version, descriptor size,\n"
           "required entries) and runs every plugin in it on canonical inputs, in 2D and 3D:\n"
           "zero overlap gives no force, swapping i and j flips force and torque, extreme but\n"
           "valid inputs give finite outputs, undeclared inputs are not read and undeclared\n"
           "outputs not written, and parameters outside their ranges are refused. Boundaries:\n"
           "finite contacts with unit normals, none for a particle far away.\n"
           "--params gives values (scenario syntax) for plugins whose defaults do not make a\n"
           "valid instance; required numbers and vectors are otherwise made up.\n"
           "Prints one line per check; exit 0 when all pass, 4 when one fails or the file\n"
           "is refused by the loader, 5 when it cannot be read. The same checks are a\n"
           "library for a plugin's own CI (granite_conformance.h, granite::conformance).\n");
}

int cmd_plugin_check(int argc, char **argv)
{
    const char *file = NULL, *params = NULL;
    for (int k = 1; k < argc; k++) {
        if (!strcmp(argv[k], "--help") || !strcmp(argv[k], "-h")) {
            help();
            return EXIT_OK;
        } else if (!strcmp(argv[k], "--params") && k + 1 < argc) {
            params = argv[++k];
        } else if (argv[k][0] == '-' || file) {
            fprintf(stderr, "granite plugin-check: unexpected '%s' (try --help)\n", argv[k]);
            return EXIT_USAGE;
        } else {
            file = argv[k];
        }
    }
    if (!file) {
        fprintf(stderr, "granite plugin-check: which plugin file? (try --help)\n");
        return EXIT_USAGE;
    }
    gr_diag d = {0};
    grc_result res;
    int rc = grc_check_file(file, params, stdout, &res, &d);
    if (rc == GR_ERR_INVALID) {
        fprintf(stderr, "granite plugin-check: --params: %s\n", d.msg);
        return EXIT_USAGE;
    }
    if (rc)
        return cli_fail(&d);
    return res.failed ? EXIT_PLUGIN : EXIT_OK;
}
