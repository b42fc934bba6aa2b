/* granite ab, one job in its worker process: a packing (the base scenario up to the end of
 * its packing stage, saved in DIR/packings) or a run of one variant on one seed, which
 * starts from that packing (gr_run_adopt) or packs its own, and is followed by an observer
 * that samples the last stage. The observables are computed from those samples at the end
 * and written, with the run's cost, to the job's result file (atomically: a temporary file,
 * then a rename), which is all the parent reads. */
#include "ab.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#define SETTLE_FRACTION 1e-5   /* default settle threshold, of m g d per particle */
#define STD_GRAVITY 9.81
#define CORE_LEVEL 0.6         /* the flow core and shear-layer margin of the study's report */
#define EDGE_CELLS 2

/* ---- the record of the last stage -------------------------------------------------------- */

typedef struct ab_rec {
    int stage, recording, want_flow;
    double t0, weight, g[3], box[4];
    double threshold, since;       /* settle: below the threshold since (NaN: above) */
    int nw, n, cap;
    double *t;
    double *sn[AB_MAX_WALLS], *tau[AB_MAX_WALLS], *fn[AB_MAX_WALLS], *f[AB_MAX_WALLS][3];
    gr_flow_field *flow;
} ab_rec;

static void rec_free(void *self)
{
    ab_rec *r = self;
    if (!r)
        return;
    free(r->t);
    for (int w = 0; w < AB_MAX_WALLS; w++) {
        free(r->sn[w]);
        free(r->tau[w]);
        free(r->fn[w]);
        for (int a = 0; a < 3; a++)
            free(r->f[w][a]);
    }
    gr_flow_field_free(r->flow);
    free(r);
}

static int grow(double **p, int cap)
{
    double *q = realloc(*p, (size_t)cap * sizeof *q);
    if (!q)
        return -1;
    *p = q;
    return 0;
}

static int rec_grow(ab_rec *r)
{
    if (r->n < r->cap)
        return 0;
    int cap = r->cap ? 2 * r->cap : 512, bad = grow(&r->t, cap);
    for (int w = 0; w < r->nw; w++) {
        bad |= grow(&r->sn[w], cap) | grow(&r->tau[w], cap) | grow(&r->fn[w], cap);
        for (int a = 0; a < 3; a++)
            bad |= grow(&r->f[w][a], cap);
    }
    r->cap = bad ? r->cap : cap;
    return bad;
}

/* the box of the velocity grid (the study's: the material's extent, with headroom above
 * for the material the belts pile up) and the weight */
static void measure(ab_rec *r, const gr_sim *sim)
{
    const double *x = gr_sim_field(sim, GR_FIELD_POSITION, 0);
    const double *y = gr_sim_field(sim, GR_FIELD_POSITION, 1);
    const double *rad = gr_sim_field(sim, GR_FIELD_RADIUS, 0);
    const double *m = gr_sim_field(sim, GR_FIELD_MASS, 0);
    gr_sim_gravity(sim, r->g);
    double g = sqrt(r->g[0] * r->g[0] + r->g[1] * r->g[1] + r->g[2] * r->g[2]);
    r->box[0] = r->box[1] = INFINITY;
    r->box[2] = r->box[3] = -INFINITY;
    r->weight = 0;
    for (size_t i = 0; i < gr_sim_count(sim); i++) {
        r->weight += m[i] * g;
        r->box[0] = fmin(r->box[0], x[i] - rad[i]);
        r->box[1] = fmin(r->box[1], y[i] - rad[i]);
        r->box[2] = fmax(r->box[2], x[i] + rad[i]);
        r->box[3] = fmax(r->box[3], y[i] + rad[i]);
    }
    r->box[1] = fmin(r->box[1], gr_sim_floor_level(sim));
    r->box[3] += 0.35 * (r->box[3] - r->box[1]);
}

static double max_radius(const gr_sim *sim)
{
    const double *rad = gr_sim_field(sim, GR_FIELD_RADIUS, 0);
    double rmax = 0;
    for (size_t i = 0; i < gr_sim_count(sim); i++)
        rmax = fmax(rmax, rad[i]);
    return rmax;
}

