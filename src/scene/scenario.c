/* Scenario files: libconfig text, plus "--set key.path=value" overrides from the command
 * line. Paths use libconfig names, "[k]" for list elements, and for lists of groups the
 * value of a member's `name` (walls.AB.speed). */
#include "scene/scene.h"

#include <ctype.h>
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

const char *gr_sc_where(const gr_scenario *sc, const config_setting_t *s, char *buf, size_t n)
{
    return gr_where(sc->path, s, buf, n);
}

const char *gr_scenario_path(const gr_scenario *sc) { return sc->path; }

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

/* the type a --set value has by its text; integers beyond 32 bits are 64-bit settings, and
 * beyond 64 bits numbers, so that the reader's range check sees the true value */
static int parse_value_type(const char *v)
{
    if (v[0] == '[')
        return CONFIG_TYPE_ARRAY;
    if (!strcmp(v, "true") || !strcmp(v, "false"))
        return CONFIG_TYPE_BOOL;
    char *end;
    errno = 0;
    long long x = strtoll(v, &end, 10);
    if (*v && !*end)
        return errno ? CONFIG_TYPE_FLOAT : x < INT_MIN || x > INT_MAX ? CONFIG_TYPE_INT64
                                                                      : CONFIG_TYPE_INT;
    strtod(v, &end);
    if (*v && !*end)
        return CONFIG_TYPE_FLOAT;
    return CONFIG_TYPE_STRING;
}

/* a setting's type in the words of a message */
static const char *type_words(int t)
{
    switch (t) {
    case CONFIG_TYPE_INT:
    case CONFIG_TYPE_INT64: return "an integer";
    case CONFIG_TYPE_FLOAT: return "a number";
    case CONFIG_TYPE_BOOL: return "true or false";
    case CONFIG_TYPE_STRING: return "a string";
    case CONFIG_TYPE_ARRAY: return "an array [a, b, ...]";
    case CONFIG_TYPE_LIST: return "a list";
    case CONFIG_TYPE_GROUP: return "a group";
    default: return "a value";
    }
}

