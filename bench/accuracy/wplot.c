/* Log-log work-precision panels drawn with cairo (the library the core's figures use, so the
 * study needs no new dependency). Axes span whole decades around the data; points that are
 * not finite and positive are left out (an error of exactly 0 has no place on a log axis). */
#include "wplot.h"

#include <cairo/cairo.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

static const double colours[WP_MAX_SERIES][3] = {
    {0.00, 0.45, 0.70}, {0.85, 0.33, 0.10}, {0.20, 0.60, 0.30}, {0.55, 0.25, 0.60},
    {0.80, 0.60, 0.00}, {0.30, 0.30, 0.30}, {0.00, 0.65, 0.65}, {0.70, 0.10, 0.40}};

typedef struct axes {
    double x0, y0, x1, y1;      /* pixel box */
    double lx0, lx1, ly0, ly1;  /* log10 range */
} axes;

static int usable(double x, double y)
{
    return isfinite(x) && isfinite(y) && x > 0 && y > 0;
}

static double ax_px(const axes *a, double x)
{
    return a->x0 + (log10(x) - a->lx0) / (a->lx1 - a->lx0) * (a->x1 - a->x0);
}

static double ax_py(const axes *a, double y)
{
    return a->y1 - (log10(y) - a->ly0) / (a->ly1 - a->ly0) * (a->y1 - a->y0);
}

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

static void text_at(cairo_t *cr, double x, double y, const char *s, double size, double align)
{
    cairo_text_extents_t e;
    cairo_set_font_size(cr, size);
    cairo_text_extents(cr, s, &e);
    cairo_move_to(cr, x - align * e.width, y);
    cairo_show_text(cr, s);
}

static void decade_label(char *buf, size_t n, double d)
{
    snprintf(buf, n, "1e%d", (int)d);
    if (d == 0)
        snprintf(buf, n, "1");
    else if (d == 1)
        snprintf(buf, n, "10");
}

static void grid_and_ticks(cairo_t *cr, const axes *a)
{
    char buf[32];
    cairo_set_line_width(cr, 1.0);
    for (double d = a->lx0; d <= a->lx1; d++)
        for (int m = 1; m < 10 && d + log10(m) <= a->lx1 + 1e-9; m++) {
            double x = ax_px(a, pow(10, d) * m);
            cairo_set_source_rgb(cr, m == 1 ? 0.82 : 0.93, m == 1 ? 0.82 : 0.93, m == 1 ? 0.82 : 0.93);
            cairo_move_to(cr, x, a->y0), cairo_line_to(cr, x, a->y1), cairo_stroke(cr);
            if (m == 1) {
                cairo_set_source_rgb(cr, 0, 0, 0);
                decade_label(buf, sizeof buf, d);
                text_at(cr, x, a->y1 + 16, buf, 12, 0.5);
            }
        }
    for (double d = a->ly0; d <= a->ly1; d++)
        for (int m = 1; m < 10 && d + log10(m) <= a->ly1 + 1e-9; m++) {
            double y = ax_py(a, pow(10, d) * m);
            cairo_set_source_rgb(cr, m == 1 ? 0.82 : 0.93, m == 1 ? 0.82 : 0.93, m == 1 ? 0.82 : 0.93);
            cairo_move_to(cr, a->x0, y), cairo_line_to(cr, a->x1, y), cairo_stroke(cr);
            if (m == 1) {
                cairo_set_source_rgb(cr, 0, 0, 0);
                decade_label(buf, sizeof buf, d);
                text_at(cr, a->x0 - 6, y + 4, buf, 12, 1.0);
            }
        }
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_rectangle(cr, a->x0, a->y0, a->x1 - a->x0, a->y1 - a->y0);
    cairo_stroke(cr);
}

static void marker(cairo_t *cr, int shape, double x, double y, double r)
{
    cairo_new_path(cr);   /* text leaves a current point that would join the outline */
    switch (shape % 4) {
    case 0: cairo_arc(cr, x, y, r, 0, 2 * M_PI); break;
    case 1: cairo_rectangle(cr, x - r, y - r, 2 * r, 2 * r); break;
    case 2:
        cairo_move_to(cr, x, y - 1.2 * r), cairo_line_to(cr, x + 1.1 * r, y + 0.8 * r);
        cairo_line_to(cr, x - 1.1 * r, y + 0.8 * r), cairo_close_path(cr);
        break;
    default:
        cairo_move_to(cr, x, y - 1.3 * r), cairo_line_to(cr, x + 1.3 * r, y);
        cairo_line_to(cr, x, y + 1.3 * r), cairo_line_to(cr, x - 1.3 * r, y);
        cairo_close_path(cr);
    }
    cairo_fill(cr);
}

static void draw_series(cairo_t *cr, const axes *a, const wp_series *s, int idx)
{
    const double *c = colours[idx % WP_MAX_SERIES];
    cairo_set_source_rgb(cr, c[0], c[1], c[2]);
    cairo_set_line_width(cr, 1.8);
    int pen = 0;
    for (int k = 0; s->lines && k < s->n; k++) {
        if (!usable(s->x[k], s->y[k])) {
            pen = 0;
            continue;
        }
        double x = ax_px(a, s->x[k]), y = ax_py(a, s->y[k]);
        if (pen)
            cairo_line_to(cr, x, y);
        else
            cairo_move_to(cr, x, y);
        pen = 1;
    }
    cairo_stroke(cr);
    for (int k = 0; k < s->n; k++) {
        if (!usable(s->x[k], s->y[k]))
            continue;
        double x = ax_px(a, s->x[k]), y = ax_py(a, s->y[k]);
        cairo_set_source_rgb(cr, c[0], c[1], c[2]);
        marker(cr, idx, x, y, 4.5);
        if (s->label[k][0]) {
            cairo_set_source_rgb(cr, 0.25 * c[0], 0.25 * c[1], 0.25 * c[2]);
            text_at(cr, x + 6, y - 5, s->label[k], 10, 0);
        }
    }
}

