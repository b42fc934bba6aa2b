/* The paired comparison and the steady window of src/observe (paired.c, window.c) against
 * closed forms:
 * - d = b - a = {1, 1, 2, 0}: mean 1, sd sqrt(2/3), t = 1 / (sd / 2) = sqrt 6 with 3 degrees
 *   of freedom, whose two-sided tail has the closed form of Student's t for nu = 3:
 *   p = 1 - (2/pi) (atan(t/sqrt 3) + t sqrt 3 / (3 + t^2)); the exact sign-flip test counts
 *   4 of the 16 sign patterns of |d| whose sum is as far from 0 as 4 (all +, all -, each
 *   with either sign on the 0): p = 1/4;
 * - identical replicates: difference 0, interval 0, both p = 1; a constant non-zero
 *   difference: interval 0, t-test p = 0;
 * - the window of a series sampled at 0, 1, ..., 399 from t = 100: 300 samples, of white
 *   noise: the largest batch count (20), and a ratio of two constant series is exact. */
#include "support.h"

#include <math.h>

static void four_pairs(void **state)
{
    (void)state;
    double a[4] = {1, 2, 3, 4}, b[4] = {2, 3, 5, 4};
    gr_paired p = gr_observe_paired(a, b, 4);
    assert_int_equal(p.n, 4);
    t_close_rel("mean difference", p.mean, 1.0, 1e-15);
    double sd = sqrt(2.0 / 3.0), t = 1.0 / (sd / 2.0);
    double p3 = 1 - (2 / M_PI) * (atan(t / sqrt(3.0)) + t * sqrt(3.0) / (3 + t * t));
    t_close_rel("t-test p", p.p_t, p3, 1e-9);
    t_close_rel("half-width", p.half, 3.182446305284263 * sd / 2.0, 1e-9);
    t_close_rel("sign-flip p", p.p_perm, 0.25, 1e-15);
}

static void no_difference(void **state)
{
    (void)state;
    double a[5] = {3, 1, 4, 1, 5};
    gr_paired p = gr_observe_paired(a, a, 5);
    assert_true(p.mean == 0 && p.half == 0 && p.p_t == 1 && p.p_perm == 1);
    double b[5] = {4, 2, 5, 2, 6};   /* every difference 1 */
    p = gr_observe_paired(a, b, 5);
    assert_true(p.mean == 1 && p.half == 0 && p.p_t == 0);
    t_close_rel("sign-flip p of five equal differences", p.p_perm, 2.0 / 32.0, 1e-15);
    p = gr_observe_paired(a, b, 1);   /* one pair: a difference, no test */
    assert_true(p.mean == 1 && isnan(p.half) && isnan(p.p_t));
}

static void window_of_noise(void **state)
{
    (void)state;
    enum { N = 400 };
    double t[N], x[N], two[N], four[N];
    unsigned long long s = 12345;
    for (int k = 0; k < N; k++) {
        t[k] = k;
        s = s * 6364136223846793005ull + 1442695040888963407ull;
        x[k] = ((s >> 11) + 0.5) / 9007199254740992.0;
        two[k] = 2;
        four[k] = 4;
    }
    const double *series[1] = {x};
    gr_window w = gr_observe_window(t, N, 100, series, 1);
    assert_int_equal(w.from, 100);
    assert_int_equal(w.n, 300);
    assert_int_equal(w.nb, 20);
    gr_interval m = gr_observe_window_mean(&w, x);
    if (!(fabs(m.mean - 0.5) < m.half && m.half < 0.1))
        fail_msg("mean of uniform noise %g +- %g", m.mean, m.half);
    gr_interval r = gr_observe_window_ratio(&w, four, two);
    assert_true(r.mean == 2 && r.half == 0 && r.n == 20);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(four_pairs),
        cmocka_unit_test(no_difference),
        cmocka_unit_test(window_of_noise),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
