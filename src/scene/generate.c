/* Particle creation from a scenario's `particles` list: a random non-overlapping fill of a
 * region, a lattice, explicit points, or a CSV file. Radii come from a uniform distribution
 * (GSL's Mersenne Twister, seeded) so runs are reproducible. */
#include "scene/scene.h"

#include <errno.h>
#include <gsl/gsl_rng.h>
#include <libgen.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define WHERE(s) gr_sc_where(gc->sc, (s), where, sizeof where)

/* what every generator works with */
typedef struct gen_ctx {
    const gr_scenario *sc;
    gr_sim *sim;
    const gr_material *mats;
    int nmats, dim;
    FILE *log;                 /* progress of a long placement; NULL: quiet */
    gr_sources *src;
} gen_ctx;

typedef struct gen {
    int group;                 /* the index in the particles list */
    long line;                 /* a file's line, or a point's index; -1 none */
    int mat, layer;
    double rmin, rmax;
    double lo[3], hi[3];
    double v[3], w[3];
    double seed;
} gen;

/* a whole number (count, seed, layer, attempts) checked on its true value, kept in a double;
 * *out unchanged when absent. hi < 0: the key table's range, else [1, hi] (a count's limit
 * depends on the generator) */
static int whole(const gen_ctx *gc, const config_setting_t *g, const char *key, double hi,
                 double *out, gr_diag *d)
{
    long long v = 0;
    int rc = hi < 0 ? gr_sc_count(gc->sc, g, key, &v, d)
                    : gr_sc_count_in(gc->sc, g, key, 1, hi, &v, d);
    if (!rc && config_setting_get_member(g, key))
        *out = (double)v;
    return rc;
}

static int add(const gen_ctx *gc, const gen *g, const double *x, double r, gr_diag *d)
{
    gr_sources *s = gc->src;
    if (s->n == s->cap) {
        size_t cap = s->cap ? 2 * s->cap : 1024;
        gr_psource *q = realloc(s->at, cap * sizeof *q);
        if (!q)
            return gr_diag_set(d, GR_ERR_NOMEM, "out of memory adding particles");
        s->at = q;
        s->cap = cap;
    }
    s->at[s->n++] = (gr_psource){g->group, (int32_t)g->line};
    return gr_sim_add_particle(gc->sim, x, r, g->mat, g->layer, g->v, g->w, d);
}

/* a radius and a centre a step can use (1e30 or 1e-300 m made NaN at the first step) */
static const char *bad_particle(const double *x, double r, int dim, char *buf, size_t n)
{
    if (!(r >= GR_RADIUS_MIN && r <= GR_RADIUS_MAX)) {
        snprintf(buf, n, "radius %g m is out of range [%g, %g] m", r, GR_RADIUS_MIN,
                 GR_RADIUS_MAX);
        return buf;
    }
    for (int a = 0; a < dim; a++)
        if (!(fabs(x[a]) <= GR_COORD_MAX)) {
            snprintf(buf, n, "coordinate %d is %g m, beyond %g m", a + 1, x[a], GR_COORD_MAX);
            return buf;
        }
    return NULL;
}

static int read_radius(const gen_ctx *gc, const config_setting_t *g, gen *ge, gr_diag *d)
{
    char where[600];
    const config_setting_t *r = config_setting_get_member(g, "radius");
    if (!r)
        return gr_diag_set(d, GR_ERR_INVALID, "%s: particles need a radius (m), a number or "
                           "[min, max]", WHERE(g));
    double x;
    if (gr_setting_number(r, &x)) {
        ge->rmin = ge->rmax = x;
    } else {
        double mm[2];
        int rc = gr_sc_vector(gc->sc, g, "radius", 2, mm, d);
        if (rc)
            return rc;
        ge->rmin = mm[0];
        ge->rmax = mm[1];
    }
    if (!(ge->rmin > 0) || ge->rmax < ge->rmin)
        return gr_diag_set(d, GR_ERR_INVALID, "%s: radius must be > 0 with min <= max (got "
                           "%g, %g)", WHERE(r), ge->rmin, ge->rmax);
    if (!(ge->rmin >= GR_RADIUS_MIN && ge->rmax <= GR_RADIUS_MAX))
        return gr_diag_set(d, GR_ERR_INVALID, "%s: radius must be in [%g, %g] m (got %g, %g)",
                           WHERE(r), GR_RADIUS_MIN, GR_RADIUS_MAX, ge->rmin, ge->rmax);
    return GR_OK;
}

