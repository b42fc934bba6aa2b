/* Walls: the stress measurement of walls.csv against a hand computation of the paper's
 * formulas, the weight of a settled pile carried by floor and walls, no tunnelling at 10 m/s
 * with the automatic step, tunnelled particles stopped or deleted (boundary.escape), and the
 * rough floor holding and dragging a particle. */
#include "support.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define G 9.81

/* ---- walls.csv ------------------------------------------------------------------------- */

enum { C_TIME, C_STAGE, C_WALL, C_CONTACTS, C_FN, C_FT, C_FX, C_FY, C_TORQUE, C_HEIGHT,
       C_SIGMA, C_TAU, C_ESCAPED, C_COUNT };

static const char *csv_header = "time_s,stage,wall,contacts,fn_sum_N,ft_sum_N,fx_N,fy_N,"
                                "torque_Nm,height_m,sigma_n_N_per_m,tau_N_per_m,escaped";

typedef struct csv_row {
    double v[C_COUNT];
    char wall[32];
} csv_row;

/* the data rows of walls.csv text (comment and header skipped); returns how many */
static int csv_rows(const char *text, csv_row *rows, int max)
{
    int n = 0;
    for (const char *line = text; line && *line && n < max;
         line = strchr(line, '\n') ? strchr(line, '\n') + 1 : NULL) {
        if (*line == '#' || !strncmp(line, "time_s", 6) || *line == '\n')
            continue;
        csv_row *r = &rows[n++];
        memset(r, 0, sizeof *r);
        char buf[1024];
        snprintf(buf, sizeof buf, "%.*s", (int)strcspn(line, "\n"), line);
        char *save = NULL, *tok = strtok_r(buf, ",", &save);
        for (int c = 0; tok && c < C_COUNT; c++, tok = strtok_r(NULL, ",", &save)) {
            if (c == C_WALL)
                snprintf(r->wall, sizeof r->wall, "%s", tok);
            else if (c != C_STAGE)
                r->v[c] = strtod(tok, NULL);
        }
    }
    return n;
}

/* the first row of wall `name`; fails the test when there is none */
static csv_row csv_first(const char *text, const char *name)
{
    csv_row rows[64];
    int n = csv_rows(text, rows, 64);
    for (int k = 0; k < n; k++)
        if (!strcmp(rows[k].wall, name))
            return rows[k];
    fail_msg("walls.csv has no row for wall %s:\n%s", name, text);
    return (csv_row){0};
}

/* ---- the hand computation -------------------------------------------------------------- */

/* Hertz between a sphere of radius r and a flat wall of the same material:
 * F = 4/3 E* sqrt(r) delta^1.5 with 1/E* = 2 (1 - nu^2) / E */
static double hertz_wall(double E, double nu, double r, double delta)
{
    double estar = E / (2.0 * (1.0 - nu * nu));
    return 4.0 / 3.0 * estar * sqrt(r) * pow(delta, 1.5);
}

typedef struct hand_wall {
    double n[2], t[2];      /* normal into the material, tangent (= the belt direction) */
    double point[2];        /* a point of the wall */
    double length;          /* measure_length; 0: h' */
    int contacts;
    double fn, ft, f[2], torque, h;
} hand_wall;

/* A particle at rest against a belt that runs at speed along t slides (kt is huge), so its
 * friction is mu fn along the belt's motion; the wall feels the opposite. The force on the
 * wall is F = -(fn n + ft_p); f.n (n from the particle into the wall, -n) is fn and
 * f.t = F.t; the moment about the origin is cp x F. */
static void hand_contact(hand_wall *w, const double x[2], double r, double E, double nu,
                         double mu)
{
    double dist = (x[0] - w->point[0]) * w->n[0] + (x[1] - w->point[1]) * w->n[1];
    double delta = r - dist;
    if (!(delta > 0))
        return;
    double fn = hertz_wall(E, nu, r, delta);
    double ftp[2] = {mu * fn * w->t[0], mu * fn * w->t[1]};   /* dragged along the belt */
    double F[2] = {-(fn * w->n[0] + ftp[0]), -(fn * w->n[1] + ftp[1])};
    double cp[2] = {x[0] - dist * w->n[0], x[1] - dist * w->n[1]};
    w->contacts++;
    w->fn += fn;
    w->ft += F[0] * w->t[0] + F[1] * w->t[1];
    w->f[0] += F[0];
    w->f[1] += F[1];
    w->torque += cp[0] * F[1] - cp[1] * F[0];
    w->h = fmax(w->h, cp[1]);   /* measure.floor = 0 */
}