static void legend(cairo_t *cr, const wp_panel *p, const axes *a)
{
    double x = a->x0 + 8, y = a->y1 + 58;
    for (int s = 0; s < p->nseries; s++) {
        const double *c = colours[s % WP_MAX_SERIES];
        cairo_set_source_rgb(cr, c[0], c[1], c[2]);
        marker(cr, s, x + 4, y - 4, 4.5);
        cairo_set_source_rgb(cr, 0, 0, 0);
        text_at(cr, x + 14, y, p->s[s].name, 12, 0);
        y += 17;
    }
    if (p->floor > 0) {
        cairo_set_source_rgb(cr, 0.4, 0.4, 0.4);
        double dash[] = {5, 4};
        cairo_set_dash(cr, dash, 2, 0);
        cairo_move_to(cr, x - 2, y - 4), cairo_line_to(cr, x + 10, y - 4), cairo_stroke(cr);
        cairo_set_dash(cr, NULL, 0, 0);
        cairo_set_source_rgb(cr, 0, 0, 0);
        text_at(cr, x + 14, y, p->floor_label, 12, 0);
        y += 17;
    }
    if (p->hx > 0) {
        cairo_set_source_rgb(cr, 0, 0, 0);
        cairo_set_line_width(cr, 1.5);
        cairo_new_path(cr);
        cairo_arc(cr, x + 4, y - 4, 8, 0, 2 * M_PI), cairo_stroke(cr);
        text_at(cr, x + 14, y, "the default preset", 12, 0);
    }
}

static void panel(cairo_t *cr, const wp_panel *p, double left, double width, double height,
                  double legend_h)
{
    axes a = {left + 70, 50, left + width - 20, height - legend_h - 50, 0, 0, 0, 0};
    ranges(p, &a);
    cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    grid_and_ticks(cr, &a);
    cairo_save(cr);
    cairo_rectangle(cr, a.x0, a.y0, a.x1 - a.x0, a.y1 - a.y0);
    cairo_clip(cr);
    if (p->floor > 0) {
        double dash[] = {5, 4}, y = ax_py(&a, p->floor);
        cairo_set_source_rgb(cr, 0.4, 0.4, 0.4);
        cairo_set_line_width(cr, 1.2);
        cairo_set_dash(cr, dash, 2, 0);
        cairo_move_to(cr, a.x0, y), cairo_line_to(cr, a.x1, y), cairo_stroke(cr);
        cairo_set_dash(cr, NULL, 0, 0);
    }
    for (int s = 0; s < p->nseries; s++)
        draw_series(cr, &a, &p->s[s], s);
    if (usable(p->hx, p->hy)) {
        cairo_set_source_rgb(cr, 0, 0, 0);
        cairo_set_line_width(cr, 1.5);
        cairo_new_path(cr);
        cairo_arc(cr, ax_px(&a, p->hx), ax_py(&a, p->hy), 9, 0, 2 * M_PI);
        cairo_stroke(cr);
    }
    cairo_restore(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    text_at(cr, 0.5 * (a.x0 + a.x1), 36, p->title, 14, 0.5);
    text_at(cr, 0.5 * (a.x0 + a.x1), a.y1 + 36, p->xlabel, 12, 0.5);
    cairo_save(cr);
    cairo_move_to(cr, left + 18, 0.5 * (a.y0 + a.y1));
    cairo_rotate(cr, -M_PI / 2);
    cairo_text_extents_t e;
    cairo_set_font_size(cr, 12);
    cairo_text_extents(cr, p->ylabel, &e);
    cairo_rel_move_to(cr, -0.5 * e.width, 0);
    cairo_show_text(cr, p->ylabel);
    cairo_restore(cr);
    legend(cr, p, &a);
}

int wp_draw(const wp_panel *panels, int np, const char *caption, const char *path, int w, int h)
{
    int most = 0;
    for (int k = 0; k < np; k++) {
        int rows = panels[k].nseries + (panels[k].floor > 0) + (panels[k].hx > 0);
        most = rows > most ? rows : most;
    }
    double legend_h = 48 + 17.0 * most;
    cairo_surface_t *s = cairo_image_surface_create(CAIRO_FORMAT_RGB24, w, h);
    cairo_t *cr = cairo_create(s);
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    for (int k = 0; k < np; k++)
        panel(cr, &panels[k], (double)w * k / np, (double)w / np, h, legend_h);
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_BOLD);
    text_at(cr, 12, 16, caption, 13, 0);
    cairo_destroy(cr);
    cairo_status_t st = cairo_surface_write_to_png(s, path);
    cairo_surface_destroy(s);
    if (st != CAIRO_STATUS_SUCCESS) {
        fprintf(stderr, "bench_accuracy: cannot write %s: %s\n", path, cairo_status_to_string(st));
        return -1;
    }
    return 0;
}
