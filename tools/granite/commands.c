/* The subcommands run, check and plugins. */
#include "cli.h"
#include "belt_vortex.h"

#include <errno.h>
#include <limits.h>
#include <stdbool.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#define MAX_SETS 256

/* the studies a scenario may name */
static const gr_study *const studies[] = {&gr_belt_vortex_study};

/* What the library leaves to its caller, read here: the thread count (--threads, else
 * GRANITE_THREADS), the packing cache's folder (GRANITE_CACHE_DIR, else ~/.cache/granite;
 * GRANITE_NO_CACHE packs again and saves afresh), the studies, the wall diagnosis switch. */
void cli_options(gr_run_options *opt)
{
    static char cache[4096];
    const char *threads = getenv("GRANITE_THREADS");
    if (opt->threads <= 0 && threads && atoi(threads) > 0)
        opt->threads = atoi(threads);
    const char *dir = getenv("GRANITE_CACHE_DIR"), *home = getenv("HOME");
    if (dir && *dir)
        snprintf(cache, sizeof cache, "%s", dir);
    else
        snprintf(cache, sizeof cache, "%s/.cache/granite", home && *home ? home : "/tmp");
    opt->cache_dir = cache;
    opt->cache_refresh = getenv("GRANITE_NO_CACHE") != NULL;
    opt->studies = studies;
    opt->nstudies = (int)(sizeof studies / sizeof studies[0]);
    opt->wall_full_scan = getenv("GRANITE_WALL_FULL_SCAN") != NULL;
}

/* what a registry could not use: one warning each, so a broken file is seen, not fatal */
void cli_report_problems(const gr_registry *reg)
{
    for (size_t k = 0; k < gr_registry_problem_count(reg); k++)
        fprintf(stderr, "granite: warning: skipped %s\n", gr_registry_problem(reg, k));
}

int cli_exit_code(int status)
{
    switch (status) {
    case GR_OK: return EXIT_OK;
    case GR_ERR_INVALID: return EXIT_INPUT;
    case GR_ERR_IO: return EXIT_IO;
    case GR_ERR_PLUGIN: return EXIT_PLUGIN;
    case GR_ERR_NUMERIC: return EXIT_NUMERIC;
    case GR_ERR_NOMEM: return EXIT_NOMEM;
    case GR_ERR_INTERRUPTED: return EXIT_INTERRUPTED;
    default: return EXIT_INPUT;
    }
}

int cli_fail(const gr_diag *d)
{
    fprintf(stderr, "granite: error: %s\n", d->msg[0] ? d->msg : "unknown error");
    return cli_exit_code(d->status ? d->status : GR_ERR_INVALID);
}

typedef struct run_args {
    const char *scenario;
    const char *sets[MAX_SETS];
    int nsets;
    const char *out_dir;
    const char *resume;     /* --resume DIR */
    int force, quiet, threads;
    int accept_changes;     /* --accept-changes (with --resume) */
    int overwrite;          /* --overwrite: a new run replaces the one in its folder */
    uint64_t run_id;        /* from DIR/run.args on --resume; 0: none recorded */
    int finished;           /* DIR/run.args says the run finished */
} run_args;

/* the options that take a value, and what the value is, for "needs a value" */
static const char *value_words(const char *opt)
{
    static const char *const words[][2] = {
        {"--set", "key.path=value"}, {"-s", "key.path=value"}, {"-o", "an output folder"},
        {"--out", "an output folder"}, {"--preset", "fast, stiff or paper"},
        {"--threads", "a number of threads"}, {"--resume", "a run folder"}};
    for (size_t k = 0; k < sizeof words / sizeof *words; k++)
        if (!strcmp(opt, words[k][0]))
            return words[k][1];
    return NULL;
}

/* The stiffness presets set the particles' E, and the step follows from it. The belt-vortex
 * scenario files are the stiff one, E = 1 GPa: the cheapest measured whose CD/AB interval
 * lies inside the paper's band on every seed (docs/accuracy.md, "Stiffer presets"); fast,
 * E = 10 MPa, runs a tenth of its steps with CD/AB 25 % low, paper is the paper's 10 GPa. */
