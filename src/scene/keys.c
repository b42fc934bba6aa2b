/* The scenario's keys, one table: each key's path, type, unit, default, range and meaning.
 * The builder's unknown-key checks take their lists of known keys from it (gr_sc_known),
 * gr_sc_check_types checks every value's type and range against it, and docs/scenario.md is
 * its markdown (gr_scenario_keys_markdown, `granite keys`; a test compares the two).
 * Paths: "[]" is any element of a list; a group's "*" stands for a plugin's or a study's own
 * parameters (`granite plugins` lists them). */
#include "scene/scene.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

typedef enum { K_GROUP, K_LIST, K_NUMBER, K_COUNT, K_BOOL, K_STRING, K_VECTOR, K_STEP,
               K_RADIUS, K_PARAMS } key_type;

typedef struct key {
    const char *path;
    key_type type;
    const char *unit, *def;
    double lo, hi;             /* numbers (each element of a vector); lo > hi: no range */
    const char *doc;
} key;

#define NOR 1, 0               /* no range */
#define BIG 1e300

static const key keys[] = {
    {"dimension", K_COUNT, "", "(required)", 2, 3, "2 (x, y; discs rotating about z) or 3"},
    {"gravity", K_VECTOR, "m/s^2", "(required)", -BIG, BIG, "dimension components"},
    {"materials", K_LIST, "", "(required)", NOR, "list of materials, named"},
    {"materials.[].name", K_STRING, "", "(required)", NOR, "what particles and walls call it"},
    {"materials.[].density", K_NUMBER, "kg/m^3", "(required)", 1e-300, BIG, ""},
    {"materials.[].E", K_NUMBER, "Pa", "(required)", 1e-300, BIG, "Young's modulus"},
    {"materials.[].nu", K_NUMBER, "1", "(required)", -1, 0.5, "Poisson's ratio"},
    {"contact", K_GROUP, "", "(required)", NOR, "the contact chain: normal, damping, tangential, rolling"},
    {"contact.*", K_PARAMS, "", "", NOR, "each slot: { law = \"NAME\"; its parameters }"},
    {"walls", K_LIST, "", "none", NOR, "list of boundaries"},
    {"walls.[].name", K_STRING, "", "wallK", NOR, "its name in walls.csv and stage overrides"},
    {"walls.[].law", K_STRING, "", "(required)", NOR, "a boundary plugin: wall, belt, rough-floor, ..."},
    {"walls.[].material", K_STRING, "", "the first", NOR, "a material's name"},
    {"walls.[].contact", K_GROUP, "", "the scene's", NOR, "its own contact chain (slots as in contact)"},
    {"walls.[].*", K_PARAMS, "", "", NOR, "the boundary plugin's parameters"},
    {"particles", K_LIST, "", "none", NOR, "list of generators"},
    {"particles.[].generator", K_STRING, "", "(required)", NOR, "\"random\", \"lattice\", \"points\" or \"file\""},
    {"particles.[].count", K_NUMBER, "1", "(random: required)", 1, 1e9, "random: at most 1e8; lattice: an upper limit"},
    {"particles.[].min", K_VECTOR, "m", "(random, lattice: required)", -BIG, BIG, "lower corner of the region"},
    {"particles.[].max", K_VECTOR, "m", "(random, lattice: required)", -BIG, BIG, "upper corner of the region"},
    {"particles.[].radius", K_RADIUS, "m", "(random, lattice: required)", 1e-300, BIG, "a number, or [min, max] drawn uniformly"},
    {"particles.[].seed", K_NUMBER, "", "1 + its index", 0, 4294967295.0, "random and jitter draws"},
    {"particles.[].material", K_STRING, "", "the first", NOR, "a material's name"},
    {"particles.[].layer", K_NUMBER, "", "0", 0, 1e6, "colour layer it starts in"},
    {"particles.[].velocity", K_VECTOR, "m/s", "0", -BIG, BIG, "initial velocity"},
    {"particles.[].omega", K_VECTOR, "rad/s", "0", -BIG, BIG, "initial spin (2D: one component)"},
    {"particles.[].spacing", K_NUMBER, "m", "(lattice: required)", 1e-300, BIG, "lattice: distance between centres"},
    {"particles.[].jitter", K_NUMBER, "1", "0", 0, 1, "lattice: random offset, a fraction of the gap"},
    {"particles.[].attempts", K_NUMBER, "1", "10000", 1, 1e6, "random: positions tried per particle"},
    {"particles.[].x", K_VECTOR, "m", "(points: required)", -BIG, BIG, "points: centres, dimension numbers each"},
    {"particles.[].r", K_VECTOR, "m", "(points: required)", 1e-300, BIG, "points: radii"},
    {"particles.[].v", K_VECTOR, "m/s", "0", -BIG, BIG, "points: velocities"},
    {"particles.[].w", K_VECTOR, "rad/s", "0", -BIG, BIG, "points: spins"},
    {"particles.[].path", K_STRING, "", "(file: required)", NOR, "file: a CSV of particles, relative to the scenario"},
    {"time", K_GROUP, "", "", NOR, ""},
    {"time.step", K_STEP, "s", "\"auto\"", 1e-300, BIG, "the time step, or \"auto\": fraction x the Rayleigh time"},
    {"time.fraction", K_NUMBER, "1", "0.2", 1e-6, 10, "of the Rayleigh time, for step = \"auto\""},
    {"time.integrator", K_STRING, "", "\"verlet\"", NOR, "\"verlet\" or \"euler\""},
    {"time.duration", K_NUMBER, "s", "", 0, BIG, "without stages: the one stage's duration"},
    {"time.force", K_BOOL, "", "false", NOR, "run a time step above the stability estimate"},
    {"neighbor", K_GROUP, "", "", NOR, ""},
    {"neighbor.skin", K_NUMBER, "1", "0.5", 1e-3, 100, "neighbour-list skin, a fraction of the largest radius (not metres)"},
    {"neighbor.near", K_NUMBER, "1", "0.1", 0, 1, "listed pairs closer than this fraction of the skin are the ones tested for contact each step, refreshed when a particle may have moved half of it; 0 tests every listed pair"},
    {"measure", K_GROUP, "", "", NOR, ""},
    {"measure.floor", K_NUMBER, "m", "0", -BIG, BIG, "the level wall heights h' are measured from"},
    {"measure.moment_point", K_VECTOR, "m", "0", -BIG, BIG, "the point wall torques are taken about"},
    {"output", K_GROUP, "", "", NOR, "what a run writes (docs/outputs.md)"},
    {"output.every", K_NUMBER, "s", "0", 0, BIG, "between output instants; 0: stage starts and the end only"},
    {"output.vtk", K_BOOL, "", "true", NOR, "particle snapshots, walls.vtp, open_in_paraview.py"},
    {"output.vtk_format", K_STRING, "", "\"binary\"", NOR, "\"binary\" (appended, zlib) or \"ascii\""},
    {"output.contacts", K_BOOL, "", "true", NOR, "the contact network with each snapshot"},
    {"output.walls", K_BOOL, "", "true", NOR, "walls.csv and walls.json"},
    {"output.figures", K_BOOL, "", "true", NOR, "the study's record: tracks, figures, report"},
    {"output.checkpoint_every", K_NUMBER, "s", "a tenth of each stage", 0, BIG, "simulated time between checkpoints; 0: the end only"},
    {"stages", K_LIST, "", "one stage of time.duration", NOR, "list of stages, run in order"},
    {"stages.[].name", K_STRING, "", "stageK", NOR, ""},
    {"stages.[].duration", K_NUMBER, "s", "(required)", 0, BIG, ""},
    {"stages.[].until_ke", K_NUMBER, "J", "0 (off)", 0, BIG, "end early when the kinetic energy per particle is below it"},
    {"stages.[].min_time", K_NUMBER, "s", "0", 0, BIG, "until_ke is looked at only after this"},
    {"stages.[].delete_above", K_NUMBER, "m", "none", -BIG, BIG, "at the end, delete particles whose centre is higher"},
    {"stages.[].layers", K_NUMBER, "1", "0 (off)", 0, 1000, "at the end, colour in this many horizontal layers"},
    {"stages.[].walls", K_GROUP, "", "none", NOR, "per-wall overrides: { NAME = { parameter = value; }; }"},
    {"stages.[].walls.*", K_PARAMS, "", "", NOR, "a wall's plugin parameters for this stage"},
    {"stages.[].cache", K_BOOL, "", "false", NOR, "save the end state; reuse it while the scene is unchanged"},
    {"title", K_STRING, "", "the file's path", NOR, "shown in logs and reports"},
    {"boundary", K_GROUP, "", "", NOR, ""},
    {"boundary.escape", K_STRING, "", "\"stop\"", NOR, "a particle through a wall: \"stop\" the run or \"delete\" it"},
    {"boundary.check_every", K_NUMBER, "steps", "100", 0, 1e12, "how often escapes are looked for; 0 never"},
    {"guards", K_GROUP, "", "", NOR, "numerical guards (docs/stability.md)"},
    {"guards.check_every", K_NUMBER, "steps", "", 0, 1e12, "0: off"},
    {"guards.max_overlap", K_NUMBER, "1", "", 1e-6, 2, "overlap over the smaller radius"},
    {"guards.max_travel", K_NUMBER, "1", "", 1e-6, 1e6, "travel per step over the radius"},
    {"guards.max_ke_jump", K_NUMBER, "1", "0 (off)", 0, BIG, "kinetic energy growth per check"},
    {"guards.ke_floor", K_NUMBER, "J", "", 0, BIG, "energies below it are not checked for jumps"},
    {"checks", K_GROUP, "", "", NOR, "the check of the state before the first step (docs/stability.md)"},
    {"checks.initial", K_BOOL, "", "true", NOR, "false: run a start with overlaps, shared centres, grains outside walls or too fast"},
    {"checks.max_overlap", K_NUMBER, "1", "0.1", 0, 2, "largest initial overlap over the smaller radius"},
    {"study", K_GROUP, "", "none", NOR, "{ name = \"NAME\"; its parameters }"},
    {"study.name", K_STRING, "", "(required)", NOR, "a study the program offers (granite: belt_vortex)"},
    {"study.*", K_PARAMS, "", "", NOR, "the study's parameters"},
};
#define NKEYS (sizeof keys / sizeof *keys)

