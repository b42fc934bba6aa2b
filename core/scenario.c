/* Scenario files: libconfig text, plus "--set key.path=value" overrides from the command
 * line. Paths use libconfig names, "[k]" for list elements, and for lists of groups the
 * value of a member's `name` (walls.AB.speed). */
#include "internal.h"

#include <ctype.h>
#include <errno.h>
#include <stdlib.h>
#include <string.h>

const char *gr_scenario_where(const gr_scenario *sc, const config_setting_t *s, char *buf,
                              size_t n)
{
    unsigned line = s ? config_setting_source_line(s) : 0;
    if (line)
        snprintf(buf, n, "%s:%u", sc->path, line);
    else
        snprintf(buf, n, "%s (--set)", sc->path);
    return buf;
}

int gr_scenario_number(const config_setting_t *s, double *out)
{
    switch (config_setting_type(s)) {
    case CONFIG_TYPE_INT: *out = config_setting_get_int(s); return 1;
    case CONFIG_TYPE_INT64: *out = (double)config_setting_get_int64(s); return 1;
    case CONFIG_TYPE_FLOAT: *out = config_setting_get_float(s); return 1;
    default: return 0;
    }
}

/* find the child named seg in an aggregate: a member, [k], or a group with name == seg */
static config_setting_t *child(config_setting_t *parent, const char *seg)
{
    if (seg[0] == '[') {
        char *end;
        long k = strtol(seg + 1, &end, 10);
        if (*end != ']' || k < 0)
            return NULL;
        return config_setting_get_elem(parent, (unsigned)k);
    }
    if (config_setting_is_group(parent))
        return config_setting_get_member(parent, seg);
    int n = config_setting_length(parent);
    for (int k = 0; k < n; k++) {
        config_setting_t *e = config_setting_get_elem(parent, (unsigned)k);
        const char *name;
        if (config_setting_is_group(e) && config_setting_lookup_string(e, "name", &name) &&
            strcmp(name, seg) == 0)
            return e;
    }
    return NULL;
}

static int parse_value_type(const char *v)
{
    if (v[0] == '[')
        return CONFIG_TYPE_ARRAY;
    if (!strcmp(v, "true") || !strcmp(v, "false"))
        return CONFIG_TYPE_BOOL;
    char *end;
    errno = 0;
    strtol(v, &end, 10);
    if (*v && !*end && !errno)
        return CONFIG_TYPE_INT;
    strtod(v, &end);
    if (*v && !*end)
        return CONFIG_TYPE_FLOAT;
    return CONFIG_TYPE_STRING;
}

/* "[1, 2.5, 3]": replaces the elements of an array or list with these numbers */
static int assign_list(config_setting_t *s, const char *v)
{
    if (config_setting_type(s) != CONFIG_TYPE_ARRAY && config_setting_type(s) != CONFIG_TYPE_LIST)
        return 0;
    while (config_setting_length(s) > 0)
        config_setting_remove_elem(s, 0);
    const char *p = v + 1;
    for (;;) {
        char *end;
        double x = strtod(p, &end);
        if (end == p)
            break;
        config_setting_t *e = config_setting_add(s, NULL, CONFIG_TYPE_FLOAT);
        if (!e || !config_setting_set_float(e, x))
            return 0;
        p = end + strspn(end, " ");
        if (*p != ',')
            break;
        p++;
    }
    return *p == ']' && p[1] == 0;
}

/* assign text to s keeping the type the file gave it where the text allows */
static int assign(config_setting_t *s, const char *v)
{
    if (v[0] == '[')
        return assign_list(s, v);
    int t = parse_value_type(v);
    int have = config_setting_type(s);
    if (have == CONFIG_TYPE_FLOAT && t == CONFIG_TYPE_INT)
        t = CONFIG_TYPE_FLOAT;
    if (have != t)
        return 0;
    switch (t) {
    case CONFIG_TYPE_BOOL: return config_setting_set_bool(s, !strcmp(v, "true"));
    case CONFIG_TYPE_INT: return config_setting_set_int(s, (int)strtol(v, NULL, 10));
    case CONFIG_TYPE_FLOAT: return config_setting_set_float(s, strtod(v, NULL));
    default: return config_setting_set_string(s, v);
    }
}

static int apply_set(gr_scenario *sc, const char *kv, gr_diag *d)
{
    const char *eq = strchr(kv, '=');
    if (!eq || eq == kv)
        return gr_diag_set(d, GR_ERR_INVALID, "--set '%s': expected key.path=value", kv);
    char key[512];
    snprintf(key, sizeof key, "%.*s", (int)(eq - kv), kv);
    const char *val = eq + 1;
    config_setting_t *s = config_root_setting(&sc->cfg);
    char *save = NULL;
    const char *prev = "";   /* the segment that named s, for messages */
    for (char *seg = strtok_r(key, ".", &save); seg; seg = strtok_r(NULL, ".", &save)) {
        if (!config_setting_is_aggregate(s))
            return gr_diag_set(d, GR_ERR_INVALID, "--set '%s': '%s' is a value, not a group "
                               "(cannot hold '%s')", kv, prev, seg);
        config_setting_t *c = child(s, seg);
        char *next = save && *save ? save : NULL;
        if (!c && config_setting_is_group(s) && seg[0] != '[')
            c = config_setting_add(s, seg, next ? CONFIG_TYPE_GROUP
                                              : parse_value_type(val));
        if (!c)
            return gr_diag_set(d, GR_ERR_INVALID, "--set '%s': no setting '%s' in %s", kv, seg,
                               sc->path);
        s = c;
        prev = seg;
    }
    if ((config_setting_is_aggregate(s) && val[0] != '[') || !assign(s, val))
        return gr_diag_set(d, GR_ERR_INVALID,
                           "%s:%u: --set '%s': value '%s' does not fit the setting's type",
                           sc->path, config_setting_source_line(s), kv, val);
    return GR_OK;
}

int gr_scenario_load(const char *path, const char *text, const char *const *sets, int nsets,
                     gr_scenario **out, gr_diag *d)
{
    *out = NULL;
    gr_scenario *sc = calloc(1, sizeof *sc);
    if (!sc)
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
    config_init(&sc->cfg);
    sc->path = strdup(path);
    int ok = text ? config_read_string(&sc->cfg, text) : config_read_file(&sc->cfg, path);
    if (!ok) {
        int io = config_error_type(&sc->cfg) == CONFIG_ERR_FILE_IO;
        if (io)
            gr_diag_set(d, GR_ERR_IO, "%s: cannot read scenario: %s", path, strerror(errno));
        else
            gr_diag_set(d, GR_ERR_INVALID, "%s:%d: syntax error: %s", path,
                        config_error_line(&sc->cfg), config_error_text(&sc->cfg));
        gr_scenario_free(sc);
        return d->status;
    }
    for (int k = 0; k < nsets; k++) {
        int rc = apply_set(sc, sets[k], d);
        if (rc) {
            gr_scenario_free(sc);
            return rc;
        }
    }
    *out = sc;
    return GR_OK;
}

void gr_scenario_free(gr_scenario *sc)
{
    if (!sc)
        return;
    config_destroy(&sc->cfg);
    free(sc->path);
    free(sc);
}