/* A coarse grid of already placed particles, so each trial checks O(1) neighbours. */
typedef struct place_grid {
    double lo[3], h;
    long nc[3];
    int32_t *head, *next;
} place_grid;

static long pg_cell(const place_grid *g, const double *x, int dim)
{
    long c = 0;
    for (int a = dim - 1; a >= 0; a--) {
        long q = (long)((x[a] - g->lo[a]) / g->h);
        q = q < 0 ? 0 : q >= g->nc[a] ? g->nc[a] - 1 : q;
        c = c * g->nc[a] + q;
    }
    return c;
}

static int overlaps(const gen_ctx *gc, const place_grid *g, const double *x, double r)
{
    int dim = gc->dim;
    const double *pr = gr_sim_field(gc->sim, GR_FIELD_RADIUS, 0), *px[3];
    for (int a = 0; a < dim; a++)
        px[a] = gr_sim_field(gc->sim, GR_FIELD_POSITION, a);
    long c[3] = {0};
    for (int a = 0; a < dim; a++) {
        long q = (long)((x[a] - g->lo[a]) / g->h);
        c[a] = q < 0 ? 0 : q >= g->nc[a] ? g->nc[a] - 1 : q;
    }
    long lo2 = dim == 3 ? -1 : 0, hi2 = dim == 3 ? 1 : 0;
    for (long dz = lo2; dz <= hi2; dz++)
        for (long dy = -1; dy <= 1; dy++)
            for (long dx = -1; dx <= 1; dx++) {
                long cc[3] = {c[0] + dx, c[1] + dy, c[2] + dz};
                int ok = 1;
                for (int a = 0; a < dim; a++)
                    ok &= cc[a] >= 0 && cc[a] < g->nc[a];
                if (!ok)
                    continue;
                long cell = cc[0] + g->nc[0] * (cc[1] + (dim == 3 ? g->nc[1] * cc[2] : 0));
                for (int32_t q = g->head[cell]; q >= 0; q = g->next[q]) {
                    double r2 = 0, rs = r + pr[q];
                    for (int a = 0; a < dim; a++)
                        r2 += (x[a] - px[a][q]) * (x[a] - px[a][q]);
                    if (r2 < rs * rs)
                        return 1;
                }
            }
    return 0;
}

static int by_size_down(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x < y) - (x > y);
}

/* The fraction of the region (area in 2D, volume in 3D) the grains would fill, from the
 * mean r^2 or r^3 of the uniform radius distribution. A random sequential fill of equal
 * grains jams at 0.547 (discs) and 0.38 (spheres), a spread of radii a little denser, and
 * it slows down long before: beyond FILL_MAX it would only spin through count x attempts
 * tries (a million grains in a small box ran silently for a long time; 0.57 in 2D took
 * 30 s to fail). */
#define FILL_MAX_2D 0.56
#define FILL_MAX_3D 0.40
static int check_fill(const gen_ctx *gc, const config_setting_t *g, const gen *ge, double count,
                      gr_diag *d)
{
    char where[600];
    double a = ge->rmin, b = ge->rmax, region = 1;
    for (int k = 0; k < gc->dim; k++)
        region *= ge->hi[k] - ge->lo[k];
    double grain = gc->dim == 2 ? M_PI * (a * a + a * b + b * b) / 3
                                : M_PI / 3 * (a + b) * (a * a + b * b);
    double fill = count * grain / region, max = gc->dim == 2 ? FILL_MAX_2D : FILL_MAX_3D;
    if (fill > max)
        return gr_diag_set(d, GR_ERR_INVALID, "%s: %.0f particles of radius %g to %g m would "
                           "fill %.3g of the region's %s; a random fill jams below %.2f (enlarge "
                           "the region, lower count, or use generator = \"lattice\")", WHERE(g),
                           count, a, b, fill, gc->dim == 2 ? "area" : "volume", max);
    return GR_OK;
}

