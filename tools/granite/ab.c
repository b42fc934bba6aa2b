/* granite ab: run one scenario once per variant (each variant a list of --set overrides)
 * and put the observables side by side, with the differences to the first variant.
 *
 * Every variant runs through the embedding API exactly as `granite run` would (all stages,
 * their wall overrides and early ends); a per-step hook (gr_run_options.on_step) records the
 * kinetic energy history for the settle time. */
#include "cli.h"

#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#define AB_MAX_VARIANTS 16
#define AB_MAX_SETS 128
#define AB_MAX_WALLS 16
#define AB_NAME_MAX 32
#define KE_EVERY 10          /* steps between kinetic energy samples for the settle time */
#define SETTLE_FRACTION 1e-5 /* default settle threshold, of m g d per particle */
#define STD_GRAVITY 9.81

typedef struct variant {
    char name[AB_NAME_MAX];
    const char *sets[AB_MAX_SETS];
    int nsets;
} variant;

typedef struct ab_args {
    const char *scenario, *out_dir;
    const char *common[AB_MAX_SETS];   /* --set: applied to every variant */
    int ncommon;
    variant v[AB_MAX_VARIANTS];
    int nv;
    double settle_ke;                  /* J per particle; <= 0: the default */
    int up;                            /* vertical axis for the angle of repose */
    int force, quiet;
    int overwrite;                     /* --overwrite: variants replace earlier runs */
} ab_args;

/* what one run gives; NaN where a value does not exist (no settling, no pile) */
typedef struct ab_obs {
    int rc;                            /* exit code of the variant, 0 when it ran */
    char error[GR_DIAG_MSG];
    double n, time, steps, wall_s, ke, contacts, settle, repose, threshold;
    int nwalls;
    char wall_name[AB_MAX_WALLS][64];
    double wall_fn[AB_MAX_WALLS], wall_ft[AB_MAX_WALLS], wall_contacts[AB_MAX_WALLS];
} ab_obs;

/* ---- arguments ------------------------------------------------------------------------- */

static void ab_usage(FILE *f)
{
    fprintf(f,
            "usage: granite ab SCENARIO --a key=value [--a key=value]... --b key=value...\n"
            "                  [--c key=value]... [--variant NAME:key=value]... [--set k=v]...\n"
            "                  [-o DIR] [--settle-ke J] [--up x|y|z] [--force] [--overwrite]\n"
            "                  [--quiet]\n"
            "\n"
            "Runs SCENARIO once per variant and writes a side-by-side table of observables to\n"
            "stdout, DIR/ab.md and DIR/ab.csv (default DIR: ab-out); each variant's own run\n"
            "output (walls.csv, VTK) goes to DIR/NAME/; a DIR/NAME/ that holds an earlier\n"
            "run is refused (exit 2) unless --overwrite, which removes that run's files once\n"
            "the variant's scenario has passed its checks.\n"
            "\n"
            "  --NAME key=value        adds a --set override to variant NAME (any name of\n"
            "                          letters, digits and _, e.g. --a, --b, --soft); two or\n"
            "                          more variants, in order of first mention; the first\n"
            "                          is the reference of the difference columns\n"
            "  --variant NAME:key=value  the same; --variant NAME alone adds a variant that\n"
            "                          runs the scenario as it is\n"
            "  --set key=value         applied to every variant (before its own overrides)\n"
            "  --settle-ke J           settle threshold: translational kinetic energy per\n"
            "                          particle in J (default 1e-5 m g d with the mean\n"
            "                          particle mass and diameter, g = 9.81 m/s^2)\n"
            "  --up x|y|z              vertical axis of the heap (default y: the 2D scene's\n"
            "                          up, and the rough-floor's height axis in 3D)\n"
            "\n"
            "Observables: particles, simulated time, steps, wall-clock run time, final kinetic\n"
            "energy, particle-particle contacts, settle time (the time from which the\n"
            "translational kinetic energy per particle stays below the threshold to the end\n"
            "of the run, sampled every 10 steps; '-' if it ends above; translational, since\n"
            "no law resists twisting and a grain may spin in place on a heap at rest), angle\n"
            "of repose (slope of the free surface of the heap: the top of\n"
            "the highest particle in radial bins of one diameter about the median centre,\n"
            "fitted between 20%% and 80%% of the heap height; meaningful for a heap on a floor),\n"
            "and for each wall its contacts and final sums of normal and tangential force.\n"
            "\n"
            "A slot is switched off with law=none, e.g. --a contact.rolling.law=none.\n"
            "example: granite ab scenarios/pile_rolling.cfg --a contact.rolling.law=none \\\n"
            "           --b contact.rolling.mu_r=0.2 --c contact.rolling.law=c\n");
}

