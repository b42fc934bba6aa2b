/* Paired comparison of replicates: variant b against variant a where replicate k of both
 * started from the same packing, so the differences b_k - a_k carry the model's effect
 * without the packing's. The t quantiles and tail come from GSL; the permutation test
 * counts the sign patterns itself (an enumeration, no distribution). */
#include <granite/granite.h>

#include <gsl/gsl_cdf.h>
#include <gsl/gsl_statistics_double.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>

#define PERM_MAX 20   /* 2^20 sign patterns: a few milliseconds */

/* two-sided: the share of the 2^n sign patterns of |d| whose sum is at least as far from 0
 * as the observed one (the observed pattern included, so p >= 2^-n) */
static double sign_flip_p(const double *dv, int n)
{
    double obs = 0, scale = 0;
    for (int i = 0; i < n; i++) {
        obs += dv[i];
        scale += fabs(dv[i]);
    }
    double tol = 1e-12 * scale;   /* sums of the same terms in another order */
    uint32_t count = 0, total = 1u << n;
    for (uint32_t s = 0; s < total; s++) {
        double sum = 0;
        for (int i = 0; i < n; i++)
            sum += (s >> i & 1u) ? -fabs(dv[i]) : fabs(dv[i]);
        count += fabs(sum) >= fabs(obs) - tol;
    }
    return (double)count / (double)total;
}

static double t_test_p(double mean, double sd, int n)
{
    if (!(sd > 0))   /* every difference the same: none (p = 1) or a sure one (p = 0) */
        return mean == 0 ? 1.0 : 0.0;
    double t = mean / (sd / sqrt((double)n));
    return 2 * gsl_cdf_tdist_Q(fabs(t), n - 1);
}

gr_paired gr_observe_paired(const double *a, const double *b, int n)
{
    gr_paired r = {.n = n, .mean = NAN, .half = NAN, .p_t = NAN, .p_perm = NAN};
    if (n < 1)
        return r;
    double *dv = malloc((size_t)n * sizeof *dv);
    if (!dv)
        return r;
    for (int i = 0; i < n; i++)
        dv[i] = b[i] - a[i];
    gr_interval iv = gr_observe_interval(dv, n);
    r.mean = iv.mean;
    if (n >= 2) {
        double sd = gsl_stats_sd_m(dv, 1, (size_t)n, r.mean);
        r.half = sd > 0 ? iv.half : 0.0;
        r.p_t = t_test_p(r.mean, sd, n);
    }
    if (n <= PERM_MAX)
        r.p_perm = sign_flip_p(dv, n);
    free(dv);
    return r;
}
