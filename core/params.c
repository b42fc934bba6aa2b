/* Plugin parameters: the core, not each plugin, checks scenario values against a plugin's
 * spec, so every plugin reports errors in the same words. Also resolves slots and chains. */
#include "internal.h"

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

static int in_range(const gr_param_spec *s, double x)
{
    return s->min > s->max || (x >= s->min && x <= s->max);
}

static int range_error(const gr_param_spec *s, const char *where, const char *who, double x,
                       gr_diag *d)
{
    if (s->max >= 1e300)
        return gr_diag_set(d, GR_ERR_INVALID, "%s: %s: '%s' must be >= %g (got %g)", where, who,
                           s->name, s->min, x);
    if (s->min <= -1e300)
        return gr_diag_set(d, GR_ERR_INVALID, "%s: %s: '%s' must be <= %g (got %g)", where, who,
                           s->name, s->max, x);
    return gr_diag_set(d, GR_ERR_INVALID, "%s: %s: '%s' must be in [%g, %g] (got %g)", where,
                       who, s->name, s->min, s->max, x);
}

static int parse_vector(const gr_param_spec *s, const config_setting_t *c, const char *where,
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
        if (!gr_scenario_number(config_setting_get_elem(c, (unsigned)k), &vec[k])) {
            free(vec);
            return gr_diag_set(d, GR_ERR_INVALID, "%s: %s: '%s' element %d is not a number",
                               where, who, s->name, k);
        }
        if (!in_range(s, vec[k])) {
            double x = vec[k];
            free(vec);
            return range_error(s, where, who, x, d);
        }
    }
    v->vec = vec;
    v->vec_len = n;
    return GR_OK;
}

static int parse_one(const gr_param_spec *s, const config_setting_t *c, const char *where,
                     const char *who, gr_value *v, gr_diag *d)
{
    int t = config_setting_type(c);
    v->given = 1;
    switch (s->type) {
    case GR_PARAM_DOUBLE:
    case GR_PARAM_INT:
        if (!gr_scenario_number(c, &v->num) || (s->type == GR_PARAM_INT &&
                                                t == CONFIG_TYPE_FLOAT))
            return gr_diag_set(d, GR_ERR_INVALID, "%s: %s: '%s' must be %s", where, who,
                               s->name, type_name(s->type));
        if (!isfinite(v->num))
            return gr_diag_set(d, GR_ERR_INVALID, "%s: %s: '%s' must be finite", where, who,
                               s->name);
        return in_range(s, v->num) ? GR_OK : range_error(s, where, who, v->num, d);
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
        return parse_vector(s, c, where, who, v, d);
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

static int parse_group(const gr_param_spec *spec, const config_setting_t *group,
                       const char *skip_key, const gr_scenario *sc, const char *who,
                       int partial, gr_value **out, int *nout, gr_diag *d)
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
        gr_scenario_where(sc, c, where, sizeof where);
        int idx = spec_index(spec, name ? name : "");
        if (idx < 0) {
            char known[512];
            known_list(spec, known, sizeof known);
            rc = gr_diag_set(d, GR_ERR_INVALID, "%s: %s: unknown parameter '%s' (known: %s)",
                             where, who, name ? name : "?", known);
        } else {
            rc = parse_one(&spec[idx], c, where, who, &v[idx], d);
        }
    }
    /* only `required` entries must be given; an absent optional string or vector without
     * a default arrives as NULL, and the plugin decides what absence means */
    for (int k = 0; k < n && !rc; k++)
        if (spec[k].required && !v[k].given && !partial)
            rc = gr_diag_set(d, GR_ERR_INVALID, "%s: %s: missing required parameter '%s'",
                             gr_scenario_where(sc, group, where, sizeof where), who,
                             spec[k].name);
    if (rc) {
        gr_params_free(v, n);
        return rc;
    }
    *out = v;
    *nout = n;
    return GR_OK;
}

int gr_params_parse(const gr_param_spec *spec, const config_setting_t *group,
                    const char *skip_key, const gr_scenario *sc, const char *who,
                    gr_value **out, int *nout, gr_diag *d)
{
    return parse_group(spec, group, skip_key, sc, who, 0, out, nout, d);
}

/* values that override others: nothing is required */
int gr_params_parse_partial(const gr_param_spec *spec, const config_setting_t *group,
                            const gr_scenario *sc, const char *who, gr_value **out, int *nout,
                            gr_diag *d)
{
    return parse_group(spec, group, NULL, sc, who, 1, out, nout, d);
}

void gr_params_free(gr_value *v, int n)
{
    for (int k = 0; v && k < n; k++)
        free((void *)v[k].vec);
    free(v);
}

int gr_slot_resolve(gr_slot *slot, gr_kind kind, const config_setting_t *group,
                    const gr_scenario *sc, gr_registry *reg, const gr_params *ctx, gr_diag *d)
{
    memset(slot, 0, sizeof *slot);
    char where[600], who[256];
    gr_scenario_where(sc, group, where, sizeof where);
    const char *law;
    if (!config_setting_is_group(group) || !config_setting_lookup_string(group, "law", &law))
        return gr_diag_set(d, GR_ERR_INVALID, "%s: %s: expected a group with law = \"NAME\"",
                           where, gr_kind_name(kind));
    slot->desc = gr_registry_find(reg, kind, law, &slot->file);
    if (!slot->desc)
        return gr_diag_set(d, GR_ERR_INVALID, "%s: unknown %s plugin '%s' (available: %s)",
                           where, gr_kind_name(kind), law, gr_registry_names(reg, kind));
    snprintf(who, sizeof who, "%s '%s'", gr_kind_name(kind), law);
    int rc = gr_params_parse(slot->desc->params, group, "law,name,material,contact", sc, who,
                             &slot->values, &slot->nvalues, d);
    if (rc)
        return rc;
    gr_params p = *ctx;
    p.spec = slot->desc->params;
    p.v = slot->values;
    p.n = slot->nvalues;
    p.where = where;
    d->status = 0;
    d->msg[0] = 0;
    rc = slot->desc->create(&p, &slot->self, d);
    if (rc) {
        if (!d->msg[0])
            gr_diag_set(d, GR_ERR_PLUGIN, "%s: %s: create failed (code %d)", where, who, rc);
        gr_params_free(slot->values, slot->nvalues);
        slot->values = NULL;
        slot->desc = NULL;
        return rc ? rc : GR_ERR_PLUGIN;
    }
    return GR_OK;
}

