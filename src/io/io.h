/* File formats: walls.csv rows, VTK particle snapshots and their .pvd index, checkpoint files
 * and the packing cache. Each writer takes the engine's state through its API and the run's
 * clocks as plain values; nothing here knows scenarios or stages. */
#ifndef GR_IO_H
#define GR_IO_H

#include <stdbool.h>
#include <stdio.h>

#include "engine/sim.h"

/* mkdir -p; 0 on success */
int gr_io_mkdir_p(const char *dir);

/* ---- walls.csv: a row per wall and output instant, flushed as it goes ---------------- */
typedef struct gr_walls_csv gr_walls_csv;
/* a new file (resume_bytes < 0), or the file of a resumed run cut back to the length it had
 * at the checkpoint (rows after it are written again) */
int gr_walls_csv_open(const char *path, long resume_bytes, gr_walls_csv **out, gr_diag *d);
int gr_walls_csv_write(gr_walls_csv *c, const gr_sim *sim, const char *stage, gr_diag *d);
long gr_walls_csv_bytes(const gr_walls_csv *c);
void gr_walls_csv_close(gr_walls_csv *c);
/* walls.json: the sidecar saying what walls.csv's columns are (units, meaning), its time
 * base, the walls and their measure lengths; scenario names the run's scenario */
int gr_walls_meta_write(const char *path, const gr_sim *sim, const char *scenario,
                        gr_diag *d);

/* ---- VTK: particles_NNNNN.vtp and contacts_NNNNN.vtp per frame, their .pvd ---------- */
enum { GR_VTK_BINARY, GR_VTK_ASCII };   /* binary: appended, zlib-compressed */
typedef struct gr_frames {
    char *dir;
    int n;                     /* frames written */
    double *time;              /* their times, for the .pvd */
    int format;                /* GR_VTK_BINARY or GR_VTK_ASCII */
    bool contacts;             /* a contact network with each frame */
} gr_frames;
int gr_frames_init(gr_frames *fr, const char *dir, gr_diag *d);
/* the .pvd of the frames so far (a resumed run's, restored from its checkpoint) */
int gr_frames_write_index(const gr_frames *fr, gr_diag *d);
int gr_frames_write(gr_frames *fr, gr_sim *sim, gr_diag *d);
void gr_frames_free(gr_frames *fr);
/* one snapshot of the particles: points with vertex cells and their arrays */
int gr_vtk_write(gr_sim *sim, const char *path, int format, gr_diag *d);
/* the touching pairs as lines between centres, with fn and ft per line */
int gr_vtk_write_contacts(gr_sim *sim, const char *path, int format, gr_diag *d);
/* the walls (lines in 2D, polygons in 3D) clipped to the particles' box, once a run */
int gr_vtk_write_walls(const gr_sim *sim, const char *path, int format, gr_diag *d);
/* open_in_paraview.py: a ParaView script that shows the run (spheres, layers, walls) */
int gr_paraview_script_write(const char *dir, int dim, bool contacts, gr_diag *d);

/* ---- checkpoints ---------------------------------------------------------------------- */
/* where a run stood when its state was saved (the stage loop's clocks) */
typedef struct gr_ckpt_run {
    double next_out, stage_t0, last_out;
    int32_t stage;
    uint32_t wrote_out, begun, nthreads;
    uint64_t csv_bytes;
    int32_t frame;
    double *frame_time;        /* frame entries; owned by the reader's result */
    /* version 5: the run's own record (its identity, the scenario, the observers' state),
     * bytes this layer keeps without reading; owned by the reader's result */
    unsigned char *record;
    uint64_t record_n;
} gr_ckpt_run;
int gr_checkpoint_write(const gr_sim *sim, const gr_ckpt_run *run, const char *path,
                        gr_diag *d);
/* called with the file's run record (NULL, 0 from versions 3 and 4) once the whole file has
 * been checked against the simulation and before anything of it changes: a refusal there
 * leaves the simulation as it was */
typedef int (*gr_ckpt_accept)(void *ctx, const unsigned char *record, size_t n, gr_diag *d);
/* Replaces sim's state with the file's, or refuses it and leaves sim untouched (*touched 0:
 * refused before anything changed). run receives the saved clocks; free with
 * gr_ckpt_run_free. nstages bounds the saved stage. accept may be NULL. */
int gr_checkpoint_read(gr_sim *sim, const char *path, int nstages, gr_ckpt_accept accept,
                       void *ctx, gr_ckpt_run *run, int *touched, gr_diag *d);
void gr_ckpt_run_free(gr_ckpt_run *run);

/* ---- the packing cache: a checkpoint named by the hash of what it depends on ---------- */
void gr_cache_path(const char *dir, uint64_t hash, char *buf, size_t n);
int gr_cache_prepare_dir(const char *dir, gr_diag *d);

#endif
