/* The time-series statistics of src/observe/series.c against closed forms:
 * - the interval of {1, 2, 3}: mean 2, half-width t(0.975, 2) s / sqrt(3) = 4.3027 / sqrt 3;
 * - the trend of an exact line: its slope, with a zero interval;
 * - an AR(1) series x_k = rho x_{k-1} + e_k (rho = 0.9): its integrated correlation time
 *   (1 + rho) / (1 - rho) = 19 samples within 20 % (the estimate's own scatter for 20 000
 *   samples is a few per cent), and batch-mean intervals that cover the true mean 0 in
 *   close to 95 % of 200 independent series: between 88 % and 99 % (the binomial 99 % range
 *   of 200 trials at p = 0.95 is 89-99.5 %). Batches of eight correlation times keep the
 *   batch means nearly independent; too short batches (one sample) cover far less, which
 *   the test also shows, so it would catch an interval that ignores correlation. */
#include "support.h"

#include <math.h>
#include <stdlib.h>

/* a fixed, portable generator: the test's draws do not depend on the C library */
static double uniform(unsigned long long *s)
{
    *s = *s * 6364136223846793005ull + 1442695040888963407ull;
    return ((*s >> 11) + 0.5) / 9007199254740992.0;
}

static double normal(unsigned long long *s)
{
    double u = uniform(s), v = uniform(s);
    return sqrt(-2 * log(u)) * cos(2 * M_PI * v);
}

static void interval_of_three(void **state)
{
    (void)state;
    double v[3] = {1, 2, 3};
    gr_interval iv = gr_observe_interval(v, 3);
    t_close_rel("mean", iv.mean, 2.0, 1e-15);
    t_close_rel("half-width", iv.half, 4.302652729749464 / sqrt(3.0), 1e-12);
}

static void trend_of_a_line(void **state)
{
    (void)state;
    double t[10], x[10];
    for (int k = 0; k < 10; k++) {
        t[k] = 0.5 * k;
        x[k] = 3.0 - 0.25 * t[k];
    }
    gr_interval s = gr_observe_trend(t, x, 10);
    t_close_rel("slope", s.mean, -0.25, 1e-13);
    assert_true(fabs(s.half) < 1e-12);
}

static void ar1(double *x, int n, double rho, unsigned long long *seed)
{
    x[0] = normal(seed) / sqrt(1 - rho * rho);
    for (int k = 1; k < n; k++)
        x[k] = rho * x[k - 1] + normal(seed);
}

static void correlated_series(void **state)
{
    (void)state;
    const double rho = 0.9, tau = (1 + rho) / (1 - rho);
    const int n = 20000;
    double *x = malloc(n * sizeof *x);
    assert_non_null(x);
    unsigned long long seed = 12345;
    ar1(x, n, rho, &seed);
    t_close_rel("integrated correlation time of AR(1), rho 0.9", gr_observe_correlation_time(x, n),
                tau, 0.2);
    int covered = 0, covered_short = 0, trials = 200, m = 3200;
    for (int k = 0; k < trials; k++) {
        ar1(x, m, rho, &seed);
        double bm[20];
        int nb = gr_observe_batch_count(m, 8 * tau);
        assert_int_equal(gr_observe_batch_means(x, m, nb, bm), nb);
        gr_interval iv = gr_observe_interval(bm, nb);
        covered += fabs(iv.mean) <= iv.half;
        gr_interval naive = gr_observe_interval(x, m);   /* every sample as independent */
        covered_short += fabs(naive.mean) <= naive.half;
    }
    print_message("batch means of %d samples (%d batches): interval covers the mean in %d of "
                  "%d series; samples taken as independent: %d of %d\n", m,
                  gr_observe_batch_count(m, 8 * tau), covered, trials, covered_short, trials);
    assert_true(covered >= 176 && covered <= 198);
    assert_true(covered_short < 150);
    free(x);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(interval_of_three),
        cmocka_unit_test(trend_of_a_line),
        cmocka_unit_test(correlated_series),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
