/* Checkpoints: the whole dynamic state (particles, forces, neighbour reference positions,
 * contact history of pairs and walls, clocks) in one binary file with a checksum, written
 * atomically (temporary file, fsync, rename). Reading validates every length against the
 * file size and the checksum before touching the simulation, so a truncated or corrupt
 * file is refused, never half-loaded. The settled-packing cache uses the same format.
 *
 * Layout (native byte order, documented in docs/stability.md): magic "GRANCKP1", header,
 * per-particle arrays, touching pairs (id_i, id_j, history), walls (keys, history), and a
 * 64-bit FNV-1a checksum of all preceding bytes. */
#include "internal.h"

#include <errno.h>
#include <fcntl.h>
#include <libgen.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define MAGIC "GRANCKP1"

typedef struct buf {
    unsigned char *p;
    size_t n, cap, at;   /* at: read position */
    int bad;
} buf;

static void put(buf *b, const void *src, size_t n)
{
    if (b->bad)
        return;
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
    memcpy(dst, b->p + b->at, n);
    b->at += n;
    return 1;
}

static uint64_t fnv1a(const unsigned char *p, size_t n)
{
    uint64_t h = 1469598103934665603ull;
    for (size_t k = 0; k < n; k++)
        h = (h ^ p[k]) * 1099511628211ull;
    return h;
}

