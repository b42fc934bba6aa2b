/* The belt-vortex study's outputs at the end of its record: the figures (the
 * paper's Figs. 4 and 5; Fig. 3's snapshots are drawn as the record goes) and report.md
 * with the checks of the reference problem (SPEC.md) and their measured values. */
#include "record.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static int wall_index(const gr_sim *sim, const char *name)
{
    for (int w = 0; w < gr_sim_wall_count(sim) && w < BV_MAXW; w++) {
        gr_wall_stats st;
        gr_sim_wall_stats(sim, w, &st);
        if (!strcmp(st.name, name))
            return w;
    }
    return -1;
}

static const char *wall_label(const gr_sim *sim, int w)
{
    gr_wall_stats st;
    gr_sim_wall_stats(sim, w, &st);
    return st.name;
}

static int draw(gr_run *run, const bv_record *r, gr_diag *d)
{
    const gr_sim *sim = gr_run_sim(run);
    const char *dir = gr_run_out_dir(run);
    char path[4200], cap[256];
    /* tracks: transpose to [track][sample] for the figure */
    double *xy = malloc((size_t)r->ntrack * r->nsamp * 2 * sizeof *xy + 1);
    if (!xy)
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
    for (int q = 0; q < r->ntrack; q++)
        for (int k = 0; k < r->nsamp; k++)
            for (int c = 0; c < 2; c++)
                xy[((size_t)q * r->nsamp + k) * 2 + c] = r->txy[((size_t)k * r->ntrack + q) * 2 + c];
    snprintf(path, sizeof path, "%s/fig4_trajectories.png", dir);
    snprintf(cap, sizeof cap, "trajectories, run time %.2f to %.2f s (stage '%s')",
             r->t0 + r->t[0], r->t0 + r->t[r->nsamp - 1], gr_run_stage_name(run, r->stage));
    int rc = bv_fig_tracks(xy, r->track_id, r->ntrack, r->nsamp, r->box, &r->marks, cap, path,
                           r->w, r->h, d);
    free(xy);
    const double *sn[BV_MAXW], *tau[BV_MAXW];
    const char *names[BV_MAXW];
    int nw = 0;
    /* the paper's numbering: 1 = BC, 2 = AB, 3 = CD, then any other walls */
    const char *order[] = {"BC", "AB", "CD"};
    int used[BV_MAXW] = {0};
    for (int k = 0; k < 3; k++) {
        int w = wall_index(sim, order[k]);
        if (w >= 0) {
            used[w] = 1;
            sn[nw] = r->sn[w], tau[nw] = r->tau[w], names[nw++] = wall_label(sim, w);
        }
    }
    for (int w = 0; w < gr_sim_wall_count(sim) && w < BV_MAXW; w++)
        if (!used[w])
            sn[nw] = r->sn[w], tau[nw] = r->tau[w], names[nw++] = wall_label(sim, w);
    int floor = wall_index(sim, "BC");
    double L = floor >= 0 ? gr_sim_wall_measure_length(sim, floor) : 0;
    snprintf(path, sizeof path, "%s/fig5_stresses.png", dir);
    double *tr = rc ? NULL : malloc((size_t)r->nsamp * sizeof *tr);   /* in run time */
    if (!rc && !tr)
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
    for (int k = 0; !rc && k < r->nsamp; k++)
        tr[k] = r->t0 + r->t[k];
    if (!rc)
        rc = bv_fig_stresses(tr, r->nsamp, sn, tau, names, nw, L > 0 ? r->weight / L : 0,
                             path, r->w, r->h + 160, d);
    free(tr);
    return rc;
}

/* ---- the checks, each a mean over the steady window with its 95 % interval ------------
 *
 * The steady window is the record's last three quarters (the paper's stresses settle within
 * the first; the trend check below tests that they did). It is cut into batches at least
 * twice the longest integrated autocorrelation time of the walls' normal stresses, so the
 * batch means are close to independent; each quantity is evaluated per batch (a ratio from
 * the batch's means) and its interval is Student's t over the batches. */

#define WINDOW_FROM 0.25     /* of the record's duration */

