/* The record of one stage (by default the last): wall stress series, trajectories of a few
 * particles, the velocity field on a grid, coloured-layer snapshots at equal intervals.
 * At the end it draws the figures and writes report.md with the checks of the reference
 * problem (../shared/SPEC.md) and their measured values. 2D scenes only. */
#include "internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define MAXW 16

struct gr_record {
    int stage, ntrack, nsnap, snaps_done, gx, gy, w, h;
    int32_t *track_id;
    double *txy;          /* [sample][track][2] */
    double *t;
    double *sn[MAXW], *tau[MAXW], *fn[MAXW], *fy[MAXW];
    double *u, *v;        /* [sample][cell] mean velocity, NAN where empty */
    int nsamp, cap;
    double box[4], t0, weight, rmax;
};

static int grow(gr_record *r)
{
    if (r->nsamp < r->cap)
        return GR_OK;
    int cap = r->cap ? 2 * r->cap : 64;
    size_t cells = (size_t)r->gx * (size_t)r->gy;
    double **arrs[] = {&r->t, &r->txy, &r->u, &r->v};
    size_t per[] = {1, 2 * (size_t)r->ntrack, cells, cells};
    for (int k = 0; k < 4; k++) {
        double *q = realloc(*arrs[k], (size_t)cap * per[k] * sizeof(double));
        if (!q)
            return GR_ERR_NOMEM;
        *arrs[k] = q;
    }
    for (int w = 0; w < MAXW; w++) {
        double **s[] = {&r->sn[w], &r->tau[w], &r->fn[w], &r->fy[w]};
        for (int k = 0; k < 4; k++) {
            double *q = realloc(*s[k], (size_t)cap * sizeof(double));
            if (!q)
                return GR_ERR_NOMEM;
            *s[k] = q;
        }
    }
    r->cap = cap;
    return GR_OK;
}

static void pick_tracks(gr_record *r, const gr_particles *p)
{
    /* a 4 x 3 grid of seeds over the inner part of the packing, nearest particle each */
    int nx = 4, ny = 3;
    r->ntrack = 0;
    for (int j = 0; j < ny; j++)
        for (int i = 0; i < nx; i++) {
            double sx = r->box[0] + (r->box[2] - r->box[0]) * (0.15 + 0.7 * i / (nx - 1.0));
            double sy = r->box[1] + (r->box[3] - r->box[1]) * (0.15 + 0.7 * j / (ny - 1.0));
            double best = INFINITY;
            int32_t id = -1;
            for (size_t q = 0; q < p->n; q++) {
                double d2 = pow(p->x[0][q] - sx, 2) + pow(p->x[1][q] - sy, 2);
                if (d2 < best) {
                    best = d2;
                    id = p->id[q];
                }
            }
            if (id >= 0)
                r->track_id[r->ntrack++] = id;
        }
}

int gr_record_begin(gr_sim *sim, gr_diag *d)
{
    const config_setting_t *o = config_lookup(&sim->sc->cfg, "output");
    int figures = 1;
    if (o)
        config_setting_lookup_bool(o, "figures", &figures);
    if (!figures || sim->dim != 2 || !sim->opt.out_dir || sim->p.n == 0)
        return GR_OK;
    gr_record *r = calloc(1, sizeof *r);
    if (!r)
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
    r->stage = sim->stage;
    r->nsnap = 6;
    r->w = 900;
    r->h = 520;
    double ns = 6, size[2] = {900, 520};
    int rc = gr_get_number(sim, o, "snapshots", 0, 100, &ns, d);
    if (!rc)
        rc = gr_get_vector(sim, o, "picture_size", 2, size, d);
    r->nsnap = (int)ns;
    r->w = (int)fmax(200, fmin(4000, size[0]));
    r->h = (int)fmax(150, fmin(4000, size[1]));
    const gr_particles *p = &sim->p;
    r->box[0] = r->box[1] = INFINITY;
    r->box[2] = r->box[3] = -INFINITY;
    for (size_t i = 0; i < p->n; i++) {
        r->box[0] = fmin(r->box[0], p->x[0][i] - p->r[i]);
        r->box[1] = fmin(r->box[1], p->x[1][i] - p->r[i]);
        r->box[2] = fmax(r->box[2], p->x[0][i] + p->r[i]);
        r->box[3] = fmax(r->box[3], p->x[1][i] + p->r[i]);
        r->weight += p->m[i] * sqrt(sim->gravity[0] * sim->gravity[0] +
                                    sim->gravity[1] * sim->gravity[1]);
        r->rmax = fmax(r->rmax, p->r[i]);
    }
    r->box[1] = fmin(r->box[1], sim->floor_level);
    /* headroom: the driven material piles up against one wall */
    r->box[3] += 0.35 * (r->box[3] - r->box[1]);
    /* square cells of about 4 particle diameters (a few dozen particles each), at least 8
     * across so the gradients have interior cells */
    double width = r->box[2] - r->box[0];
    double cell = fmin(8 * r->rmax, width / 8);
    r->gx = (int)fmax(8, fmin(200, width / cell));
    r->gy = (int)fmax(4, fmin(200, (r->box[3] - r->box[1]) / cell));
    r->track_id = calloc(12, sizeof *r->track_id);
    pick_tracks(r, p);
    r->t0 = sim->time;
    sim->rec = r;
    return rc;
}

