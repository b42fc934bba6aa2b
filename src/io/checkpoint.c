/* Checkpoint files: the engine's state (src/engine/state.c) framed by a header that also
 * holds where the run stood (stage, output clocks, frame times, walls.csv length) and a
 * checksum, written atomically (temporary file, fsync, rename). Reading checks the magic,
 * the checksum and every length against the file size before the simulation is touched, so
 * a truncated or corrupt file is refused, never half-loaded. The packing cache uses the same
 * format (cache.c).
 *
 * Layout (native byte order, documented in docs/stability.md): magic "GRANCKP1", header,
 * the engine's state, the output frame times, and a 64-bit FNV-1a checksum of all preceding
 * bytes. Version 5 adds, before the checksum, the run's record (bytes the scene layer
 * writes: the run's identity, its scenario, the observers' state) and its length; version 4
 * keys wall contacts by (id, 32-bit element); versions 4 and 3 (24-bit elements) are still
 * read, without a record. */
#include "io/io.h"

#include <errno.h>
#include <fcntl.h>
#include <libgen.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define MAGIC "GRANCKP1"
#define VERSION 5

typedef struct buf {
    unsigned char *p;
    size_t n, cap, at;   /* at: read position */
    int bad;
    /* writing: put() streams through p (a fixed window) into fd, hashing as it goes, so a
     * checkpoint never needs a copy of the whole state in memory (it was the peak) */
    int fd;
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

static void put(void *ctx, const void *src, size_t n)
{
    buf *b = ctx;
    const unsigned char *s = src;
    while (n && !b->bad) {   /* src may be NULL when n is 0 (a wall without contacts) */
        size_t k = WINDOW - b->n < n ? WINDOW - b->n : n;
        memcpy(b->p + b->n, s, k);
        b->n += k;
        s += k;
        n -= k;
        if (b->n == WINDOW)
            drain(b);
    }
}

static int get(void *ctx, void *dst, size_t n)
{
    buf *b = ctx;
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

static size_t left(void *ctx)
{
    const buf *b = ctx;
    return b->n - b->at;
}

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

static header make_header(const gr_sim *sim, const gr_ckpt_run *run)
{
    gr_state_info e;
    gr_sim_state_info(sim, &e);
    return (header){.version = VERSION, .dim = e.dim, .rot = e.rot, .nwalls = e.nwalls,
                    .n = e.n, .pair_state = e.pair_state, .npairs = e.npairs, .time = e.time,
                    .dt = e.dt, .next_out = run->next_out, .stage_t0 = run->stage_t0,
                    .step = e.step, .stage = run->stage, .frame = run->frame,
                    .last_out = run->last_out, .wrote_out = run->wrote_out,
                    .begun = run->begun, .nthreads = run->nthreads,
                    .csv_bytes = run->csv_bytes, .builds = e.builds};
}

static gr_state_info engine_info(const header *h)
{
    return (gr_state_info){.dim = h->dim, .rot = h->rot, .nwalls = h->nwalls, .n = h->n,
                           .pair_state = h->pair_state, .npairs = h->npairs, .time = h->time,
                           .dt = h->dt, .step = h->step, .builds = h->builds};
}

/* Streams the checkpoint into path.tmp.PID, then fsync and rename: a crash at any moment
 * leaves the previous checkpoint or the new one, never a mixture. */
int gr_checkpoint_write(const gr_sim *sim, const gr_ckpt_run *run, const char *path,
                        gr_diag *d)
{
    char tmp[4200];   /* the writer's own: processes sharing a packing cache may race */
    snprintf(tmp, sizeof tmp, "%s.tmp.%ld", path, (long)getpid());
    buf b = {.fd = open(tmp, O_WRONLY | O_CREAT | O_TRUNC, 0644), .sum = FNV_BASIS};
    if (b.fd < 0)
        return gr_diag_set(d, GR_ERR_IO, "cannot write checkpoint %s: %s", tmp, strerror(errno));
    b.p = malloc(WINDOW);
    b.bad = !b.p;
    header h = make_header(sim, run);
    put(&b, MAGIC, 8);
    put(&b, &h, sizeof h);
    gr_byte_sink sink = {put, &b};
    gr_sim_state_put(sim, &sink);
    if (h.frame > 0)   /* the times the .pvd lists, so a resumed run rewrites it whole */
        put(&b, run->frame_time, (size_t)h.frame * sizeof(double));
    uint64_t rn = run->record ? run->record_n : 0;
    if (rn)
        put(&b, run->record, (size_t)rn);
    put(&b, &rn, sizeof rn);   /* last, so a reader finds the record from the end */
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
    if (fnv1a_more(FNV_BASIS, b->p, b->n - sizeof sum) != sum)
        return refuse(d, path, "checksum mismatch (file corrupt or truncated)");
    b->n -= sizeof sum;
    b->at = 8;
    return GR_OK;
}

static int check_header(const gr_sim *sim, const header *h, int nstages, const char *path,
                        gr_diag *d)
{
    if (h->version != VERSION && h->version != 4 && h->version != 3)
        return refuse(d, path, "unknown format version (written by another granite version)");
    gr_state_info e = engine_info(h);
    int rc = gr_sim_state_check(sim, &e, path, d);
    if (rc)
        return rc;
    if (h->stage < 0 || h->stage > nstages || h->frame < 0 || h->begun > 1 ||
        h->wrote_out > 1)
        return refuse(d, path, "header values out of range");
    if (isnan(h->next_out) || !isfinite(h->stage_t0) || !isfinite(h->last_out))
        return refuse(d, path, "header clock values are not finite");
    return GR_OK;
}

/* the output frame times after the engine's state, and nothing after them */
static int read_frames(buf *b, const header *h, gr_ckpt_run *run, const char *path,
                       gr_diag *d)
{
    if (b->bad || (uint64_t)h->frame > left(b) / sizeof(double))
        return refuse(d, path, "truncated wall or frame data");
    run->frame_time = malloc((size_t)h->frame * sizeof(double) + 1);
    if (!run->frame_time)
        return gr_diag_set(d, GR_ERR_NOMEM, "%s: out of memory", path);
    get(b, run->frame_time, (size_t)h->frame * sizeof(double));
    if (b->bad || b->at != b->n)
        return refuse(d, path, "length does not match its contents");
    for (int32_t k = 0; k < h->frame; k++)
        if (!isfinite(run->frame_time[k]))
            return refuse(d, path, "an output frame time is not finite");
    return GR_OK;
}

/* version 5: the record and its length end the body; the state is what comes before */
static int split_record(buf *b, const header *h, gr_ckpt_run *run, const char *path,
                        gr_diag *d)
{
    uint64_t rn;
    if (h->version < 5)
        return GR_OK;
    if (b->n - b->at < sizeof rn)
        return refuse(d, path, "truncated run record");
    memcpy(&rn, b->p + b->n - sizeof rn, sizeof rn);
    if (rn > b->n - b->at - sizeof rn)
        return refuse(d, path, "run record longer than the file");
    b->n -= sizeof rn + (size_t)rn;
    if (rn && !(run->record = malloc((size_t)rn)))
        return gr_diag_set(d, GR_ERR_NOMEM, "%s: out of memory", path);
    if (rn)
        memcpy(run->record, b->p + b->n, (size_t)rn);
    run->record_n = rn;
    return GR_OK;
}

int gr_checkpoint_read(gr_sim *sim, const char *path, int nstages, gr_ckpt_accept accept,
                       void *ctx, gr_ckpt_run *run, int *touched, gr_diag *d)
{
    buf b = {0};
    header h = {0};
    gr_state_image *im = NULL;
    memset(run, 0, sizeof *run);
    if (touched)
        *touched = 0;
    int rc = load_file(path, &b, d);
    if (!rc && !get(&b, &h, sizeof h))
        rc = refuse(d, path, "truncated header");
    if (!rc)
        rc = check_header(sim, &h, nstages, path, d);
    if (!rc)
        rc = split_record(&b, &h, run, path, d);
    gr_state_info e = engine_info(&h);
    gr_byte_source src = {get, left, &b};
    if (!rc)
        rc = gr_sim_state_read(sim, &e, (int)h.version, &src, path, &im, d);
    if (!rc)
        rc = read_frames(&b, &h, run, path, d);
    free(b.p);
    if (!rc)
        rc = gr_sim_state_prepare(sim, im, path, d);
    if (!rc && accept)
        rc = accept(ctx, run->record, (size_t)run->record_n, d);
    if (rc) {
        gr_state_image_free(im);
        gr_ckpt_run_free(run);
        return rc;
    }
    gr_sim_state_commit(sim, im);
    run->next_out = h.next_out;
    run->stage_t0 = h.stage_t0;
    run->stage = h.stage;
    run->frame = h.frame;
    run->last_out = h.last_out;
    run->wrote_out = h.wrote_out;
    run->begun = h.begun;
    run->nthreads = h.nthreads;
    run->csv_bytes = h.csv_bytes;
    if (touched)
        *touched = 1;
    return GR_OK;
}

void gr_ckpt_run_free(gr_ckpt_run *run)
{
    free(run->frame_time);
    free(run->record);
    run->frame_time = NULL;
    run->record = NULL;
    run->frame = 0;
    run->record_n = 0;
}
