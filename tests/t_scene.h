/* Scenario text built in C, for the analytic verification tests (test_hertz, test_restitution,
 * test_oblique, test_energy, test_neighbor, test_settle): a growing string, float lists for
 * the "points" generator, material tables, and the sphere formulas the closed forms use.
 * Header-only (static inline) so each test stays one translation unit. */
#ifndef GR_TEST_SCENE_H
#define GR_TEST_SCENE_H

#include "support.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct sbuf {
    char *s;
    size_t n, cap;
} sbuf;

static inline void sb_add(sbuf *b, const char *fmt, ...)
{
    va_list ap;
    for (;;) {
        va_start(ap, fmt);
        size_t room = b->cap - b->n;
        int k = vsnprintf(b->s ? b->s + b->n : NULL, b->s ? room : 0, fmt, ap);
        va_end(ap);
        if (b->s && (size_t)k < room) {
            b->n += (size_t)k;
            return;
        }
        b->cap = 2 * (b->cap + (size_t)k + 64);
        b->s = realloc(b->s, b->cap);
        assert_non_null(b->s);
    }
}

/* "key = [a, b, ...]; " with %e, which always writes a float: libconfig refuses arrays that
 * mix ints and floats, and %.17e round-trips a double exactly */
static inline void sb_list(sbuf *b, const char *key, const double *v, size_t n)
{
    sb_add(b, "%s = [", key);
    for (size_t k = 0; k < n; k++)
        sb_add(b, "%s%.17e", k ? ", " : "", v[k]);
    sb_add(b, "]; ");
}

/* the origin and the unit "up" vector (z in 3D, y in 2D) as scenario lists */
static inline const char *t_origin(int dim)
{
    return dim == 3 ? "[0.0, 0.0, 0.0]" : "[0.0, 0.0]";
}

static inline const char *t_up(int dim)
{
    return dim == 3 ? "[0.0, 0.0, 1.0]" : "[0.0, 1.0]";
}

typedef struct t_material {
    const char *name;
    double rho, E, nu;
} t_material;

static inline void sb_materials(sbuf *b, const t_material *m, int n)
{
    sb_add(b, "materials = (");
    for (int k = 0; k < n; k++)
        sb_add(b, "%s{ name = \"%s\"; density = %.17e; E = %.17e; nu = %.17e; }", k ? ", " : "",
               m[k].name, m[k].rho, m[k].E, m[k].nu);
    sb_add(b, ");\n");
}

/* particles are spheres in 2D and 3D alike */
static inline double t_mass(const t_material *m, double r)
{
    return 4.0 / 3.0 * M_PI * m->rho * r * r * r;
}

/* (1 - nu^2) / E, so that 1 / E* = c_i + c_j */
static inline double t_compliance(const t_material *m)
{
    return (1 - m->nu * m->nu) / m->E;
}

/* Hertz closed forms for approach speed v: peak overlap and contact duration,
 * t_c = (delta_max / v) (4/5) B(2/5, 1/2) = 2.9432 delta_max / v */
static inline double t_hertz_delta_max(double mstar, double rstar, double estar, double v)
{
    return pow(15.0 * mstar * v * v / (16.0 * estar * sqrt(rstar)), 0.4);
}

static inline double t_hertz_duration(double mstar, double rstar, double estar, double v)
{
    double c = 0.8 * tgamma(0.4) * tgamma(0.5) / tgamma(0.9);
    return c * t_hertz_delta_max(mstar, rstar, estar, v) / v;
}

/* t_sim_open with a fixed number of worker threads (0: the default). Long physics runs pin
 * one thread, so that their cost does not hang on the machine's load (with the OpenMP
 * workers the core once had, spinning at every force pass, test_settle cost 14x the CPU
 * time of one thread under ctest on two shared cores). */
static inline void t_sim_open_opt(t_sim *t, const char *text, const gr_run_options *opt)
{
    gr_diag d = {0};
    memset(t, 0, sizeof *t);
    int rc = gr_registry_open(NULL, &t->reg, &d);
    if (!rc)
        rc = gr_scenario_load("test.cfg", text, NULL, 0, &t->sc, &d);
    if (!rc)
        rc = gr_run_create(t->sc, t->reg, opt, &t->run, &d);
    if (rc)
        fail_msg("scenario failed: %s", d.msg);
    t->sim = gr_run_sim(t->run);
}

static inline void t_sim_open_threads(t_sim *t, const char *text, int threads)
{
    gr_run_options opt = {.progress = 0, .threads = threads};
    t_sim_open_opt(t, text, &opt);
}

static inline void t_step(gr_sim *sim, long n)
{
    gr_diag d = {0};
    if (gr_sim_step(sim, n, &d))
        fail_msg("step failed: %s", d.msg);
}

#endif
