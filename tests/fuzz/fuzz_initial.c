/* Fuzz harness: the initial-state check (src/engine/initial.c) on particles made from the
 * input bytes: byte 0 the stated overlap limit (0 to 2 of the smaller radius), then 7 bytes
 * a particle (x, y as int16 over a box slightly larger than the walls', r from 1 to 5 mm,
 * a speed of up to 200 m/s on one axis), at most 64. The scene is built with the check off,
 * then the checker is called and its verdict is compared with a brute-force pass over every
 * pair, wall and speed (abort on a disagreement): a refusal names particles that do break a
 * rule (a wall fault the wall the particle is behind), an acceptance means none breaks one. The same scene built with the check on
 * must agree with the direct call. Accepted scenes step 3 times. */
#include "fuzz.h"

#include "engine/internal.h"   /* white-box: the particles as the checker sees them */

#include <math.h>

#define FUZZ_MAX_INITIAL 64

static const char *INITIAL_SCENE =
    "dimension = 2;\n"
    "materials = ( { name = \"glass\"; density = 2500.0; E = 1.0e7; nu = 0.25; } );\n"
    "contact = { normal = { law = \"hertz\"; }; };\n"
    "walls = ( { name = \"floor\"; law = \"wall\"; point = [0.0, 0.0]; normal = [0.0, 1.0]; },\n"
    "  { name = \"left\"; law = \"wall\"; point = [-0.05, 0.0]; normal = [1.0, 0.0]; } );\n"
    "particles = ( { generator = \"points\"; x = [%s]; r = [%s]; v = [%s]; } );\n"
    "time = { step = 1.0e-5; duration = 1.0e-4; };\n"
    "checks = { initial = %s; max_overlap = %.17g; };\n";

/* n numbers onto a comma-separated list; %#g keeps a decimal point, so 0 reads as a float
 * (libconfig refuses an array mixing integers and floats) */
static void append(char *buf, size_t cap, const double *vals, int n)
{
    for (int k = 0; k < n; k++) {
        size_t used = strlen(buf);
        snprintf(buf + used, cap - used, "%s%#.17g", used ? ", " : "", vals[k]);
    }
}

/* the scenario text for the input's particles; NULL when there are none */
static char *initial_text(const uint8_t *data, size_t size, int check_on, double limit)
{
    static char x[FUZZ_MAX_INITIAL * 60], r[FUZZ_MAX_INITIAL * 30], v[FUZZ_MAX_INITIAL * 60];
    x[0] = r[0] = v[0] = 0;
    size_t n = (size - 1) / 7;
    n = n > FUZZ_MAX_INITIAL ? FUZZ_MAX_INITIAL : n;
    for (size_t i = 0; i < n; i++) {
        const uint8_t *p = data + 1 + 7 * i;
        double px = (int16_t)(p[0] | p[1] << 8) / 32768.0 * 0.06;
        double py = (int16_t)(p[2] | p[3] << 8) / 32768.0 * 0.06 + 0.03;
        double speed = (p[5] - 128) / 128.0 * 200.0;
        double xy[2] = {px, py}, rad = 0.001 + p[4] / 255.0 * 0.004;
        double vel[2] = {p[6] & 1 ? speed : 0.0, p[6] & 1 ? 0.0 : speed};
        append(x, sizeof x, xy, 2);
        append(r, sizeof r, &rad, 1);
        append(v, sizeof v, vel, 2);
    }
    if (!n)
        return NULL;
    size_t cap = strlen(x) + strlen(r) + strlen(v) + 1024;
    char *text = malloc(cap);
    if (text)
        snprintf(text, cap, INITIAL_SCENE, x, r, v, check_on ? "true" : "false", limit);
    return text;
}

static bool pair_breaks(const gr_particles *p, int dim, size_t i, size_t j, double limit)
{
    double r2 = 0;
    for (int a = 0; a < dim; a++)
        r2 += (p->x[a][i] - p->x[a][j]) * (p->x[a][i] - p->x[a][j]);
    double dist = sqrt(r2), rmin = fmin(p->r[i], p->r[j]);
    return dist <= 1e-9 * rmin || p->r[i] + p->r[j] - dist > limit * rmin;
}

static bool speed_breaks(const gr_sim *sim, size_t i)
{
    double v2 = 0;
    for (int a = 0; a < sim->dim; a++)
        v2 += sim->p.v[a][i] * sim->p.v[a][i];
    double step = sqrt(v2) * sim->dt;
    return step > sim->nb.skin ||
           (sim->guard.every > 0 && step > sim->guard.max_travel * sim->p.r[i]);
}