typedef struct window {
    int from, n;             /* samples [from, from + n) */
    int nb;                  /* batches (0: too short for intervals) */
    double tau;              /* the longest correlation time, samples */
    double len;              /* batch length, samples */
} window;

static window steady_window(const gr_sim *sim, const bv_record *r)
{
    window w = {0};
    double t_end = r->t[r->nsamp - 1];
    while (w.from < r->nsamp - 1 && r->t[w.from] < WINDOW_FROM * t_end)
        w.from++;
    w.n = r->nsamp - w.from;
    w.tau = 1;
    for (int k = 0; k < gr_sim_wall_count(sim) && k < BV_MAXW; k++) {
        double tk = gr_observe_correlation_time(r->sn[k] + w.from, w.n);
        w.tau = isfinite(tk) && tk > w.tau ? tk : w.tau;
    }
    w.nb = gr_observe_batch_count(w.n, 2 * w.tau);
    w.len = w.nb ? (double)w.n / w.nb : 0;
    return w;
}

/* batch b's samples [lo, hi) of the window */
static void batch_range(const window *w, int b, int *lo, int *hi)
{
    *lo = w->from + (int)((long)w->n * b / w->nb);
    *hi = w->from + (int)((long)w->n * (b + 1) / w->nb);
}

/* the window's mean of series x and its interval over the batch means */
static gr_interval series_interval(const window *w, const double *x)
{
    double bm[20];
    if (!w->nb)
        return (gr_interval){.mean = gr_observe_mean(x, w->from, w->from + w->n), .half = NAN};
    gr_observe_batch_means(x + w->from, w->n, w->nb, bm);
    return gr_observe_interval(bm, w->nb);
}

/* per batch: num / den of the two series' batch means, scaled */
static gr_interval ratio_interval(const window *w, const double *num, const double *den,
                                  double scale)
{
    double v[20];
    if (!w->nb)
        return (gr_interval){.mean = scale * gr_observe_mean(num, w->from, w->from + w->n) /
                                     gr_observe_mean(den, w->from, w->from + w->n), .half = NAN};
    for (int b = 0; b < w->nb; b++) {
        int lo, hi;
        batch_range(w, b, &lo, &hi);
        v[b] = scale * gr_observe_mean(num, lo, hi) / gr_observe_mean(den, lo, hi);
    }
    return gr_observe_interval(v, w->nb);
}

static void fmt_iv(char *buf, size_t n, const char *fmt, gr_interval iv)
{
    char m[32], h[32];
    snprintf(m, sizeof m, fmt, iv.mean);
    snprintf(h, sizeof h, fmt, iv.half);
    if (isfinite(iv.half))
        snprintf(buf, n, "%s +- %s", m, h);
    else
        snprintf(buf, n, "%s (no interval)", m);
}

static void check_row(FILE *f, const char *check, const char *criterion, const char *value,
                      int verdict)
{
    fprintf(f, "| %s | %s | %s | %s |\n", check, criterion, value,
            verdict > 0 ? "pass" : verdict == 0 ? "FAIL" : "info");
}

/* One measured number for summary.csv (read by scripts: bench/, granite ab): its mean,
 * the half-width of its 95 % interval (empty where the window has no batches) and how the
 * window was cut, so a reader can tell an interval from a missing one. */
static void put(FILE *csv, const window *w, const bv_record *r, const char *name,
                const char *unit, gr_interval iv)
{
    if (!isfinite(iv.mean))
        return;
    fprintf(csv, "%s,%.9g,", name, iv.mean);
    if (isfinite(iv.half))
        fprintf(csv, "%.9g", iv.half);
    fprintf(csv, ",%s,%d,%.2f,%.6g\n", unit, w->nb, w->len, r->t0 + r->t[w->from]);
}

/* Steadiness that is not judged against its own mean: the least-squares trend of each
 * wall's sigma_n over the window's batch means, as a drift over the whole window. Fails
 * where a drift of more than 10 % of the mean is found on some wall. */
