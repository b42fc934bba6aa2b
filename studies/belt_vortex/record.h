/* The record of one stage that the belt-vortex study keeps (study.c samples it, report.c
 * writes it out). */
#ifndef GR_BV_RECORD_H
#define GR_BV_RECORD_H

#include "belt_vortex.h"

#define BV_MAXW 16

typedef struct bv_record {
    int stage, ntrack, nsnap, snaps_done, w, h;
    int32_t *track_id;
    double *txy;          /* [sample][track][2] */
    double *t;            /* sample times from the stage's start (t0: its run time) */
    double *sn[BV_MAXW], *tau[BV_MAXW], *fn[BV_MAXW], *fy[BV_MAXW], *tq[BV_MAXW];
    gr_flow_field *flow;
    int nsamp, cap;
    double box[4], t0, weight, rmax;
    bv_scene_marks marks;   /* belts and corners on the box pictures */
} bv_record;

/* the study's parameters and, while it records, its record */
typedef struct bv_study {
    char *record_name;    /* the stage recorded; NULL: the last */
    int snapshots, w, h;
    bv_record *rec;
} bv_study;

/* the figures and report.md of a finished record (study.c writes tracks.csv) */
int bv_report(gr_run *run, const bv_record *r, gr_diag *d);
void bv_record_free(bv_record *r);
/* persist.c: a record (or none: r NULL) as bytes for the run's checkpoint, nwalls walls'
 * series; bv_record_load makes it back (*out NULL for none), refusing torn bytes with a
 * message naming `what` */
int bv_record_save(const bv_record *r, int nwalls, void **data, size_t *n, gr_diag *d);
int bv_record_load(const void *data, size_t n, const char *what, bv_record **out,
                   gr_diag *d);

#endif
