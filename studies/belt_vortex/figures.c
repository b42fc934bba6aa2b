/* Pictures a person looks at, drawn with PLplot (PNG through its cairo driver): coloured-layer
 * snapshots (paper Fig. 3), particle trajectories with a start dot and an end arrow (Fig. 4),
 * and wall stresses over run time with the weight as a dashed line (Fig. 5). The box
 * pictures are in 2D scene coordinates (x, y up, metres, one scale for both axes) with the
 * corner labels A-D and the belts as arrows beside their walls. */
#include "belt_vortex.h"

#include <math.h>
#include <plplot.h>
#include <stdio.h>
#include <string.h>

/* cmap0 slots: 0 background, 1 black, 2 grey, 3 light grey, 4.. the colours below */
enum { C_BG, C_BLACK, C_GREY, C_LIGHT, C_FIRST };

/* ten colours far apart (Tableau 10 with black for its grey), bottom layer first */
static const unsigned char layer_rgb[10][3] = {
    {31, 119, 180}, {255, 127, 14}, {44, 160, 44},  {214, 39, 40},  {148, 103, 189},
    {140, 86, 75},  {227, 119, 194}, {40, 40, 40},  {188, 189, 34}, {23, 190, 207}};

void bv_layer_colour(int layer, double rgb[3])
{
    const unsigned char *c = layer_rgb[(layer % 10 + 10) % 10];
    for (int k = 0; k < 3; k++)
        rgb[k] = c[k] / 255.0;
}

typedef struct fig {
    PLINT strm;
} fig;

static int fig_open(fig *g, const char *path, int w, int h, gr_diag *d)
{
    /* PLplot exits the process on a file it cannot open: try it first */
    FILE *f = fopen(path, "wb");
    if (!f || fclose(f))
        return gr_diag_set(d, GR_ERR_IO, "cannot write %s", path);
    plmkstrm(&g->strm);
    plsdev("pngcairo");
    plsfnam(path);
    plspage(0, 0, w, h, 0, 0);
    plscmap0n(C_FIRST + 16);
    plscol0(C_BG, 255, 255, 255);
    plscol0(C_BLACK, 0, 0, 0);
    plscol0(C_GREY, 110, 110, 110);
    plscol0(C_LIGHT, 200, 200, 200);
    plinit();
    pladv(0);
    /* letters of about 12 px at 900 x 520, growing slowly with the picture */
    plschr(0, 0.95 * sqrt(fmin(w / 900.0, h / 520.0)) + 0.05);
    plcol0(C_BLACK);
    return GR_OK;
}

static int fig_close(fig *g, const char *path, gr_diag *d)
{
    (void)g;
    plend1();
    /* PLplot reports no write errors: a picture is there and starts as a PNG, or it failed */
    unsigned char head[8] = {0};
    FILE *f = fopen(path, "rb");
    size_t got = f ? fread(head, 1, sizeof head, f) : 0;
    if (f)
        fclose(f);
    if (got != sizeof head || memcmp(head + 1, "PNG", 3))
        return gr_diag_set(d, GR_ERR_IO, "cannot write %s (PLplot's cairo driver, Debian "
                           "package plplot-driver-cairo, wrote no PNG)", path);
    return GR_OK;
}

static void set_colour(int slot, const double rgb[3])
{
    plscol0(slot, (PLINT)lround(255 * rgb[0]), (PLINT)lround(255 * rgb[1]),
            (PLINT)lround(255 * rgb[2]));
    plcol0(slot);
}

/* a filled arrow head at (x, y) pointing along (dx, dy), len in world units (equal scales) */
static void arrow_head(double x, double y, double dx, double dy, double len)
{
    double l = hypot(dx, dy);
    if (!(l > 0))
        return;
    dx /= l, dy /= l;
    PLFLT ax[3] = {x, x - len * dx + 0.45 * len * dy, x - len * dx - 0.45 * len * dy};
    PLFLT ay[3] = {y, y - len * dy - 0.45 * len * dx, y - len * dy + 0.45 * len * dx};
    plfill(3, ax, ay);
}

