/* The engine's state as a stream of bytes, for checkpoints and the packing cache (the file
 * around it, its header, checksum and atomic writing are src/io/checkpoint.c's): particle
 * arrays, the touching pairs with their history, the walls' contact history and totals.
 * Reading parses into an image and validates every value before the simulation changes, so
 * a state that does not fit is refused whole, never half-loaded.
 *
 * Order (native byte order, docs/stability.md): the per-particle double arrays, ids,
 * materials, layers; each touching pair as (id_i, id_j, history); each wall as (history
 * size, key count), its totals, its keys and its history. */
#include "engine/internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* the per-particle double arrays, in stream order */
static int particle_arrays(gr_particles *p, double **a[32])
{
    int n = 0;
    for (int k = 0; k < p->dim; k++) {
        a[n++] = &p->x[k];
        a[n++] = &p->v[k];
        a[n++] = &p->f[k];
        a[n++] = &p->x0[k];
    }
    for (int k = p->dim == 2 ? 2 : 0; p->rot && k < 3; k++) {
        a[n++] = &p->w[k];
        a[n++] = &p->t[k];
    }
    if (p->rot)
        a[n++] = &p->inv_i;
    a[n++] = &p->r;
    a[n++] = &p->m;
    a[n++] = &p->inv_m;
    return n;
}

static uint64_t touching(const gr_neigh *nb)
{
    uint64_t c = 0;
    for (size_t k = 0; k < nb->npairs; k++)
        c += nb->touch[k];
    return c;
}

void gr_sim_state_info(const gr_sim *sim, gr_state_info *h)
{
    *h = (gr_state_info){.dim = (uint32_t)sim->dim, .rot = sim->p.rot,
                         .nwalls = (uint32_t)sim->nwalls, .n = sim->p.n,
                         .pair_state = sim->chain.state_size, .npairs = touching(&sim->nb),
                         .time = sim->time, .dt = sim->dt, .step = sim->step,
                         .builds = sim->nb.builds};
}

static void put(gr_byte_sink *o, const void *p, size_t n) { o->put(o->ctx, p, n); }

/* What of one chain's per-contact history carries over into another chain's layout: the
 * slots that hold the same plugin (kind, name, version, history size) in both, byte for
 * byte; every other byte starts at zero, as a new contact's history does. The identity
 * (same layout throughout) copies whole records, padding included. */
typedef struct hist_map {
    size_t from, to;           /* history bytes per contact in each layout */
    bool identity;
    int n;
    size_t off_from[GR_SLOTS], off_to[GR_SLOTS], len[GR_SLOTS];
} hist_map;

static bool same_plugin(const gr_plugin *a, const gr_plugin *b, int dim)
{
    return a && b && a->kind == b->kind && !strcmp(a->name, b->name) &&
           !strcmp(a->version, b->version) &&
           gr_plugin_state_bytes(a, dim) == gr_plugin_state_bytes(b, dim);
}

static hist_map chain_map(const gr_chain *from, const gr_chain *to, int dim)
{
    hist_map m = {.from = from->state_size, .to = to->state_size};
    bool same = m.from == m.to;
    for (int k = 0; k < GR_SLOTS; k++) {
        const gr_slot *a = &from->slot[k], *b = &to->slot[k];
        size_t len = a->desc ? gr_plugin_state_bytes(a->desc, dim) : 0;
        bool carried = same_plugin(a->desc, b->desc, dim);
        same &= carried ? a->state_offset == b->state_offset : !a->desc && !b->desc;
        if (carried && len) {
            m.off_from[m.n] = a->state_offset;
            m.off_to[m.n] = b->state_offset;
            m.len[m.n++] = len;
        }
    }
    m.identity = same;
    return m;
}

