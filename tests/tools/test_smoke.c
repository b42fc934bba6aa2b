/* The CLI front door: the embedded default runs, --version and --help answer. */
#include "support.h"

#include <stdlib.h>
#include <string.h>

static void version_and_help(void **state)
{
    (void)state;
    char *out;
    assert_int_equal(t_cli(NULL, "--version", &out), 0);
    assert_non_null(strstr(out, "granite 0.1.0"));
    free(out);
    assert_int_equal(t_cli(NULL, "run --help", &out), 0);
    assert_non_null(strstr(out, "usage: granite run"));
    free(out);
    assert_int_equal(t_cli(NULL, "frobnicate", &out), 2);
    free(out);
}

static void plugins_listed(void **state)
{
    (void)state;
    char *out;
    assert_int_equal(t_cli(NULL, "plugins", &out), 0);
    const char *names[] = {"hertz", "linear", "tsuji", "viscous", "coulomb", "wall", "belt",
                           "rough-floor"};
    for (size_t k = 0; k < sizeof names / sizeof *names; k++)
        if (!strstr(out, names[k]))
            fail_msg("plugin %s not listed:\n%s", names[k], out);
    free(out);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(version_and_help),
        cmocka_unit_test(plugins_listed),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