static int on_stage_begin(void *self, gr_run *run, int stage, int resumed, gr_diag *d)
{
    (void)resumed;
    ab_rec *r = self;
    gr_sim *sim = gr_run_sim(run);
    if (stage != r->stage || gr_sim_count(sim) == 0)
        return GR_OK;
    r->recording = 1;
    r->t0 = gr_sim_time(sim);
    r->nw = gr_sim_wall_count(sim) < AB_MAX_WALLS ? gr_sim_wall_count(sim) : AB_MAX_WALLS;
    measure(r, sim);
    if (!(r->threshold > 0))
        r->threshold = SETTLE_FRACTION * gr_observe_settle_scale(sim, STD_GRAVITY);
    r->since = NAN;
    if (!r->want_flow || gr_sim_dim(sim) != 2)
        return GR_OK;
    /* cells of about four diameters, at least 8 across (the study's grid) */
    double cell = fmin(8 * max_radius(sim), (r->box[2] - r->box[0]) / 8);
    return gr_flow_field_new(r->box, cell, &r->flow, d);
}

static void sample_settle(ab_rec *r, const gr_sim *sim)
{
    size_t n = gr_sim_count(sim);
    double ke = n ? gr_observe_translational_ke(sim) / (double)n : 0.0;
    if (ke >= r->threshold)
        r->since = NAN;
    else if (isnan(r->since))
        r->since = gr_sim_time(sim) - r->t0;
}

static int on_tick(void *self, gr_run *run, gr_diag *d)
{
    ab_rec *r = self;
    gr_sim *sim = gr_run_sim(run);
    double t = gr_sim_time(sim) - r->t0;
    if (!r->recording || (r->n > 0 && r->t[r->n - 1] == t))
        return GR_OK;
    if (rec_grow(r))
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory sampling the run");
    r->t[r->n] = t;
    for (int w = 0; w < r->nw; w++) {
        gr_wall_stats ws;
        gr_sim_wall_stats(sim, w, &ws);
        r->sn[w][r->n] = ws.sigma_n;
        r->tau[w][r->n] = ws.tau;
        r->fn[w][r->n] = ws.fn;
        for (int a = 0; a < 3; a++)
            r->f[w][a][r->n] = ws.force[a];
    }
    sample_settle(r, sim);
    r->n++;
    return r->flow ? gr_flow_field_sample(r->flow, sim, d) : GR_OK;
}

static int on_end_tick(void *self, int stage)
{
    const ab_rec *r = self;
    return stage == r->stage;
}

static const gr_observer ab_observer = {
    .name = "ab",
    .stage_begin = on_stage_begin,
    .tick = on_tick,
    .end_tick = on_end_tick,
    .destroy = rec_free,
    .needs_wall_totals = 1,
};

/* ---- observables --------------------------------------------------------------------------- */

typedef struct obs_ctx {
    const ab_config *c;
    const ab_rec *r;
    gr_sim *sim;
    gr_window w;
    int have_vortex;
    double vx[4][20];              /* per batch: circulation, core ratio, centre x, y */
    int nvb;
    ab_result *out;
} obs_ctx;

static void put_value(obs_ctx *o, const char *name, double value, double half, int nb)
{
    if (o->out->nval == AB_MAX_ROWS)
        return;
    ab_value *v = &o->out->val[o->out->nval++];
    snprintf(v->name, sizeof v->name, "%s", name);
    v->value = value;
    v->half = half;
    v->nb = nb;
}

static void put_interval(obs_ctx *o, const char *name, gr_interval iv)
{
    put_value(o, name, iv.mean, iv.half, isfinite(iv.half) ? iv.n : 0);
}

static int wall_index(const ab_config *c, const char *name, size_t len)
{
    for (int w = 0; w < c->nwalls; w++)
        if (strlen(c->wall[w]) == len && !strncmp(c->wall[w], name, len))
            return w;
    return -1;
}