static void sample_field(gr_record *r, const gr_particles *p)
{
    size_t cells = (size_t)r->gx * (size_t)r->gy;
    double *u = r->u + (size_t)r->nsamp * cells, *v = r->v + (size_t)r->nsamp * cells;
    int *cnt = calloc(cells, sizeof *cnt);
    memset(u, 0, cells * sizeof *u);
    memset(v, 0, cells * sizeof *v);
    double hx = (r->box[2] - r->box[0]) / r->gx, hy = (r->box[3] - r->box[1]) / r->gy;
    for (size_t i = 0; cnt && i < p->n; i++) {
        int cx = (int)((p->x[0][i] - r->box[0]) / hx), cy = (int)((p->x[1][i] - r->box[1]) / hy);
        if (cx < 0 || cy < 0 || cx >= r->gx || cy >= r->gy)
            continue;
        size_t c = (size_t)cy * (size_t)r->gx + (size_t)cx;
        u[c] += p->v[0][i];
        v[c] += p->v[1][i];
        cnt[c]++;
    }
    for (size_t c = 0; c < cells; c++) {   /* a cell with few particles has no mean */
        u[c] = cnt && cnt[c] >= 3 ? u[c] / cnt[c] : NAN;
        v[c] = cnt && cnt[c] >= 3 ? v[c] / cnt[c] : NAN;
    }
    free(cnt);
}

static void sample_tracks(gr_record *r, const gr_particles *p)
{
    double *q = r->txy + (size_t)r->nsamp * 2 * (size_t)r->ntrack;
    for (int k = 0; k < r->ntrack; k++) {
        q[2 * k] = q[2 * k + 1] = NAN;
        for (size_t i = 0; i < p->n; i++)
            if (p->id[i] == r->track_id[k]) {
                q[2 * k] = p->x[0][i];
                q[2 * k + 1] = p->x[1][i];
                break;
            }
    }
}

static int snapshot(gr_sim *sim, gr_record *r, gr_diag *d)
{
    double dur = sim->stages[r->stage].duration;
    double next = r->t0 + (r->nsnap > 1 ? dur * r->snaps_done / (r->nsnap - 1) : 0);
    if (r->snaps_done >= r->nsnap || sim->time < next - 0.5 * sim->dt)
        return GR_OK;
    char path[4200], cap[200];
    snprintf(path, sizeof path, "%s/fig3_layers_%d.png", sim->opt.out_dir, r->snaps_done);
    snprintf(cap, sizeof cap, "coloured layers, t = %.2f s of stage '%s' (%zu particles)",
             sim->time - r->t0, sim->stages[r->stage].name, sim->p.n);
    r->snaps_done++;
    return gr_fig_layers(&sim->p, r->box, cap, path, r->w, r->h, d);
}

int gr_record_sample(gr_sim *sim, gr_diag *d)
{
    gr_record *r = sim->rec;
    if (!r || sim->stage != r->stage)
        return GR_OK;
    if (r->nsamp > 0 && r->t[r->nsamp - 1] == sim->time)
        return GR_OK;
    if (grow(r))
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory recording the run");
    r->t[r->nsamp] = sim->time - r->t0;
    for (int w = 0; w < sim->nwalls && w < MAXW; w++) {
        const gr_wall_stats *s = &sim->walls[w].stats;
        r->sn[w][r->nsamp] = s->sigma_n;
        r->tau[w][r->nsamp] = s->tau;
        r->fn[w][r->nsamp] = s->fn;
        r->fy[w][r->nsamp] = s->force[1];
    }
    sample_tracks(r, &sim->p);
    sample_field(r, &sim->p);
    r->nsamp++;
    return snapshot(sim, r, d);
}