static void put_history(gr_byte_sink *o, const unsigned char *h, const hist_map *m)
{
    if (m->identity) {
        put(o, h, m->from);
        return;
    }
    unsigned char rec[GR_MAX_STATE] = {0};
    for (int k = 0; k < m->n; k++)
        memcpy(rec + m->off_to[k], h + m->off_from[k], m->len[k]);
    put(o, rec, m->to);
}

static void put_pairs(gr_byte_sink *o, const gr_sim *sim, const hist_map *m)
{
    const gr_neigh *nb = &sim->nb;
    size_t S = sim->chain.state_size;
    for (size_t i = 0; i < nb->nrows; i++)
        for (size_t k = nb->start[i]; k < nb->start[i + 1]; k++) {
            if (!nb->touch[k])
                continue;
            int32_t ids[2] = {sim->p.id[i], sim->p.id[nb->j[k]]};
            put(o, ids, sizeof ids);
            put_history(o, nb->hist + k * S, m);
        }
}

static void put_wall(gr_byte_sink *o, const gr_wall *wl, const hist_map *m)
{
    uint64_t hdr[2] = {m->to, wl->nkeys};
    put(o, hdr, sizeof hdr);
    gr_wall_stats st = wl->stats;   /* measured totals, escape counts */
    st.name = NULL;                 /* a pointer: the same state gives the same bytes */
    put(o, &st, sizeof st);
    put(o, wl->keys, wl->nkeys * sizeof(uint64_t));
    if (m->identity)
        put(o, wl->hist, wl->nkeys * m->from);
    else
        for (size_t k = 0; k < wl->nkeys && m->to; k++)
            put_history(o, wl->hist ? wl->hist + k * m->from : NULL, m);
}

/* the state of sim in the history layouts of `to` (sim's own when to is NULL) */
static void state_put(const gr_sim *sim, const gr_sim *to, gr_byte_sink *o)
{
    gr_particles *p = (gr_particles *)&sim->p;
    double **arr[32];
    int na = particle_arrays(p, arr);
    for (int k = 0; k < na; k++)
        put(o, *arr[k], p->n * sizeof(double));
    put(o, p->id, p->n * sizeof(int32_t));
    put(o, p->mat, p->n * sizeof(int32_t));
    put(o, p->layer, p->n * sizeof(int32_t));
    hist_map pm = chain_map(&sim->chain, to ? &to->chain : &sim->chain, sim->dim);
    put_pairs(o, sim, &pm);
    for (int w = 0; w < sim->nwalls; w++) {
        const gr_wall *wl = &sim->walls[w];
        hist_map wm = chain_map(&wl->chain, to ? &to->walls[w].chain : &wl->chain, sim->dim);
        put_wall(o, wl, &wm);
    }
}

void gr_sim_state_put(const gr_sim *sim, gr_byte_sink *o)
{
    state_put(sim, NULL, o);
}

/* ---- reading -------------------------------------------------------------------------- */

#define MAX_WALLS 64

struct gr_state_image {
    gr_state_info h;
    gr_particles p;
    unsigned char *pairs;      /* npairs records of 8 + S bytes */
    uint64_t *wkeys[MAX_WALLS];
    unsigned char *whist[MAX_WALLS];
    uint64_t wn[MAX_WALLS];
    gr_wall_stats wstats[MAX_WALLS];
    gr_neigh nb;               /* built by gr_sim_state_prepare */
};

void gr_state_image_free(gr_state_image *im)
{
    if (!im)
        return;
    gr_particles_free(&im->p);
    gr_neigh_free(&im->nb);
    free(im->pairs);
    for (int w = 0; w < MAX_WALLS; w++) {
        free(im->wkeys[w]);
        free(im->whist[w]);
    }
    free(im);
}

static int refuse(gr_diag *d, const char *path, const char *what)
{
    return gr_diag_set(d, GR_ERR_INVALID, "%s: not a usable checkpoint: %s", path, what);
}