static void check_steady(FILE *f, FILE *csv, const gr_sim *sim, const bv_record *r, const window *w)
{
    char v[600] = "", one[200];
    int ok = w->nb > 0;
    double T = r->t[r->nsamp - 1] - r->t[w->from];
    for (int k = 0; k < gr_sim_wall_count(sim) && k < BV_MAXW && w->nb; k++) {
        double bm[20], bt[20];
        gr_observe_batch_means(r->sn[k] + w->from, w->n, w->nb, bm);
        gr_observe_batch_means(r->t + w->from, w->n, w->nb, bt);
        gr_interval slope = gr_observe_trend(bt, bm, w->nb);
        double mean = gr_observe_mean(bm, 0, w->nb), drift = slope.mean * T / mean;
        ok &= fabs(drift) <= 0.10;
        snprintf(one, sizeof one, "drift_sigma_n_%s", wall_label(sim, k));
        put(csv, w, r, one, "1", (gr_interval){.mean = drift, .half = fabs(slope.half * T / mean)});
        snprintf(one, sizeof one, "%s%s %+.1f +- %.1f %%", k ? "; " : "", wall_label(sim, k),
                 100 * drift, 100 * fabs(slope.half * T / mean));
        strncat(v, one, sizeof v - strlen(v) - 1);
    }
    check_row(f, "wall stresses steady", "the trend of each wall's sigma_n over the window "
              "drifts by at most 10 % of its mean (drift over the window, 95 % interval)",
              w->nb ? v : "window too short for batches", w->nb ? ok : -1);
}

static void check_ratio(FILE *f, FILE *csv, const gr_sim *sim, const bv_record *r, const window *w)
{
    int ab = wall_index(sim, "AB"), cd = wall_index(sim, "CD");
    if (ab < 0 || cd < 0)
        return;
    char v[400], iv[100], a[100], c[100];
    gr_interval q = ratio_interval(w, r->sn[cd], r->sn[ab], 1.0);
    gr_interval qc = series_interval(w, r->sn[cd]), qa = series_interval(w, r->sn[ab]);
    fmt_iv(iv, sizeof iv, "%.3f", q);
    fmt_iv(c, sizeof c, "%.4g", qc);
    fmt_iv(a, sizeof a, "%.4g", qa);
    put(csv, w, r, "sigma_n_CD_over_AB", "1", q);
    put(csv, w, r, "sigma_n_CD", "N/m", qc);
    put(csv, w, r, "sigma_n_AB", "N/m", qa);
    snprintf(v, sizeof v, "%s (CD %s N/m, AB %s N/m)", iv, c, a);
    check_row(f, "sigma_n(CD) / sigma_n(AB)", "mean in [1.5, 2.0] (paper, finding 4)", v,
              q.mean >= 1.5 && q.mean <= 2.0);
}

static void check_floor(FILE *f, FILE *csv, const gr_sim *sim, const bv_record *r, const window *w)
{
    int bc = wall_index(sim, "BC");
    if (bc < 0)
        return;
    double *ones = malloc((size_t)r->nsamp * sizeof *ones);
    if (!ones)
        return;
    for (int k = 0; k < r->nsamp; k++)
        ones[k] = r->weight;
    char v[300], iv[100];
    gr_interval share = ratio_interval(w, r->fn[bc], ones, 1.0);
    fmt_iv(iv, sizeof iv, "%.3f", share);
    put(csv, w, r, "floor_share", "1", share);
    snprintf(v, sizeof v, "floor normal force / weight %s (weight %.4g N)", iv, r->weight);
    free(ones);
    check_row(f, "floor share of the weight", "printed: the belts' friction on AB (moving "
              "down) adds load, on CD (moving up) lifts it", v, -1);
}

/* The flow per batch: the vortex centre must sit in the interior (farther than 15 % of the
 * box's width from its sides and floor: a flow of mere shear layers along the belts has its
 * stream-function extremum at a wall), and the core must deform less than the material
 * around it outside the belts' shear layers (cells within EDGE of the sides and floor left
 * out). Either could fail; the circulation's sense is printed, not judged, since the belts
 * impose it. */