static bool is_number_type(int t)
{
    return t == CONFIG_TYPE_INT || t == CONFIG_TYPE_INT64 || t == CONFIG_TYPE_FLOAT;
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

/* A group member of another type in place of s (libconfig cannot change a setting's type):
 * the value then has no line of the file, and messages say "(--set)". NULL in a list. */
static config_setting_t *retype(config_setting_t *s, int type)
{
    config_setting_t *parent = config_setting_parent(s);
    const char *name = config_setting_name(s);
    char keep[256];
    if (!parent || !name || !config_setting_is_group(parent) || strlen(name) >= sizeof keep)
        return NULL;
    snprintf(keep, sizeof keep, "%s", name);
    if (!config_setting_remove(parent, keep))
        return NULL;
    return config_setting_add(parent, keep, type);
}

/* assign text to *s keeping the type the file gave it where the text allows; a number may
 * replace "auto" and "auto" a number (the keys that take either, such as time.step, say
 * which they accept), and a 64-bit integer a 32-bit one */
static int assign(config_setting_t **sp, const char *v)
{
    config_setting_t *s = *sp;
    if (v[0] == '[')
        return assign_list(s, v);
    int t = parse_value_type(v);
    int have = config_setting_type(s);
    if ((have == CONFIG_TYPE_STRING && is_number_type(t) &&
         !strcmp(config_setting_get_string(s), "auto")) ||
        (is_number_type(have) && t == CONFIG_TYPE_STRING && !strcmp(v, "auto")) ||
        (have == CONFIG_TYPE_INT && t == CONFIG_TYPE_INT64)) {
        if (!(s = *sp = retype(s, t)))
            return 0;
        have = t;
    }
    if (have == CONFIG_TYPE_INT64 && t == CONFIG_TYPE_INT)
        t = CONFIG_TYPE_INT64;
    if (have == CONFIG_TYPE_FLOAT && (t == CONFIG_TYPE_INT || t == CONFIG_TYPE_INT64))
        t = CONFIG_TYPE_FLOAT;
    if (have != t)
        return 0;
    switch (t) {
    case CONFIG_TYPE_BOOL: return config_setting_set_bool(s, !strcmp(v, "true"));
    case CONFIG_TYPE_INT: return config_setting_set_int(s, (int)strtoll(v, NULL, 10));
    case CONFIG_TYPE_INT64: return config_setting_set_int64(s, strtoll(v, NULL, 10));
    case CONFIG_TYPE_FLOAT: return config_setting_set_float(s, strtod(v, NULL));
    default: return config_setting_set_string(s, v);
    }
}

static int apply_set(gr_scenario *sc, const char *kv, gr_diag *d)
{
    const char *eq = strchr(kv, '=');
    if (!eq || eq == kv)
        return gr_diag_set(d, GR_ERR_INVALID, "--set '%s': expected key.path=value", kv);
    /* "walls[1].speed" is "walls.[1].speed": a list index is a segment of its own */
    char key[1024];
    size_t kl = 0;
    for (const char *p = kv; p < eq && kl + 2 < sizeof key; p++) {
        if (*p == '[' && kl > 0 && key[kl - 1] != '.')
            key[kl++] = '.';
        key[kl++] = *p;
    }
    key[kl] = 0;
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
    int have = config_setting_type(s), t = parse_value_type(val);
    unsigned line = config_setting_source_line(s);
    if ((config_setting_is_aggregate(s) && val[0] != '[') || !assign(&s, val)) {
        if (have == CONFIG_TYPE_INT && t == CONFIG_TYPE_INT64)
            return gr_diag_set(d, GR_ERR_INVALID, "%s:%u: --set '%s': value '%s' is beyond "
                               "the 32-bit integers a list element holds", sc->path, line, kv,
                               val);
        return gr_diag_set(d, GR_ERR_INVALID, "%s:%u: --set '%s': value '%s' does not fit the "
                           "setting's type: '%s' is %s there, the value is %s", sc->path, line,
                           kv, val, prev, type_words(have),
                           t == CONFIG_TYPE_ARRAY ? "a list of numbers" : type_words(t));
    }
    return GR_OK;
}

/* libconfig's error in the words of a message: its line, and for a syntax error the column
 * and token found again in the text (text.c) */
static int read_error(const gr_scenario *sc, const char *src, gr_diag *d)
{
    const char *file = config_error_file(&sc->cfg), *what = config_error_text(&sc->cfg);
    int line = config_error_line(&sc->cfg);
    char at[200];
    if (file)
        return gr_diag_set(d, GR_ERR_INVALID, "%s:%d: %s (included from %s)", file, line,
                           what, sc->path);
    if (strcmp(what, "syntax error"))
        return gr_diag_set(d, GR_ERR_INVALID, "%s:%d: %s", sc->path, line, what);
    if (gr_sc_syntax_where(src, line, at, sizeof at))
        return gr_diag_set(d, GR_ERR_INVALID, "%s:%s", sc->path, at);
    const char *p = src;
    for (int k = 1; k < line && p; k++)
        p = (p = strchr(p, '\n')) ? p + 1 : NULL;
    int n = p ? (int)strcspn(p, "\n") : 0;
    return gr_diag_set(d, GR_ERR_INVALID, "%s:%d: syntax error in: %.*s", sc->path, line,
                       n < 100 ? n : 100, p ? p : "");
}

/* the text libconfig reads: the file's (or the caller's), its @include files checked and
 * its wide integers marked (text.c) */
static int parse_text(gr_scenario *sc, const char *text, gr_diag *d)
{
    char *own = NULL, *wide = NULL;
    int rc = text ? GR_OK : gr_sc_text_read(sc->path, &own, d);
    const char *src = text ? text : own;
    if (!rc)
        rc = gr_sc_text_includes(sc->path, src, d);
    if (!rc)
        rc = gr_sc_text_widen(sc->path, src, &wide, d);
    if (!rc && !config_read_string(&sc->cfg, wide))
        rc = read_error(sc, src, d);
    free(wide);
    free(own);
    return rc;
}

int gr_scenario_load(const char *path, const char *text, const char *const *sets, int nsets,
                     gr_scenario **out, gr_diag *d)
{
    *out = NULL;
    gr_scenario *sc = calloc(1, sizeof *sc);
    if (!sc || !(sc->path = strdup(path))) {
        free(sc);
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
    }
    config_init(&sc->cfg);
    int rc = parse_text(sc, text, d);
    for (int k = 0; !rc && k < nsets; k++)
        rc = apply_set(sc, sets[k], d);
    if (rc) {
        gr_scenario_free(sc);
        return rc;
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

/* ---- accessors ------------------------------------------------------------------------ */

#define WHERE(s) gr_sc_where(sc, (s), where, sizeof where)

/* what a setting holds, for "must be a number (got ...)" */
static const char *given(const config_setting_t *c, char *buf, size_t n)
{
    int t = config_setting_type(c);
    if (t == CONFIG_TYPE_STRING)
        snprintf(buf, n, "the string \"%.60s\"", config_setting_get_string(c));
    else if (t == CONFIG_TYPE_BOOL)
        snprintf(buf, n, "%s", config_setting_get_bool(c) ? "true" : "false");
    else if (t == CONFIG_TYPE_FLOAT)
        snprintf(buf, n, "%.17g", config_setting_get_float(c));
    else if (t == CONFIG_TYPE_INT || t == CONFIG_TYPE_INT64)
        snprintf(buf, n, "%lld", config_setting_get_int64(c));
    else if (config_setting_is_aggregate(c))
        snprintf(buf, n, "%s of %d", type_words(t), config_setting_length(c));
    else
        snprintf(buf, n, "%s", type_words(t));
    return buf;
}

int gr_sc_keys(const gr_scenario *sc, const config_setting_t *g, const char *known,
               const char *who, gr_diag *d)
{
    char where[600];
    int n = g ? config_setting_length(g) : 0;
    for (int k = 0; k < n; k++) {
        const config_setting_t *c = config_setting_get_elem(g, (unsigned)k);
        const char *name = config_setting_name(c);
        if (!name)
            continue;
        size_t len = strlen(name);
        int ok = 0;
        for (const char *p = known; *p && !ok;) {
            const char *e = strchr(p, ',');
            size_t l = e ? (size_t)(e - p) : strlen(p);
            ok = l == len && !strncmp(p, name, len);
            p = e ? e + 1 : p + l;
        }
        if (!ok) {
            char list[512];
            snprintf(list, sizeof list, "%s", known);
            for (char *q = list; *q; q++)
                if (*q == ',')
                    *q = ' ';
            return gr_diag_set(d, GR_ERR_INVALID, "%s: %s: unknown key '%s' (known: %s)",
                               WHERE(c), who, name, list);
        }
    }
    return GR_OK;
}

static int number_in(const gr_scenario *sc, const config_setting_t *g, const char *key,
                     double lo, double hi, double *out, gr_diag *d)
{
    char where[600];
    const config_setting_t *c = g ? config_setting_get_member(g, key) : NULL;
    if (!c)
        return GR_OK;
    double x;
    char got[100];
    if (!gr_setting_number(c, &x) || !isfinite(x))
        return gr_diag_set(d, GR_ERR_INVALID, "%s: '%s' must be a number (got %s)", WHERE(c),
                           key, given(c, got, sizeof got));
    if (x < lo || x > hi)
        return gr_diag_set(d, GR_ERR_INVALID, "%s: '%s' must be in [%g, %g] (got %g)",
                           WHERE(c), key, lo, hi, x);
    *out = x;
    return GR_OK;
}

int gr_sc_count_in(const gr_scenario *sc, const config_setting_t *g, const char *key, double lo,
                   double hi, long long *out, gr_diag *d)
{
    char where[600];
    const config_setting_t *c = g ? config_setting_get_member(g, key) : NULL;
    if (!c)
        return GR_OK;
    double x;
    char got[100];
    if (!gr_setting_number(c, &x) || !isfinite(x) || x != floor(x))
        return gr_diag_set(d, GR_ERR_INVALID, "%s: '%s' must be a whole number (got %s)",
                           WHERE(c), key, given(c, got, sizeof got));
    if (x < lo || x > hi)
        return gr_diag_set(d, GR_ERR_INVALID, "%s: '%s' must be in [%.0f, %.0f] (got %.17g)",
                           WHERE(c), key, lo, hi, x);
    *out = (long long)x;
    return GR_OK;
}

/* the range of key in group g from the key table; a key missing there is the builder's
 * fault, not the scenario's */
static int table_range(const config_setting_t *g, const char *key, double *lo, double *hi,
                       gr_diag *d)
{
    if (gr_sc_key_range(g, key, lo, hi))
        return GR_OK;
    return gr_diag_set(d, GR_ERR_INVALID, "internal: scenario key '%s' is read but missing "
                       "from the key table (src/scene/keys.c)", key);
}

int gr_sc_number(const gr_scenario *sc, const config_setting_t *g, const char *key,
                 double *out, gr_diag *d)
{
    if (!g || !config_setting_get_member(g, key))
        return GR_OK;
    double lo, hi;
    int rc = table_range(g, key, &lo, &hi, d);
    return rc ? rc : number_in(sc, g, key, lo, hi, out, d);
}

int gr_sc_count(const gr_scenario *sc, const config_setting_t *g, const char *key,
                long long *out, gr_diag *d)
{
    if (!g || !config_setting_get_member(g, key))
        return GR_OK;
    double lo, hi;
    int rc = table_range(g, key, &lo, &hi, d);
    return rc ? rc : gr_sc_count_in(sc, g, key, lo, hi, out, d);
}

int gr_sc_vector(const gr_scenario *sc, const config_setting_t *g, const char *key, int n,
                 double *out, gr_diag *d)
{
    char where[600];
    const config_setting_t *c = g ? config_setting_get_member(g, key) : NULL;
    if (!c)
        return GR_OK;
    char got[100];
    if (!config_setting_is_aggregate(c) || config_setting_length(c) != n)
        return gr_diag_set(d, GR_ERR_INVALID, "%s: '%s' must be a list of %d numbers (got %s)",
                           WHERE(c), key, n, given(c, got, sizeof got));
    for (int k = 0; k < n; k++) {
        const config_setting_t *e = config_setting_get_elem(c, (unsigned)k);
        if (!gr_setting_number(e, &out[k]))
            return gr_diag_set(d, GR_ERR_INVALID, "%s: '%s' element %d is not a number (got "
                               "%s)", WHERE(c), key, k, given(e, got, sizeof got));
    }
    return GR_OK;
}

int gr_sc_bool(const gr_scenario *sc, const config_setting_t *g, const char *key, bool *out,
               gr_diag *d)
{
    char where[600];
    const config_setting_t *c = g ? config_setting_get_member(g, key) : NULL;
    if (!c)
        return GR_OK;
    char got[100];
    if (config_setting_type(c) != CONFIG_TYPE_BOOL)
        return gr_diag_set(d, GR_ERR_INVALID, "%s: '%s' must be true or false (got %s)",
                           WHERE(c), key, given(c, got, sizeof got));
    *out = config_setting_get_bool(c);
    return GR_OK;
}

int gr_sc_material(const gr_scenario *sc, const config_setting_t *g, const gr_material *mats,
                   int nmats, int *out, gr_diag *d)
{
    char where[600];
    const config_setting_t *c = g ? config_setting_get_member(g, "material") : NULL;
    *out = 0;
    if (!c)
        return GR_OK;
    const char *name = config_setting_get_string(c);
    for (int k = 0; name && k < nmats; k++)
        if (!strcmp(mats[k].name, name)) {
            *out = k;
            return GR_OK;
        }
    char list[512] = "";
    for (int k = 0; k < nmats; k++)
        snprintf(list + strlen(list), sizeof list - strlen(list), "%s%s", k ? ", " : "",
                 mats[k].name);
    return gr_diag_set(d, GR_ERR_INVALID, "%s: unknown material '%s' (defined: %s)", WHERE(c),
                       name ? name : "(not a string)", list);
}

/* ---- replicates ----------------------------------------------------------------------- */

/* Replicate k of a scene is the same scene with every generator's seed moved by k (a group
 * without a seed has the default 1 + its index, as generate.c gives it). The seed is a
 * setting like any other, so the packing cache tells replicates apart by itself. */
int gr_scenario_shift_seeds(gr_scenario *sc, long k, gr_diag *d)
{
    config_setting_t *ps = config_lookup(&sc->cfg, "particles");
    int n = ps ? config_setting_length(ps) : 0;
    for (int i = 0; i < n && k; i++) {
        config_setting_t *g = config_setting_get_elem(ps, (unsigned)i);
        if (!config_setting_is_group(g))
            continue;   /* the builder refuses it, naming the line */
        config_setting_t *s = config_setting_get_member(g, "seed");
        double seed = 1 + i;
        if (s && !gr_setting_number(s, &seed))
            return gr_diag_set(d, GR_ERR_INVALID, "%s:%u: 'seed' must be a number", sc->path,
                               config_setting_source_line(s));
        double shifted = fmod(floor(seed) + (double)k, 4294967296.0);
        shifted += shifted < 0 ? 4294967296.0 : 0;
        if (s)
            config_setting_remove(g, "seed");
        s = config_setting_add(g, "seed", CONFIG_TYPE_INT64);
        if (!s || !config_setting_set_int64(s, (long long)shifted))
            return gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
    }
    return GR_OK;
}
