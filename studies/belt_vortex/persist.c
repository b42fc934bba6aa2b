/* The study's record as bytes, so it travels in the run's checkpoint and a resumed run's
 * tracks.csv, figures and report.md equal an uninterrupted run's (not only the part after
 * the resume). Layout, native byte order: magic "BVR1", int32 has_record; then, with a
 * record: int32 stage, ntrack, nsnap, snaps_done, w, h, nsamp, nwalls; double box[4], t0,
 * weight, rmax; int32 track_id[ntrack]; double t[nsamp], txy[nsamp][ntrack][2]; per wall
 * sn, tau, fn, fy, tq [nsamp]; the pictures' marks (bv_scene_marks as it is in memory);
 * uint64 flow length and gr_flow_field_save's bytes. */
#include "record.h"

#include <stdlib.h>
#include <string.h>

#define BV_MAGIC "BVR2"
#define BV_MAXTRACK 12   /* record_begin's 4 x 3 seeds */

typedef struct out {
    unsigned char *p;
    size_t n, cap;
    int bad;
} out;

static void put(out *o, const void *src, size_t n)
{
    if (o->bad || !n)
        return;
    if (o->n + n > o->cap) {
        size_t cap = 2 * (o->cap + n) + 256;
        unsigned char *q = realloc(o->p, cap);
        if (!q) {
            o->bad = 1;
            return;
        }
        o->p = q;
        o->cap = cap;
    }
    memcpy(o->p + o->n, src, n);
    o->n += n;
}

static void put_i(out *o, int32_t v) { put(o, &v, sizeof v); }

int bv_record_save(const bv_record *r, int nwalls, void **data, size_t *n, gr_diag *d)
{
    out o = {0};
    put(&o, BV_MAGIC, 4);
    put_i(&o, r != NULL);
    if (r) {
        int32_t head[] = {r->stage, r->ntrack, r->nsnap, r->snaps_done, r->w, r->h, r->nsamp,
                          nwalls};
        double num[] = {r->box[0], r->box[1], r->box[2], r->box[3], r->t0, r->weight, r->rmax};
        size_t ns = (size_t)r->nsamp;
        put(&o, head, sizeof head);
        put(&o, num, sizeof num);
        put(&o, r->track_id, (size_t)r->ntrack * sizeof *r->track_id);
        put(&o, r->t, ns * sizeof(double));
        put(&o, r->txy, ns * 2 * (size_t)r->ntrack * sizeof(double));
        for (int w = 0; w < nwalls; w++) {
            put(&o, r->sn[w], ns * sizeof(double));
            put(&o, r->tau[w], ns * sizeof(double));
            put(&o, r->fn[w], ns * sizeof(double));
            put(&o, r->fy[w], ns * sizeof(double));
            put(&o, r->tq[w], ns * sizeof(double));
        }
        put(&o, &r->marks, sizeof r->marks);
        void *flow = NULL;
        size_t nf = 0;
        int rc = gr_flow_field_save(r->flow, &flow, &nf, d);
        if (rc) {
            free(o.p);
            return rc;
        }
        uint64_t len = nf;
        put(&o, &len, sizeof len);
        put(&o, flow, nf);
        free(flow);
    }
    if (o.bad) {
        free(o.p);
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory saving the belt_vortex record");
    }
    *data = o.p;
    *n = o.n;
    return GR_OK;
}

/* ---- reading back ------------------------------------------------------------------- */

typedef struct in {
    const unsigned char *p;
    size_t n, at;
    int bad;
} in;

static void get(in *i, void *dst, size_t n)
{
    if (i->bad || n > i->n - i->at) {
        i->bad = i->bad ? i->bad : 1;   /* 2 (out of memory) stays what it was */
        if (n)
            memset(dst, 0, n);
        return;
    }
    if (n)
        memcpy(dst, i->p + i->at, n);
    i->at += n;
}

/* an array of n doubles from the stream into a fresh zeroed buffer of room >= n (a wall
 * the record has no series of reads zeros, never uninitialised memory) */