#define CORE_LEVEL 0.6
#define EDGE_CELLS 2
static void check_flow(FILE *f, FILE *csv, const bv_record *r, const window *w)
{
    int nb = w->nb ? w->nb : 1;
    double cx[20], cy[20], ratio[20], circ[20];
    int valid = 1;
    for (int b = 0; b < nb; b++) {
        int lo = w->from, hi = w->from + w->n;
        if (w->nb)
            batch_range(w, b, &lo, &hi);
        gr_vortex vx = gr_flow_field_vortex(r->flow, lo, hi, CORE_LEVEL, EDGE_CELLS);
        valid &= vx.valid;
        cx[b] = vx.cx;
        cy[b] = vx.cy;
        ratio[b] = vx.d_in / vx.d_out;
        circ[b] = vx.circulation;
    }
    if (!valid) {
        check_row(f, "vortex in the interior", "a stream-function extremum", "no flow field "
                  "(too few samples or particles)", 0);
        return;
    }
    double width = r->box[2] - r->box[0], margin = 0.15 * width;
    gr_interval X = gr_observe_interval(cx, nb), Y = gr_observe_interval(cy, nb);
    gr_interval C = gr_observe_interval(circ, nb), Q = gr_observe_interval(ratio, nb);
    char v[400], xs[80], ys[80], cs[80], qs[80];
    fmt_iv(xs, sizeof xs, "%.3f", X);
    fmt_iv(ys, sizeof ys, "%.3f", Y);
    fmt_iv(cs, sizeof cs, "%.3g", C);
    put(csv, w, r, "vortex_x", "m", X);
    put(csv, w, r, "vortex_y", "m", Y);
    put(csv, w, r, "circulation", "m^2/s", C);
    put(csv, w, r, "core_strain_ratio", "1", Q);
    snprintf(v, sizeof v, "centre x %s m, y %s m; circulation %s m^2/s (%s)", xs, ys, cs,
             C.mean > 0 ? "counter-clockwise" : "clockwise");
    int inside = X.mean > r->box[0] + margin && X.mean < r->box[2] - margin &&
                 Y.mean > r->box[1] + margin;
    check_row(f, "vortex in the interior", "the stream-function extremum farther than 15 % "
              "of the box width from the side walls and the floor", v, inside);
    fmt_iv(qs, sizeof qs, "%.2f", Q);
    snprintf(v, sizeof v, isfinite(Q.mean) ? "strain rate inside / outside %s" :
             "no cells outside the core beyond the shear layers: the box is too small for "
             "this check%.0s", qs);
    check_row(f, "flow core deforms little", "core = inside the streamline at 60 % of the "
              "extremum; outside = the rest but the 2 cells along the sides and floor (the "
              "belts' shear layers); mean ratio < 1", v, isfinite(Q.mean) ? Q.mean < 1 : -1);
}

/* Finding 5: the walls' loads add up to a moment on the container. The total z-moment of
 * the forces on all walls about the scenario's moment point, per batch: it must differ
 * from zero (its interval excludes 0). The side walls' shear forces alone are printed. */
static void check_moment(FILE *f, FILE *csv, const gr_sim *sim, const bv_record *r, const window *w)
{
    int nw = gr_sim_wall_count(sim) < BV_MAXW ? gr_sim_wall_count(sim) : BV_MAXW;
    double *m = calloc((size_t)r->nsamp + 1, sizeof *m);
    if (!m || !nw) {
        free(m);
        return;
    }
    for (int k = 0; k < r->nsamp; k++)
        for (int q = 0; q < nw; q++)
            m[k] += r->tq[q][k];
    gr_interval M = series_interval(w, m);
    free(m);
    char v[400], ms[80], ta[80] = "-", tc[80] = "-";
    fmt_iv(ms, sizeof ms, "%.4g", M);
    put(csv, w, r, "overturning_moment", "N m/m", M);
    int ab = wall_index(sim, "AB"), cd = wall_index(sim, "CD");
    if (ab >= 0) {
        gr_interval t = series_interval(w, r->tau[ab]);
        fmt_iv(ta, sizeof ta, "%.4g", t);
        put(csv, w, r, "tau_AB", "N/m", t);
    }
    if (cd >= 0) {
        gr_interval t = series_interval(w, r->tau[cd]);
        fmt_iv(tc, sizeof tc, "%.4g", t);
        put(csv, w, r, "tau_CD", "N/m", t);
    }
    snprintf(v, sizeof v, "moment of all wall loads %s N m per m depth; tau AB %s, CD %s N/m",
             ms, ta, tc);
    check_row(f, "overturning moment", "the moment's interval excludes zero (paper, finding "
              "5)", v, isfinite(M.half) ? fabs(M.mean) > M.half : -1);
}