const char *cli_preset_set(const char *name)
{
    static const char *const presets[][2] = {{"fast", "materials.[0].E=1.0e7"},
                                             {"stiff", "materials.[0].E=1.0e9"},
                                             {"paper", "materials.[0].E=1.0e10"}};
    for (size_t k = 0; k < sizeof presets / sizeof *presets; k++)
        if (!strcmp(name, presets[k][0]))
            return presets[k][1];
    return NULL;
}

static int parse_run_args(int argc, char **argv, run_args *a, const char *cmd)
{
    for (int k = 1; k < argc; k++) {
        const char *s = argv[k];
        bool takes = value_words(s) && (strcmp(s, "--resume") || !strcmp(cmd, "run"));
        if (takes && k + 1 >= argc) {   /* known, but its value is missing */
            fprintf(stderr, "granite %s: option '%s' needs a value (%s)\n", cmd, s,
                    value_words(s));
            return EXIT_USAGE;
        }
        if (!strcmp(s, "--set") || !strcmp(s, "-s")) {
            if (a->nsets == MAX_SETS) {
                fprintf(stderr, "granite %s: at most %d --set options\n", cmd, MAX_SETS);
                return EXIT_USAGE;
            }
            a->sets[a->nsets++] = argv[++k];
        } else if (!strncmp(s, "--set=", 6)) {
            if (a->nsets < MAX_SETS)
                a->sets[a->nsets++] = s + 6;
        } else if (!strcmp(s, "-o") || !strcmp(s, "--out")) {
            a->out_dir = argv[++k];
        } else if (!strcmp(s, "--preset")) {
            const char *name = argv[++k], *e = cli_preset_set(name);
            if (!e) {
                fprintf(stderr, "granite %s: unknown preset '%s' (known: fast, stiff, paper)\n",
                        cmd, name);
                return EXIT_USAGE;
            }
            if (a->nsets < MAX_SETS)
                a->sets[a->nsets++] = e;
        } else if (!strcmp(s, "--threads")) {
            char *end;
            long n = strtol(argv[++k], &end, 10);
            if (*end || n < 1 || n > 1024) {
                fprintf(stderr, "granite %s: --threads needs a number from 1 to 1024 (got "
                        "'%s')\n", cmd, argv[k]);
                return EXIT_USAGE;
            }
            a->threads = (int)n;
        } else if (!strcmp(s, "--resume") && !strcmp(cmd, "run")) {
            a->resume = argv[++k];
        } else if (!strcmp(s, "--force")) {
            a->force = 1;
        } else if (!strcmp(s, "--accept-changes") && !strcmp(cmd, "run")) {
            a->accept_changes = 1;
        } else if (!strcmp(s, "--overwrite") && !strcmp(cmd, "run")) {
            a->overwrite = 1;
        } else if (!strcmp(s, "--quiet") || !strcmp(s, "-q")) {
            a->quiet = 1;
        } else if (s[0] == '-' && s[1]) {
            fprintf(stderr, "granite %s: unknown option '%s' (try granite %s --help)\n", cmd, s,
                    cmd);
            return EXIT_USAGE;
        } else if (!a->scenario) {
            a->scenario = s;
        } else {
            fprintf(stderr, "granite %s: one scenario only (got '%s' and '%s')\n", cmd,
                    a->scenario, s);
            return EXIT_USAGE;
        }
    }
    return EXIT_OK;
}

static int wants_help(int argc, char **argv)
{
    for (int k = 1; k < argc; k++)
        if (!strcmp(argv[k], "--help") || !strcmp(argv[k], "-h"))
            return 1;
    return 0;
}

