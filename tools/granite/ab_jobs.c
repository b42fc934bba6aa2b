/* granite ab: the jobs of a comparison and the processes that run them.
 *
 * A job is a packing (replicate k of the base scenario up to the end of its packing stage)
 * or a run (variant v on replicate k), which waits for packing k when it starts from the
 * shared one. Each job runs in a forked worker that writes one result file atomically; the
 * parent only schedules, shows one progress line and reads the files. A result file names
 * the job's key (a hash of everything the job depends on), so running the same command
 * again skips every job whose file is complete and current: a killed comparison continues
 * where it stopped, and a larger --seeds adds replicates to the ones there. */
#include "ab.h"

#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>
#ifdef __linux__
#include <sys/prctl.h>
#endif

enum { TODO, RUNNING, DONE, FAILED };

/* in every key: raised when what a job computes changes, so older results are run again */
#define AB_RESULTS_VERSION "ab-results 1"

typedef struct job {
    int pack;                    /* a packing, else a run */
    int variant, seed, dep;      /* dep: the packing job a run waits for, -1 none */
    int state, kept;             /* kept: done before this invocation */
    pid_t pid;
    double t0;
    uint64_t key;
    char path[4200];
} job;

typedef struct sched {
    const ab_config *c;
    gr_registry *reg;
    ab_result *res, *packs;
    job *jobs;
    int n, running;
    double t_start, last_line, spent[2];   /* spent: seconds of finished jobs, runs / packings */
    int finished[2], total[2], failed;
    int tty;
} sched;

uint64_t ab_hash(uint64_t h, const void *p, size_t n)
{
    const unsigned char *c = p;
    if (!p)
        return 1469598103934665603ull;
    for (size_t k = 0; k < n; k++)
        h = (h ^ c[k]) * 1099511628211ull;
    return h;
}

static uint64_t hash_str(uint64_t h, const char *s)
{
    return ab_hash(h, s, strlen(s) + 1);
}

/* what the packing of replicate `seed` is made of */
static uint64_t packing_key(const ab_config *c, int seed)
{
    char buf[256];
    uint64_t h = hash_str(ab_hash(0, NULL, 0), "packing " GRANITE_VERSION AB_RESULTS_VERSION);
    h = ab_hash(h, &c->scenario_hash, sizeof c->scenario_hash);
    for (int k = 0; k < c->ncommon; k++)
        h = hash_str(h, c->common[k]);
    snprintf(buf, sizeof buf, "%s seed %d threads %d force %d", c->sample_set, seed, c->threads,
             c->force);
    return hash_str(h, buf);
}

/* what a run's result depends on: its packing's key or its own sets, and the measurement */
static uint64_t run_key(const ab_config *c, int v, int seed)
{
    char buf[512];
    uint64_t h = hash_str(packing_key(c, seed), "run");
    h = hash_str(h, c->v[v].own_packing ? "own packing" : "shared packing");
    for (int k = 0; k < c->v[v].nsets; k++)
        h = hash_str(h, c->v[v].sets[k]);
    for (int k = 0; k < c->nspecs; k++)
        h = hash_str(h, c->specs[k]);
    snprintf(buf, sizeof buf, "steady %.17g settle %.17g up %d", c->steady_from, c->settle_ke,
             c->up);
    return hash_str(h, buf);
}

static int make_dirs(const ab_config *c)
{
    char dir[4200];
    snprintf(dir, sizeof dir, "%s/packings", c->out_dir);
    int bad = cli_mkdir_p(dir);
    for (int v = 0; v < c->nv; v++) {
        snprintf(dir, sizeof dir, "%s/runs/%s", c->out_dir, c->v[v].name);
        bad |= cli_mkdir_p(dir);
    }
    if (bad)
        fprintf(stderr, "granite ab: cannot create %s: %s\n", dir, strerror(errno));
    return bad ? EXIT_IO : EXIT_OK;
}

static int any_shared(const ab_config *c)
{
    int shared = 0;
    for (int v = 0; v < c->nv; v++)
        shared |= !c->v[v].own_packing;
    return shared && c->packing_stage >= 0;
}

