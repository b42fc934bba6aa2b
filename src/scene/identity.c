/* A run's identity and the record its checkpoints carry (checkpoint version 5). The
 * identity says which run this is and what it was made of: a run id drawn when the run is
 * created (or taken from the run it resumes), a canonical hash of the scenario after
 * --set, the generators' seeds, granite's and every plugin's version. The record adds the
 * scenario itself, flattened to "key = value" lines, and the observers' state. On
 * --resume the record is compared before the checkpoint is loaded: another run's
 * checkpoint is refused, and so is a scenario changed since (what changed is listed)
 * unless the caller accepts the changes (gr_run_options.accept_changes). */
#include "scene/scene.h"

#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

/* ---- growing text ------------------------------------------------------------------- */

typedef struct text {
    char *s;
    size_t n, cap;
    bool bad;
} text;

static void add(text *t, const char *fmt, ...)
{
    va_list ap;
    for (int pass = 0; pass < 2 && !t->bad; pass++) {
        va_start(ap, fmt);
        int k = vsnprintf(t->s ? t->s + t->n : NULL, t->s ? t->cap - t->n : 0, fmt, ap);
        va_end(ap);
        if (k < 0) {
            t->bad = true;
            return;
        }
        if (t->s && (size_t)k < t->cap - t->n) {
            t->n += (size_t)k;
            return;
        }
        size_t cap = 2 * (t->cap + (size_t)k + 256);
        char *q = realloc(t->s, cap);
        if (!q) {
            t->bad = true;
            return;
        }
        t->s = q;
        t->cap = cap;
    }
}

/* ---- the scenario as "key = value" lines ----------------------------------------------- */

/* the shortest %g that reads back as x: 0.5774, not 0.57740000000000002 */
static void number(text *t, double x)
{
    char buf[40];
    for (int p = 6; p <= 17; p++) {
        snprintf(buf, sizeof buf, "%.*g", p, x);
        if (strtod(buf, NULL) == x)
            break;
    }
    add(t, "%s", buf);
}

static void flat_value(text *t, const config_setting_t *s)
{
    switch (config_setting_type(s)) {
    case CONFIG_TYPE_INT:
    case CONFIG_TYPE_INT64: add(t, "%lld", config_setting_get_int64(s)); break;
    case CONFIG_TYPE_FLOAT: number(t, config_setting_get_float(s)); break;
    case CONFIG_TYPE_BOOL: add(t, "%s", config_setting_get_bool(s) ? "true" : "false"); break;
    case CONFIG_TYPE_STRING: add(t, "\"%s\"", config_setting_get_string(s)); break;
    default: {   /* an array of scalars */
        add(t, "[");
        for (int k = 0; k < config_setting_length(s); k++) {
            add(t, k ? ", " : "");
            flat_value(t, config_setting_get_elem(s, (unsigned)k));
        }
        add(t, "]");
    }
    }
}

/* list elements by their name where they have one (walls.AB.speed), as --set reads them */
static void flat(text *t, const config_setting_t *s, const char *path)
{
    int type = config_setting_type(s);
    if (type != CONFIG_TYPE_GROUP && type != CONFIG_TYPE_LIST) {
        add(t, "%s = ", path);
        flat_value(t, s);
        add(t, "\n");
        return;
    }
    for (int k = 0; k < config_setting_length(s); k++) {
        const config_setting_t *c = config_setting_get_elem(s, (unsigned)k);
        const char *name = config_setting_name(c), *own = NULL;
        char sub[1024];
        if (type == CONFIG_TYPE_LIST && config_setting_is_group(c))
            config_setting_lookup_string(c, "name", &own);
        if (name)
            snprintf(sub, sizeof sub, "%s%s%s", path, *path ? "." : "", name);
        else if (own)
            snprintf(sub, sizeof sub, "%s.%s", path, own);
        else
            snprintf(sub, sizeof sub, "%s.[%d]", path, k);
        flat(t, c, sub);
    }
}

/* ---- the identity ------------------------------------------------------------------- */

uint64_t gr_scenario_hash(const gr_scenario *sc)
{
    uint64_t h = 1469598103934665603ull;
    gr_sc_hash_setting(&h, config_root_setting(&sc->cfg));
    return h;
}

