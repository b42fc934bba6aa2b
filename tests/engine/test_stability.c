/* Hard cases stay stable, and runs that go wrong stop with a diagnostic (docs/stability.md
 * lists every case, what it guards and its tolerance):
 *  - 10 m/s impacts, particle on particle and particle on wall, with the automatic step: no
 *    tunnelling (the order of the centres, and the side of the wall, never change) and no
 *    energy gain (rebound kinetic energy <= incoming, within the integrator's error);
 *  - an explicit step above the critical estimate: warned above 0.5 Rayleigh times, refused
 *    above 2 unless time.force / --force (through the CLI);
 *  - a radius-ratio-10 packing settling under gravity: the contact count equals a brute-force
 *    count at several times, and the pack comes to rest;
 *  - the guards: a NaN force names its plugin and keeps the last good checkpoint; too deep
 *    an overlap, a runaway speed and an energy-creating law are stopped; the guards do not
 *    change a run (bit for bit);
 *  - (`test_stability --dense`, ctest test_stability_dense, label slow) 50 000 particles
 *    packed densely under the three belts for 1 s: energy bounded, no particle escapes.
 * Model A with and without its clamp at rest is tests/test_rolling.c (rest_spin). */
#include "t_scene.h"

#include <stdint.h>
#include <sys/stat.h>

#define FX_GUARD GR_TEST_PLUGIN_DIR "/fx_guard"

static const t_material GLASS_STIFF = {"glass", 2500.0, 1.0e10, 0.25};   /* the paper's */
static const t_material GLASS_MID = {"glass", 2500.0, 1.0e8, 0.25};

/* Rayleigh time as src/scene/build.c estimates it for the smallest particle */
static double rayleigh(const t_material *m, double r)
{
    double G = m->E / (2 * (1 + m->nu));
    return M_PI * r * sqrt(m->rho / G) / (0.1631 * m->nu + 0.8766);
}

static double kinetic(const gr_sim *sim)
{
    return gr_sim_kinetic_energy(sim);
}

/* ---- 10 m/s impacts ---------------------------------------------------------------------- */

/* Velocity Verlet is symplectic, so an elastic Hertz collision leaves an energy error of
 * order (dt / t_c)^2 behind it (test_energy measures this law): the tolerance is
 * 4 (dt / t_c)^2 with the Hertz contact duration t_c at this speed, a bound on the error
 * with a factor 4 of margin; an integrator or force bug that created energy would exceed it
 * by far. The tolerance is printed with the measured gain. */
static double energy_tolerance(double dt, double tc)
{
    return 4 * (dt / tc) * (dt / tc);
}

static void particle_impact(const t_material *m)
{
    const double r = 0.002, v = 10.0;
    sbuf b = {0};
    sb_add(&b, "dimension = 3;\n");
    sb_materials(&b, m, 1);
    sb_add(&b, "contact = { normal = { law = \"hertz\"; }; };\n");
    double x[6] = {0, 0, 0, 2 * r + 1e-4, 0, 0}, rr[2] = {r, r}, vv[6] = {v, 0, 0, 0, 0, 0};
    sb_add(&b, "particles = ( { generator = \"points\"; ");
    sb_list(&b, "x", x, 6);
    sb_list(&b, "r", rr, 2);
    sb_list(&b, "v", vv, 6);
    sb_add(&b, "} );\ntime = { step = \"auto\"; };\n");
    t_sim t;
    t_sim_open(&t, b.s, NULL, 0);
    double ke0 = kinetic(t.sim), dt = gr_sim_dt(t.sim), min_gap = INFINITY, max_delta = 0;
    double mstar = t_mass(m, r) / 2, rstar = r / 2;
    double estar = 1 / (2 * t_compliance(m));
    double tc = t_hertz_duration(mstar, rstar, estar, v);
    const double *x0 = gr_sim_field(t.sim, GR_FIELD_POSITION, 0);
    long steps = (long)(3 * tc / dt) + 50;
    for (long k = 0; k < steps; k++) {
        t_step(t.sim, 1);
        double gap = x0[1] - x0[0];   /* centre distance: particle 1 must stay to the right */
        min_gap = fmin(min_gap, gap);
        max_delta = fmax(max_delta, 2 * r - gap);
    }
    double ke1 = kinetic(t.sim), tol = energy_tolerance(dt, tc);
    const double *vx = gr_sim_field(t.sim, GR_FIELD_VELOCITY, 0);
    print_message("E = %g Pa, particle on particle at %g m/s: dt = %.3g s, t_c = %.3g s "
                  "(%.1f steps), peak overlap %.3g of r (Hertz %.3g), KE out/in - 1 = %.3g "
                  "(tolerance %.3g), v after: %.4g, %.4g m/s\n", m->E, v, dt, tc, tc / dt,
                  max_delta / r, t_hertz_delta_max(mstar, rstar, estar, v) / r, ke1 / ke0 - 1,
                  tol, vx[0], vx[1]);
    assert_true(min_gap > 0);             /* the centres never passed each other */
    assert_true(vx[1] > vx[0]);           /* and they separate after the impact */
    assert_true(ke1 <= ke0 * (1 + tol));  /* no energy gained */
    t_sim_close(&t);
    free(b.s);
}

