/* Plugin loader: the only user of ltdl.h. Scans the search path, validates every
 * descriptor against the ABI, and indexes plugins by (kind, name). */
#define _GNU_SOURCE   /* dladdr: where libgranite itself lives, for a relocated install */
#include "internal.h"

#include <dirent.h>
#include <dlfcn.h>
#include <errno.h>
#include <limits.h>
#include <ltdl.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#ifndef GR_PLUGIN_BUILD_DIR
#define GR_PLUGIN_BUILD_DIR ""
#endif
#ifndef GR_PLUGIN_INSTALL_DIR
#define GR_PLUGIN_INSTALL_DIR ""
#endif
#ifndef GR_BUILD_ROOT
#define GR_BUILD_ROOT ""
#endif
/* the install's plugin folder relative to its libdir and bindir, worked out at configure
 * time, so that an install copied or installed into another prefix finds its own plugins */
#ifndef GR_PLUGIN_REL_LIBDIR
#define GR_PLUGIN_REL_LIBDIR ""
#endif
#ifndef GR_PLUGIN_REL_BINDIR
#define GR_PLUGIN_REL_BINDIR ""
#endif

typedef struct entry {
    const gr_plugin *desc;
    char *file;
} entry;

struct gr_registry {
    entry *e;
    size_t n, cap;
    lt_dlhandle *handles;
    size_t nh, caph;
    char names[2048];
};

static const char *kind_names[GR_KIND_COUNT] = {"normal", "damping", "tangential", "rolling",
                                                "boundary"};

const char *gr_kind_name(gr_kind kind)
{
    return (unsigned)kind < GR_KIND_COUNT ? kind_names[kind] : "?";
}

int gr_kind_parse(const char *s, gr_kind *out)
{
    for (int k = 0; k < GR_KIND_COUNT; k++)
        if (strcmp(s, kind_names[k]) == 0) {
            *out = (gr_kind)k;
            return GR_OK;
        }
    return GR_ERR_INVALID;
}

static int check_desc(const gr_plugin *p, const char *file, gr_diag *d)
{
    if (p->abi_major != GR_ABI_MAJOR)
        return gr_diag_set(d, GR_ERR_PLUGIN,
                           "%s: plugin built for ABI %u.%u, this granite has ABI %d.%d "
                           "(another major version: rebuild the plugin)",
                           file, p->abi_major, p->abi_minor, GR_ABI_MAJOR, GR_ABI_MINOR);
    if (p->abi_minor > GR_ABI_MINOR)
        return gr_diag_set(d, GR_ERR_PLUGIN,
                           "%s: plugin built for ABI %u.%u, newer than this granite's ABI %d.%d "
                           "(upgrade granite)",
                           file, p->abi_major, p->abi_minor, GR_ABI_MAJOR, GR_ABI_MINOR);
    /* an older minor may have a shorter descriptor; all fields of 1.0 are required */
    size_t need = offsetof(gr_plugin, extension) + sizeof p->extension;
    if (p->struct_size < need)
        return gr_diag_set(d, GR_ERR_PLUGIN,
                           "%s: descriptor struct_size %u is too small (ABI %u.%u needs at "
                           "least %zu bytes)", file, p->struct_size, p->abi_major, p->abi_minor,
                           need);
    const char *name = p->name ? p->name : "(no name)";
    if (gr_plugin_state_bytes(p, 2) > p->state_size)
        return gr_diag_set(d, GR_ERR_PLUGIN, "%s: plugin '%s': state_size_2d %zu is larger "
                           "than state_size %zu", file, name, p->state_size_2d, p->state_size);
    if ((unsigned)p->kind >= GR_KIND_COUNT)
        return gr_diag_set(d, GR_ERR_PLUGIN, "%s: plugin '%s' has unknown kind %d", file, name,
                           (int)p->kind);
    const char *missing = !p->name ? "name" : !p->version ? "version" : !p->summary ? "summary"
                        : !p->create ? "create" : !p->destroy ? "destroy"
                        : (!p->compute && p->kind != GR_KIND_BOUNDARY) ? "compute"
                        : (p->kind == GR_KIND_BOUNDARY && !p->extension) ? "extension" : NULL;
    if (missing)
        return gr_diag_set(d, GR_ERR_PLUGIN, "%s: %s plugin '%s': required entry '%s' is NULL",
                           file, gr_kind_name(p->kind), name, missing);
    return GR_OK;
}

