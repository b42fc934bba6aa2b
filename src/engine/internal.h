/* Structures of the engine. Only src/engine/ includes this; the layers above use
 * engine/sim.h and the public API. */
#ifndef GR_ENGINE_INTERNAL_H
#define GR_ENGINE_INTERNAL_H

#include "engine/sim.h"

#include <stdbool.h>
#include <stdio.h>
#include <string.h>

/* the hot batch loops compiled for AVX-512, AVX2 and the baseline, picked at load time;
 * the same as <granite/plugin_util.h>'s, which the engine does not include */
#ifndef GR_SIMD_CLONES
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__ELF__) && \
    !defined(__AVX2__) && !defined(GR_NO_SIMD_CLONES)
#define GR_SIMD_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define GR_SIMD_CLONES
#endif
#endif

#define GR_BATCH 256

/* c = a x b */
static inline void gr_cross(double c[3], const double a[3], const double b[3])
{
    c[0] = a[1] * b[2] - a[2] * b[1];
    c[1] = a[2] * b[0] - a[0] * b[2];
    c[2] = a[0] * b[1] - a[1] * b[0];
}

/* ---- particles (structure of arrays) --------------------------------------------------- */
typedef struct gr_particles {
    size_t n, cap;
    int dim;
    bool rot;                  /* spin integrated (some law needs omega) */
    double *x[3], *v[3], *f[3];
    double *w[3], *t[3];       /* only axis 2 in 2D; NULL without rotation */
    double *r, *m, *inv_m, *inv_i;
    int32_t *id, *mat, *layer;
    double *x0[3];             /* position at the last neighbour build */
} gr_particles;
int gr_particles_init(gr_particles *p, int dim, bool rot, size_t cap);
int gr_particles_reserve(gr_particles *p, size_t cap);
int gr_particles_shrink(gr_particles *p);
int gr_particles_add(gr_particles *p, const double *x, double r, double density, int mat,
                     int layer);
void gr_particles_remove_if(gr_particles *p, const unsigned char *kill);
void gr_particles_free(gr_particles *p);
int gr_particles_permute(gr_particles *p, const int32_t *order);

/* ---- neighbour list (CSR, j > i, history per pair) ----------------------------------- */
typedef struct gr_neigh {
    size_t *start;             /* n + 1 */
    int32_t *j;
    int32_t *row;              /* each pair's row i: the pair scan walks pairs, not rows */
    unsigned char *hist;       /* state_size bytes per pair */
    unsigned char *touch;      /* 1 while the pair is in contact (history live) */
    size_t npairs, cap_pairs;
    size_t nrows;
    double skin;
    size_t builds;
    size_t sorts;
    /* The pairs closer than 'margin' (gap between surfaces) when last refreshed: the only
     * ones that can touch until some particle has moved margin / 2 since (step.c keeps the
     * bound). The pair scan walks these, not the whole list (a pair's i, j and list index
     * k); ascending in k, so contacts come in the list's order. */
    int32_t *near_i, *near_j, *near_k;
    size_t nnear, cap_near;
    bool near_ok;              /* refreshed for this list and numbering */
    size_t near_refreshes;
} gr_neigh;
int gr_neigh_build(gr_neigh *nb, const gr_particles *p, size_t state_size, gr_diag *d);
int gr_neigh_compact(gr_neigh *nb, const unsigned char *kill, size_t n_old, size_t state_size,
                     gr_diag *d);
int gr_neigh_sort(gr_neigh *nb, gr_particles *p, size_t state_size, gr_diag *d);
/* true when the list does not fit the particles (none yet, another count); whether they
 * have moved too far is tested by the step's first pass (src/engine/step.c, advance_job) */
bool gr_neigh_stale(const gr_neigh *nb, const gr_particles *p);
int gr_neigh_near(gr_neigh *nb, const gr_particles *p, double margin, size_t state_size,
                  gr_diag *d);
size_t gr_neigh_near_first(const gr_neigh *nb, size_t k);
void gr_neigh_free(gr_neigh *nb);

/* ---- walls ---------------------------------------------------------------------------- */
typedef struct gr_wall {
    char *name;
    gr_slot slot;              /* the boundary plugin */
    const gr_boundary_ops *ops;
    gr_chain chain;
    bool own_chain;
    int mat;
    /* history of the particle-wall contacts, keyed by (particle id, elem) */
    uint64_t *keys;
    unsigned char *hist;
    size_t nkeys, capkeys;
    /* the list before, kept to be filled next step (no allocation a step): room for
     * spare_cap contacts of spare_S bytes of history */
    uint64_t *spare_keys;
    unsigned char *spare_hist;
    size_t spare_cap, spare_S;
    gr_wall_stats stats;
    double floor_level;
    long escaped;              /* particles deleted after escaping through it, whole run */
    /* a fixed boundary (ops->fixed) is asked only about its candidates: the particles
     * within a skin of it at the neighbour build numbered cand_build (src/engine/walls.c) */
    bool full_scan;            /* gr_sim_tuning.wall_full_scan: never candidates */
    bool has_mnormal;          /* the boundary gives its mean normal (measure_normal) */
    double mnormal[3];
    bool cand_ok;
    size_t cand_build;
    int32_t *cand;
    size_t ncand;
    double *cx[3], *cr;        /* the candidates' positions and radii, gathered each step */
} gr_wall;

