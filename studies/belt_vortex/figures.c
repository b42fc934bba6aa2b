/* Pictures a person looks at, drawn with cairo: coloured-layer snapshots (paper Fig. 3),
 * particle trajectories with a start dot and an end arrow (Fig. 4), and wall stresses over
 * time with the weight as a dashed line (Fig. 5). All in 2D scene coordinates (x, y up). */
#include "belt_vortex.h"

#include <cairo/cairo.h>
#include <math.h>
#include <string.h>

#define MARGIN 50.0

typedef struct frame_map {
    double x0, y0, x1, y1;   /* scene box */
    double sx, ox, oy;       /* scale and offset: px = ox + sx x, py = oy - sx y */
} frame_map;

static frame_map fit(double x0, double y0, double x1, double y1, int w, int h, double top)
{
    frame_map m = {x0, y0, x1, y1, 0, 0, 0};
    double sx = (w - 2 * MARGIN) / (x1 - x0), sy = (h - MARGIN - top) / (y1 - y0);
    m.sx = fmin(sx, sy);
    m.ox = 0.5 * w - m.sx * 0.5 * (x0 + x1);
    m.oy = h - 0.5 * MARGIN;
    m.oy = top + 0.5 * (h - MARGIN - top) + m.sx * 0.5 * (y0 + y1) + 0.25 * MARGIN;
    return m;
}

static double px(const frame_map *m, double x) { return m->ox + m->sx * x; }
static double py(const frame_map *m, double y) { return m->oy - m->sx * y; }

static const double palette[8][3] = {
    {0.85, 0.33, 0.10}, {0.93, 0.87, 0.60}, {0.00, 0.45, 0.70}, {0.95, 0.90, 0.75},
    {0.20, 0.60, 0.30}, {0.93, 0.87, 0.60}, {0.55, 0.25, 0.60}, {0.95, 0.90, 0.75}};

static void title(cairo_t *cr, double x, double y, const char *text, double size)
{
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr, size);
    cairo_move_to(cr, x, y);
    cairo_show_text(cr, text);
}

static void box_outline(cairo_t *cr, const frame_map *m)
{
    cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
    cairo_set_line_width(cr, 2.0);
    cairo_move_to(cr, px(m, m->x0), py(m, m->y1));
    cairo_line_to(cr, px(m, m->x0), py(m, m->y0));
    cairo_line_to(cr, px(m, m->x1), py(m, m->y0));
    cairo_line_to(cr, px(m, m->x1), py(m, m->y1));
    cairo_stroke(cr);
}

static int finish(cairo_surface_t *s, cairo_t *cr, const char *path, gr_diag *d)
{
    cairo_destroy(cr);
    cairo_status_t st = cairo_surface_write_to_png(s, path);
    cairo_surface_destroy(s);
    if (st != CAIRO_STATUS_SUCCESS)
        return gr_diag_set(d, GR_ERR_IO, "cannot write %s: %s", path,
                           cairo_status_to_string(st));
    return GR_OK;
}

static cairo_t *canvas(int w, int h, cairo_surface_t **s)
{
    *s = cairo_image_surface_create(CAIRO_FORMAT_RGB24, w, h);
    cairo_t *cr = cairo_create(*s);
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    return cr;
}

int bv_fig_layers(gr_sim *sim, const double box[4], const char *caption, const char *path,
                  int w, int h, gr_diag *d)
{
    cairo_surface_t *s;
    cairo_t *cr = canvas(w, h, &s);
    frame_map m = fit(box[0], box[1], box[2], box[3], w, h, 30);
    const double *x = gr_sim_field(sim, GR_FIELD_POSITION, 0);
    const double *y = gr_sim_field(sim, GR_FIELD_POSITION, 1);
    const double *r = gr_sim_field(sim, GR_FIELD_RADIUS, 0);
    const int32_t *layer = gr_sim_layers(sim);
    for (size_t i = 0; i < gr_sim_count(sim); i++) {
        const double *c = palette[(layer[i] % 8 + 8) % 8];
        cairo_set_source_rgb(cr, c[0], c[1], c[2]);
        cairo_arc(cr, px(&m, x[i]), py(&m, y[i]), fmax(m.sx * r[i], 0.6), 0, 2 * M_PI);
        cairo_fill(cr);
    }
    box_outline(cr, &m);
    title(cr, MARGIN, 22, caption, 15);
    return finish(s, cr, path, d);
}

