/* Plugin parameters: the host, not each plugin, checks scenario values against a plugin's
 * spec, so every plugin reports errors in the same words. A bound is absent when it is
 * infinite (GR_UNBOUNDED), beyond +-1e300, or when min > max (the convention of ABI 1.0 and
 * 1.1); GR_PARAM_MIN_EXCLUSIVE / MAX_EXCLUSIVE in the spec's flags make it strict, as read
 * by gr_param_flags() for the descriptor's minor (plugin.h). */
#include "host/host.h"
#include "engine/sim.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static const char *type_name(gr_param_type t)
{
    static const char *n[] = {"a number", "an integer", "true or false", "a string",
                              "a list of numbers"};
    return (unsigned)t < 5 ? n[t] : "?";
}

static void known_list(const gr_param_spec *spec, char *buf, size_t n)
{
    size_t len = 0;
    buf[0] = 0;
    for (int k = 0; spec && spec[k].name && len < n; k++)
        len += (size_t)snprintf(buf + len, n - len, "%s%s", k ? ", " : "", spec[k].name);
    if (!len)
        snprintf(buf, n, "none");
}

/* the spec's flags as its descriptor's minor meant them (NULL: this ABI, as for studies) */
static int flags(const gr_plugin *desc, const gr_param_spec *s)
{
    return desc ? gr_param_flags(desc, s) : s->required;
}

static int in_range(const gr_plugin *desc, const gr_param_spec *s, double x)
{
    if (desc)
        return gr_param_in_range(desc, s, x);
    int f = s->required;
    if (gr_param_has_min(s) && !((f & GR_PARAM_MIN_EXCLUSIVE) ? x > s->min : x >= s->min))
        return 0;
    return !gr_param_has_max(s) || ((f & GR_PARAM_MAX_EXCLUSIVE) ? x < s->max : x <= s->max);
}

const char *gr_param_range_text(const gr_plugin *desc, const gr_param_spec *s, char *buf,
                                size_t n)
{
    int f = flags(desc, s), lo = gr_param_has_min(s), hi = gr_param_has_max(s);
    if (lo && hi)
        snprintf(buf, n, "%s%g, %g%s", f & GR_PARAM_MIN_EXCLUSIVE ? "(" : "[", s->min, s->max,
                 f & GR_PARAM_MAX_EXCLUSIVE ? ")" : "]");
    else if (lo)
        snprintf(buf, n, "%s %g", f & GR_PARAM_MIN_EXCLUSIVE ? ">" : ">=", s->min);
    else if (hi)
        snprintf(buf, n, "%s %g", f & GR_PARAM_MAX_EXCLUSIVE ? "<" : "<=", s->max);
    else
        snprintf(buf, n, "any");
    return buf;
}

static int range_error(const gr_plugin *desc, const gr_param_spec *s, const char *where,
                       const char *who, double x, gr_diag *d)
{
    char r[96];
    gr_param_range_text(desc, s, r, sizeof r);
    return gr_diag_set(d, GR_ERR_INVALID, "%s: %s: '%s' must be %s%s (got %g)", where, who,
                       s->name, gr_param_has_min(s) && gr_param_has_max(s) ? "in " : "", r, x);
}

static int parse_vector(const gr_plugin *desc, const gr_param_spec *s, const config_setting_t *c, const char *where,
                        const char *who, gr_value *v, gr_diag *d)
{
    int n = config_setting_length(c);
    if (!config_setting_is_array(c) && !config_setting_is_list(c))
        n = -1;
    if (n < 0 || n > GR_PARAM_VEC_MAX)
        return gr_diag_set(d, GR_ERR_INVALID, "%s: %s: '%s' must be %s (at most %d)", where,
                           who, s->name, type_name(s->type), GR_PARAM_VEC_MAX);
    double *vec = calloc((size_t)n + 1, sizeof *vec);
    for (int k = 0; k < n; k++) {
        if (!gr_setting_number(config_setting_get_elem(c, (unsigned)k), &vec[k])) {
            free(vec);
            return gr_diag_set(d, GR_ERR_INVALID, "%s: %s: '%s' element %d is not a number",
                               where, who, s->name, k);
        }
        if (!in_range(desc, s, vec[k])) {
            double x = vec[k];
            free(vec);
            return range_error(desc, s, where, who, x, d);
        }
    }
    v->vec = vec;
    v->vec_len = n;
    return GR_OK;
}