static void line2(double x0, double y0, double x1, double y1)
{
    PLFLT x[2] = {x0, x1}, y[2] = {y0, y1};
    plline(2, x, y);
}

/* The box frame: a viewport of the scene's aspect with axes in metres, room outside the box
 * for the belts' arrows; returns the size of one world unit in mm (for arrow heads). */
static void box_frame(const double box[4], double right, const char *caption, double *gap)
{
    double W = box[2] - box[0], H = box[3] - box[1];
    *gap = 0.075 * fmax(W, H);
    double x0 = box[0] - *gap, x1 = box[2] + *gap, y0 = box[1] - *gap, y1 = box[3];
    plvpas(0.09, right, 0.12, 0.90, (y1 - y0) / (x1 - x0));
    plwind(x0, x1, y0, y1);
    plcol0(C_BLACK);
    plwidth(1);
    plbox("bcnst", 0, 0, "bcnstv", 0, 0);
    pllab("x, m", "y, m", "");
    /* the caption above, centred on the page */
    PLFLT vx0, vx1, vy0, vy1;
    plgvpd(&vx0, &vx1, &vy0, &vy1);
    plmtex("t", 1.2, (0.5 - vx0) / (vx1 - vx0), 0.5, caption);
}

/* ---- legends ------------------------------------------------------------------------
 * One legend entry: a colour box (the layers), a line (tracks, curves) or a symbol (the
 * tracks' start and end marks), with its colour and, for a line, style and width. */
#define LEGEND_MAX 20
typedef struct legend_entry {
    PLINT kind;                /* PL_LEGEND_COLOR_BOX, PL_LEGEND_LINE or PL_LEGEND_SYMBOL */
    char text[64];
    PLINT colour;
    PLINT style;               /* a line's */
    PLFLT width;               /* a line's */
    const char *symbol;        /* a symbol's */
} legend_entry;

/* The n entries as one legend right of the viewport, outside it, on a background; plot_width
 * is the sample's width and text_scale, text_spacing pllegend's (they differ by figure). */
static void draw_legend(const legend_entry *e, int n, PLFLT plot_width, PLFLT text_scale,
                        PLFLT text_spacing)
{
    PLINT opt[LEGEND_MAX], tcol[LEGEND_MAX], bcol[LEGEND_MAX], bpat[LEGEND_MAX];
    PLINT lcol[LEGEND_MAX], lsty[LEGEND_MAX], scol[LEGEND_MAX], snum[LEGEND_MAX];
    PLFLT bscale[LEGEND_MAX], bwidth[LEGEND_MAX], lwid[LEGEND_MAX], sscale[LEGEND_MAX];
    const char *text[LEGEND_MAX], *sym[LEGEND_MAX];
    n = n < LEGEND_MAX ? n : LEGEND_MAX;
    if (n <= 0)
        return;
    for (int k = 0; k < n; k++) {
        opt[k] = e[k].kind;
        text[k] = e[k].text;
        tcol[k] = C_BLACK;
        bcol[k] = lcol[k] = scol[k] = e[k].colour;
        bpat[k] = 0;
        bscale[k] = 0.9;
        bwidth[k] = 1;
        lsty[k] = e[k].style ? e[k].style : 1;
        lwid[k] = e[k].width > 0 ? e[k].width : 1;
        sscale[k] = 1.0;
        snum[k] = 1;
        sym[k] = e[k].symbol ? e[k].symbol : "";
    }
    PLFLT lw, lh;
    pllegend(&lw, &lh, PL_LEGEND_BACKGROUND | PL_LEGEND_BOUNDING_BOX,
             PL_POSITION_RIGHT | PL_POSITION_OUTSIDE, 0.02, 0.0, plot_width, C_BG, C_BLACK, 1, 0,
             0, n, opt, 0.8, text_scale, text_spacing, 0.0, tcol, text, bcol, bpat, bscale,
             bwidth, lcol, lsty, lwid, scol, sscale, snum, sym);
}

