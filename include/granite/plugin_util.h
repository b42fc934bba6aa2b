/* granite plugin helpers: the boilerplate every plugin repeats, so that a law's file is
 * mostly its physics. Header-only (static inline functions and macros) on top of plugin.h
 * and the C library: a plugin that uses it still links against nothing of granite.
 *
 *   GR_PLUGIN_EXPORT(&a, &b);           gr_plugin_query over a list of descriptors
 *   GR_PLUGIN_INIT(kind, name, version, summary)   the head of a descriptor's initialiser
 *   GR_NO_BOUNDS                        min, max of a spec entry that has no bounds
 *   gr_params_refuse(p, d, status, ...) a create() refusal that starts with p->where
 *   gr_params_copy(p, size, self, d)    self = a plain copy of the parameter values
 *   gr_self_free                        destroy for a self that is one malloc'd block
 *   gr_pair_table_create / _free        a value per material pair (Hertz's E*, Mindlin's G*)
 *
 * A law built from them reads like this:
 *
 *     enum { P_KN };
 *     static const gr_param_spec spec[] = {
 *         {"k_n", GR_PARAM_DOUBLE, "N/m", 1e5, NULL, 0.0, GR_UNBOUNDED, "stiffness", 0},
 *         {NULL, 0, NULL, 0.0, NULL, 0.0, 0.0, NULL, 0}
 *     };
 *     typedef struct linear { double k; } linear;     // the spec's values, in its order
 *
 *     static int create(const gr_params *p, void **self, gr_diag *d)
 *     {
 *         return gr_params_copy(p, sizeof(linear), self, d);
 *     }
 *     static int compute(void *self, gr_contact_batch *b, gr_diag *d) { ... }
 *
 *     static const gr_plugin plugin = {
 *         GR_PLUGIN_INIT(GR_KIND_NORMAL, "linear", "1.0", "F = k_n delta"),
 *         .params = spec, .provides = GR_PROVIDE_FN | GR_PROVIDE_KN,
 *         .create = create, .destroy = gr_self_free, .compute = compute,
 *     };
 *     GR_PLUGIN_EXPORT(&plugin);
 */
#ifndef GRANITE_PLUGIN_UTIL_H
#define GRANITE_PLUGIN_UTIL_H

#include <granite/plugin.h>

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

#ifdef __cplusplus
extern "C" {
#endif

#if defined(__GNUC__)
#define GR_PRINTF_LIKE(fmt, args) __attribute__((format(printf, fmt, args)))
#else
#define GR_PRINTF_LIKE(fmt, args)
#endif

/* GR_SIMD_CLONES before a function with a batch loop that vectorises: GCC compiles it
 * for AVX-512, AVX2 and the baseline, and the loader picks the widest the CPU has (an
 * ifunc), so a generic x86-64 build runs the loop 8 or 4 doubles at a time where it can.
 * The operations per element are the same in every copy (no FMA: ISO C mode does not
 * contract a * b + c; sqrt and division are exact), so the bits do not depend on the CPU.
 * Empty elsewhere (other compilers and CPUs, or a build already for AVX2). The function
 * cannot be inlined into its callers: put it on a loop's function, not in one. */
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__ELF__) && \
    !defined(__AVX2__) && !defined(GR_NO_SIMD_CLONES)
#define GR_SIMD_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define GR_SIMD_CLONES
#endif

/* ---- descriptors ----------------------------------------------------------------------- */

/* Defines the file's one export, gr_plugin_query, over the descriptors listed (pointers,
 * in index order): GR_PLUGIN_EXPORT(&wall_plugin, &belt_plugin);
 * It ends with a declaration of the function so that the line takes a semicolon. */
