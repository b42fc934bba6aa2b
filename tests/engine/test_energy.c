/* An elastic, frictionless gas conserves energy: 1000 spheres in a box of six walls, Hertz
 * contacts only (no damping, no tangential law, no gravity), random initial velocities.
 *
 * The energy watched is the kinetic energy plus the elastic energy stored in the overlaps
 * at that instant, W = (2/5) (4/3) E* sqrt(R*) delta^{5/2} per contact (pairs and walls),
 * summed here by brute force from the positions. Without W the kinetic energy dips by the
 * stored amount during every collision; with it the sum is the conserved Hamiltonian of the
 * continuous system.
 *
 * Velocity Verlet is symplectic: its energy error stays bounded instead of growing (no
 * drift), but each collision leaves an error O((dt / t_c)^2) behind, because the Hertz force
 * is not smooth at delta = 0 and the contact begins and ends inside a step. Those errors
 * have both signs and add like a random walk over the ~10^4 collisions of the run. The
 * step is sized from the shortest contact (the fastest head-on pair) and STEPS_PER_CONTACT
 * steps in it.
 *
 * Measured (1e5 steps, ~15 pairs in contact at any time, ~3e4 collisions): the largest
 * |E(t) - E(0)| / E(0) over 100 samples was 3.1e-5 with 20 steps per shortest contact,
 * 1.1e-5 with 40 (used here), 2.0e-6 with 80, the shrinking of an O(dt^2) error per
 * collision. The stored energy is 0.3-0.9 % of the kinetic energy at any instant, so
 * leaving it out would fail the test. TOL_DRIFT is the brief's 1e-4, ~10x the measured
 * error; a force law and integrator that disagreed (a kick with the wrong dt, forces from
 * stale positions, a missed contact) would drift far beyond it. Runtime: ~6 s (RelWithDebInfo,
 * 1.8e7 particle-steps/s). */
#include "t_scene.h"

#include <stdint.h>
#include <string.h>
#include <time.h>

#define N_PARTICLES 1000
#define N_STEPS 100000L
#define SAMPLE_EVERY 1000L
#define STEPS_PER_CONTACT 40.0
#define TOL_DRIFT 1e-4

/* a soft glass, so that a contact lasts long enough for many collisions per run */
static const t_material soft = {"soft", 2500.0, 1.0e7, 0.25};
#define BOX 0.05          /* m, cube side */
#define R_MIN 0.8e-3
#define R_MAX 1.2e-3
#define V_MAX 1.0         /* m/s, each velocity component uniform in [-V_MAX, V_MAX] */

/* splitmix64: a small seeded generator, so the test does not depend on libc's rand() */
static uint64_t rng_state = 0x9e3779b97f4a7c15u;
static double uniform(double lo, double hi)
{
    uint64_t z = (rng_state += 0x9e3779b97f4a7c15u);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9u;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebu;
    z ^= z >> 31;
    return lo + (hi - lo) * (double)(z >> 11) * 0x1.0p-53;
}

typedef struct gas {
    double x[3 * N_PARTICLES], v[3 * N_PARTICLES], r[N_PARTICLES];
} gas;

/* random non-overlapping positions inside the box, random velocities */
static void make_gas(gas *g)
{
    for (int i = 0; i < N_PARTICLES; i++) {
        double r = uniform(R_MIN, R_MAX), *x = g->x + 3 * i;
        for (int ok = 0; !ok;) {
            for (int a = 0; a < 3; a++)
                x[a] = uniform(r, BOX - r);
            ok = 1;
            for (int j = 0; j < i && ok; j++) {
                double d2 = 0, rs = r + g->r[j];
                for (int a = 0; a < 3; a++)
                    d2 += (x[a] - g->x[3 * j + a]) * (x[a] - g->x[3 * j + a]);
                ok = d2 > rs * rs;
            }
        }
        g->r[i] = r;
        for (int a = 0; a < 3; a++)
            g->v[3 * i + a] = uniform(-V_MAX, V_MAX);
    }
}