static int wall_index(const gr_sim *sim, const char *name)
{
    for (int w = 0; w < sim->nwalls && w < MAXW; w++)
        if (!strcmp(sim->walls[w].name, name))
            return w;
    return -1;
}

static double mean_of(const double *s, int a, int b)
{
    double m = 0;
    for (int k = a; k < b; k++)
        m += s[k];
    return b > a ? m / (b - a) : NAN;
}

/* Steady from sample k on: every window (a tenth of the record) after k has a mean normal
 * stress within 15% of the mean of the record's second half, on every wall. */
#define STEADY_TOL 0.15
static int steady_index(const gr_sim *sim, const gr_record *r)
{
    int n = r->nsamp, win = n / 10 > 2 ? n / 10 : 2, first = 0;
    for (int w = 0; w < sim->nwalls && w < MAXW; w++) {
        double ref = mean_of(r->sn[w], n / 2, n);
        int k = n - win;
        while (k >= 0 && fabs(mean_of(r->sn[w], k, k + win) - ref) <= STEADY_TOL * fabs(ref))
            k--;
        first = k + 1 > first ? k + 1 : first;
    }
    return first < n ? first : n - 1;
}

typedef struct vortex {
    double cx, cy, psi_max, circulation, d_in, d_out;
    int valid, sense;   /* +1 counter-clockwise, -1 clockwise */
} vortex;

static void mean_field(const gr_record *r, int from, double *U, double *V)
{
    size_t cells = (size_t)r->gx * (size_t)r->gy;
    for (size_t c = 0; c < cells; c++) {
        double su = 0, sv = 0;
        int n = 0;
        for (int k = from; k < r->nsamp; k++) {
            double u = r->u[(size_t)k * cells + c], v = r->v[(size_t)k * cells + c];
            if (!isnan(u)) {
                su += u;
                sv += v;
                n++;
            }
        }
        int need = (r->nsamp - from + 1) / 2;
        U[c] = n >= need && n > 0 ? su / n : NAN;
        V[c] = n >= need && n > 0 ? sv / n : NAN;
    }
}

/* central difference of f along axis (0 x, 1 y) at cell (i, j); NAN at the field's edge */
static double diff(const gr_record *r, const double *f, int i, int j, int axis, double h)
{
    int i0 = axis ? i : i - 1, i1 = axis ? i : i + 1, j0 = axis ? j - 1 : j,
        j1 = axis ? j + 1 : j;
    if (i0 < 0 || j0 < 0 || i1 >= r->gx || j1 >= r->gy)
        return NAN;
    return (f[j1 * r->gx + i1] - f[j0 * r->gx + i0]) / (2 * h);
}

static vortex analyse_vortex(const gr_record *r, int from)
{
    vortex vx = {0};
    size_t cells = (size_t)r->gx * (size_t)r->gy;
    double *U = malloc(cells * sizeof *U), *V = malloc(cells * sizeof *V);
    double *psi = malloc(cells * sizeof *psi), *D = malloc(cells * sizeof *D);
    if (!U || !V || !psi || !D)
        goto done;
    mean_field(r, from, U, V);
    double hx = (r->box[2] - r->box[0]) / r->gx, hy = (r->box[3] - r->box[1]) / r->gy;
    /* stream function from the floor up: u = dpsi/dy, so closed streamlines are its
     * level sets and the vortex centre is its extremum */
    for (int i = 0; i < r->gx; i++) {
        double acc = 0;
        for (int j = 0; j < r->gy; j++) {
            double u = U[j * r->gx + i];
            acc += isnan(u) ? 0 : u * hy;
            psi[j * r->gx + i] = isnan(u) ? NAN : acc;
        }
    }
    for (int j = 0; j < r->gy; j++)
        for (int i = 0; i < r->gx; i++) {
            size_t c = (size_t)j * r->gx + i;
            double ux = diff(r, U, i, j, 0, hx), uy = diff(r, U, i, j, 1, hy);
            double vxx = diff(r, V, i, j, 0, hx), vy = diff(r, V, i, j, 1, hy);
            D[c] = sqrt(ux * ux + vy * vy + 0.5 * (uy + vxx) * (uy + vxx));
            if (!isnan(vxx - uy))
                vx.circulation += (vxx - uy) * hx * hy;
            if (!isnan(psi[c]) && fabs(psi[c]) > fabs(vx.psi_max)) {
                vx.psi_max = psi[c];
                vx.cx = r->box[0] + (i + 0.5) * hx;
                vx.cy = r->box[1] + (j + 0.5) * hy;
                vx.valid = 1;
            }
        }
    /* the core: cells inside the closed streamline at 60% of the extremum */
    double sin_ = 0, sout = 0;
    int nin = 0, nout = 0;
    for (size_t c = 0; c < cells; c++) {
        if (isnan(D[c]) || isnan(psi[c]))
            continue;
        if (fabs(psi[c]) >= 0.6 * fabs(vx.psi_max) && psi[c] * vx.psi_max > 0) {
            sin_ += D[c];
            nin++;
        } else {
            sout += D[c];
            nout++;
        }
    }
    vx.d_in = nin ? sin_ / nin : NAN;
    vx.d_out = nout ? sout / nout : NAN;
    vx.sense = vx.circulation > 0 ? 1 : -1;
done:
    free(U);
    free(V);
    free(psi);
    free(D);
    return vx;
}

