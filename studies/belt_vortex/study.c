/* The belt-vortex study as an observer of a run: at the start of the recorded stage (by
 * default the last) it picks a dozen particles to track and sizes a velocity grid; at every
 * output instant of that stage it samples the wall stresses, the tracks, the velocity field
 * and, at equal intervals, a coloured-layer snapshot; at the stage's end it writes
 * tracks.csv, the figures and report.md (report.c). 2D scenes only. */
#include "record.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

enum { P_RECORD, P_SNAPSHOTS, P_PICTURE };

static const gr_param_spec spec[] = {
    {.name = "record", .type = GR_PARAM_STRING, .unit = "", .min = 0, .max = -1,
     .doc = "the stage recorded (default: the last)"},
    {.name = "snapshots", .type = GR_PARAM_INT, .unit = "1", .def = 6, .min = 0, .max = 100,
     .doc = "coloured-layer snapshots at equal intervals of the recorded stage"},
    {.name = "picture_size", .type = GR_PARAM_VECTOR, .unit = "px", .min = 0, .max = -1,
     .doc = "[width, height] of the pictures, each clamped to [200, 4000] and [150, 4000] "
            "(default [900, 520])"},
    {.name = NULL}
};

void bv_record_free(bv_record *r)
{
    if (!r)
        return;
    free(r->track_id);
    free(r->txy);
    free(r->t);
    gr_flow_field_free(r->flow);
    for (int w = 0; w < BV_MAXW; w++) {
        free(r->sn[w]);
        free(r->tau[w]);
        free(r->fn[w]);
        free(r->fy[w]);
        free(r->tq[w]);
    }
    free(r);
}

static void study_destroy(void *self)
{
    bv_study *s = self;
    if (!s)
        return;
    bv_record_free(s->rec);
    free(s->record_name);
    free(s);
}

static int study_create(const gr_params *p, gr_run *run, void **self, gr_diag *d)
{
    (void)run;
    bv_study *s = calloc(1, sizeof *s);
    if (!s)
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
    const gr_value *v = p->v;
    if (v[P_RECORD].str && !(s->record_name = strdup(v[P_RECORD].str))) {
        study_destroy(s);
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
    }
    s->snapshots = (int)v[P_SNAPSHOTS].num;
    s->w = 900;
    s->h = 520;
    if (v[P_PICTURE].vec) {
        if (v[P_PICTURE].vec_len != 2) {
            study_destroy(s);
            return gr_diag_set(d, GR_ERR_INVALID, "%s: study 'belt_vortex': 'picture_size' "
                               "must be [width, height]", p->where ? p->where : "");
        }
        s->w = (int)fmax(200, fmin(4000, v[P_PICTURE].vec[0]));
        s->h = (int)fmax(150, fmin(4000, v[P_PICTURE].vec[1]));
    }
    *self = s;
    return GR_OK;
}

/* the stage the study records: by name, else the last */
static int recorded_stage(const bv_study *s, const gr_run *run)
{
    int n = gr_run_stage_count(run);
    for (int k = 0; s->record_name && k < n; k++)
        if (!strcmp(gr_run_stage_name(run, k), s->record_name))
            return k;
    return n - 1;
}

static int grow(bv_record *r)
{
    if (r->nsamp < r->cap)
        return GR_OK;
    int cap = r->cap ? 2 * r->cap : 64;
    double **arrs[] = {&r->t, &r->txy};
    size_t per[] = {1, 2 * (size_t)r->ntrack};
    for (int k = 0; k < 2; k++) {
        double *q = realloc(*arrs[k], (size_t)cap * per[k] * sizeof(double));
        if (!q)
            return GR_ERR_NOMEM;
        *arrs[k] = q;
    }
    for (int w = 0; w < BV_MAXW; w++) {
        double **s[] = {&r->sn[w], &r->tau[w], &r->fn[w], &r->fy[w], &r->tq[w]};
        for (int k = 0; k < 5; k++) {
            double *q = realloc(*s[k], (size_t)cap * sizeof(double));
            if (!q)
                return GR_ERR_NOMEM;
            *s[k] = q;
        }
    }
    r->cap = cap;
    return GR_OK;
}

