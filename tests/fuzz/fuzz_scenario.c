/* Fuzz harness: scenario text through the parser, --set overrides and gr_run_create (every
 * check of src/scene/build.c, the generators, plugin parameter parsing, the neighbour build), then a
 * few steps of whatever was accepted. Inputs whose particle generators would legitimately
 * make millions of particles are skipped (sizes are not what is fuzzed, and a run of that
 * size is slow, not wrong), and so are "file" particles (fuzz_csv.c fuzzes those). */
#include "fuzz.h"

#include <math.h>

#define FUZZ_MAX_PARTICLES 3000.0

static double num(const config_setting_t *g, const char *key, double def)
{
    const config_setting_t *c = g ? config_setting_get_member(g, key) : NULL;
    double x;
    return c && gr_setting_number(c, &x) ? x : def;
}

static double elem(const config_setting_t *g, const char *key, int k, double def)
{
    const config_setting_t *c = g ? config_setting_get_member(g, key) : NULL;
    double x;
    if (c && config_setting_is_aggregate(c) && k < config_setting_length(c) &&
        gr_setting_number(config_setting_get_elem(c, (unsigned)k), &x))
        return x;
    return def;
}

/* an upper estimate of what a particles group makes and loops over */
static double group_cost(const config_setting_t *g, int dim)
{
    const char *kind = NULL;
    if (!config_setting_lookup_string(g, "generator", &kind))
        return 0;
    if (!strcmp(kind, "file"))
        return INFINITY;
    if (strcmp(kind, "random") && strcmp(kind, "lattice"))
        return 0;   /* points: bounded by the text */
    double r = num(g, "radius", NAN);
    if (isnan(r))
        r = elem(g, "radius", 1, NAN);
    double count = num(g, "count", !strcmp(kind, "random") ? 1 : INFINITY);
    double step = !strcmp(kind, "lattice") ? num(g, "spacing", 2 * r) : 2 * r;
    double cells = 1;
    for (int a = 0; a < dim; a++)
        cells *= fabs(elem(g, "max", a, 0) - elem(g, "min", a, 0)) / step + 1;
    if (!(r > 0) || !(step > 0))
        return 0;   /* refused by the core */
    double attempts = !strcmp(kind, "random") ? num(g, "attempts", 100) : 1;
    return fmax(fmin(count, cells) * fmin(attempts, 1e6), cells / 64);
}

/* 1 when the scene is small enough to build in milliseconds */
static int small_scene(const gr_scenario *sc)
{
    const config_setting_t *dim_s = config_lookup(&sc->cfg, "dimension");
    int dim = dim_s && config_setting_type(dim_s) == CONFIG_TYPE_INT &&
              config_setting_get_int(dim_s) == 2 ? 2 : 3;
    const config_setting_t *ps = config_lookup(&sc->cfg, "particles");
    double total = 0;
    for (int k = 0; ps && k < config_setting_length(ps); k++) {
        const config_setting_t *g = config_setting_get_elem(ps, (unsigned)k);
        total += config_setting_is_group(g) ? group_cost(g, dim) : 0;
    }
    return total <= FUZZ_MAX_PARTICLES * 100;
}

/* returns 1 when a simulation was built (and stepped), 0 when the input was refused */
int gr_fuzz_scenario(const uint8_t *data, size_t size)
{
    char *text = malloc(size + 1);
    if (!text)
        return 0;
    memcpy(text, data, size);
    text[size] = 0;
    /* a line "#set key=value" adds an override, as --set would */
    const char *sets[4] = {0};
    int nsets = 0;
    for (char *p = strstr(text, "#set "); p && nsets < 4; p = strstr(p + 1, "#set ")) {
        char *end = strchr(p, '\n');
        size_t n = end ? (size_t)(end - p - 5) : strlen(p + 5);
        char *s = malloc(n + 1);
        memcpy(s, p + 5, n);
        s[n] = 0;
        sets[nsets++] = s;
    }
    gr_diag d = {0};
    gr_scenario *sc = NULL;
    gr_run *run = NULL;
    int built = 0;
    if (!gr_scenario_load("fuzz.cfg", text, sets, nsets, &sc, &d) && small_scene(sc)) {
        gr_run_options opt = fuzz_options();
        if (!gr_run_create(sc, fuzz_registry(), &opt, &run, &d)) {
            built = 1;
            gr_run_describe(run, fuzz_log());
            if (gr_sim_count(gr_run_sim(run)) <= FUZZ_MAX_PARTICLES)
                gr_sim_step(gr_run_sim(run), 3, &d);
            gr_run_destroy(run);
        }
    }
    gr_scenario_free(sc);
    for (int k = 0; k < nsets; k++)
        free((void *)sets[k]);
    free(text);
    return built;
}

#ifndef GR_FUZZ_NO_MAIN
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    gr_fuzz_scenario(data, size);
    return 0;
}
#endif