static void wall_impact(const t_material *m)
{
    const double r = 0.002, v = 10.0;
    sbuf b = {0};
    sb_add(&b, "dimension = 2;\n");
    sb_materials(&b, m, 1);
    sb_add(&b, "contact = { normal = { law = \"hertz\"; }; };\n"
               "walls = ( { name = \"floor\"; law = \"wall\"; point = [0.0, 0.0]; "
               "normal = [0.0, 1.0]; material = \"glass\"; } );\n");
    double x[2] = {0, r + 1e-4}, rr[1] = {r}, vv[2] = {0, -v};
    sb_add(&b, "particles = ( { generator = \"points\"; ");
    sb_list(&b, "x", x, 2);
    sb_list(&b, "r", rr, 1);
    sb_list(&b, "v", vv, 2);
    sb_add(&b, "} );\ntime = { step = \"auto\"; };\n");
    t_sim t;
    t_sim_open(&t, b.s, NULL, 0);
    double ke0 = kinetic(t.sim), dt = gr_sim_dt(t.sim), min_y = INFINITY;
    double estar = 1 / (2 * t_compliance(m)), mstar = t_mass(m, r);
    double tc = t_hertz_duration(mstar, r, estar, v);
    const double *y = gr_sim_field(t.sim, GR_FIELD_POSITION, 1);
    long steps = (long)(3 * tc / dt) + 50;
    for (long k = 0; k < steps; k++) {
        t_step(t.sim, 1);
        min_y = fmin(min_y, y[0]);
    }
    double ke1 = kinetic(t.sim), tol = energy_tolerance(dt, tc);
    double vy = gr_sim_field(t.sim, GR_FIELD_VELOCITY, 1)[0];
    print_message("E = %g Pa, particle on wall at %g m/s: t_c = %.3g s (%.1f steps), peak "
                  "overlap %.3g of r (Hertz %.3g), KE out/in - 1 = %.3g (tolerance %.3g), "
                  "rebound %.5g m/s\n", m->E, v, tc, tc / dt, (r - min_y) / r,
                  t_hertz_delta_max(mstar, r, estar, v) / r, ke1 / ke0 - 1, tol, vy);
    assert_true(min_y > 0);               /* the centre never reached the wall plane */
    assert_true(vy > 0);                  /* it came back */
    assert_true(ke1 <= ke0 * (1 + tol));
    t_sim_close(&t);
    free(b.s);
}

/* E = 1e10 Pa (the paper's) and 1e8: at 10 m/s the fast preset's 1e7 Pa would overlap
 * about half a radius, where Hertz no longer applies (the overlap guard says so) */
static void impacts_10_m_per_s(void **state)
{
    (void)state;
    particle_impact(&GLASS_STIFF);
    particle_impact(&GLASS_MID);
    wall_impact(&GLASS_STIFF);
    wall_impact(&GLASS_MID);
}

/* ---- explicit time steps against the critical estimate (CLI) ---------------------------- */