/* ---- pair forces recorded for an output (contacts.c) ---------------------------------- */
/* One worker's touching pairs of a force pass, by particle id (a reorder between the pass
 * and the reader does not stale them), with the normal force and the tangential force's
 * magnitude. Filled only while recording is on: the pass then costs one test a batch. */
typedef struct gr_pair_rec {
    int32_t *id_i, *id_j;
    double *fn, *ft;
    size_t n, cap;
} gr_pair_rec;

/* ---- the simulation ------------------------------------------------------------------- */
typedef struct gr_batch_buf {
    gr_contact_batch b;
    int32_t i[GR_BATCH], j[GR_BATCH], mi[GR_BATCH], mj[GR_BATCH];
    double nrm[3][GR_BATCH], delta[GR_BATCH], vn[GR_BATCH], vt[3][GR_BATCH], wr[3][GR_BATCH];
    double reff[GR_BATCH], meff[GR_BATCH], ieff[GR_BATCH];
    double fn[GR_BATCH], kn[GR_BATCH], ft[3][GR_BATCH], mr[3][GR_BATCH];
    double arm_i[GR_BATCH], arm_j[GR_BATCH];
    unsigned char *hist;       /* GR_BATCH * state_size */
    unsigned char *home[GR_BATCH];   /* where each contact's history lives */
    int wall;                  /* -1 for particle pairs */
    double cp[3][GR_BATCH];    /* wall contact point, for heights and torques */
    double tan_[3][GR_BATCH];
    int32_t zi[GR_BATCH], zj[GR_BATCH];   /* GR_NEED_CONTACTS */
    gr_pair_rec *rec;          /* where the pair pass records its forces; NULL: it does not */
} gr_batch_buf;

typedef struct gr_pool gr_pool;

/* the numerical guards (guards.c), checked every 'every' steps */
typedef struct gr_guards {
    long every;
    double max_overlap;        /* of the smaller radius */
    double max_travel;         /* |v| dt of the radius */
    double max_ke_jump;        /* 0 off */
    bool now;                  /* this step's force pass checks every batch */
    bool have;                 /* ke/pe hold the last check's energies */
    double ke, pe, floor;
    long step;                 /* the last clean check */
} gr_guards;

/* the parallel pass's wall sums (pairs.c): the walls' forces and torques go here while the
 * chunks write the particle arrays, and the reduction adds them; dirty: a failed pass may
 * have left them nonzero. hit: the particles they touched; all: the list overflowed */
typedef struct gr_wall_sums {
    double *f[3], *t[3];
    size_t cap;
    bool dirty;
    int32_t *hit;
    size_t nhit, caphit;
    bool all;
} gr_wall_sums;

struct gr_sim {
    FILE *log;
    int dim;
    gr_material mats[GR_MAX_MATERIALS];
    int nmats;
    double gravity[3];
    bool has_gravity;
    gr_particles p;
    gr_chain chain;
    gr_neigh nb;
    gr_wall *walls;
    int nwalls;
    /* batches: bb is worker 0's (and the walls'); wbb[w] each worker's */
    gr_batch_buf *bb;
    int nthreads;
    gr_batch_buf *wbb[GR_MAX_THREADS];
    gr_wall_sums ws;
    gr_pool *pool;             /* NULL with one thread */
    struct par_job *job;       /* the pool's job record (pairs.c) */
    double dt, time;
    long step;
    int integrator;            /* 0 velocity Verlet, 1 symplectic Euler */
    size_t ncontacts;
    bool measure_walls;
    double moment_point[3];
    double floor_level;
    bool forces_valid;         /* f and t belong to the current state */
    double drift_bound;        /* no particle moved more since the last build (step.c) */
    double near_bound;         /* ... since the near pairs' refresh (nb.near_*) */
    double near_margin;        /* their gap, metres; 0: the scan walks the whole list */
    long near_step;            /* the step of their last refresh */
    size_t near_off;           /* builds + 1 of a list they were given up for; 0: none */
    int near_short;            /* refreshes in a row that came soon after the last */
    long skin_checks;          /* steps that compared the positions with the reference */
    /* tunnelling: every check_every steps (0 never) particles outside a wall stop the run,
     * or with escape_delete are removed */
    long check_every;
    bool escape_delete;
    gr_guards guard;
    /* GR_NEED_CONTACTS: per particle, its neighbour-list pairs plus two per wall, an upper
     * bound on its contacts until the next build (deg_build: the build it belongs to) */
    int32_t *deg;
    size_t degcap, deg_build;
    bool deg_ok;
    /* left pending by gr_contact_forces(defer): the parallel reduction, a kick by pend_h */
    bool pend_reduce, pend_kick;
    double pend_h;
    /* pair forces for outputs (contacts.c): recorded by the force passes while rec_on, one
     * record a worker; rec_pass is the pass they belong to (force_pass counts every pass),
     * pairs the merged list gr_sim_pair_forces gave for pairs_pass */
    bool rec_on;
    gr_pair_rec rec[GR_MAX_THREADS];
    unsigned long force_pass, rec_pass, pairs_pass;
    gr_pair_force *pairs;
    size_t npairs_out, cap_pairs_out;
};

