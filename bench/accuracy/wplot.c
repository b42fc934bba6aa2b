/* Log-log work-precision panels drawn with PLplot (PNG through its cairo driver, as the
 * study's figures). Axes span whole decades around the data; points that are not finite and
 * positive are left out (an error of exactly 0 has no place on a log axis). Each series has
 * its own colour, marker and line style, later series' markers are drawn open and larger so
 * a point under another stays visible, and each marker's label goes where it overlaps no
 * other label or marker (a label with no such place is left out: the results table has it). */
#include "wplot.h"

#include <math.h>
#include <plplot.h>
#include <stdio.h>
#include <string.h>

enum { C_BG, C_BLACK, C_GREY, C_GRID, C_FIRST };

static const unsigned char colours[WP_MAX_SERIES][3] = {
    {0, 114, 178}, {213, 94, 0}, {0, 158, 115}, {204, 121, 167},
    {230, 159, 0}, {80, 80, 80}, {86, 180, 233}, {150, 20, 80}};
/* filled first, then open, each series its own shape */
static const char *const markers[WP_MAX_SERIES] = {"●", "■", "▲", "◆", "○", "□", "△", "◇"};
static const PLINT styles[WP_MAX_SERIES] = {1, 3, 4, 5, 7, 8, 6, 1};
static const double marker_scale[WP_MAX_SERIES] = {0.55, 0.68, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3};

static int usable(double x, double y)
{
    return isfinite(x) && isfinite(y) && x > 0 && y > 0;
}

typedef struct axes {
    double lx0, lx1, ly0, ly1;   /* log10 range */
    double wmm, hmm;             /* the viewport in mm */
} axes;

/* whole decades around the data (and the floor), at least one decade wide */
static void ranges(const wp_panel *p, axes *a)
{
    double xlo = INFINITY, xhi = -INFINITY, ylo = INFINITY, yhi = -INFINITY;
    for (int s = 0; s < p->nseries; s++)
        for (int k = 0; k < p->s[s].n; k++) {
            double x = p->s[s].x[k], y = p->s[s].y[k];
            if (!usable(x, y))
                continue;
            xlo = fmin(xlo, x), xhi = fmax(xhi, x), ylo = fmin(ylo, y), yhi = fmax(yhi, y);
        }
    if (p->floor > 0)
        ylo = fmin(ylo, p->floor), yhi = fmax(yhi, p->floor);
    if (!isfinite(xlo))
        xlo = 1, xhi = 10, ylo = 1, yhi = 10;
    a->lx0 = floor(log10(xlo)), a->lx1 = ceil(log10(xhi));
    a->ly0 = floor(log10(ylo)), a->ly1 = ceil(log10(yhi));
    if (a->lx1 - a->lx0 < 1)
        a->lx1 = a->lx0 + 1;
    if (a->ly1 - a->ly0 < 1)
        a->ly1 = a->ly0 + 1;
}

/* a box in mm from the viewport's lower left */
typedef struct rect {
    double x0, y0, x1, y1;
} rect;

static int overlaps(const rect *a, const rect *b)
{
    return a->x0 < b->x1 && b->x0 < a->x1 && a->y0 < b->y1 && b->y0 < a->y1;
}

static double mm_x(const axes *a, double x) { return (log10(x) - a->lx0) / (a->lx1 - a->lx0) * a->wmm; }
static double mm_y(const axes *a, double y) { return (log10(y) - a->ly0) / (a->ly1 - a->ly0) * a->hmm; }

#define BASE 0.75    /* PLplot's character scale for the axes */
#define LABEL 0.6    /* and for the markers' labels */
#define MAX_BOXES (WP_MAX_SERIES * WP_MAX_POINTS * 2)