/* the walls of the box, the corners A-D and the belts' arrows, outside the box */
static void box_marks(const double box[4], const bv_scene_marks *mk, double gap)
{
    double x0 = box[0], y0 = box[1], x1 = box[2], y1 = box[3];
    plcol0(C_BLACK);
    plwidth(2.5);
    line2(x0, y1, x0, y0);
    line2(x0, y0, x1, y0);
    line2(x1, y0, x1, y1);
    plwidth(1);
    if (mk && mk->corners) {
        double e = 0.3 * gap;
        plptex(x0 - e, y1 - e, 1, 0, 1.0, "A");
        plptex(x0 - e, y0 - e, 1, 0, 1.0, "B");
        plptex(x1 + e, y0 - e, 1, 0, 0.0, "C");
        plptex(x1 + e, y1 - e, 1, 0, 0.0, "D");
    }
    for (int k = 0; mk && k < mk->nbelts; k++) {
        const bv_belt *b = &mk->belts[k];
        double dx = b->dir[0] * (b->speed < 0 ? -1 : 1), dy = b->dir[1] * (b->speed < 0 ? -1 : 1);
        double cx, cy, half, lx, ly;   /* the arrow's centre, outside the wall, its label's */
        int vertical = fabs(b->normal[0]) > 0.99 && fabs(b->normal[1]) < 0.01;
        if (vertical) {
            cx = lx = b->normal[0] > 0 ? x0 - 0.5 * gap : x1 + 0.5 * gap;
            cy = y0 + 0.3 * (y1 - y0);
            ly = y0 + 0.70 * (y1 - y0);
            half = 0.18 * (y1 - y0);
        } else if (fabs(b->normal[1]) > 0.99 && b->normal[1] > 0 && fabs(b->normal[0]) < 0.01) {
            cx = x0 + 0.65 * (x1 - x0);
            lx = x0 + 0.27 * (x1 - x0);
            cy = ly = y0 - 0.5 * gap;
            half = 0.18 * (x1 - x0);
        } else {
            continue;   /* not an edge of the box */
        }
        char label[64];
        if (b->speed == 0)   /* a belt at rest: its name only */
            snprintf(label, sizeof label, "belt %s at rest", b->name);
        else
            snprintf(label, sizeof label, "belt %s, %.3g m/s", b->name, fabs(b->speed));
        plcol0(C_BLACK);
        /* the label reads along the wall, beside the arrow */
        plptex(lx, ly, vertical ? 0 : 1, vertical ? 1 : 0, 0.5, label);
        if (b->speed == 0)
            continue;
        plwidth(2);
        line2(cx - half * dx, cy - half * dy, cx + half * dx, cy + half * dy);
        plwidth(1);
        arrow_head(cx + half * dx, cy + half * dy, dx, dy, 0.35 * gap);
    }
}

int bv_fig_layers(gr_sim *sim, const double box[4], const bv_scene_marks *marks,
                  const char *caption, const char *path, int w, int h, gr_diag *d)
{
    fig g;
    int rc = fig_open(&g, path, w, h, d);
    if (rc)
        return rc;
    double gap;
    box_frame(box, 0.78, caption, &gap);
    const double *x = gr_sim_field(sim, GR_FIELD_POSITION, 0);
    const double *y = gr_sim_field(sim, GR_FIELD_POSITION, 1);
    const double *r = gr_sim_field(sim, GR_FIELD_RADIUS, 0);
    const int32_t *layer = gr_sim_layers(sim);
    size_t n = gr_sim_count(sim);
    int top = 0;
    for (size_t i = 0; i < n; i++)
        top = layer[i] > top ? layer[i] : top;
    int ncol = top < 10 ? top + 1 : 10;
    /* one colour at a time: every layer whose colour it is */
    for (int c = 0; c < ncol; c++) {
        double rgb[3];
        bv_layer_colour(c, rgb);
        set_colour(C_FIRST + c, rgb);
        for (size_t i = 0; i < n; i++)
            if (layer[i] % 10 == c)
                plarc(x[i], y[i], r[i], r[i], 0, 360, 0, 1);
    }
    box_marks(box, marks, gap);
    /* the legend: one colour box a layer, the top layer first, counted from 1 */
    legend_entry le[10];
    int nl = 0;
    for (int c = ncol - 1; c >= 0; c--, nl++) {
        if (top >= 10)
            snprintf(le[nl].text, sizeof le[nl].text, "layers %d, %d, ...", c + 1, c + 11);
        else
            snprintf(le[nl].text, sizeof le[nl].text, "layer %d%s", c + 1,
                     c == ncol - 1 && c > 0 ? " (top)" : c == 0 ? " (bottom)" : "");
        le[nl].kind = PL_LEGEND_COLOR_BOX;
        le[nl].colour = C_FIRST + c;
        le[nl].style = 0;
        le[nl].width = 0;
        le[nl].symbol = NULL;
    }
    draw_legend(le, nl, 0.04, 0.85, 1.9);
    return fig_close(&g, path, d);
}