int gr_sim_state_check(const gr_sim *sim, const gr_state_info *h, const char *path, gr_diag *d)
{
    if (h->dim != (uint32_t)sim->dim || h->rot != (uint32_t)sim->p.rot ||
        h->nwalls != (uint32_t)sim->nwalls || h->pair_state != sim->chain.state_size)
        return refuse(d, path, "written by a different scene (dimension, walls or contact "
                      "laws differ)");
    if (h->n > (1ull << 31) || h->step < 0 || !isfinite(h->time) || !(h->dt > 0))
        return refuse(d, path, "header values out of range");
    return GR_OK;
}

/* |x| beyond this is no scene granite runs, and would overflow the neighbour grid */
#define MAX_COORD 1e12

static int check_particles(const gr_sim *sim, const gr_particles *p, const char *path,
                           gr_diag *d)
{
    double **arr[32];
    int na = particle_arrays((gr_particles *)p, arr);
    for (int k = 0; k < na; k++)
        for (size_t i = 0; i < p->n; i++)
            if (!isfinite((*arr[k])[i]))
                return refuse(d, path, "a particle value is not finite");
    double rmax = 0, lo[3], hi[3];
    for (int a = 0; a < p->dim; a++) {
        lo[a] = INFINITY;
        hi[a] = -INFINITY;
    }
    for (size_t i = 0; i < p->n; i++) {
        if (p->mat[i] < 0 || p->mat[i] >= sim->nmats || !(p->r[i] > 0) || p->r[i] > 1e6 ||
            !(p->m[i] > 0) || !(p->inv_m[i] > 0) || (p->rot && !(p->inv_i[i] > 0)))
            return refuse(d, path, "particle material, radius or mass out of range");
        if (p->id[i] < 0 || p->layer[i] < 0 || p->layer[i] > 1000000)
            return refuse(d, path, "particle id or layer out of range");
        rmax = fmax(rmax, p->r[i]);
        for (int a = 0; a < p->dim; a++) {
            if (fabs(p->x[a][i]) > MAX_COORD || fabs(p->x0[a][i]) > MAX_COORD)
                return refuse(d, path, "a particle position is out of range");
            lo[a] = fmin(lo[a], fmin(p->x[a][i], p->x0[a][i]));
            hi[a] = fmax(hi[a], fmax(p->x[a][i], p->x0[a][i]));
        }
    }
    /* the neighbour grid has (extent / cell) cells per axis: keep that a sane number */
    for (int a = 0; a < p->dim && p->n; a++)
        if ((hi[a] - lo[a]) / (2 * rmax) > 1e12)
            return refuse(d, path, "particles spread over too many particle sizes");
    return GR_OK;
}

static int check_walls(const gr_sim *sim, const gr_state_image *im, const char *path,
                       gr_diag *d)
{
    for (int w = 0; w < sim->nwalls; w++)
        for (uint64_t k = 1; k < im->wn[w]; k++)   /* looked up by binary search */
            if (im->wkeys[w][k - 1] >= im->wkeys[w][k])
                return refuse(d, path, "wall contact keys are not sorted");
    return GR_OK;
}

/* files of version 3 keyed wall contacts as id << 24 | element (24-bit elements) */
static void upgrade_keys(uint64_t *keys, uint64_t n)
{
    for (uint64_t k = 0; k < n; k++)
        keys[k] = gr_wall_key((int32_t)(keys[k] >> 24), (int32_t)(keys[k] & 0xffffffu));
}

static int get(gr_byte_source *in, void *p, size_t n) { return in->get(in->ctx, p, n); }