static int run_with_step(double factor, const char *extra, char **out)
{
    const t_material *m = &GLASS_MID;
    const double r = 0.001;
    char text[1200], args[2000];
    snprintf(text, sizeof text,
             "dimension = 2;\n"
             "materials = ( { name = \"glass\"; density = %.17g; E = %.17g; nu = %.17g; } );\n"
             "contact = { normal = { law = \"hertz\"; }; };\n"
             "particles = ( { generator = \"points\"; x = [0.0, 0.0, 0.01, 0.0]; "
             "r = [%.17g, %.17g]; } );\n"
             "time = { step = %.17g; duration = 1.0e-4; };\n"
             "output = { vtk = false; figures = false; };\n",
             m->rho, m->E, m->nu, r, r, factor * rayleigh(m, r));
    snprintf(args, sizeof args, "run %s -o %s/out -q %s", t_write("step.cfg", text), t_tmpdir(),
             extra);
    return t_cli(NULL, args, out);
}

static void explicit_step_warned_or_refused(void **state)
{
    (void)state;
    char *out;
    int rc = run_with_step(0.4, "", &out);   /* below 0.5: nothing to say */
    print_message("0.4 t_R: exit %d: %s\n", rc, out);
    assert_int_equal(rc, 0);
    assert_null(strstr(out, "warning"));
    free(out);
    rc = run_with_step(0.6, "", &out);       /* above 0.5: runs, with a warning */
    print_message("0.6 t_R: exit %d: %s\n", rc, out);
    assert_int_equal(rc, 0);
    assert_non_null(strstr(out, "warning: time step"));
    free(out);
    rc = run_with_step(2.5, "", &out);       /* above 2: refused */
    print_message("2.5 t_R: exit %d: %s\n", rc, out);
    assert_int_equal(rc, 6);
    assert_non_null(strstr(out, "refusing to run"));
    free(out);
    rc = run_with_step(2.5, "--force", &out);
    print_message("2.5 t_R --force: exit %d\n", rc);
    assert_int_equal(rc, 0);
    free(out);
    rc = run_with_step(2.5, "--set time.force=true", &out);
    print_message("2.5 t_R time.force: exit %d\n", rc);
    assert_int_equal(rc, 0);
    free(out);
}

/* ---- radius ratio 10 under gravity --------------------------------------------------------- */

/* pairs closer than the sum of their radii, over all pairs */
static size_t brute_contacts(const gr_sim *sim)
{
    const double *x = gr_sim_field(sim, GR_FIELD_POSITION, 0);
    const double *y = gr_sim_field(sim, GR_FIELD_POSITION, 1);
    const double *r = gr_sim_field(sim, GR_FIELD_RADIUS, 0);
    size_t n = gr_sim_count(sim), c = 0;
    for (size_t i = 0; i < n; i++)
        for (size_t j = i + 1; j < n; j++) {
            double dx = x[i] - x[j], dy = y[i] - y[j], rs = r[i] + r[j];
            c += dx * dx + dy * dy < rs * rs;
        }
    return c;
}

/* big grains below, small ones above (each generator avoids only its own particles): the
 * small ones rain into the gaps between the big ones. Rolling resistance (model A, clamped:
 * see test_rolling's rest_spin) is in the chain, or a grain rolling on the floor would
 * never stop and "at rest" would not be a property of the integrator. */
