/* Statistics of time series: what a report or a comparison computes from the samples of a
 * chaotic run. A mean over a window comes with a 95 % confidence interval from batch means:
 * the window is cut into batches longer than the series' correlation time, so the batch
 * means are close to independent, and Student's t over them gives the interval. GSL does
 * the arithmetic (gsl_statistics, gsl_cdf); nothing here is hand-rolled statistics. */
#include <granite/granite.h>

#include <gsl/gsl_cdf.h>
#include <gsl/gsl_fit.h>
#include <gsl/gsl_statistics_double.h>
#include <math.h>
#include <stdlib.h>

double gr_observe_mean(const double *x, int a, int b)
{
    return b > a ? gsl_stats_mean(x + a, 1, (size_t)(b - a)) : NAN;
}

/* Integrated autocorrelation time of x[0..n) in samples: 1 + 2 sum_k rho_k, summed while
 * rho_k stays positive (the usual initial-positive-sequence cut, which keeps the noise of
 * the long lags out). 1 for uncorrelated samples. */
double gr_observe_correlation_time(const double *x, int n)
{
    if (n < 4)
        return NAN;
    double mean = gsl_stats_mean(x, 1, (size_t)n), var = gsl_stats_variance_m(x, 1, n, mean);
    if (!(var > 0))
        return 1.0;
    double tau = 1.0;
    for (int k = 1; k < n / 2; k++) {
        double c = 0;
        for (int i = 0; i + k < n; i++)
            c += (x[i] - mean) * (x[i + k] - mean);
        double rho = c / ((double)(n - k) * var);
        if (!(rho > 0))
            break;
        tau += 2 * rho;
    }
    return tau;
}

int gr_observe_batch_means(const double *x, int n, int nbatch, double *means)
{
    if (nbatch < 2 || n < nbatch)
        return 0;
    for (int b = 0; b < nbatch; b++) {
        int lo = (int)((long)n * b / nbatch), hi = (int)((long)n * (b + 1) / nbatch);
        means[b] = gsl_stats_mean(x + lo, 1, (size_t)(hi - lo));
    }
    return nbatch;
}

gr_interval gr_observe_interval(const double *v, int n)
{
    gr_interval iv = {.mean = NAN, .half = NAN, .n = n};
    if (n < 1)
        return iv;
    iv.mean = gsl_stats_mean(v, 1, (size_t)n);
    if (n < 2)
        return iv;
    double sd = gsl_stats_sd_m(v, 1, (size_t)n, iv.mean);
    iv.half = gsl_cdf_tdist_Pinv(0.975, n - 1) * sd / sqrt((double)n);
    return iv;
}

/* The batch count: as many batches as the window holds of length at least `min_len`
 * samples, between 4 and 20 (fewer than 4 makes the t quantile huge; more than 20 gains
 * little). 0 when the window is shorter than 4 batches of min_len. */
int gr_observe_batch_count(int n, double min_len)
{
    int nb = min_len > 0 ? (int)floor(n / min_len) : n;
    nb = nb > 20 ? 20 : nb;
    return nb >= 4 ? nb : 0;
}

gr_interval gr_observe_trend(const double *t, const double *x, int n)
{
    gr_interval iv = {.mean = NAN, .half = NAN, .n = n};
    if (n < 3)
        return iv;
    double c0, c1, cov00, cov01, cov11, sumsq;
    gsl_fit_linear(t, 1, x, 1, (size_t)n, &c0, &c1, &cov00, &cov01, &cov11, &sumsq);
    iv.mean = c1;
    iv.half = gsl_cdf_tdist_Pinv(0.975, n - 2) * sqrt(cov11);
    return iv;
}
