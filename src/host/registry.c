/* Plugin discovery: the only user of ltdl.h, and the one place in the library that reads the
 * environment (GRANITE_PLUGIN_PATH and LTDL_LIBRARY_PATH, the plugin search path). Scans the
 * search path, checks each shared object's ELF headers before loading it (a truncated file
 * mapped by the dynamic loader dies of SIGBUS before any message), validates every
 * descriptor against the ABI, and indexes plugins by (kind, name).
 *
 * Precedence: the first plugin found for a (kind, name) wins, searching the folders in the
 * order extra_dirs, GRANITE_PLUGIN_PATH, LTDL_LIBRARY_PATH, then the bundled plugins, and the
 * files of a folder by name. A later one is shadowed, and `granite plugins` and `granite
 * check` say so. A file that cannot be used (not ELF, truncated, another machine, no query
 * symbol, a refused descriptor) is skipped and kept as a problem: only a scenario that asks
 * for a plugin such a file might have provided fails because of it.
 *
 * After gr_registry_open the registry is read-only: threads may share it. */
#define _GNU_SOURCE   /* dladdr: where libgranite itself lives, for a relocated install */
#include "host/host.h"
#include "engine/sim.h"

#include <dirent.h>
#include <gsl/gsl_errno.h>
#include <pthread.h>
#include <dlfcn.h>
#include <elf.h>
#include <errno.h>
#include <limits.h>
#include <ltdl.h>
#include <stdarg.h>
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
    char *shadows;             /* files whose plugin of this kind and name it hides */
} entry;

/* a file or descriptor that was skipped: why, and what it would have provided when that
 * could be read (kind < 0: unknown) */
typedef struct problem {
    char *msg;
    int kind;
    char *name;
} problem;