static void radius_ratio_10_packing(void **state)
{
    (void)state;
    const double r_small = 0.0005, r_big = 0.005;
    t_sim t;
    t_sim_open_threads(&t,
        "dimension = 2;\ngravity = [0.0, -9.81];\n"
        "materials = ( { name = \"glass\"; density = 2500.0; E = 1.0e7; nu = 0.25; } );\n"
        "contact = { normal = { law = \"hertz\"; }; damping = { law = \"tsuji\"; e = 0.3; };\n"
        "  tangential = { law = \"coulomb\"; mu = 0.5; };\n"
        "  rolling = { law = \"a\"; mu_r = 0.1; clamp = true; }; };\n"
        "walls = ( { name = \"floor\"; law = \"wall\"; point = [0.0, 0.0]; normal = [0.0, 1.0]; },\n"
        "  { name = \"left\"; law = \"wall\"; point = [-0.03, 0.0]; normal = [1.0, 0.0]; },\n"
        "  { name = \"right\"; law = \"wall\"; point = [0.03, 0.0]; normal = [-1.0, 0.0]; } );\n"
        "particles = (\n"
        "  { generator = \"random\"; count = 12; min = [-0.03, 0.0]; max = [0.03, 0.05];\n"
        "    radius = 0.005; seed = 2; },\n"
        "  { generator = \"random\"; count = 500; min = [-0.03, 0.05]; max = [0.03, 0.1];\n"
        "    radius = 0.0005; seed = 3; } );\n"
        "time = { step = \"auto\"; };\n", 1);
    double dt = gr_sim_dt(t.sim), m_small = 2500.0 * 4.0 / 3.0 * M_PI * pow(r_small, 3);
    size_t n = gr_sim_count(t.sim);
    long every = (long)(0.05 / dt);
    for (int k = 1; k <= 15; k++) {
        t_step(t.sim, every);
        size_t got = gr_sim_contact_count(t.sim), want = brute_contacts(t.sim);
        if (k % 3 == 0 || got != want)
            print_message("t = %.2f s: %zu pair contacts, brute force %zu, KE %.3g J\n",
                          gr_sim_time(t.sim), got, want, kinetic(t.sim));
        if (got != want)   /* exact: the list must hold every touching pair */
            fail_msg("t = %g s: the neighbour list sees %zu contacts, brute force %zu",
                     gr_sim_time(t.sim), got, want);
    }
    /* at rest after 0.75 s: the kinetic energy per particle is below 1e-5 of m_small g
     * r_small, the energy of lifting a small grain by its radius (a small grain with it
     * moves 0.3 mm/s); a pack still collapsing, or big grains rattling on small ones, is
     * orders of magnitude above (1e-5 J total at 0.15 s) */
    double ke = kinetic(t.sim) / (double)n, bound = 1e-5 * m_small * 9.81 * r_small;
    print_message("%zu particles (radius ratio %g), after %.2f s: KE per particle %.3g J "
                  "(bound %.3g J)\n", n, r_big / r_small, gr_sim_time(t.sim), ke, bound);
    assert_true(ke < bound);
    t_sim_close(&t);
}

/* ---- guards ------------------------------------------------------------------------------ */

static double checkpoint_time(const char *path)
{
    FILE *f = fopen(path, "rb");
    double t = -1;
    if (f && (fseek(f, 48, SEEK_SET) || fread(&t, sizeof t, 1, f) != 1))
        t = -1;
    if (f)
        fclose(f);
    return t;
}

/* fx-nan returns NaN from t = 2.05 ms for a grain resting on the floor: with the guards on
 * every step the run stops at that step, naming the plugin, its file and the contact, and
 * the checkpoint left is the last good one (t = 2 ms, before the NaN) */
static void nan_force_names_plugin(void **state)
{
    (void)state;
    const char *text =
        "dimension = 2;\n"
        "materials = ( { name = \"glass\"; density = 2500.0; E = 1.0e7; nu = 0.25; } );\n"
        "gravity = [0.0, -9.81];\n"
        "contact = { normal = { law = \"fx-nan\"; k = 1000.0; after = 0.00205; }; };\n"
        "walls = ( { name = \"floor\"; law = \"wall\"; point = [0.0, 0.0]; "
        "normal = [0.0, 1.0]; } );\n"
        "particles = ( { generator = \"points\"; x = [0.0, 0.0009999]; r = [0.001]; } );\n"
        "time = { step = 1.0e-5; duration = 0.01; };\n"
        "guards = { check_every = 1; };\n"
        "output = { every = 0.001; checkpoint_every = 0.0005; vtk = false; figures = false; };\n";
    char dir[400], args[1400], env[400], path[500], *out;
    snprintf(dir, sizeof dir, "%s/nan", t_tmpdir());
    snprintf(env, sizeof env, "GRANITE_PLUGIN_PATH=%s", FX_GUARD);
    snprintf(args, sizeof args, "run %s -o %s -q", t_write("nan.cfg", text), dir);
    int rc = t_cli(env, args, &out);
    print_message("NaN law: exit %d: %s", rc, out);
    assert_int_equal(rc, 6);
    assert_non_null(strstr(out, "normal law 'fx-nan'"));
    assert_non_null(strstr(out, "fx_guard"));
    assert_non_null(strstr(out, "particle 0 and wall 'floor'"));
    assert_non_null(strstr(out, "last good checkpoint"));
    long step = -1;
    const char *at = strstr(out, "step ");
    assert_non_null(at);
    sscanf(at, "step %ld", &step);
    assert_true(step >= 205 && step <= 206);   /* 2.05 ms / 10 us, give or take rounding */
    free(out);
    snprintf(path, sizeof path, "%s/checkpoint.ckpt", dir);
    double tc = checkpoint_time(path);
    print_message("checkpoint kept at t = %g s\n", tc);
    assert_true(tc > 0.0019 && tc < 0.00205);
    /* and it is a whole, loadable file: resuming reaches the same failure */
    snprintf(args, sizeof args, "run --resume %s -q", dir);
    rc = t_cli(env, args, &out);
    assert_int_equal(rc, 6);
    assert_non_null(strstr(out, "resuming from"));
    assert_non_null(strstr(out, "normal law 'fx-nan'"));
    free(out);
}