static uint64_t fresh_id(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    uint64_t h = 1469598103934665603ull, v[3] = {(uint64_t)ts.tv_sec, (uint64_t)ts.tv_nsec,
                                                 (uint64_t)getpid()};
    const unsigned char *c = (const unsigned char *)v;
    for (size_t k = 0; k < sizeof v; k++)
        h = (h ^ c[k]) * 1099511628211ull;
    return h ? h : 1;
}

static void plugin_line(text *t, const char *where, const gr_slot *sl)
{
    if (sl->desc)
        add(t, "plugin %s %s %s %s\n", where, sl->desc->name, sl->desc->version, sl->file);
}

static void describe(gr_run *run, text *t)
{
    add(t, "id %016llx\nscenario_hash %016llx\ngranite %s\n", (unsigned long long)run->run_id,
        (unsigned long long)gr_scenario_hash(run->sc), GRANITE_VERSION);
    for (int k = 0; k < run->src.ngroups; k++)
        if (run->src.seed && run->src.seed[k] >= 0)
            add(t, "seed particles.[%d] %.0f\n", k, run->src.seed[k]);
    const gr_chain *ch = gr_sim_chain(run->sim);
    for (int k = 0; k < GR_SLOTS; k++)
        plugin_line(t, gr_slot_name(k), &ch->slot[k]);
    for (int w = 0; w < run->nwalls; w++) {
        char where[300];
        bool own;
        const gr_chain *wc = gr_sim_wall_chain(run->sim, w, &own);
        snprintf(where, sizeof where, "wall:%s", gr_sim_wall_name(run->sim, w));
        plugin_line(t, where, gr_sim_wall_slot(run->sim, w));
        for (int k = 0; own && k < GR_SLOTS; k++) {
            snprintf(where, sizeof where, "wall:%s:%s", gr_sim_wall_name(run->sim, w),
                     gr_slot_name(k));
            plugin_line(t, where, &wc->slot[k]);
        }
    }
}

int gr_run_identity_make(gr_run *run, gr_diag *d)
{
    if (!run->run_id)
        run->run_id = run->opt.run_id ? run->opt.run_id : fresh_id();
    text id = {0}, sc = {0};
    describe(run, &id);
    flat(&sc, config_root_setting(&run->sc->cfg), "");
    add(&id, "%s", "");
    add(&sc, "%s", "");
    if (id.bad || sc.bad) {
        free(id.s);
        free(sc.s);
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
    }
    free(run->identity);
    free(run->flat);
    run->identity = id.s;
    run->flat = sc.s;
    return GR_OK;
}

const char *gr_run_identity(const gr_run *run) { return run->identity ? run->identity : ""; }

const char *gr_run_accepted_changes(const gr_run *run) { return run->accepted; }

/* ---- the record: tagged sections, each a 4-byte tag, a 64-bit length and its bytes ---- */

static void section(text *t, const char *tag, const void *p, size_t n)
{
    uint64_t len = n;
    if (t->bad)
        return;
    if (t->n + 12 + n + 1 > t->cap) {
        size_t cap = 2 * (t->cap + 12 + n + 64);
        char *q = realloc(t->s, cap);
        if (!q) {
            t->bad = true;
            return;
        }
        t->s = q;
        t->cap = cap;
    }
    memcpy(t->s + t->n, tag, 4);
    memcpy(t->s + t->n + 4, &len, 8);
    if (n)
        memcpy(t->s + t->n + 12, p, n);
    t->n += 12 + n;
}

/* the next section of [*p, end): its tag, bytes and length; 0 at the end or when torn */
static int next_section(const unsigned char **p, const unsigned char *end, char tag[5],
                        const unsigned char **data, size_t *n)
{
    uint64_t len;
    if ((size_t)(end - *p) < 12)
        return 0;
    memcpy(tag, *p, 4);
    tag[4] = 0;
    memcpy(&len, *p + 4, 8);
    if (len > (uint64_t)(end - *p - 12))
        return 0;
    *data = *p + 12;
    *n = (size_t)len;
    *p += 12 + len;
    return 1;
}

