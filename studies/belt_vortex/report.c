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

/* Steady from sample k on: every window (a tenth of the record) after k has a mean normal
 * stress within 15% of the mean of the record's second half, on every wall. */
#define STEADY_TOL 0.15
static int steady_index(int nwalls, const bv_record *r)
{
    int n = r->nsamp, win = n / 10 > 2 ? n / 10 : 2, first = 0;
    for (int w = 0; w < nwalls && w < BV_MAXW; w++) {
        double ref = gr_observe_mean(r->sn[w], n / 2, n);
        int k = n - win;
        while (k >= 0 && fabs(gr_observe_mean(r->sn[w], k, k + win) - ref) <= STEADY_TOL * fabs(ref))
            k--;
        first = k + 1 > first ? k + 1 : first;
    }
    return first < n ? first : n - 1;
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
    snprintf(cap, sizeof cap, "trajectories over %.2f s (dot: start, arrow: end)",
             r->t[r->nsamp - 1]);
    int rc = bv_fig_tracks(xy, r->ntrack, r->nsamp, r->box, cap, path, r->w, r->h, d);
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
    if (!rc)
        rc = bv_fig_stresses(r->t, r->nsamp, sn, tau, names, nw, L > 0 ? r->weight / L : 0,
                             path, r->w, r->h + 160, d);
    return rc;
}

static void check_row(FILE *f, const char *check, const char *criterion, const char *value,
                      int verdict)
{
    fprintf(f, "| %s | %s | %s | %s |\n", check, criterion, value,
            verdict > 0 ? "pass" : verdict == 0 ? "FAIL" : "info");
}

static void write_checks(FILE *f, const gr_sim *sim, const bv_record *r, int ks)
{
    char v[300];
    double dur = r->t[r->nsamp - 1], ts = r->t[ks];
    fprintf(f, "| check | criterion | measured | result |\n|---|---|---|---|\n");
    snprintf(v, sizeof v, "steady from t = %.3f s (%.0f%% of %.3f s)", ts, 100 * ts / dur, dur);
    check_row(f, "wall stresses settle", "every window of a tenth of the record after t_s "
              "has a mean sigma_n within 15% of the second-half mean, on every wall; "
              "t_s <= half the record", v, ts <= 0.5 * dur);
    int ab = wall_index(sim, "AB"), cd = wall_index(sim, "CD"), bc = wall_index(sim, "BC");
    if (ab >= 0 && cd >= 0) {
        double a = gr_observe_mean(r->sn[ab], ks, r->nsamp), c = gr_observe_mean(r->sn[cd], ks, r->nsamp);
        snprintf(v, sizeof v, "%.3f (CD %.4g N/m, AB %.4g N/m)", c / a, c, a);
        check_row(f, "sigma_n(CD) / sigma_n(AB)", "in [1.5, 2.0] (paper, finding 4)", v,
                  c / a >= 1.5 && c / a <= 2.0);
    }
    if (bc >= 0) {
        double fy = 0;
        for (int w = 0; w < gr_sim_wall_count(sim) && w < BV_MAXW; w++)
            fy += -gr_observe_mean(r->fy[w], ks, r->nsamp);
        double fnb = gr_observe_mean(r->fn[bc], ks, r->nsamp);
        snprintf(v, sizeof v, "floor %.4g N / weight %.4g N = %.3f; all walls carry %.3f of "
                 "the weight", fnb, r->weight, fnb / r->weight, fy / r->weight);
        check_row(f, "floor normal force vs weight", "printed: the belts' friction on AB "
                  "(moving down) adds load, on CD (moving up) lifts it", v, -1);
    }
    gr_vortex vx = gr_flow_field_vortex(r->flow, ks, 0.6);
    if (vx.valid) {
        snprintf(v, sizeof v, "%s, centre (%.3f, %.3f) m, circulation %.3g m^2/s",
                 vx.sense > 0 ? "counter-clockwise" : "clockwise", vx.cx, vx.cy,
                 vx.circulation);
        check_row(f, "vortex", "belts AB down, BC towards C, CD up drive a counter-clockwise "
                  "vortex", v, vx.sense > 0);
        snprintf(v, sizeof v, "mean strain rate %.3g 1/s inside, %.3g 1/s outside (ratio "
                 "%.2f)", vx.d_in, vx.d_out, vx.d_in / vx.d_out);
        check_row(f, "flow core deforms little", "core = inside the streamline at 60% of "
                  "the stream-function extremum; inside/outside < 1", v,
                  vx.d_in < vx.d_out);
    }
    if (ab >= 0 && cd >= 0) {
        double t1 = gr_observe_mean(r->tau[ab], ks, r->nsamp), t2 = gr_observe_mean(r->tau[cd], ks, r->nsamp);
        snprintf(v, sizeof v, "tau AB %.4g N/m, tau CD %.4g N/m", t1, t2);
        check_row(f, "overturning moment", "the side-wall shear stresses act in opposite "
                  "vertical senses (paper, finding 5)", v, -1);
    }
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
    fprintf(f, "```\n\n## Checks\n\n");
    int ks = steady_index(gr_sim_wall_count(sim), r);
    write_checks(f, sim, r, ks);
    fprintf(f, "\n## Figures\n\n![stresses](fig5_stresses.png)\n\n"
            "![trajectories](fig4_trajectories.png)\n\n");
    for (int k = 0; k < r->snaps_done; k++)
        fprintf(f, "![layers %d](fig3_layers_%d.png)\n", k, k);
    fprintf(f, "\nData: walls.csv (stresses over time), tracks.csv (trajectories), "
            "particles.pvd (ParaView).\n");
    return fclose(f) ? gr_diag_set(d, GR_ERR_IO, "cannot write %s", path) : GR_OK;
}

int bv_report(gr_run *run, const bv_record *r, gr_diag *d)
{
    int rc = draw(run, r, d);
    return rc ? rc : write_report(run, r, d);
}