/* load scenario and plugins and build the run; prints the error itself */
static int open_run(const run_args *a, const gr_run_options *opt, gr_registry **reg,
                    gr_scenario **sc, gr_run **run)
{
    gr_diag d = {0};
    const char *path = a->scenario ? a->scenario : "<embedded default scenario>";
    const char *text = a->scenario ? NULL : gr_default_scenario;
    if (gr_registry_open(NULL, reg, &d))
        return cli_fail(&d);
    cli_report_problems(*reg);
    if (gr_scenario_load(path, text, a->sets, a->nsets, sc, &d))
        return cli_fail(&d);
    if (gr_run_create(*sc, *reg, opt, run, &d) || gr_run_validate(*run, &d))
        return cli_fail(&d);
    return EXIT_OK;
}

static void close_run(gr_registry *reg, gr_scenario *sc, gr_run *run)
{
    gr_run_destroy(run);
    gr_scenario_free(sc);
    gr_registry_close(reg);
}

/* ---- checkpoints: DIR/run.args keeps what --resume DIR needs to rebuild the scene ----- */

#define RUN_ARGS "run.args"

/* a whole small file (malloc'd, NUL-terminated), or NULL with errno set */
static char *t_slurp(const char *path)
{
    FILE *f = fopen(path, "r");
    if (!f)
        return NULL;
    char *text = NULL;
    size_t len = 0;
    FILE *m = open_memstream(&text, &len);
    int c;
    while (m && (c = fgetc(f)) != EOF)
        fputc(c, m);
    fclose(f);
    if (m)
        fclose(m);
    return text;
}

/* the keys of gr_run_identity's lines, which run.args keeps after the run's own */
static bool identity_key(const char *line)
{
    static const char *const keys[] = {"id ", "scenario_hash ", "granite ", "seed ", "plugin "};
    for (size_t k = 0; k < sizeof keys / sizeof *keys; k++)
        if (!strncmp(line, keys[k], strlen(keys[k])))
            return true;
    return false;
}

/* text into DIR/run.args through a temporary file and a rename: never half a file */
static int write_run_args(const char *dir, const char *text)
{
    char path[4096], tmp[4200];
    snprintf(path, sizeof path, "%s/" RUN_ARGS, dir);
    snprintf(tmp, sizeof tmp, "%s.tmp", path);
    FILE *f = cli_mkdir_p(dir) ? NULL : fopen(tmp, "w");
    if (!f || fputs(text, f) < 0 || fclose(f) || rename(tmp, path)) {
        fprintf(stderr, "granite: error: cannot write %s: %s\n", path, strerror(errno));
        return EXIT_IO;
    }
    return EXIT_OK;
}

/* one "key value" line each: scenario (absolute path, "-" for the embedded default), set,
 * threads, force, then the run's identity (gr_run_identity: id, scenario hash, seeds,
 * granite and plugin versions), which --resume compares with the checkpoint's */
static int save_run_args(const run_args *a, const gr_run *run)
{
    char abs[PATH_MAX], *text = NULL;
    size_t len = 0;
    FILE *f = open_memstream(&text, &len);
    if (!f)
        return EXIT_NOMEM;
    fprintf(f, "# what granite run --resume %s rebuilds the scene from\n", a->out_dir);
    fprintf(f, "scenario %s\n", !a->scenario ? "-" : realpath(a->scenario, abs) ? abs
                                                 : a->scenario);
    for (int k = 0; k < a->nsets; k++)
        fprintf(f, "set %s\n", a->sets[k]);
    if (a->threads)
        fprintf(f, "threads %d\n", a->threads);
    if (a->force)
        fprintf(f, "force 1\n");
    fprintf(f, "# the run's identity, compared with the checkpoint's on --resume\n%s",
            gr_run_identity(run));
    fclose(f);
    int rc = write_run_args(a->out_dir, text);
    free(text);
    return rc;
}

/* run.args with the identity of the resumed run (its scenario as it is now) and a line
 * saying what --accept-changes let through, and when; or "finished" appended */
