/* Checkpoints: the whole dynamic state (particles, forces, neighbour reference positions,
 * contact history of pairs and walls, clocks) in one binary file with a checksum, written
 * atomically (temporary file, fsync, rename). Reading validates every length against the
 * file size and the checksum before touching the simulation, so a truncated or corrupt
 * file is refused, never half-loaded. The settled-packing cache uses the same format.
 *
 * Layout (native byte order, documented in docs/stability.md): magic "GRANCKP1", header,
 * per-particle arrays, touching pairs (id_i, id_j, history), walls (keys, history), the
 * output frame times, and a 64-bit FNV-1a checksum of all preceding bytes. */
#include "internal.h"

#include <errno.h>
#include <fcntl.h>
#include <libgen.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define MAGIC "GRANCKP1"

typedef struct buf {
    unsigned char *p;
    size_t n, cap, at;   /* at: read position */
    int bad;
    /* writing: put() streams through p (a fixed window) into fd, hashing as it goes, so a
     * checkpoint never needs a copy of the whole state in memory (it was the peak) */
    int stream, fd;
    uint64_t sum;
    int err;             /* errno of a failed write */
} buf;

#define WINDOW (64 * 1024)
#define FNV_BASIS 1469598103934665603ull

static uint64_t fnv1a_more(uint64_t h, const unsigned char *p, size_t n)
{
    for (size_t k = 0; k < n; k++)
        h = (h ^ p[k]) * 1099511628211ull;
    return h;
}

static void write_all(buf *b, const unsigned char *p, size_t n)
{
    while (n && !b->bad) {
        ssize_t w = write(b->fd, p, n);
        if (w < 0 && errno == EINTR)
            continue;
        if (w <= 0) {
            b->err = w < 0 ? errno : EIO;
            b->bad = 1;
            return;
        }
        p += w;
        n -= (size_t)w;
    }
}

/* hash and write what the window holds */
static void drain(buf *b)
{
    b->sum = fnv1a_more(b->sum, b->p, b->n);
    write_all(b, b->p, b->n);
    b->n = 0;
}

static void put(buf *b, const void *src, size_t n)
{
    if (b->bad || n == 0)   /* src may be NULL then (a wall without contacts) */
        return;
    if (b->stream) {
        const unsigned char *s = src;
        while (n && !b->bad) {
            size_t k = WINDOW - b->n < n ? WINDOW - b->n : n;
            memcpy(b->p + b->n, s, k);
            b->n += k;
            s += k;
            n -= k;
            if (b->n == WINDOW)
                drain(b);
        }
        return;
    }
    if (b->n + n > b->cap) {
        size_t cap = b->cap ? b->cap : 4096;
        while (cap < b->n + n)
            cap *= 2;
        unsigned char *q = realloc(b->p, cap);
        if (!q) {
            b->bad = 1;
            return;
        }
        b->p = q;
        b->cap = cap;
    }
    memcpy(b->p + b->n, src, n);
    b->n += n;
}

static int get(buf *b, void *dst, size_t n)
{
    if (b->bad || n > b->n - b->at) {
        b->bad = 1;
        return 0;
    }
    if (n == 0)
        return 1;
    memcpy(dst, b->p + b->at, n);
    b->at += n;
    return 1;
}

static uint64_t fnv1a(const unsigned char *p, size_t n)
{
    return fnv1a_more(FNV_BASIS, p, n);
}

#define VERSION 3

typedef struct header {
    uint32_t version, dim, rot, nwalls;
    uint64_t n, pair_state, npairs;
    double time, dt, next_out, stage_t0;
    int64_t step;
    int32_t stage, frame;
    /* version 3: where the output stood, for granite run --resume */
    double last_out;
    uint32_t wrote_out;
    uint32_t begun;        /* the stage's start (wall overrides, first output) has run */
    uint32_t nthreads;     /* the run's worker count: a resume with another is not identical */
    uint32_t pad;
    uint64_t csv_bytes;    /* length of walls.csv when the state was saved */
    uint64_t builds;       /* neighbour builds so far: what schedules the spatial sort */
} header;

/* the per-particle double arrays, in file order */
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

static void put_pairs(buf *b, const gr_sim *sim)
{
    const gr_neigh *nb = &sim->nb;
    size_t S = sim->chain.state_size;
    for (size_t i = 0; i < nb->nrows; i++)
        for (size_t k = nb->start[i]; k < nb->start[i + 1]; k++) {
            if (!nb->touch[k])
                continue;
            int32_t ids[2] = {sim->p.id[i], sim->p.id[nb->j[k]]};
            put(b, ids, sizeof ids);
            put(b, nb->hist + k * S, S);
        }
}