static const double *wall_series(const ab_rec *r, const char *kind, int w)
{
    return !strcmp(kind, "sigma_n") ? r->sn[w] : !strcmp(kind, "tau") ? r->tau[w] : r->fn[w];
}

/* a wall's window-mean force: its component along gravity and the rest */
static void wall_force(const obs_ctx *o, int w, double *along, double h[3])
{
    double gn = sqrt(o->r->g[0] * o->r->g[0] + o->r->g[1] * o->r->g[1] + o->r->g[2] * o->r->g[2]);
    double F[3];
    *along = 0;
    for (int a = 0; a < 3; a++) {
        F[a] = gr_observe_mean(o->r->f[w][a], o->w.from, o->w.from + o->w.n);
        *along += gn > 0 ? F[a] * o->r->g[a] / gn : 0;
    }
    for (int a = 0; a < 3; a++)
        h[a] = F[a] - (gn > 0 ? *along * o->r->g[a] / gn : 0);
}

/* a floor carries the material's weight: the mean force on it points along gravity more
 * than across; a side wall the other way */
static int is_floor(const obs_ctx *o, int w)
{
    double along, h[3];
    wall_force(o, w, &along, h);
    return along > 0 && along > sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2]);
}

static void obs_ratio(obs_ctx *o, int num, int den)
{
    char name[AB_OBS_NAME];
    snprintf(name, sizeof name, "ratio:%s/%s", o->c->wall[num], o->c->wall[den]);
    put_interval(o, name, gr_observe_window_ratio(&o->w, o->r->sn[num], o->r->sn[den]));
}

/* every pair of side walls pushed from opposite sides: the later over the earlier */
static void obs_side_ratios(obs_ctx *o)
{
    for (int i = 0; i < o->r->nw; i++)
        for (int j = i + 1; j < o->r->nw; j++) {
            double ai, aj, hi[3], hj[3];
            if (is_floor(o, i) || is_floor(o, j))
                continue;
            wall_force(o, i, &ai, hi);
            wall_force(o, j, &aj, hj);
            if (hi[0] * hj[0] + hi[1] * hj[1] + hi[2] * hj[2] < 0)
                obs_ratio(o, j, i);
        }
}

static void obs_floor_share(obs_ctx *o)
{
    int n = o->r->n, floors = 0;
    double *num = calloc((size_t)n + 1, sizeof *num), *den = malloc(((size_t)n + 1) * sizeof *den);
    for (int w = 0; num && den && w < o->r->nw; w++)
        if (is_floor(o, w)) {
            floors++;
            for (int k = 0; k < n; k++)
                num[k] += o->r->fn[w][k];
        }
    for (int k = 0; num && den && k < n; k++)
        den[k] = o->r->weight;
    if (num && den && floors)
        put_interval(o, "floor_share", gr_observe_window_ratio(&o->w, num, den));
    free(num);
    free(den);
}

/* the study's vortex analysis per batch of the window */
static void vortex(obs_ctx *o)
{
    if (o->have_vortex || !o->r->flow)
        return;
    o->have_vortex = 1;
    o->nvb = o->w.nb ? o->w.nb : 1;
    for (int b = 0; b < o->nvb; b++) {
        int lo, hi;
        gr_observe_window_batch(&o->w, b, &lo, &hi);
        gr_vortex v = gr_flow_field_vortex(o->r->flow, lo, hi,
                                           CORE_LEVEL, EDGE_CELLS);
        o->vx[0][b] = v.valid ? v.circulation : NAN;
        o->vx[1][b] = v.valid ? v.d_in / v.d_out : NAN;
        o->vx[2][b] = v.valid ? v.cx : NAN;
        o->vx[3][b] = v.valid ? v.cy : NAN;
    }
}

static void obs_flow(obs_ctx *o, int which, const char *name)
{
    vortex(o);
    if (!o->r->flow)
        return;
    gr_interval iv = gr_observe_interval(o->vx[which], o->nvb);
    if (o->nvb < 2)
        iv.half = NAN;
    put_value(o, name, isfinite(iv.mean) ? iv.mean : NAN, iv.half, o->nvb >= 2 ? o->nvb : 0);
}

