/* Worker threads (OpenMP) for the pair-force pass: each worker has its own batch buffer and,
 * after the first, private force and torque arrays that are added in worker order. */
#include "internal.h"

#include <stdlib.h>
#include <string.h>
#ifdef _OPENMP
#include <omp.h>
#endif

int gr_thread_id(void)
{
#ifdef _OPENMP
    return omp_get_thread_num();
#else
    return 0;
#endif
}

/* --threads / GRANITE_THREADS, else OpenMP's default (OMP_NUM_THREADS or the cores) */
int gr_threads_default(int requested)
{
    const char *env = getenv("GRANITE_THREADS");
    int n = requested > 0 ? requested : env && atoi(env) > 0 ? atoi(env) : 0;
#ifdef _OPENMP
    if (n <= 0)
        n = omp_get_max_threads();
#else
    n = 1;
#endif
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
    return GR_OK;
}

int gr_workers_reserve(gr_sim *sim, size_t n)
{
    if (n <= sim->wcap)
        return GR_OK;
    size_t cap = n + n / 4 + 64;
    for (int w = 1; w < sim->nthreads; w++)
        for (int a = 0; a < 3; a++) {
            double *f = realloc(sim->wf[w][a], cap * sizeof(double));
            double *t = realloc(sim->wt[w][a], cap * sizeof(double));
            if (f)
                sim->wf[w][a] = f;
            if (t)
                sim->wt[w][a] = t;
            if (!f || !t)
                return GR_ERR_NOMEM;
        }
    sim->wcap = cap;
    return GR_OK;
}

void gr_workers_free(gr_sim *sim)
{
    for (int w = 1; w < GR_MAX_THREADS; w++) {
        if (sim->wbb[w]) {
            free(sim->wbb[w]->hist);
            free(sim->wbb[w]);
        }
        for (int a = 0; a < 3; a++) {
            free(sim->wf[w][a]);
            free(sim->wt[w][a]);
        }
    }
    memset(sim->wbb, 0, sizeof sim->wbb);
}