/* a line every 5 s once a placement has taken 2 s, so a long one is seen to progress */
static void placement_progress(const gen_ctx *gc, size_t placed, size_t want, size_t tries,
                               double *t0, double *last)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    double now = (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
    if (*t0 == 0) {   /* the first line at 2 s, then every 5 s */
        *t0 = now;
        *last = now - 3;
    }
    if (!gc->log || now - *t0 < 2 || now - *last < 5)
        return;
    *last = now;
    fprintf(gc->log, "granite: placing particles: %zu of %zu after %zu tries (%.0f s)\n",
            placed, want, tries, now - *t0);
    fflush(gc->log);
}

static int gen_random(const gen_ctx *gc, const config_setting_t *g, gen *ge, gr_diag *d)
{
    char where[600];
    double count = 0, attempts = 10000;   /* positions tried per particle */
    int rc = whole(gc, g, "count", 1e8, &count, d);
    if (!rc)
        rc = whole(gc, g, "attempts", -1, &attempts, d);
    if (!rc)
        rc = check_fill(gc, g, ge, count, d);
    if (rc)
        return rc;
    int dim = gc->dim;
    place_grid pg = {.h = 2 * ge->rmax};
    size_t cells = 1;
    for (int a = 0; a < dim; a++) {
        pg.lo[a] = ge->lo[a];
        pg.nc[a] = (long)((ge->hi[a] - ge->lo[a]) / pg.h) + 1;
        cells *= (size_t)pg.nc[a];
    }
    if (cells > 200000000)
        return gr_diag_set(d, GR_ERR_INVALID, "%s: region too large for the radius", WHERE(g));
    size_t base = gr_sim_count(gc->sim), want = (size_t)count;
    double *radii = NULL;
    pg.head = malloc(cells * sizeof *pg.head);
    pg.next = malloc((base + want + 1) * sizeof *pg.next);   /* by global index */
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    if (!pg.head || !pg.next || !rng) {
        rc = gr_diag_set(d, GR_ERR_NOMEM, "out of memory placing particles");
        goto done;
    }
    for (size_t c = 0; c < cells; c++)
        pg.head[c] = -1;
    gsl_rng_set(rng, (unsigned long)ge->seed);
    /* The radii are drawn first, from the distribution asked for, and placed largest
     * first, each trying up to `attempts` positions: a dense fill then leaves the gaps to
     * the small ones. (Redrawing the radius after each refused position let small grains
     * through where large ones failed: the default scene had 2788 grains in the smallest
     * tenth of [2, 3] mm and 1957 in the largest.) */
    radii = malloc((want + 1) * sizeof *radii);
    if (!radii) {
        rc = gr_diag_set(d, GR_ERR_NOMEM, "out of memory placing particles");
        goto done;
    }
    for (size_t k = 0; k < want; k++)
        radii[k] = ge->rmin + (ge->rmax - ge->rmin) * gsl_rng_uniform(rng);
    qsort(radii, want, sizeof *radii, by_size_down);
    size_t placed = 0, per = (size_t)attempts, tries = 0;
    double t0 = 0, shown = 0;
    bool fitted = true;
    while (placed < want && fitted) {
        double r = radii[placed], x[3] = {0};
        fitted = false;
        for (size_t t = 0; t < per && !fitted; t++) {
            if (!(tries++ & 0xffff))
                placement_progress(gc, placed, want, tries, &t0, &shown);
            for (int a = 0; a < dim; a++)
                x[a] = ge->lo[a] + r + (ge->hi[a] - ge->lo[a] - 2 * r) * gsl_rng_uniform(rng);
            fitted = !overlaps(gc, &pg, x, r);
        }
        if (!fitted)
            break;
        if ((rc = add(gc, ge, x, r, d)))
            goto done;
        long cell = pg_cell(&pg, x, dim);
        pg.next[base + placed] = pg.head[cell];
        pg.head[cell] = (int32_t)(base + placed);
        placed++;
    }
    if (placed < want)
        rc = gr_diag_set(d, GR_ERR_INVALID, "%s: placed only %zu of %zu non-overlapping "
                         "particles in the region: particle %zu (r = %g m) found no free place "
                         "in %zu tries (enlarge the region, lower count or raise attempts)",
                         WHERE(g), placed, want, placed + 1, radii[placed], per);
done:
    free(radii);
    free(pg.head);
    free(pg.next);
    gsl_rng_free(rng);
    return rc;
}