static int add_entry(gr_registry *reg, const gr_plugin *p, const char *file, gr_diag *d)
{
    for (size_t k = 0; k < reg->n; k++)
        if (reg->e[k].desc->kind == p->kind && strcmp(reg->e[k].desc->name, p->name) == 0)
            return gr_diag_set(d, GR_ERR_PLUGIN,
                               "two %s plugins are named '%s': %s and %s (remove one from the "
                               "plugin path)",
                               gr_kind_name(p->kind), p->name, reg->e[k].file, file);
    if (reg->n == reg->cap) {
        size_t cap = reg->cap ? 2 * reg->cap : 32;
        entry *e = realloc(reg->e, cap * sizeof *e);
        if (!e)
            return gr_diag_set(d, GR_ERR_NOMEM, "out of memory indexing plugins");
        reg->e = e;
        reg->cap = cap;
    }
    reg->e[reg->n].desc = p;
    reg->e[reg->n].file = strdup(file);
    reg->n++;
    return GR_OK;
}

static int keep_handle(gr_registry *reg, lt_dlhandle h)
{
    if (reg->nh == reg->caph) {
        size_t cap = reg->caph ? 2 * reg->caph : 32;
        lt_dlhandle *hh = realloc(reg->handles, cap * sizeof *hh);
        if (!hh)
            return GR_ERR_NOMEM;
        reg->handles = hh;
        reg->caph = cap;
    }
    reg->handles[reg->nh++] = h;
    return GR_OK;
}

/* Load one shared object and index every descriptor it returns. */
static int load_file(gr_registry *reg, const char *file, gr_diag *d)
{
    for (size_t k = 0; k < reg->n; k++)
        if (strcmp(reg->e[k].file, file) == 0)
            return GR_OK;   /* same file reached through two path entries */
    lt_dlhandle h = lt_dlopen(file);
    if (!h)
        return gr_diag_set(d, GR_ERR_PLUGIN, "%s: cannot load: %s", file, lt_dlerror());
    if (keep_handle(reg, h)) {
        lt_dlclose(h);
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory loading %s", file);
    }
    gr_plugin_query_fn q = (gr_plugin_query_fn)(uintptr_t)lt_dlsym(h, GR_QUERY_SYMBOL);
    if (!q)
        return gr_diag_set(d, GR_ERR_PLUGIN, "%s: not a granite plugin: no '%s' symbol", file,
                           GR_QUERY_SYMBOL);
    for (uint32_t k = 0; k < 1024; k++) {
        const gr_plugin *p = q(k);
        if (!p)
            return k == 0 ? gr_diag_set(d, GR_ERR_PLUGIN, "%s: %s(0) returned no plugin", file,
                                        GR_QUERY_SYMBOL)
                          : GR_OK;
        int rc = check_desc(p, file, d);
        if (!rc)
            rc = add_entry(reg, p, file, d);
        if (rc)
            return rc;
    }
    return GR_OK;
}

static int has_suffix(const char *s, const char *suf)
{
    size_t a = strlen(s), b = strlen(suf);
    return a >= b && strcmp(s + a - b, suf) == 0;
}