#define GR_PLUGIN_EXPORT(...)                                                              \
    static const gr_plugin *const gr_plugin_list_[] = {__VA_ARGS__};                       \
    GR_EXPORT const gr_plugin *gr_plugin_query(uint32_t index)                             \
    {                                                                                      \
        const size_t n = sizeof gr_plugin_list_ / sizeof gr_plugin_list_[0];               \
        return index < n ? gr_plugin_list_[index] : NULL;                                  \
    }                                                                                      \
    GR_EXPORT const gr_plugin *gr_plugin_query(uint32_t index)

/* The head of a descriptor: this header's ABI version and size, then kind and the three
 * strings. The rest follows as designated initialisers; what is left out is 0 or NULL,
 * which the ABI always reads as "none". */
#define GR_PLUGIN_INIT(kind_, name_, version_, summary_)                                   \
    GR_PLUGIN_HEADER, .kind = (kind_), .name = (name_), .version = (version_),             \
    .summary = (summary_)

/* min, max of a spec entry without bounds (strings, booleans, coordinates) */
#define GR_NO_BOUNDS -GR_UNBOUNDED, GR_UNBOUNDED

/* ---- messages -------------------------------------------------------------------------- */

/* Writes "<where>: <message>" into d, or only the message when p has no where, and returns
 * status: every refusal from create() then names the scenario line the same way. */
static inline int gr_params_refuse(const gr_params *p, gr_diag *d, int status,
                                   const char *fmt, ...) GR_PRINTF_LIKE(4, 5);
static inline int gr_params_refuse(const gr_params *p, gr_diag *d, int status,
                                   const char *fmt, ...)
{
    char what[GR_DIAG_MSG];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(what, sizeof what, fmt, ap);
    va_end(ap);
    const char *w = p && p->where ? p->where : "";
    return gr_diag_set(d, status, "%s%s%s", w, *w ? ": " : "", what);
}

/* ---- a self that is the parameter values ----------------------------------------------- */

/* Makes *self a zeroed malloc'd block of size bytes whose first doubles are the values
 * v[0].num, v[1].num, ... in spec order (numbers, integers, booleans as 0/1; 0 for strings
 * and vectors). A law whose self is a struct of doubles that follows its spec (further
 * doubles, zeroed, are create's to fill) then needs no allocation code of its own; its
 * destroy is gr_self_free. */
static inline int gr_params_copy(const gr_params *p, size_t size, void **self, gr_diag *d)
{
    int entries = 0;
    while (p->spec && p->spec[entries].name)
        entries++;
    if (p->n < entries)   /* the core always passes the whole table: a caller's bug */
        return gr_params_refuse(p, d, GR_ERR_PLUGIN, "expected %d parameter values, got %d",
                                entries, p->n);
    double *v = (double *)calloc(1, size > 0 ? size : 1);
    if (!v)
        return gr_params_refuse(p, d, GR_ERR_NOMEM, "out of memory");
    for (size_t k = 0; k < size / sizeof *v && k < (size_t)p->n; k++)
        v[k] = p->v[k].num;
    *self = v;
    return GR_OK;
}

/* destroy for any self that is a single malloc'd block, gr_params_copy's included */
static inline void gr_self_free(void *self)
{
    free(self);
}

/* ---- material pair tables -------------------------------------------------------------- */

/* A value per pair of materials, looked up per contact with the batch's material ids:
 * v[mi * n + mj]. v is NULL when the plugin made no table. */
typedef struct gr_pair_table {
    int n;
    double *v;
} gr_pair_table;

/* A material's share c(E, nu) of a pair value num / (c_i + c_j): for Hertz's E*,
 * c = (1 - nu^2) / E with num = 1. */
typedef double (*gr_compliance_fn)(double young, double poisson);

/* (E, nu) of material m: the table's, or the parameters k_young / k_poisson wherever the
 * scenario gave them (one override for every material, for A/B runs); refused unless
 * E > 0 and -1 < nu <= 0.5. who ("normal 'hertz'") starts each message after the where. */