static const char *flow_names[] = {"circulation", "core_ratio", "centre_x", "centre_y"};

static void one_spec(obs_ctx *o, const char *spec)
{
    const char *colon = strchr(spec, ':');
    if (!strcmp(spec, "particles"))
        put_value(o, spec, (double)gr_sim_count(o->sim), NAN, 0);
    else if (!strcmp(spec, "repose"))
        put_value(o, spec, gr_observe_repose_angle(o->sim, o->c->up), NAN, 0);
    else if (!strcmp(spec, "settle"))
        put_value(o, spec, o->r->since, NAN, 0);
    else if (!strcmp(spec, "ratios"))
        obs_side_ratios(o);
    else if (!strcmp(spec, "floor_share"))
        obs_floor_share(o);
    else if (!strcmp(spec, "flow"))
        for (int k = 0; k < 2; k++)
            obs_flow(o, k, flow_names[k]);
    else if (!strcmp(spec, "sigma_n") || !strcmp(spec, "tau") || !strcmp(spec, "fn"))
        for (int w = 0; w < o->r->nw; w++) {
            char name[AB_OBS_NAME];
            snprintf(name, sizeof name, "%s:%s", spec, o->c->wall[w]);
            put_interval(o, name, gr_observe_window_mean(&o->w, wall_series(o->r, spec, w)));
        }
    else if (colon && !strncmp(spec, "ratio:", 6)) {
        const char *slash = strchr(colon, '/');
        obs_ratio(o, wall_index(o->c, colon + 1, (size_t)(slash - colon - 1)),
                  wall_index(o->c, slash + 1, strlen(slash + 1)));
    } else if (colon) {   /* sigma_n:W, tau:W, fn:W */
        char kind[16];
        snprintf(kind, sizeof kind, "%.*s", (int)(colon - spec), spec);
        int w = wall_index(o->c, colon + 1, strlen(colon + 1));
        put_interval(o, spec, gr_observe_window_mean(&o->w, wall_series(o->r, kind, w)));
    } else
        for (int k = 0; k < 4; k++)
            if (!strcmp(spec, flow_names[k]))
                obs_flow(o, k, spec);
}

static void observables(const ab_config *c, const ab_rec *r, gr_sim *sim, ab_result *out)
{
    obs_ctx o = {.c = c, .r = r, .sim = sim, .out = out};
    const double *series[AB_MAX_WALLS];
    for (int w = 0; w < r->nw; w++)
        series[w] = r->sn[w];
    double t_end = r->n ? r->t[r->n - 1] : 0;
    o.w = gr_observe_window(r->t, r->n, c->steady_from * t_end, series, r->nw);
    for (int k = 0; k < c->nspecs; k++)
        one_spec(&o, c->specs[k]);
}

/* ---- result files ------------------------------------------------------------------------- */

static void put_num(FILE *f, double x)
{
    if (isfinite(x))
        fprintf(f, " %.17g", x);
    else
        fprintf(f, " -");
}

static int write_result(const char *path, uint64_t key, const ab_result *r)
{
    char tmp[4300];
    snprintf(tmp, sizeof tmp, "%s.tmp.%ld", path, (long)getpid());
    FILE *f = fopen(tmp, "w");
    if (!f)
        return EXIT_IO;
    fprintf(f, "granite-ab-result 1\nkey %016llx\nrc %d\nerror %s\ncost", (unsigned long long)key,
            r->rc, r->error);
    const double cost[] = {r->wall_s, r->cpu_s, r->psteps, r->steps, r->pack_s};
    for (int k = 0; k < 5; k++)
        put_num(f, cost[k]);
    fprintf(f, "\n");
    for (int k = 0; k < r->nval; k++) {
        fprintf(f, "obs %s", r->val[k].name);
        put_num(f, r->val[k].value);
        put_num(f, r->val[k].half);
        fprintf(f, " %d\n", r->val[k].nb);
    }
    fprintf(f, "end\n");
    if (fclose(f) || rename(tmp, path)) {
        unlink(tmp);
        return EXIT_IO;
    }
    return EXIT_OK;
}