/* walls.csv prints %.9g: a value and its hand computation agree to half a unit in the ninth
 * digit, 5e-9 relative; 2e-8 leaves room for the last-bit differences of the sums */
#define CSV_REL 2e-8

static void check_value(const char *wall, const char *what, double got, double want)
{
    char name[64];
    snprintf(name, sizeof name, "%s %s", wall, what);
    if (want == 0) {
        print_message("%s: got %.9g, expected 0\n", name, got);
        assert_true(fabs(got) < 1e-12);
        return;
    }
    t_close_rel(name, got, want, CSV_REL);
}

/* Five particles pressed into three belts by fixed overlaps, written as `points`; belts at
 * 1 m/s, so every contact slides at its first force evaluation (t = 0). */
static const char *stress_scene =
    "dimension = 2;\n"
    "gravity = [0.0, -9.81];\n"
    "materials = ( { name = \"m\"; density = 2500.0; E = 1.0e7; nu = 0.25; } );\n"
    "contact = { normal = { law = \"hertz\"; };\n"
    "            tangential = { law = \"coulomb\"; mu = 0.4; kt = 1.0e9; }; };\n"
    "walls = (\n"
    "  { name = \"AB\"; law = \"belt\"; point = [0.0, 0.0]; normal = [1.0, 0.0]; speed = 1.0; },\n"
    "  { name = \"BC\"; law = \"belt\"; point = [0.0, 0.0]; normal = [0.0, 1.0]; speed = 1.0;\n"
    "    measure_length = 0.2; },\n"
    "  { name = \"CD\"; law = \"belt\"; point = [0.2, 0.0]; normal = [-1.0, 0.0]; speed = 1.0; }\n"
    ");\n"
    "particles = ( { generator = \"points\";\n"
    "  x = [0.0098, 0.05,  0.0119, 0.1,  0.1, 0.0097,  0.1921, 0.03,  0.0099, 0.0099];\n"
    "  r = [0.01, 0.012, 0.01, 0.008, 0.01]; } );\n"
    "time = { step = \"auto\"; duration = 0.0; };\n"
    "output = { every = 1.0; vtk = false; figures = false; };\n";

static void stress_csv_matches_hand_computation(void **state)
{
    (void)state;
    const double x[5][2] = {{0.0098, 0.05}, {0.0119, 0.1}, {0.1, 0.0097}, {0.1921, 0.03},
                            {0.0099, 0.0099}};
    const double r[5] = {0.01, 0.012, 0.01, 0.008, 0.01};
    /* default tangents (n_y, -n_x): AB runs down, BC towards C, CD up */
    hand_wall w[3] = {
        {.n = {1, 0}, .t = {0, -1}, .point = {0, 0}},
        {.n = {0, 1}, .t = {1, 0}, .point = {0, 0}, .length = 0.2},
        {.n = {-1, 0}, .t = {0, 1}, .point = {0.2, 0}},
    };
    const char *names[3] = {"AB", "BC", "CD"};
    for (int k = 0; k < 3; k++)
        for (int i = 0; i < 5; i++)
            hand_contact(&w[k], x[i], r[i], 1.0e7, 0.25, 0.4);
    const char *cfg = t_write("stress.cfg", stress_scene);
    const char *dir = t_tmpdir();
    char args[1024], path[600], *out;
    snprintf(args, sizeof args, "run %s -o %s --quiet", cfg, dir);
    int rc = t_cli(NULL, args, &out);
    if (rc != 0)
        fail_msg("granite run failed (%d):\n%s", rc, out);
    free(out);
    snprintf(path, sizeof path, "%s/walls.csv", dir);
    char *csv = t_read(path);
    assert_non_null(csv);
    /* the header names every column with its unit */
    if (!strstr(csv, csv_header))
        fail_msg("walls.csv header is not\n%s\n:\n%s", csv_header, csv);
    for (int k = 0; k < 3; k++) {
        csv_row row = csv_first(csv, names[k]);
        double len = w[k].length > 0 ? w[k].length : w[k].h;
        print_message("%s: %d contacts, h' = %g m, divisor %g m\n", names[k], w[k].contacts,
                      w[k].h, len);
        assert_int_equal((int)row.v[C_CONTACTS], w[k].contacts);
        assert_true(row.v[C_TIME] == 0.0);
        check_value(names[k], "sum f.n", row.v[C_FN], w[k].fn);
        check_value(names[k], "sum f.t", row.v[C_FT], w[k].ft);
        check_value(names[k], "fx", row.v[C_FX], w[k].f[0]);
        check_value(names[k], "fy", row.v[C_FY], w[k].f[1]);
        check_value(names[k], "torque", row.v[C_TORQUE], w[k].torque);
        check_value(names[k], "height h'", row.v[C_HEIGHT], w[k].h);
        check_value(names[k], "sigma_n", row.v[C_SIGMA], w[k].fn / len);
        check_value(names[k], "tau", row.v[C_TAU], w[k].ft / len);
        assert_true(row.v[C_ESCAPED] == 0);
    }
    /* the configuration exercises what it should: h' from the highest of three contacts */
    assert_int_equal(w[0].contacts, 3);
    assert_true(w[0].h == 0.1);
    free(csv);
}

