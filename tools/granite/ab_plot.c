/* granite ab's picture: one panel per observable, the variants side by side in each, every
 * replicate a grey dot and the mean a coloured mark with its 95 % interval as a bar. Drawn
 * with cairo, like the study's figures. */
#include "ab.h"

#include <cairo/cairo.h>
#include <math.h>
#include <stdio.h>

#define PANEL_W 380.0
#define PANEL_H 270.0
#define TOP 40.0
#define LEFT 70.0     /* inside a panel: room for the tick labels */
#define RIGHT 16.0
#define HEAD 34.0     /* the panel's title */
#define FOOT 40.0     /* the variants' names */

static const double colour[6][3] = {{0.00, 0.45, 0.70}, {0.85, 0.33, 0.10},
                                    {0.20, 0.60, 0.30}, {0.55, 0.25, 0.60},
                                    {0.80, 0.60, 0.10}, {0.30, 0.30, 0.30}};

static void text(cairo_t *cr, double x, double y, const char *s, double size, double align)
{
    cairo_text_extents_t e;
    cairo_set_font_size(cr, size);
    cairo_text_extents(cr, s, &e);
    cairo_move_to(cr, x - align * e.width, y);
    cairo_show_text(cr, s);
}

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

static void axis(cairo_t *cr, double x0, double y0, double w, double h, double lo, double hi)
{
    cairo_set_source_rgb(cr, 0.2, 0.2, 0.2);
    cairo_set_line_width(cr, 1.0);
    cairo_rectangle(cr, x0, y0, w, h);
    cairo_stroke(cr);
    for (int k = 0; k <= 4; k++) {
        double v = lo + (hi - lo) * k / 4.0, y = y0 + h - h * k / 4.0;
        char buf[32];
        snprintf(buf, sizeof buf, "%.4g", v);
        cairo_set_source_rgb(cr, 0.85, 0.85, 0.85);
        cairo_move_to(cr, x0, y);
        cairo_line_to(cr, x0 + w, y);
        cairo_stroke(cr);
        cairo_set_source_rgb(cr, 0.2, 0.2, 0.2);
        text(cr, x0 - 6, y + 4, buf, 11, 1.0);
    }
}

static void variant(cairo_t *cr, const ab_series *s, int v, double x, double slot,
                    double y0, double h, double lo, double hi)
{
    const double *c = colour[v % 6];
    int n = s->npoints[v];
    for (int k = 0; k < n; k++) {   /* the replicates, spread a little across the slot */
        double p = s->points[v][k];
        if (!isfinite(p))
            continue;
        double dx = n > 1 ? (k / (n - 1.0) - 0.5) * 0.3 * slot : 0;
        cairo_set_source_rgba(cr, 0.4, 0.4, 0.4, 0.6);
        cairo_arc(cr, x - 0.22 * slot + dx, y0 + h * (hi - p) / (hi - lo), 3.0, 0, 2 * M_PI);
        cairo_fill(cr);
    }
    if (!isfinite(s->mean[v]))
        return;
    double ym = y0 + h * (hi - s->mean[v]) / (hi - lo), xm = x + 0.12 * slot;
    cairo_set_source_rgb(cr, c[0], c[1], c[2]);
    if (isfinite(s->half[v])) {
        double ya = y0 + h * (hi - s->mean[v] - s->half[v]) / (hi - lo);
        double yb = y0 + h * (hi - s->mean[v] + s->half[v]) / (hi - lo);
        cairo_set_line_width(cr, 2.0);
        cairo_move_to(cr, xm, ya);
        cairo_line_to(cr, xm, yb);
        cairo_move_to(cr, xm - 6, ya);
        cairo_line_to(cr, xm + 6, ya);
        cairo_move_to(cr, xm - 6, yb);
        cairo_line_to(cr, xm + 6, yb);
        cairo_stroke(cr);
    }
    cairo_rectangle(cr, xm - 5, ym - 5, 10, 10);
    cairo_fill(cr);
}

static void panel(cairo_t *cr, const ab_series *s, double px, double py)
{
    double x0 = px + LEFT, y0 = py + HEAD, w = PANEL_W - LEFT - RIGHT, h = PANEL_H - HEAD - FOOT;
    double lo, hi;
    range(s, &lo, &hi);
    char title[200];
    snprintf(title, sizeof title, "%s%s%s%s", s->label, s->unit[0] ? " [" : "", s->unit,
             s->unit[0] ? "]" : "");
    cairo_set_source_rgb(cr, 0, 0, 0);
    text(cr, px + PANEL_W / 2, py + 22, title, 13, 0.5);
    axis(cr, x0, y0, w, h, lo, hi);
    double slot = w / s->nv;
    for (int v = 0; v < s->nv; v++) {
        double x = x0 + (v + 0.5) * slot;
        variant(cr, s, v, x, slot, y0, h, lo, hi);
        cairo_set_source_rgb(cr, 0, 0, 0);
        text(cr, x, y0 + h + 18, s->vname[v], 12, 0.5);
    }
}

int ab_plot(const char *path, const ab_series *s, int ns, const char *title)
{
    int cols = ns < 3 ? ns : 3, rows = (ns + cols - 1) / cols;
    int W = (int)(cols * PANEL_W), H = (int)(TOP + rows * PANEL_H);
    cairo_surface_t *sf = cairo_image_surface_create(CAIRO_FORMAT_RGB24, W, H);
    cairo_t *cr = cairo_create(sf);
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_source_rgb(cr, 0, 0, 0);
    text(cr, 12, 26, title, 15, 0);
    for (int k = 0; k < ns; k++)
        panel(cr, &s[k], (k % cols) * PANEL_W, TOP + (double)(k / cols) * PANEL_H);
    cairo_destroy(cr);
    cairo_status_t st = cairo_surface_write_to_png(sf, path);
    cairo_surface_destroy(sf);
    if (st != CAIRO_STATUS_SUCCESS) {
        fprintf(stderr, "granite ab: cannot write %s: %s\n", path, cairo_status_to_string(st));
        return EXIT_IO;
    }
    return EXIT_OK;
}