static int read_walls(const gr_sim *sim, gr_state_image *im, int version, gr_byte_source *in,
                      const char *path, gr_diag *d)
{
    for (uint32_t w = 0; w < im->h.nwalls; w++) {
        uint64_t hdr[2];
        size_t S = sim->walls[w].chain.state_size;
        if (!get(in, hdr, sizeof hdr) || hdr[0] != S || hdr[1] > in->left(in->ctx) / (8 + S))
            return refuse(d, path, "wall history does not match the scene");
        im->wn[w] = hdr[1];
        im->wkeys[w] = malloc(hdr[1] * 8 + 1);
        im->whist[w] = malloc(hdr[1] * S + 1);
        if (!im->wkeys[w] || !im->whist[w])
            return gr_diag_set(d, GR_ERR_NOMEM, "%s: out of memory", path);
        if (!get(in, &im->wstats[w], sizeof im->wstats[w]) ||
            !get(in, im->wkeys[w], hdr[1] * 8) || !get(in, im->whist[w], hdr[1] * S))
            return refuse(d, path, "truncated wall or frame data");
        if (version < 4)
            upgrade_keys(im->wkeys[w], hdr[1]);
    }
    return GR_OK;
}

static int read_body(const gr_sim *sim, gr_state_image *im, int version, gr_byte_source *in,
                     const char *path, gr_diag *d)
{
    /* every particle takes at least this many bytes: a count the file cannot hold is
     * refused before anything is allocated for it */
    size_t per = (4 * (size_t)sim->dim + 3 + (sim->p.rot ? (sim->dim == 2 ? 3 : 7) : 0)) *
                 sizeof(double) + 3 * sizeof(int32_t);
    if (im->h.nwalls > MAX_WALLS || im->h.n > in->left(in->ctx) / per)
        return refuse(d, path, "particle count does not fit the file");
    if (gr_particles_init(&im->p, sim->dim, sim->p.rot, im->h.n + 1))
        return gr_diag_set(d, GR_ERR_NOMEM, "%s: out of memory for %llu particles", path,
                           (unsigned long long)im->h.n);
    im->p.n = im->h.n;
    double **arr[32];
    int na = particle_arrays(&im->p, arr), ok = 1;
    for (int k = 0; k < na; k++)
        ok &= get(in, *arr[k], im->p.n * sizeof(double));
    ok &= get(in, im->p.id, im->p.n * sizeof(int32_t));
    ok &= get(in, im->p.mat, im->p.n * sizeof(int32_t));
    ok &= get(in, im->p.layer, im->p.n * sizeof(int32_t));
    size_t rec = 8 + sim->chain.state_size;
    if (!ok || im->h.npairs > in->left(in->ctx) / rec)
        return refuse(d, path, "truncated particle or pair data");
    im->pairs = malloc(im->h.npairs * rec + 1);
    if (!im->pairs)
        return gr_diag_set(d, GR_ERR_NOMEM, "%s: out of memory", path);
    get(in, im->pairs, im->h.npairs * rec);
    return read_walls(sim, im, version, in, path, d);
}

int gr_sim_state_read(const gr_sim *sim, const gr_state_info *h, int version,
                      gr_byte_source *in, const char *path, gr_state_image **out, gr_diag *d)
{
    *out = NULL;
    gr_state_image *im = calloc(1, sizeof *im);
    if (!im)
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
    im->h = *h;
    int rc = read_body(sim, im, version, in, path, d);
    if (!rc && h->dt != sim->dt)
        rc = refuse(d, path, "written with another time step (the scenario changed)");
    if (!rc)
        rc = check_particles(sim, &im->p, path, d);
    if (!rc)
        rc = check_walls(sim, im, path, d);
    if (rc) {
        gr_state_image_free(im);
        return rc;
    }
    *out = im;
    return GR_OK;
}

/* The neighbour list is rebuilt from the reference positions it was built from, so it is
 * the same list, in the same order, as in the run that wrote the state: that keeps a resumed
 * run bit-identical to an uninterrupted one. It is built for the image, before the
 * simulation is touched, so a pair that does not fit refuses the file as a whole. */