/* ---- the weight of a settled pile ------------------------------------------------------ */

/* 300 soft grains (E = 10 MPa, so the step is long) poured into a 0.05 m wide column from at
 * most 0.3 m; tsuji e = 0.1 takes the energy out. Side-wall friction comes from SIDE_MU.
 * Which way the wall friction of a column at rest points depends on its last motion: after
 * a rebound it points down and the floor carries more than the weight (three seeds of a
 * static-wall version gave 0.83, 1.09 and 1.06 of it). Janssen's state is the material
 * settling relative to the walls, so the side walls creep upwards at 0.1 mm/s (the grains
 * stay at rest, below the kinetic energy threshold; 10 um/s had not turned the friction of
 * a column that last rebounded within 2 s): with mu = 0 that changes nothing. */
static const char *pile_fmt =
    "dimension = 2;\n"
    "gravity = [0.0, -9.81];\n"
    "materials = ( { name = \"m\"; density = 2500.0; E = 1.0e7; nu = 0.25; } );\n"
    "contact = { normal = { law = \"hertz\"; }; damping = { law = \"tsuji\"; e = 0.1; };\n"
    "            tangential = { law = \"coulomb\"; mu = 0.5; }; };\n"
    "walls = (\n"
    "  { name = \"AB\"; law = \"belt\"; point = [0.0, 0.0]; normal = [1.0, 0.0];\n"
    "    direction = [0.0, 1.0]; speed = 1.0e-4;\n"
    "    contact = { tangential = { law = \"coulomb\"; mu = %g; }; }; },\n"
    "  { name = \"BC\"; law = \"wall\"; point = [0.0, 0.0]; normal = [0.0, 1.0];\n"
    "    measure_length = 0.05; },\n"
    "  { name = \"CD\"; law = \"belt\"; point = [0.05, 0.0]; normal = [-1.0, 0.0];\n"
    "    direction = [0.0, 1.0]; speed = 1.0e-4;\n"
    "    contact = { tangential = { law = \"coulomb\"; mu = %g; }; }; }\n"
    ");\n"
    "particles = ( { generator = \"random\"; count = 300; min = [0.0, 0.0];\n"
    "  max = [0.05, 0.3]; radius = [0.002, 0.003]; seed = 7; } );\n"
    "time = { step = \"auto\"; duration = 10.0; };\n";

typedef struct pile {
    double weight, floor_fy, walls_fy, floor_fn, side_fn;
    double ke;
    double t;
} pile;

/* settle until the kinetic energy per grain is far below what moves a grain by 1e-6 of the
 * weight's work over a radius (m g r ~ 1e-3 J): then accelerations, hence the force
 * imbalance, are negligible */

