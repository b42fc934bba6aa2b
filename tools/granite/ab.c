/* granite ab: one scene, several variants of --set overrides, each run on N paired
 * replicates, compared with intervals and paired tests (ab.h lists the parts).
 *
 * This file reads the command line (getopt_long: options are options, variants are
 * NAME:key=value) and validates everything before anything is written: every variant's
 * scenario is loaded and its run built, the observables are checked against the scene, and
 * each variant is told whether it can start from the shared packing. */
#include "ab.h"

#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static void ab_usage(FILE *f)
{
    fprintf(f,
            "usage: granite ab SCENARIO NAME[:key=value]... [options]\n"
            "\n"
            "Runs SCENARIO once per variant and seed and compares the variants: per\n"
            "observable the mean over seeds with its 95 %% interval, and per variant against\n"
            "the first the paired difference with its interval, the p-values of a paired\n"
            "t-test and of an exact sign-flip permutation test, and whether it is significant\n"
            "at 5 %% (by the t-test). Tables go to stdout, DIR/ab.md and DIR/ab.csv, the\n"
            "runs' values to DIR/runs.csv, their cost to DIR/cost.csv, a picture of the\n"
            "means and intervals to DIR/ab.png.\n"
            "\n"
            "Variants: NAME:key=value adds one --set override to variant NAME (repeat for\n"
            "more; NAME alone: the scenario as it is); two or more, in order of first\n"
            "mention; the first is the reference. NAME: letters, digits, _.\n"
            "\n"
            "Replicates are paired: replicate k of every variant moves every particle\n"
            "generator's seed by k and starts from the same packing k, made once with the\n"
            "base scenario's laws (SCENARIO with the --set values) by its packing stage (the\n"
            "last with cache = true). A variant that changes something the packing depends\n"
            "on (anything but the contact laws, the output, the study and the stages after\n"
            "the packing) packs its own, and the table says so.\n"
            "\n"
            "options:\n"
            "  -V, --variant NAME[:key=value]  a variant (the same as the bare form)\n"
            "  -s, --set key=value    applied to every variant and to the shared packing\n"
            "      --preset NAME      fast, stiff or paper: the particles' E, as granite run's\n"
            "  -n, --seeds N          replicates per variant (default 1; 1 to %d)\n"
            "  -o, --out DIR          output folder (default ab-out); run the same command\n"
            "                         again to continue a comparison that was stopped: the\n"
            "                         finished runs are kept, a larger --seeds adds to them\n"
            "  -j, --jobs N           runs at a time, each its own process (default: the\n"
            "                         cores this process may use, divided by --threads)\n"
            "      --threads N        worker threads per run (default 1; the result of a\n"
            "                         run is bit-identical for a fixed count, whatever -j)\n"
            "  -O, --observe LIST     observables, comma-separated (default: by scene);\n"
            "                         --observe list prints those the scene offers\n"
            "      --pack-per-variant every variant packs its own (replicate k: seed + k)\n"
            "      --steady-from F    the steady window: the last stage after the share F\n"
            "                         of its duration (default 0.25)\n"
            "      --samples N        sampling instants over the last stage (default 400)\n"
            "      --settle-ke J      settle threshold, translational kinetic energy per\n"
            "                         particle (default 1e-5 m g d of the mean particle)\n"
            "      --up x|y|z         the heap's vertical axis (default y)\n"
            "      --force            run a time step far above the critical one\n"
            "  -q, --quiet            no progress line\n"
            "\n"
            "example: granite ab scenarios/pile_rolling.cfg none:contact.rolling.law=none \\\n"
            "           A:contact.rolling.mu_r=0.2 C:contact.rolling.law=c --seeds 5\n",
            AB_MAX_SEEDS);
}

/* ---- arguments ------------------------------------------------------------------------- */

static int is_name(const char *s, size_t len)
{
    if (!len || len >= AB_NAME_MAX)
        return 0;
    for (size_t k = 0; k < len; k++)
        if (!(s[k] == '_' || (s[k] >= 'a' && s[k] <= 'z') || (s[k] >= 'A' && s[k] <= 'Z') ||
              (s[k] >= '0' && s[k] <= '9')))
            return 0;
    return 1;
}