static int gen_lattice(const gen_ctx *gc, const config_setting_t *g, gen *ge, gr_diag *d)
{
    double spacing = 2 * ge->rmax, count = 1e300, jitter = 0;
    int rc = gr_sc_number(gc->sc, g, "spacing", &spacing, d);
    if (!rc)
        rc = whole(gc, g, "count", -1, &count, d);
    if (!rc)
        rc = gr_sc_number(gc->sc, g, "jitter", &jitter, d);
    if (rc)
        return rc;
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    if (!rng)
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
    gsl_rng_set(rng, (unsigned long)ge->seed);
    long n[3] = {1, 1, 1};
    for (int a = 0; a < gc->dim; a++)
        n[a] = (long)floor((ge->hi[a] - ge->lo[a]) / spacing);
    double placed = 0;
    for (long k = 0; k < n[2] && !rc; k++)
        for (long j = 0; j < n[1] && !rc; j++)
            for (long i = 0; i < n[0] && !rc && placed < count; i++, placed++) {
                long idx[3] = {i, j, k};
                double x[3] = {0};
                double r = ge->rmin + (ge->rmax - ge->rmin) * gsl_rng_uniform(rng);
                for (int a = 0; a < gc->dim; a++)
                    x[a] = ge->lo[a] + (idx[a] + 0.5) * spacing +
                           jitter * (spacing - 2 * r) * (gsl_rng_uniform(rng) - 0.5);
                rc = add(gc, ge, x, r, d);
            }
    gsl_rng_free(rng);
    return rc;
}

/* explicit particles: flat coordinate list x, radii r, optional velocities v and spins w */
static int gen_points(const gen_ctx *gc, const config_setting_t *g, gen *ge, gr_diag *d)
{
    char where[600];
    const config_setting_t *xs = config_setting_get_member(g, "x");
    const config_setting_t *rs = config_setting_get_member(g, "r");
    const config_setting_t *vs = config_setting_get_member(g, "v");
    const config_setting_t *ws = config_setting_get_member(g, "w");
    int dim = gc->dim, nw = dim == 2 ? 1 : 3;
    int n = rs ? config_setting_length(rs) : 0;
    if (!xs || !rs || config_setting_length(xs) != n * dim)
        return gr_diag_set(d, GR_ERR_INVALID, "%s: points need r (n radii) and x (n*%d "
                           "coordinates)", WHERE(g), dim);
    if ((vs && config_setting_length(vs) != n * dim) || (ws && config_setting_length(ws) != n * nw))
        return gr_diag_set(d, GR_ERR_INVALID, "%s: v needs n*%d and w n*%d numbers", WHERE(g),
                           dim, nw);
    for (int k = 0; k < n; k++) {
        double x[3] = {0}, r = 0;
        gen one = *ge;
        int ok = gr_setting_number(config_setting_get_elem(rs, (unsigned)k), &r);
        for (int a = 0; a < dim; a++) {
            ok &= gr_setting_number(config_setting_get_elem(xs, (unsigned)(k * dim + a)), &x[a]);
            if (vs)
                ok &= gr_setting_number(config_setting_get_elem(vs, (unsigned)(k * dim + a)),
                                         &one.v[a]);
        }
        for (int a = 0; ws && a < nw; a++)
            ok &= gr_setting_number(config_setting_get_elem(ws, (unsigned)(k * nw + a)),
                                     &one.w[dim == 2 ? 2 : a]);
        char why[160];
        if (!ok || !(r > 0))
            return gr_diag_set(d, GR_ERR_INVALID, "%s: point %d: values must be numbers and "
                               "r > 0", WHERE(g), k);
        if (bad_particle(x, r, dim, why, sizeof why))
            return gr_diag_set(d, GR_ERR_INVALID, "%s: point %d: %s", WHERE(g), k, why);
        one.line = k;
        int rc = add(gc, &one, x, r, d);
        if (rc)
            return rc;
    }
    return GR_OK;
}