static pile settle(double side_mu)
{
    char text[4096];
    snprintf(text, sizeof text, pile_fmt, side_mu, side_mu);
    t_sim t;
    t_sim_open(&t, text, NULL, 0);
    gr_sim *sim = t.sim;
    gr_diag d = {0};
    size_t n = gr_sim_count(sim);
    const double *m = gr_sim_field(sim, GR_FIELD_MASS, 0);
    pile p = {0};
    for (size_t i = 0; i < n; i++)
        p.weight += m[i] * G;
    long chunk = (long)(0.05 / gr_sim_dt(sim));
    do {
        if (gr_sim_step(sim, chunk, &d))
            fail_msg("pile: %s", d.msg);
        p.ke = gr_sim_kinetic_energy(sim) / (double)n;
    } while ((p.ke > 1e-12 || gr_sim_time(sim) < 1.0) && gr_sim_time(sim) < 4.0);
    p.t = gr_sim_time(sim);
    assert_int_equal(gr_sim_count(sim), n);   /* no grain lost through a wall */
    /* a pile at rest still rings (contact-network modes of a few hundred Hz at ~1e-4 m/s):
     * the instantaneous wall loads swing by about 1 %, so they are averaged over 0.2 s,
     * every step */
    long steps = (long)(0.2 / gr_sim_dt(sim));
    for (long q = 0; q < steps; q++) {
        if (gr_sim_step(sim, 1, &d))
            fail_msg("pile: %s", d.msg);
        for (int k = 0; k < gr_sim_wall_count(sim); k++) {
            gr_wall_stats s;
            assert_int_equal(gr_sim_wall_stats(sim, k, &s), GR_OK);
            p.walls_fy += s.force[1] / (double)steps;
            if (!strcmp(s.name, "BC")) {
                p.floor_fy += s.force[1] / (double)steps;
                p.floor_fn += s.fn / (double)steps;
            } else {
                p.side_fn += s.fn / (double)steps;
            }
        }
    }
    print_message("side mu %g: settled at t = %.3f s, KE/grain %.3g J, weight %.6g N, floor "
                  "f.n %.6g N, floor fy %.6g N, all walls fy %.6g N, side walls f.n %.4g N\n",
                  side_mu, p.t, p.ke, p.weight, p.floor_fn, p.floor_fy, p.walls_fy, p.side_fn);
    assert_true(p.ke <= 1e-12);
    t_sim_close(&t);
    return p;
}

/* statics: with frictionless side walls the floor alone holds the weight; 0.5% allows the
 * residual motion of a pile at rest only to KE ~ 1e-12 J per grain */
static void pile_floor_carries_weight(void **state)
{
    (void)state;
    pile p = settle(0.0);
    t_close_rel("floor f.n / weight, frictionless sides", p.floor_fn, p.weight, 0.005);
    t_close_rel("walls' vertical force / weight", -p.walls_fy, p.weight, 0.005);
}

/* with friction the side walls carry part of the weight (Janssen): the floor gets less, the
 * walls together still all of it. The column is 10 grains wide and about 3 widths tall, so
 * the walls' share is large; in a pile wider than tall it is a few percent and its sign
 * follows the last settling motions (a 0.1 m wide pile gave 0.974 and 1.019 of the weight
 * on the floor in two builds that differ only in summation order). */
static void pile_friction_walls_share_weight(void **state)
{
    (void)state;
    pile p = settle(0.5);
    print_message("floor share of the weight: %.4f\n", p.floor_fn / p.weight);
    if (!(p.floor_fn < 0.995 * p.weight))
        fail_msg("floor carries %.6g N of %.6g N: the side walls hold none", p.floor_fn,
                 p.weight);
    t_close_rel("walls' vertical force / weight", -p.walls_fy, p.weight, 0.005);
}

/* ---- tunnelling ------------------------------------------------------------------------ */

/* The paper's grain (r = 2.5 mm, E = 10 GPa) fired at a wall at 10 m/s, elastic Hertz. */
static const char *fire_scene =
    "dimension = 2;\n"
    "materials = ( { name = \"m\"; density = 2500.0; E = 1.0e10; nu = 0.25; } );\n"
    "contact = { normal = { law = \"hertz\"; }; };\n"
    "walls = ( { name = \"AB\"; law = \"wall\"; point = [0.0, 0.0]; normal = [1.0, 0.0]; } );\n"
    "particles = ( { generator = \"points\"; x = [0.01, 0.0]; r = [0.0025];\n"
    "  v = [-10.0, 0.0]; } );\n"
    "boundary = { escape = \"stop\"; check_every = 1; };\n"
    "time = { step = \"auto\"; };\n";