static uint64_t touching(const gr_neigh *nb)
{
    uint64_t c = 0;
    for (size_t k = 0; k < nb->npairs; k++)
        c += nb->touch[k];
    return c;
}

/* the body of a checkpoint: everything the checksum covers */
static void put_body(buf *b, const gr_sim *sim)
{
    gr_particles *p = (gr_particles *)&sim->p;
    put(b, MAGIC, 8);
    long csv = sim->wall_csv ? ftell(sim->wall_csv) : 0;
    header h = {.version = VERSION, .dim = (uint32_t)sim->dim, .rot = p->rot,
                .nwalls = (uint32_t)sim->nwalls, .n = p->n,
                .pair_state = sim->chain.state_size, .npairs = touching(&sim->nb),
                .time = sim->time, .dt = sim->dt, .next_out = sim->next_out,
                .stage_t0 = sim->stage_t0, .step = sim->step, .stage = sim->stage,
                .frame = sim->frame_time ? sim->frame : 0, .last_out = sim->last_out, .wrote_out = sim->wrote_out,
                .begun = sim->begun == sim->stage + 1, .nthreads = (uint32_t)sim->nthreads,
                .csv_bytes = csv > 0 ? (uint64_t)csv : 0, .builds = sim->nb.builds};
    put(b, &h, sizeof h);
    double **arr[32];
    int na = particle_arrays(p, arr);
    for (int k = 0; k < na; k++)
        put(b, *arr[k], p->n * sizeof(double));
    put(b, p->id, p->n * sizeof(int32_t));
    put(b, p->mat, p->n * sizeof(int32_t));
    put(b, p->layer, p->n * sizeof(int32_t));
    put_pairs(b, sim);
    for (int w = 0; w < sim->nwalls; w++) {
        const gr_wall *wl = &sim->walls[w];
        uint64_t hdr[2] = {wl->chain.state_size, wl->nkeys};
        put(b, hdr, sizeof hdr);
        gr_wall_stats st = wl->stats;   /* measured totals, escape counts */
        st.name = NULL;                 /* a pointer: the same state gives the same bytes */
        put(b, &st, sizeof st);
        put(b, wl->keys, wl->nkeys * sizeof(uint64_t));
        put(b, wl->hist, wl->nkeys * wl->chain.state_size);
    }
    if (h.frame > 0)   /* the times the .pvd lists, so a resumed run rewrites it whole */
        put(b, sim->frame_time, (size_t)h.frame * sizeof(double));
}

/* Streams the checkpoint into path.tmp, then fsync and rename: a crash at any moment leaves
 * the previous checkpoint or the new one, never a mixture. */
int gr_checkpoint_write(const gr_sim *sim, const char *path, gr_diag *d)
{
    char tmp[4200];
    snprintf(tmp, sizeof tmp, "%s.tmp", path);
    buf b = {.stream = 1, .fd = open(tmp, O_WRONLY | O_CREAT | O_TRUNC, 0644),
             .sum = FNV_BASIS};
    if (b.fd < 0)
        return gr_diag_set(d, GR_ERR_IO, "cannot write checkpoint %s: %s", tmp, strerror(errno));
    b.p = malloc(WINDOW);
    b.bad = !b.p;
    put_body(&b, sim);
    if (!b.bad)
        drain(&b);
    uint64_t sum = b.sum;
    write_all(&b, (const unsigned char *)&sum, sizeof sum);   /* not itself hashed */
    free(b.p);
    if (b.bad) {
        close(b.fd);
        unlink(tmp);
        if (!b.err)
            return gr_diag_set(d, GR_ERR_NOMEM, "out of memory writing checkpoint %s", path);
        return gr_diag_set(d, GR_ERR_IO, "cannot write checkpoint %s: %s", tmp,
                           strerror(b.err));
    }
    if (fsync(b.fd) || close(b.fd) || rename(tmp, path))
        return gr_diag_set(d, GR_ERR_IO, "cannot finish checkpoint %s: %s", path,
                           strerror(errno));
    char dir[4200];
    snprintf(dir, sizeof dir, "%s", path);
    int dfd = open(dirname(dir), O_RDONLY);
    if (dfd >= 0) {   /* make the rename itself durable */
        fsync(dfd);
        close(dfd);
    }
    return GR_OK;
}

static int refuse(gr_diag *d, const char *path, const char *what)
{
    return gr_diag_set(d, GR_ERR_INVALID, "%s: not a usable checkpoint: %s", path, what);
}