static void open_fixture_scene(t_sim *t, const char *text)
{
    setenv("GRANITE_PLUGIN_PATH", FX_GUARD, 1);
    t_sim_open(t, text, NULL, 0);
    unsetenv("GRANITE_PLUGIN_PATH");
}

/* step until the run fails; returns the diagnostic */
static int run_until_failure(gr_sim *sim, long max_steps, gr_diag *d)
{
    for (long k = 0; k < max_steps; k += 10)
        if (gr_sim_step(sim, 10, d))
            return d->status;
    return GR_OK;
}

/* too soft for the impact: overlaps beyond half the smaller radius stop the run (an
 * explicit small step, so the speed guard has nothing to say) */
static void deep_overlap_stopped(void **state)
{
    (void)state;
    t_sim t;
    t_sim_open(&t, "dimension = 2;\n"
        "materials = ( { name = \"jelly\"; density = 2500.0; E = 1.0e3; nu = 0.25; } );\n"
        "contact = { normal = { law = \"hertz\"; }; };\n"
        "particles = ( { generator = \"points\"; x = [0.0, 0.0, 0.0021, 0.0]; "
        "r = [0.001, 0.001]; v = [1.0, 0.0, -1.0, 0.0]; } );\n"
        "time = { step = 1.0e-5; };\nguards = { check_every = 10; };\n", NULL, 0);
    gr_diag d = {0};
    int rc = run_until_failure(t.sim, 100000, &d);
    print_message("soft impact: %s\n", d.msg);
    assert_int_equal(rc, GR_ERR_NUMERIC);
    assert_non_null(strstr(d.msg, "particles 0 and 1 overlaps by"));
    assert_non_null(strstr(d.msg, "max_overlap = 0.5"));
    t_sim_close(&t);
}

/* a particle crossing more than half its radius a step: the step is too large for it */
static void runaway_speed_stopped(void **state)
{
    (void)state;
    t_sim t;
    t_sim_open(&t, "dimension = 2;\n"
        "materials = ( { name = \"glass\"; density = 2500.0; E = 1.0e7; nu = 0.25; } );\n"
        "contact = { normal = { law = \"hertz\"; }; };\n"
        "particles = ( { generator = \"points\"; x = [0.0, 0.0, 1.0, 0.0]; "
        "r = [0.001, 0.001]; v = [100.0, 0.0, 0.0, 0.0]; } );\n"
        /* the initial check would refuse it before step 0 (test_initial); the guard is
         * what is tested here */
        "checks = { initial = false; };\n"
        "time = { step = \"auto\"; };\n", NULL, 0);
    gr_diag d = {0};
    int rc = run_until_failure(t.sim, 1000, &d);
    print_message("100 m/s, r = 1 mm, dt = %g s: %s\n", gr_sim_dt(t.sim), d.msg);
    assert_int_equal(rc, GR_ERR_NUMERIC);
    assert_non_null(strstr(d.msg, "particle 0 moves"));
    assert_non_null(strstr(d.msg, "step 100 "));   /* the first guard step */
    t_sim_close(&t);
}

/* fx-pump (an anti-dashpot) between two walls: every bounce adds energy; with max_ke_jump
 * the run stops long before the speed guard would */