static const char *type_name(key_type t)
{
    static const char *const names[] = {
        "group", "list of groups", "number", "whole number", "true or false", "string",
        "list of numbers", "number or \"auto\"", "number or [min, max]", "parameters"};
    return names[t];
}

/* the table's path of a setting: list elements as [], from the root */
static void path_of(const config_setting_t *s, char *buf, size_t n)
{
    const config_setting_t *chain[32];
    int depth = 0;
    for (const config_setting_t *p = s; p && config_setting_parent(p) && depth < 32;
         p = config_setting_parent(p))
        chain[depth++] = p;
    buf[0] = 0;
    for (int k = depth - 1; k >= 0; k--) {
        const char *name = config_setting_name(chain[k]);
        size_t l = strlen(buf);
        snprintf(buf + l, n - l, "%s%s", l ? "." : "", name ? name : "[]");
    }
}

static const key *find(const char *path, int *in_params)
{
    *in_params = 0;
    for (size_t k = 0; k < NKEYS; k++)
        if (!strcmp(keys[k].path, path))
            return &keys[k];
    /* under a "*" entry: a plugin's or study's own parameters, checked by them */
    char parent[256];
    snprintf(parent, sizeof parent, "%s", path);
    for (char *dot = strrchr(parent, '.'); dot; dot = strrchr(parent, '.')) {
        strcpy(dot, ".*");
        for (size_t k = 0; k < NKEYS; k++)
            if (!strcmp(keys[k].path, parent)) {
                *in_params = 1;
                return NULL;
            }
        *dot = 0;
    }
    return NULL;
}

