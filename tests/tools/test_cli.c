/* The command line: --set overrides (through the CLI and the embedding API), `granite
 * plugins` listing and detail, and `granite check` printing the resolved chain, fields and
 * passes. Expected plugin files, versions, defaults and ranges are read from the registry,
 * not written down here, so the tests follow the plugins. */
#include "support.h"
#include "t_scene.h"
#include "cli.h"

#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *base_scene =
    "dimension = 2;\n"
    "gravity = [0.0, -9.81];\n"
    "materials = ( { name = \"glass\"; density = 2500.0; E = 1.0e7; nu = 0.25; } );\n"
    "contact = {\n"
    "  normal = { law = \"hertz\"; };\n"
    "  rolling = { law = \"a\"; mu_r = 0.3; };\n"   /* line 6 */
    "};\n"
    "walls = ( { name = \"AB\"; law = \"belt\"; point = [0.0, 0.0]; normal = [0.0, 1.0];\n"
    "            speed = 0.05; },\n"
    "          { name = \"CD\"; law = \"belt\"; point = [0.0, 0.5]; normal = [0.0, -1.0];\n"
    "            speed = 0.07; } );\n"
    "particles = ( { generator = \"points\"; x = [0.0, 0.01, 0.03, 0.01];\n"
    "                r = [0.005, 0.005]; material = \"glass\"; } );\n"
    "time = { step = \"auto\"; duration = 0.001; };\n";

static void assert_has(const char *text, const char *part)
{
    if (!strstr(text, part))
        fail_msg("expected \"%s\" in:\n%s", part, text);
}

static void assert_lacks(const char *text, const char *part)
{
    if (strstr(text, part))
        fail_msg("did not expect \"%s\" in:\n%s", part, text);
}

/* `granite check FILE ARGS` on text; returns the exit code */
static int check(const char *text, const char *args, char **out)
{
    char cmd[4096];
    snprintf(cmd, sizeof cmd, "check %s %s", t_write("scene.cfg", text), args ? args : "");
    return t_cli(NULL, cmd, out);
}

/* the part of check's output that describes wall `name`, up to the next wall (malloc'd) */
static char *wall_section(const char *out, const char *name)
{
    char head[64];
    snprintf(head, sizeof head, "wall %s:", name);
    const char *a = strstr(out, head);
    if (!a)
        fail_msg("no %s in:\n%s", head, out);
    const char *b = strstr(a + 1, "\nwall ");
    const char *c = strstr(a, "\nfields");
    const char *end = b && (!c || b < c) ? b : c ? c : a + strlen(a);
    return strndup(a, (size_t)(end - a));
}

/* ---- --set ------------------------------------------------------------------------------- */

static void set_overrides_a_value(void **state)
{
    (void)state;
    char *out;
    assert_int_equal(check(base_scene, NULL, &out), EXIT_OK);
    assert_has(out, "mu_r = 0.3 1\n");
    free(out);
    assert_int_equal(check(base_scene, "--set contact.rolling.mu_r=0.1", &out), EXIT_OK);
    assert_has(out, "mu_r = 0.1 1\n");
    assert_lacks(out, "mu_r = 0.3");
    free(out);
    /* an integer on the command line still fits a number the file gave as a float */
    assert_int_equal(check(base_scene, "--set=contact.rolling.mu_r=1", &out), EXIT_OK);
    assert_has(out, "mu_r = 1 1\n");
    free(out);
}

/* walls is a list; its elements are reached by their name, or by [index] */
static void set_list_element_by_name(void **state)
{
    (void)state;
    char *out, *ab, *cd;
    assert_int_equal(check(base_scene, "--set walls.CD.speed=0.1", &out), EXIT_OK);
    ab = wall_section(out, "AB");
    cd = wall_section(out, "CD");
    assert_has(ab, "speed = 0.05 m/s\n");
    assert_has(cd, "speed = 0.1 m/s\n");
    free(ab);
    free(cd);
    free(out);
    assert_int_equal(check(base_scene, "--set walls.[0].speed=0.2 "
                                       "--set walls.AB.measure_length=0.3", &out), EXIT_OK);
    ab = wall_section(out, "AB");
    cd = wall_section(out, "CD");
    assert_has(ab, "speed = 0.2 m/s\n");
    assert_has(ab, "measure_length = 0.3 m\n");
    assert_has(cd, "speed = 0.07 m/s\n");
    assert_has(cd, "measure_length = 0 m (default)\n");
    free(ab);
    free(cd);
    free(out);
}