static int check_header(const gr_sim *sim, const header *h, const char *path, gr_diag *d)
{
    if (h->version != VERSION)
        return refuse(d, path, "unknown format version (written by another granite version)");
    if (h->dim != (uint32_t)sim->dim || h->rot != (uint32_t)sim->p.rot ||
        h->nwalls != (uint32_t)sim->nwalls || h->pair_state != sim->chain.state_size)
        return refuse(d, path, "written by a different scene (dimension, walls or contact "
                      "laws differ)");
    if (h->n > (1ull << 31) || h->stage < 0 || h->stage > sim->nstages || h->frame < 0 ||
        h->step < 0 || !isfinite(h->time) || !(h->dt > 0) || h->begun > 1 || h->wrote_out > 1)
        return refuse(d, path, "header values out of range");
    return GR_OK;
}

/* read the file, check magic and checksum; b holds the body after the magic */
static int load_file(const char *path, buf *b, gr_diag *d)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return gr_diag_set(d, GR_ERR_IO, "cannot read checkpoint %s: %s", path, strerror(errno));
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    b->p = n > 0 ? malloc((size_t)n) : NULL;
    b->n = b->p && fread(b->p, 1, (size_t)n, f) == (size_t)n ? (size_t)n : 0;
    fclose(f);
    uint64_t sum;
    if (b->n < 8 + sizeof(header) + sizeof sum || memcmp(b->p, MAGIC, 8))
        return refuse(d, path, "truncated or wrong magic");
    memcpy(&sum, b->p + b->n - sizeof sum, sizeof sum);
    if (fnv1a(b->p, b->n - sizeof sum) != sum)
        return refuse(d, path, "checksum mismatch (file corrupt or truncated)");
    b->n -= sizeof sum;
    b->at = 8;
    return GR_OK;
}

/* parsed contents, held until every part has been validated */
typedef struct image {
    header h;
    gr_particles p;
    unsigned char *pairs;   /* npairs records of 8 + S bytes */
    uint64_t *wkeys[64];
    unsigned char *whist[64];
    uint64_t wn[64];
    gr_wall_stats wstats[64];
    double *ftime;          /* h.frame output times */
} image;

