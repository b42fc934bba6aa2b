/* Slots and chains: a scenario's contact group resolved into plugin instances, the order
 * normal -> damping -> tangential -> rolling, each slot's history placed in the contact's
 * record, and every slot's needs checked against what the engine or an earlier slot
 * provides. */
#include "host/host.h"
#include "engine/sim.h"

#include <stdlib.h>
#include <string.h>

int gr_slot_resolve(gr_slot *slot, gr_kind kind, const config_setting_t *group,
                    const char *file, const gr_registry *reg, const gr_params *ctx,
                    gr_diag *d)
{
    memset(slot, 0, sizeof *slot);
    char where[600], who[256];
    gr_where(file, group, where, sizeof where);
    const char *law;
    if (!config_setting_is_group(group) || !config_setting_lookup_string(group, "law", &law))
        return gr_diag_set(d, GR_ERR_INVALID, "%s: %s: expected a group with law = \"NAME\"",
                           where, gr_kind_name(kind));
    slot->desc = gr_registry_find(reg, kind, law, &slot->file);
    if (!slot->desc)
        return gr_registry_missing(reg, kind, law, where, d);
    snprintf(who, sizeof who, "%s '%s'", gr_kind_name(kind), law);
    int rc = gr_params_parse(slot->desc, slot->desc->params, group, "law,name,material,contact", file, who,
                             0, &slot->values, &slot->nvalues, d);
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
        gr_values_free(slot->values, slot->nvalues);
        slot->values = NULL;
        slot->desc = NULL;
        return rc ? rc : GR_ERR_PLUGIN;
    }
    return GR_OK;
}

/* What the engine itself provides to every slot. */
#define CORE_PROVIDES (GR_NEED_OMEGA | GR_NEED_VT | GR_NEED_MATERIAL | GR_NEED_INERTIA | \
                       GR_NEED_CONTACTS)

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
                               gr_slot_name(s), p->name,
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

/* what the slot's instance reads: the descriptor's needs, narrowed by GR_EXT_NEEDS */
static uint32_t slot_needs(const gr_slot *sl)
{
    const gr_plugin *p = sl->desc;
    const uint32_t *own = p->extension ? p->extension(sl->self, GR_EXT_NEEDS) : NULL;
    return own ? p->needs & *own : p->needs;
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
                   const char *file, const gr_registry *reg, const gr_params *ctx,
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
                ok |= name && !strcmp(name, gr_slot_name(s));
            if (!ok)
                /* not `who`: it already holds the file (and line), where says both */
                return gr_diag_set(d, GR_ERR_INVALID,
                                   "%s: unknown contact slot '%s' (known: normal, damping, "
                                   "tangential, rolling)",
                                   gr_where(file, config_setting_get_elem(contact, (unsigned)k),
                                            where, sizeof where),
                                   name ? name : "?");
        }
    }
    gr_params p = *ctx;
    for (int s = 0; s < GR_SLOTS; s++) {
        const config_setting_t *g = contact ? config_setting_get_member(contact, gr_slot_name(s))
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
        if (s >= 1)   /* damping and later slots see the normal law's exponent */
            p.normal_exponent = normal_exponent(&ch->slot[0]);
        int rc = gr_slot_resolve(&ch->slot[s], (gr_kind)s, g, file, reg, &p, d);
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
        ch->needs |= slot_needs(&ch->slot[s]);
        ch->provides |= pl->provides;
    }
    ch->state_size = off;
    if (off > GR_MAX_STATE)
        return gr_diag_set(d, GR_ERR_INVALID, "%s: the chain keeps %zu bytes per contact "
                           "(at most %d)", who, off, GR_MAX_STATE);
    return check_needs(ch, who, d);
}


/* the resolved value of every parameter of a slot, marking defaults */
void gr_slot_describe_values(const gr_slot *sl, FILE *f, const char *indent)
{
    for (int k = 0; k < sl->nvalues; k++) {
        const gr_param_spec *ps = &sl->desc->params[k];
        fprintf(f, "%s    %s = ", indent, ps->name);
        const gr_value *v = &sl->values[k];
        if (ps->type == GR_PARAM_STRING) {
            fprintf(f, "\"%s\"", v->str ? v->str : "");
        } else if (ps->type == GR_PARAM_VECTOR) {
            fprintf(f, "[");
            for (int q = 0; q < v->vec_len; q++)
                fprintf(f, "%s%g", q ? ", " : "", v->vec[q]);
            fprintf(f, "]");
        } else if (ps->type == GR_PARAM_BOOL) {
            fprintf(f, "%s", v->num ? "true" : "false");
        } else if (!v->given && ps->def_str) {   /* a default that stands for another value */
            fprintf(f, "%s (default)\n", ps->def_str);
            continue;
        } else {
            fprintf(f, "%g", v->num);
        }
        fprintf(f, " %s%s\n", ps->unit ? ps->unit : "", sl->values[k].given ? "" : " (default)");
    }
}

void gr_chain_describe(const gr_chain *ch, FILE *f, const char *indent)
{
    for (int s = 0; s < GR_SLOTS; s++) {
        const gr_slot *sl = &ch->slot[s];
        if (!sl->desc) {
            fprintf(f, "%s%-10s (none)\n", indent, gr_slot_name(s));
            continue;
        }
        fprintf(f, "%s%-10s %s %s  %s\n", indent, gr_slot_name(s), sl->desc->name,
                sl->desc->version, sl->file);
        gr_slot_describe_values(sl, f, indent);
    }
    fprintf(f, "%shistory    %zu bytes per contact\n", indent, ch->state_size);
}