static void write_checks(FILE *f, FILE *csv, const gr_sim *sim, const bv_record *r)
{
    window w = steady_window(sim, r);
    fprintf(csv, "quantity,mean,half_95,unit,batches,batch_samples,window_from_s\n");
    fprintf(f, "Window: t >= %.3f s of the run (%d samples, the last %.0f %% of the "
            "stage's record). ", r->t0 + r->t[w.from], w.n, 100 * (1 - WINDOW_FROM));
    if (w.nb)
        fprintf(f, "Intervals: 95 %% from %d batch means of %.1f samples each; the longest "
                "integrated correlation time of the walls' sigma_n is %.1f samples, so a batch "
                "spans %.1f of them.\n\n", w.nb, w.len, w.tau, w.len / w.tau);
    else
        fprintf(f, "No intervals: the window holds fewer than 4 batches of twice the walls' "
                "longest correlation time (2 x %.1f samples); a longer stage gives them."
                "\n\n", w.tau);
    fprintf(f, "| check | criterion | measured (mean +- 95 %% interval) | result |\n"
            "|---|---|---|---|\n");
    check_steady(f, csv, sim, r, &w);
    check_ratio(f, csv, sim, r, &w);
    check_floor(f, csv, sim, r, &w);
    check_flow(f, csv, r, &w);
    check_moment(f, csv, sim, r, &w);
}

static int write_report(gr_run *run, const bv_record *r, gr_diag *d)
{
    const gr_sim *sim = gr_run_sim(run);
    char path[4200];
    snprintf(path, sizeof path, "%s/report.md", gr_run_out_dir(run));
    FILE *f = fopen(path, "w");
    if (!f)
        return gr_diag_set(d, GR_ERR_IO, "cannot write %s", path);
    fprintf(f, "# granite run report\n\n%s\n\ngranite %s, plugin ABI %d.%d. Recorded stage: "
            "'%s', %d samples over %.3f s, %zu particles, weight %.4g N.\n\n",
            gr_run_title(run), GRANITE_VERSION, GR_ABI_MAJOR, GR_ABI_MINOR,
            gr_run_stage_name(run, r->stage), r->nsamp, r->t[r->nsamp - 1], gr_sim_count(sim),
            r->weight);
    fprintf(f, "## Settings and plugin chain\n\n```\n");
    gr_run_describe(run, f);
    fprintf(f, "```\n\n## Checks\n\nOne run of a chaotic flow: the intervals are those of "
            "its time averages, not of the flow's variation between packings (for that, "
            "several seeds: `granite ab`).\n\n");
    char cpath[4200];
    snprintf(cpath, sizeof cpath, "%s/summary.csv", gr_run_out_dir(run));
    FILE *csv = fopen(cpath, "w");
    if (!csv) {
        fclose(f);
        return gr_diag_set(d, GR_ERR_IO, "cannot write %s", cpath);
    }
    write_checks(f, csv, sim, r);
    if (fclose(csv)) {
        fclose(f);
        return gr_diag_set(d, GR_ERR_IO, "cannot write %s", cpath);
    }
    fprintf(f, "\n## Figures\n\n![stresses](fig5_stresses.png)\n\n"
            "![trajectories](fig4_trajectories.png)\n\n");
    for (int k = 0; k < r->snaps_done; k++)
        fprintf(f, "![layers %d](fig3_layers_%d.png)\n", k, k);
    fprintf(f, "\nData: walls.csv (stresses over time), tracks.csv (trajectories), "
            "summary.csv (the numbers above with their intervals), particles.pvd (ParaView)."
            "\n");
    return fclose(f) ? gr_diag_set(d, GR_ERR_IO, "cannot write %s", path) : GR_OK;
}

int bv_report(gr_run *run, const bv_record *r, gr_diag *d)
{
    int rc = draw(run, r, d);
    return rc ? rc : write_report(run, r, d);
}