/* a parameter, or a whole slot, the file does not have is created */
static void set_creates_missing(void **state)
{
    (void)state;
    char *out;
    assert_int_equal(check(base_scene, NULL, &out), EXIT_OK);
    assert_has(out, "clamp = true 1 (default)\n");
    assert_has(out, "damping    (none)\n");
    free(out);
    assert_int_equal(check(base_scene, "--set contact.rolling.clamp=false "
                                       "--set contact.damping.law=tsuji "
                                       "--set contact.damping.e=0.6", &out), EXIT_OK);
    assert_has(out, "clamp = false 1\n");
    assert_has(out, "damping    tsuji ");
    assert_has(out, "e = 0.6 1\n");
    free(out);
}

static void set_rejects_bad_overrides(void **state)
{
    (void)state;
    static const struct {
        const char *set, *expect;
    } bad[] = {
        {"contact.rolling.mu_r=abc", ":6: --set 'contact.rolling.mu_r=abc': value 'abc' does "
                                     "not fit the setting's type"},
        {"dimension=2.5", ":1: --set 'dimension=2.5': value '2.5' does not fit"},
        {"contact.rolling=1", ":6: --set 'contact.rolling=1': value '1' does not fit"},
        {"walls.XY.speed=1", "--set 'walls.XY.speed=1': no setting 'XY'"},
        {"walls.[5].speed=1", "--set 'walls.[5].speed=1': no setting '[5]'"},
        {"dimension.x=1", "'dimension' is a value, not a group"},
        {"contact.rolling.mu_r", "--set 'contact.rolling.mu_r': expected key.path=value"},
        /* created, then refused by the plugin's spec, with where it came from */
        {"contact.rolling.zz=1", "scene.cfg (--set): rolling 'a': unknown parameter 'zz' "
                                 "(known: mu_r, clamp)"},
        /* applied before validation: the range check names the file's line */
        {"contact.rolling.mu_r=-1", "scene.cfg:6: rolling 'a': 'mu_r' must be >= 0 (got -1)"},
    };
    for (size_t k = 0; k < sizeof bad / sizeof *bad; k++) {
        char args[512], *out;
        snprintf(args, sizeof args, "--set %s", bad[k].set);
        int rc = check(base_scene, args, &out);
        print_message("--set %s -> exit %d: %s", bad[k].set, rc, out);
        assert_int_equal(rc, EXIT_INPUT);
        assert_has(out, bad[k].expect);
        assert_lacks(out, "\nok\n");
        free(out);
    }
}

/* the same overrides through the embedding API */
static char *describe(const gr_run *run)
{
    char *text = NULL;
    size_t len = 0;
    FILE *f = open_memstream(&text, &len);
    assert_non_null(f);
    gr_run_describe(run, f);
    fclose(f);
    return text;
}

static void set_through_api(void **state)
{
    (void)state;
    const char *sets[] = {"contact.rolling.mu_r=0.125", "walls.AB.speed=0.1",
                          "contact.rolling.clamp=false"};
    t_sim t;
    t_sim_open(&t, base_scene, sets, 3);
    char *text = describe(t.run);
    char *ab = wall_section(text, "AB");
    assert_has(text, "mu_r = 0.125 1\n");
    assert_has(text, "clamp = false 1\n");
    assert_has(ab, "speed = 0.1 m/s\n");
    free(ab);
    free(text);
    t_sim_close(&t);

    gr_diag d = {0};
    gr_scenario *sc = NULL;
    const char *bad[] = {"walls.XY.speed=1"};
    assert_int_equal(gr_scenario_load("api.cfg", base_scene, bad, 1, &sc, &d), GR_ERR_INVALID);
    assert_null(sc);
    assert_has(d.msg, "no setting 'XY' in api.cfg");
}

/* ---- granite plugins --------------------------------------------------------------------- */

