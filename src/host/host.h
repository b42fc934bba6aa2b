/* The plugin host as the scene layer sees it: parameters parsed against a plugin's spec
 * (so every plugin's values are refused in the same words), slots resolved by (kind, name)
 * from the registry, whole contact chains built and their needs checked. Parameters come as
 * libconfig settings; `file` names their source for "file:line" in messages. */
#ifndef GR_HOST_H
#define GR_HOST_H

#include <libconfig.h>
#include <stdio.h>

#include <granite/granite.h>

#include "engine/chain.h"

/* "file:line" of a setting, or "file (--set)" for one the command line created */
const char *gr_where(const char *file, const config_setting_t *s, char *buf, size_t n);
/* an int, int64 or float setting as a double; 0 when it is none of them */
int gr_setting_number(const config_setting_t *s, double *out);

/* Parses group against spec (desc's, which says what its flags mean; NULL for a spec of
 * this ABI such as a study's) into out (nout entries, one per spec row; defaults filled).
 * skip_key: comma-separated keys the caller consumes itself ("law,name"). partial: values
 * that override others, nothing required. who names the plugin in messages. */
int gr_params_parse(const gr_plugin *desc, const gr_param_spec *spec,
                    const config_setting_t *group, const char *skip_key, const char *file,
                    const char *who, int partial, gr_value **out, int *nout, gr_diag *d);

/* the error for a (kind, name) the registry does not hold: GR_ERR_PLUGIN naming the refused
 * or unreadable files that might have provided it, else GR_ERR_INVALID listing the names
 * of that kind (registry.c) */
int gr_registry_missing(const gr_registry *reg, gr_kind kind, const char *name,
                        const char *where, gr_diag *d);

/* the slot group {law = "..."; params...} resolved and created; kind fixed by the caller */
int gr_slot_resolve(gr_slot *slot, gr_kind kind, const config_setting_t *group,
                    const char *file, const gr_registry *reg, const gr_params *ctx,
                    gr_diag *d);
/* a chain from a contact group; slots it does not set are shared with inherit (may be
 * NULL); who names the chain's owner in messages */
int gr_chain_build(gr_chain *ch, const config_setting_t *contact, const gr_chain *inherit,
                   const char *file, const gr_registry *reg, const gr_params *ctx,
                   const char *who, gr_diag *d);

/* `granite check`: each slot with its plugin, version, file and resolved values */
void gr_chain_describe(const gr_chain *ch, FILE *f, const char *indent);
void gr_slot_describe_values(const gr_slot *sl, FILE *f, const char *indent);

#endif
