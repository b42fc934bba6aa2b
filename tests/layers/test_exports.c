/* libgranite exports exactly its public API: every defined dynamic symbol is a gr_ function
 * declared GR_API in include/granite/, and every function declared so is exported (a
 * declared function missing from the library would fail to link in the program that calls
 * it). Checked on the library as built, with nm -D, so a symbol leaked by a missing
 * `static` or a visibility slip fails here. */
#include "support.h"

#include <ctype.h>
#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MAX_NAMES 512

typedef struct names {
    char *v[MAX_NAMES];
    int n;
} names;

static int has(const names *s, const char *x)
{
    for (int k = 0; k < s->n; k++)
        if (!strcmp(s->v[k], x))
            return 1;
    return 0;
}

static void names_free(names *s)
{
    for (int k = 0; k < s->n; k++)
        free(s->v[k]);
    s->n = 0;
}

static void add(names *s, const char *x)
{
    assert_true(s->n < MAX_NAMES);
    if (!has(s, x))
        s->v[s->n++] = strdup(x);
}

/* the function names of every "GR_API ... gr_name(" line of the public headers */
static void declared(names *out)
{
    const char *dir = GR_SOURCE_DIR "/include/granite";
    DIR *dd = opendir(dir);
    assert_non_null(dd);
    for (struct dirent *de; (de = readdir(dd));) {
        size_t len = strlen(de->d_name);
        if (len < 3 || strcmp(de->d_name + len - 2, ".h"))
            continue;
        char path[1024], line[1024];
        snprintf(path, sizeof path, "%s/%s", dir, de->d_name);
        FILE *f = fopen(path, "r");
        assert_non_null(f);
        while (fgets(line, sizeof line, f)) {
            if (strncmp(line, "GR_API ", 7))
                continue;
            char *paren = strchr(line, '(');
            assert_non_null(paren);
            char *end = paren, *start = paren;
            while (start > line && (isalnum((unsigned char)start[-1]) || start[-1] == '_'))
                start--;
            *end = 0;
            add(out, start);
        }
        fclose(f);
    }
    closedir(dd);
}

static void exported(names *out)
{
    char cmd[1024], sym[256];
    snprintf(cmd, sizeof cmd, "nm -D --defined-only '%s/src/libgranite.so'", GR_BINARY_DIR);
    FILE *p = popen(cmd, "r");
    assert_non_null(p);
    char line[512];
    while (fgets(line, sizeof line, p)) {
        char type;
        /* "ADDRESS TYPE NAME"; linker symbols (_edata, __bss_start) are type B/D/A */
        if (sscanf(line, "%*s %c %255s", &type, sym) == 2 && (type == 'T' || type == 'W'))
            add(out, sym);
    }
    assert_int_equal(pclose(p), 0);
}

static void exports_are_the_public_api(void **state)
{
    (void)state;
    names decl = {0}, exp = {0};
    declared(&decl);
    exported(&exp);
    print_message("%d functions declared GR_API, %d exported\n", decl.n, exp.n);
    assert_true(decl.n > 50);
    int bad = 0;
    for (int k = 0; k < exp.n; k++)
        if (!has(&decl, exp.v[k])) {
            print_message("exported but not declared in include/granite/: %s\n", exp.v[k]);
            bad++;
        }
    for (int k = 0; k < decl.n; k++)
        if (!has(&exp, decl.v[k])) {
            print_message("declared GR_API but not exported: %s\n", decl.v[k]);
            bad++;
        }
    names_free(&decl);
    names_free(&exp);
    assert_int_equal(bad, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(exports_are_the_public_api),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