int gr_sim_compute_forces(gr_sim *sim, gr_diag *d);
/* some chain (the pairs' or a wall's) needs the contact bounds (GR_NEED_CONTACTS, pairs.c) */
bool gr_sim_needs_bounds(const gr_sim *sim);
/* Contact history moves a word at a time (chain.c, walls.c): state sizes are multiples of 8
 * bytes, and a call to memcpy per contact cost more than the copy. */
static inline void gr_copy_words(unsigned char *dst, const unsigned char *src, size_t S)
{
    for (size_t w = 0; w < S; w += 8)
        memcpy(dst + w, src + w, 8);
}
/* contacts.c: a force pass opens the workers' records (when recording) and closes them */
void gr_pair_rec_open(gr_sim *sim);
void gr_pair_rec_close(gr_sim *sim, int rc);
int gr_pair_rec_add(gr_pair_rec *r, const gr_sim *sim, const gr_batch_buf *bb, size_t n);
void gr_pair_rec_free(gr_sim *sim);
/* the particles changed wholesale (removal, a loaded state, a stage's wall parameters):
 * fixed walls find their candidates again before the next contacts, and the workers'
 * chunks and wall sums are set up again (pairs.c) */
void gr_sim_layout_changed(gr_sim *sim);
int gr_sim_remove(gr_sim *sim, const unsigned char *kill, gr_diag *d);
void gr_wall_candidates_free(gr_wall *w);
void gr_walls_free(gr_sim *sim);
int gr_walls_compute(gr_sim *sim, gr_diag *d);
/* the same, adding the particles' forces and torques to f and t instead of the particle
 * arrays (the parallel pass keeps them apart until its reduction) */
int gr_walls_compute_into(gr_sim *sim, double *const f[3], double *const t[3], gr_diag *d);
int gr_walls_escapes(gr_sim *sim, long step, gr_diag *d);
void gr_batch_bind(gr_batch_buf *bb, int dim);
/* Pair and wall forces for the current positions, then the closing half kick by kick_h (0:
 * none). With defer, what remains once the pairs are done (the parallel pass's reduction,
 * the kick) is left pending for the next step's first pass to do slice by slice, while the
 * slice is in cache; gr_sim_settle() does it for anything else that reads the state. */
int gr_contact_forces(gr_sim *sim, double kick_h, bool defer, gr_diag *d);
void gr_finish_slice(gr_sim *sim, size_t lo, size_t hi);   /* the pending work of a slice */
void gr_reduce_slice(gr_sim *sim, size_t lo, size_t hi);   /* its pending reduction alone */
void gr_kick_slice(gr_particles *p, int dim, double h, size_t lo, size_t hi);
/* worker w's slice [lo, hi) of n particles among nw, for the per-particle passes */
void gr_slice_of(size_t n, int w, int nw, size_t *lo, size_t *hi);
bool gr_first_pass_range(const gr_sim *sim, int w, int nw, size_t *it, size_t *lo, size_t *hi);
int gr_batch_run(gr_sim *sim, gr_batch_buf *bb, const gr_chain *ch, size_t n, gr_diag *d);
/* the contact bounds of GR_NEED_CONTACTS for the current neighbour list (pairs.c), with
 * each wall's share added by walls.c */
int gr_contact_bounds(gr_sim *sim, gr_diag *d);
int gr_walls_add_bounds(gr_sim *sim, int32_t *deg, gr_diag *d);
/* a wall's mean normal from its boundary (ABI 1.2 measure_normal), when it has one */
void gr_wall_measure_normal(gr_wall *w);
/* history of the n batch entries between bb->hist and where each lives (bb->home) */
void gr_hist_gather(gr_batch_buf *bb, size_t n, size_t S);
void gr_hist_scatter(const gr_batch_buf *bb, size_t n, size_t S);
void gr_pool_run(gr_pool *pl, void (*fn)(void *, int), void *arg);
size_t gr_pair_job_size(void);
void gr_pair_job_free(struct par_job *j);
int gr_threads_default(int requested, size_t particles);
int gr_workers_init(gr_sim *sim);
int gr_workers_reserve(gr_sim *sim, size_t n);
void gr_workers_free(gr_sim *sim);
/* guards.c */
int gr_guard_inputs(const gr_sim *sim, const gr_batch_buf *bb, size_t n, gr_diag *d);
int gr_guard_outputs(const gr_sim *sim, const gr_batch_buf *bb, const gr_slot *sl, int slot,
                     size_t n, gr_diag *d);
int gr_guard_state(gr_sim *sim, bool full, gr_diag *d);
/* wall contact keys: (particle id, element) */
static inline uint64_t gr_wall_key(int32_t id, int32_t elem)
{
    return (uint64_t)(uint32_t)id << 32 | (uint32_t)elem;
}

#endif
