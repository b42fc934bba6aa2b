/* Worker threads for the per-step passes: a small pthread pool whose workers spin briefly
 * and then sleep on a condition variable between jobs. (OpenMP's unbounded spinning
 * barriers were measured 10x slower than one thread when other processes share the
 * cores.) Each worker has its own batch buffer; how the pair pass shares its work and stays
 * bit-identical for a fixed thread count is in pairs.c. */
#include "engine/internal.h"

#include <pthread.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

struct gr_pool {
    pthread_t th[GR_MAX_THREADS];
    int n;                   /* workers including the caller (worker 0) */
    pthread_mutex_t m;
    pthread_cond_t go, done;
    _Atomic long gen;        /* job generation: workers wait for it to change */
    _Atomic int pending;     /* workers still running the current job */
    _Atomic int quit;
    int sleepers;            /* workers blocked on go (under m) */
    int waiting;             /* the caller is blocked on done (under m) */
    void (*fn)(void *arg, int w);
    void *arg;
};

/* Jobs follow each other within microseconds in a time step (a few per step), so both
 * sides spin briefly before they block: a futex wake-up per job cost about a tenth of a
 * two-thread run. The spin is bounded (a few tens of microseconds) so a worker on a busy
 * machine soon gives its core back; then the condition variables take over. */
#define GR_SPIN 4000

static inline void relax(void)
{
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#endif
}

typedef struct start_arg {
    gr_pool *pool;
    int w;
} start_arg;

/* wait for a generation other than seen (or quit); returns the new generation */
static long wait_job(gr_pool *pl, long seen)
{
    for (int s = 0; s < GR_SPIN; s++) {
        long g = atomic_load_explicit(&pl->gen, memory_order_acquire);
        if (g != seen || atomic_load(&pl->quit))
            return g;
        relax();
    }
    pthread_mutex_lock(&pl->m);
    pl->sleepers++;
    while (atomic_load(&pl->gen) == seen && !atomic_load(&pl->quit))
        pthread_cond_wait(&pl->go, &pl->m);
    pl->sleepers--;
    long g = atomic_load(&pl->gen);
    pthread_mutex_unlock(&pl->m);
    return g;
}

static void *worker_main(void *p)
{
    start_arg sa = *(start_arg *)p;
    free(p);
    gr_pool *pl = sa.pool;
    long seen = 0;
    for (;;) {
        seen = wait_job(pl, seen);
        if (atomic_load(&pl->quit))
            break;
        pl->fn(pl->arg, sa.w);
        if (atomic_fetch_sub_explicit(&pl->pending, 1, memory_order_acq_rel) == 1) {
            pthread_mutex_lock(&pl->m);   /* the caller may be about to block */
            if (pl->waiting)
                pthread_cond_signal(&pl->done);
            pthread_mutex_unlock(&pl->m);
        }
    }
    return NULL;
}

/* run fn(arg, w) for every worker w, the caller being worker 0; returns when all are done */
void gr_pool_run(gr_pool *pl, void (*fn)(void *, int), void *arg)
{
    pl->fn = fn;
    pl->arg = arg;
    atomic_store(&pl->pending, pl->n - 1);
    pthread_mutex_lock(&pl->m);
    atomic_fetch_add_explicit(&pl->gen, 1, memory_order_release);
    if (pl->sleepers)
        pthread_cond_broadcast(&pl->go);
    pthread_mutex_unlock(&pl->m);
    fn(arg, 0);
    for (int s = 0; s < GR_SPIN && atomic_load_explicit(&pl->pending, memory_order_acquire);
         s++)
        relax();
    if (!atomic_load_explicit(&pl->pending, memory_order_acquire))
        return;
    pthread_mutex_lock(&pl->m);
    pl->waiting = 1;
    while (atomic_load(&pl->pending) > 0)
        pthread_cond_wait(&pl->done, &pl->m);
    pl->waiting = 0;
    pthread_mutex_unlock(&pl->m);
}

static gr_pool *pool_create(int n)
{
    gr_pool *pl = calloc(1, sizeof *pl);
    if (!pl)
        return NULL;
    pthread_mutex_init(&pl->m, NULL);
    pthread_cond_init(&pl->go, NULL);
    pthread_cond_init(&pl->done, NULL);
    pl->n = 1;
    for (int w = 1; w < n; w++) {
        start_arg *sa = malloc(sizeof *sa);
        if (!sa)
            break;
        *sa = (start_arg){pl, w};
        if (pthread_create(&pl->th[w], NULL, worker_main, sa)) {
            free(sa);
            break;
        }
        pl->n++;
    }
    return pl;
}