void gr_slot_release(gr_slot *slot)
{
    if (slot->desc && slot->self)
        slot->desc->destroy(slot->self);
    gr_params_free(slot->values, slot->nvalues);
    memset(slot, 0, sizeof *slot);
}

static const char *slot_key[GR_SLOTS] = {"normal", "damping", "tangential", "rolling"};

/* What the core itself provides to every slot. */
#define CORE_PROVIDES (GR_NEED_OMEGA | GR_NEED_VT | GR_NEED_MATERIAL | GR_NEED_INERTIA)

static int check_needs(const gr_chain *ch, const char *who, gr_diag *d)
{
    uint32_t have = 0;   /* in terms of GR_NEED_* bits */
    for (int s = 0; s < GR_SLOTS; s++) {
        const gr_plugin *p = ch->slot[s].desc;
        if (!p)
            continue;
        uint32_t missing = p->needs & ~(have | CORE_PROVIDES);
        if (missing)
            return gr_diag_set(d, GR_ERR_INVALID,
                               "%s: %s '%s' needs %s, which no earlier slot provides", who,
                               slot_key[s], p->name,
                               (missing & GR_NEED_FN) ? "the normal force (fn)"
                               : (missing & GR_NEED_KN) ? "the normal stiffness (kn)"
                                                        : "the tangential force (ft)");
        if (p->provides & GR_PROVIDE_FN)
            have |= GR_NEED_FN;
        if (p->provides & GR_PROVIDE_KN)
            have |= GR_NEED_KN;
        if (p->provides & GR_PROVIDE_FT)
            have |= GR_NEED_FT;
    }
    if (!ch->slot[0].desc)
        return gr_diag_set(d, GR_ERR_INVALID, "%s: no normal law (contact.normal)", who);
    return GR_OK;
}

static double normal_exponent(const gr_slot *normal)
{
    const gr_plugin *p = normal->desc;
    if (!p || !p->extension)
        return 1.5;
    const gr_normal_info *ni = p->extension(normal->self, GR_EXT_NORMAL_INFO);
    return ni ? ni->exponent : 1.5;
}

int gr_chain_build(gr_chain *ch, const config_setting_t *contact, const gr_chain *inherit,
                   const gr_scenario *sc, gr_registry *reg, const gr_params *ctx,
                   const char *who, gr_diag *d)
{
    memset(ch, 0, sizeof *ch);
    char where[600];
    if (contact) {
        int m = config_setting_length(contact);
        for (int k = 0; k < m; k++) {
            const char *name = config_setting_name(config_setting_get_elem(contact, (unsigned)k));
            int ok = 0;
            for (int s = 0; s < GR_SLOTS; s++)
                ok |= name && !strcmp(name, slot_key[s]);
            if (!ok)
                /* not `who`: it already holds the file (and line), where says both */
                return gr_diag_set(d, GR_ERR_INVALID,
                                   "%s: unknown contact slot '%s' (known: normal, damping, "
                                   "tangential, rolling)",
                                   gr_scenario_where(sc, config_setting_get_elem(contact,
                                                     (unsigned)k), where, sizeof where),
                                   name ? name : "?");
        }
    }
    gr_params p = *ctx;
    for (int s = 0; s < GR_SLOTS; s++) {
        const config_setting_t *g = contact ? config_setting_get_member(contact, slot_key[s])
                                            : NULL;
        if (!g) {
            if (inherit)
                ch->slot[s] = inherit->slot[s];   /* shared, not owned */
            continue;
        }
        const char *law = NULL;
        if (config_setting_lookup_string(g, "law", &law) && !strcmp(law, "none"))
            continue;   /* an explicitly empty slot, also over an inherited law; other keys of
                         * the group are ignored so `--set ...law=none` switches a law off */
        if (s == 1)
            p.normal_exponent = normal_exponent(&ch->slot[0]);
        int rc = gr_slot_resolve(&ch->slot[s], (gr_kind)s, g, sc, reg, &p, d);
        if (rc)
            return rc;
    }
    size_t off = 0;
    for (int s = 0; s < GR_SLOTS; s++) {
        const gr_plugin *pl = ch->slot[s].desc;
        if (!pl)
            continue;
        ch->slot[s].state_offset = off;
        off += (gr_plugin_state_bytes(pl, ctx->dim) + 7) & ~(size_t)7;
        ch->needs |= pl->needs;
        ch->provides |= pl->provides;
    }
    ch->state_size = off;
    if (off > GR_MAX_STATE)
        return gr_diag_set(d, GR_ERR_INVALID, "%s: the chain keeps %zu bytes per contact "
                           "(at most %d)", who, off, GR_MAX_STATE);
    return check_needs(ch, who, d);
}

void gr_chain_release(gr_chain *ch, bool owns_all, const gr_chain *inherit)
{
    for (int s = 0; s < GR_SLOTS; s++) {
        if (!owns_all && inherit && ch->slot[s].self == inherit->slot[s].self)
            continue;
        gr_slot_release(&ch->slot[s]);
    }
}
