/* Reading a scenario's values from above the scene layer (a study drawing its walls' belts
 * from their parameters): libconfig paths ("walls.[0].speed", "stages.[1].walls.AB.speed"). */
#include "scene/scene.h"

static double number_of(const config_setting_t *s, int *ok)
{
    *ok = 1;
    switch (config_setting_type(s)) {
    case CONFIG_TYPE_INT: return (double)config_setting_get_int(s);
    case CONFIG_TYPE_INT64: return (double)config_setting_get_int64(s);
    case CONFIG_TYPE_FLOAT: return config_setting_get_float(s);
    default: *ok = 0; return 0;
    }
}

int gr_scenario_numbers(const gr_scenario *sc, const char *path, double *out, int n)
{
    const config_setting_t *s = sc && path ? config_lookup(&sc->cfg, path) : NULL;
    int ok;
    if (!s)
        return 0;
    if (!config_setting_is_aggregate(s)) {
        double v = number_of(s, &ok);
        if (ok && n > 0)
            out[0] = v;
        return ok;
    }
    int len = config_setting_length(s);
    for (int k = 0; k < len; k++) {
        double v = number_of(config_setting_get_elem(s, (unsigned)k), &ok);
        if (!ok)
            return 0;
        if (k < n)
            out[k] = v;
    }
    return len;
}

const char *gr_scenario_string(const gr_scenario *sc, const char *path)
{
    const config_setting_t *s = sc && path ? config_lookup(&sc->cfg, path) : NULL;
    return s ? config_setting_get_string(s) : NULL;
}