static void fast_particle_does_not_tunnel(void **state)
{
    (void)state;
    t_sim t;
    t_sim_open(&t, fire_scene, NULL, 0);
    gr_sim *sim = t.sim;
    gr_diag d = {0};
    const double *x = gr_sim_field(sim, GR_FIELD_POSITION, 0);
    const double *v = gr_sim_field(sim, GR_FIELD_VELOCITY, 0);
    double r = 0.0025, xmin = x[0], m = gr_sim_field(sim, GR_FIELD_MASS, 0)[0];
    long steps = 0;
    while (v[0] < 0 || x[0] < r) {
        if (gr_sim_step(sim, 1, &d))   /* escape check every step: stops if it got through */
            fail_msg("step %ld: %s", steps, d.msg);
        xmin = fmin(xmin, x[0]);
        assert_true(++steps < 100000);
    }
    /* Hertz impact: delta_max = (15 m v^2 / (16 E* sqrt(R)))^(2/5) */
    double estar = 1e10 / (2 * (1 - 0.0625));
    double dmax = pow(15 * m * 100 / (16 * estar * sqrt(r)), 0.4);
    print_message("dt %.3g s, %ld steps, deepest overlap %.4g m (Hertz %.4g m, %.3f of r), "
                  "rebound %.6g m/s\n", gr_sim_dt(sim), steps, r - xmin, dmax,
                  (r - xmin) / r, v[0]);
    assert_true(xmin > 0);   /* the centre never crossed the wall */
    /* the auto step resolves the impact: overlap and rebound as in theory within 1% */
    t_close_rel("deepest overlap", r - xmin, dmax, 0.01);
    t_close_rel("rebound speed", v[0], 10.0, 0.01);
    t_sim_close(&t);
}

/* two grains resting on a floor, grain 1 placed 2 cm below it */
static const char *behind_fmt =
    "dimension = 2;\n"
    "gravity = [0.0, -9.81];\n"
    "materials = ( { name = \"m\"; density = 2500.0; E = 1.0e7; nu = 0.25; } );\n"
    "contact = { normal = { law = \"hertz\"; }; damping = { law = \"tsuji\"; e = 0.5; }; };\n"
    "walls = ( { name = \"AB\"; law = \"wall\"; point = [0.0, 0.0]; normal = [1.0, 0.0]; },\n"
    "          { name = \"BC\"; law = \"wall\"; point = [0.0, 0.0]; normal = [0.0, 1.0]; } );\n"
    "particles = ( { generator = \"points\"; x = [0.05, 0.005,  0.08, -0.02,  0.11, 0.005];\n"
    "  r = [0.005, 0.005, 0.005]; } );\n"
    "checks = { initial = false; };\n"   /* behind the wall on purpose: escapes are tested */
    "%s\n"
    "time = { step = \"auto\"; duration = 0.01; };\n"
    "output = { every = 0.005; vtk = false; figures = false; };\n";

static char *run_behind(const char *boundary, int *rc, char **csv)
{
    char text[4096], args[1024], path[600], *out;
    snprintf(text, sizeof text, behind_fmt, boundary);
    const char *cfg = t_write("behind.cfg", text);
    const char *dir = t_tmpdir();
    snprintf(args, sizeof args, "run %s -o %s --quiet", cfg, dir);
    *rc = t_cli(NULL, args, &out);
    snprintf(path, sizeof path, "%s/walls.csv", dir);
    if (csv)
        *csv = t_read(path);
    return out;
}