/* every parameter of the plugin is shown with its unit, default and range, as its spec says */
static void expect_param_lines(const char *out, const gr_plugin *p)
{
    for (int k = 0; p->params && p->params[k].name; k++) {
        const gr_param_spec *s = &p->params[k];
        char head[64], part[160];
        snprintf(head, sizeof head, "\n  %s ", s->name);
        const char *line = strstr(out, head);
        if (!line)
            fail_msg("parameter %s of %s not shown:\n%s", s->name, p->name, out);
        char *one = strndup(line + 1, strcspn(line + 1, "\n"));
        snprintf(part, sizeof part, "[%s]", s->unit ? s->unit : "");
        assert_has(one, part);
        int f = gr_param_flags(p, s);
        if (f & GR_PARAM_REQUIRED) {
            assert_has(one, "required");
        } else if (s->type == GR_PARAM_DOUBLE || s->type == GR_PARAM_INT) {
            snprintf(part, sizeof part, "default %g", s->def);
            assert_has(one, part);
        }
        /* in words: "[a, b]" with both bounds, ">= a" or "<= b" with one, none unbounded */
        int lo = gr_param_has_min(s), hi = gr_param_has_max(s);
        if (s->type == GR_PARAM_DOUBLE || s->type == GR_PARAM_INT) {
            if (lo && hi)
                snprintf(part, sizeof part, "range %c%g, %g%c",
                         f & GR_PARAM_MIN_EXCLUSIVE ? '(' : '[', s->min, s->max,
                         f & GR_PARAM_MAX_EXCLUSIVE ? ')' : ']');
            else if (lo)
                snprintf(part, sizeof part, "range %s %g", f & GR_PARAM_MIN_EXCLUSIVE ? ">" : ">=",
                         s->min);
            else if (hi)
                snprintf(part, sizeof part, "range %s %g", f & GR_PARAM_MAX_EXCLUSIVE ? "<" : "<=",
                         s->max);
            if (lo || hi)
                assert_has(one, part);
            else if (strstr(one, "range"))
                fail_msg("unbounded parameter %s shown with a range: %s", s->name, one);
        }
        free(one);
    }
}

static void plugins_name_shows_spec(void **state)
{
    (void)state;
    static const struct {
        gr_kind kind;
        const char *name;
    } which[] = {{GR_KIND_ROLLING, "a"}, {GR_KIND_NORMAL, "hertz"}, {GR_KIND_BOUNDARY, "belt"}};
    gr_diag d = {0};
    gr_registry *reg;
    assert_int_equal(gr_registry_open(NULL, &reg, &d), GR_OK);
    for (size_t k = 0; k < sizeof which / sizeof *which; k++) {
        const char *file;
        const gr_plugin *p = gr_registry_find(reg, which[k].kind, which[k].name, &file);
        assert_non_null(p);
        char args[64], head[256], *out;
        snprintf(args, sizeof args, "plugins %s", which[k].name);
        assert_int_equal(t_cli(NULL, args, &out), EXIT_OK);
        snprintf(head, sizeof head, "%s plugin '%s' %s\n", gr_kind_name(p->kind), p->name,
                 p->version);
        assert_has(out, head);
        snprintf(head, sizeof head, "file: %s\n", file);
        assert_has(out, head);
        expect_param_lines(out, p);
        free(out);
    }
    gr_registry_close(reg);
}

/* the listed line of plugin p in out (NULL: none): "kind  name  version  summary" */
static const char *listed_line(const char *out, const gr_plugin *p)
{
    for (const char *l = out; l && *l; l = strchr(l, '\n') ? strchr(l, '\n') + 1 : NULL) {
        char kind[32], name[64], version[64];
        if (sscanf(l, "%31s %63s %63s", kind, name, version) == 3 &&
            !strcmp(kind, gr_kind_name(p->kind)) && !strcmp(name, p->name) &&
            !strcmp(version, p->version))
            return l;
    }
    return NULL;
}

/* the column where the header's `word` starts, and where `value` starts in line */
static long column_of(const char *line, const char *word)
{
    const char *at = strstr(line, word);
    return at ? (long)(at - line) : -1;
}

static void plugins_kind_filters(void **state)
{
    (void)state;
    char *out;
    assert_int_equal(t_cli(NULL, "plugins --kind rolling", &out), EXIT_OK);
    gr_diag d = {0};
    gr_registry *reg;
    assert_int_equal(gr_registry_open(NULL, &reg, &d), GR_OK);
    size_t rolling = 0;
    for (size_t k = 0; k < gr_registry_count(reg); k++) {
        const gr_plugin *p = gr_registry_plugin(reg, k, NULL);
        if (p->kind == GR_KIND_ROLLING) {
            assert_non_null(listed_line(out, p));
            rolling++;
        } else {
            assert_null(listed_line(out, p));
        }
    }
    gr_registry_close(reg);
    /* a header line, then one line per rolling plugin and nothing else */
    size_t lines = 0;
    for (const char *s = out; (s = strchr(s, '\n')); s++)
        lines++;
    print_message("%zu rolling plugins, %zu lines listed\n", rolling, lines);
    assert_true(rolling >= 3);
    assert_int_equal(lines, rolling + 1);
    assert_int_equal(strncmp(out, "kind", 4), 0);
    free(out);
}