static int update_run_args(const run_args *a, const gr_run *run, const char *extra)
{
    char path[4096], *old, *text = NULL;
    size_t len = 0;
    snprintf(path, sizeof path, "%s/" RUN_ARGS, a->out_dir);
    if (!(old = t_slurp(path)))
        return EXIT_IO;
    FILE *f = open_memstream(&text, &len);
    if (!f) {
        free(old);
        return EXIT_NOMEM;
    }
    for (char *save = NULL, *line = strtok_r(old, "\n", &save); line;
         line = strtok_r(NULL, "\n", &save))
        if (!identity_key(line) && strncmp(line, "# the run's identity", 20))
            fprintf(f, "%s\n", line);
    fprintf(f, "%s", extra);
    fprintf(f, "# the run's identity, compared with the checkpoint's on --resume\n%s",
            gr_run_identity(run));
    fclose(f);
    free(old);
    int rc = write_run_args(a->out_dir, text);
    free(text);
    return rc;
}

/* fills a from DIR/run.args; the strings live in *keep (free it after the run) */
static int load_run_args(run_args *a, char **keep)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/" RUN_ARGS, a->resume);
    char *text = t_slurp(path);
    if (!text) {
        fprintf(stderr, "granite run: cannot resume from %s: %s: %s (not an output folder of "
                "granite run?)\n", a->resume, path, strerror(errno));
        return EXIT_IO;
    }
    *keep = text;
    int cli_threads = a->threads, have_scenario = 0;
    for (char *save = NULL, *line = strtok_r(text, "\n", &save); line;
         line = strtok_r(NULL, "\n", &save)) {
        if (line[0] == '#' || !line[0])
            continue;
        char *val = strchr(line, ' ');
        if (!val) {
            fprintf(stderr, "granite run: %s: bad line '%s'\n", path, line);
            return EXIT_INPUT;
        }
        *val++ = 0;
        if (!strcmp(line, "scenario")) {
            a->scenario = strcmp(val, "-") ? val : NULL;
            have_scenario = 1;
        } else if (!strcmp(line, "set") && a->nsets < MAX_SETS) {
            a->sets[a->nsets++] = val;
        } else if (!strcmp(line, "threads")) {
            a->threads = cli_threads ? cli_threads : atoi(val);
        } else if (!strcmp(line, "force")) {
            a->force = 1;
        } else if (!strcmp(line, "id")) {
            a->run_id = strtoull(val, NULL, 16);
        } else if (!strcmp(line, "finished")) {
            a->finished = 1;
        } else if (strcmp(line, "accepted") && strcmp(line, "scenario_hash") &&
                   strcmp(line, "granite") && strcmp(line, "seed") && strcmp(line, "plugin")) {
            fprintf(stderr, "granite run: %s: unknown key '%s'\n", path, line);
            return EXIT_INPUT;
        }
    }
    if (!have_scenario) {
        fprintf(stderr, "granite run: %s names no scenario\n", path);
        return EXIT_INPUT;
    }
    return EXIT_OK;
}

/* SIGINT/SIGTERM: the run finishes its step, saves a checkpoint and stops (exit 130/143);
 * a second signal stops at once */
static volatile sig_atomic_t stop_signal;

static void on_signal(int sig)
{
    if (stop_signal) {
        signal(sig, SIG_DFL);
        raise(sig);
        return;
    }
    stop_signal = sig;
}

static void catch_signals(void)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
}

/* why the run has the threads it has, for the startup line */
static const char *threads_reason(const run_args *a, const gr_sim *sim)
{
    static char why[160];
    const char *env = getenv("GRANITE_THREADS");
    if (a->threads > 0)
        return "--threads";
    if (env && atoi(env) > 0)
        return "GRANITE_THREADS";
    if (gr_sim_count(sim) < GR_THREADS_MIN_PARTICLES)
        snprintf(why, sizeof why, "one below %d particles; --threads N for more",
                 GR_THREADS_MIN_PARTICLES);
    else
        snprintf(why, sizeof why, "the cores, from %d particles on", GR_THREADS_MIN_PARTICLES);
    return why;
}

