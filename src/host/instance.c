/* One plugin instance outside a simulation, for tools that test a plugin (plugin-check, the
 * conformance harness): parameters parsed as a scenario slot's would be. */
#include "host/host.h"
#include "engine/sim.h"

#include <stdlib.h>
#include <string.h>

struct gr_instance {
    const gr_plugin *desc;
    config_t cfg;           /* owns the strings the parsed values point into */
    bool have_cfg;
    char *path;
    gr_value *values;
    int nvalues;
    void *self;
};

void gr_instance_destroy(gr_instance *in)
{
    if (!in)
        return;
    if (in->self && in->desc->destroy)
        in->desc->destroy(in->self);
    gr_values_free(in->values, in->nvalues);
    if (in->have_cfg)
        config_destroy(&in->cfg);
    free(in->path);
    free(in);
}

void *gr_instance_self(const gr_instance *in)
{
    return in ? in->self : NULL;
}

/* The parameters go through the parser a scenario slot goes through, so a refusal here is
 * the refusal a scenario would get. The text is wrapped on its own first line so that line
 * numbers in messages are those of params. */
static int instance_parse(gr_instance *in, const char *params, const char *path, char *where,
                          size_t nwhere, gr_diag *d)
{
    const char *body = params ? params : "";
    size_t len = strlen(body) + 32;
    char *text = malloc(len);
    if (!text)
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
    snprintf(text, len, "params = { %s\n};\n", body);
    config_init(&in->cfg);
    in->have_cfg = true;
    in->path = strdup(path);
    int ok = in->path && config_read_string(&in->cfg, text);
    free(text);
    if (!in->path)
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
    if (!ok)
        return gr_diag_set(d, GR_ERR_INVALID, "%s:%d: syntax error: %s", path,
                           config_error_line(&in->cfg), config_error_text(&in->cfg));
    const config_setting_t *g = config_lookup(&in->cfg, "params");
    char who[256];
    snprintf(who, sizeof who, "%s '%s'", gr_kind_name(in->desc->kind), in->desc->name);
    gr_where(in->path, g, where, nwhere);
    return gr_params_parse(in->desc, in->desc->params, g, NULL, in->path, who, 0, &in->values,
                           &in->nvalues, d);
}

int gr_plugin_instantiate(const gr_plugin *desc, const char *params, const gr_params *ctx,
                          gr_instance **out, gr_diag *d)
{
    *out = NULL;
    gr_instance *in = calloc(1, sizeof *in);
    if (!in)
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
    in->desc = desc;
    gr_params p = {.dim = 3, .normal_exponent = 1.5};
    if (ctx)
        p = *ctx;
    char where[600];
    int rc = instance_parse(in, params, p.where ? p.where : "<parameters>", where,
                            sizeof where, d);
    if (!rc) {
        p.spec = desc->params;
        p.v = in->values;
        p.n = in->nvalues;
        p.where = where;
        d->status = 0;
        d->msg[0] = 0;
        rc = desc->create(&p, &in->self, d);
        if (rc && !d->msg[0])
            gr_diag_set(d, GR_ERR_PLUGIN, "%s: %s '%s': create failed (code %d)", where,
                        gr_kind_name(desc->kind), desc->name, rc);
        if (rc)
            in->self = NULL;   /* a failed create owns nothing we may destroy */
    }
    if (rc) {
        gr_instance_destroy(in);
        return rc;
    }
    *out = in;
    return GR_OK;
}