/* versions as the plugins give them ("1.0", "1.0.0"), in one aligned column, and so the
 * summaries */
static void plugins_versions_aligned(void **state)
{
    (void)state;
    char *out;
    assert_int_equal(t_cli(NULL, "plugins", &out), EXIT_OK);
    long vcol = column_of(out, "version"), scol = column_of(out, "summary");
    assert_true(vcol > 0 && scol > vcol);
    gr_diag d = {0};
    gr_registry *reg;
    assert_int_equal(gr_registry_open(NULL, &reg, &d), GR_OK);
    for (size_t k = 0; k < gr_registry_count(reg); k++) {
        const gr_plugin *p = gr_registry_plugin(reg, k, NULL);
        const char *line = listed_line(out, p);
        assert_non_null(line);
        char *one = strndup(line, strcspn(line, "\n"));
        char key[96];
        snprintf(key, sizeof key, " %s ", p->version);
        long at = column_of(one + vcol - 1, key);
        if (at != 0 || strncmp(one + scol, p->summary, strlen(p->summary)) != 0)
            fail_msg("version or summary of %s not in its column (%ld, %ld):\n%s", p->name,
                     vcol, scol, out);
        free(one);
    }
    gr_registry_close(reg);
    free(out);
}

/* the default thread count fits the scene: one below GR_THREADS_MIN_PARTICLES, and the
 * startup line says so; --threads and GRANITE_THREADS still decide when given */
static void threads_default_by_size(void **state)
{
    (void)state;
    const char *cfg = t_write("few.cfg",
        "dimension = 2; gravity = [0.0, -9.81];\n"
        "contact = { normal = { law = \"linear\"; k_n = 1.0e4; }; };\n"
        "particles = ( { generator = \"random\"; count = 50; min = [0.0, 0.0];\n"
        "  max = [0.1, 0.1]; radius = [0.002, 0.003]; seed = 1; } );\n"
        "time = { step = 1.0e-5; duration = 1.0e-4; };\n");
    const char *dir = t_tmpdir();
    char args[1200], want[200], *out;
    snprintf(args, sizeof args, "run %s -o %s", cfg, dir);
    assert_int_equal(t_cli("GRANITE_THREADS=", args, &out), EXIT_OK);
    snprintf(want, sizeof want, "50 particles, dt = 1e-05 s, 1 thread (one below %d particles",
             GR_THREADS_MIN_PARTICLES);
    assert_has(out, want);
    free(out);
    /* the same folder again: --overwrite, as a used folder is refused without it */
    snprintf(args, sizeof args, "run %s -o %s --overwrite --threads 2", cfg, dir);
    assert_int_equal(t_cli(NULL, args, &out), EXIT_OK);
    assert_has(out, "2 threads (--threads)");
    free(out);
    snprintf(args, sizeof args, "run %s -o %s --overwrite", cfg, dir);
    assert_int_equal(t_cli("GRANITE_THREADS=2", args, &out), EXIT_OK);
    assert_has(out, "2 threads (GRANITE_THREADS)");
    free(out);
}

/* plugin-check passes every bundled plugin as it is, without --params: each has
 * defaults it runs with (the rough floor a floor of the paper's box) */
static void plugin_check_bundled(void **state)
{
    (void)state;
    DIR *dir = opendir(GR_BINARY_DIR "/plugins");
    assert_non_null(dir);
    int checked = 0;
    for (struct dirent *e; (e = readdir(dir));) {
        size_t len = strlen(e->d_name);
        if (len < 4 || strcmp(e->d_name + len - 3, ".so"))
            continue;
        char args[600], *out;
        snprintf(args, sizeof args, "plugin-check '%s/plugins/%s'", GR_BINARY_DIR, e->d_name);
        int rc = t_cli(NULL, args, &out);
        if (rc != EXIT_OK || !strstr(out, " 0 failed"))
            fail_msg("plugin-check %s: exit %d\n%s", e->d_name, rc, out);
        free(out);
        checked++;
    }
    closedir(dir);
    print_message("plugin-check passed %d bundled plugin files without --params\n", checked);
    assert_true(checked >= 10);
}