static void pool_destroy(gr_pool *pl)
{
    if (!pl)
        return;
    pthread_mutex_lock(&pl->m);
    atomic_store(&pl->quit, 1);
    pthread_cond_broadcast(&pl->go);
    pthread_mutex_unlock(&pl->m);
    for (int w = 1; w < pl->n; w++)
        pthread_join(pl->th[w], NULL);
    pthread_mutex_destroy(&pl->m);
    pthread_cond_destroy(&pl->go);
    pthread_cond_destroy(&pl->done);
    free(pl);
}

/* the count asked for (the CLI's --threads or GRANITE_THREADS), else one thread for a scene
 * below GR_THREADS_MIN_PARTICLES (where the workers' hand-overs cost more than they share,
 * and a busy core stalls the others: docs/performance.md, "Threads by default"), else the
 * cores this process may use */
int gr_threads_default(int requested, size_t particles)
{
    int n = requested > 0 ? requested : (int)sysconf(_SC_NPROCESSORS_ONLN);
    if (requested <= 0 && particles < GR_THREADS_MIN_PARTICLES)
        n = 1;
    return n < 1 ? 1 : n > GR_MAX_THREADS ? GR_MAX_THREADS : n;
}

int gr_workers_init(gr_sim *sim)
{
    sim->wbb[0] = sim->bb;
    size_t S = sim->chain.state_size;
    for (int w = 1; w < sim->nthreads; w++) {
        gr_batch_buf *bb = calloc(1, sizeof *bb);
        if (!bb)
            return GR_ERR_NOMEM;
        bb->hist = calloc(GR_BATCH * S + 1, 1);
        if (!bb->hist) {
            free(bb);
            return GR_ERR_NOMEM;
        }
        gr_batch_bind(bb, sim->dim);
        sim->wbb[w] = bb;
    }
    if (sim->nthreads > 1) {
        sim->pool = pool_create(sim->nthreads);
        sim->job = calloc(1, gr_pair_job_size());
        if (!sim->pool || !sim->job)
            return GR_ERR_NOMEM;
        sim->nthreads = sim->pool->n;   /* as many as could be started */
    }
    return GR_OK;
}

int gr_workers_reserve(gr_sim *sim, size_t n)
{
    if (n <= sim->ws.cap || !sim->nwalls)
        return GR_OK;
    size_t cap = n + n / 4 + 64;
    /* force in the plane, torque about z in 2D: the axes the walls write */
    for (int a = 0; a < 3; a++) {
        bool need_f = a < sim->dim;
        bool need_t = sim->p.rot && (sim->dim == 3 || a == 2);
        double *f = need_f ? realloc(sim->ws.f[a], cap * sizeof(double)) : NULL;
        if (f)
            sim->ws.f[a] = f;
        double *t = need_t ? realloc(sim->ws.t[a], cap * sizeof(double)) : NULL;
        if (t)
            sim->ws.t[a] = t;
        if ((need_f && !f) || (need_t && !t))
            return GR_ERR_NOMEM;
    }
    sim->ws.cap = cap;
    sim->ws.dirty = true;   /* the grown tails are not zero */
    return GR_OK;
}

void gr_workers_free(gr_sim *sim)
{
    pool_destroy(sim->pool);
    sim->pool = NULL;
    gr_pair_job_free(sim->job);
    free(sim->job);
    sim->job = NULL;
    for (int w = 1; w < GR_MAX_THREADS; w++) {
        if (sim->wbb[w]) {
            free(sim->wbb[w]->hist);
            free(sim->wbb[w]);
        }
    }
    for (int a = 0; a < 3; a++) {
        free(sim->ws.f[a]);
        free(sim->ws.t[a]);
        sim->ws.f[a] = sim->ws.t[a] = NULL;
    }
    free(sim->ws.hit);
    sim->ws.hit = NULL;
    sim->ws.nhit = sim->ws.caphit = 0;
    memset(sim->wbb, 0, sizeof sim->wbb);
}