static double get_num(const char *s)
{
    return !strcmp(s, "-") ? NAN : strtod(s, NULL);
}

static void read_line(char *line, ab_result *r, int *end)
{
    line[strcspn(line, "\n")] = 0;
    if (!strncmp(line, "rc ", 3))
        r->rc = atoi(line + 3);
    else if (!strncmp(line, "error ", 6))
        snprintf(r->error, sizeof r->error, "%.*s", (int)sizeof r->error - 1, line + 6);
    else if (!strncmp(line, "cost ", 5)) {
        double *cost[] = {&r->wall_s, &r->cpu_s, &r->psteps, &r->steps, &r->pack_s};
        char *save = NULL, *tok = strtok_r(line + 5, " ", &save);
        for (int k = 0; k < 5 && tok; k++, tok = strtok_r(NULL, " ", &save))
            *cost[k] = get_num(tok);
    } else if (!strncmp(line, "obs ", 4) && r->nval < AB_MAX_ROWS) {
        char name[AB_OBS_NAME], v[64], h[64];
        int nb;
        if (sscanf(line + 4, "%95s %63s %63s %d", name, v, h, &nb) == 4) {
            ab_value *x = &r->val[r->nval++];
            snprintf(x->name, sizeof x->name, "%s", name);
            x->value = get_num(v);
            x->half = get_num(h);
            x->nb = nb;
        }
    } else if (!strcmp(line, "end"))
        *end = 1;
}

int ab_read_result(const char *path, uint64_t key, ab_result *r)
{
    memset(r, 0, sizeof *r);
    FILE *f = fopen(path, "r");
    if (!f)
        return -1;
    char line[GR_DIAG_MSG + 64], want[64];
    snprintf(want, sizeof want, "key %016llx\n", (unsigned long long)key);
    int ok = fgets(line, sizeof line, f) && !strcmp(line, "granite-ab-result 1\n") &&
             fgets(line, sizeof line, f) && !strcmp(line, want), end = 0;
    while (ok && !end && fgets(line, sizeof line, f))
        read_line(line, r, &end);
    fclose(f);
    r->done = ok && end;
    return r->done ? 0 : -1;
}

/* ---- the jobs --------------------------------------------------------------------------- */

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int fail(ab_result *r, const gr_diag *d)
{
    snprintf(r->error, sizeof r->error, "%s", d->msg[0] ? d->msg : "unknown error");
    for (char *p = r->error; *p; p++)   /* one line of the result file */
        *p = *p == '\n' ? ' ' : *p;
    r->rc = cli_exit_code(d->status ? d->status : GR_ERR_INVALID);
    return r->rc;
}

/* the scenario of variant v (NULL: the base) for replicate `seed`, built */
static int build(const ab_config *c, gr_registry *reg, const ab_variant *v, int seed,
                 const char *cache, FILE *log, gr_scenario **sc, gr_run **run, gr_diag *d)
{
    const char *sets[2 * AB_MAX_SETS + 1];
    int n;
    ab_sets(c, v, sets, &n);
    gr_run_options opt = {.force = c->force, .threads = c->threads, .log = log};
    cli_options(&opt);
    opt.cache_dir = cache;
    opt.cache_refresh = 0;   /* the comparison's packings are its own folder's */
    *sc = NULL;
    *run = NULL;
    int rc = gr_scenario_load(c->scenario, NULL, sets, n, sc, d);
    if (!rc)
        rc = gr_scenario_shift_seeds(*sc, seed, d);
    if (!rc)
        rc = gr_run_create(*sc, reg, &opt, run, d);
    return rc;
}

static void close_run(gr_scenario *sc, gr_run *run)
{
    gr_run_destroy(run);
    gr_scenario_free(sc);
}