bool gr_sc_key_range(const config_setting_t *g, const char *name, double *lo, double *hi)
{
    char path[256];
    path_of(g, path, sizeof path);
    size_t l = strlen(path);
    snprintf(path + l, sizeof path - l, "%s%s", l ? "." : "", name);
    int in_params;
    const key *k = find(path, &in_params);
    if (!k)
        return false;
    bool ranged = k->lo <= k->hi;
    *lo = ranged ? k->lo : -INFINITY;
    *hi = ranged ? k->hi : INFINITY;
    return true;
}

static const char *gr_sc_known(const char *group, char *buf, size_t n)
{
    size_t gl = strlen(group);
    buf[0] = 0;
    for (size_t k = 0; k < NKEYS; k++) {
        const char *p = keys[k].path;
        if (gl ? strncmp(p, group, gl) || p[gl] != '.' : 0)
            continue;
        const char *rest = gl ? p + gl + 1 : p;
        if (strchr(rest, '.') || !strcmp(rest, "*"))
            continue;
        size_t l = strlen(buf);
        snprintf(buf + l, n - l, "%s%s", l ? "," : "", rest);
    }
    return buf;
}

int gr_sc_keys_of(const gr_scenario *sc, const config_setting_t *g, const char *group,
                  const char *who, gr_diag *d)
{
    char known[1024];
    return gr_sc_keys(sc, g, gr_sc_known(group, known, sizeof known), who, d);
}