static int csv_error(gr_diag *d, const char *file, long line, const char *what)
{
    return gr_diag_set(d, GR_ERR_INVALID, "%s:%ld: %s", file, line, what);
}

/* x,y[,z],r[,material]: one particle a line; '#' comments and one header line allowed */
static int parse_csv_line(const gen_ctx *gc, char *s, const char *file, long line, gen *ge,
                          gr_diag *d)
{
    double val[4];
    int n = 0, dim = gc->dim;
    char *tok, *save = NULL, msg[300];
    gen one = *ge;
    for (tok = strtok_r(s, ",", &save); tok; tok = strtok_r(NULL, ",", &save)) {
        while (*tok == ' ' || *tok == '\t')
            tok++;
        if (n == dim + 1) {   /* material column */
            char name[64];
            snprintf(name, sizeof name, "%s", tok);
            name[strcspn(name, " \t\r\n")] = 0;
            int found = -1;
            for (int k = 0; k < gc->nmats; k++)
                if (!strcmp(gc->mats[k].name, name))
                    found = k;
            if (found < 0) {
                snprintf(msg, sizeof msg, "unknown material '%s'", name);
                return csv_error(d, file, line, msg);
            }
            one.mat = found;
            n++;
            continue;
        }
        if (n > dim + 1)
            return csv_error(d, file, line, "too many columns");
        char *end;
        errno = 0;
        val[n] = strtod(tok, &end);
        while (*end == ' ' || *end == '\t' || *end == '\r' || *end == '\n')
            end++;
        if (end == tok || *end || errno || !isfinite(val[n])) {
            snprintf(msg, sizeof msg, "column %d: '%.40s' is not a number", n + 1, tok);
            return csv_error(d, file, line, msg);
        }
        n++;
    }
    if (n < dim + 1) {
        snprintf(msg, sizeof msg, "expected %d numbers (%s,r), got %d", dim + 1,
                 dim == 2 ? "x,y" : "x,y,z", n);
        return csv_error(d, file, line, msg);
    }
    if (!(val[dim] > 0)) {
        snprintf(msg, sizeof msg, "radius must be > 0 (got %g)", val[dim]);
        return csv_error(d, file, line, msg);
    }
    if (bad_particle(val, val[dim], dim, msg, sizeof msg))
        return csv_error(d, file, line, msg);
    one.line = line;
    return add(gc, &one, val, val[dim], d);
}