static void energy_creating_law_stopped(void **state)
{
    (void)state;
    t_sim t;
    open_fixture_scene(&t, "dimension = 2;\n"
        "materials = ( { name = \"glass\"; density = 2500.0; E = 1.0e7; nu = 0.25; } );\n"
        "contact = { normal = { law = \"fx-pump\"; k = 100.0; c = 0.0005; }; };\n"
        "walls = ( { name = \"lo\"; law = \"wall\"; point = [-0.0011, 0.0]; normal = [1.0, 0.0]; },\n"
        "  { name = \"hi\"; law = \"wall\"; point = [0.0011, 0.0]; normal = [-1.0, 0.0]; } );\n"
        "particles = ( { generator = \"points\"; x = [0.0, 0.0]; r = [0.001]; "
        "v = [0.01, 0.0]; } );\n"
        "time = { step = 2.0e-5; };\n"
        "guards = { check_every = 50; max_ke_jump = 4.0; max_travel = 1.0e6; };\n");
    gr_diag d = {0};
    double ke0 = kinetic(t.sim);
    int rc = run_until_failure(t.sim, 200000, &d);
    print_message("pump law: KE %.3g J at start, %.3g J at the stop (step %ld): %s\n", ke0,
                  kinetic(t.sim), gr_sim_steps(t.sim), d.msg);
    assert_int_equal(rc, GR_ERR_NUMERIC);
    assert_non_null(strstr(d.msg, "kinetic energy"));
    assert_non_null(strstr(d.msg, "max_ke_jump = 4"));
    t_sim_close(&t);
}

/* the guards read, never write: a run checked every step equals one never checked */
static void guards_do_not_change_the_run(void **state)
{
    (void)state;
    const char *base =
        "dimension = 2;\ngravity = [0.0, -9.81];\n"
        "materials = ( { name = \"glass\"; density = 2500.0; E = 1.0e7; nu = 0.25; } );\n"
        "contact = { normal = { law = \"hertz\"; }; damping = { law = \"tsuji\"; e = 0.5; };\n"
        "  tangential = { law = \"coulomb\"; mu = 0.5; }; rolling = { law = \"a\"; mu_r = 0.2; }; };\n"
        "walls = ( { name = \"floor\"; law = \"belt\"; point = [0.0, 0.0]; normal = [0.0, 1.0];"
        " speed = 0.02; } );\n"
        "particles = ( { generator = \"random\"; count = 100; min = [-0.03, 0.0];"
        " max = [0.03, 0.06]; radius = [0.001, 0.0015]; seed = 9; } );\n"
        "time = { step = \"auto\"; };\n";
    char a[2000], b[2000];
    snprintf(a, sizeof a, "%sguards = { check_every = 1; max_ke_jump = 1.0e6; };\n", base);
    snprintf(b, sizeof b, "%sguards = { check_every = 0; };\n", base);
    t_sim ta, tb;
    t_sim_open_threads(&ta, a, 1);
    t_sim_open_threads(&tb, b, 1);
    t_step(ta.sim, 3000);
    t_step(tb.sim, 3000);
    size_t n = gr_sim_count(ta.sim);
    assert_int_equal(n, gr_sim_count(tb.sim));
    for (int ax = 0; ax < 2; ax++) {
        assert_memory_equal(gr_sim_field(ta.sim, GR_FIELD_POSITION, ax),
                            gr_sim_field(tb.sim, GR_FIELD_POSITION, ax), n * sizeof(double));
        assert_memory_equal(gr_sim_field(ta.sim, GR_FIELD_VELOCITY, ax),
                            gr_sim_field(tb.sim, GR_FIELD_VELOCITY, ax), n * sizeof(double));
    }
    print_message("3000 steps of %zu particles, guards every step vs none: identical\n", n);
    t_sim_close(&ta);
    t_sim_close(&tb);
}

/* ---- 50 000 particles under the belts (slow) --------------------------------------------- */

/* A 500 x 100 lattice at spacing 2 r_max, so the pack starts nearly touching, soft
 * (E = 2 MPa), loaded by the paper's belts at 0.05 m/s for 1 s. (A 250 x 200 column at
 * E = 1 MPa is too soft for its own weight: the bottom contacts pass half a radius of
 * overlap, and the overlap guard stops the run, rightly.) Bounded: the kinetic energy
 * never exceeds what gravity released since the start plus M v_belt^2 (twice the energy of
 * the whole pack moving at belt speed; shear flow driven by the belts stays below it, an
 * instability grows past it by orders of magnitude). No particle leaves the box. */