static int write_tracks(const gr_sim *sim, const gr_record *r, gr_diag *d)
{
    char path[4200];
    snprintf(path, sizeof path, "%s/tracks.csv", sim->opt.out_dir);
    FILE *f = fopen(path, "w");
    if (!f)
        return gr_diag_set(d, GR_ERR_IO, "cannot write %s", path);
    fprintf(f, "time_s,id,x_m,y_m\n");
    for (int k = 0; k < r->nsamp; k++)
        for (int q = 0; q < r->ntrack; q++)
            fprintf(f, "%.9g,%d,%.9g,%.9g\n", r->t[k], r->track_id[q],
                    r->txy[((size_t)k * r->ntrack + q) * 2],
                    r->txy[((size_t)k * r->ntrack + q) * 2 + 1]);
    return fclose(f) ? gr_diag_set(d, GR_ERR_IO, "cannot write %s", path) : GR_OK;
}

static int draw(gr_sim *sim, gr_record *r, gr_diag *d)
{
    char path[4200], cap[256];
    /* tracks: transpose to [track][sample] for the figure */
    double *xy = malloc((size_t)r->ntrack * r->nsamp * 2 * sizeof *xy + 1);
    if (!xy)
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
    for (int q = 0; q < r->ntrack; q++)
        for (int k = 0; k < r->nsamp; k++)
            for (int c = 0; c < 2; c++)
                xy[((size_t)q * r->nsamp + k) * 2 + c] = r->txy[((size_t)k * r->ntrack + q) * 2 + c];
    snprintf(path, sizeof path, "%s/fig4_trajectories.png", sim->opt.out_dir);
    snprintf(cap, sizeof cap, "trajectories over %.2f s (dot: start, arrow: end)",
             r->t[r->nsamp - 1]);
    int rc = gr_fig_tracks(xy, r->ntrack, r->nsamp, r->box, cap, path, r->w, r->h, d);
    free(xy);
    const double *sn[MAXW], *tau[MAXW];
    const char *names[MAXW];
    int nw = 0;
    /* the paper's numbering: 1 = BC, 2 = AB, 3 = CD, then any other walls */
    const char *order[] = {"BC", "AB", "CD"};
    int used[MAXW] = {0};
    for (int k = 0; k < 3; k++) {
        int w = wall_index(sim, order[k]);
        if (w >= 0) {
            used[w] = 1;
            sn[nw] = r->sn[w], tau[nw] = r->tau[w], names[nw++] = sim->walls[w].name;
        }
    }
    for (int w = 0; w < sim->nwalls && w < MAXW; w++)
        if (!used[w])
            sn[nw] = r->sn[w], tau[nw] = r->tau[w], names[nw++] = sim->walls[w].name;
    int floor = wall_index(sim, "BC");
    double L = floor >= 0 && sim->walls[floor].ops->measure_length
                   ? sim->walls[floor].ops->measure_length(sim->walls[floor].slot.self) : 0;
    snprintf(path, sizeof path, "%s/fig5_stresses.png", sim->opt.out_dir);
    if (!rc)
        rc = gr_fig_stresses(r->t, r->nsamp, sn, tau, names, nw, L > 0 ? r->weight / L : 0,
                             path, r->w, r->h + 160, d);
    return rc;
}

static void check_row(FILE *f, const char *check, const char *criterion, const char *value,
                      int verdict)
{
    fprintf(f, "| %s | %s | %s | %s |\n", check, criterion, value,
            verdict > 0 ? "pass" : verdict == 0 ? "FAIL" : "info");
}