/* twelve colours for twelve tracks: the layers' ten, then two more */
static void track_colour(int t, double rgb[3])
{
    static const double more[2][3] = {{0.55, 0.0, 0.0}, {0.0, 0.35, 0.0}};
    if (t % 12 < 10)
        bv_layer_colour(t % 12, rgb);
    else
        memcpy(rgb, more[t % 12 - 10], sizeof more[0]);
}

int bv_fig_tracks(const double *xy, const int32_t *ids, int ntrack, int nsamp,
                  const double box[4], const bv_scene_marks *marks, const char *caption,
                  const char *path, int w, int h, gr_diag *d)
{
    fig g;
    int rc = fig_open(&g, path, w, h, d);
    if (rc)
        return rc;
    double gap;
    box_frame(box, 0.78, caption, &gap);
    box_marks(box, marks, gap);
    int nt = ntrack < 12 ? ntrack : 12;
    legend_entry le[14];
    for (int t = 0; t < nt && nsamp > 0; t++) {
        const double *q = xy + (size_t)t * nsamp * 2;
        double rgb[3];
        track_colour(t, rgb);
        set_colour(C_FIRST + t, rgb);
        plwidth(1.6);
        /* the path, split where the particle was missing (deleted) */
        int first = -1, last = -1;
        for (int k = 0; k <= nsamp; k++) {
            int ok = k < nsamp && isfinite(q[2 * k]) && isfinite(q[2 * k + 1]);
            if (ok && first < 0)
                first = k;
            if (ok)
                last = k;
            if (ok && k > 0 && isfinite(q[2 * k - 2]) && isfinite(q[2 * k - 1]))
                line2(q[2 * k - 2], q[2 * k - 1], q[2 * k], q[2 * k + 1]);
        }
        plwidth(1);
        if (first >= 0) {
            PLFLT sx = q[2 * first], sy = q[2 * first + 1];
            plstring(1, &sx, &sy, "●");
            int a = last > first + 2 ? last - 2 : first;
            double ex = q[2 * last], ey = q[2 * last + 1];
            arrow_head(ex, ey, ex - q[2 * a], ey - q[2 * a + 1], 0.3 * gap);
        }
    }
    for (int t = 0; t < nt; t++) {
        le[t] = (legend_entry){.kind = PL_LEGEND_LINE, .colour = C_FIRST + t, .style = 1,
                               .width = 2};
        snprintf(le[t].text, sizeof le[t].text, "particle %d", ids ? (int)ids[t] : t);
    }
    le[nt] = (legend_entry){.kind = PL_LEGEND_SYMBOL, .text = "start", .colour = C_BLACK,
                            .symbol = "●"};
    le[nt + 1] = (legend_entry){.kind = PL_LEGEND_SYMBOL, .text = "end", .colour = C_BLACK,
                                .symbol = "▶"};
    draw_legend(le, nt + 2, 0.05, 0.8, 1.8);
    return fig_close(&g, path, d);
}