/* seed-major, so complete pairs come early: packing k, then every variant on k */
static int plan(sched *s)
{
    const ab_config *c = s->c;
    s->jobs = calloc((size_t)c->seeds * (size_t)(c->nv + 1), sizeof *s->jobs);
    if (!s->jobs)
        return EXIT_NOMEM;
    int packs = any_shared(c);
    for (int k = 0; k < c->seeds; k++) {
        int dep = -1;
        if (packs) {
            job *j = &s->jobs[dep = s->n++];
            *j = (job){.pack = 1, .seed = k, .dep = -1, .key = packing_key(c, k)};
            snprintf(j->path, sizeof j->path, "%s/packings/seed-%d.done", c->out_dir, k);
        }
        for (int v = 0; v < c->nv; v++) {
            job *j = &s->jobs[s->n++];
            *j = (job){.variant = v, .seed = k, .key = run_key(c, v, k),
                       .dep = c->v[v].own_packing ? -1 : dep};
            snprintf(j->path, sizeof j->path, "%s/runs/%s/seed-%d.result", c->out_dir,
                     c->v[v].name, k);
        }
    }
    return EXIT_OK;
}

static ab_result *result_of(const sched *s, const job *j)
{
    return j->pack ? &s->packs[j->seed] : &s->res[j->variant * s->c->seeds + j->seed];
}

/* a job whose result file is complete, current and successful is not run again */
static void mark_kept(sched *s)
{
    for (int k = 0; k < s->n; k++) {
        job *j = &s->jobs[k];
        ab_result *r = result_of(s, j);
        s->total[j->pack]++;
        if (!ab_read_result(j->path, j->key, r) && r->rc == 0) {
            j->state = DONE;
            j->kept = 1;
            s->finished[j->pack]++;
        }
    }
}

/* ---- the progress line ---------------------------------------------------------------- */

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void hms(char *buf, size_t n, double s)
{
    long t = (long)(s + 0.5);
    snprintf(buf, n, "%02ld:%02ld:%02ld", t / 3600, t / 60 % 60, t % 60);
}

/* what is left, at the mean cost of the jobs finished so far, spread over the workers */
static void eta(const sched *s, char *buf, size_t n)
{
    double left = 0;
    int known = 1;
    for (int kind = 0; kind < 2; kind++) {
        int done_here = 0;
        for (int k = 0; k < s->n; k++)
            done_here += s->jobs[k].pack == kind && s->jobs[k].state == DONE && !s->jobs[k].kept;
        int todo = s->total[kind] - s->finished[kind];
        if (todo > 0 && !done_here)
            known = 0;
        else if (todo > 0)
            left += todo * s->spent[kind] / done_here;
    }
    if (!known) {
        snprintf(buf, n, "time left not known yet");
        return;
    }
    char t[32];
    hms(t, sizeof t, left / s->c->jobs);
    snprintf(buf, n, "about %s left", t);
}

static void progress(sched *s, int final)
{
    double t = now();
    if (s->c->quiet || (!final && t - s->last_line < (s->tty ? 0.5 : 10.0)))
        return;
    s->last_line = t;
    char el[32], left[64], packs[64] = "";
    hms(el, sizeof el, t - s->t_start);
    eta(s, left, sizeof left);
    if (s->total[1])
        snprintf(packs, sizeof packs, ", packings %d/%d", s->finished[1], s->total[1]);
    fprintf(stderr, "%sgranite ab: runs %d/%d%s, %d running, %d failed; %s elapsed, %s%s",
            s->tty ? "\r" : "", s->finished[0], s->total[0], packs, s->running, s->failed, el,
            final ? "done" : left, s->tty && !final ? "   " : "\n");
    fflush(stderr);
}

/* ---- workers --------------------------------------------------------------------------- */

static volatile sig_atomic_t stop_signal;

static void on_signal(int sig)
{
    stop_signal = sig;
}

static void catch_signals(int on)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on ? on_signal : SIG_DFL;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
}

static void worker(const sched *s, const job *j)
{
    catch_signals(0);
#ifdef __linux__
    prctl(PR_SET_PDEATHSIG, SIGTERM);   /* a killed comparison takes its runs with it */
#endif
    int rc = j->pack ? ab_job_pack(s->c, s->reg, j->seed, j->path, j->key)
                     : ab_job_run(s->c, s->reg, j->variant, j->seed, j->path, j->key);
    _exit(rc & 0xff);
}

static int start(sched *s, job *j)
{
    fflush(NULL);   /* nothing buffered is written twice */
    pid_t pid = fork();
    if (pid < 0) {
        fprintf(stderr, "granite ab: cannot start a worker: %s\n", strerror(errno));
        return EXIT_IO;
    }
    if (pid == 0)
        worker(s, j);
    j->pid = pid;
    j->state = RUNNING;
    j->t0 = now();
    s->running++;
    return EXIT_OK;
}

static void fail_job(sched *s, job *j, int rc, const char *fmt, int arg)
{
    j->state = FAILED;
    s->failed++;
    ab_result *r = result_of(s, j);
    r->rc = rc;
    snprintf(r->error, sizeof r->error, fmt, arg);
}