static void arrow_head(cairo_t *cr, double x, double y, double dx, double dy, double len)
{
    double l = hypot(dx, dy);
    if (l == 0)
        return;
    dx /= l;
    dy /= l;
    cairo_move_to(cr, x, y);
    cairo_line_to(cr, x - len * dx + 0.5 * len * dy, y - len * dy - 0.5 * len * dx);
    cairo_line_to(cr, x - len * dx - 0.5 * len * dy, y - len * dy + 0.5 * len * dx);
    cairo_close_path(cr);
    cairo_fill(cr);
}

/* tracks: ntrack polylines of nsamp points, xy[(t * nsamp + s) * 2 + {0,1}] */
int bv_fig_tracks(const double *xy, int ntrack, int nsamp, const double box[4],
                  const char *caption, const char *path, int w, int h, gr_diag *d)
{
    cairo_surface_t *s;
    cairo_t *cr = canvas(w, h, &s);
    frame_map m = fit(box[0], box[1], box[2], box[3], w, h, 30);
    box_outline(cr, &m);
    cairo_set_line_width(cr, 1.4);
    for (int t = 0; t < ntrack && nsamp > 0; t++) {
        const double *q = xy + (size_t)t * nsamp * 2;
        const double *c = palette[(2 * t) % 8];
        cairo_set_source_rgb(cr, c[0] * 0.8, c[1] * 0.8, c[2] * 0.8);
        cairo_move_to(cr, px(&m, q[0]), py(&m, q[1]));
        for (int k = 1; k < nsamp; k++)
            cairo_line_to(cr, px(&m, q[2 * k]), py(&m, q[2 * k + 1]));
        cairo_stroke(cr);
        cairo_arc(cr, px(&m, q[0]), py(&m, q[1]), 4, 0, 2 * M_PI);
        cairo_fill(cr);
        int a = nsamp > 3 ? nsamp - 3 : 0;
        double ex = px(&m, q[2 * (nsamp - 1)]), ey = py(&m, q[2 * (nsamp - 1) + 1]);
        arrow_head(cr, ex, ey, ex - px(&m, q[2 * a]), ey - py(&m, q[2 * a + 1]), 11);
    }
    title(cr, MARGIN, 22, caption, 15);
    return finish(s, cr, path, d);
}

/* one panel of a time plot: axes with ticks, a curve per series, an optional dashed level */
typedef struct panel {
    double x, y, w, h;          /* pixels */
    double t0, t1, v0, v1;      /* data ranges */
} panel;

static double nice_step(double range)
{
    double raw = range / 5, mag = pow(10, floor(log10(raw))), f = raw / mag;
    return (f < 1.5 ? 1 : f < 3.5 ? 2 : f < 7.5 ? 5 : 10) * mag;
}

static void axes(cairo_t *cr, const panel *pn, const char *ylabel, const char *xlabel)
{
    char txt[64];
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_set_line_width(cr, 1.0);
    cairo_rectangle(cr, pn->x, pn->y, pn->w, pn->h);
    cairo_stroke(cr);
    cairo_set_font_size(cr, 11);
    double st = nice_step(pn->v1 - pn->v0);
    for (double v = ceil(pn->v0 / st) * st; v <= pn->v1 + 1e-9 * st; v += st) {
        double y = pn->y + pn->h * (1 - (v - pn->v0) / (pn->v1 - pn->v0));
        cairo_move_to(cr, pn->x - 4, y);
        cairo_line_to(cr, pn->x, y);
        cairo_stroke(cr);
        snprintf(txt, sizeof txt, "%g", fabs(v) < 1e-12 * st ? 0.0 : v);
        cairo_move_to(cr, pn->x - 8 - 6.2 * (double)strlen(txt), y + 4);
        cairo_show_text(cr, txt);
    }
    st = nice_step(pn->t1 - pn->t0);
    for (double t = ceil(pn->t0 / st) * st; t <= pn->t1 + 1e-9 * st; t += st) {
        double x = pn->x + pn->w * (t - pn->t0) / (pn->t1 - pn->t0);
        cairo_move_to(cr, x, pn->y + pn->h);
        cairo_line_to(cr, x, pn->y + pn->h + 4);
        cairo_stroke(cr);
        snprintf(txt, sizeof txt, "%g", t);
        cairo_move_to(cr, x - 3.1 * (double)strlen(txt), pn->y + pn->h + 16);
        cairo_show_text(cr, txt);
    }
    cairo_move_to(cr, pn->x, pn->y - 6);
    cairo_show_text(cr, ylabel);
    if (xlabel) {
        cairo_move_to(cr, pn->x + pn->w - 60, pn->y + pn->h + 30);
        cairo_show_text(cr, xlabel);
    }
}