static void range_of(const double *const *v, int ns, int n, double extra, double *lo,
                     double *hi)
{
    *lo = fmin(0, extra);
    *hi = fmax(0, extra);
    for (int s = 0; s < ns; s++)
        for (int k = 0; k < n; k++)
            if (isfinite(v[s][k])) {
                *lo = fmin(*lo, v[s][k]);
                *hi = fmax(*hi, v[s][k]);
            }
    double pad = 0.08 * (*hi - *lo);
    if (!(pad > 0))
        pad = fmax(1e-3 * fabs(*hi), 1.0);
    *hi += pad;
    *lo = *lo < 0 ? *lo - pad : *lo;
}

/* PLplot line styles: solid, long dashes, long-short, and a third dash pattern; the weight's
 * short dashes (2) are none of them */
static const PLINT curve_style[4] = {1, 3, 5, 7};

/* normal (top) and shear (bottom) stresses of ns walls over n samples, one colour and line
 * style a wall, the legend beside the top panel */
int bv_fig_stresses(const double *t, int n, const double *const *sn, const double *const *tau,
                    const char *const *names, int ns, double weight, const char *path, int w,
                    int h, gr_diag *d)
{
    fig g;
    int rc = fig_open(&g, path, w, h, d);
    if (rc)
        return rc;
    double t0 = t[0], t1 = t[n - 1] > t[0] ? t[n - 1] : t[0] + 1, lo, hi;
    static const unsigned char rgb[4][3] = {
        {204, 38, 26}, {26, 89, 204}, {38, 140, 51}, {148, 103, 189}};
    for (int k = 0; k < 4; k++)
        plscol0(C_FIRST + k, rgb[k][0], rgb[k][1], rgb[k][2]);
    PLFLT *tt = (PLFLT *)t;
    for (int panel = 0; panel < 2; panel++) {
        const double *const *v = panel ? tau : sn;
        range_of(v, ns, n, panel ? 0 : weight, &lo, &hi);
        if (panel == 0)
            plvpor(0.11, 0.78, 0.55, 0.91);
        else
            plvpor(0.11, 0.78, 0.10, 0.46);
        plwind(t0, t1, lo, hi);
        plcol0(C_BLACK);
        plbox(panel ? "bcnst" : "bcst", 0, 0, "bcnstv", 0, 0);
        plmtex("l", 3.6, 0.5, 0.5, panel ? "shear stress #gt, N/m" : "normal stress #gs#dn#u, N/m");
        plmtex("t", 0.6, 0.0, 0.0, panel ? "(b)" : "(a)");
        if (panel)
            plmtex("b", 2.8, 0.5, 0.5, "run time, s");
        if (lo < 0 && hi > 0) {   /* the zero line */
            plcol0(C_LIGHT);
            line2(t0, 0, t1, 0);
        }
        for (int k = 0; k < ns; k++) {
            plcol0(C_FIRST + k % 4);
            pllsty(curve_style[k % 4]);
            plwidth(1.6);
            plline(n, tt, (PLFLT *)v[k]);
        }
        pllsty(1);
        plwidth(1);
        if (panel == 0 && weight > 0) {   /* the weight of the material over the floor */
            plcol0(C_GREY);
            pllsty(2);
            plwidth(1.3);
            line2(t0, weight, t1, weight);
            pllsty(1);
            plwidth(1);
        }
    }
    /* the legend, right of the top panel */
    plvpor(0.11, 0.78, 0.55, 0.91);
    plwind(t0, t1, 0, 1);
    legend_entry le[LEGEND_MAX];
    int nl = 0;
    for (int k = 0; k < ns && nl < LEGEND_MAX - 1; k++, nl++) {
        le[nl] = (legend_entry){.kind = PL_LEGEND_LINE, .colour = C_FIRST + k % 4,
                                .style = curve_style[k % 4], .width = 1.6};
        snprintf(le[nl].text, sizeof le[nl].text, "%d: %s", k + 1, names[k]);
    }
    if (weight > 0)
        le[nl++] = (legend_entry){.kind = PL_LEGEND_LINE, .text = "weight / l",
                                  .colour = C_GREY, .style = 2, .width = 1.3};
    draw_legend(le, nl, 0.08, 0.85, 1.9);
    return fig_close(&g, path, d);
}