static ab_variant *find_variant(ab_config *c, const char *name, size_t len)
{
    for (int k = 0; k < c->nv; k++)
        if (strlen(c->v[k].name) == len && !strncmp(c->v[k].name, name, len))
            return &c->v[k];
    if (c->nv == AB_MAX_VARIANTS) {
        fprintf(stderr, "granite ab: at most %d variants\n", AB_MAX_VARIANTS);
        return NULL;
    }
    ab_variant *v = &c->v[c->nv++];
    snprintf(v->name, sizeof v->name, "%.*s", (int)len, name);
    return v;
}

/* NAME or NAME:key=value */
static int add_variant(ab_config *c, const char *spec)
{
    const char *colon = strchr(spec, ':');
    size_t len = colon ? (size_t)(colon - spec) : strlen(spec);
    if (!is_name(spec, len)) {
        fprintf(stderr, "granite ab: variant '%s': expected NAME or NAME:key=value (NAME of "
                "letters, digits and _, at most %d)\n", spec, AB_NAME_MAX - 1);
        return EXIT_USAGE;
    }
    ab_variant *v = find_variant(c, spec, len);
    if (!v)
        return EXIT_USAGE;
    if (!colon)
        return EXIT_OK;
    const char *kv = colon + 1, *eq = strchr(kv, '=');
    if (!eq || eq == kv) {
        fprintf(stderr, "granite ab: variant %s: expected key=value (got '%s')\n", v->name, kv);
        return EXIT_USAGE;
    }
    if (v->nsets == AB_MAX_SETS) {
        fprintf(stderr, "granite ab: variant %s: at most %d overrides\n", v->name, AB_MAX_SETS);
        return EXIT_USAGE;
    }
    v->sets[v->nsets++] = kv;
    return EXIT_OK;
}

static int parse_long(const char *opt, const char *val, long lo, long hi, long *out)
{
    char *end;
    errno = 0;
    long x = strtol(val, &end, 10);
    if (!*val || *end || errno || x < lo || x > hi) {
        fprintf(stderr, "granite ab: %s needs a whole number in [%ld, %ld] (got '%s')\n", opt,
                lo, hi, val);
        return EXIT_USAGE;
    }
    *out = x;
    return EXIT_OK;
}

static int parse_double(const char *opt, const char *val, double lo, double hi, int open_lo,
                        double *out)
{
    char *end;
    double x = strtod(val, &end);
    if (!*val || *end || !isfinite(x) || x < lo || (open_lo && x == lo) || x > hi) {
        fprintf(stderr, "granite ab: %s needs a number in %s%g, %g] (got '%s')\n", opt,
                open_lo ? "(" : "[", lo, hi, val);
        return EXIT_USAGE;
    }
    *out = x;
    return EXIT_OK;
}

enum { OPT_THREADS = 1000, OPT_PPV, OPT_STEADY, OPT_SAMPLES, OPT_SETTLE, OPT_UP, OPT_FORCE, OPT_PRESET };

static const struct option long_opts[] = {
    {"variant", required_argument, NULL, 'V'}, {"set", required_argument, NULL, 's'},
    {"seeds", required_argument, NULL, 'n'},   {"out", required_argument, NULL, 'o'},
    {"jobs", required_argument, NULL, 'j'},    {"threads", required_argument, NULL, OPT_THREADS},
    {"observe", required_argument, NULL, 'O'}, {"pack-per-variant", no_argument, NULL, OPT_PPV},
    {"steady-from", required_argument, NULL, OPT_STEADY},
    {"samples", required_argument, NULL, OPT_SAMPLES},
    {"settle-ke", required_argument, NULL, OPT_SETTLE}, {"up", required_argument, NULL, OPT_UP},
    {"force", no_argument, NULL, OPT_FORCE},   {"quiet", no_argument, NULL, 'q'},
    {"preset", required_argument, NULL, OPT_PRESET},
    {"help", no_argument, NULL, 'h'},          {NULL, 0, NULL, 0}};