static void escaped_particle_stops_run(void **state)
{
    (void)state;
    int rc;
    char *out = run_behind("", &rc, NULL);   /* the default is "stop" */
    print_message("exit %d: %s", rc, out);
    assert_int_equal(rc, 6);   /* GR_ERR_NUMERIC */
    if (!strstr(out, "step 0: particle 1 escaped through wall 'BC' at (0.08, -0.02)"))
        fail_msg("message names no particle, step and wall:\n%s", out);
    free(out);
    /* a grain that crosses during the run is caught at the first check after it (here
     * check_every = 1): 100 m/s with a forced 1 ms step passes the floor in one step */
    const char *fast =
        "dimension = 2;\n"
        "contact = { normal = { law = \"hertz\"; }; };\n"
        "walls = ( { name = \"BC\"; law = \"wall\"; point = [0.0, 0.0]; normal = [0.0, 1.0]; } );\n"
        "particles = ( { generator = \"points\"; x = [0.0, 0.25]; r = [0.005];\n"
        "  v = [0.0, -100.0]; } );\n"
        "boundary = { check_every = 1; };\n"
        "checks = { initial = false; };\n"   /* it would refuse the speed before step 0, */
        "guards = { check_every = 0; };\n"   /* the travel guard at the first output */
        "time = { step = 1.0e-3; force = true; duration = 0.01; };\n"
        "output = { vtk = false; figures = false; };\n";
    char args[1024];
    snprintf(args, sizeof args, "run %s -o %s --quiet", t_write("fast.cfg", fast), t_tmpdir());
    rc = t_cli(NULL, args, &out);
    print_message("exit %d: %s", rc, out);
    assert_int_equal(rc, 6);
    if (!strstr(out, "step 3: particle 0 escaped through wall 'BC' at (0, -0.05)"))
        fail_msg("crossing at step 3 not reported:\n%s", out);
    free(out);
}

static void escaped_particle_deleted_and_counted(void **state)
{
    (void)state;
    int rc;
    char *csv = NULL;
    char *out = run_behind("boundary = { escape = \"delete\"; };", &rc, &csv);
    print_message("exit %d: %s", rc, out);
    assert_int_equal(rc, 0);
    if (!strstr(out, "step 0: particle 1 escaped through wall 'BC' at (0.08, -0.02); deleted"))
        fail_msg("no log line for the deletion:\n%s", out);
    assert_non_null(csv);
    /* every row after the deletion counts it, on the wall it crossed only */
    csv_row rows[64];
    int n = csv_rows(csv, rows, 64);
    print_message("%d rows:\n%s", n, csv);
    assert_true(n >= 6);   /* t = 0, 0.005, 0.01 for two walls */
    for (int k = 0; k < n; k++)
        assert_true(rows[k].v[C_ESCAPED] == (strcmp(rows[k].wall, "BC") ? 0 : 1));
    free(out);
    free(csv);
}

/* Deleting a grain keeps the others' contact history: a trio wedged on a floor, the lower two
 * held apart from sliding by their friction springs, runs the same with a far grain deleted
 * mid-run as without that grain at all. A history reset or a wrong index map would not. */
static const char *trio_fmt =
    "dimension = 2;\n"
    "gravity = [0.0, -9.81];\n"
    "materials = ( { name = \"m\"; density = 2500.0; E = 1.0e7; nu = 0.25; } );\n"
    "contact = { normal = { law = \"hertz\"; }; damping = { law = \"tsuji\"; e = 0.3; };\n"
    "            tangential = { law = \"coulomb\"; mu = 0.6; }; };\n"
    "walls = ( { name = \"BC\"; law = \"wall\"; point = [0.0, 0.0]; normal = [0.0, 1.0]; } );\n"
    "particles = ( { generator = \"points\"; x = [%s 0.0, 0.005,  0.0101, 0.005,\n"
    "  0.00505, 0.0137]; r = [%s 0.005, 0.005, 0.005]; } );\n"
    "boundary = { escape = \"delete\"; check_every = 1; };\n"
    "time = { step = 2.0e-5; };\n";