static int parse_one(const gr_plugin *desc, const gr_param_spec *s, const config_setting_t *c, const char *where,
                     const char *who, gr_value *v, gr_diag *d)
{
    int t = config_setting_type(c);
    v->given = 1;
    switch (s->type) {
    case GR_PARAM_DOUBLE:
    case GR_PARAM_INT:
        if (!gr_setting_number(c, &v->num) || (s->type == GR_PARAM_INT &&
                                                t == CONFIG_TYPE_FLOAT))
            return gr_diag_set(d, GR_ERR_INVALID, "%s: %s: '%s' must be %s", where, who,
                               s->name, type_name(s->type));
        if (!isfinite(v->num))
            return gr_diag_set(d, GR_ERR_INVALID, "%s: %s: '%s' must be finite", where, who,
                               s->name);
        return in_range(desc, s, v->num) ? GR_OK : range_error(desc, s, where, who, v->num, d);
    case GR_PARAM_BOOL:
        if (t != CONFIG_TYPE_BOOL)
            return gr_diag_set(d, GR_ERR_INVALID, "%s: %s: '%s' must be true or false", where,
                               who, s->name);
        v->num = config_setting_get_bool(c);
        return GR_OK;
    case GR_PARAM_STRING:
        if (t != CONFIG_TYPE_STRING)
            return gr_diag_set(d, GR_ERR_INVALID, "%s: %s: '%s' must be a string", where, who,
                               s->name);
        v->str = config_setting_get_string(c);
        return GR_OK;
    case GR_PARAM_VECTOR:
        return parse_vector(desc, s, c, where, who, v, d);
    }
    return gr_diag_set(d, GR_ERR_INVALID, "%s: %s: '%s' has an unknown type", where, who,
                       s->name);
}

static int spec_index(const gr_param_spec *spec, const char *name)
{
    for (int k = 0; spec && spec[k].name; k++)
        if (!strcmp(spec[k].name, name))
            return k;
    return -1;
}

/* keys the caller consumes itself ("law,name,material"), not plugin parameters */
static int is_skipped(const char *skip, const char *name)
{
    size_t len = strlen(name);
    for (const char *p = skip; p && *p;) {
        const char *comma = strchr(p, ',');
        size_t l = comma ? (size_t)(comma - p) : strlen(p);
        if (l == len && !strncmp(p, name, len))
            return 1;
        p = comma ? comma + 1 : NULL;
    }
    return 0;
}

int gr_params_parse(const gr_plugin *desc, const gr_param_spec *spec,
                    const config_setting_t *group,
                    const char *skip_key, const char *file, const char *who, int partial,
                    gr_value **out, int *nout, gr_diag *d)
{
    int n = 0;
    while (spec && spec[n].name)
        n++;
    gr_value *v = gr_xcalloc((size_t)n, sizeof *v);
    for (int k = 0; k < n; k++) {
        v[k].num = spec[k].def;
        v[k].str = spec[k].def_str;
    }
    char where[600];
    int m = group ? config_setting_length(group) : 0, rc = GR_OK;
    for (int k = 0; k < m && !rc; k++) {
        const config_setting_t *c = config_setting_get_elem(group, (unsigned)k);
        const char *name = config_setting_name(c);
        if (name && is_skipped(skip_key, name))
            continue;
        gr_where(file, c, where, sizeof where);
        int idx = spec_index(spec, name ? name : "");
        if (idx < 0) {
            char known[512];
            known_list(spec, known, sizeof known);
            rc = gr_diag_set(d, GR_ERR_INVALID, "%s: %s: unknown parameter '%s' (known: %s)",
                             where, who, name ? name : "?", known);
        } else {
            rc = parse_one(desc, &spec[idx], c, where, who, &v[idx], d);
        }
    }
    /* only `required` entries must be given; an absent optional string or vector without
     * a default arrives as NULL, and the plugin decides what absence means */
    for (int k = 0; k < n && !rc; k++)
        if ((flags(desc, &spec[k]) & GR_PARAM_REQUIRED) && !v[k].given && !partial)
            rc = gr_diag_set(d, GR_ERR_INVALID, "%s: %s: missing required parameter '%s'",
                             gr_where(file, group, where, sizeof where), who,
                             spec[k].name);
    if (rc) {
        gr_values_free(v, n);
        return rc;
    }
    *out = v;
    *nout = n;
    return GR_OK;
}


const char *gr_where(const char *file, const config_setting_t *s, char *buf, size_t n)
{
    unsigned line = s ? config_setting_source_line(s) : 0;
    if (line)
        snprintf(buf, n, "%s:%u", file, line);
    else
        snprintf(buf, n, "%s (--set)", file);
    return buf;
}

int gr_setting_number(const config_setting_t *s, double *out)
{
    switch (config_setting_type(s)) {
    case CONFIG_TYPE_INT: *out = config_setting_get_int(s); return 1;
    case CONFIG_TYPE_INT64: *out = (double)config_setting_get_int64(s); return 1;
    case CONFIG_TYPE_FLOAT: *out = config_setting_get_float(s); return 1;
    default: return 0;
    }
}
