/* Oblique impact of a sphere on a wall with Coulomb friction and Mindlin's tangential
 * stiffness (Chung & Ooi 2011, test 4 style): the rebound follows the regimes that theory
 * predicts.
 *
 * A sphere (radius r, no spin) meets the plane z = 0 with normal speed v_n and tangential
 * speed v_t along x. Friction acts at the contact point, whose tangential velocity is
 * v_cp = v_x - r w_y. With a tangential impulse J_t (per unit mass) the rigid-body balances
 * give dv_x = -J_t and r dw_y = (5/2) J_t, so dv_cp = -(7/2) J_t. With restitution e the
 * normal impulse is J_n = (1 + e) v_n.
 *
 * Gross sliding: while the contact point slides, J_t = mu J_n; it slides to the end of the
 * impact when v_t > (7/2) mu (1 + e) v_n, the regime boundary used here. There
 *     dv_x = -mu (1 + e) v_n,   w_y = 5 mu (1 + e) v_n / (2 r),
 * and the impulse ratio J_t / J_n is mu.
 *
 * Sticking: below the boundary the contact point stops sliding during the impact; the
 * tangential spring then stores and returns energy. The impulse ratio is below mu and the
 * contact point leaves slower than it came: |v_cp'| < |v_cp|; over part of the range it
 * even leaves backwards (Maw, Barber & Fawcett 1976).
 *
 * Measured: velocities and spin once the sphere has left the wall. */
#include "t_scene.h"

#include <string.h>

#define STEPS_PER_CONTACT 2000.0

/* Chung & Ooi test 4: alumina sphere, r = 2.5 mm, 3.9 m/s, mu = 0.092 */
static const t_material alumina = {"alumina", 4000.0, 3.8e11, 0.23};
#define RADIUS 2.5e-3
#define SPEED 3.9
#define MU 0.092

typedef struct rebound {
    double vn, vt;             /* incoming normal and tangential speed */
    double jn, jt;             /* normal and tangential impulse per unit mass */
    double w;                  /* spin, in the sense friction drives it (w_y 3D, -w_z 2D) */
    double vcp;                /* contact-point tangential velocity after the impact */
    double e;                  /* measured restitution */
} rebound;

/* one impact at tan(theta) = v_t / v_n, in 2D (plane x-y, wall y = 0) or 3D (wall z = 0) */
static rebound impact(int dim, double tan_theta, double e)
{
    double theta = atan(tan_theta), r = RADIUS;
    double vn = SPEED * cos(theta), vt = SPEED * sin(theta);
    double m = t_mass(&alumina, r), estar = 0.5 / t_compliance(&alumina);
    double dt = t_hertz_duration(m, r, estar, vn) / STEPS_PER_CONTACT;
    int up = dim - 1;
    double x[3] = {0}, v[3] = {vt, 0.0, 0.0};
    x[up] = r + 10.5 * vn * dt;
    v[up] = -vn;
    sbuf b = {0};
    sb_add(&b, "dimension = %d;\n", dim);
    sb_materials(&b, &alumina, 1);
    sb_add(&b, "contact = { normal = { law = \"hertz\"; }; ");
    if (e < 1)
        sb_add(&b, "damping = { law = \"tsuji\"; e = %.17e; }; ", e);
    sb_add(&b, "tangential = { law = \"coulomb\"; mu = %.17e; kt = 0.0; }; };\n", MU);
    sb_add(&b, "walls = ( { name = \"plate\"; law = \"wall\"; point = %s; normal = %s; } );\n",
           t_origin(dim), t_up(dim));
    sb_add(&b, "particles = ( { generator = \"points\"; ");
    sb_list(&b, "x", x, (size_t)dim);
    sb_list(&b, "r", &r, 1);
    sb_list(&b, "v", v, (size_t)dim);
    sb_add(&b, "} );\ntime = { step = %.17e; };\n", dt);
    t_sim t;
    t_sim_open(&t, b.s, NULL, 0);
    free(b.s);
    assert_true(gr_sim_has_field(t.sim, GR_FIELD_OMEGA));
    const double *h = gr_sim_field(t.sim, GR_FIELD_POSITION, up);
    int touched = 0;
    for (long k = 0; k < 20 * (long)STEPS_PER_CONTACT && !(touched && h[0] >= r); k++) {
        t_step(t.sim, 1);
        touched |= h[0] < r;
    }
    if (!touched || h[0] < r)
        fail_msg("tan(theta) = %g: the sphere did not leave the wall", tan_theta);
    double vx = gr_sim_field(t.sim, GR_FIELD_VELOCITY, 0)[0];
    double vup = gr_sim_field(t.sim, GR_FIELD_VELOCITY, up)[0];
    /* the contact point is at -r n: v_cp = v_x - r w_y (3D), v_x + r w_z (2D) */
    double w = dim == 3 ? gr_sim_field(t.sim, GR_FIELD_OMEGA, 1)[0]
                        : -gr_sim_field(t.sim, GR_FIELD_OMEGA, 2)[0];
    t_sim_close(&t);
    rebound o = {vn, vt, vup + vn, vt - vx, w, vx - r * w, vup / vn};
    print_message("%dD e = %.2g, tan(theta)/mu = %5.2f: restitution %.6f, J_t / J_n = %.9f mu, "
                  "v_cp'/v_cp = %+.5f, w r / (5/2 J_t) = %.6f\n", dim, e, tan_theta / MU, o.e,
                  o.jt / o.jn / MU, o.vcp / vt, w * r / (2.5 * o.jt));
    return o;
}