/* every marker's label where it hits no label, marker or the frame placed before */
static void labels(const wp_panel *p, const axes *a)
{
    rect taken[MAX_BOXES];
    int nt = 0;
    PLFLT def, ht;
    plgchr(&def, &ht);
    double lh = LABEL / BASE * ht, cw = 0.8 * lh, m = 3.0;   /* label height, a letter, marker */
    for (int s = 0; s < p->nseries; s++)
        for (int k = 0; k < p->s[s].n; k++)
            if (usable(p->s[s].x[k], p->s[s].y[k]) && nt < MAX_BOXES) {
                double x = mm_x(a, p->s[s].x[k]), y = mm_y(a, p->s[s].y[k]);
                taken[nt++] = (rect){x - m, y - m, x + m, y + m};
            }
    plschr(0, LABEL);
    for (int s = 0; s < p->nseries; s++) {
        plcol0(C_FIRST + s);
        for (int k = 0; k < p->s[s].n; k++) {
            const char *t = p->s[s].label[k];
            if (!t[0] || !usable(p->s[s].x[k], p->s[s].y[k]))
                continue;
            double x = mm_x(a, p->s[s].x[k]), y = mm_y(a, p->s[s].y[k]);
            double w = cw * (double)strlen(t);
            /* right, left, above, below, then farther out */
            const double off[][2] = {{m + 0.8, 0},         {-m - 0.8 - w, 0},
                                     {-0.5 * w, m + 0.5 * lh + 0.6}, {-0.5 * w, -m - 0.5 * lh - 0.6},
                                     {m + 0.8, lh + 0.4},  {m + 0.8, -lh - 0.4},
                                     {-m - 0.8 - w, lh + 0.4}, {-m - 0.8 - w, -lh - 0.4},
                                     {-0.5 * w, m + 1.5 * lh + 1.2}, {-0.5 * w, -m - 1.5 * lh - 1.2}};
            int best = 0, fewest = 1 << 30;
            for (int o = 0; o < (int)(sizeof off / sizeof *off); o++) {
                rect r = {x + off[o][0], y + off[o][1] - 0.5 * lh, x + off[o][0] + w,
                          y + off[o][1] + 0.5 * lh};
                int hits = (r.x0 < 0 || r.y0 < 0 || r.x1 > a->wmm || r.y1 > a->hmm) ? 100 : 0;
                for (int q = 0; q < nt; q++)
                    hits += overlaps(&r, &taken[q]);
                if (hits < fewest)
                    fewest = hits, best = o;
                if (!hits)
                    break;
            }
            rect r = {x + off[best][0], y + off[best][1] - 0.5 * lh, x + off[best][0] + w,
                      y + off[best][1] + 0.5 * lh};
            if (fewest > 0)
                continue;   /* no free place */
            if (nt < MAX_BOXES)
                taken[nt++] = r;
            /* back to world coordinates: the label's left end, centred vertically */
            double wx = a->lx0 + r.x0 / a->wmm * (a->lx1 - a->lx0);
            double wy = a->ly0 + 0.5 * (r.y0 + r.y1) / a->hmm * (a->ly1 - a->ly0);
            plptex(wx, wy, 1, 0, 0.0, t);
        }
    }
    plschr(0, BASE);
}

static void panel(const wp_panel *p, double left, double right, double bottom, double top)
{
    axes a;
    ranges(p, &a);
    plvpor(left, right, bottom, top);
    plwind(a.lx0, a.lx1, a.ly0, a.ly1);
    PLFLT vx0, vx1, vy0, vy1, sx0, sx1, sy0, sy1;
    plgvpd(&vx0, &vx1, &vy0, &vy1);
    plgspa(&sx0, &sx1, &sy0, &sy1);
    a.wmm = (vx1 - vx0) * (sx1 - sx0);
    a.hmm = (vy1 - vy0) * (sy1 - sy0);
    plcol0(C_GRID);
    plbox("ghl", 0, 0, "ghl", 0, 0);
    plcol0(C_BLACK);
    plbox("bcnstl", 0, 0, "bcnstlv", 0, 0);
    plmtex("t", 1.0, 0.5, 0.5, p->title);
    plmtex("b", 2.6, 0.5, 0.5, p->xlabel);
    plmtex("l", 4.6, 0.5, 0.5, p->ylabel);
    if (p->floor > 0) {
        PLFLT fx[2] = {a.lx0, a.lx1}, fy[2] = {log10(p->floor), log10(p->floor)};
        plcol0(C_GREY);
        pllsty(2);
        plline(2, fx, fy);
        pllsty(1);
    }
    for (int s = 0; s < p->nseries; s++) {
        const wp_series *q = &p->s[s];
        PLFLT x[WP_MAX_POINTS], y[WP_MAX_POINTS];
        int n = 0;
        plcol0(C_FIRST + s);
        plwidth(1.6);
        pllsty(styles[s]);
        for (int k = 0; k <= q->n; k++) {   /* lines between usable neighbours */
            if (k < q->n && usable(q->x[k], q->y[k])) {
                x[n] = log10(q->x[k]), y[n++] = log10(q->y[k]);
                continue;
            }
            if (q->lines && n > 1)
                plline(n, x, y);
            n = 0;
        }
        pllsty(1);
        plwidth(1);
    }
    /* the markers over every line: filled ones from the largest down, so each shows around
     * the one drawn over it, then the open ones, larger still */
    for (int o = 0; o < p->nseries; o++) {
        int s = o < p->nseries && o < 4 ? (p->nseries < 4 ? p->nseries : 4) - 1 - o : o;
        const wp_series *q = &p->s[s];
        plcol0(C_FIRST + s);
        plschr(0, marker_scale[s]);
        for (int k = 0; k < q->n; k++)
            if (usable(q->x[k], q->y[k])) {
                PLFLT px = log10(q->x[k]), py = log10(q->y[k]);
                plstring(1, &px, &py, markers[s]);
            }
        plschr(0, BASE);
    }
    if (usable(p->hx, p->hy)) {   /* the default preset */
        PLFLT px = log10(p->hx), py = log10(p->hy);
        plcol0(C_BLACK);
        plschr(0, 1.6);
        plstring(1, &px, &py, "◯");
        plschr(0, BASE);
    }
    labels(p, &a);
    /* the legend below the panel, under its x label */
    PLINT opt[WP_MAX_SERIES + 2], tcol[WP_MAX_SERIES + 2], lcol[WP_MAX_SERIES + 2],
        lsty[WP_MAX_SERIES + 2], scol[WP_MAX_SERIES + 2], snum[WP_MAX_SERIES + 2];
    PLFLT lwid[WP_MAX_SERIES + 2], sscale[WP_MAX_SERIES + 2];
    const char *text[WP_MAX_SERIES + 2], *sym[WP_MAX_SERIES + 2];
    int nl = 0;
    for (int s = 0; s < p->nseries; s++, nl++) {
        opt[nl] = PL_LEGEND_SYMBOL | (p->s[s].lines ? PL_LEGEND_LINE : 0);
        text[nl] = p->s[s].name;
        lcol[nl] = scol[nl] = C_FIRST + s;
        lsty[nl] = styles[s];
        lwid[nl] = 1.6;
        sym[nl] = markers[s];
        sscale[nl] = marker_scale[s];
        snum[nl] = p->s[s].lines ? 2 : 1;
    }
    if (p->floor > 0) {
        opt[nl] = PL_LEGEND_LINE;
        text[nl] = p->floor_label;
        lcol[nl] = scol[nl] = C_GREY;
        lsty[nl] = 2;
        lwid[nl] = 1;
        sym[nl] = "";
        sscale[nl] = 1;
        snum[nl++] = 0;
    }
    if (p->hx > 0) {
        opt[nl] = PL_LEGEND_SYMBOL;
        text[nl] = "the default preset";
        lcol[nl] = scol[nl] = C_BLACK;
        lsty[nl] = 1;
        lwid[nl] = 1;
        sym[nl] = "◯";
        sscale[nl] = 1.6;
        snum[nl++] = 1;
    }
    for (int k = 0; k < nl; k++)
        tcol[k] = C_BLACK;
    PLFLT lw, lh, def, ht;
    plgchr(&def, &ht);   /* below the tick labels and the x label: four lines down */
    if (nl > 0)
        pllegend(&lw, &lh, PL_LEGEND_BACKGROUND | PL_LEGEND_BOUNDING_BOX,
                 PL_POSITION_BOTTOM | PL_POSITION_OUTSIDE, 0.0, 4.0 * ht / a.hmm, 0.08,
                 C_BG, C_BLACK, 1, nl, 1, nl, opt, 0.8, 0.75, 1.7, 0.0, tcol, text, NULL, NULL,
                 NULL, NULL, lcol, lsty, lwid, scol, sscale, snum, sym);
}