static int is_number(const config_setting_t *s)
{
    int t = config_setting_type(s);
    return t == CONFIG_TYPE_INT || t == CONFIG_TYPE_INT64 || t == CONFIG_TYPE_FLOAT;
}

static double number(const config_setting_t *s)
{
    double x = 0;
    gr_setting_number(s, &x);
    return x;
}

static int wrong(const gr_scenario *sc, const config_setting_t *s, const char *path,
                 const key *k, gr_diag *d)
{
    char where[600];
    return gr_diag_set(d, GR_ERR_INVALID, "%s: '%s' must be a %s%s", gr_sc_where(sc, s, where,
                       sizeof where), path, type_name(k->type),
                       config_setting_type(s) == CONFIG_TYPE_INT && k->type == K_BOOL
                           ? " (write true or false, not 0 or 1)" : "");
}

static int out_of_range(const gr_scenario *sc, const config_setting_t *s, const char *path,
                        const key *k, double x, gr_diag *d)
{
    char where[600];
    return gr_diag_set(d, GR_ERR_INVALID, "%s: '%s' must be in [%g, %g] (got %g)",
                       gr_sc_where(sc, s, where, sizeof where), path, k->lo, k->hi, x);
}

static int check_one(const gr_scenario *sc, const config_setting_t *s, gr_diag *d)
{
    char path[256];
    path_of(s, path, sizeof path);
    int in_params;
    const key *k = find(path, &in_params);
    if (!k)
        return GR_OK;   /* a plugin's parameter, or unknown: the builder refuses those */
    int t = config_setting_type(s), ranged = k->lo <= k->hi;
    switch (k->type) {
    case K_GROUP:
    case K_PARAMS:
        if (t != CONFIG_TYPE_GROUP)
            return wrong(sc, s, path, k, d);
        break;
    case K_LIST:
        if (t != CONFIG_TYPE_LIST)
            return wrong(sc, s, path, k, d);
        for (int e = 0; e < config_setting_length(s); e++)
            if (!config_setting_is_group(config_setting_get_elem(s, (unsigned)e)))
                return wrong(sc, config_setting_get_elem(s, (unsigned)e), path, k, d);
        break;
    case K_BOOL:
        if (t != CONFIG_TYPE_BOOL)
            return wrong(sc, s, path, k, d);
        break;
    case K_STRING:
        if (t != CONFIG_TYPE_STRING)
            return wrong(sc, s, path, k, d);
        break;
    case K_NUMBER:
    case K_COUNT:
    case K_STEP:
        if (k->type == K_STEP && t == CONFIG_TYPE_STRING)
            break;   /* "auto": the builder reads the word */
        if (!is_number(s) || !isfinite(number(s)) ||
            (k->type == K_COUNT && number(s) != floor(number(s))))
            return wrong(sc, s, path, k, d);
        if (ranged && (number(s) < k->lo || number(s) > k->hi))
            return out_of_range(sc, s, path, k, number(s), d);
        break;
    case K_RADIUS:
    case K_VECTOR:
        if (k->type == K_RADIUS && is_number(s)) {
            if (ranged && (number(s) < k->lo || number(s) > k->hi))
                return out_of_range(sc, s, path, k, number(s), d);
            break;
        }
        if (t != CONFIG_TYPE_ARRAY && t != CONFIG_TYPE_LIST)
            return wrong(sc, s, path, k, d);
        for (int e = 0; e < config_setting_length(s); e++) {
            const config_setting_t *c = config_setting_get_elem(s, (unsigned)e);
            if (config_setting_is_aggregate(c))   /* points: x = ([..], [..]) */
                continue;
            if (!is_number(c))
                return wrong(sc, s, path, k, d);
            if (ranged && (number(c) < k->lo || number(c) > k->hi))
                return out_of_range(sc, c, path, k, number(c), d);
        }
        return GR_OK;   /* its elements are not keys */
    }
    return GR_OK;
}

