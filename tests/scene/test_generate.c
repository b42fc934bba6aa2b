/* The random generator draws radii from the uniform distribution the scenario asks for. The
 * default scene's 23 000 grains, r in [2, 3] mm, binned in tenths of the range, against a
 * flat histogram: the chi-square statistic must lie below its 1 % critical value for 9
 * degrees of freedom, 21.67 (so a correct generator fails this test once in a hundred
 * seeds; the scene's seed is fixed, so the outcome is too). A generator that redrew the
 * radius after each refused position gave 2788 grains in the smallest tenth and 1957 in the
 * largest (chi-square ~190). Also the mean r^3 (what the weight goes with) against the
 * uniform distribution's (r1^4 - r0^4) / (4 (r1 - r0)): within 1.2 %, about 5 standard
 * errors (r^3 has a standard deviation of 0.34 of its mean, so one standard error of 23 000
 * draws is 2.2e-3 of it); the biased generator's was 4 % low. */
#include "support.h"
#include "belt_vortex.h"

#include <math.h>
#include <stdio.h>

#define SCENE GR_SOURCE_DIR "/studies/belt_vortex/scenarios/belt_vortex.cfg"

static void radii_uniform(void **state)
{
    (void)state;
    gr_diag d = {0};
    gr_registry *reg;
    gr_scenario *sc;
    gr_run *run;
    gr_sim *sim;
    const gr_study *studies[] = {&gr_belt_vortex_study};
    gr_run_options opt = {.threads = 1, .studies = studies, .nstudies = 1};
    assert_int_equal(gr_registry_open(NULL, &reg, &d), GR_OK);
    if (gr_scenario_load(SCENE, NULL, NULL, 0, &sc, &d) ||
        t_run_create(sc, reg, &opt, &run, &sim, &d))
        fail_msg("%s", d.msg);
    const double r0 = 0.002, r1 = 0.003;
    size_t n = gr_sim_count(sim);
    const double *r = gr_sim_field(sim, GR_FIELD_RADIUS, 0);
    int bins[10] = {0};
    double r3 = 0;
    for (size_t i = 0; i < n; i++) {
        int b = (int)((r[i] - r0) / (r1 - r0) * 10);
        bins[b < 0 ? 0 : b > 9 ? 9 : b]++;
        r3 += r[i] * r[i] * r[i];
    }
    double chi2 = 0, e = (double)n / 10;
    for (int b = 0; b < 10; b++)
        chi2 += (bins[b] - e) * (bins[b] - e) / e;
    double want = (pow(r1, 4) - pow(r0, 4)) / (4 * (r1 - r0));
    print_message("%zu grains; tenths %d %d %d %d %d %d %d %d %d %d; chi-square %.2f (1%% "
                  "critical 21.67); mean r^3 / uniform %.5f\n", n, bins[0], bins[1], bins[2],
                  bins[3], bins[4], bins[5], bins[6], bins[7], bins[8], bins[9], chi2,
                  r3 / n / want);
    assert_true(n == 23000);
    if (!(chi2 < 21.67))
        fail_msg("radii are not uniform: chi-square %.2f over 21.67", chi2);
    t_close_rel("mean r^3 against the uniform distribution's", r3 / n, want, 1.2e-2);
    gr_run_destroy(run);
    gr_scenario_free(sc);
    gr_registry_close(reg);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(radii_uniform),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