static void plugins_unknown(void **state)
{
    (void)state;
    char *out;
    assert_int_equal(t_cli(NULL, "plugins no-such-law", &out), EXIT_INPUT);
    assert_has(out, "no plugin named 'no-such-law'");
    assert_has(out, "normal hertz");   /* and what there is instead */
    assert_has(out, "rolling c");
    free(out);
    /* a real name under another kind is still not there; the list is of that kind */
    assert_int_equal(t_cli(NULL, "plugins --kind rolling hertz", &out), EXIT_INPUT);
    assert_has(out, "no rolling plugin named 'hertz' (known: rolling a, rolling b, rolling c)");
    free(out);
    assert_int_equal(t_cli(NULL, "plugins --kind twisting", &out), EXIT_USAGE);
    assert_has(out, "unknown kind 'twisting'");
    free(out);
}

/* ---- granite check ----------------------------------------------------------------------- */

/* "SLOT NAME VERSION  FILE" for kind/name, from the registry */
static void expect_chain_line(const char *out, gr_registry *reg, const char *slot, gr_kind kind,
                              const char *name)
{
    const char *file;
    const gr_plugin *p = gr_registry_find(reg, kind, name, &file);
    assert_non_null(p);
    char line[1200];
    snprintf(line, sizeof line, "%-10s %s %s  %s\n", slot, name, p->version, file);
    assert_has(out, line);
}

static void check_prints_chain_fields_passes(void **state)
{
    (void)state;
    gr_diag d = {0};
    gr_registry *reg;
    assert_int_equal(gr_registry_open(NULL, &reg, &d), GR_OK);
    char *out;
    assert_int_equal(check(base_scene, NULL, &out), EXIT_OK);
    expect_chain_line(out, reg, "normal", GR_KIND_NORMAL, "hertz");
    expect_chain_line(out, reg, "rolling", GR_KIND_ROLLING, "a");
    assert_has(out, "damping    (none)\n");
    assert_has(out, "tangential (none)\n");
    const char *wfile;
    const gr_plugin *belt = gr_registry_find(reg, GR_KIND_BOUNDARY, "belt", &wfile);
    char line[1200];
    snprintf(line, sizeof line, "wall AB: boundary belt %s  %s\n", belt->version, wfile);
    assert_has(out, line);
    assert_has(out, "dimension  2\nparticles  2\n");
    /* a rolling law needs spin: 2D keeps one component of it */
    assert_has(out, " omega[1] torque[1]");
    assert_has(out, "passes     gravity ");
    assert_has(out, " wall-contacts");
    assert_has(out, " spin-integration");
    assert_has(out, "\nok\n");
    free(out);

    /* no rolling, tangential, walls or gravity: none of their fields or passes */
    static const char *bare =
        "dimension = 3;\n"
        "gravity = [0.0, 0.0, 0.0];\n"
        "contact = { normal = { law = \"hertz\"; }; };\n"
        "particles = ( { generator = \"points\"; x = [0.0, 0.0, 0.0]; r = [0.005]; } );\n"
        "time = { duration = 0.001; };\n";
    assert_int_equal(check(bare, NULL, &out), EXIT_OK);
    expect_chain_line(out, reg, "normal", GR_KIND_NORMAL, "hertz");
    assert_has(out, "rolling    (none)\n");
    assert_has(out, "fields     position[3] velocity[3] force[3] radius mass\n");
    assert_lacks(out, "omega");
    assert_lacks(out, "gravity");
    assert_lacks(out, "wall");
    assert_lacks(out, "spin-integration");
    free(out);

    /* a rolling slot created from the command line brings spin, in 3D three components */
    assert_int_equal(check(bare, "--set contact.rolling.law=a", &out), EXIT_OK);
    assert_has(out, " omega[3] torque[3]");
    free(out);
    gr_registry_close(reg);
}

/* --preset: stiff and paper set the particles' E to 1e9 and 1e10 Pa (the scene's is 1e7), so
 * the Rayleigh step, proportional to E^(-1/2) at a fixed density and nu, is 10x and 31.6x
 * smaller than fast's; an unknown name is a usage error naming it */
static double step_of(const char *out)
{
    const char *at = strstr(out, "time step  ");
    if (!at)
        fail_msg("no time step line in:\n%s", out);
    return strtod(at + strlen("time step  "), NULL);
}