static int run_sim(gr_run *run, const run_args *a)
{
    gr_diag d = {0};
    gr_sim *sim = gr_run_sim(run);
    if (a->resume) {
        char path[4096];
        snprintf(path, sizeof path, "%s/checkpoint.ckpt", a->resume);
        if (gr_run_resume(run, path, &d))
            return cli_fail(&d);
        const char *changes = gr_run_accepted_changes(run);
        if (changes) {   /* recorded before the run goes on, with the new identity */
            char *line = NULL;
            size_t n = 0;
            FILE *f = open_memstream(&line, &n);
            time_t now = time(NULL);
            char when[64];
            strftime(when, sizeof when, "%Y-%m-%dT%H:%M:%S", localtime(&now));
            if (f) {
                fprintf(f, "accepted %s at t = %g s: %s\n", when, gr_sim_time(sim), changes);
                fclose(f);
            }
            int rc = line ? update_run_args(a, run, line) : EXIT_NOMEM;
            free(line);
            if (rc)
                return rc;
        }
    }
    if (!a->quiet)
        fprintf(stderr, "granite: %zu particles, dt = %g s, %d thread%s (%s), output in %s/\n",
                gr_sim_count(sim), gr_sim_dt(sim), gr_sim_threads(sim),
                gr_sim_threads(sim) == 1 ? "" : "s", threads_reason(a, sim), a->out_dir);
    if (gr_run_execute(run, &d)) {
        int rc = cli_fail(&d);
        return rc == EXIT_INTERRUPTED && stop_signal == SIGTERM ? EXIT_TERMINATED : rc;
    }
    if (!a->finished) {   /* what granite compare looks for: a run made to its end */
        char line[200];
        snprintf(line, sizeof line, "finished t = %g s, %ld steps\n", gr_sim_time(sim),
                 gr_sim_steps(sim));
        int rc = update_run_args(a, run, line);
        if (rc)
            return rc;
    }
    if (!a->quiet) {
        fprintf(stderr, "granite: done: t = %g s, %ld steps, results in %s/\n",
                gr_sim_time(sim), gr_sim_steps(sim), a->out_dir);
        double wall, cpu, ps;
        gr_run_loop_time(run, &wall, &cpu, &ps);
        if (ps > 0 && wall > 0)
            fprintf(stderr, "granite: stepping took %.3f s (%.3f s CPU): %.3g particle-steps/s, "
                    "%.1f ns CPU per particle-step\n", wall, cpu, ps / wall, 1e9 * cpu / ps);
        long builds, checks;
        gr_sim_neighbour_stats(sim, &builds, &checks);
        fprintf(stderr, "granite: neighbour list built %ld times; positions compared with it "
                "on %ld steps\n", builds, checks);
        long refreshes, near, listed;
        gr_sim_near_stats(sim, &refreshes, &near, &listed);
        if (refreshes > 0)
            fprintf(stderr, "granite: near pairs refreshed %ld times (%ld of %ld listed pairs "
                    "at the last)\n", refreshes, near, listed);
    }
    return EXIT_OK;
}