static void image_free(image *im)
{
    gr_particles_free(&im->p);
    free(im->pairs);
    free(im->ftime);
    for (int w = 0; w < 64; w++) {
        free(im->wkeys[w]);
        free(im->whist[w]);
    }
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

static int check_walls(const gr_sim *sim, const image *im, const char *path, gr_diag *d)
{
    for (int w = 0; w < sim->nwalls; w++)
        for (uint64_t k = 1; k < im->wn[w]; k++)   /* looked up by binary search */
            if (im->wkeys[w][k - 1] >= im->wkeys[w][k])
                return refuse(d, path, "wall contact keys are not sorted");
    for (int32_t k = 0; k < im->h.frame; k++)
        if (!isfinite(im->ftime[k]))
            return refuse(d, path, "an output frame time is not finite");
    return GR_OK;
}

/* the state must be one this scene can run: every value finite and in range */
static int validate(const gr_sim *sim, const image *im, const char *path, gr_diag *d)
{
    const header *h = &im->h;
    if (isnan(h->next_out) || !isfinite(h->stage_t0) || !isfinite(h->last_out))
        return refuse(d, path, "header clock values are not finite");
    if (h->dt != sim->dt)
        return refuse(d, path, "written with another time step (the scenario changed)");
    int rc = check_particles(sim, &im->p, path, d);
    return rc ? rc : check_walls(sim, im, path, d);
}

static int parse(const gr_sim *sim, buf *b, image *im, const char *path, gr_diag *d)
{
    if (!get(b, &im->h, sizeof im->h))
        return refuse(d, path, "truncated header");
    int rc = check_header(sim, &im->h, path, d);
    if (rc)
        return rc;
    /* every particle takes at least this many bytes: a count the file cannot hold is
     * refused before anything is allocated for it */
    size_t per = (4 * (size_t)sim->dim + 3 + (sim->p.rot ? (sim->dim == 2 ? 3 : 7) : 0)) *
                 sizeof(double) + 3 * sizeof(int32_t);
    if (im->h.nwalls > 64 || im->h.n > (b->n - b->at) / per)
        return refuse(d, path, "particle count does not fit the file");
    if (gr_particles_init(&im->p, sim->dim, sim->p.rot, im->h.n + 1))
        return gr_diag_set(d, GR_ERR_NOMEM, "%s: out of memory for %llu particles", path,
                           (unsigned long long)im->h.n);
    im->p.n = im->h.n;
    double **arr[32];
    int na = particle_arrays(&im->p, arr);
    for (int k = 0; k < na; k++)
        get(b, *arr[k], im->p.n * sizeof(double));
    get(b, im->p.id, im->p.n * sizeof(int32_t));
    get(b, im->p.mat, im->p.n * sizeof(int32_t));
    get(b, im->p.layer, im->p.n * sizeof(int32_t));
    size_t rec = 8 + sim->chain.state_size;
    if (b->bad || im->h.npairs > (b->n - b->at) / rec)
        return refuse(d, path, "truncated particle or pair data");
    im->pairs = malloc(im->h.npairs * rec + 1);
    get(b, im->pairs, im->h.npairs * rec);
    for (uint32_t w = 0; w < im->h.nwalls && !b->bad; w++) {
        uint64_t hdr[2];
        get(b, hdr, sizeof hdr);
        size_t S = sim->walls[w].chain.state_size;
        if (b->bad || hdr[0] != S || hdr[1] > (b->n - b->at) / (8 + S))
            return refuse(d, path, "wall history does not match the scene");
        im->wn[w] = hdr[1];
        get(b, &im->wstats[w], sizeof im->wstats[w]);
        im->wkeys[w] = malloc(hdr[1] * 8 + 1);
        im->whist[w] = malloc(hdr[1] * S + 1);
        get(b, im->wkeys[w], hdr[1] * 8);
        get(b, im->whist[w], hdr[1] * S);
    }
    if (b->bad || (uint64_t)im->h.frame > (b->n - b->at) / sizeof(double))
        return refuse(d, path, "truncated wall or frame data");
    im->ftime = malloc((size_t)im->h.frame * sizeof(double) + 1);
    get(b, im->ftime, (size_t)im->h.frame * sizeof(double));
    if (b->bad || b->at != b->n)
        return refuse(d, path, "length does not match its contents");
    return validate(sim, im, path, d);
}

/* The neighbour list is rebuilt from the reference positions it was built from, so it is
 * the same list, in the same order, as in the run that wrote the checkpoint: that keeps a
 * resumed run bit-identical to an uninterrupted one. It is built for the image, before the
 * simulation is touched, so a pair that does not fit refuses the file as a whole. */
static int image_neighbours(const gr_sim *sim, image *im, gr_neigh *nb, gr_diag *d)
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
    nb->skin = sim->skin;
    if (!rc)
        rc = gr_neigh_build(nb, p, sim->chain.state_size, d);
    for (int a = 0; a < sim->dim; a++) {   /* x0 now equals the saved x0; x back */
        if (!p->x0[a]) {
            p->x0[a] = p->x[a];
        } else {
            free(p->x[a]);
        }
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
static int image_pairs(const gr_sim *sim, const image *im, gr_neigh *nb, const char *path,
                       gr_diag *d)
{
    const gr_particles *p = &im->p;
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

/* everything validated: move the image into the simulation; nothing here can fail */
static void commit(gr_sim *sim, image *im, gr_neigh *nb, int resume)
{
    gr_particles_free(&sim->p);
    sim->p = im->p;
    im->p = (gr_particles){0};
    gr_neigh_free(&sim->nb);
    sim->nb = *nb;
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
    const header *h = &im->h;
    sim->time = h->time;
    sim->dt = h->dt;
    sim->step = h->step;
    sim->stage = h->stage;
    sim->stage_t0 = h->stage_t0;
    sim->next_out = h->next_out;
    sim->frame = h->frame;
    if (!resume)
        return;
    free(sim->frame_time);
    sim->frame_time = im->ftime;
    im->ftime = NULL;
    sim->wrote_out = h->wrote_out;
    sim->last_out = h->last_out;
    sim->begun = h->begun ? h->stage + 1 : 0;
    sim->resume_csv = (long)h->csv_bytes;
    sim->resume_threads = (int)h->nthreads;
}

static int read_impl(gr_sim *sim, const char *path, int *touched, int resume, gr_diag *d)
{
    buf b = {0};
    image im = {0};
    gr_neigh nb = {0};
    if (touched)
        *touched = 0;
    int rc = load_file(path, &b, d);
    if (!rc)
        rc = parse(sim, &b, &im, path, d);
    free(b.p);
    if (!rc)
        rc = image_neighbours(sim, &im, &nb, d);
    if (!rc)
        rc = image_pairs(sim, &im, &nb, path, d);
    if (!rc) {
        commit(sim, &im, &nb, resume);
        if (touched)
            *touched = 1;
    } else {
        gr_neigh_free(&nb);
    }
    image_free(&im);
    return rc;
}

int gr_checkpoint_read(gr_sim *sim, const char *path, int *touched, gr_diag *d)
{
    return read_impl(sim, path, touched, 0, d);
}

int gr_checkpoint_resume(gr_sim *sim, const char *path, gr_diag *d)
{
    return read_impl(sim, path, NULL, 1, d);
}