static int image_neighbours(const gr_sim *sim, gr_state_image *im, gr_diag *d)
{
    gr_particles *p = &im->p;
    double *keep[3] = {0};
    int rc = GR_OK;
    for (int a = 0; a < sim->dim; a++) {
        keep[a] = p->x[a];
        p->x[a] = p->x0[a];
        p->x0[a] = malloc((p->cap ? p->cap : 1) * sizeof(double));
        if (!p->x0[a])
            rc = gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
    }
    im->nb.skin = sim->nb.skin;
    if (!rc)
        rc = gr_neigh_build(&im->nb, p, sim->chain.state_size, d);
    for (int a = 0; a < sim->dim; a++) {   /* x0 now equals the saved x0; x back */
        if (!p->x0[a])
            p->x0[a] = p->x[a];
        else
            free(p->x[a]);
        p->x[a] = keep[a];
    }
    return rc;
}

typedef struct id_slot {
    int32_t id, index;
} id_slot;

static int by_id(const void *a, const void *b)
{
    int32_t x = ((const id_slot *)a)->id, y = ((const id_slot *)b)->id;
    return (x > y) - (x < y);
}

static int32_t find_id(const id_slot *map, size_t n, int32_t id)
{
    size_t lo = 0, hi = n;
    while (lo < hi) {
        size_t mid = (lo + hi) / 2;
        if (map[mid].id < id)
            lo = mid + 1;
        else
            hi = mid;
    }
    return lo < n && map[lo].id == id ? map[lo].index : -1;
}

/* pair history into the image's list, by particle id (ids are unique, not dense) */
static int image_pairs(const gr_sim *sim, gr_state_image *im, const char *path, gr_diag *d)
{
    const gr_particles *p = &im->p;
    gr_neigh *nb = &im->nb;
    size_t S = sim->chain.state_size, rec = 8 + S;
    id_slot *map = malloc((p->n + 1) * sizeof *map);
    if (!map)
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
    for (size_t i = 0; i < p->n; i++)
        map[i] = (id_slot){p->id[i], (int32_t)i};
    qsort(map, p->n, sizeof *map, by_id);
    int rc = GR_OK;
    for (size_t i = 1; i < p->n && !rc; i++)
        if (map[i - 1].id == map[i].id)
            rc = refuse(d, path, "two particles share an id");
    for (uint64_t k = 0; k < im->h.npairs && !rc; k++) {
        int32_t ids[2];
        memcpy(ids, im->pairs + k * rec, 8);
        int32_t i = find_id(map, p->n, ids[0]), j = find_id(map, p->n, ids[1]);
        size_t at = SIZE_MAX;
        for (size_t q = i >= 0 ? nb->start[i] : 0; i >= 0 && q < nb->start[i + 1]; q++)
            if (nb->j[q] == j)
                at = q;
        if (at == SIZE_MAX || nb->touch[at]) {
            rc = refuse(d, path, "a contact refers to particles that are not neighbours");
            break;
        }
        nb->touch[at] = 1;
        memcpy(nb->hist + at * S, im->pairs + k * rec + 8, S);
    }
    free(map);
    return rc;
}

int gr_sim_state_prepare(const gr_sim *sim, gr_state_image *im, const char *path, gr_diag *d)
{
    int rc = image_neighbours(sim, im, d);
    return rc ? rc : image_pairs(sim, im, path, d);
}

void gr_sim_state_commit(gr_sim *sim, gr_state_image *im)
{
    gr_particles_free(&sim->p);
    sim->p = im->p;
    im->p = (gr_particles){0};
    gr_neigh_free(&sim->nb);
    sim->nb = im->nb;
    im->nb = (gr_neigh){0};
    sim->nb.builds = (size_t)im->h.builds;
    gr_sim_layout_changed(sim);   /* new particles: the fixed walls' candidates are not theirs */
    for (int w = 0; w < sim->nwalls; w++) {
        gr_wall *wl = &sim->walls[w];
        free(wl->keys);
        free(wl->hist);
        wl->keys = im->wkeys[w];
        wl->hist = im->whist[w];
        wl->nkeys = wl->capkeys = im->wn[w];
        wl->stats = im->wstats[w];
        wl->stats.name = wl->name;   /* the saved pointer means nothing in this process */
        wl->escaped = wl->stats.escaped;   /* the run's count goes on from the saved one */
        im->wkeys[w] = NULL;
        im->whist[w] = NULL;
    }
    sim->time = im->h.time;
    sim->dt = im->h.dt;
    sim->step = im->h.step;
    sim->forces_valid = true;    /* saved with the state */
    sim->rec_pass = 0;           /* the pair forces were not: none recorded for it */
    sim->drift_bound = sim->near_bound = INFINITY;
    sim->pend_reduce = sim->pend_kick = false;
    gr_state_image_free(im);
}