/* Sliding throughout (v_t > 7/2 mu (1 + e) v_n), elastic: from the first step of the
 * contact the Mindlin spring's demand exceeds the cone (kt s / fn ~ 6 (G* / E*) v_t / v_n >
 * mu already for tan(theta) > 0.08), so |ft| = mu fn at every step, and both forces go
 * through the same kicks: J_t / J_n = mu to round-off (TOL_EXACT 1e-9; measured 1e-13).
 * The velocity change against the closed form carries the restitution's own error (1e-7
 * without damping); the spin is applied with the lever arm r - delta from the centre to
 * the contact plane, not r, so it falls short of 5 mu (1 + e) v_n / (2 r) by about the
 * mean delta / r, 0.2-0.3 % here (measured). TOL is the brief's 1 %.
 *
 * With tsuji damping the normal force rises at once (the dashpot ~ delta^{1/4} v_n) while
 * the spring force starts from zero (~ delta^{3/2}), so the contact first sticks for a
 * short while and J_t / J_n falls short of mu by a deficit ~ mu / tan(theta): measured
 * 1.4 % at 8 mu, 0.88 % at 12, 0.51 % at 20, 0.40 % at 25, 0.24 % at 40, 0.12 % at 80
 * (halving with each doubling). The damped cases are therefore run from 25 mu (4.8x the
 * boundary 5.25 mu), where the brief's 1 % holds for the ratio, dv_t and the spin
 * together (worst measured: spin 0.52 % short at 25 mu). */
#define TOL_EXACT 1e-9
#define TOL 1e-2

static void check_sliding(int dim, double tan_theta, double e)
{
    rebound o = impact(dim, tan_theta, e);
    char what[200];
    snprintf(what, sizeof what, "%dD e = %g, tan(theta)/mu = %g: J_t / J_n", dim, e,
             tan_theta / MU);
    t_close_rel(what, o.jt / o.jn, MU, e < 1 ? TOL : TOL_EXACT);
    snprintf(what, sizeof what, "%dD e = %g, tan(theta)/mu = %g: dv_t vs mu (1 + e) v_n", dim,
             e, tan_theta / MU);
    t_close_rel(what, o.jt, MU * (1 + e) * o.vn, TOL);
    snprintf(what, sizeof what, "%dD e = %g, tan(theta)/mu = %g: spin vs 5 mu (1 + e) v_n / (2 r)",
             dim, e, tan_theta / MU);
    t_close_rel(what, o.w, 5 * MU * (1 + e) * o.vn / (2 * RADIUS), TOL);
}