static int gen_file(const gen_ctx *gc, const config_setting_t *g, gen *ge, gr_diag *d)
{
    char where[600], path[4096];
    const char *rel = NULL;
    if (!config_setting_lookup_string(g, "path", &rel))
        return gr_diag_set(d, GR_ERR_INVALID, "%s: file particles need path = \"...\"",
                           WHERE(g));
    if (rel[0] == '/') {
        snprintf(path, sizeof path, "%s", rel);
    } else {   /* relative to the scenario file */
        char dir[4096];
        snprintf(dir, sizeof dir, "%s", gc->sc->path);
        snprintf(path, sizeof path, "%s/%s", dirname(dir), rel);
    }
    FILE *f = fopen(path, "r");
    if (!f)
        return gr_diag_set(d, GR_ERR_IO, "%s: cannot open particle file %s: %s", WHERE(g), path,
                           strerror(errno));
    if (!(gc->src->file[ge->group] = strdup(path))) {
        fclose(f);
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
    }
    char buf[1024];
    long line = 0;
    size_t before = gr_sim_count(gc->sim);
    int rc = GR_OK, header_ok = 1;
    while (!rc && fgets(buf, sizeof buf, f)) {
        line++;
        if (!strchr(buf, '\n') && !feof(f)) {
            rc = csv_error(d, path, line, "line too long");
            break;
        }
        char *s = buf + strspn(buf, " \t\r\n");
        if (!*s || *s == '#')
            continue;
        if (header_ok && (*s == 'x' || *s == 'X')) {   /* a column header */
            header_ok = 0;
            continue;
        }
        header_ok = 0;
        rc = parse_csv_line(gc, s, path, line, ge, d);
    }
    fclose(f);
    /* a file without a particle line is a mistake (a wrong or truncated file), not a scene */
    if (!rc && gr_sim_count(gc->sim) == before)
        rc = gr_diag_set(d, GR_ERR_INVALID, "%s: particle file %s holds no particles (%ld "
                         "lines: empty, a header, comments or blank lines only)", WHERE(g),
                         path, line);
    return rc;
}

/* A region reaching beyond a wall would put grains outside it, which the initial check
 * then finds one grain at a time: the corners of the box the centres are drawn from must
 * all be inside every wall (its outside() test). */
static int region_inside_walls(const gen_ctx *gc, const config_setting_t *g, const gen *ge,
                               gr_diag *d)
{
    char where[600];
    int dim = gc->dim;
    for (int w = 0; w < gr_sim_wall_count(gc->sim); w++) {
        const gr_slot *sl = gr_sim_wall_slot(gc->sim, w);
        const gr_boundary_ops *ops = sl->desc->extension(sl->self, GR_EXT_BOUNDARY);
        for (int c = 0; ops && ops->outside && c < 1 << dim; c++) {
            double x[3] = {0};
            for (int a = 0; a < dim; a++)
                x[a] = c >> a & 1 ? ge->hi[a] - ge->rmin : ge->lo[a] + ge->rmin;
            if (ops->outside(sl->self, x, ge->rmin) != 1)
                continue;
            char at[100];
            snprintf(at, sizeof at, dim == 3 ? "(%g, %g, %g)" : "(%g, %g)", x[0], x[1], x[2]);
            return gr_diag_set(d, GR_ERR_INVALID, "%s: the region reaches outside wall '%s' "
                               "(a grain centred at %s would be behind it): min and max must "
                               "lie inside the walls", WHERE(g), gr_sim_wall_name(gc->sim, w),
                               at);
        }
    }
    return GR_OK;
}