int cmd_run(int argc, char **argv)
{
    if (wants_help(argc, argv)) {
        printf("usage: granite run [SCENARIO] [--set key=value]... [-o DIR]\n"
               "                   [--preset fast|stiff|paper] [--threads N] [--force] [--overwrite]\n"
               "                   [--quiet]\n"
               "       granite run --resume DIR [--threads N] [--quiet]\n\n"
               "Runs every stage of SCENARIO (default: the embedded belt-vortex scene) and\n"
               "writes results into DIR (default: ./out) as the run goes: walls.csv (wall\n"
               "forces and stresses; walls.json says what its columns are), particles_*.vtp,\n"
               "contacts_*.vtp and their .pvd, walls.vtp and open_in_paraview.py (ParaView).\n"
               "--set overrides any scenario value, e.g. --set contact.rolling.mu_r=0.2 or\n"
               "--set walls.AB.speed=0.1. --force runs a time step far above the critical\n"
               "one. --preset sets the particles' stiffness: stiff E = 1 GPa (the belt-vortex\n"
               "scenario files' own), fast E = 10 MPa (a tenth of the steps, CD/AB 25 %% low),\n"
               "paper E = 10 GPa (the paper's; three times the steps of stiff).\n"
               "--threads N sets the worker threads\n"
               "(default GRANITE_THREADS, else one thread below %d particles and all cores\n"
               "from there; results are bit-identical for a fixed count). A stage with\n"
               "cache = true reuses its settled state from\n"
               "GRANITE_CACHE_DIR (default ~/.cache/granite) while the scene is unchanged;\n"
               "GRANITE_NO_CACHE=1 recomputes. Progress goes to stderr: a live line on a terminal, a line every 10 s\n"
               "otherwise, none with --quiet.\n\n"
               "A folder that holds an earlier run's files is refused (exit 2), so two runs\n"
               "never mix; --overwrite removes that run's files (frames, walls.csv, report,\n"
               "figures, tracks, checkpoint) once the new scenario has passed its checks.\n\n"
               "Checkpoints: DIR/checkpoint.ckpt is rewritten (atomically) every\n"
               "output.checkpoint_every seconds of simulated time (default a tenth of each\n"
               "stage; 0: only at the end and on a signal). SIGINT (Ctrl-C) or SIGTERM finish\n"
               "the step, save a checkpoint and exit with 130 or 143. --resume DIR continues\n"
               "from DIR/checkpoint.ckpt with the scenario and --set values saved in\n"
               "DIR/run.args, appending to walls.csv and continuing the frame numbering; with\n"
               "the same thread count the result is bit-identical to an uninterrupted run.\n"
               "A numerical guard that stops the run (exit 6) keeps the last good checkpoint.\n",
               GR_THREADS_MIN_PARTICLES);
        return EXIT_OK;
    }
    run_args a = {.out_dir = "out"};
    int rc = parse_run_args(argc, argv, &a, "run");
    if (rc)
        return rc;
    char *keep = NULL;
    if (a.accept_changes && !a.resume) {
        fprintf(stderr, "granite run: --accept-changes goes with --resume DIR\n");
        return EXIT_USAGE;
    }
    if (a.overwrite && a.resume) {
        fprintf(stderr, "granite run: --overwrite starts a new run; --resume DIR continues the "
                "one in DIR\n");
        return EXIT_USAGE;
    }
    if (!a.resume && (rc = cli_outdir_check("run", a.out_dir, a.overwrite)))
        return rc;   /* before anything is built or written */
    if (a.resume) {
        if (a.scenario || a.nsets || a.force) {
            fprintf(stderr, "granite run: --resume DIR takes the scenario, --set and --force "
                    "of the run it continues from DIR/" RUN_ARGS "; give none of them\n");
            return EXIT_USAGE;
        }
        a.out_dir = a.resume;
        if ((rc = load_run_args(&a, &keep))) {
            free(keep);
            return rc;
        }
    }
    gr_run_options opt = {.out_dir = a.out_dir, .force = a.force, .threads = a.threads,
                          .progress = a.quiet ? 0 : isatty(2) ? 2 : 1, .stop = &stop_signal,
                          .run_id = a.run_id, .accept_changes = a.accept_changes};
    cli_options(&opt);
    gr_registry *reg = NULL;
    gr_scenario *sc = NULL;
    gr_run *run = NULL;
    rc = open_run(&a, &opt, &reg, &sc, &run);
    if (!rc && !a.resume && a.overwrite)   /* the scenario passed: the old run can go */
        rc = cli_outdir_clear(a.out_dir);
    if (!rc && !a.resume)
        rc = save_run_args(&a, run);
    if (!rc) {
        catch_signals();
        rc = run_sim(run, &a);
    }
    close_run(reg, sc, run);
    free(keep);
    return rc;
}