static inline int gr_pair_material(const gr_params *p, const char *who, int k_young,
                                   int k_poisson, int m, double *e, double *nu, gr_diag *d)
{
    const gr_value *v = p->v;
    const gr_material *mat = m < p->n_materials ? &p->materials[m] : NULL;
    const char *name = mat && mat->name ? mat->name : "?";
    *e = v[k_young].given ? v[k_young].num : mat->young;
    *nu = v[k_poisson].given ? v[k_poisson].num : mat->poisson;
    if (!(*e > 0.0))
        return gr_params_refuse(p, d, GR_ERR_INVALID, "%s: material '%s' has %s = %g "
                                "(must be > 0)", who, name, p->spec[k_young].name, *e);
    if (!(*nu > -1.0 && *nu <= 0.5))
        return gr_params_refuse(p, d, GR_ERR_INVALID, "%s: material '%s' has %s = %g "
                                "(must be in (-1, 0.5])", who, name,
                                p->spec[k_poisson].name, *nu);
    return GR_OK;
}

/* The overrides themselves, when given, and materials to apply them to. */
static inline int gr_pair_check(const gr_params *p, const char *who, int k_young,
                                int k_poisson, gr_diag *d)
{
    const gr_value *e = &p->v[k_young], *nu = &p->v[k_poisson];
    const char *se = p->spec[k_young].name, *snu = p->spec[k_poisson].name;
    if (p->n_materials < 1 && !(e->given && nu->given))
        return gr_params_refuse(p, d, GR_ERR_INVALID, "%s: no materials defined (give "
                                "materials, or both '%s' and '%s')", who, se, snu);
    if (e->given && !(e->num > 0.0))
        return gr_params_refuse(p, d, GR_ERR_INVALID, "%s: '%s' = %g (must be > 0)", who, se,
                                e->num);
    if (nu->given && !(nu->num > -1.0 && nu->num <= 0.5))
        return gr_params_refuse(p, d, GR_ERR_INVALID, "%s: '%s' = %g (must be in (-1, 0.5])",
                                who, snu, nu->num);
    return GR_OK;
}

/* Fills t with v[a * n + b] = num / (c(a) + c(b)) over the scene's n materials (n = 1 when
 * the scene has none and both overrides are given), c = compliance(E, nu) as
 * gr_pair_material resolves them. On failure t holds no table and d says why. */
static inline int gr_pair_table_create(gr_pair_table *t, const gr_params *p, const char *who,
                                       int k_young, int k_poisson, gr_compliance_fn compliance,
                                       double num, gr_diag *d)
{
    t->n = 0;
    t->v = NULL;
    int rc = gr_pair_check(p, who, k_young, k_poisson, d);
    if (rc != GR_OK)
        return rc;
    int n = p->n_materials > 0 ? p->n_materials : 1;
    double *c = (double *)malloc((size_t)n * sizeof *c);   /* casts: also C++ */
    double *v = (double *)malloc((size_t)n * (size_t)n * sizeof *v);
    if (!c || !v)
        rc = gr_diag_set(d, GR_ERR_NOMEM, "%s: out of memory", who);
    for (int m = 0; rc == GR_OK && m < n; m++) {
        double e, nu;
        rc = gr_pair_material(p, who, k_young, k_poisson, m, &e, &nu, d);
        if (rc == GR_OK)
            c[m] = compliance(e, nu);
    }
    for (int a = 0; rc == GR_OK && a < n; a++)
        for (int b = 0; b < n; b++)
            v[a * n + b] = num / (c[a] + c[b]);
    free(c);
    if (rc != GR_OK) {
        free(v);
        return rc;
    }
    t->n = n;
    t->v = v;
    return GR_OK;
}

/* Frees the table (not t itself, which usually lives inside a plugin's self). */
static inline void gr_pair_table_free(gr_pair_table *t)
{
    if (t) {
        free(t->v);
        t->v = NULL;
        t->n = 0;
    }
}

#ifdef __cplusplus
}
#endif
#endif