static void write_checks(FILE *f, const gr_sim *sim, const gr_record *r, int ks)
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
        double a = mean_of(r->sn[ab], ks, r->nsamp), c = mean_of(r->sn[cd], ks, r->nsamp);
        snprintf(v, sizeof v, "%.3f (CD %.4g N/m, AB %.4g N/m)", c / a, c, a);
        check_row(f, "sigma_n(CD) / sigma_n(AB)", "in [1.5, 2.0] (paper, finding 4)", v,
                  c / a >= 1.5 && c / a <= 2.0);
    }
    if (bc >= 0) {
        double fy = 0;
        for (int w = 0; w < sim->nwalls && w < MAXW; w++)
            fy += -mean_of(r->fy[w], ks, r->nsamp);
        double fnb = mean_of(r->fn[bc], ks, r->nsamp);
        snprintf(v, sizeof v, "floor %.4g N / weight %.4g N = %.3f; all walls carry %.3f of "
                 "the weight", fnb, r->weight, fnb / r->weight, fy / r->weight);
        check_row(f, "floor normal force vs weight", "printed: the belts' friction on AB "
                  "(moving down) adds load, on CD (moving up) lifts it", v, -1);
    }
    vortex vx = analyse_vortex(r, ks);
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
        double t1 = mean_of(r->tau[ab], ks, r->nsamp), t2 = mean_of(r->tau[cd], ks, r->nsamp);
        snprintf(v, sizeof v, "tau AB %.4g N/m, tau CD %.4g N/m", t1, t2);
        check_row(f, "overturning moment", "the side-wall shear stresses act in opposite "
                  "vertical senses (paper, finding 5)", v, -1);
    }
}

static int write_report(gr_sim *sim, gr_record *r, gr_diag *d)
{
    char path[4200];
    snprintf(path, sizeof path, "%s/report.md", sim->opt.out_dir);
    FILE *f = fopen(path, "w");
    if (!f)
        return gr_diag_set(d, GR_ERR_IO, "cannot write %s", path);
    const char *title = NULL;
    config_lookup_string(&sim->sc->cfg, "title", &title);
    fprintf(f, "# granite run report\n\n%s\n\ngranite %s, plugin ABI %d.%d. Recorded stage: "
            "'%s', %d samples over %.3f s, %zu particles, weight %.4g N.\n\n",
            title ? title : sim->sc->path, GRANITE_VERSION, GR_ABI_MAJOR, GR_ABI_MINOR,
            sim->stages[r->stage].name, r->nsamp, r->t[r->nsamp - 1], sim->p.n, r->weight);
    fprintf(f, "## Settings and plugin chain\n\n```\n");
    gr_sim_describe(sim, f);
    fprintf(f, "```\n\n## Checks\n\n");
    int ks = steady_index(sim, r);
    write_checks(f, sim, r, ks);
    fprintf(f, "\n## Figures\n\n![stresses](fig5_stresses.png)\n\n"
            "![trajectories](fig4_trajectories.png)\n\n");
    for (int k = 0; k < r->snaps_done; k++)
        fprintf(f, "![layers %d](fig3_layers_%d.png)\n", k, k);
    fprintf(f, "\nData: walls.csv (stresses over time), tracks.csv (trajectories), "
            "particles.pvd (ParaView).\n");
    return fclose(f) ? gr_diag_set(d, GR_ERR_IO, "cannot write %s", path) : GR_OK;
}

int gr_record_finish(gr_sim *sim, gr_diag *d)
{
    gr_record *r = sim->rec;
    if (!r || r->nsamp < 2)
        return GR_OK;
    int rc = write_tracks(sim, r, d);
    if (!rc)
        rc = draw(sim, r, d);
    if (!rc)
        rc = write_report(sim, r, d);
    if (!rc)
        fprintf(sim->log, "granite: wrote %s/report.md and figures\n", sim->opt.out_dir);
    return rc;
}

void gr_record_free(gr_sim *sim)
{
    gr_record *r = sim->rec;
    if (!r)
        return;
    free(r->track_id);
    free(r->txy);
    free(r->t);
    free(r->u);
    free(r->v);
    for (int w = 0; w < MAXW; w++) {
        free(r->sn[w]);
        free(r->tau[w]);
        free(r->fn[w]);
        free(r->fy[w]);
    }
    free(r);
    sim->rec = NULL;
}