static void pick_tracks(bv_record *r, const gr_sim *sim)
{
    /* a 4 x 3 grid of seeds over the inner part of the packing, nearest particle each */
    int nx = 4, ny = 3;
    const double *x = gr_sim_field(sim, GR_FIELD_POSITION, 0);
    const double *y = gr_sim_field(sim, GR_FIELD_POSITION, 1);
    const int32_t *ids = gr_sim_ids(sim);
    r->ntrack = 0;
    for (int j = 0; j < ny; j++)
        for (int i = 0; i < nx; i++) {
            double sx = r->box[0] + (r->box[2] - r->box[0]) * (0.15 + 0.7 * i / (nx - 1.0));
            double sy = r->box[1] + (r->box[3] - r->box[1]) * (0.15 + 0.7 * j / (ny - 1.0));
            double best = INFINITY;
            int32_t id = -1;
            for (size_t q = 0; q < gr_sim_count(sim); q++) {
                double d2 = pow(x[q] - sx, 2) + pow(y[q] - sy, 2);
                if (d2 < best) {
                    best = d2;
                    id = ids[q];
                }
            }
            if (id >= 0)
                r->track_id[r->ntrack++] = id;
        }
}

/* the box the pictures and the velocity grid cover, and the weight of the material */
static void measure_box(bv_record *r, const gr_sim *sim)
{
    const double *x = gr_sim_field(sim, GR_FIELD_POSITION, 0);
    const double *y = gr_sim_field(sim, GR_FIELD_POSITION, 1);
    const double *rad = gr_sim_field(sim, GR_FIELD_RADIUS, 0);
    const double *m = gr_sim_field(sim, GR_FIELD_MASS, 0);
    double g[3];
    gr_sim_gravity(sim, g);
    r->box[0] = r->box[1] = INFINITY;
    r->box[2] = r->box[3] = -INFINITY;
    for (size_t i = 0; i < gr_sim_count(sim); i++) {
        r->box[0] = fmin(r->box[0], x[i] - rad[i]);
        r->box[1] = fmin(r->box[1], y[i] - rad[i]);
        r->box[2] = fmax(r->box[2], x[i] + rad[i]);
        r->box[3] = fmax(r->box[3], y[i] + rad[i]);
        r->weight += m[i] * sqrt(g[0] * g[0] + g[1] * g[1]);
        r->rmax = fmax(r->rmax, rad[i]);
    }
    r->box[1] = fmin(r->box[1], gr_sim_floor_level(sim));
    /* headroom: the driven material piles up against one wall */
    r->box[3] += 0.35 * (r->box[3] - r->box[1]);
}

/* What the box pictures mark: each belt wall of the recorded stage (law "belt" with an
 * axis-aligned normal) with the direction its surface runs and its speed in that stage (the
 * stage's override, else the wall's own; a piecewise profile's last speed), as the scenario
 * gives them to the belt boundary; and the corners A-D when the walls AB, BC and CD exist. */
static void scene_marks(bv_record *r, const gr_run *run, int stage)
{
    const gr_scenario *sc = gr_run_scenario(run);
    const gr_sim *sim = gr_run_sim((gr_run *)run);
    bv_scene_marks *mk = &r->marks;
    int named = 0;
    char key[200];
    for (int w = 0; w < gr_sim_wall_count(sim); w++) {
        gr_wall_stats st;
        gr_sim_wall_stats(sim, w, &st);
        named += !strcmp(st.name, "AB") || !strcmp(st.name, "BC") || !strcmp(st.name, "CD");
        snprintf(key, sizeof key, "walls.[%d].law", w);
        const char *law = gr_scenario_string(sc, key);
        if (!law || strcmp(law, "belt") || mk->nbelts >= 4)
            continue;
        bv_belt *b = &mk->belts[mk->nbelts];
        double n[3] = {0}, t[3] = {0}, sp[64];
        snprintf(key, sizeof key, "walls.[%d].normal", w);
        if (gr_scenario_numbers(sc, key, n, 3) < 2)
            continue;
        double ln = hypot(n[0], n[1]);
        if (!(ln > 0))
            continue;
        n[0] /= ln, n[1] /= ln;
        /* direction, else tangent, else the belt's default tangent (n_y, -n_x) */
        snprintf(key, sizeof key, "walls.[%d].direction", w);
        int got = gr_scenario_numbers(sc, key, t, 3);
        snprintf(key, sizeof key, "walls.[%d].tangent", w);
        if (got < 2)
            got = gr_scenario_numbers(sc, key, t, 3);
        if (got < 2)
            t[0] = n[1], t[1] = -n[0];
        double dn = t[0] * n[0] + t[1] * n[1];   /* projected onto the wall */
        t[0] -= dn * n[0], t[1] -= dn * n[1];
        double lt = hypot(t[0], t[1]);
        if (!(lt > 0))
            continue;
        double speed = 0;
        const char *keys[2] = {"stages.[%d].walls.%s.", "walls.[%d]."};
        for (int k = 0; k < 2; k++) {
            char base[160];
            if (k == 0)
                snprintf(base, sizeof base, keys[0], stage, st.name);
            else
                snprintf(base, sizeof base, keys[1], w);
            snprintf(key, sizeof key, "%sspeeds", base);
            int ns = gr_scenario_numbers(sc, key, sp, 64);
            if (ns > 0 && ns <= 64) {
                speed = sp[ns - 1];
                break;
            }
            snprintf(key, sizeof key, "%sspeed", base);
            if (gr_scenario_numbers(sc, key, &speed, 1) == 1)
                break;
        }
        snprintf(b->name, sizeof b->name, "%s", st.name);
        b->normal[0] = n[0], b->normal[1] = n[1];
        b->dir[0] = t[0] / lt, b->dir[1] = t[1] / lt;
        b->speed = speed;
        mk->nbelts++;
    }
    mk->corners = named == 3;
}