int wp_draw(const wp_panel *panels, int np, const char *caption, const char *path, int w, int h)
{
    int most = 0;
    for (int k = 0; k < np; k++) {
        int rows = panels[k].nseries + (panels[k].floor > 0) + (panels[k].hx > 0);
        most = rows > most ? rows : most;
    }
    /* PLplot exits the process on a file it cannot open: try it first */
    FILE *f = fopen(path, "wb");
    if (!f || fclose(f)) {
        fprintf(stderr, "bench_accuracy: cannot write %s\n", path);
        return -1;
    }
    PLINT strm;
    plmkstrm(&strm);
    plsdev("pngcairo");
    plsfnam(path);
    plspage(0, 0, w, h, 0, 0);
    plscmap0n(C_FIRST + WP_MAX_SERIES);
    plscol0(C_BG, 255, 255, 255);
    plscol0(C_BLACK, 0, 0, 0);
    plscol0(C_GREY, 100, 100, 100);
    plscol0(C_GRID, 225, 225, 225);
    for (int s = 0; s < WP_MAX_SERIES; s++)
        plscol0(C_FIRST + s, colours[s][0], colours[s][1], colours[s][2]);
    plinit();
    pladv(0);
    plschr(0, BASE);
    /* the legend's rows below the panels (about 22 px each) under the x label */
    double legend = (50.0 + 22.0 * most) / h, bottom = fmin(0.6, legend + 0.02);
    for (int k = 0; k < np; k++)
        panel(&panels[k], (double)k / np + 0.075, (k + 1.0) / np - 0.015, bottom, 0.86);
    plvpor(0, 1, 0, 1);
    plcol0(C_BLACK);
    plmtex("t", -1.6, 0.01, 0.0, caption);
    plend1();
    f = fopen(path, "rb");
    unsigned char head[4] = {0};
    size_t got = f ? fread(head, 1, sizeof head, f) : 0;
    if (f)
        fclose(f);
    if (got != sizeof head || memcmp(head + 1, "PNG", 3)) {
        fprintf(stderr, "bench_accuracy: PLplot wrote no PNG to %s (is plplot-driver-cairo "
                "installed?)\n", path);
        return -1;
    }
    return 0;
}