static void deletion_keeps_history(void **state)
{
    (void)state;
    char a[2048], b[2048];
    snprintf(a, sizeof a, trio_fmt, "-0.5, 0.005,", "0.005,");   /* the victim is index 0 */
    snprintf(b, sizeof b, trio_fmt, "", "");
    t_sim ta, tb;
    t_sim_open(&ta, a, NULL, 0);
    t_sim_open(&tb, b, NULL, 0);
    gr_diag d = {0};
    long settle = 20000, after = 20000;   /* 0.4 s each */
    assert_int_equal(gr_sim_step(ta.sim, settle, &d), GR_OK);
    assert_int_equal(gr_sim_step(tb.sim, settle, &d), GR_OK);
    gr_sim_field_mut(ta.sim, GR_FIELD_POSITION, 1)[0] = -0.1;   /* tunnel it */
    assert_int_equal(gr_sim_step(ta.sim, after, &d), GR_OK);
    assert_int_equal(gr_sim_step(tb.sim, after, &d), GR_OK);
    assert_int_equal(gr_sim_count(ta.sim), 3);
    gr_wall_stats s;
    gr_sim_wall_stats(ta.sim, 0, &s);
    assert_int_equal(s.escaped, 1);
    double worst = 0, drift = 0;
    for (int ax = 0; ax < 2; ax++)
        for (int i = 0; i < 3; i++) {
            double xa = gr_sim_field(ta.sim, GR_FIELD_POSITION, ax)[i];
            double xb = gr_sim_field(tb.sim, GR_FIELD_POSITION, ax)[i];
            worst = fmax(worst, fabs(xa - xb));
        }
    /* the wedge stands (the top grain did not fall between the others) */
    const double *vx = gr_sim_field(tb.sim, GR_FIELD_VELOCITY, 0);
    for (int i = 0; i < 3; i++)
        drift = fmax(drift, fabs(vx[i]));
    double top = gr_sim_field(tb.sim, GR_FIELD_POSITION, 1)[2];
    print_message("largest position difference %.3g m; trio speed %.3g m/s, top grain at "
                  "%.6g m\n", worst, drift, top);
    assert_true(top > 0.0125);
    /* both runs sum the same forces in the same order: equal to rounding */
    assert_true(worst <= 1e-12);
    t_sim_close(&ta);
    t_sim_close(&tb);
}

static void boundary_group_checked(void **state)
{
    (void)state;
    gr_diag d = {0};
    t_sim t;
    char text[4096];
    snprintf(text, sizeof text, behind_fmt, "boundary = { escape = \"vanish\"; };");
    assert_int_equal(t_sim_try(&t, text, &d), GR_ERR_INVALID);
    print_message("%s\n", d.msg);
    assert_non_null(strstr(d.msg, "'escape' must be \"stop\" or \"delete\""));
    t_sim_close(&t);
    snprintf(text, sizeof text, behind_fmt, "boundary = { every = 3; };");
    assert_int_equal(t_sim_try(&t, text, &d), GR_ERR_INVALID);
    print_message("%s\n", d.msg);
    assert_non_null(strstr(d.msg, "unknown key 'every'"));
    t_sim_close(&t);
    snprintf(text, sizeof text, behind_fmt, "boundary = { check_every = 2.5; };");
    assert_int_equal(t_sim_try(&t, text, &d), GR_ERR_INVALID);
    print_message("%s\n", d.msg);
    t_sim_close(&t);
}

/* ---- rough floor ----------------------------------------------------------------------- */

/* one grain in the pocket between two fixed discs (r = 1 cm, touching); the floor may
 * translate at `velocity` */
static const char *rough_fmt =
    "dimension = 2;\n"
    "gravity = [0.0, -9.81];\n"
    "materials = ( { name = \"m\"; density = 2500.0; E = 1.0e7; nu = 0.25; } );\n"
    "contact = { normal = { law = \"hertz\"; }; damping = { law = \"tsuji\"; e = 0.3; };\n"
    "            tangential = { law = \"coulomb\"; mu = 0.5; }; };\n"
    "walls = ( { name = \"F\"; law = \"rough-floor\"; radius = 0.01; spacing = 0.02;\n"
    "            x_min = -0.1; x_max = 0.3; y = 0.0; velocity = [%.3f, 0.0]; } );\n"
    "particles = ( { generator = \"points\"; x = [0.01, 0.0175]; r = [0.01]; } );\n"
    "boundary = { check_every = 1; };\n"
    "time = { step = \"auto\"; };\n";