int cmd_check(int argc, char **argv)
{
    if (wants_help(argc, argv)) {
        printf("usage: granite check SCENARIO [--set key=value]...\n\n"
               "Validates SCENARIO, creates its particles and plugins without running, and\n"
               "prints the resolved plugin chain (file and version of each plugin), the\n"
               "fields the run allocates and the passes it will run.\n");
        return EXIT_OK;
    }
    run_args a = {0};
    int rc = parse_run_args(argc, argv, &a, "check");
    if (rc)
        return rc;
    gr_run_options opt = {.force = a.force};
    cli_options(&opt);
    opt.cache_dir = NULL;   /* check builds the run and looks, nothing more */
    gr_registry *reg = NULL;
    gr_scenario *sc = NULL;
    gr_run *run = NULL;
    rc = open_run(&a, &opt, &reg, &sc, &run);
    if (!rc) {
        gr_run_describe(run, stdout);
        for (size_t k = 0; k < gr_registry_count(reg); k++) {   /* the precedence, shown */
            const char *file, *hidden = gr_registry_shadows(reg, k);
            const gr_plugin *p = gr_registry_plugin(reg, k, &file);
            if (hidden)
                printf("shadowing  %s '%s' from %s hides %s\n", gr_kind_name(p->kind),
                       p->name, file, hidden);
        }
        printf("ok\n");
    }
    close_run(reg, sc, run);
    return rc;
}

static const char *type_name(gr_param_type t)
{
    static const char *n[] = {"number", "integer", "bool", "string", "vector"};
    return (unsigned)t < 5 ? n[t] : "?";
}

static int by_kind_name(const void *a, const void *b)
{
    const gr_plugin *x = *(const gr_plugin *const *)a, *y = *(const gr_plugin *const *)b;
    return x->kind != y->kind ? (int)x->kind - (int)y->kind : strcmp(x->name, y->name);
}

/* " kind name, kind name...)" to stderr, sorted (the search path's order is the file
 * system's), of one kind when have_kind */
static void list_known(const gr_registry *reg, int have_kind, gr_kind kind)
{
    size_t n = 0, cap = gr_registry_count(reg);
    const gr_plugin **all = malloc((cap + 1) * sizeof *all);
    for (size_t k = 0; all && k < cap; k++) {
        const gr_plugin *p = gr_registry_plugin(reg, k, NULL);
        if (!have_kind || p->kind == kind)
            all[n++] = p;
    }
    if (all)
        qsort(all, n, sizeof *all, by_kind_name);
    for (size_t k = 0; k < n; k++)
        fprintf(stderr, "%s %s %s", k ? "," : "", gr_kind_name(all[k]->kind), all[k]->name);
    fprintf(stderr, "%s)\n", n ? "" : " none");
    free(all);
}

static void show_plugin(const gr_plugin *p, const char *file, const char *shadows)
{
    printf("%s plugin '%s' %s\n  %s\n  file: %s\n", gr_kind_name(p->kind), p->name,
           p->version, p->summary, file);
    if (shadows)
        printf("  shadows: %s (first on the search path wins)\n", shadows);
    printf("  ABI %u.%u, history %zu bytes per contact", p->abi_major, p->abi_minor,
           p->state_size);
    if (gr_plugin_state_bytes(p, 2) != p->state_size)
        printf(" (%zu in 2D)", gr_plugin_state_bytes(p, 2));
    printf("\n");
    printf("parameters:\n");
    for (int k = 0; p->params && p->params[k].name; k++) {
        const gr_param_spec *s = &p->params[k];
        printf("  %-14s %-7s [%s]", s->name, type_name(s->type), s->unit ? s->unit : "");
        char range[96];
        if (gr_param_flags(p, s) & GR_PARAM_REQUIRED)
            printf("  required");
        else if (s->type == GR_PARAM_STRING)
            printf("  default \"%s\"", s->def_str ? s->def_str : "");
        else if (s->type == GR_PARAM_BOOL)
            printf("  default %s", s->def ? "true" : "false");
        else if (s->type != GR_PARAM_VECTOR)
            printf("  default %g", s->def);
        if (s->type != GR_PARAM_BOOL && s->type != GR_PARAM_STRING &&
            strcmp(gr_param_range_text(p, s, range, sizeof range), "any"))
            printf("  range %s", range);
        printf("\n      %s\n", s->doc ? s->doc : "");
    }
}