static int gen_one(const gen_ctx *gc, const config_setting_t *g, int index, gr_diag *d)
{
    char where[600];
    int rc = gr_sc_keys_of(gc->sc, g, "particles.[]", "particles", d);
    const char *kind = NULL;
    if (!rc && !config_setting_lookup_string(g, "generator", &kind))
        rc = gr_diag_set(d, GR_ERR_INVALID, "%s: particles need generator = \"random\", "
                         "\"lattice\", \"points\" or \"file\"", WHERE(g));
    gen ge = {.seed = 1 + index, .group = index, .line = -1};
    double layer = 0;
    if (!rc)
        rc = gr_sc_material(gc->sc, g, gc->mats, gc->nmats, &ge.mat, d);
    if (!rc)
        rc = whole(gc, g, "seed", -1, &ge.seed, d);
    if (!rc)
        rc = whole(gc, g, "layer", -1, &layer, d);
    ge.layer = (int)layer;
    if (!rc)
        rc = gr_sc_vector(gc->sc, g, "velocity", gc->dim, ge.v, d);
    if (!rc)
        rc = gr_sc_vector(gc->sc, g, "omega", gc->dim == 2 ? 1 : 3,
                          gc->dim == 2 ? &ge.w[2] : ge.w, d);
    if (rc)
        return rc;
    int region = !strcmp(kind, "random") || !strcmp(kind, "lattice");
    if (region)   /* the run's identity names the seeds its fills used */
        gc->src->seed[index] = ge.seed;
    if (region) {
        if (!config_setting_get_member(g, "min") || !config_setting_get_member(g, "max"))
            return gr_diag_set(d, GR_ERR_INVALID, "%s: %s particles need a region min and max",
                               WHERE(g), kind);
        if ((rc = gr_sc_vector(gc->sc, g, "min", gc->dim, ge.lo, d)) ||
            (rc = gr_sc_vector(gc->sc, g, "max", gc->dim, ge.hi, d)) ||
            (rc = read_radius(gc, g, &ge, d)))
            return rc;
        for (int a = 0; a < gc->dim; a++)
            if (ge.hi[a] - ge.lo[a] < 2 * ge.rmax)
                return gr_diag_set(d, GR_ERR_INVALID, "%s: region is thinner than a particle "
                                   "along axis %d", WHERE(g), a);
        if ((rc = region_inside_walls(gc, g, &ge, d)))
            return rc;
    }
    if (!strcmp(kind, "random"))
        return gen_random(gc, g, &ge, d);
    if (!strcmp(kind, "lattice"))
        return gen_lattice(gc, g, &ge, d);
    if (!strcmp(kind, "points"))
        return gen_points(gc, g, &ge, d);
    if (!strcmp(kind, "file"))
        return gen_file(gc, g, &ge, d);
    return gr_diag_set(d, GR_ERR_INVALID, "%s: unknown generator '%s' (known: random, lattice, "
                       "points, file)", WHERE(config_setting_get_member(g, "generator")), kind);
}

int gr_generate_particles(const gr_scenario *sc, gr_sim *sim, const gr_material *mats,
                          int nmats, int dim, FILE *log, gr_sources *src, gr_diag *d)
{
    gen_ctx gc = {.sc = sc, .sim = sim, .mats = mats, .nmats = nmats, .dim = dim, .log = log,
                  .src = src};
    const config_setting_t *ps = config_lookup(&sc->cfg, "particles");
    int n = ps ? config_setting_length(ps) : 0;
    src->scenario = sc->path;
    src->file = calloc((size_t)n + 1, sizeof *src->file);
    src->seed = malloc(((size_t)n + 1) * sizeof *src->seed);
    if (!src->file || !src->seed)
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
    for (int k = 0; k < n; k++)
        src->seed[k] = -1;
    src->ngroups = n;
    for (int k = 0; k < n; k++) {
        int rc = gen_one(&gc, config_setting_get_elem(ps, (unsigned)k), k, d);
        if (rc)
            return rc;
    }
    return GR_OK;
}

void gr_sources_free(gr_sources *s)
{
    for (int k = 0; s->file && k < s->ngroups; k++)
        free(s->file[k]);
    free(s->file);
    free(s->seed);
    free(s->at);
    memset(s, 0, sizeof *s);
}

const char *gr_sources_where(const gr_sources *s, int32_t id, char *buf, size_t n)
{
    if (id < 0 || (size_t)id >= s->n) {
        snprintf(buf, n, "?");
        return buf;
    }
    gr_psource p = s->at[id];
    if (p.group >= 0 && p.group < s->ngroups && s->file[p.group])
        snprintf(buf, n, "%s:%d", s->file[p.group], p.line);
    else if (p.line >= 0)
        snprintf(buf, n, "%s particles.[%d] point %d", s->scenario, p.group, p.line);
    else
        snprintf(buf, n, "%s particles.[%d]", s->scenario, p.group);
    return buf;
}