static void curve(cairo_t *cr, const panel *pn, const double *t, const double *v, int n)
{
    for (int k = 0; k < n; k++) {
        double x = pn->x + pn->w * (t[k] - pn->t0) / (pn->t1 - pn->t0);
        double y = pn->y + pn->h * (1 - (v[k] - pn->v0) / (pn->v1 - pn->v0));
        if (k == 0)
            cairo_move_to(cr, x, y);
        else
            cairo_line_to(cr, x, y);
    }
    cairo_stroke(cr);
}

static void range_of(const double *const *v, int ns, int n, double extra, double *lo,
                     double *hi)
{
    *lo = fmin(0, extra);
    *hi = fmax(0, extra);
    for (int s = 0; s < ns; s++)
        for (int k = 0; k < n; k++) {
            *lo = fmin(*lo, v[s][k]);
            *hi = fmax(*hi, v[s][k]);
        }
    double pad = 0.08 * (*hi - *lo + 1e-30);
    *hi += pad;
    *lo = *lo < 0 ? *lo - pad : *lo;
}

static const double curve_rgb[4][3] = {
    {0.0, 0.0, 0.0}, {0.80, 0.15, 0.10}, {0.10, 0.35, 0.80}, {0.15, 0.55, 0.20}};

/* normal (top) and shear (bottom) stresses of ns walls over n samples */
int bv_fig_stresses(const double *t, int n, const double *const *sn, const double *const *tau,
                    const char *const *names, int ns, double weight, const char *path, int w,
                    int h, gr_diag *d)
{
    cairo_surface_t *s;
    cairo_t *cr = canvas(w, h, &s);
    cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    double ph = (h - 110) / 2.0;
    panel top = {80, 40, w - 200, ph, t[0], t[n - 1] > t[0] ? t[n - 1] : t[0] + 1, 0, 1};
    panel bot = top;
    bot.y = top.y + ph + 45;
    range_of(sn, ns, n, weight, &top.v0, &top.v1);
    range_of(tau, ns, n, 0, &bot.v0, &bot.v1);
    axes(cr, &top, "(a) normal stress sigma_n, N/m", NULL);
    axes(cr, &bot, "(b) shear stress tau, N/m", "time, s");
    for (int k = 0; k < ns; k++) {
        const double *c = curve_rgb[(k + 1) % 4];
        cairo_set_source_rgb(cr, c[0], c[1], c[2]);
        cairo_set_line_width(cr, 1.6);
        curve(cr, &top, t, sn[k], n);
        curve(cr, &bot, t, tau[k], n);
        char label[64];
        snprintf(label, sizeof label, "%d: %s", k + 1, names[k]);
        cairo_move_to(cr, top.x + top.w + 15, top.y + 20 + 18 * k);
        cairo_show_text(cr, label);
    }
    if (weight > 0) {   /* the weight of the material spread over the floor */
        double dash[] = {6, 4};
        cairo_set_dash(cr, dash, 2, 0);
        cairo_set_source_rgb(cr, 0.3, 0.3, 0.3);
        double wt[2] = {top.t0, top.t1}, wv[2] = {weight, weight};
        curve(cr, &top, wt, wv, 2);
        cairo_set_dash(cr, NULL, 0, 0);
        cairo_move_to(cr, top.x + top.w + 15, top.y + 20 + 18 * ns);
        cairo_show_text(cr, "- - weight/l");
    }
    return finish(s, cr, path, d);
}
