/* Plugin loader: the only user of ltdl.h. Scans the search path, validates every
 * descriptor against the ABI, and indexes plugins by (kind, name). */
#include "internal.h"

#include <dirent.h>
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
    if (p->struct_size < offsetof(gr_plugin, extension) + sizeof p->extension)
        return gr_diag_set(d, GR_ERR_PLUGIN, "%s: descriptor struct_size %u is too small",
                           file, p->struct_size);
    const char *name = p->name ? p->name : "(no name)";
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

/* The bundled plugins come from the build tree when this binary runs from it, else from the
 * install prefix: never both, or every bundled plugin would be found twice. */
static const char *bundled_dir(void)
{
    char exe[PATH_MAX];
    ssize_t len = readlink("/proc/self/exe", exe, sizeof exe - 1);
    if (len > 0 && *GR_BUILD_ROOT) {
        exe[len] = 0;
        size_t rl = strlen(GR_BUILD_ROOT);
        if (strncmp(exe, GR_BUILD_ROOT, rl) == 0 && exe[rl] == '/')
            return GR_PLUGIN_BUILD_DIR;
    }
    return GR_PLUGIN_INSTALL_DIR;
}

int gr_registry_open(const char *extra_dirs, gr_registry **out, gr_diag *d)
{
    *out = NULL;
    if (lt_dlinit() != 0)
        return gr_diag_set(d, GR_ERR_PLUGIN, "libltdl failed to start: %s", lt_dlerror());
    gr_registry *reg = calloc(1, sizeof *reg);
    if (!reg)
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
    int rc = scan_list(reg, bundled_dir(), d);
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