struct gr_registry {
    entry *e;
    size_t n, cap;
    problem *pb;
    size_t npb, cappb;
    lt_dlhandle *handles;
    size_t nh, caph;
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

static int grow(void **p, size_t *cap, size_t n, size_t size)
{
    if (n < *cap)
        return GR_OK;
    size_t c = *cap ? 2 * *cap : 32;
    void *q = realloc(*p, c * size);
    if (!q)
        return GR_ERR_NOMEM;
    *p = q;
    *cap = c;
    return GR_OK;
}

/* records why something was skipped; out of memory only loses the record */
static void add_problem(gr_registry *reg, int kind, const char *name, const char *fmt, ...)
{
    if (grow((void **)&reg->pb, &reg->cappb, reg->npb, sizeof *reg->pb))
        return;
    char msg[GR_DIAG_MSG];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    problem *p = &reg->pb[reg->npb++];
    *p = (problem){.msg = strdup(msg), .kind = kind, .name = name ? strdup(name) : NULL};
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

static entry *find_entry(const gr_registry *reg, gr_kind kind, const char *name)
{
    for (size_t k = 0; k < reg->n; k++)
        if (reg->e[k].desc->kind == kind && strcmp(reg->e[k].desc->name, name) == 0)
            return &reg->e[k];
    return NULL;
}

/* the earlier plugin of this kind and name keeps its place; this file is noted as shadowed */
static int note_shadowed(entry *e, const char *file)
{
    size_t had = e->shadows ? strlen(e->shadows) : 0, len = had + strlen(file) + 3;
    char *s = realloc(e->shadows, len);
    if (!s)
        return GR_ERR_NOMEM;
    snprintf(s + had, len - had, "%s%s", had ? ", " : "", file);
    e->shadows = s;
    return GR_OK;
}

static int add_entry(gr_registry *reg, const gr_plugin *p, const char *file)
{
    entry *first = find_entry(reg, p->kind, p->name);
    if (first)
        return note_shadowed(first, file);
    if (grow((void **)&reg->e, &reg->cap, reg->n, sizeof *reg->e))
        return GR_ERR_NOMEM;
    reg->e[reg->n++] = (entry){.desc = p, .file = strdup(file)};
    return reg->e[reg->n - 1].file ? GR_OK : GR_ERR_NOMEM;
}

static int seen_file(const gr_registry *reg, const char *file)
{
    for (size_t k = 0; k < reg->n; k++)
        if (strcmp(reg->e[k].file, file) == 0 ||
            (reg->e[k].shadows && strstr(reg->e[k].shadows, file)))
            return 1;
    for (size_t k = 0; k < reg->npb; k++)
        if (reg->pb[k].msg && !strncmp(reg->pb[k].msg, file, strlen(file)))
            return 1;
    return 0;
}

/* ---- ELF checks before the dynamic loader maps a file ---------------------------------- */

#if defined(__x86_64__)
#define HOST_MACHINE EM_X86_64
#elif defined(__aarch64__)
#define HOST_MACHINE EM_AARCH64
#elif defined(__i386__)
#define HOST_MACHINE EM_386
#endif

#if UINTPTR_MAX > 0xffffffffu
typedef Elf64_Ehdr ehdr_t;
typedef Elf64_Phdr phdr_t;
#define HOST_CLASS ELFCLASS64
#else
typedef Elf32_Ehdr ehdr_t;
typedef Elf32_Phdr phdr_t;
#define HOST_CLASS ELFCLASS32
#endif

/* NULL when the file is an ELF shared object of this machine whose every loadable segment
 * and section table lie inside it; else why not */
static const char *elf_problem(const char *file, char *why, size_t n)
{
    FILE *f = fopen(file, "rb");
    if (!f) {
        snprintf(why, n, "cannot open: %s", strerror(errno));
        return why;
    }
    struct stat st;
    ehdr_t eh;
    memset(&eh, 0, sizeof eh);
    const char *bad = NULL;
    size_t got = fstat(fileno(f), &st) ? 0 : fread(&eh, 1, sizeof eh, f);
    if (got < SELFMAG || memcmp(eh.e_ident, ELFMAG, SELFMAG))
        bad = "not an ELF file";
    else if (got < sizeof eh)
        bad = "truncated: shorter than an ELF header";
    else if (eh.e_ident[EI_CLASS] != HOST_CLASS || eh.e_type != ET_DYN)
        bad = "not a shared object of this machine's word size";
#ifdef HOST_MACHINE
    else if (eh.e_machine != HOST_MACHINE)
        bad = "built for another machine architecture";
#endif
    else if ((uint64_t)eh.e_shoff + (uint64_t)eh.e_shnum * eh.e_shentsize > (uint64_t)st.st_size)
        bad = "truncated: the section table lies past the end of the file";
    for (int k = 0; !bad && k < eh.e_phnum; k++) {
        phdr_t ph;
        if (eh.e_phentsize != sizeof ph ||
            fseek(f, (long)(eh.e_phoff + (uint64_t)k * sizeof ph), SEEK_SET) ||
            fread(&ph, sizeof ph, 1, f) != 1)
            bad = "truncated: the program headers lie past the end of the file";
        else if (ph.p_type == PT_LOAD && (uint64_t)ph.p_offset + ph.p_filesz >
                                             (uint64_t)st.st_size)
            bad = "truncated: a loadable segment lies past the end of the file";
    }
    fclose(f);
    if (!bad)
        return NULL;
    snprintf(why, n, "%s", bad);
    return why;
}

static int keep_handle(gr_registry *reg, lt_dlhandle h)
{
    if (grow((void **)&reg->handles, &reg->caph, reg->nh, sizeof *reg->handles))
        return GR_ERR_NOMEM;
    reg->handles[reg->nh++] = h;
    return GR_OK;
}

/* index every descriptor a query function returns; a refused one is a problem */
static int index_query(gr_registry *reg, gr_plugin_query_fn q, const char *file)
{
    for (uint32_t k = 0; k < 1024; k++) {
        const gr_plugin *p = q(k);
        if (!p) {
            if (k == 0)
                add_problem(reg, -1, NULL, "%s: %s(0) returned no plugin", file,
                            GR_QUERY_SYMBOL);
            return GR_OK;
        }
        gr_diag d = {0};
        if (check_desc(p, file, &d)) {
            /* a descriptor of this major can say what it would have provided */
            bool named = p->abi_major == GR_ABI_MAJOR && p->name &&
                         (unsigned)p->kind < GR_KIND_COUNT;
            add_problem(reg, named ? (int)p->kind : -1, named ? p->name : NULL, "%s", d.msg);
            continue;
        }
        if (add_entry(reg, p, file))
            return GR_ERR_NOMEM;
    }
    return GR_OK;
}

/* libltdl reports any dlopen failure of a file that exists as "file not found" (its last
 * loader's word); the dynamic loader's own message says what is missing (a library, a
 * symbol), so it is asked again for that file */
static void loader_reason(const char *file, const char *lt_why, char *buf, size_t n)
{
    snprintf(buf, n, "%s", lt_why ? lt_why : "unknown reason");
    if (access(file, R_OK) != 0)
        return;
    void *h = dlopen(file, RTLD_LAZY | RTLD_LOCAL);
    const char *why = h ? NULL : dlerror();
    if (h)
        dlclose(h);
    size_t fl = strlen(file);
    if (why && !strncmp(why, file, fl) && !strncmp(why + fl, ": ", 2))
        why += fl + 2;   /* the file is named once, by the caller */
    if (why)
        snprintf(buf, n, "%s", why);
}

/* Load one shared object and index every descriptor it returns; only running out of memory
 * is an error, anything else about the file is a problem and the file is skipped. */
static int load_file(gr_registry *reg, const char *file)
{
    if (seen_file(reg, file))
        return GR_OK;   /* same file reached through two path entries */
    char why[256];
    if (elf_problem(file, why, sizeof why)) {
        add_problem(reg, -1, NULL, "%s: cannot load: %s", file, why);
        return GR_OK;
    }
    lt_dlhandle h = lt_dlopen(file);
    if (!h) {
        loader_reason(file, lt_dlerror(), why, sizeof why);
        add_problem(reg, -1, NULL, "%s: cannot load: %s", file, why);
        return GR_OK;
    }
    if (keep_handle(reg, h)) {
        lt_dlclose(h);
        return GR_ERR_NOMEM;
    }
    gr_plugin_query_fn q = (gr_plugin_query_fn)(uintptr_t)lt_dlsym(h, GR_QUERY_SYMBOL);
    if (!q) {
        add_problem(reg, -1, NULL, "%s: not a granite plugin: no '%s' symbol", file,
                    GR_QUERY_SYMBOL);
        return GR_OK;
    }
    return index_query(reg, q, file);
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

/* every *.so in dir, in name order so that loading (and precedence) is reproducible */
static int scan_dir(gr_registry *reg, const char *dir)
{
    DIR *dd = opendir(dir);
    if (!dd)
        return GR_OK;   /* a path entry that does not exist is not an error */
    char **names = NULL;
    size_t n = 0, cap = 0;
    int rc = GR_OK;
    for (struct dirent *de; !rc && (de = readdir(dd));) {
        if (!has_suffix(de->d_name, ".so"))
            continue;
        if (grow((void **)&names, &cap, n, sizeof *names) || !(names[n] = strdup(de->d_name)))
            rc = GR_ERR_NOMEM;
        else
            n++;
    }
    closedir(dd);
    if (names)
        qsort(names, n, sizeof *names, cmp_str);
    for (size_t k = 0; k < n; k++) {
        char path[PATH_MAX], real[PATH_MAX];
        snprintf(path, sizeof path, "%s/%s", dir, names[k]);
        if (!rc && realpath(path, real))
            rc = load_file(reg, real);
        free(names[k]);
    }
    free(names);
    return rc;
}

static int scan_list(gr_registry *reg, const char *list)
{
    if (!list || !*list)
        return GR_OK;
    char *copy = strdup(list), *save = NULL;
    int rc = copy ? GR_OK : GR_ERR_NOMEM;
    for (char *tok = copy ? strtok_r(copy, ":", &save) : NULL; tok && !rc;
         tok = strtok_r(NULL, ":", &save))
        rc = scan_dir(reg, tok);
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
static bool in_build_tree(const char *path)
{
    size_t rl = strlen(GR_BUILD_ROOT);
    return rl && strncmp(path, GR_BUILD_ROOT, rl) == 0 && path[rl] == '/';
}

static const char *bundled_dir(char *buf, size_t n)
{
    char exe[PATH_MAX];
    ssize_t len = readlink("/proc/self/exe", exe, sizeof exe - 1);
    if (len > 0)
        exe[len] = 0;
    Dl_info info;
    char lib[PATH_MAX];
    bool have_lib = dladdr((void *)(uintptr_t)gr_registry_open, &info) && info.dli_fname &&
                    realpath(info.dli_fname, lib);
    /* the build tree's binaries, and programs using the build tree's library (the Python
     * package from build/python) */
    if ((len > 0 && in_build_tree(exe)) || (have_lib && in_build_tree(lib)))
        return GR_PLUGIN_BUILD_DIR;
    if (have_lib && sibling_dir(lib, GR_PLUGIN_REL_LIBDIR, buf, n))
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
static int load_builtin(gr_registry *reg)
{
    int rc = GR_OK;
    for (const struct gr_builtin *b = gr_builtin_table; b->q && !rc; b++)
        rc = index_query(reg, b->q, b->file);
    return rc;
}
#endif

static int scan_bundled(gr_registry *reg)
{
#ifdef GR_BUILTIN_PLUGINS
    (void)bundled_dir;   /* the bundled folder would hold the same plugins a second time */
    return load_builtin(reg);
#else
    char dir[PATH_MAX];
    return scan_list(reg, bundled_dir(dir, sizeof dir));
#endif
}

/* GSL aborts the process on an error unless told otherwise, and plugins (tsuji's solver)
 * read its status codes instead: the handler goes off once per process, before the first
 * plugin can run, and stays off (an embedding program may set its own afterwards). */
static pthread_once_t gsl_once = PTHREAD_ONCE_INIT;
static void gsl_quiet(void) { gsl_set_error_handler_off(); }

int gr_registry_open(const char *extra_dirs, gr_registry **out, gr_diag *d)
{
    *out = NULL;
    pthread_once(&gsl_once, gsl_quiet);
    if (lt_dlinit() != 0)
        return gr_diag_set(d, GR_ERR_PLUGIN, "libltdl failed to start: %s", lt_dlerror());
    gr_registry *reg = calloc(1, sizeof *reg);
    if (!reg) {
        lt_dlexit();
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
    }
    int rc = scan_list(reg, extra_dirs);
    if (!rc)
        rc = scan_list(reg, getenv("GRANITE_PLUGIN_PATH"));
    if (!rc)
        rc = scan_list(reg, getenv("LTDL_LIBRARY_PATH"));
    if (!rc)
        rc = scan_bundled(reg);
    if (rc) {
        gr_registry_close(reg);
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory indexing plugins");
    }
    *out = reg;
    return GR_OK;
}

void gr_registry_close(gr_registry *reg)
{
    if (!reg)
        return;
    for (size_t k = 0; k < reg->n; k++) {
        free(reg->e[k].file);
        free(reg->e[k].shadows);
    }
    free(reg->e);
    for (size_t k = 0; k < reg->npb; k++) {
        free(reg->pb[k].msg);
        free(reg->pb[k].name);
    }
    free(reg->pb);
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

const char *gr_registry_shadows(const gr_registry *reg, size_t k)
{
    return k < reg->n ? reg->e[k].shadows : NULL;
}

size_t gr_registry_problem_count(const gr_registry *reg) { return reg->npb; }

const char *gr_registry_problem(const gr_registry *reg, size_t k)
{
    return k < reg->npb && reg->pb[k].msg ? reg->pb[k].msg : NULL;
}

const gr_plugin *gr_registry_find(const gr_registry *reg, gr_kind kind, const char *name,
                                  const char **file)
{
    entry *e = find_entry(reg, kind, name);
    if (e && file)
        *file = e->file;
    return e ? e->desc : NULL;
}

const char *gr_registry_names(const gr_registry *reg, gr_kind kind, char *buf, size_t n)
{
    size_t len = 0;
    buf[0] = 0;
    for (size_t k = 0; k < reg->n; k++) {
        if (reg->e[k].desc->kind != kind)
            continue;
        int w = snprintf(buf + len, n - len, "%s%s", len ? ", " : "", reg->e[k].desc->name);
        if (w < 0 || (size_t)w >= n - len)
            break;
        len += (size_t)w;
    }
    if (!len)
        snprintf(buf, n, "none installed");
    return buf;
}

int gr_registry_missing(const gr_registry *reg, gr_kind kind, const char *name,
                        const char *where, gr_diag *d)
{
    for (size_t k = 0; k < reg->npb; k++)   /* a refused descriptor of exactly that name */
        if (reg->pb[k].kind == (int)kind && reg->pb[k].name && !strcmp(reg->pb[k].name, name))
            return gr_diag_set(d, GR_ERR_PLUGIN, "%s: %s plugin '%s' was refused: %s", where,
                               gr_kind_name(kind), name, reg->pb[k].msg);
    char names[1024];
    gr_registry_names(reg, kind, names, sizeof names);
    size_t unknown = 0;
    for (size_t k = 0; k < reg->npb; k++)
        unknown += reg->pb[k].kind < 0;
    if (!unknown)
        return gr_diag_set(d, GR_ERR_INVALID, "%s: unknown %s plugin '%s' (available: %s)",
                           where, gr_kind_name(kind), name, names);
    char files[600] = "";
    for (size_t k = 0, len = 0; k < reg->npb && len < sizeof files; k++)
        if (reg->pb[k].kind < 0)
            len += (size_t)snprintf(files + len, sizeof files - len, "%s%s", len ? "; " : "",
                                    reg->pb[k].msg);
    return gr_diag_set(d, GR_ERR_PLUGIN, "%s: unknown %s plugin '%s' (available: %s); %zu "
                       "file%s on the plugin path could not be used and might have provided "
                       "it: %s", where, gr_kind_name(kind), name, names, unknown,
                       unknown == 1 ? "" : "s", files);
}

/* A registry of one file's plugins, through the same checks as a scan; nothing from the
 * search path, so a plugin under test is never shadowed or confused with a bundled one.
 * Here the file's problems are the answer: any makes it fail. */
int gr_registry_open_file(const char *file, gr_registry **out, gr_diag *d)
{
    *out = NULL;
    pthread_once(&gsl_once, gsl_quiet);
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
    int rc = load_file(reg, real);
    if (rc)
        rc = gr_diag_set(d, GR_ERR_NOMEM, "out of memory loading %s", real);
    else if (reg->npb)
        rc = gr_diag_set(d, GR_ERR_PLUGIN, "%s", reg->pb[0].msg ? reg->pb[0].msg : real);
    if (rc) {
        gr_registry_close(reg);
        return rc;
    }
    *out = reg;
    return GR_OK;
}