/* regime boundary tan(theta) = 7/2 mu (1 + e): 7 mu elastic, 5.25 mu for e = 0.5 */
static void gross_sliding_elastic(void **state)
{
    (void)state;
    const double ratios[] = {10.0, 15.0, 25.0};   /* x 1.4 .. 3.6 the boundary */
    for (int k = 0; k < 3; k++)
        check_sliding(3, ratios[k] * MU, 1.0);
    check_sliding(2, 15.0 * MU, 1.0);
}

static void gross_sliding_damped(void **state)
{
    (void)state;
    const double ratios[] = {25.0, 40.0, 80.0};   /* x 4.8 .. 15 the boundary */
    for (int k = 0; k < 3; k++)
        check_sliding(3, ratios[k] * MU, 0.5);
    check_sliding(2, 40.0 * MU, 0.5);
}

/* Sticking: well below the boundary (tan(theta) <= 4 mu against 7 mu) the contact point
 * stops sliding and the spring takes over. Asserted: friction opposes the incoming slip
 * (J_t > 0), the impulse ratio stays clearly below mu (measured <= 0.77 mu; the bound 0.95 mu
 * leaves room while still telling it from sliding, = mu), and the contact point leaves
 * slower than it came, |v_cp'| < |v_cp|: with the normal motion elastic this is exactly
 * "friction created no energy" (1/2 m (v^2 - 2 v J + 7/2 J^2) <= 1/2 m v^2). Before
 * coulomb.c kept the force on loading, the smallest angles failed it (v_cp'/v_cp = 1.0097).
 * In the middle of the range the contact point leaves backwards (Maw, Barber & Fawcett
 * 1976): measured v_cp'/v_cp = -0.31 (3 mu), -0.33 (4 mu); the spring model reverses for
 * 2 mu < tan(theta) < 7 mu and keeps a forward v_cp' (+0.58) in the no-slip limit. */
static void sticking(void **state)
{
    (void)state;
    const double ratios[] = {0.25, 0.5, 1.0, 3.0, 4.0};
    for (int k = 0; k < 5; k++) {
        rebound o = impact(3, ratios[k] * MU, 1.0);
        double ratio = o.jt / o.jn;
        if (!(ratio > 0 && ratio < 0.95 * MU))
            fail_msg("tan/mu = %g: impulse ratio %g is not in (0, 0.95 mu)", ratios[k], ratio);
        if (!(fabs(o.vcp) < o.vt))
            fail_msg("tan/mu = %g: the contact point left faster (%g) than it came (%g)",
                     ratios[k], o.vcp, o.vt);
        if (ratios[k] >= 3.0 && !(o.vcp < 0))
            fail_msg("tan/mu = %g: the contact point did not reverse (v_cp' = %g)", ratios[k],
                     o.vcp);
        /* 2D keeps a scalar spring along the one tangent, 3D a vector one: the same impact,
         * so the same rebound to round-off (TOL_EXACT relative to v_t) */
        rebound o2 = impact(2, ratios[k] * MU, 1.0);
        if (!(fabs(o2.vcp - o.vcp) <= TOL_EXACT * o.vt && fabs(o2.jt - o.jt) <= TOL_EXACT * o.vt))
            fail_msg("tan/mu = %g: 2D and 3D differ: v_cp' %.12g vs %.12g, J_t %.12g vs %.12g",
                     ratios[k], o2.vcp, o.vcp, o2.jt, o.jt);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(gross_sliding_elastic),
        cmocka_unit_test(gross_sliding_damped),
        cmocka_unit_test(sticking),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