int gr_run_record_make(gr_run *run, unsigned char **out, size_t *n, gr_diag *d)
{
    text t = {0};
    section(&t, "IDEN", run->identity, strlen(run->identity) + 1);
    section(&t, "SCEN", run->flat, strlen(run->flat) + 1);
    int rc = GR_OK;
    for (int k = 0; !rc && k < run->nobs; k++) {
        const gr_observer *o = run->obs[k].ops;
        if (!o->save)
            continue;
        void *data = NULL;
        size_t len = 0;
        if ((rc = o->save(run->obs[k].self, run, &data, &len, d)))
            break;
        text one = {0};
        add(&one, "%s", o->name);
        section(&t, "OBSN", one.s, one.s ? strlen(one.s) + 1 : 0);
        section(&t, "OBSV", data, len);
        free(one.s);
        free(data);
    }
    if (!rc && t.bad)
        rc = gr_diag_set(d, GR_ERR_NOMEM, "out of memory writing the run record");
    if (rc) {
        free(t.s);
        return rc;
    }
    *out = (unsigned char *)t.s;
    *n = t.n;
    return GR_OK;
}

/* ---- comparing a record with this run --------------------------------------------------- */

/* the value of "key value" line `key` in text (into buf), or NULL */
static const char *line_value(const char *txt, const char *key, char *buf, size_t n)
{
    size_t kl = strlen(key);
    for (const char *p = txt; p && *p; p = strchr(p, '\n') ? strchr(p, '\n') + 1 : NULL)
        if (!strncmp(p, key, kl) && p[kl] == ' ') {
            snprintf(buf, n, "%.*s", (int)strcspn(p + kl + 1, "\n"), p + kl + 1);
            return buf;
        }
    return NULL;
}

/* the line of `a` whose part before sep equals that of line `l` */
static const char *find_key(const char *a, const char *l, size_t klen)
{
    for (const char *p = a; p && *p; p = strchr(p, '\n') ? strchr(p, '\n') + 1 : NULL)
        if (!strncmp(p, l, klen) && (p[klen] == ' ' || p[klen] == '\n' || !p[klen]))
            return p;
    return NULL;
}

static size_t key_len(const char *l, const char *sep)
{
    const char *e = strstr(l, sep), *nl = strchr(l, '\n');
    return e && (!nl || e < nl) ? (size_t)(e - l) : nl ? (size_t)(nl - l) : strlen(l);
}

/* "key: old -> new" for every line of old and new whose value differs (keys up to sep) */
static void diff(text *t, const char *old, const char *now, const char *sep, int *count)
{
    for (const char *p = old; p && *p; p = strchr(p, '\n') ? strchr(p, '\n') + 1 : NULL) {
        size_t k = key_len(p, sep), l = strcspn(p, "\n");
        const char *q = find_key(now, p, k);
        size_t ql = q ? strcspn(q, "\n") : 0;
        if (q && ql == l && !strncmp(p, q, l))
            continue;
        if ((*count)++ < 12) {
            if (q)
                add(t, "%s%.*s -> %.*s", *count > 1 ? "; " : "", (int)l, p,
                    (int)(ql - k - strlen(sep)), q + k + strlen(sep));
            else
                add(t, "%s%.*s (removed)", *count > 1 ? "; " : "", (int)l, p);
        }
    }
    for (const char *q = now; q && *q; q = strchr(q, '\n') ? strchr(q, '\n') + 1 : NULL)
        if (!find_key(old, q, key_len(q, sep)) && (*count)++ < 12)
            add(t, "%s%.*s (added)", *count > 1 ? "; " : "", (int)strcspn(q, "\n"), q);
}

/* what an identity says of the code: "plugin WHERE = NAME VERSION" and "granite = VERSION"
 * lines (not the files: a plugin found in another folder is the same plugin) */
static char *parts(const char *id)
{
    text t = {0};
    for (const char *p = id; p && *p; p = strchr(p, '\n') ? strchr(p, '\n') + 1 : NULL) {
        char where[300], name[200], version[100];
        if (sscanf(p, "plugin %299s %199s %99s", where, name, version) == 3)
            add(&t, "plugin %s = %s %s\n", where, name, version);
        else if (sscanf(p, "granite %99s", version) == 1)
            add(&t, "granite = %s\n", version);
    }
    add(&t, "%s", "");
    return t.s;
}