static int one_option(ab_config *c, int opt, const char *val)
{
    long x = 0;
    int rc = EXIT_OK;
    switch (opt) {
    case 'V': return add_variant(c, val);
    case 's':
        if (c->ncommon == AB_MAX_SETS || !strchr(val, '=')) {
            fprintf(stderr, "granite ab: --set needs key=value (at most %d; got '%s')\n",
                    AB_MAX_SETS, val);
            return EXIT_USAGE;
        }
        c->common[c->ncommon++] = val;
        return EXIT_OK;
    case OPT_PRESET: {   /* as granite run's: one more common --set */
        const char *e = cli_preset_set(val);
        if (!e || c->ncommon == AB_MAX_SETS) {
            fprintf(stderr, "granite ab: %s preset '%s' (known: fast, stiff, paper)\n",
                    e ? "one --set too many for the" : "unknown", val);
            return EXIT_USAGE;
        }
        c->common[c->ncommon++] = e;
        return EXIT_OK;
    }
    case 'n': rc = parse_long("--seeds", val, 1, AB_MAX_SEEDS, &x); c->seeds = (int)x; break;
    case 'j': rc = parse_long("--jobs", val, 1, 256, &x); c->jobs = (int)x; break;
    case OPT_THREADS:
        rc = parse_long("--threads", val, 1, 256, &x);
        c->threads = (int)x;
        break;
    case OPT_SAMPLES:
        rc = parse_long("--samples", val, 20, 100000, &x);
        c->samples = (int)x;
        break;
    case 'o': c->out_dir = val; break;
    case 'O': c->observe = val; break;
    case OPT_PPV: c->pack_per_variant = 1; break;
    case OPT_FORCE: c->force = 1; break;
    case 'q': c->quiet = 1; break;
    case OPT_STEADY: return parse_double("--steady-from", val, 0, 0.95, 0, &c->steady_from);
    case OPT_SETTLE: return parse_double("--settle-ke", val, 0, 1e300, 1, &c->settle_ke);
    case OPT_UP:
        if (!val[0] || val[1] || val[0] < 'x' || val[0] > 'z') {
            fprintf(stderr, "granite ab: --up takes x, y or z (got '%s')\n", val);
            return EXIT_USAGE;
        }
        c->up = val[0] - 'x';
        break;
    default: return EXIT_USAGE;
    }
    return rc;
}

static int bad_option(int argc, char **argv, int opt)
{
    const char *arg = optind - 1 < argc ? argv[optind - 1] : "?";
    if (opt == ':')
        fprintf(stderr, "granite ab: %s needs a value\n", arg);
    else
        fprintf(stderr, "granite ab: unknown option '%s' (variants are NAME:key=value or "
                "--variant NAME:key=value; try granite ab --help)\n", arg);
    return EXIT_USAGE;
}

static int parse_args(int argc, char **argv, ab_config *c)
{
    optind = 1;
    opterr = 0;
    int opt;
    while ((opt = getopt_long(argc, argv, ":V:s:n:o:j:O:qh", long_opts, NULL)) != -1) {
        if (opt == '?' || opt == ':')
            return bad_option(argc, argv, opt);
        int rc = one_option(c, opt, optarg);
        if (rc)
            return rc;
    }
    for (int k = optind; k < argc; k++) {   /* the scenario, then the variants */
        int rc = EXIT_OK;
        if (!c->scenario)
            c->scenario = argv[k];
        else
            rc = add_variant(c, argv[k]);
        if (rc)
            return rc;
    }
    if (!c->scenario || c->nv < 2) {
        fprintf(stderr, "granite ab: need a scenario and at least two variants (e.g. "
                "a:contact.rolling.mu_r=0 b:contact.rolling.mu_r=0.2; try granite ab "
                "--help)\n");
        return EXIT_USAGE;
    }
    return EXIT_OK;
}

/* ---- validation ------------------------------------------------------------------------ */

void ab_sets(const ab_config *c, const ab_variant *v, const char **sets, int *n)
{
    *n = 0;
    for (int k = 0; k < c->ncommon; k++)
        sets[(*n)++] = c->common[k];
    if (c->sample_set[0])
        sets[(*n)++] = c->sample_set;
    for (int k = 0; v && k < v->nsets; k++)
        sets[(*n)++] = v->sets[k];
}

