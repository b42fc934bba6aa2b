/* The steady window of a run's samples and its batch means: the time averages a report or
 * a comparison takes, each with a 95 % interval from batches longer than the series'
 * correlation time (series.c has the statistics underneath). */
#include <granite/granite.h>

#include <math.h>

gr_window gr_observe_window(const double *t, int nsamp, double t_from,
                            const double *const *series, int nseries)
{
    gr_window w = {.tau = 1};
    while (w.from < nsamp && t[w.from] < t_from)
        w.from++;
    w.n = nsamp - w.from;
    for (int k = 0; k < nseries; k++) {
        double tk = gr_observe_correlation_time(series[k] + w.from, w.n);
        w.tau = isfinite(tk) && tk > w.tau ? tk : w.tau;
    }
    w.nb = gr_observe_batch_count(w.n, 2 * w.tau);
    w.len = w.nb ? (double)w.n / w.nb : 0;
    return w;
}

void gr_observe_window_batch(const gr_window *w, int b, int *lo, int *hi)
{
    int nb = w->nb ? w->nb : 1;
    *lo = w->from + (int)((long)w->n * b / nb);
    *hi = w->from + (int)((long)w->n * (b + 1) / nb);
}

gr_interval gr_observe_window_mean(const gr_window *w, const double *x)
{
    double bm[20];
    if (!w->nb)
        return (gr_interval){.mean = gr_observe_mean(x, w->from, w->from + w->n), .half = NAN,
                             .n = 1};
    gr_observe_batch_means(x + w->from, w->n, w->nb, bm);
    return gr_observe_interval(bm, w->nb);
}

/* a ratio of means per batch (not a mean of ratios: a sample with a small denominator
 * would dominate that) */
gr_interval gr_observe_window_ratio(const gr_window *w, const double *num, const double *den)
{
    double v[20];
    int nb = w->nb ? w->nb : 1;
    for (int b = 0; b < nb; b++) {
        int lo, hi;
        gr_observe_window_batch(w, b, &lo, &hi);
        v[b] = gr_observe_mean(num, lo, hi) / gr_observe_mean(den, lo, hi);
    }
    return gr_observe_interval(v, nb);
}