static void run_rough(double vel, double T, double *x, double *y, double *vx)
{
    char text[4096];
    snprintf(text, sizeof text, rough_fmt, vel);
    t_sim t;
    t_sim_open(&t, text, NULL, 0);
    gr_diag d = {0};
    if (gr_sim_step(t.sim, (long)(T / gr_sim_dt(t.sim)), &d))
        fail_msg("rough floor: %s", d.msg);
    *x = gr_sim_field(t.sim, GR_FIELD_POSITION, 0)[0];
    *y = gr_sim_field(t.sim, GR_FIELD_POSITION, 1)[0];
    *vx = gr_sim_field(t.sim, GR_FIELD_VELOCITY, 0)[0];
    print_message("rough floor at %g m/s, t = %.4f s: grain at (%.6g, %.6g), vx %.6g m/s\n",
                  vel, gr_sim_time(t.sim), *x, *y, *vx);
    t_sim_close(&t);
}

static void rough_floor_holds_grain(void **state)
{
    (void)state;
    double x, y, vx;
    run_rough(0.0, 0.5, &x, &y, &vx);
    /* the pocket is symmetric: the grain sinks to the resting height sqrt(0.02^2 - 0.01^2)
     * less the Hertz overlaps (~1e-4 m at 10 MPa) and does not move sideways */
    assert_true(fabs(x - 0.01) < 1e-9);
    assert_true(y < sqrt(3.0) * 0.01 && y > sqrt(3.0) * 0.01 - 1e-3);
    assert_true(fabs(vx) < 1e-9);
}

static void rough_floor_drags_grain(void **state)
{
    (void)state;
    double x, y, vx;
    run_rough(0.1, 0.5, &x, &y, &vx);
    /* carried in its pocket: it moves with the floor, 0.05 m in 0.5 s, and keeps its
     * place between the two discs to within 10% of its radius */
    t_close_rel("grain speed / floor speed", vx, 0.1, 0.01);
    assert_true(fabs(x - (0.01 + 0.05)) < 1e-3);
    assert_true(y > 0.0);
}

/* Statics of the pocket: the grain at rest between two discs of the rough floor loads it
 * with its weight, so sigma_n = W / L (L the floor's measure length) and tau = 0. The two
 * contacts push along the discs' normals, 30 deg off the vertical here; summing each one's
 * normal force (what the floor measured before it projected on its mean surface) read
 * W / cos 30 deg, 15.5 % high. Tolerance 1e-4: after 1 s of damped settling the grain's
 * acceleration is below 1e-4 g. */
static void rough_floor_pocket_stress(void **state)
{
    (void)state;
    char text[4096];
    snprintf(text, sizeof text, rough_fmt, 0.0);
    char *at = strstr(text, "velocity = [0.000, 0.0]; }");
    assert_non_null(at);
    memcpy(at, "measure_length = 0.05; }  ", 26);
    t_sim t;
    t_sim_open(&t, text, NULL, 0);
    gr_diag d = {0};
    if (gr_sim_step(t.sim, (long)(1.0 / gr_sim_dt(t.sim)), &d))
        fail_msg("rough floor: %s", d.msg);
    gr_wall_stats st;
    assert_int_equal(gr_sim_wall_stats(t.sim, 0, &st), GR_OK);
    double W = gr_sim_field(t.sim, GR_FIELD_MASS, 0)[0] * 9.81;
    print_message("pocket: %d contacts, sigma_n %.6g N/m, tau %.3g N/m, W / L %.6g N/m\n",
                  st.contacts, st.sigma_n, st.tau, W / 0.05);
    assert_int_equal(st.contacts, 2);
    t_close_rel("sigma_n of the rough floor in the pocket (N/m)", st.sigma_n, W / 0.05, 1e-4);
    assert_true(fabs(st.tau) < 1e-6 * W / 0.05);
    t_sim_close(&t);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(stress_csv_matches_hand_computation),
        cmocka_unit_test(pile_floor_carries_weight),
        cmocka_unit_test(pile_friction_walls_share_weight),
        cmocka_unit_test(fast_particle_does_not_tunnel),
        cmocka_unit_test(escaped_particle_stops_run),
        cmocka_unit_test(escaped_particle_deleted_and_counted),
        cmocka_unit_test(deletion_keeps_history),
        cmocka_unit_test(boundary_group_checked),
        cmocka_unit_test(rough_floor_holds_grain),
        cmocka_unit_test(rough_floor_drags_grain),
        cmocka_unit_test(rough_floor_pocket_stress),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