/* a run whose packing failed fails with it */
static int ready(sched *s, job *j)
{
    if (j->state != TODO)
        return 0;
    if (j->dep >= 0 && s->jobs[j->dep].state == FAILED) {
        fail_job(s, j, EXIT_INPUT, "the packing of seed %d failed (see DIR/packings/"
                 "seed-N.log)", j->seed);
        return 0;
    }
    return j->dep < 0 || s->jobs[j->dep].state == DONE;
}

static void finished(sched *s, job *j, int status)
{
    s->running--;
    ab_result *r = result_of(s, j);
    int read = ab_read_result(j->path, j->key, r);
    if (read && WIFSIGNALED(status))
        fail_job(s, j, EXIT_NUMERIC, "the worker was killed by signal %d", WTERMSIG(status));
    else if (read)
        fail_job(s, j, EXIT_IO, "the worker wrote no result (exit %d)", WEXITSTATUS(status));
    else if (r->rc) {
        j->state = FAILED;
        s->failed++;
        if (!s->c->quiet || j->pack)
            fprintf(stderr, "%sgranite ab: %s%s seed %d: error: %s\n", s->tty ? "\n" : "",
                    j->pack ? "packing" : "variant ", j->pack ? "" : s->c->v[j->variant].name,
                    j->seed, r->error);
    } else {
        j->state = DONE;
        s->finished[j->pack]++;
        s->spent[j->pack] += now() - j->t0;
    }
}

static job *by_pid(sched *s, pid_t pid)
{
    for (int k = 0; k < s->n; k++)
        if (s->jobs[k].state == RUNNING && s->jobs[k].pid == pid)
            return &s->jobs[k];
    return NULL;
}

/* waits for one worker (a short nap when none has finished, for the progress line) */
static void reap(sched *s)
{
    int status;
    pid_t pid = waitpid(-1, &status, WNOHANG);
    job *j = pid > 0 ? by_pid(s, pid) : NULL;
    if (j) {
        finished(s, j, status);
        return;
    }
    struct timespec nap = {0, 100 * 1000 * 1000};
    nanosleep(&nap, NULL);
}

static int interrupted(sched *s)
{
    for (int k = 0; k < s->n; k++)
        if (s->jobs[k].state == RUNNING)
            kill(s->jobs[k].pid, SIGTERM);
    while (s->running > 0) {
        int status;
        pid_t pid = waitpid(-1, &status, 0);
        job *j = pid > 0 ? by_pid(s, pid) : NULL;
        if (!j && pid < 0)
            break;
        if (j) {
            j->state = TODO;
            s->running--;
        }
    }
    fprintf(stderr, "%sgranite ab: interrupted; %d of %d runs are kept in %s: the same "
            "command continues from there\n", s->tty ? "\n" : "", s->finished[0], s->total[0],
            s->c->out_dir);
    return stop_signal == SIGTERM ? EXIT_TERMINATED : EXIT_INTERRUPTED;
}

static int schedule(sched *s)
{
    for (;;) {
        if (stop_signal)
            return interrupted(s);
        int waiting = 0;
        for (int k = 0; k < s->n; k++) {
            job *j = &s->jobs[k];
            if (s->running < s->c->jobs && ready(s, j)) {
                int rc = start(s, j);
                if (rc)
                    return rc;
            }
            waiting |= j->state == TODO;
        }
        if (!s->running && !waiting)
            return EXIT_OK;
        reap(s);
        progress(s, 0);
    }
}

int ab_run_jobs(const ab_config *c, gr_registry *reg, ab_result *res, ab_result *packs)
{
    sched s = {.c = c, .reg = reg, .res = res, .packs = packs, .t_start = now(), .tty = isatty(2)};
    int rc = make_dirs(c);
    if (!rc)
        rc = plan(&s);
    if (rc) {
        free(s.jobs);
        return rc;
    }
    mark_kept(&s);
    if (!c->quiet && s.finished[0] + s.finished[1]) {
        char packs[64] = "";
        if (s.total[1])
            snprintf(packs, sizeof packs, " and %d of %d packings", s.finished[1], s.total[1]);
        fprintf(stderr, "granite ab: %s: %d of %d runs%s are there already\n", c->out_dir,
                s.finished[0], s.total[0], packs);
    }
    stop_signal = 0;
    catch_signals(1);
    rc = schedule(&s);
    catch_signals(0);
    if (!rc)
        progress(&s, 1);
    free(s.jobs);
    return rc;
}