static int cmp_str(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

/* Every *.so in dir, in name order so that loading is reproducible. */
static int scan_dir(gr_registry *reg, const char *dir, gr_diag *d)
{
    DIR *dd = opendir(dir);
    if (!dd)
        return GR_OK;   /* a path entry that does not exist is not an error */
    char **names = NULL;
    size_t n = 0, cap = 0;
    int rc = GR_OK;
    for (struct dirent *de; (de = readdir(dd));) {
        if (!has_suffix(de->d_name, ".so"))
            continue;
        if (n == cap) {
            cap = cap ? 2 * cap : 32;
            char **nn = realloc(names, cap * sizeof *nn);
            if (!nn) {
                rc = gr_diag_set(d, GR_ERR_NOMEM, "out of memory scanning %s", dir);
                break;
            }
            names = nn;
        }
        names[n++] = strdup(de->d_name);
    }
    closedir(dd);
    if (names)
        qsort(names, n, sizeof *names, cmp_str);
    for (size_t k = 0; k < n; k++) {
        char path[PATH_MAX], real[PATH_MAX];
        snprintf(path, sizeof path, "%s/%s", dir, names[k]);
        if (!rc && realpath(path, real))
            rc = load_file(reg, real, d);
        free(names[k]);
    }
    free(names);
    return rc;
}

static int scan_list(gr_registry *reg, const char *list, gr_diag *d)
{
    if (!list || !*list)
        return GR_OK;
    char *copy = strdup(list), *save = NULL;
    int rc = GR_OK;
    for (char *tok = strtok_r(copy, ":", &save); tok && !rc; tok = strtok_r(NULL, ":", &save))
        rc = scan_dir(reg, tok, d);
    free(copy);
    return rc;
}

static int is_dir(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 && S_ISDIR(st.st_mode);
}

/* rel joined to the folder of file, into out; 0 when that folder does not exist */
static int sibling_dir(const char *file, const char *rel, char *out, size_t n)
{
    const char *slash = strrchr(file, '/');
    if (!*rel || !slash)
        return 0;
    int w = snprintf(out, n, "%.*s/%s", (int)(slash - file), file, rel);
    return w > 0 && (size_t)w < n && is_dir(out);
}

/* The bundled plugins come from the build tree when this binary runs from it, else from the
 * install the running code belongs to: beside libgranite (which also serves embedders),
 * beside the executable, and last the prefix compiled in. Only one of these, or every
 * bundled plugin would be found twice. */
static const char *bundled_dir(char *buf, size_t n)
{
    char exe[PATH_MAX];
    ssize_t len = readlink("/proc/self/exe", exe, sizeof exe - 1);
    if (len > 0) {
        exe[len] = 0;
        size_t rl = strlen(GR_BUILD_ROOT);
        if (rl && strncmp(exe, GR_BUILD_ROOT, rl) == 0 && exe[rl] == '/')
            return GR_PLUGIN_BUILD_DIR;
    }
    Dl_info info;
    char lib[PATH_MAX];
    if (dladdr((void *)(uintptr_t)gr_registry_open, &info) && info.dli_fname &&
        realpath(info.dli_fname, lib) && sibling_dir(lib, GR_PLUGIN_REL_LIBDIR, buf, n))
        return buf;
    if (len > 0 && sibling_dir(exe, GR_PLUGIN_REL_BINDIR, buf, n))
        return buf;
    return GR_PLUGIN_INSTALL_DIR;
}

#ifdef GR_BUILTIN_PLUGINS
struct gr_builtin {
    gr_plugin_query_fn q;
    const char *file;
};
extern const struct gr_builtin gr_builtin_table[];

/* the bundled plugins compiled in: validated and indexed like loaded ones */
static int load_builtin(gr_registry *reg, gr_diag *d)
{
    for (const struct gr_builtin *b = gr_builtin_table; b->q; b++)
        for (uint32_t k = 0; k < 1024; k++) {
            const gr_plugin *p = b->q(k);
            if (!p)
                break;
            int rc = check_desc(p, b->file, d);
            if (!rc)
                rc = add_entry(reg, p, b->file, d);
            if (rc)
                return rc;
        }
    return GR_OK;
}
#endif

int gr_registry_open(const char *extra_dirs, gr_registry **out, gr_diag *d)
{
    *out = NULL;
    if (lt_dlinit() != 0)
        return gr_diag_set(d, GR_ERR_PLUGIN, "libltdl failed to start: %s", lt_dlerror());
    gr_registry *reg = calloc(1, sizeof *reg);
    if (!reg)
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
    char dir[PATH_MAX];
#ifdef GR_BUILTIN_PLUGINS
    int rc = load_builtin(reg, d);
    (void)bundled_dir;   /* the bundled folder would hold the same plugins a second time */
    (void)dir;
#else
    int rc = scan_list(reg, bundled_dir(dir, sizeof dir), d);
#endif
    if (!rc)
        rc = scan_list(reg, getenv("GRANITE_PLUGIN_PATH"), d);
    if (!rc)
        rc = scan_list(reg, getenv("LTDL_LIBRARY_PATH"), d);
    if (!rc)
        rc = scan_list(reg, extra_dirs, d);
    if (rc) {
        gr_registry_close(reg);
        return rc;
    }
    *out = reg;
    return GR_OK;
}

void gr_registry_close(gr_registry *reg)
{
    if (!reg)
        return;
    for (size_t k = 0; k < reg->n; k++)
        free(reg->e[k].file);
    free(reg->e);
    for (size_t k = 0; k < reg->nh; k++)
        lt_dlclose(reg->handles[k]);
    free(reg->handles);
    free(reg);
    lt_dlexit();
}

size_t gr_registry_count(const gr_registry *reg) { return reg->n; }

const gr_plugin *gr_registry_plugin(const gr_registry *reg, size_t k, const char **file)
{
    if (k >= reg->n)
        return NULL;
    if (file)
        *file = reg->e[k].file;
    return reg->e[k].desc;
}

const gr_plugin *gr_registry_find(const gr_registry *reg, gr_kind kind, const char *name,
                                  const char **file)
{
    for (size_t k = 0; k < reg->n; k++)
        if (reg->e[k].desc->kind == kind && strcmp(reg->e[k].desc->name, name) == 0) {
            if (file)
                *file = reg->e[k].file;
            return reg->e[k].desc;
        }
    return NULL;
}

const char *gr_registry_names(gr_registry *reg, gr_kind kind)
{
    size_t len = 0;
    reg->names[0] = 0;
    for (size_t k = 0; k < reg->n; k++) {
        if (reg->e[k].desc->kind != kind)
            continue;
        int w = snprintf(reg->names + len, sizeof reg->names - len, "%s%s", len ? ", " : "",
                         reg->e[k].desc->name);
        if (w < 0 || (size_t)w >= sizeof reg->names - len)
            break;
        len += (size_t)w;
    }
    if (!len)
        snprintf(reg->names, sizeof reg->names, "none installed");
    return reg->names;
}

/* A registry of one file's plugins, through the same validation as a scan; nothing from the
 * search path, so a plugin under test is never shadowed or confused with a bundled one. */
int gr_registry_open_file(const char *file, gr_registry **out, gr_diag *d)
{
    *out = NULL;
    char real[PATH_MAX];
    if (!file || !realpath(file, real))
        return gr_diag_set(d, GR_ERR_IO, "%s: cannot open plugin: %s", file ? file : "(null)",
                           strerror(errno));
    if (lt_dlinit() != 0)
        return gr_diag_set(d, GR_ERR_PLUGIN, "libltdl failed to start: %s", lt_dlerror());
    gr_registry *reg = calloc(1, sizeof *reg);
    if (!reg) {
        lt_dlexit();
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
    }
    int rc = load_file(reg, real, d);
    if (rc) {
        gr_registry_close(reg);
        return rc;
    }
    *out = reg;
    return GR_OK;
}

/* ---- one plugin instance outside a simulation ------------------------------------------ */

struct gr_instance {
    const gr_plugin *desc;
    gr_scenario *sc;        /* owns the strings the parsed values point into */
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
    gr_params_free(in->values, in->nvalues);
    gr_scenario_free(in->sc);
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
    int rc = gr_scenario_load(path, text, NULL, 0, &in->sc, d);
    free(text);
    if (rc)
        return rc;
    const config_setting_t *g = config_lookup(&in->sc->cfg, "params");
    char who[256];
    snprintf(who, sizeof who, "%s '%s'", gr_kind_name(in->desc->kind), in->desc->name);
    gr_scenario_where(in->sc, g, where, nwhere);
    return gr_params_parse(in->desc->params, g, NULL, in->sc, who, &in->values, &in->nvalues,
                           d);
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
