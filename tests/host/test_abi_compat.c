/* The versioning promise of plugin.h, from the plugin's side: a plugin built against an
 * older minor of this major keeps loading and working (its descriptor is shorter and says
 * so in struct_size), a descriptor longer than this core's is read only as far as the core
 * knows, and a plugin of another major is refused with a message naming the file and both
 * versions. Fixtures: tests/fixtures/plugins/fx_sdk_*.c. */
#include "support.h"

#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define FIXTURE(stem) GR_TEST_PLUGIN_DIR "/" stem "/" stem ".so"

/* everything up to and including `extension`: the size of a 1.0 descriptor */
static const size_t v1_0_size = offsetof(gr_plugin, extension) + sizeof(void *);

static void old_minor_loads(void **state)
{
    (void)state;
    gr_registry *reg;
    gr_diag d = {0};
    if (gr_registry_open_file(FIXTURE("fx_sdk_old_minor"), &reg, &d))
        fail_msg("a 1.0 plugin was refused: %s", d.msg);
    const gr_plugin *p = gr_registry_plugin(reg, 0, NULL);
    print_message("fx_sdk_old_minor: ABI %u.%u, struct_size %u (1.0 size %zu, this core's "
                  "%zu, ABI %d.%d)\n", p->abi_major, p->abi_minor, p->struct_size, v1_0_size,
                  sizeof(gr_plugin), GR_ABI_MAJOR, GR_ABI_MINOR);
    assert_int_equal(p->abi_minor, 0);
    assert_int_equal(p->struct_size, v1_0_size);
    assert_true(p->abi_minor <= GR_ABI_MINOR);
    assert_string_equal(p->name, "sdk-old-spring");
    gr_registry_close(reg);
}

/* Loaded through the search path and used in a scene, the old plugin does its job: a bead
 * resting on a floor through it sits at the overlap m g / k of its linear spring. */
static void old_minor_runs(void **state)
{
    (void)state;
    setenv("GRANITE_PLUGIN_PATH", GR_TEST_PLUGIN_DIR "/fx_sdk_old_minor", 1);
    const char *cfg =
        "dimension = 2; gravity = [0.0, -9.81];\n"
        "materials = ( { name = \"glass\"; density = 2500.0; E = 1.0e7; nu = 0.25; } );\n"
        "contact = { normal = { law = \"sdk-old-spring\"; k = 1000.0; };\n"
        "            damping = { law = \"tsuji\"; e = 0.3; }; };\n"
        "walls = ( { name = \"floor\"; law = \"wall\"; point = [0.0, 0.0];"
        " normal = [0.0, 1.0]; } );\n"
        "particles = ( { generator = \"points\"; x = [0.0, 0.00101]; r = [0.001]; } );\n"
        "time = { step = \"auto\"; };\n"
        "stages = ( { name = \"settle\"; duration = 0.3; } );\n";
    t_sim t;
    t_sim_run(&t, cfg);
    double m = 4.0 / 3.0 * M_PI * 2500.0 * 1e-9;
    double delta = 0.001 - gr_sim_field(t.sim, GR_FIELD_POSITION, 1)[0];
    /* 1e-6: after 0.3 s of tsuji damping (e = 0.3, some 300 contact periods) the settling
     * oscillation is down to round-off (5e-13 measured); 1e-6 leaves room for another time
     * step or integrator. A spring that did not act would leave the bead 10 um up or fallen. */
    t_close_rel("rest overlap with the ABI 1.0 spring", delta, m * 9.81 / 1000.0, 1e-6);
    t_sim_close(&t);
    unsetenv("GRANITE_PLUGIN_PATH");
}

/* A descriptor with fields appended after this core's last one (a later minor's shape):
 * the core keeps the plugin's own descriptor and never copies or truncates it. */
static void longer_descriptor_loads(void **state)
{
    (void)state;
    gr_registry *reg;
    gr_diag d = {0};
    if (gr_registry_open_file(FIXTURE("fx_sdk_trailing"), &reg, &d))
        fail_msg("a longer descriptor was refused: %s", d.msg);
    const gr_plugin *p = gr_registry_plugin(reg, 0, NULL);
    print_message("fx_sdk_trailing: struct_size %u > %zu\n", p->struct_size, sizeof *p);
    assert_true(p->struct_size > sizeof *p);
    const double *tail = (const double *)(const void *)(p + 1);
    assert_true(tail[0] == 1.25 && tail[1] == -2.5);   /* the canary, exactly */
    gr_instance *in;
    if (gr_plugin_instantiate(p, NULL, NULL, &in, &d))
        fail_msg("create failed: %s", d.msg);
    gr_instance_destroy(in);
    gr_registry_close(reg);
}

/* params parsed against the fixture's spec: GR_OK, or the refusal in d */
static int minor1_try(const gr_plugin *p, const char *params, gr_diag *d)
{
    gr_instance *in = NULL;
    memset(d, 0, sizeof *d);
    int rc = gr_plugin_instantiate(p, params, NULL, &in, d);
    print_message("sdk-minor1-spring { %s }: %d %s\n", params, rc, d->msg);
    gr_instance_destroy(in);
    return rc;
}

/* A 1.1 table keeps meaning what it meant: min > max no bound, +-1e300 and DBL_MAX open
 * ends, any nonzero `required` required (even 2, which 1.2 spells GR_PARAM_MIN_EXCLUSIVE). */
