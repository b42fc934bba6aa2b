/* Observables of a heap at rest: the translational kinetic energy a settle criterion uses,
 * its scale (the mean particle's m g d), and the angle of repose. Through the public API
 * only: any program that holds a gr_sim can call them. */
#include <granite/granite.h>

#include <math.h>
#include <stdlib.h>
#include <string.h>

static double mean(const double *x, size_t n)
{
    double s = 0;
    for (size_t i = 0; i < n; i++)
        s += x[i];
    return n ? s / (double)n : 0.0;
}

double gr_observe_translational_ke(const gr_sim *sim)
{
    const double *m = gr_sim_field(sim, GR_FIELD_MASS, 0);
    double e = 0;
    for (size_t i = 0; i < gr_sim_count(sim); i++) {
        double v2 = 0;
        for (int a = 0; a < gr_sim_dim(sim); a++) {
            double v = gr_sim_field(sim, GR_FIELD_VELOCITY, a)[i];
            v2 += v * v;
        }
        e += 0.5 * m[i] * v2;
    }
    return e;
}

double gr_observe_settle_scale(const gr_sim *sim, double g)
{
    size_t n = gr_sim_count(sim);
    double m = mean(gr_sim_field(sim, GR_FIELD_MASS, 0), n);
    double d = 2.0 * mean(gr_sim_field(sim, GR_FIELD_RADIUS, 0), n);
    return m * g * d;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* The heap's geometry: the horizontal axes (all but `up`), the median centre, and per
 * particle the horizontal distance from it. */
typedef struct heap {
    const gr_sim *sim;
    int up, h[2], nh;
    double c[2];
} heap;

static double heap_rho(const heap *hp, size_t i)
{
    double rho2 = 0;
    for (int k = 0; k < hp->nh; k++) {
        double dx = gr_sim_field(hp->sim, GR_FIELD_POSITION, hp->h[k])[i] - hp->c[k];
        rho2 += dx * dx;
    }
    return sqrt(rho2);
}

static int heap_init(heap *hp, const gr_sim *sim, int up)
{
    size_t n = gr_sim_count(sim);
    hp->sim = sim;
    hp->up = up;
    hp->nh = 0;
    for (int a = 0; a < gr_sim_dim(sim); a++)
        if (a != up)
            hp->h[hp->nh++] = a;
    double *w = malloc(n * sizeof *w);
    if (!w)
        return -1;
    for (int k = 0; k < hp->nh; k++) {
        memcpy(w, gr_sim_field(sim, GR_FIELD_POSITION, hp->h[k]), n * sizeof *w);
        qsort(w, n, sizeof *w, cmp_double);
        hp->c[k] = n % 2 ? w[n / 2] : 0.5 * (w[n / 2 - 1] + w[n / 2]);
    }
    free(w);
    return 0;
}

/* slope of the flank: least squares over the bins between 20% and 80% of the height */
static double flank_angle(const double *top, size_t nbins, double width)
{
    double H = 0;
    for (size_t b = 0; b < nbins; b++)
        if (top[b] > H)
            H = top[b];
    double s1 = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (size_t b = 0; b < nbins; b++) {
        if (!(top[b] >= 0.2 * H && top[b] <= 0.8 * H))
            continue;
        double x = ((double)b + 0.5) * width;
        s1 += 1;
        sx += x;
        sy += top[b];
        sxx += x * x;
        sxy += x * top[b];
    }
    double den = s1 * sxx - sx * sx;
    if (s1 < 3 || !(den > 0))
        return NAN;
    double slope = (s1 * sxy - sx * sy) / den;
    return slope < 0 ? atan(-slope) * 180.0 / M_PI : 0.0;
}

double gr_observe_repose_angle(const gr_sim *sim, int up)
{
    size_t n = gr_sim_count(sim);
    heap hp;
    if (n < 10 || up < 0 || up >= gr_sim_dim(sim) || heap_init(&hp, sim, up))
        return NAN;
    const double *r = gr_sim_field(sim, GR_FIELD_RADIUS, 0);
    const double *y = gr_sim_field(sim, GR_FIELD_POSITION, up);
    double base = INFINITY, far = 0, width = 2.0 * mean(r, n);
    for (size_t i = 0; i < n; i++) {
        base = fmin(base, y[i] - r[i]);
        far = fmax(far, heap_rho(&hp, i));
    }
    size_t nbins = (size_t)(far / width) + 1;
    double *top = malloc(nbins * sizeof *top);
    if (!top)
        return NAN;
    for (size_t b = 0; b < nbins; b++)
        top[b] = -1.0;
    for (size_t i = 0; i < n; i++) {
        size_t b = (size_t)(heap_rho(&hp, i) / width);
        top[b] = fmax(top[b], y[i] + r[i] - base);
    }
    double angle = flank_angle(top, nbins, width);
    free(top);
    return angle;
}