static int record_begin(bv_study *s, gr_run *run, int stage, gr_diag *d)
{
    gr_sim *sim = gr_run_sim(run);
    if (gr_sim_dim(sim) != 2 || !gr_run_out_dir(run) || gr_sim_count(sim) == 0)
        return GR_OK;
    bv_record *r = calloc(1, sizeof *r);
    if (!r || !(r->track_id = calloc(12, sizeof *r->track_id))) {
        free(r);
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
    }
    r->stage = stage;
    r->nsnap = s->snapshots;
    r->w = s->w;
    r->h = s->h;
    measure_box(r, sim);
    scene_marks(r, run, stage);
    /* square cells of about 4 particle diameters (a few dozen particles each), at least 8
     * across so the gradients have interior cells */
    double cell = fmin(8 * r->rmax, (r->box[2] - r->box[0]) / 8);
    int rc = gr_flow_field_new(r->box, cell, &r->flow, d);
    pick_tracks(r, sim);
    r->t0 = gr_sim_time(sim);
    s->rec = r;
    return rc;
}

static int on_stage_begin(void *self, gr_run *run, int stage, int resumed, gr_diag *d)
{
    bv_study *s = self;
    if (stage != recorded_stage(s, run) || s->rec)
        return GR_OK;
    /* resumed without a record: the checkpoint was written by a granite that kept none */
    int rc = record_begin(s, run, stage, d);
    if (!rc && s->rec && resumed)
        fprintf(gr_run_log(run), "granite: note: the figures and report of stage '%s' cover "
                "the part after the resume (t >= %g s); walls.csv and the frames are whole\n",
                gr_run_stage_name(run, stage), gr_sim_time(gr_run_sim(run)));
    return rc;
}

static int walls_kept(gr_run *run)
{
    int n = gr_sim_wall_count(gr_run_sim(run));
    return n < BV_MAXW ? n : BV_MAXW;
}

/* the record into the run's checkpoint, so a resumed run's report covers the whole stage */
static int on_save(void *self, gr_run *run, void **data, size_t *n, gr_diag *d)
{
    const bv_study *s = self;
    return bv_record_save(s->rec, walls_kept(run), data, n, d);
}

static int on_restore(void *self, gr_run *run, const void *data, size_t n, gr_diag *d)
{
    bv_study *s = self;
    bv_record *r = NULL;
    int rc = bv_record_load(data, n, "checkpoint", &r, d);
    if (!rc && r && r->stage >= gr_run_stage_count(run)) {
        rc = gr_diag_set(d, GR_ERR_INVALID, "checkpoint: the belt_vortex record names stage "
                         "%d, the run has %d", r->stage, gr_run_stage_count(run));
        bv_record_free(r);
        return rc;
    }
    if (!rc) {
        bv_record_free(s->rec);
        s->rec = r;
    }
    return rc;
}

static void sample_tracks(bv_record *r, const gr_sim *sim)
{
    double *q = r->txy + (size_t)r->nsamp * 2 * (size_t)r->ntrack;
    const double *x = gr_sim_field(sim, GR_FIELD_POSITION, 0);
    const double *y = gr_sim_field(sim, GR_FIELD_POSITION, 1);
    const int32_t *ids = gr_sim_ids(sim);
    for (int k = 0; k < r->ntrack; k++) {
        q[2 * k] = q[2 * k + 1] = NAN;
        for (size_t i = 0; i < gr_sim_count(sim); i++)
            if (ids[i] == r->track_id[k]) {
                q[2 * k] = x[i];
                q[2 * k + 1] = y[i];
                break;
            }
    }
}