static int compare(gr_run *run, const char *path, const char *iden, const char *scen,
                   gr_diag *d)
{
    char buf[64];
    unsigned long long id = line_value(iden, "id", buf, sizeof buf) ? strtoull(buf, NULL, 16)
                                                                    : 0;
    if (run->opt.run_id && id != run->opt.run_id)
        return gr_diag_set(d, GR_ERR_INVALID, "%s: the checkpoint belongs to another run (run "
                           "id %016llx, this run is %016llx): copied from another folder, or "
                           "the folder was reused", path, id,
                           (unsigned long long)run->opt.run_id);
    text ch = {0};
    int count = 0;
    char *was = parts(iden), *is = parts(run->identity);
    diff(&ch, scen, run->flat, " = ", &count);
    if (was && is)
        diff(&ch, was, is, " = ", &count);
    free(was);
    free(is);
    if (count > 12)
        add(&ch, "; and %d more", count - 12);
    int rc = GR_OK;
    if (ch.bad)
        rc = gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
    else if (count && !run->opt.accept_changes)
        rc = gr_diag_set(d, GR_ERR_INVALID, "%s: the scenario changed since the checkpoint was "
                         "written: %s (resume with --accept-changes to continue with the changed "
                         "scenario; they are then recorded)", path, ch.s);
    if (!rc && id)
        run->run_id = id;
    if (!rc && count) {
        free(run->accepted);
        run->accepted = ch.s;
        ch.s = NULL;
    }
    free(ch.s);
    return rc;
}

/* gr_ckpt_accept for --resume: the record's identity and scenario against this run's */
int gr_run_record_accept(void *ctx, const unsigned char *rec, size_t n, gr_diag *d)
{
    gr_run *run = ctx;
    const char *path = run->resume_path ? run->resume_path : "checkpoint";
    if (!rec) {
        fprintf(run->log, "granite: warning: %s was written by an older granite and carries no "
                "run identity: the scenario is not compared with the one it was made with\n",
                path);
        return GR_OK;
    }
    const unsigned char *p = rec, *data, *end = rec + n;
    const char *iden = NULL, *scen = NULL;
    char tag[5];
    size_t len;
    while (next_section(&p, end, tag, &data, &len)) {
        bool str = len && data[len - 1] == 0;
        if (!strcmp(tag, "IDEN") && str)
            iden = (const char *)data;
        if (!strcmp(tag, "SCEN") && str)
            scen = (const char *)data;
    }
    if (!iden || !scen)
        return gr_diag_set(d, GR_ERR_INVALID, "%s: not a usable checkpoint: its run record has "
                           "no identity or scenario", path);
    int rc = compare(run, path, iden, scen, d);
    if (!rc && run->accepted)
        fprintf(run->log, "granite: warning: resuming with a changed scenario (accepted): %s\n",
                run->accepted);
    return rc ? rc : gr_run_identity_make(run, d);
}

/* after the state is loaded: each observer's saved state back to it */
int gr_run_record_restore(gr_run *run, const unsigned char *rec, size_t n, gr_diag *d)
{
    if (!rec)   /* a checkpoint without a run record: nothing to give back */
        return GR_OK;
    const unsigned char *p = rec, *data, *end = rec + n;
    const char *name = NULL;
    char tag[5];
    size_t len;
    while (next_section(&p, end, tag, &data, &len)) {
        if (!strcmp(tag, "OBSN"))
            name = len && data[len - 1] == 0 ? (const char *)data : NULL;
        if (strcmp(tag, "OBSV") || !name)
            continue;
        for (int k = 0; k < run->nobs; k++) {
            const gr_observer *o = run->obs[k].ops;
            int rc = o->restore && !strcmp(o->name, name)
                     ? o->restore(run->obs[k].self, run, data, len, d) : GR_OK;
            if (rc)
                return rc;
        }
        name = NULL;
    }
    return GR_OK;
}