/* builds the run of variant v (NULL: the base scenario) to check it; prints the error */
static int try_build(const ab_config *c, gr_registry *reg, const ab_variant *v,
                     gr_scenario **sc, gr_run **run)
{
    const char *sets[2 * AB_MAX_SETS + 1];
    int n;
    ab_sets(c, v, sets, &n);
    gr_run_options opt = {.force = c->force, .threads = 1, .log = stderr};
    cli_options(&opt);
    opt.cache_dir = NULL;
    gr_diag d = {0};
    *run = NULL;
    if (gr_scenario_load(c->scenario, NULL, sets, n, sc, &d) ||
        gr_run_create(*sc, reg, &opt, run, &d)) {
        fprintf(stderr, "granite ab: %s%s: error: %s\n", v ? "variant " : "base scenario",
                v ? v->name : "", d.msg[0] ? d.msg : "unknown error");
        gr_scenario_free(*sc);
        *sc = NULL;
        return cli_exit_code(d.status ? d.status : GR_ERR_INVALID);
    }
    return EXIT_OK;
}

/* what the shared packing is made of: the scene, not the laws. A key under contact, output,
 * title or study, or in a stage after the packing, leaves it as it is; any other changes it.
 * Without a packing stage the runs start from the generators' placement, which only the
 * particles group and the dimension change. */
static int changes_packing(const ab_config *c, const gr_run *base, const char *kv)
{
    char key[512];
    snprintf(key, sizeof key, "%.*s", (int)strcspn(kv, "="), kv);
    char *dot = strchr(key, '.');
    char *rest = dot ? dot + 1 : NULL;
    if (dot)
        *dot = 0;
    if (!strcmp(key, "contact") || !strcmp(key, "output") || !strcmp(key, "title") ||
        !strcmp(key, "study"))
        return 0;
    if (c->packing_stage < 0)
        return !strcmp(key, "particles") || !strcmp(key, "dimension");
    if (strcmp(key, "stages") || !rest)
        return 1;
    rest[strcspn(rest, ".")] = 0;
    int stage = -1;
    if (rest[0] == '[')
        stage = atoi(rest + 1);
    for (int k = 0; k < c->nstages && stage < 0; k++)
        if (!strcmp(gr_run_stage_name(base, k), rest))
            stage = k;
    return stage < 0 || stage <= c->packing_stage;
}

static void classify(ab_config *c, const gr_run *base, ab_variant *v)
{
    if (c->pack_per_variant) {
        v->own_packing = 1;
        snprintf(v->why, sizeof v->why, "own packing (--pack-per-variant)");
        return;
    }
    for (int k = 0; k < v->nsets; k++)
        if (changes_packing(c, base, v->sets[k])) {
            v->own_packing = 1;
            snprintf(v->why, sizeof v->why, "own packing: `%.*s` changes what the %s "
                     "depends on", (int)strcspn(v->sets[k], "="), v->sets[k],
                     c->packing_stage >= 0 ? "packing" : "initial placement");
            return;
        }
    snprintf(v->why, sizeof v->why, c->packing_stage >= 0 ? "shared packing" :
             "shared initial placement");
}

static int same_stages(const ab_config *c, const gr_run *run, const ab_variant *v)
{
    if (gr_run_stage_count(run) != c->nstages) {
        fprintf(stderr, "granite ab: variant %s has %d stages, the base scenario %d\n", v->name,
                gr_run_stage_count(run), c->nstages);
        return EXIT_INPUT;
    }
    return EXIT_OK;
}

static void read_scene(ab_config *c, gr_run *base)
{
    gr_sim *sim = gr_run_sim(base);
    c->nstages = gr_run_stage_count(base);
    c->packing_stage = gr_run_packing_stage(base);
    snprintf(c->stage_name[0], sizeof c->stage_name[0], "%s",
             c->packing_stage >= 0 ? gr_run_stage_name(base, c->packing_stage) : "");
    snprintf(c->stage_name[1], sizeof c->stage_name[1], "%s",
             gr_run_stage_name(base, c->nstages - 1));
    c->last_duration = gr_run_stage_duration(base, c->nstages - 1);
    c->dim = gr_sim_dim(sim);
    c->nwalls = gr_sim_wall_count(sim) < AB_MAX_WALLS ? gr_sim_wall_count(sim) : AB_MAX_WALLS;
    for (int w = 0; w < c->nwalls; w++) {
        gr_wall_stats ws;
        gr_sim_wall_stats(sim, w, &ws);
        snprintf(c->wall[w], sizeof c->wall[w], "%s", ws.name ? ws.name : "?");
    }
}