typedef struct header {
    uint32_t version, dim, rot, nwalls;
    uint64_t n, pair_state, npairs;
    double time, dt, next_out, stage_t0;
    int64_t step;
    int32_t stage, frame;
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

static int write_atomic(const char *path, const buf *b, gr_diag *d)
{
    char tmp[4200];
    snprintf(tmp, sizeof tmp, "%s.tmp", path);
    int fd = open(tmp, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd < 0)
        return gr_diag_set(d, GR_ERR_IO, "cannot write checkpoint %s: %s", tmp, strerror(errno));
    size_t off = 0;
    while (off < b->n) {
        ssize_t w = write(fd, b->p + off, b->n - off);
        if (w < 0 && errno == EINTR)
            continue;
        if (w <= 0) {
            close(fd);
            unlink(tmp);
            return gr_diag_set(d, GR_ERR_IO, "cannot write checkpoint %s: %s", tmp,
                               strerror(errno));
        }
        off += (size_t)w;
    }
    if (fsync(fd) || close(fd) || rename(tmp, path))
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

int gr_checkpoint_write(const gr_sim *sim, const char *path, gr_diag *d)
{
    gr_particles *p = (gr_particles *)&sim->p;
    buf b = {0};
    put(&b, MAGIC, 8);
    header h = {.version = 2, .dim = (uint32_t)sim->dim, .rot = p->rot,
                .nwalls = (uint32_t)sim->nwalls, .n = p->n,
                .pair_state = sim->chain.state_size, .npairs = touching(&sim->nb),
                .time = sim->time, .dt = sim->dt, .next_out = sim->next_out,
                .stage_t0 = sim->stage_t0, .step = sim->step, .stage = sim->stage,
                .frame = sim->frame};
    put(&b, &h, sizeof h);
    double **arr[32];
    int na = particle_arrays(p, arr);
    for (int k = 0; k < na; k++)
        put(&b, *arr[k], p->n * sizeof(double));
    put(&b, p->id, p->n * sizeof(int32_t));
    put(&b, p->mat, p->n * sizeof(int32_t));
    put(&b, p->layer, p->n * sizeof(int32_t));
    put_pairs(&b, sim);
    for (int w = 0; w < sim->nwalls; w++) {
        const gr_wall *wl = &sim->walls[w];
        uint64_t hdr[2] = {wl->chain.state_size, wl->nkeys};
        put(&b, hdr, sizeof hdr);
        put(&b, &wl->stats, sizeof wl->stats);   /* measured totals, escape counts */
        put(&b, wl->keys, wl->nkeys * sizeof(uint64_t));
        put(&b, wl->hist, wl->nkeys * wl->chain.state_size);
    }
    uint64_t sum = b.bad ? 0 : fnv1a(b.p, b.n);
    put(&b, &sum, sizeof sum);
    int rc = b.bad ? gr_diag_set(d, GR_ERR_NOMEM, "out of memory writing checkpoint %s", path)
                   : write_atomic(path, &b, d);
    free(b.p);
    return rc;
}

static int refuse(gr_diag *d, const char *path, const char *what)
{
    return gr_diag_set(d, GR_ERR_INVALID, "%s: not a usable checkpoint: %s", path, what);
}

static int check_header(const gr_sim *sim, const header *h, const char *path, gr_diag *d)
{
    if (h->version != 2)
        return refuse(d, path, "unknown format version");
    if (h->dim != (uint32_t)sim->dim || h->rot != (uint32_t)sim->p.rot ||
        h->nwalls != (uint32_t)sim->nwalls || h->pair_state != sim->chain.state_size)
        return refuse(d, path, "written by a different scene (dimension, walls or contact "
                      "laws differ)");
    if (h->n > (1ull << 31) || h->stage < 0 || h->stage > sim->nstages || h->frame < 0)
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
} image;

static void image_free(image *im)
{
    gr_particles_free(&im->p);
    free(im->pairs);
    for (int w = 0; w < 64; w++) {
        free(im->wkeys[w]);
        free(im->whist[w]);
    }
}

static int parse(const gr_sim *sim, buf *b, image *im, const char *path, gr_diag *d)
{
    if (!get(b, &im->h, sizeof im->h))
        return refuse(d, path, "truncated header");
    int rc = check_header(sim, &im->h, path, d);
    if (rc)
        return rc;
    if (im->h.nwalls > 64 || gr_particles_init(&im->p, sim->dim, sim->p.rot, im->h.n + 1))
        return refuse(d, path, "too many walls or out of memory");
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
    if (b->bad || b->at != b->n)
        return refuse(d, path, "length does not match its contents");
    for (size_t i = 0; i < im->p.n; i++)
        if (im->p.mat[i] < 0 || im->p.mat[i] >= sim->nmats || !(im->p.r[i] > 0))
            return refuse(d, path, "particle material or radius out of range");
    return GR_OK;
}

/* The neighbour list is rebuilt from the reference positions it was built from, so it is
 * the same list, in the same order, as in the run that wrote the checkpoint: that keeps a
 * resumed run bit-identical to an uninterrupted one. */
static int rebuild_neighbours(gr_sim *sim, gr_diag *d)
{
    gr_particles *p = &sim->p;
    double *keep[3] = {0};
    for (int a = 0; a < sim->dim; a++) {
        keep[a] = p->x[a];
        p->x[a] = p->x0[a];
        p->x0[a] = malloc((p->cap ? p->cap : 1) * sizeof(double));
        if (!p->x0[a])
            return gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
    }
    gr_neigh_free(&sim->nb);
    sim->nb.skin = sim->skin;
    int rc = gr_neigh_build(&sim->nb, p, sim->chain.state_size, d);
    for (int a = 0; a < sim->dim; a++) {   /* x0 now equals the saved x0; x back */
        free(p->x[a]);
        p->x[a] = keep[a];
    }
    return rc;
}

static int restore_pairs(gr_sim *sim, const image *im, const char *path, gr_diag *d)
{
    gr_particles *p = &sim->p;
    gr_neigh *nb = &sim->nb;
    size_t S = sim->chain.state_size, rec = 8 + S;
    int32_t maxid = 0;
    for (size_t i = 0; i < p->n; i++)
        maxid = p->id[i] > maxid ? p->id[i] : maxid;
    int32_t *index = malloc(((size_t)maxid + 1) * sizeof *index);
    if (!index)
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
    for (int32_t k = 0; k <= maxid; k++)
        index[k] = -1;
    for (size_t i = 0; i < p->n; i++)
        index[p->id[i] >= 0 ? p->id[i] : 0] = (int32_t)i;
    int rc = GR_OK;
    for (uint64_t k = 0; k < im->h.npairs && !rc; k++) {
        int32_t ids[2];
        memcpy(ids, im->pairs + k * rec, 8);
        int32_t i = ids[0] >= 0 && ids[0] <= maxid ? index[ids[0]] : -1;
        int32_t j = ids[1] >= 0 && ids[1] <= maxid ? index[ids[1]] : -1;
        size_t at = SIZE_MAX;
        for (size_t q = i >= 0 ? nb->start[i] : 0; i >= 0 && q < nb->start[i + 1]; q++)
            if (nb->j[q] == j)
                at = q;
        if (at == SIZE_MAX) {
            rc = refuse(d, path, "a contact refers to particles that are not neighbours");
            break;
        }
        nb->touch[at] = 1;
        memcpy(nb->hist + at * S, im->pairs + k * rec + 8, S);
    }
    free(index);
    return rc;
}

int gr_checkpoint_read(gr_sim *sim, const char *path, int *touched, gr_diag *d)
{
    buf b = {0};
    image im = {0};
    int rc = load_file(path, &b, d);
    if (!rc)
        rc = parse(sim, &b, &im, path, d);
    free(b.p);
    if (touched)
        *touched = rc == GR_OK;   /* from here on the simulation holds the file's state */
    if (rc) {
        image_free(&im);
        return rc;
    }
    gr_particles_free(&sim->p);
    sim->p = im.p;
    im.p = (gr_particles){0};
    rc = rebuild_neighbours(sim, d);
    if (!rc)
        rc = restore_pairs(sim, &im, path, d);
    for (int w = 0; !rc && w < sim->nwalls; w++) {
        gr_wall *wl = &sim->walls[w];
        free(wl->keys);
        free(wl->hist);
        wl->keys = im.wkeys[w];
        wl->hist = im.whist[w];
        wl->nkeys = wl->capkeys = im.wn[w];
        wl->stats = im.wstats[w];
        wl->stats.name = wl->name;   /* the saved pointer means nothing in this process */
        im.wkeys[w] = NULL;
        im.whist[w] = NULL;
    }
    if (!rc) {
        sim->time = im.h.time;
        sim->dt = im.h.dt;
        sim->step = im.h.step;
        sim->stage = im.h.stage;
        sim->stage_t0 = im.h.stage_t0;
        sim->next_out = im.h.next_out;
        sim->frame = im.h.frame;
    }
    image_free(&im);
    return rc;
}