static void presets_set_stiffness(void **state)
{
    (void)state;
    const char *names[] = {"fast", "stiff", "paper"};
    const double ratio[] = {1.0, 10.0, sqrt(1000.0)};
    double fast = 0;
    for (int k = 0; k < 3; k++) {
        char args[64], *out;
        snprintf(args, sizeof args, "--preset %s", names[k]);
        assert_int_equal(check(base_scene, args, &out), EXIT_OK);
        double dt = step_of(out);
        free(out);
        if (k == 0)
            fast = dt;
        /* the step is printed to 6 digits */
        assert_true(fabs(fast / dt / ratio[k] - 1.0) < 1e-5);
    }
    char *out;
    assert_int_equal(check(base_scene, "--preset soft", &out), EXIT_USAGE);
    assert_has(out, "unknown preset 'soft'");
    free(out);
    /* the embedded default (the belt-vortex scene) is the stiff preset: its step is stiff's,
     * a tenth of fast's */
    double dflt, stiff, fst;
    assert_int_equal(t_cli(NULL, "check", &out), EXIT_OK);
    assert_has(out, "E 1e+09 Pa");
    dflt = step_of(out);
    free(out);
    assert_int_equal(t_cli(NULL, "check --preset stiff", &out), EXIT_OK);
    stiff = step_of(out);
    free(out);
    assert_int_equal(t_cli(NULL, "check --preset fast", &out), EXIT_OK);
    fst = step_of(out);
    free(out);
    assert_true(dflt == stiff);
    assert_true(fabs(fst / dflt / 10.0 - 1.0) < 1e-5);
}

/* `granite run` ends with the stepping loop's own timing; its particle-steps are the
 * particles times the steps taken (2 grains here), and --quiet prints none of it */
static void run_reports_loop_time(void **state)
{
    (void)state;
    char text[2048], args[1024], *out;
    const char *tl = strstr(base_scene, "time = {");
    assert_non_null(tl);
    snprintf(text, sizeof text, "%.*stime = { step = 1.0e-5; duration = 0.001; };\n"
             "output = { vtk = false; figures = false; };\n", (int)(tl - base_scene), base_scene);
    const char *cfg = t_write("timed.cfg", text);
    snprintf(args, sizeof args, "run %s -o %s", cfg, t_tmpdir());
    assert_int_equal(t_cli(NULL, args, &out), 0);
    long steps = 0;
    double wall = 0, cpu = 0, rate = 0, ns = 0;
    const char *done = strstr(out, "granite: done: t = ");
    assert_non_null(done);
    assert_int_equal(sscanf(done, "granite: done: t = %*g s, %ld steps", &steps), 1);
    const char *line = strstr(out, "granite: stepping took ");
    if (!line || sscanf(line, "granite: stepping took %lf s (%lf s CPU): %lf particle-steps/s, "
                        "%lf ns", &wall, &cpu, &rate, &ns) != 4)
        fail_msg("no stepping time line in:\n%s", out);
    assert_int_equal(steps, 100);   /* 0.001 s at 1e-5 s */
    assert_true(rate > 0 && ns > 0);
    /* and the neighbour list's work: built at least once, compared on at most every step */
    long builds = -1, checks = -1;
    line = strstr(out, "granite: neighbour list built ");
    if (!line || sscanf(line, "granite: neighbour list built %ld times; positions compared "
                        "with it on %ld steps", &builds, &checks) != 2)
        fail_msg("no neighbour list line in:\n%s", out);
    assert_true(builds >= 1 && checks >= 1 && checks <= steps);
    free(out);
    /* the count behind it, through the API: the particles times the steps */
    t_sim t;
    t_sim_run(&t, text);
    double ps = 0;
    gr_run_loop_time(t.run, &wall, &cpu, &ps);
    assert_true(ps == 2.0 * (double)gr_sim_steps(t.sim));
    assert_true(wall > 0 && cpu > 0);
    t_sim_close(&t);
    snprintf(args, sizeof args, "run %s -o %s --quiet", cfg, t_tmpdir());
    assert_int_equal(t_cli(NULL, args, &out), 0);
    assert_lacks(out, "stepping took");
    free(out);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(set_overrides_a_value),
        cmocka_unit_test(set_list_element_by_name),
        cmocka_unit_test(set_creates_missing),
        cmocka_unit_test(set_rejects_bad_overrides),
        cmocka_unit_test(set_through_api),
        cmocka_unit_test(plugins_name_shows_spec),
        cmocka_unit_test(plugins_kind_filters),
        cmocka_unit_test(plugins_versions_aligned),
        cmocka_unit_test(plugin_check_bundled),
        cmocka_unit_test(threads_default_by_size),
        cmocka_unit_test(plugins_unknown),
        cmocka_unit_test(check_prints_chain_fields_passes),
        cmocka_unit_test(presets_set_stiffness),
        cmocka_unit_test(run_reports_loop_time),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
