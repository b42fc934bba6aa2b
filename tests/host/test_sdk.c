/* The plugin SDK as a third party meets it: granite installed into a fresh prefix, the
 * template plugin built out of tree against that install (CMake package and pkg-config),
 * selected by name from a scenario, run by the installed CLI and passed by plugin-check;
 * and plugin-check itself, which must pass the bundled plugins and fail broken ones. */
#include "support.h"

#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

static char tmp[256];   /* this test's folder: prefix, builds, outputs */
static char cmake[512] = "cmake", cc[512] = "cc", sanitize[16] = "OFF";

/* a value from the build's CMakeCache.txt, so the out-of-tree builds use the same tools */
static void cache_value(const char *key, char *out, size_t n)
{
    char *text = t_read(GR_BINARY_DIR "/CMakeCache.txt");
    if (!text)
        return;
    char pat[128];
    snprintf(pat, sizeof pat, "\n%s:", key);
    const char *p = strstr(text, pat);
    const char *eq = p ? strchr(p + 1, '=') : NULL;
    if (eq) {
        size_t len = strcspn(eq + 1, "\n");
        if (len > 0 && len < n)
            snprintf(out, n, "%.*s", (int)len, eq + 1);
    }
    free(text);
}

/* Run a shell command; returns its exit code and leaves its output in *out (malloc'd). */
static int sh(char **out, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static int sh(char **out, const char *fmt, ...)
{
    char cmd[8192], log[300];
    va_list ap;
    va_start(ap, fmt);
    cmd[0] = '(';   /* a subshell, so the redirection takes every command of a chain */
    int w = vsnprintf(cmd + 1, sizeof cmd - 1, fmt, ap) + 1;
    va_end(ap);
    assert_true(w > 1 && (size_t)w < sizeof cmd - sizeof log - 16);
    snprintf(log, sizeof log, "%s/sh.log", tmp);
    snprintf(cmd + w, sizeof cmd - (size_t)w, ") >%s 2>&1", log);
    print_message("$ %s\n", cmd);
    int st = system(cmd);
    int rc = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
    char *text = t_read(log);
    if (out)
        *out = text ? text : strdup("");
    else
        free(text);
    return rc;
}

/* like sh, but the command must succeed; its output is printed when it does not */
static char *sh_ok(const char *what, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static char *sh_ok(const char *what, const char *fmt, ...)
{
    char cmd[6144];
    va_list ap;
    va_start(ap, fmt);
    int w = vsnprintf(cmd, sizeof cmd, fmt, ap);
    va_end(ap);
    assert_true(w > 0 && (size_t)w < sizeof cmd);
    char *out;
    int rc = sh(&out, "%s", cmd);
    if (rc)
        fail_msg("%s failed (exit %d):\n%s", what, rc, out);
    return out;
}

static void must_exist(const char *path)
{
    struct stat st;
    if (stat(path, &st) != 0)
        fail_msg("expected %s to exist", path);
}

static void must_contain(const char *what, const char *text, const char *needle)
{
    if (!strstr(text, needle))
        fail_msg("%s: expected to find \"%s\" in:\n%s", what, needle, text);
}

static int setup(void **state)
{
    (void)state;
    snprintf(tmp, sizeof tmp, "%s", t_tmpdir());
    cache_value("CMAKE_COMMAND", cmake, sizeof cmake);
    cache_value("CMAKE_C_COMPILER", cc, sizeof cc);
    cache_value("GRANITE_SANITIZE", sanitize, sizeof sanitize);
    print_message("work folder %s, cmake %s, cc %s\n", tmp, cmake, cc);
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    char cmd[300];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", tmp);
    return system(cmd) == 0 ? 0 : -1;
}

/* ---- install, build out of tree, run ------------------------------------------------ */

/* tmp/rel (one of eight rotating static buffers, so one call may use a few at once) */
static const char *at(const char *rel)
{
    static char buf[8][512];
    static int k;
    k = (k + 1) % 8;
    snprintf(buf[k], sizeof buf[k], "%s/%s", tmp, rel);
    return buf[k];
}

static void install_prefix(void)
{
    free(sh_ok("cmake --install", "'%s' --install '%s' --prefix '%s'", cmake, GR_BINARY_DIR,
               at("p")));
    const char *files[] = {"p/include/granite/plugin.h", "p/include/granite/plugin_util.h",
                           "p/include/granite/granite.h",
                           "p/bin/granite", "p/lib/libgranite.so", "p/lib/pkgconfig/granite.pc",
                           "p/lib/cmake/granite/graniteConfig.cmake",
                           "p/lib/cmake/granite/graniteConfigVersion.cmake",
                           "p/lib/cmake/granite/graniteTargets.cmake",
                           "p/lib/granite/plugins/gr_normal_hertz.so",
                           "p/lib/granite/plugins/gr_boundary_plane.so"};
    for (size_t k = 0; k < sizeof files / sizeof *files; k++)
        must_exist(at(files[k]));
}

static void build_with_find_package(void)
{
    /* the template's conformance check links the instrumented libraries of a sanitizer
     * build: it needs the sanitizer runtime as the embedder below does */
    const char *flags = strcmp(sanitize, "ON") ? "" : "-fsanitize=address,undefined";
    char *out = sh_ok("configure the template with find_package",
                      "'%s' -S '%s/examples/plugin-template' -B '%s' -DCMAKE_PREFIX_PATH='%s' "
                      "-DCMAKE_C_COMPILER='%s' -DCMAKE_EXE_LINKER_FLAGS='%s'", cmake,
                      GR_SOURCE_DIR, at("b"), at("p"), cc, flags);
    char where[600];
    /* found the package of this install, not another granite on the system */
    snprintf(where, sizeof where, "from %s", at("p/lib/cmake/granite"));
    must_contain("find_package(granite)", out, where);
    must_contain("find_package(granite)", out, "plugin ABI 1.");
    free(out);
    free(sh_ok("build the template", "'%s' --build '%s'", cmake, at("b")));
    must_exist(at("b/template_spring.so"));
    /* its CI: the conformance harness of the installed SDK, through ctest */
    char ctest[600];
    snprintf(ctest, sizeof ctest, "%s", cmake);
    char *slash = strrchr(ctest, '/');
    snprintf(slash ? slash + 1 : ctest, sizeof ctest - (size_t)(slash ? slash + 1 - ctest : 0),
             "ctest");
    out = sh_ok("the template's conformance test", "'%s' --test-dir '%s' --output-on-failure",
                ctest, at("b"));
    must_contain("ctest of the template", out, "100% tests passed");
    free(out);
}

static void build_with_pkg_config(void)
{
    char inc[600], real_inc[PATH_MAX], want[PATH_MAX], pc[512];
    snprintf(pc, sizeof pc, "%s", at("p/lib/pkgconfig"));
    /* the .pc file is relocatable: its include dir must resolve into this prefix */
    char *out = sh_ok("pkg-config granite", "PKG_CONFIG_PATH='%s' pkg-config "
                      "--variable=includedir granite", pc);
    snprintf(inc, sizeof inc, "%.*s", (int)strcspn(out, "\n"), out);
    free(out);
    assert_non_null(realpath(at("p/include"), want));
    if (!realpath(inc, real_inc) || strcmp(real_inc, want))
        fail_msg("pkg-config includedir %s is not %s", inc, want);
    print_message("pkg-config includedir %s -> %s\n", inc, real_inc);
    /* the Makefile: pkg-config and a compiler, no CMake at all */
    free(sh_ok("make with pkg-config", "mkdir -p '%s' && PKG_CONFIG_PATH='%s' make -C "
               "'%s/examples/plugin-template' CC='%s' OUT='%s'", at("mk"), pc, GR_SOURCE_DIR,
               cc, at("mk")));
    must_exist(at("mk/template_spring.so"));
    /* and the route the Makefile documents, PKG_CONFIG_PATH on make's command line (GNU
     * make 4.3 does not pass it to $(shell), so the Makefile hands it to pkg-config) */
    free(sh_ok("make PKG_CONFIG_PATH=...", "mkdir -p '%s' && env -u PKG_CONFIG_PATH make -C "
               "'%s/examples/plugin-template' PKG_CONFIG_PATH='%s' CC='%s' OUT='%s'",
               at("mk2"), GR_SOURCE_DIR, pc, cc, at("mk2")));
    must_exist(at("mk2/template_spring.so"));
    /* and CMake's own pkg-config route */
    free(sh_ok("CMake with GRANITE_USE_PKGCONFIG", "PKG_CONFIG_PATH='%s' '%s' -S "
               "'%s/examples/plugin-template' -B '%s' -DGRANITE_USE_PKGCONFIG=ON "
               "-DCMAKE_C_COMPILER='%s' && '%s' --build '%s'", pc, cmake, GR_SOURCE_DIR,
               at("pc"), cc, cmake, at("pc")));
    must_exist(at("pc/template_spring.so"));
}

/* A program that embeds granite through granite::granite: it links the installed library
 * and, living outside the build tree, finds the bundled plugins beside that library. */
static void embed_with_find_package(void)
{
    static const char *cml =
        "cmake_minimum_required(VERSION 3.18)\nproject(embed C)\n"
        "find_package(granite 0.1 REQUIRED)\nadd_executable(embed main.c)\n"
        "target_link_libraries(embed PRIVATE granite::granite)\n";
    static const char *src =
        "#include <granite/granite.h>\n#include <stdio.h>\n"
        "int main(void) {\n  gr_registry *reg; gr_diag d = {0}; const char *file = \"\";\n"
        "  if (gr_registry_open(NULL, &reg, &d)) { puts(d.msg); return 1; }\n"
        "  if (!gr_registry_find(reg, GR_KIND_NORMAL, \"hertz\", &file)) return 2;\n"
        "  printf(\"hertz from %s\\n\", file);\n  gr_registry_close(reg);\n  return 0;\n}\n";
    free(sh_ok("write the embedder", "mkdir -p '%s'", at("e")));
    FILE *f = fopen(at("e/CMakeLists.txt"), "w");
    assert_non_null(f);
    fputs(cml, f);
    fclose(f);
    f = fopen(at("e/main.c"), "w");
    assert_non_null(f);
    fputs(src, f);
    fclose(f);
    /* an instrumented libgranite needs the sanitizer runtime in the program that loads it */
    const char *flags = strcmp(sanitize, "ON") ? "" : "-fsanitize=address,undefined";
    free(sh_ok("configure and build the embedder", "'%s' -S '%s' -B '%s' -DCMAKE_PREFIX_PATH="
               "'%s' -DCMAKE_C_COMPILER='%s' -DCMAKE_EXE_LINKER_FLAGS='%s' && '%s' --build '%s'",
               cmake, at("e"), at("e/b"), at("p"), cc, flags, cmake, at("e/b")));
    char *out = sh_ok("run the embedder", "'%s'", at("e/b/embed"));
    char p[PATH_MAX], want[PATH_MAX + 64];
    assert_non_null(realpath(at("p"), p));
    snprintf(want, sizeof want, "hertz from %s/lib/granite/plugins/", p);
    print_message("embedder: %s", out);
    must_contain("the embedder's plugins", out, want);
    free(out);
}

/* hidden visibility: the query function is the only symbol the module exports */
static void only_query_exported(const char *so)
{
    char *out;
    if (sh(&out, "command -v nm") != 0) {
        print_message("nm not installed: export list not checked\n");
        free(out);
        return;
    }
    free(out);
    int rc = sh(&out, "nm -D --defined-only '%s' | awk '$2 ~ /^[TDBR]$/ {print $3}'", so);
    assert_int_equal(rc, 0);
    print_message("exported by %s: %s", so, out);
    if (strcmp(out, "gr_plugin_query\n"))
        fail_msg("%s exports more than gr_plugin_query:\n%s", so, out);
    free(out);
}

static void installed_cli_runs_template(void)
{
    char b[PATH_MAX], p[PATH_MAX], want[2 * PATH_MAX];
    assert_non_null(realpath(at("b"), b));
    assert_non_null(realpath(at("p"), p));
    const char *cfg = GR_SOURCE_DIR "/examples/plugin-template/scenario.cfg";
    /* run from / so nothing can come from the working directory */
    char *out = sh_ok("installed granite check", "cd / && GRANITE_PLUGIN_PATH='%s' "
                      "'%s/bin/granite' check '%s'", b, p, cfg);
    snprintf(want, sizeof want, "template-spring 1.0  %s/template_spring.so", b);
    must_contain("the template resolved from GRANITE_PLUGIN_PATH", out, want);
    /* bundled plugins of the installed binary come from its own prefix, not the build */
    snprintf(want, sizeof want, "%s/lib/granite/plugins/gr_damping_tsuji.so", p);
    must_contain("bundled plugins relative to the install", out, want);
    if (strstr(out, GR_BINARY_DIR))
        fail_msg("the installed granite used the build tree:\n%s", out);
    free(out);
    /* no figures: they go through PLplot, cairo and fontconfig, whose static caches LeakSanitizer
     * reports in the sanitizer build; this test is about the plugin, not the figures */
    free(sh_ok("installed granite run", "cd / && GRANITE_PLUGIN_PATH='%s' '%s/bin/granite' "
               "run '%s' -q -o '%s' --set output.figures=false", b, p, cfg, at("out")));
    must_exist(at("out/walls.csv"));
    /* the pkg-config build is the same plugin: on the path together the first one wins,
     * and check says which it hides */
    char mk[PATH_MAX], both[3 * PATH_MAX];
    assert_non_null(realpath(at("mk"), mk));
    int rc = sh(&out, "GRANITE_PLUGIN_PATH='%s:%s' '%s/bin/granite' check '%s'", b, mk, p, cfg);
    print_message("both builds on the path: exit %d: %s", rc, out);
    assert_int_equal(rc, 0);
    snprintf(both, sizeof both, "shadowing  normal 'template-spring' from %s/template_spring.so "
             "hides %s/template_spring.so", b, mk);
    must_contain("the precedence of duplicate names", out, both);
    free(out);
}

static void installed_plugin_check(void)
{
    const char *builds[] = {"b/template_spring.so", "mk/template_spring.so",
                            "pc/template_spring.so"};
    for (size_t k = 0; k < 3; k++) {
        char *out = sh_ok("plugin-check of the template", "'%s' plugin-check '%s'",
                          at("p/bin/granite"), at(builds[k]));
        print_message("%s", out);
        must_contain("plugin-check", out, "normal 'template-spring'");
        must_contain("plugin-check", out, " 0 failed");
        free(out);
    }
}

/* The template settles a bead to the overlap its law predicts: the out-of-tree plugin is
 * not only loaded but does the physics. m g = k delta^p at rest. */
static void template_physics(void)
{
    setenv("GRANITE_PLUGIN_PATH", at("b"), 1);
    char *cfg = t_read(GR_SOURCE_DIR "/examples/plugin-template/scenario.cfg");
    assert_non_null(cfg);
    t_sim t;
    t_sim_run(&t, cfg);
    const double r = 0.001, rho = 2500.0, g = 9.81, k = 1.0e6, p = 1.5;   /* scenario.cfg */
    double m = 4.0 / 3.0 * M_PI * rho * r * r * r;
    double delta = r - gr_sim_field(t.sim, GR_FIELD_POSITION, 1)[0];
    double want = pow(m * g / k, 1.0 / p);
    print_message("rest overlap %.6g m; k delta^p = m g gives %.6g m (a linear law with the "
                  "same k: %.3g m)\n", delta, want, m * g / k);
    /* 1e-6: after 0.3 s of tsuji damping (e = 0.3, about 400 contact periods) the settling
     * oscillation is down to round-off (1e-12 measured); 1e-6 leaves room for another time
     * step or integrator. A wrong exponent would be off by a factor of 2000. */
    t_close_rel("template-spring rest overlap", delta, want, 1e-6);
    t_sim_close(&t);
    free(cfg);
    unsetenv("GRANITE_PLUGIN_PATH");
}

static void sdk_out_of_tree(void **state)
{
    (void)state;
    install_prefix();
    build_with_find_package();
    build_with_pkg_config();
    embed_with_find_package();
    only_query_exported(at("b/template_spring.so"));
    installed_cli_runs_template();
    installed_plugin_check();
    template_physics();
}

/* ---- plugin-check on the bundled plugins and on broken ones ---------------------------- */

static void bundled_plugins_pass(void **state)
{
    (void)state;
    const char *files[][2] = {
        {"normal_hertz", ""}, {"normal_linear", ""}, {"damping_tsuji", ""},
        {"damping_viscous", ""}, {"tangential_coulomb", ""}, {"rolling_a", ""},
        {"rolling_b", ""}, {"rolling_c", ""}, {"boundary_plane", ""},
        /* the rough floor's defaults describe no profile (radius 0): give one. It spans the
         * box plugin-check spreads its particles over (+-2 m, since ABI 1.2 retired the
         * boundary's bounds op that placed them), so the contacts check sees hits */
        {"boundary_rough_floor", " --params 'radius = 0.3; spacing = 0.5; x_min = -2.0; "
                                 "x_max = 2.0; y = 0.0'"},
    };
    for (size_t k = 0; k < sizeof files / sizeof *files; k++) {
        char args[1024], *out;
        snprintf(args, sizeof args, "plugin-check '%s/plugins/gr_%s.so'%s", GR_BINARY_DIR,
                 files[k][0], files[k][1]);
        int rc = t_cli(NULL, args, &out);
        const char *summary = strstr(out, "plugin-check: ");
        print_message("gr_%s: exit %d, %s", files[k][0], rc, summary ? summary : out);
        if (rc != 0 || !summary || !strstr(summary, " 0 failed"))
            fail_msg("bundled plugin gr_%s fails plugin-check:\n%s", files[k][0], out);
        free(out);
    }
}

/* the lines of one plugin's section of plugin-check's output (malloc'd) */
static char *section(const char *out, const char *name)
{
    char head[128];
    snprintf(head, sizeof head, "'%s' ", name);
    const char *s = strstr(out, head);
    if (!s)
        fail_msg("no section for %s in:\n%s", name, out);
    const char *e = s;
    while ((e = strchr(e, '\n')) && e[1] == ' ')
        e++;
    size_t len = e ? (size_t)(e - s) : strlen(s);
    char *sec = malloc(len + 1);
    memcpy(sec, s, len);
    sec[len] = 0;
    return sec;
}

static void broken_plugins_fail(void **state)
{
    (void)state;
    char *out;
    int rc = t_cli(NULL, "plugin-check " GR_TEST_PLUGIN_DIR "/fx_sdk_bad/fx_sdk_bad.so", &out);
    print_message("%s", out);
    assert_int_equal(rc, 4);
    /* each plugin fails the check it breaks, in both dimensions, and passes one it keeps */
    static const char *expect[][3] = {
        {"sdk-bad-offset", "FAIL  2D zero overlap", "ok    2D swap"},
        {"sdk-bad-fixed", "FAIL  3D swap", "ok    3D zero overlap"},
        {"sdk-bad-undeclared", "FAIL  2D needs/provides: contact 0", "ok    2D create"},
        {"sdk-bad-writes", "FAIL  3D needs/provides: contact 0: wrote kn", "ok    3D create"},
        {"sdk-bad-overflow", "FAIL  2D extreme inputs", "ok    2D zero overlap"},
        {"sdk-bad-default", "FAIL  param 'k': default 1000", "ok    3D extreme inputs"},
    };
    for (size_t k = 0; k < sizeof expect / sizeof *expect; k++) {
        char *sec = section(out, expect[k][0]);
        must_contain(expect[k][0], sec, expect[k][1]);
        must_contain(expect[k][0], sec, expect[k][2]);
        free(sec);
    }
    free(out);
    /* a file that is not there, and a file that is no plugin, are load failures */
    assert_int_equal(t_cli(NULL, "plugin-check /nonexistent/x.so", &out), 5);
    free(out);
    rc = t_cli(NULL, "plugin-check " GR_TEST_PLUGIN_DIR "/fx_sdk_major_next/fx_sdk_major_next.so",
               &out);
    print_message("next major: exit %d: %s", rc, out);
    assert_int_equal(rc, 4);
    must_contain("ABI refusal", out, "FAIL  load:");
    free(out);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(bundled_plugins_pass),
        cmocka_unit_test(broken_plugins_fail),
        cmocka_unit_test(sdk_out_of_tree),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