static void dense_pack_under_belts(void **state)
{
    (void)state;
    const double half = 1.0, top = 0.4, vb = 0.05;
    t_sim t;
    t_sim_open_threads(&t,
        "dimension = 2;\ngravity = [0.0, -9.81];\n"
        "materials = ( { name = \"soft\"; density = 2500.0; E = 2.0e6; nu = 0.25; } );\n"
        "contact = { normal = { law = \"hertz\"; }; damping = { law = \"tsuji\"; e = 0.5; };\n"
        "  tangential = { law = \"coulomb\"; mu = 0.5774; }; rolling = { law = \"a\"; mu_r = 0.364; }; };\n"
        "walls = (\n"
        "  { name = \"AB\"; law = \"belt\"; point = [-1.0, 0.0]; normal = [1.0, 0.0]; speed = 0.05; },\n"
        "  { name = \"BC\"; law = \"belt\"; point = [0.0, 0.0]; normal = [0.0, 1.0]; speed = 0.05;\n"
        "    measure_length = 2.0; },\n"
        "  { name = \"CD\"; law = \"belt\"; point = [1.0, 0.0]; normal = [-1.0, 0.0]; speed = 0.05; } );\n"
        "particles = ( { generator = \"lattice\"; min = [-1.0, 0.0]; max = [1.0, 0.4];\n"
        "  spacing = 0.004; radius = [0.0019, 0.002]; seed = 11; material = \"soft\"; } );\n"
        "time = { step = \"auto\"; };\n", 2);
    size_t n = gr_sim_count(t.sim);
    assert_int_equal(n, 50000);
    const double *m = gr_sim_field(t.sim, GR_FIELD_MASS, 0);
    double M = 0;
    for (size_t i = 0; i < n; i++)
        M += m[i];
    double pe0 = gr_sim_potential_energy(t.sim), ke_max = 0;
    long chunk = (long)(0.05 / gr_sim_dt(t.sim));
    while (gr_sim_time(t.sim) < 1.0 - 0.5 * gr_sim_dt(t.sim)) {
        t_step(t.sim, chunk);
        double ke = kinetic(t.sim), released = pe0 - gr_sim_potential_energy(t.sim);
        double bound = fmax(released, 0) + M * vb * vb;
        ke_max = fmax(ke_max, ke);
        print_message("t = %.2f s: KE %.4g J, released by gravity %.4g J, bound %.4g J, "
                      "%zu contacts\n", gr_sim_time(t.sim), ke, released, bound,
                      gr_sim_contact_count(t.sim));
        if (!(ke <= bound))
            fail_msg("t = %g s: kinetic energy %g J above the bound %g J", gr_sim_time(t.sim),
                     ke, bound);
    }
    assert_int_equal(gr_sim_count(t.sim), n);
    const double *x = gr_sim_field(t.sim, GR_FIELD_POSITION, 0);
    const double *y = gr_sim_field(t.sim, GR_FIELD_POSITION, 1);
    size_t out = 0;
    for (size_t i = 0; i < n; i++)   /* centres inside the walls, below the starting top */
        out += !(fabs(x[i]) < half && y[i] > 0 && y[i] < top);
    print_message("%zu particles, %.3g kg, 1 s under the belts: max KE %.4g J, %zu outside "
                  "the box\n", n, M, ke_max, out);
    assert_int_equal(out, 0);
    t_sim_close(&t);
}

int main(int argc, char **argv)
{
    const struct CMUnitTest fast[] = {
        cmocka_unit_test(impacts_10_m_per_s),
        cmocka_unit_test(explicit_step_warned_or_refused),
        cmocka_unit_test(radius_ratio_10_packing),
        cmocka_unit_test(nan_force_names_plugin),
        cmocka_unit_test(deep_overlap_stopped),
        cmocka_unit_test(runaway_speed_stopped),
        cmocka_unit_test(energy_creating_law_stopped),
        cmocka_unit_test(guards_do_not_change_the_run),
    };
    const struct CMUnitTest dense[] = {
        cmocka_unit_test(dense_pack_under_belts),
    };
    if (argc > 1 && !strcmp(argv[1], "--dense"))
        return cmocka_run_group_tests(dense, NULL, NULL);
    return cmocka_run_group_tests(fast, NULL, NULL);
}
