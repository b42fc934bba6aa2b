/* granite ab's picture: one panel per observable, the variants side by side in each, every
 * replicate a grey dot and the mean a coloured square with its 95 % interval as a bar.
 * Drawn with PLplot (PNG through its cairo driver), like the study's figures. */
#include "ab.h"

#include <math.h>
#include <plplot.h>
#include <stdio.h>
#include <string.h>

#define PANEL_W 380
#define PANEL_H 270
#define TOP 40

enum { C_BG, C_BLACK, C_DOTS, C_GRID, C_FIRST };

static const unsigned char colour[6][3] = {{0, 114, 178}, {213, 94, 0},  {0, 158, 115},
                                           {204, 121, 167}, {230, 159, 0}, {80, 80, 80}};

/* the values' range, a little wider, never empty */
static void range(const ab_series *s, double *lo, double *hi)
{
    *lo = INFINITY;
    *hi = -INFINITY;
    for (int v = 0; v < s->nv; v++) {
        for (int k = 0; k < s->npoints[v]; k++)
            if (isfinite(s->points[v][k])) {
                *lo = fmin(*lo, s->points[v][k]);
                *hi = fmax(*hi, s->points[v][k]);
            }
        double h = isfinite(s->half[v]) ? s->half[v] : 0;
        if (isfinite(s->mean[v])) {
            *lo = fmin(*lo, s->mean[v] - h);
            *hi = fmax(*hi, s->mean[v] + h);
        }
    }
    if (!(*hi >= *lo)) {
        *lo = 0;
        *hi = 1;
    }
    double pad = *hi > *lo ? 0.08 * (*hi - *lo) : fmax(0.05 * fabs(*lo), 1e-12);
    *lo -= pad;
    *hi += pad;
}

/* one observable in the page's cell (col, row) of cols x rows below the title */
static void panel(const ab_series *s, int col, int row, int cols, int rows, int W, int H)
{
    double cw = 1.0 / cols, ch = (1.0 - (double)TOP / H) / rows;
    double x0 = col * cw, y1 = 1.0 - (double)TOP / H - row * ch;
    double lo, hi;
    range(s, &lo, &hi);
    plvpor(x0 + 70.0 / W, x0 + cw - 16.0 / W, y1 - ch + 40.0 / H, y1 - 34.0 / H);
    plwind(0, s->nv, lo, hi);
    plcol0(C_GRID);
    plbox("", 0, 0, "g", 0, 0);
    plcol0(C_BLACK);
    plbox("bc", 0, 0, "bcnstv", 0, 0);
    char title[200];
    snprintf(title, sizeof title, "%s%s%s%s", s->label, s->unit[0] ? " [" : "", s->unit,
             s->unit[0] ? "]" : "");
    plmtex("t", 1.0, 0.5, 0.5, title);
    for (int v = 0; v < s->nv; v++) {
        int n = s->npoints[v];
        plcol0(C_BLACK);
        plmtex("b", 1.4, (v + 0.5) / s->nv, 0.5, s->vname[v]);
        plcol0(C_DOTS);   /* the replicates, spread a little left of the mean */
        for (int k = 0; k < n; k++) {
            PLFLT p = s->points[v][k];
            if (!isfinite(p))
                continue;
            PLFLT x = v + 0.28 + (n > 1 ? (k / (n - 1.0) - 0.5) * 0.3 : 0);
            plstring(1, &x, &p, "●");
        }
        if (!isfinite(s->mean[v]))
            continue;
        PLFLT xm = v + 0.62, ym = s->mean[v];
        plcol0(C_FIRST + v % 6);
        if (isfinite(s->half[v])) {
            PLFLT ya = ym - s->half[v], yb = ym + s->half[v];
            plwidth(2);
            plerry(1, &xm, &ya, &yb);
            plwidth(1);
        }
        plstring(1, &xm, &ym, "■");
    }
}

int ab_plot(const char *path, const ab_series *s, int ns, const char *title)
{
    int cols = ns < 3 ? ns : 3, rows = (ns + cols - 1) / cols;
    int W = cols * PANEL_W, H = TOP + rows * PANEL_H;
    /* PLplot exits the process on a file it cannot open: try it first */
    FILE *f = fopen(path, "wb");
    if (!f || fclose(f)) {
        fprintf(stderr, "granite ab: cannot write %s\n", path);
        return EXIT_IO;
    }
    PLINT strm;
    plmkstrm(&strm);
    plsdev("pngcairo");
    plsfnam(path);
    plspage(0, 0, W, H, 0, 0);
    plscmap0n(C_FIRST + 6);
    plscol0(C_BG, 255, 255, 255);
    plscol0(C_BLACK, 0, 0, 0);
    plscol0a(C_DOTS, 100, 100, 100, 0.6);
    plscol0(C_GRID, 220, 220, 220);
    for (int k = 0; k < 6; k++)
        plscol0(C_FIRST + k, colour[k][0], colour[k][1], colour[k][2]);
    plinit();
    pladv(0);
    plschr(0, 0.7);
    for (int k = 0; k < ns; k++)
        panel(&s[k], k % cols, k / cols, cols, rows, W, H);
    plvpor(0, 1, 0, 1);
    plcol0(C_BLACK);
    plmtex("t", -1.6, 0.01, 0.0, title);
    plend1();
    unsigned char head[4] = {0};
    f = fopen(path, "rb");
    size_t got = f ? fread(head, 1, sizeof head, f) : 0;
    if (f)
        fclose(f);
    if (got != sizeof head || memcmp(head + 1, "PNG", 3)) {
        fprintf(stderr, "granite ab: PLplot wrote no PNG to %s (is plplot-driver-cairo "
                "installed?)\n", path);
        return EXIT_IO;
    }
    return EXIT_OK;
}