static void old_minor_spec_spellings(void **state)
{
    (void)state;
    gr_registry *reg;
    gr_diag d = {0};
    if (gr_registry_open_file(FIXTURE("fx_sdk_minor1"), &reg, &d))
        fail_msg("a 1.1 plugin was refused: %s", d.msg);
    const gr_plugin *p = gr_registry_plugin(reg, 0, NULL);
    assert_int_equal(p->abi_minor, 1);
    assert_int_equal(minor1_try(p, "scale = 2.0; k = 1e299; offset = -1e6; cap = -1e299;", &d),
                     GR_OK);
    assert_int_equal(minor1_try(p, "scale = 0.0;", &d), GR_OK);   /* 0 is inside [0, 5] */
    assert_int_not_equal(minor1_try(p, "k = 5.0;", &d), GR_OK);
    assert_non_null(strstr(d.msg, "'scale'"));
    assert_int_not_equal(minor1_try(p, "scale = 1.0; k = -1.0;", &d), GR_OK);
    assert_non_null(strstr(d.msg, "'k'"));
    assert_int_not_equal(minor1_try(p, "scale = 1.0; cap = 11.0;", &d), GR_OK);
    assert_non_null(strstr(d.msg, "'cap'"));
    gr_registry_close(reg);
}

/* plugin.h's reading of a spec entry, the rule the core's parser and printing follow */
static void spec_rules_of_each_minor(void **state)
{
    (void)state;
    gr_plugin v11 = {.abi_major = 1, .abi_minor = 1}, v12 = {.abi_major = 1, .abi_minor = 2};
    gr_param_spec open = {.min = -GR_UNBOUNDED, .max = GR_UNBOUNDED};
    gr_param_spec old_none = {.min = 1.0, .max = 0.0};
    gr_param_spec old_open = {.min = -1e300, .max = 1.7976931348623157e308};
    gr_param_spec pos = {.min = 0.0, .max = GR_UNBOUNDED,
                         .required = GR_PARAM_REQUIRED | GR_PARAM_MIN_EXCLUSIVE};
    gr_param_spec unit = {.min = 0.0, .max = 1.0, .required = GR_PARAM_MAX_EXCLUSIVE};
    const gr_param_spec *none[] = {&open, &old_none, &old_open};
    for (int k = 0; k < 3; k++) {
        assert_false(gr_param_has_min(none[k]) || gr_param_has_max(none[k]));
        assert_true(gr_param_in_range(&v12, none[k], -1e308) &&
                    gr_param_in_range(&v12, none[k], 1e308));
    }
    assert_true(gr_param_has_min(&pos) && !gr_param_has_max(&pos));
    assert_int_equal(gr_param_flags(&v12, &pos), GR_PARAM_REQUIRED | GR_PARAM_MIN_EXCLUSIVE);
    assert_false(gr_param_in_range(&v12, &pos, 0.0));
    assert_true(gr_param_in_range(&v12, &pos, 1e-300));
    /* the same word from a 1.1 plugin: required, bounds inclusive */
    assert_int_equal(gr_param_flags(&v11, &pos), GR_PARAM_REQUIRED);
    assert_true(gr_param_in_range(&v11, &pos, 0.0));
    assert_int_equal(gr_param_flags(&v12, &unit), GR_PARAM_MAX_EXCLUSIVE);
    assert_true(gr_param_in_range(&v12, &unit, 0.0) && !gr_param_in_range(&v12, &unit, 1.0));
    assert_int_equal(gr_param_flags(&v11, &unit), GR_PARAM_REQUIRED);
}

static void next_major_refused(void **state)
{
    (void)state;
    char real[PATH_MAX], want[128];
    assert_non_null(realpath(FIXTURE("fx_sdk_major_next"), real));
    gr_registry *reg = NULL;
    gr_diag d = {0};
    int rc = gr_registry_open_file(FIXTURE("fx_sdk_major_next"), &reg, &d);
    print_message("refusal: %s\n", d.msg);
    assert_int_equal(rc, GR_ERR_PLUGIN);
    assert_null(reg);
    assert_non_null(strstr(d.msg, real));   /* names the file */
    snprintf(want, sizeof want, "ABI %d.0", GR_ABI_MAJOR + 1);
    assert_non_null(strstr(d.msg, want));   /* the plugin's version */
    snprintf(want, sizeof want, "ABI %d.%d", GR_ABI_MAJOR, GR_ABI_MINOR);
    assert_non_null(strstr(d.msg, want));   /* and this core's */
    /* on the search path the file is skipped with the same words, not fatal */
    char *out;
    rc = t_cli("GRANITE_PLUGIN_PATH=" GR_TEST_PLUGIN_DIR "/fx_sdk_major_next", "plugins", &out);
    print_message("granite plugins: exit %d: %s", rc, out);
    assert_int_equal(rc, 0);
    assert_non_null(strstr(out, "warning: skipped"));
    assert_non_null(strstr(out, real));
    assert_non_null(strstr(out, want));
    assert_non_null(strstr(out, "hertz"));   /* the other plugins are still there */
    free(out);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(old_minor_loads),
        cmocka_unit_test(old_minor_runs),
        cmocka_unit_test(longer_descriptor_loads),
        cmocka_unit_test(old_minor_spec_spellings),
        cmocka_unit_test(spec_rules_of_each_minor),
        cmocka_unit_test(next_major_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