static int snapshot(bv_record *r, gr_run *run, gr_diag *d)
{
    gr_sim *sim = gr_run_sim(run);
    double dur = gr_run_stage_duration(run, r->stage), t = gr_sim_time(sim);
    double next = r->t0 + (r->nsnap > 1 ? dur * r->snaps_done / (r->nsnap - 1) : 0);
    if (r->snaps_done >= r->nsnap || t < next - 0.5 * gr_sim_dt(sim))
        return GR_OK;
    char path[4200], cap[200];
    snprintf(path, sizeof path, "%s/fig3_layers_%d.png", gr_run_out_dir(run), r->snaps_done);
    snprintf(cap, sizeof cap, "coloured layers at %.2f s of stage '%s' (run time %.2f s), "
             "%zu particles", t - r->t0, gr_run_stage_name(run, r->stage), t, gr_sim_count(sim));
    r->snaps_done++;
    return bv_fig_layers(sim, r->box, &r->marks, cap, path, r->w, r->h, d);
}

static int on_tick(void *self, gr_run *run, gr_diag *d)
{
    bv_study *s = self;
    bv_record *r = s->rec;
    gr_sim *sim = gr_run_sim(run);
    double t = gr_sim_time(sim);
    /* one sample an instant: the stage's end may be an output instant already sampled
     * (the record keeps stage time: compare it as such) */
    if (!r || (r->nsamp > 0 && r->t[r->nsamp - 1] == t - r->t0))
        return GR_OK;
    if (grow(r))
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory recording the run");
    r->t[r->nsamp] = t - r->t0;
    for (int w = 0; w < gr_sim_wall_count(sim) && w < BV_MAXW; w++) {
        gr_wall_stats st;
        gr_sim_wall_stats(sim, w, &st);
        r->sn[w][r->nsamp] = st.sigma_n;
        r->tau[w][r->nsamp] = st.tau;
        r->fn[w][r->nsamp] = st.fn;
        r->fy[w][r->nsamp] = st.force[1];
        r->tq[w][r->nsamp] = st.torque;
    }
    sample_tracks(r, sim);
    int rc = gr_flow_field_sample(r->flow, sim, d);
    r->nsamp++;
    return rc ? rc : snapshot(r, run, d);
}

/* the recorded stage's last instant belongs to its record */
static int on_end_tick(void *self, int stage)
{
    const bv_study *s = self;
    return s->rec && s->rec->stage == stage;
}

/* tracks.csv: the tracked particles at every sample, in run time like every output */
static int write_tracks(gr_run *run, const bv_record *r, gr_diag *d)
{
    char path[4200];
    snprintf(path, sizeof path, "%s/tracks.csv", gr_run_out_dir(run));
    FILE *f = fopen(path, "w");
    if (!f)
        return gr_diag_set(d, GR_ERR_IO, "cannot write %s", path);
    fprintf(f, "time_s,id,x_m,y_m\n");
    for (int k = 0; k < r->nsamp; k++)
        for (int q = 0; q < r->ntrack; q++)
            fprintf(f, "%.9g,%d,%.9g,%.9g\n", r->t0 + r->t[k], r->track_id[q],
                    r->txy[((size_t)k * r->ntrack + q) * 2],
                    r->txy[((size_t)k * r->ntrack + q) * 2 + 1]);
    int bad = ferror(f);
    return fclose(f) || bad ? gr_diag_set(d, GR_ERR_IO, "cannot write %s", path) : GR_OK;
}

static int on_stage_end(void *self, gr_run *run, int stage, gr_diag *d)
{
    bv_study *s = self;
    if (!s->rec || s->rec->stage != stage)
        return GR_OK;
    int rc = s->rec->nsamp >= 2 ? write_tracks(run, s->rec, d) : GR_OK;
    if (!rc && s->rec->nsamp >= 2)
        rc = bv_report(run, s->rec, d);
    if (!rc && s->rec->nsamp >= 2)
        fprintf(gr_run_log(run), "granite: wrote %s/report.md and figures\n",
                gr_run_out_dir(run));
    return rc;
}

static const gr_observer observer = {
    .name = "belt_vortex",
    .stage_begin = on_stage_begin,
    .tick = on_tick,
    .stage_end = on_stage_end,
    .end_tick = on_end_tick,
    .destroy = study_destroy,
    .needs_wall_totals = 1,
    .save = on_save,
    .restore = on_restore,
};

const gr_study gr_belt_vortex_study = {
    .name = "belt_vortex",
    .summary = "the vortex flow in a box of belt walls (Klishin & Revuzhenko 2015): record, "
               "figures, report",
    .params = spec,
    .create = study_create,
    .observer = &observer,
};

/* what the study writes into a run's folder (report.c, study.c; compare.c into DIR_B), so
 * a run that replaces another in its folder removes them: never a report of another run */
const char *const gr_belt_vortex_files[] = {"tracks.csv", "report.md", "summary.csv",
                                            "fig3_layers_*.png",
                                            "fig4_trajectories.png", "fig5_stresses.png",
                                            "compare.md", NULL};