/* ---- one simulation's state into another (gr_sim_adopt) ------------------------------- */

typedef struct mem_stream {
    unsigned char *p;
    size_t n, cap, at;
    bool bad;
} mem_stream;

static void mem_put(void *ctx, const void *src, size_t n)
{
    mem_stream *m = ctx;
    if (m->bad || !n)
        return;
    if (m->n + n > m->cap) {
        size_t cap = m->cap ? m->cap : 1 << 16;
        while (cap < m->n + n)
            cap *= 2;
        unsigned char *q = realloc(m->p, cap);
        if (!q) {
            m->bad = true;
            return;
        }
        m->p = q;
        m->cap = cap;
    }
    memcpy(m->p + m->n, src, n);
    m->n += n;
}

static int mem_get(void *ctx, void *dst, size_t n)
{
    mem_stream *m = ctx;
    if (n > m->n - m->at)
        return 0;
    if (n)
        memcpy(dst, m->p + m->at, n);
    m->at += n;
    return 1;
}

static size_t mem_left(void *ctx)
{
    const mem_stream *m = ctx;
    return m->n - m->at;
}

static int adopt_check(const gr_sim *sim, const gr_sim *from, gr_diag *d)
{
    if (from->dim != sim->dim || from->p.rot != sim->p.rot || from->nwalls != sim->nwalls)
        return gr_diag_set(d, GR_ERR_INVALID, "cannot start from another scene's state: the "
                           "dimension, the spin integration or the number of walls differ");
    for (int w = 0; w < sim->nwalls; w++)
        if (strcmp(sim->walls[w].name, from->walls[w].name))
            return gr_diag_set(d, GR_ERR_INVALID, "cannot start from another scene's state: "
                               "its wall %d is '%s', here '%s'", w + 1, from->walls[w].name,
                               sim->walls[w].name);
    return GR_OK;
}

/* The state goes through the same byte stream a checkpoint holds, translated into this
 * simulation's history layouts, and is read back with every check a checkpoint gets. The
 * time step stays this simulation's own. from must be settled (a stage loop's end is). */
int gr_sim_adopt(gr_sim *sim, const gr_sim *from, const char *what, gr_diag *d)
{
    int rc = adopt_check(sim, from, d);
    if (rc)
        return rc;
    mem_stream m = {0};
    gr_byte_sink sink = {mem_put, &m};
    state_put(from, sim, &sink);
    if (m.bad) {
        free(m.p);
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory copying %s", what);
    }
    gr_state_info h;
    gr_sim_state_info(from, &h);
    h.pair_state = sim->chain.state_size;
    h.dt = sim->dt;
    gr_byte_source src = {mem_get, mem_left, &m};
    gr_state_image *im = NULL;
    rc = gr_sim_state_read(sim, &h, 4, &src, what, &im, d);
    if (!rc && m.at != m.n)
        rc = gr_diag_set(d, GR_ERR_INVALID, "%s: state length does not match", what);
    if (!rc)
        rc = gr_sim_state_prepare(sim, im, what, d);
    free(m.p);
    if (rc) {
        gr_state_image_free(im);
        return rc;
    }
    gr_sim_state_commit(sim, im);
    return GR_OK;
}