static double *get_doubles(in *i, size_t n, size_t room)
{
    double *a = calloc((room > n ? room : n) + 1, sizeof *a);
    if (!a) {
        i->bad = 2;
        return NULL;
    }
    get(i, a, n * sizeof *a);
    return a;
}

static int torn(const char *what, gr_diag *d)
{
    return gr_diag_set(d, GR_ERR_INVALID, "%s: the belt_vortex study's record is torn or "
                       "of another layout", what);
}

/* the header's counts within what a record can hold, and within the bytes there are */
static int head_sane(const int32_t *h, size_t left)
{
    int ntrack = h[1], nsamp = h[6], nw = h[7];
    if (h[0] < 0 || ntrack < 0 || ntrack > BV_MAXTRACK || h[2] < 0 || h[3] < 0 ||
        h[3] > h[2] || h[4] <= 0 || h[5] <= 0 || nsamp < 0 || nw < 0 || nw > BV_MAXW)
        return 0;
    size_t per = (1 + 2 * (size_t)ntrack + 5 * (size_t)nw) * sizeof(double);
    return (size_t)nsamp <= left / (per ? per : 1);
}

static int read_arrays(in *i, bv_record *r, int nw)
{
    size_t ns = (size_t)r->nsamp, room = ns > 64 ? ns : 64;
    get(i, r->track_id, (size_t)r->ntrack * sizeof *r->track_id);
    r->t = get_doubles(i, ns, room);
    r->txy = get_doubles(i, ns * 2 * (size_t)r->ntrack, room * 2 * (size_t)r->ntrack);
    for (int w = 0; w < BV_MAXW; w++) {   /* every wall's arrays exist, as grow makes them */
        size_t have = w < nw ? ns : 0;
        r->sn[w] = get_doubles(i, have, room);
        r->tau[w] = get_doubles(i, have, room);
        r->fn[w] = get_doubles(i, have, room);
        r->fy[w] = get_doubles(i, have, room);
        r->tq[w] = get_doubles(i, have, room);
    }
    get(i, &r->marks, sizeof r->marks);
    if (r->marks.nbelts < 0 || r->marks.nbelts > 4)
        i->bad = i->bad ? i->bad : 1;
    r->cap = (int)room;
    return i->bad;
}

int bv_record_load(const void *data, size_t n, const char *what, bv_record **out_rec,
                   gr_diag *d)
{
    in i = {.p = data, .n = n};
    char magic[4];
    int32_t has = 0, h[8];
    double num[7];
    *out_rec = NULL;
    get(&i, magic, 4);
    get(&i, &has, sizeof has);
    if (i.bad || memcmp(magic, BV_MAGIC, 4) || (has != 0 && has != 1))
        return torn(what, d);
    if (!has)
        return GR_OK;
    get(&i, h, sizeof h);
    get(&i, num, sizeof num);
    if (i.bad || !head_sane(h, n - i.at))
        return torn(what, d);
    bv_record *r = calloc(1, sizeof *r);
    if (!r || !(r->track_id = calloc(BV_MAXTRACK, sizeof *r->track_id))) {
        free(r);
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
    }
    *r = (bv_record){.stage = h[0], .ntrack = h[1], .nsnap = h[2], .snaps_done = h[3],
                     .w = h[4], .h = h[5], .nsamp = h[6], .track_id = r->track_id,
                     .box = {num[0], num[1], num[2], num[3]}, .t0 = num[4], .weight = num[5],
                     .rmax = num[6]};
    int bad = read_arrays(&i, r, h[7]);
    uint64_t nf = 0;
    get(&i, &nf, sizeof nf);
    int rc = bad == 2 ? gr_diag_set(d, GR_ERR_NOMEM, "out of memory")
             : i.bad || nf != n - i.at ? torn(what, d)
             : gr_flow_field_load(i.p + i.at, (size_t)nf, what, &r->flow, d);
    if (rc) {
        bv_record_free(r);
        return rc;
    }
    *out_rec = r;
    return GR_OK;
}