static int walk(const gr_scenario *sc, const config_setting_t *g, gr_diag *d)
{
    for (int e = 0; e < config_setting_length(g); e++) {
        const config_setting_t *c = config_setting_get_elem(g, (unsigned)e);
        int rc = config_setting_name(c) ? check_one(sc, c, d) : GR_OK;
        if (rc)
            return rc;
        char path[256];
        path_of(c, path, sizeof path);
        int in_params;
        const key *k = find(path, &in_params);
        int scalar_list = k && (k->type == K_VECTOR || k->type == K_RADIUS);
        if (!in_params && !scalar_list && config_setting_is_aggregate(c) &&
            (rc = walk(sc, c, d)))
            return rc;
    }
    return GR_OK;
}

int gr_sc_check_types(const gr_scenario *sc, gr_diag *d)
{
    return walk(sc, config_root_setting(&sc->cfg), d);
}

int gr_scenario_keys_markdown(FILE *f)
{
    fprintf(f, "# Scenario keys\n\n"
               "Every key a scenario file may hold, from the table the validator checks them "
               "against (`src/scene/keys.c`); `granite keys` prints this page and a test "
               "compares it with the table. `[]` is any element of a list; `*` stands for the "
               "parameters of a plugin or study (`granite plugins` lists them). A value of "
               "the wrong type is an error naming the file, the line, the key and the type "
               "expected; so is a number out of range. `--set key.path=value` writes any of "
               "them from the command line (`walls.[1].speed`, `walls[1].speed` and "
               "`walls.AB.speed` are the same key).\n\n"
               "| key | type | unit | default | range | meaning |\n"
               "|---|---|---|---|---|---|\n");
    for (size_t k = 0; k < NKEYS; k++) {
        const key *e = &keys[k];
        char range[64] = "";
        if (e->lo <= e->hi) {
            if (e->lo <= -BIG && e->hi >= BIG)
                snprintf(range, sizeof range, "finite");
            else if (e->hi >= BIG)
                snprintf(range, sizeof range, "%s %g", e->lo == 1e-300 ? ">" : ">=",
                         e->lo == 1e-300 ? 0.0 : e->lo);
            else
                snprintf(range, sizeof range, "[%g, %g]", e->lo, e->hi);
        }
        fprintf(f, "| `%s` | %s | %s | %s | %s | %s |\n", e->path, type_name(e->type), e->unit,
                e->def, range, e->doc);
    }
    return ferror(f) ? GR_ERR_IO : GR_OK;
}