static int is_name(const char *s)
{
    if (!*s || strlen(s) >= AB_NAME_MAX)
        return 0;
    for (; *s; s++)
        if (!(*s == '_' || (*s >= 'a' && *s <= 'z') || (*s >= 'A' && *s <= 'Z') ||
              (*s >= '0' && *s <= '9')))
            return 0;
    return 1;
}

static variant *find_variant(ab_args *a, const char *name, size_t len)
{
    for (int k = 0; k < a->nv; k++)
        if (strlen(a->v[k].name) == len && !strncmp(a->v[k].name, name, len))
            return &a->v[k];
    if (a->nv == AB_MAX_VARIANTS) {
        fprintf(stderr, "granite ab: at most %d variants\n", AB_MAX_VARIANTS);
        return NULL;
    }
    variant *v = &a->v[a->nv++];
    snprintf(v->name, sizeof v->name, "%.*s", (int)len, name);
    return v;
}

static int add_set(variant *v, const char *kv)
{
    if (!strchr(kv, '=')) {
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

/* --variant NAME[:key=value] */
static int add_variant_spec(ab_args *a, const char *spec)
{
    const char *colon = strchr(spec, ':');
    size_t len = colon ? (size_t)(colon - spec) : strlen(spec);
    char name[AB_NAME_MAX];
    snprintf(name, sizeof name, "%.*s", (int)(len < AB_NAME_MAX ? len : 0), spec);
    if (!is_name(name)) {
        fprintf(stderr, "granite ab: --variant '%s': expected NAME or NAME:key=value\n", spec);
        return EXIT_USAGE;
    }
    variant *v = find_variant(a, spec, len);
    if (!v)
        return EXIT_USAGE;
    return colon ? add_set(v, colon + 1) : EXIT_OK;
}

static int parse_option(ab_args *a, int argc, char **argv, int *k)
{
    const char *s = argv[*k];
    const char *val = *k + 1 < argc ? argv[*k + 1] : NULL;
    int takes = !strcmp(s, "-o") || !strcmp(s, "--out") || !strcmp(s, "--set") ||
                !strcmp(s, "--settle-ke") || !strcmp(s, "--variant") || !strcmp(s, "--up") ||
                (s[0] == '-' && s[1] == '-' && is_name(s + 2));
    if (!strcmp(s, "--overwrite")) {
        a->overwrite = 1;
        return EXIT_OK;
    }
    if (!strcmp(s, "--force") || !strcmp(s, "--quiet") || !strcmp(s, "-q")) {
        *(s[2] == 'f' ? &a->force : &a->quiet) = 1;
        return EXIT_OK;
    }
    if (!takes) {
        fprintf(stderr, "granite ab: unknown option '%s' (try granite ab --help)\n", s);
        return EXIT_USAGE;
    }
    if (!val) {
        fprintf(stderr, "granite ab: %s needs a value\n", s);
        return EXIT_USAGE;
    }
    ++*k;
    if (!strcmp(s, "-o") || !strcmp(s, "--out")) {
        a->out_dir = val;
    } else if (!strcmp(s, "--set")) {
        if (a->ncommon == AB_MAX_SETS)
            return EXIT_USAGE;
        a->common[a->ncommon++] = val;
    } else if (!strcmp(s, "--settle-ke")) {
        char *end;
        a->settle_ke = strtod(val, &end);
        if (*end || !(a->settle_ke > 0)) {
            fprintf(stderr, "granite ab: --settle-ke needs a positive number (got '%s')\n", val);
            return EXIT_USAGE;
        }
    } else if (!strcmp(s, "--up")) {
        if (!val[0] || val[1] || val[0] < 'x' || val[0] > 'z') {
            fprintf(stderr, "granite ab: --up takes x, y or z (got '%s')\n", val);
            return EXIT_USAGE;
        }
        a->up = val[0] - 'x';
    } else if (!strcmp(s, "--variant")) {
        return add_variant_spec(a, val);
    } else {
        variant *v = find_variant(a, s + 2, strlen(s + 2));
        return v ? add_set(v, val) : EXIT_USAGE;
    }
    return EXIT_OK;
}

static int parse_ab_args(int argc, char **argv, ab_args *a)
{
    for (int k = 1; k < argc; k++) {
        int rc = EXIT_OK;
        if (argv[k][0] == '-' && argv[k][1])
            rc = parse_option(a, argc, argv, &k);
        else if (!a->scenario)
            a->scenario = argv[k];
        else {
            fprintf(stderr, "granite ab: one scenario only (got '%s' and '%s')\n", a->scenario,
                    argv[k]);
            rc = EXIT_USAGE;
        }
        if (rc)
            return rc;
    }
    if (!a->scenario || a->nv < 2) {
        fprintf(stderr, "granite ab: need a scenario and at least two variants (e.g. --a "
                "key=value --b key=value; try granite ab --help)\n");
        return EXIT_USAGE;
    }
    return EXIT_OK;
}

/* ---- observables ----------------------------------------------------------------------- */

/* translational kinetic energy history, sampled by the step hook */
typedef struct settle_track {
    double threshold;     /* J per particle */
    double since;         /* start of the current stretch below the threshold; NaN: above */
    long calls;
} settle_track;

static void track_sample(settle_track *st, const gr_sim *sim)
{
    size_t n = gr_sim_count(sim);
    double ke = n ? gr_observe_translational_ke(sim) / (double)n : 0.0;
    if (ke >= st->threshold)
        st->since = NAN;
    else if (isnan(st->since))
        st->since = gr_sim_time(sim);
}

static void on_step(const gr_sim *sim, void *user)
{
    settle_track *st = user;
    if (++st->calls % KE_EVERY == 0)
        track_sample(st, sim);
}

static double default_threshold(const gr_sim *sim)
{
    return SETTLE_FRACTION * gr_observe_settle_scale(sim, STD_GRAVITY);
}

static void collect(const gr_sim *sim, const settle_track *st, int up, ab_obs *o)
{
    o->n = (double)gr_sim_count(sim);
    o->time = gr_sim_time(sim);
    o->steps = (double)gr_sim_steps(sim);
    o->ke = gr_sim_kinetic_energy(sim);
    o->contacts = (double)gr_sim_contact_count(sim);
    o->settle = st->since;
    o->threshold = st->threshold;
    o->repose = gr_observe_repose_angle(sim, up);
    o->nwalls = gr_sim_wall_count(sim);
    if (o->nwalls > AB_MAX_WALLS)
        o->nwalls = AB_MAX_WALLS;
    for (int w = 0; w < o->nwalls; w++) {
        gr_wall_stats ws;
        gr_sim_wall_stats(sim, w, &ws);
        snprintf(o->wall_name[w], sizeof o->wall_name[w], "%s", ws.name ? ws.name : "?");
        o->wall_fn[w] = ws.fn;
        o->wall_ft[w] = ws.ft;
        o->wall_contacts[w] = ws.contacts;
    }
}

/* ---- running --------------------------------------------------------------------------- */

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int fail_into(ab_obs *o, const gr_diag *d)
{
    snprintf(o->error, sizeof o->error, "%s", d->msg[0] ? d->msg : "unknown error");
    o->rc = cli_exit_code(d->status ? d->status : GR_ERR_INVALID);
    return o->rc;
}

static int run_variant(const ab_args *a, const variant *v, gr_registry *reg, ab_obs *o)
{
    o->n = o->time = o->steps = o->wall_s = o->ke = o->contacts = NAN;
    o->settle = o->repose = o->threshold = NAN;
    const char *sets[2 * AB_MAX_SETS];
    int n = 0;
    for (int k = 0; k < a->ncommon; k++)
        sets[n++] = a->common[k];
    for (int k = 0; k < v->nsets; k++)
        sets[n++] = v->sets[k];
    char dir[4096];
    snprintf(dir, sizeof dir, "%s/%s", a->out_dir, v->name);
    settle_track st = {.since = NAN};
    gr_run_options opt = {.out_dir = dir, .force = a->force, .on_step = on_step, .user = &st,
                          .progress = a->quiet ? 0 : isatty(2) ? 2 : 0};
    cli_options(&opt);
    gr_diag d = {0};
    gr_scenario *sc = NULL;
    gr_run *run = NULL;
    if (gr_scenario_load(a->scenario, NULL, sets, n, &sc, &d) ||
        gr_run_create(sc, reg, &opt, &run, &d)) {
        gr_scenario_free(sc);
        return fail_into(o, &d);
    }
    if (a->overwrite && cli_outdir_clear(dir)) {   /* the variant passed: its old run goes */
        gr_run_destroy(run);
        gr_scenario_free(sc);
        snprintf(o->error, sizeof o->error, "cannot remove the earlier run in %.900s", dir);
        return o->rc = EXIT_IO;
    }
    gr_sim *sim = gr_run_sim(run);
    st.threshold = a->settle_ke > 0 ? a->settle_ke : default_threshold(sim);
    track_sample(&st, sim);
    double t0 = now();
    int rc = gr_run_execute(run, &d);
    o->wall_s = now() - t0;
    track_sample(&st, sim);
    if (rc) {   /* the state of a failed run is not an observable: time and size only */
        fail_into(o, &d);
        o->n = (double)gr_sim_count(sim);
        o->time = gr_sim_time(sim);
        o->steps = (double)gr_sim_steps(sim);
    } else {
        collect(sim, &st, a->up, o);
    }
    gr_run_destroy(run);
    gr_scenario_free(sc);
    return o->rc;
}

/* ---- the table ------------------------------------------------------------------------- */

typedef struct row {
    char label[96];
    const char *unit;
    double val[AB_MAX_VARIANTS];
} row;

#define MAX_ROWS (9 + 3 * AB_MAX_WALLS)

static void set_row(row *r, const char *label, const char *unit, const ab_obs *o, int nv,
                    size_t offset)
{
    snprintf(r->label, sizeof r->label, "%s", label);
    r->unit = unit;
    for (int k = 0; k < nv; k++)
        r->val[k] = *(const double *)((const char *)&o[k] + offset);
}

/* the value of wall `name` in each variant (walls are matched by name) */
static void wall_row(row *r, const char *label, const char *unit, const ab_obs *o, int nv,
                     const char *name, int which)
{
    snprintf(r->label, sizeof r->label, "wall %s %s", name, label);
    r->unit = unit;
    for (int k = 0; k < nv; k++) {
        r->val[k] = NAN;
        for (int w = 0; w < o[k].nwalls; w++)
            if (!strcmp(o[k].wall_name[w], name))
                r->val[k] = which == 0 ? o[k].wall_contacts[w]
                            : which == 1 ? o[k].wall_fn[w] : o[k].wall_ft[w];
    }
}

static int build_rows(const ab_obs *o, int nv, row *rows)
{
    int n = 0;
    set_row(&rows[n++], "particles", "1", o, nv, offsetof(ab_obs, n));
    set_row(&rows[n++], "simulated time", "s", o, nv, offsetof(ab_obs, time));
    set_row(&rows[n++], "steps", "1", o, nv, offsetof(ab_obs, steps));
    set_row(&rows[n++], "wall-clock run time", "s", o, nv, offsetof(ab_obs, wall_s));
    set_row(&rows[n++], "final kinetic energy", "J", o, nv, offsetof(ab_obs, ke));
    set_row(&rows[n++], "particle contacts", "1", o, nv, offsetof(ab_obs, contacts));
    set_row(&rows[n++], "settle threshold (translational KE per particle)", "J", o, nv,
            offsetof(ab_obs, threshold));
    set_row(&rows[n++], "settle time", "s", o, nv, offsetof(ab_obs, settle));
    set_row(&rows[n++], "angle of repose", "deg", o, nv, offsetof(ab_obs, repose));
    int ref = 0;   /* walls of the first variant that ran */
    while (ref < nv - 1 && o[ref].nwalls == 0)
        ref++;
    for (int w = 0; w < o[ref].nwalls; w++) {
        wall_row(&rows[n++], "contacts", "1", o, nv, o[ref].wall_name[w], 0);
        wall_row(&rows[n++], "normal force sum", "N", o, nv, o[ref].wall_name[w], 1);
        wall_row(&rows[n++], "tangential force sum", "N", o, nv, o[ref].wall_name[w], 2);
    }
    return n;
}

static void fmt_val(char *buf, size_t n, double x)
{
    if (isnan(x))
        snprintf(buf, n, "-");
    else
        snprintf(buf, n, "%.6g", x);
}

static void fmt_diff(char *buf, size_t n, double x, double ref)
{
    if (isnan(x) || isnan(ref))
        snprintf(buf, n, "-");
    else if (ref != 0)
        snprintf(buf, n, "%+.4g (%+.3g%%)", x - ref, 100.0 * (x - ref) / fabs(ref));
    else
        snprintf(buf, n, "%+.4g", x - ref);
}

static void write_md(FILE *f, const ab_args *a, const ab_obs *o, const row *rows, int nrows)
{
    fprintf(f, "# granite ab: %s\n\n", a->scenario);
    for (int k = 0; k < a->ncommon; k++)
        fprintf(f, "all variants: `%s`\n", a->common[k]);
    for (int k = 0; k < a->nv; k++) {
        fprintf(f, "- **%s**:", a->v[k].name);
        for (int s = 0; s < a->v[k].nsets; s++)
            fprintf(f, " `%s`", a->v[k].sets[s]);
        if (!a->v[k].nsets)
            fprintf(f, " (scenario as is)");
        if (o[k].rc)
            fprintf(f, " — **failed** (exit %d): %s", o[k].rc, o[k].error);
        fprintf(f, "\n");
    }
    fprintf(f, "\n| observable | unit |");
    for (int k = 0; k < a->nv; k++)
        fprintf(f, " %s |", a->v[k].name);
    for (int k = 1; k < a->nv; k++)
        fprintf(f, " %s - %s |", a->v[k].name, a->v[0].name);
    fprintf(f, "\n|---|---|");
    for (int k = 0; k < 2 * a->nv - 1; k++)
        fprintf(f, "---:|");
    fprintf(f, "\n");
    for (int r = 0; r < nrows; r++) {
        char buf[64];
        fprintf(f, "| %s | %s |", rows[r].label, rows[r].unit);
        for (int k = 0; k < a->nv; k++) {
            fmt_val(buf, sizeof buf, rows[r].val[k]);
            fprintf(f, " %s |", buf);
        }
        for (int k = 1; k < a->nv; k++) {
            fmt_diff(buf, sizeof buf, rows[r].val[k], rows[r].val[0]);
            fprintf(f, " %s |", buf);
        }
        fprintf(f, "\n");
    }
}

static void csv_num(FILE *f, double x)
{
    if (isnan(x))
        fprintf(f, ",");
    else
        fprintf(f, ",%.9g", x);
}

static void write_csv(FILE *f, const ab_args *a, const row *rows, int nrows)
{
    fprintf(f, "observable,unit");
    for (int k = 0; k < a->nv; k++)
        fprintf(f, ",%s", a->v[k].name);
    for (int k = 1; k < a->nv; k++)
        fprintf(f, ",%s-%s", a->v[k].name, a->v[0].name);
    for (int k = 1; k < a->nv; k++)
        fprintf(f, ",%s/%s-1", a->v[k].name, a->v[0].name);
    fprintf(f, "\n");
    for (int r = 0; r < nrows; r++) {
        const double *v = rows[r].val;
        fprintf(f, "\"%s\",%s", rows[r].label, rows[r].unit);   /* a wall name may hold a comma */
        for (int k = 0; k < a->nv; k++)
            csv_num(f, v[k]);
        for (int k = 1; k < a->nv; k++)
            csv_num(f, v[k] - v[0]);
        for (int k = 1; k < a->nv; k++)
            csv_num(f, v[0] != 0 ? (v[k] - v[0]) / fabs(v[0]) : NAN);
        fprintf(f, "\n");
    }
}

static int mkdir_p(const char *dir)
{
    char buf[4096];
    snprintf(buf, sizeof buf, "%s", dir);
    for (char *p = buf + 1; *p; p++)
        if (*p == '/') {
            *p = 0;
            mkdir(buf, 0777);
            *p = '/';
        }
    return mkdir(buf, 0777) == 0 || errno == EEXIST ? 0 : -1;
}

static int write_tables(const ab_args *a, const ab_obs *o)
{
    static row rows[MAX_ROWS];
    int nrows = build_rows(o, a->nv, rows);
    write_md(stdout, a, o, rows, nrows);
    if (mkdir_p(a->out_dir)) {
        fprintf(stderr, "granite ab: cannot create %s: %s\n", a->out_dir, strerror(errno));
        return EXIT_IO;
    }
    char path[4200];
    const char *names[2] = {"ab.md", "ab.csv"};
    for (int k = 0; k < 2; k++) {
        snprintf(path, sizeof path, "%s/%s", a->out_dir, names[k]);
        FILE *f = fopen(path, "w");
        if (!f) {
            fprintf(stderr, "granite ab: cannot write %s: %s\n", path, strerror(errno));
            return EXIT_IO;
        }
        if (k == 0)
            write_md(f, a, o, rows, nrows);
        else
            write_csv(f, a, rows, nrows);
        if (fclose(f)) {
            fprintf(stderr, "granite ab: error writing %s\n", path);
            return EXIT_IO;
        }
    }
    return EXIT_OK;
}

int cmd_ab(int argc, char **argv)
{
    for (int k = 1; k < argc; k++)
        if (!strcmp(argv[k], "--help") || !strcmp(argv[k], "-h")) {
            ab_usage(stdout);
            return EXIT_OK;
        }
    static ab_args a;
    static ab_obs o[AB_MAX_VARIANTS];
    memset(&a, 0, sizeof a);
    memset(o, 0, sizeof o);
    a.out_dir = "ab-out";
    a.up = 1;
    int rc = parse_ab_args(argc, argv, &a);
    if (rc)
        return rc;
    for (int k = 0; k < a.nv; k++) {   /* every variant's folder, before any runs */
        char dir[4096];
        snprintf(dir, sizeof dir, "%s/%s", a.out_dir, a.v[k].name);
        if ((rc = cli_outdir_check("ab", dir, a.overwrite)))
            return rc;
    }
    gr_diag d = {0};
    gr_registry *reg = NULL;
    if (gr_registry_open(NULL, &reg, &d))
        return cli_fail(&d);
    int first_fail = EXIT_OK;
    for (int k = 0; k < a.nv; k++) {
        if (!a.quiet)
            fprintf(stderr, "granite ab: variant %s (%d of %d)\n", a.v[k].name, k + 1, a.nv);
        rc = run_variant(&a, &a.v[k], reg, &o[k]);
        if (rc) {
            fprintf(stderr, "granite ab: variant %s: error: %s\n", a.v[k].name, o[k].error);
            first_fail = first_fail ? first_fail : rc;
        } else if (!a.quiet) {
            fprintf(stderr, "granite ab: variant %s: t = %g s in %.2f s\n", a.v[k].name,
                    o[k].time, o[k].wall_s);
        }
    }
    gr_registry_close(reg);
    rc = write_tables(&a, o);
    return first_fail ? first_fail : rc;
}