int cmd_compare(int argc, char **argv)
{
    if (argc != 3 || !strcmp(argv[1], "--help")) {
        FILE *f = argc == 2 && !strcmp(argv[1], "--help") ? stdout : stderr;
        fprintf(f, "usage: granite compare DIR_A DIR_B\n\nCompares two run folders of the "
                "belt-vortex study (walls.csv,\ntracks.csv) and writes DIR_B/compare.md: mean "
                "wall stresses and trajectory\nstatistics side by side.\n");
        return f == stdout ? EXIT_OK : EXIT_USAGE;
    }
    return bv_compare(argv[1], argv[2]);
}

int cmd_plugins(int argc, char **argv)
{
    if (wants_help(argc, argv)) {
        printf("usage: granite plugins [--kind normal|damping|tangential|rolling|boundary] "
               "[NAME]\n\nLists the plugins found on the search path (build tree or install\n"
               "prefix, GRANITE_PLUGIN_PATH, LTDL_LIBRARY_PATH); with NAME shows its\n"
               "parameters with units, defaults, ranges and docs.\n");
        return EXIT_OK;
    }
    int have_kind = 0;
    gr_kind kind = GR_KIND_NORMAL;
    const char *name = NULL;
    for (int k = 1; k < argc; k++) {
        if (!strcmp(argv[k], "--kind") && k + 1 < argc) {
            if (gr_kind_parse(argv[++k], &kind)) {
                fprintf(stderr, "granite plugins: unknown kind '%s' (known: normal, damping, "
                        "tangential, rolling, boundary)\n", argv[k]);
                return EXIT_USAGE;
            }
            have_kind = 1;
        } else if (argv[k][0] == '-') {
            fprintf(stderr, "granite plugins: unknown option '%s'\n", argv[k]);
            return EXIT_USAGE;
        } else {
            name = argv[k];
        }
    }
    gr_diag d = {0};
    gr_registry *reg;
    if (gr_registry_open(NULL, &reg, &d))
        return cli_fail(&d);
    cli_report_problems(reg);
    /* the list's columns as wide as their longest entry: versions come as the plugins
     * give them ("1.0", "1.0.0", "2024.1"), so they are aligned, not rewritten */
    int wname = 4, wver = 7, found = 0;
    for (size_t k = 0; k < gr_registry_count(reg); k++) {
        const gr_plugin *p = gr_registry_plugin(reg, k, NULL);
        if ((have_kind && p->kind != kind) || (name && strcmp(p->name, name)))
            continue;
        wname = (int)strlen(p->name) > wname ? (int)strlen(p->name) : wname;
        wver = (int)strlen(p->version) > wver ? (int)strlen(p->version) : wver;
    }
    for (size_t k = 0; k < gr_registry_count(reg); k++) {
        const char *file;
        const gr_plugin *p = gr_registry_plugin(reg, k, &file);
        if ((have_kind && p->kind != kind) || (name && strcmp(p->name, name)))
            continue;
        if (!name && !found)
            printf("%-10s %-*s %-*s %s\n", "kind", wname, "name", wver, "version", "summary");
        found++;
        const char *shadows = gr_registry_shadows(reg, k);
        if (name)
            show_plugin(p, file, shadows);
        else
            printf("%-10s %-*s %-*s %s%s%s%s\n", gr_kind_name(p->kind), wname, p->name, wver,
                   p->version, p->summary, shadows ? " (shadows " : "", shadows ? shadows : "",
                   shadows ? ")" : "");
    }
    if (name && !found) {   /* say what there is (of that kind, with --kind) */
        fprintf(stderr, "granite plugins: no %s%splugin named '%s' (known:",
                have_kind ? gr_kind_name(kind) : "", have_kind ? " " : "", name);
        list_known(reg, have_kind, kind);
        gr_registry_close(reg);
        return EXIT_INPUT;
    }
    gr_registry_close(reg);
    return EXIT_OK;
}
