/* The layer rule of docs/architecture.md as .ci/layers enforces it (the build runs it): the
 * tree as it is passes, and a copy with one planted upward include (the engine reaching up
 * into the scene) or a file outside the engine including the engine's internal.h fails,
 * naming the file and line. */
#include "support.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* the script on the tree at root; its output (kept outside that tree) into *out */
static int layers(const char *root, char **out)
{
    char cmd[2048], log[600];
    snprintf(log, sizeof log, "%s/layers.txt", t_tmpdir());
    snprintf(cmd, sizeof cmd, "bash '%s/.ci/layers' '%s' > '%s' 2>&1", GR_SOURCE_DIR, root, log);
    int st = system(cmd);
    *out = t_read(log);
    return WEXITSTATUS(st);
}

static void copy_tree(const char *to)
{
    char cmd[2048];
    snprintf(cmd, sizeof cmd, "cd '%s' && cp -r src studies tools plugins '%s'/", GR_SOURCE_DIR,
             to);
    assert_int_equal(system(cmd), 0);
}

static void plant(const char *root, const char *file, const char *line)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/%s", root, file);
    FILE *f = fopen(path, "a");
    assert_non_null(f);
    fprintf(f, "%s\n", line);
    fclose(f);
}

static void tree_passes(void **state)
{
    (void)state;
    char *out;
    int rc = layers(GR_SOURCE_DIR, &out);
    print_message("%s", out);
    assert_int_equal(rc, 0);
    free(out);
}

static void upward_include_fails(void **state)
{
    (void)state;
    static const struct {
        const char *file, *line, *want;
    } cases[] = {
        {"src/engine/step.c", "#include \"scene/scene.h\"", "src/engine/step.c:"},
        {"src/io/vtk.c", "#include \"engine/internal.h\"", "internal.h from outside"},
        {"src/io/vtk.c", "#include \"host/host.h\"", "src/io/vtk.c:"},
        {"tools/granite/main.c", "#include \"../../src/scene/scene.h\"", "relative path"},
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        char root[256];
        snprintf(root, sizeof root, "%s", t_tmpdir());
        copy_tree(root);
        plant(root, cases[k].file, cases[k].line);
        char *out;
        int rc = layers(root, &out);
        print_message("%s + %s: exit %d: %s", cases[k].file, cases[k].line, rc, out);
        assert_int_equal(rc, 1);
        if (!strstr(out, cases[k].want))
            fail_msg("expected '%s' in:\n%s", cases[k].want, out);
        free(out);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(tree_passes),
        cmocka_unit_test(upward_include_fails),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