/* The wall particle i is behind, in the checker's order (the first wall that has it), or
 * -1: the scene's planes' own test, (x - point) . n < 0 (plugins/boundary/plane.c), written
 * out for its two, the floor y = 0 and the left wall x = -0.05, not asked of the plugin */
static int wall_breaks(const gr_particles *p, size_t i)
{
    if (p->x[1][i] < 0.0)
        return 0;
    if (p->x[0][i] + 0.05 < 0.0)
        return 1;
    return -1;
}

static size_t index_of(const gr_particles *p, int32_t id)
{
    for (size_t i = 0; i < p->n; i++)
        if (p->id[i] == id)
            return i;
    abort();   /* a fault naming a particle that does not exist */
}

/* the checker's verdict against brute force; aborts on a disagreement */
static void verify(const gr_sim *sim, double limit, int rc, const gr_initial_fault *f,
                   const char *msg)
{
    const gr_particles *p = &sim->p;
    bool any_pair = false, any_speed = false, any_wall = false;
    for (size_t i = 0; i < p->n; i++) {
        any_speed |= speed_breaks(sim, i);
        any_wall |= wall_breaks(p, i) >= 0;
        for (size_t j = i + 1; j < p->n; j++)
            any_pair |= pair_breaks(p, sim->dim, i, j, limit);
    }
    bool named_ok = true;
    if (rc && f->id[1] >= 0)   /* a pair: that pair breaks the rule */
        named_ok = pair_breaks(p, sim->dim, index_of(p, f->id[0]), index_of(p, f->id[1]),
                               limit);
    else if (rc && f->wall < 0 && f->id[0] >= 0)   /* a speed: checked after pairs, walls */
        named_ok = speed_breaks(sim, index_of(p, f->id[0])) && !any_pair && !any_wall;
    else if (rc && f->wall >= 0)   /* walls come after pairs: no pair may break one */
        named_ok = !any_pair && f->id[0] >= 0 &&
                   wall_breaks(p, index_of(p, f->id[0])) == f->wall;
    if ((!rc && (any_pair || any_speed || any_wall)) || !named_ok || (rc && !msg[0])) {
        fprintf(stderr, "fuzz_initial: the check %s (%s) but brute force finds pair %d, "
                "wall %d, speed %d\n", rc ? "refused" : "accepted", msg, any_pair, any_wall,
                any_speed);
        abort();
    }
}

/* the scene with the check on: the same verdict as the direct call */
static void same_verdict(const uint8_t *data, size_t size, double limit, int rc_direct)
{
    char *text = initial_text(data, size, 1, limit);
    gr_diag d = {0};
    gr_scenario *sc = NULL;
    gr_run *run = NULL;
    gr_run_options opt = fuzz_options();
    if (text && !gr_scenario_load("fuzz_initial.cfg", text, NULL, 0, &sc, &d)) {
        int rc = gr_run_create(sc, fuzz_registry(), &opt, &run, &d);
        if ((rc != 0) != (rc_direct != 0)) {
            fprintf(stderr, "fuzz_initial: the run %s what the checker %s: %s\n",
                    rc ? "refused" : "accepted", rc_direct ? "refused" : "accepted", d.msg);
            abort();
        }
        gr_run_destroy(run);
    }
    gr_scenario_free(sc);
    free(text);
}

/* returns 1 when the initial state was accepted */
int gr_fuzz_initial(const uint8_t *data, size_t size)
{
    if (size < 8)
        return 0;
    double limit = data[0] / 128.0;
    char *text = initial_text(data, size, 0, limit);
    gr_diag d = {0};
    gr_scenario *sc = NULL;
    gr_run *run = NULL;
    int ok = 0;
    gr_run_options opt = fuzz_options();
    if (text && !gr_scenario_load("fuzz_initial.cfg", text, NULL, 0, &sc, &d) &&
        !gr_run_create(sc, fuzz_registry(), &opt, &run, &d)) {
        gr_sim *sim = gr_run_sim(run);
        gr_initial_limits lim = {.max_overlap = limit};
        gr_initial_fault f;
        gr_diag e = {0};
        int rc = gr_sim_check_initial(sim, &lim, &f, &e);
        verify(sim, limit, rc, &f, e.msg);
        same_verdict(data, size, limit, rc);
        ok = !rc;
        if (ok)
            gr_sim_step(sim, 3, &e);
        gr_run_destroy(run);
    }
    gr_scenario_free(sc);
    free(text);
    return ok;
}

#ifndef GR_FUZZ_NO_MAIN
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    gr_fuzz_initial(data, size);
    return 0;
}
#endif