static void sb_box(sbuf *b)
{
    sb_add(b, "walls = (\n");
    for (int a = 0; a < 3; a++)
        for (int side = 0; side < 2; side++) {
            double p[3] = {0}, n[3] = {0};
            p[a] = side ? BOX : 0.0;
            n[a] = side ? -1.0 : 1.0;
            sb_add(b, "  { name = \"w%d%d\"; law = \"wall\"; point = [%.17e, %.17e, %.17e]; "
                      "normal = [%.1f, %.1f, %.1f]; }%s\n", a, side, p[0], p[1], p[2], n[0],
                   n[1], n[2], a == 2 && side ? "" : ",");
        }
    sb_add(b, ");\n");
}

/* elastic energy of every overlap (pairs and walls), brute force */
static double stored_energy(const gr_sim *sim, double estar)
{
    size_t n = gr_sim_count(sim);
    const double *x[3], *r = gr_sim_field(sim, GR_FIELD_RADIUS, 0);
    for (int a = 0; a < 3; a++)
        x[a] = gr_sim_field(sim, GR_FIELD_POSITION, a);
    const double c = 0.4 * 4.0 / 3.0 * estar;
    double w = 0;
    for (size_t i = 0; i < n; i++) {
        for (int a = 0; a < 3; a++) {
            double lo = r[i] - x[a][i], hi = x[a][i] + r[i] - BOX;   /* wall overlaps */
            if (lo > 0)
                w += c * sqrt(r[i]) * pow(lo, 2.5);
            if (hi > 0)
                w += c * sqrt(r[i]) * pow(hi, 2.5);
        }
        for (size_t j = i + 1; j < n; j++) {
            double d2 = 0, rs = r[i] + r[j];
            for (int a = 0; a < 3; a++)
                d2 += (x[a][i] - x[a][j]) * (x[a][i] - x[a][j]);
            if (d2 >= rs * rs)
                continue;
            double delta = rs - sqrt(d2);
            w += c * sqrt(r[i] * r[j] / rs) * pow(delta, 2.5);
        }
    }
    return w;
}

static void gas_energy(void **state)
{
    (void)state;
    static gas g;
    make_gas(&g);
    /* shortest contact: two of the smallest spheres head-on at the largest relative speed */
    double m = t_mass(&soft, R_MIN), estar = 0.5 / t_compliance(&soft);
    double v_rel = 2 * sqrt(3.0) * V_MAX;
    double t_c = t_hertz_duration(0.5 * m, 0.5 * R_MIN, estar, v_rel);
    double dt = t_c / STEPS_PER_CONTACT;
    sbuf b = {0};
    sb_add(&b, "dimension = 3;\n");
    sb_materials(&b, &soft, 1);
    sb_add(&b, "contact = { normal = { law = \"hertz\"; }; };\n");
    sb_box(&b);
    sb_add(&b, "particles = ( { generator = \"points\"; ");
    sb_list(&b, "x", g.x, 3 * N_PARTICLES);
    sb_list(&b, "r", g.r, N_PARTICLES);
    sb_list(&b, "v", g.v, 3 * N_PARTICLES);
    sb_add(&b, "} );\ntime = { step = %.17e; };\n", dt);
    t_sim t;
    t_sim_open_threads(&t, b.s, 1);   /* a dilute gas: the serial pass anyway */
    free(b.s);
    assert_int_equal(gr_sim_count(t.sim), N_PARTICLES);
    assert_false(gr_sim_has_field(t.sim, GR_FIELD_OMEGA));
    double e0 = gr_sim_kinetic_energy(t.sim) + stored_energy(t.sim, estar);
    double worst = 0, sum_contacts = 0;
    clock_t c0 = clock();
    for (long k = 0; k < N_STEPS; k += SAMPLE_EVERY) {
        t_step(t.sim, SAMPLE_EVERY);
        double ke = gr_sim_kinetic_energy(t.sim), w = stored_energy(t.sim, estar);
        double err = (ke + w - e0) / e0;
        worst = fmax(worst, fabs(err));
        sum_contacts += (double)gr_sim_contact_count(t.sim);
        if ((k / SAMPLE_EVERY) % 10 == 9)
            print_message("step %6ld  t = %.4f s  KE %.9e J  stored %.3e J  pairs in "
                          "contact %zu  rel. energy error %+.3e\n", k + SAMPLE_EVERY,
                          gr_sim_time(t.sim), ke, w, gr_sim_contact_count(t.sim), err);
    }
    double secs = (double)(clock() - c0) / CLOCKS_PER_SEC;
    print_message("dt = %.3e s (t_c %.3e s of the fastest head-on pair / %g), %ld steps, "
                  "%.2f s CPU (%.3g particle-steps/s), mean pairs in contact %.1f\n", dt, t_c,
                  STEPS_PER_CONTACT, N_STEPS, secs, N_PARTICLES * (double)N_STEPS / secs,
                  sum_contacts / (N_STEPS / SAMPLE_EVERY));
    print_message("largest |E(t) - E(0)| / E(0) = %.3e (tolerance %.1e)\n", worst, TOL_DRIFT);
    if (!(worst < TOL_DRIFT))
        fail_msg("energy drifted by %.3e (> %.1e)", worst, TOL_DRIFT);
    t_sim_close(&t);
}