static FILE *open_log(const char *result_path)
{
    char path[4300];
    snprintf(path, sizeof path, "%.*s.log", (int)strcspn(result_path, "."), result_path);
    FILE *f = fopen(path, "w");
    return f ? f : stderr;
}

/* the base scenario of replicate `seed` up to the end of its packing stage: made, or found
 * in DIR/packings */
static int pack(const ab_config *c, gr_registry *reg, int seed, FILE *log, gr_scenario **sc,
                gr_run **run, gr_diag *d)
{
    int rc = build(c, reg, NULL, seed, c->packings, log, sc, run, d);
    return rc ? rc : gr_run_execute_until(*run, c->packing_stage + 1, d);
}

int ab_job_pack(const ab_config *c, gr_registry *reg, int seed, const char *marker,
                uint64_t key)
{
    ab_result r = {0};
    FILE *log = open_log(marker);
    gr_diag d = {0};
    gr_scenario *sc;
    gr_run *run;
    double t0 = now();
    if (pack(c, reg, seed, log, &sc, &run, &d)) {
        fail(&r, &d);
    } else {
        double wall;
        gr_run_loop_time(run, &wall, &r.cpu_s, &r.psteps);
        r.steps = (double)gr_sim_steps(gr_run_sim(run));
    }
    r.wall_s = now() - t0;
    close_run(sc, run);
    if (log != stderr)
        fclose(log);
    return write_result(marker, key, &r) ? EXIT_IO : r.rc;
}

/* the variant's run, from the shared packing or its own */
static int start_run(const ab_config *c, gr_registry *reg, const ab_variant *v, int seed,
                     FILE *log, gr_scenario **sc, gr_run **run, ab_rec **rec, gr_diag *d)
{
    int shared = !v->own_packing && c->packing_stage >= 0;
    int rc = build(c, reg, v, seed, shared || c->packing_stage < 0 ? NULL : c->packings, log,
                   sc, run, d);
    ab_rec *r = rc ? NULL : calloc(1, sizeof *r);
    if (!rc && !r)
        rc = gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
    if (rc)
        return rc;
    *rec = r;   /* the run's from here on: it frees it */
    r->stage = c->nstages - 1;
    r->threshold = c->settle_ke;
    for (int k = 0; k < c->nspecs; k++)
        r->want_flow |= !strcmp(c->specs[k], "flow") || !strcmp(c->specs[k], "circulation") ||
                        !strcmp(c->specs[k], "core_ratio") || !strncmp(c->specs[k], "centre", 6);
    if ((rc = gr_run_observe(*run, &ab_observer, r, d)) || !shared)
        return rc;
    gr_scenario *bs;
    gr_run *base;
    rc = pack(c, reg, seed, log, &bs, &base, d);
    if (!rc)
        rc = gr_run_adopt(*run, base, d);
    close_run(bs, base);
    return rc;
}

int ab_job_run(const ab_config *c, gr_registry *reg, int variant, int seed, const char *path,
               uint64_t key)
{
    ab_result r = {0};
    FILE *log = open_log(path);
    gr_diag d = {0};
    gr_scenario *sc = NULL;
    gr_run *run = NULL;
    ab_rec *rec = NULL;
    double t0 = now();
    int rc = start_run(c, reg, &c->v[variant], seed, log, &sc, &run, &rec, &d);
    double t1 = now();
    if (!rc)
        rc = gr_run_execute(run, &d);
    r.wall_s = now() - t0;
    r.pack_s = t1 - t0;
    if (rc) {
        fail(&r, &d);
    } else {
        double wall, cpu, ps;
        gr_run_loop_time(run, &wall, &cpu, &ps);
        r.cpu_s = cpu;
        r.psteps = ps;
        r.steps = (double)gr_sim_steps(gr_run_sim(run));
        observables(c, rec, gr_run_sim(run), &r);
    }
    close_run(sc, run);
    if (log != stderr)
        fclose(log);
    return write_result(path, key, &r) ? EXIT_IO : r.rc;
}