/* FNV-1a of the scenario file, so a comparison is not continued over an edited scene */
static int hash_scenario(ab_config *c)
{
    FILE *f = fopen(c->scenario, "rb");
    if (!f) {
        fprintf(stderr, "granite ab: cannot read %s: %s\n", c->scenario, strerror(errno));
        return EXIT_IO;
    }
    unsigned char buf[65536];
    size_t n;
    c->scenario_hash = ab_hash(0, NULL, 0);
    while ((n = fread(buf, 1, sizeof buf, f)) > 0)
        c->scenario_hash = ab_hash(c->scenario_hash, buf, n);
    fclose(f);
    if (!realpath(c->scenario, c->scenario_abs))
        snprintf(c->scenario_abs, sizeof c->scenario_abs, "%s", c->scenario);
    return EXIT_OK;
}

static int validate(ab_config *c, gr_registry *reg)
{
    int rc = hash_scenario(c);
    gr_scenario *sc = NULL;
    gr_run *base = NULL;
    if (rc || (rc = try_build(c, reg, NULL, &sc, &base)))
        return rc;
    read_scene(c, base);
    if (c->last_duration > 0)   /* before the variants are built: they are run with it */
        snprintf(c->sample_set, sizeof c->sample_set, "output.every=%.17g",
                 c->last_duration / c->samples);
    for (int k = 0; k < c->nv && !rc; k++) {
        gr_scenario *vs = NULL;
        gr_run *vr = NULL;
        rc = try_build(c, reg, &c->v[k], &vs, &vr);
        if (!rc) {
            classify(c, base, &c->v[k]);
            rc = same_stages(c, vr, &c->v[k]);
        }
        gr_run_destroy(vr);
        gr_scenario_free(vs);
    }
    gr_run_destroy(base);
    gr_scenario_free(sc);
    return rc ? rc : ab_check_specs(c);
}

/* ---- the command ------------------------------------------------------------------------ */

static int default_jobs(int threads)
{
    long cores = sysconf(_SC_NPROCESSORS_ONLN);
    long jobs = (cores > 0 ? cores : 1) / threads;
    return jobs < 1 ? 1 : (int)jobs;
}

static int first_failure(const ab_config *c, const ab_result *res)
{
    for (int k = 0; k < c->nv * c->seeds; k++)
        if (res[k].rc)
            return res[k].rc;
    return EXIT_OK;
}

int cmd_ab(int argc, char **argv)
{
    for (int k = 1; k < argc; k++)
        if (!strcmp(argv[k], "--help") || !strcmp(argv[k], "-h")) {
            ab_usage(stdout);
            return EXIT_OK;
        }
    static ab_config c;
    memset(&c, 0, sizeof c);
    c.out_dir = "ab-out";
    c.seeds = 1;
    c.threads = 1;
    c.samples = 400;
    c.steady_from = 0.25;
    c.up = 1;
    int rc = parse_args(argc, argv, &c);
    if (rc)
        return rc;
    c.jobs = c.jobs ? c.jobs : default_jobs(c.threads);
    gr_diag d = {0};
    gr_registry *reg = NULL;
    if (gr_registry_open(NULL, &reg, &d))
        return cli_fail(&d);
    cli_report_problems(reg);
    if (c.observe && !strcmp(c.observe, "list")) {
        c.observe = NULL;
        rc = validate(&c, reg);
        if (!rc)
            ab_list_observables(&c, stdout);
        gr_registry_close(reg);
        return rc;
    }
    ab_result *res = calloc((size_t)c.nv * (size_t)c.seeds, sizeof *res);
    ab_result *packs = calloc((size_t)c.seeds, sizeof *packs);
    if (!res || !packs) {
        free(res);
        free(packs);
        gr_registry_close(reg);
        fprintf(stderr, "granite ab: out of memory\n");
        return EXIT_NOMEM;
    }
    snprintf(c.packings, sizeof c.packings, "%s/packings", c.out_dir);
    rc = validate(&c, reg);
    if (!rc && cli_mkdir_p(c.out_dir)) {
        fprintf(stderr, "granite ab: cannot create %s: %s\n", c.out_dir, strerror(errno));
        rc = EXIT_IO;
    }
    if (!rc)
        rc = ab_run_jobs(&c, reg, res, packs);
    gr_registry_close(reg);
    if (!rc)
        rc = ab_write_tables(&c, res, packs);
    if (!rc)
        rc = first_failure(&c, res);
    free(res);
    free(packs);
    return rc;
}