/* Free flight under gravity: velocity Verlet is exact for a constant force, so after n
 * steps of gr_sim_step v = v0 + g t and x = x0 + v0 t + g t^2 / 2 to round-off, and
 * kinetic plus potential energy stays put (TOL_EXACT 1e-12 relative; measured <= 5e-14).
 * This needs the forces of the initial state for the first half-kick: a fresh simulation
 * stepped through the embedding API (no gr_run_execute, so no stage start) used to kick with
 * zero force first, leaving v = g (t - dt/2) for the rest of the flight (rel. error 2.5e-4
 * in v_z here; fixed in gr_sim_step). */
#define TOL_EXACT 1e-12
static void free_fall(void **state)
{
    (void)state;
    const double g = -9.81, z0 = 1.0, vz0 = 2.0, vx0 = 0.5, dt = 1e-4;
    sbuf b = {0};
    sb_add(&b, "dimension = 3;\ngravity = [0.0, 0.0, %.17e];\n", g);
    sb_materials(&b, &soft, 1);
    sb_add(&b, "contact = { normal = { law = \"hertz\"; }; };\n");
    sb_add(&b, "particles = ( { generator = \"points\"; x = [0.0, 0.0, %.17e]; r = [1.0e-3]; "
               "v = [%.17e, 0.0, %.17e]; } );\ntime = { step = %.17e; };\n", z0, vx0, vz0, dt);
    t_sim t;
    t_sim_open_threads(&t, b.s, 1);
    free(b.s);
    double e0 = gr_sim_kinetic_energy(t.sim) + gr_sim_potential_energy(t.sim);
    const double *z = gr_sim_field(t.sim, GR_FIELD_POSITION, 2);
    const double *x = gr_sim_field(t.sim, GR_FIELD_POSITION, 0);
    const double *vz = gr_sim_field(t.sim, GR_FIELD_VELOCITY, 2);
    double worst_v = 0, worst_z = 0, worst_e = 0;
    for (int k = 1; k <= 1000; k++) {
        t_step(t.sim, 1);
        double tt = k * dt;
        worst_v = fmax(worst_v, fabs(vz[0] - (vz0 + g * tt)) / fabs(vz0));
        worst_z = fmax(worst_z, fabs(z[0] - (z0 + vz0 * tt + 0.5 * g * tt * tt)) / z0);
        double e = gr_sim_kinetic_energy(t.sim) + gr_sim_potential_energy(t.sim);
        worst_e = fmax(worst_e, fabs(e - e0) / e0);
    }
    t_close_rel("free fall: x after 0.1 s (m)", x[0], vx0 * 0.1, TOL_EXACT);
    print_message("free fall, 1000 steps: largest rel. error of v_z %.2e, z %.2e, KE + PE "
                  "%.2e\n", worst_v, worst_z, worst_e);
    if (!(worst_v < TOL_EXACT && worst_z < TOL_EXACT && worst_e < TOL_EXACT))
        fail_msg("free fall is not exact: v_z %.3g, z %.3g, energy %.3g", worst_v, worst_z,
                 worst_e);
    t_sim_close(&t);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(free_fall),
        cmocka_unit_test(gas_energy),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
