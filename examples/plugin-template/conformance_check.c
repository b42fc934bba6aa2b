/* The plugin's own CI: granite's conformance checks on the plugin just built (ctest runs it
 * with the plugin's path). Exit 0 when every check passes. */
#include <granite/granite_conformance.h>

#include <stdio.h>

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: conformance_check PLUGIN.so\n");
        return 2;
    }
    gr_diag d = {0};
    grc_result res;
    if (grc_check_file(argv[1], NULL, stdout, &res, &d)) {
        fprintf(stderr, "conformance_check: %s\n", d.msg);
        return 1;
    }
    return res.failed ? 1 : 0;
}
