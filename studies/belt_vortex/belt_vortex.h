/* The belt-vortex study (Klishin & Revuzhenko 2015, restated in SPEC.md beside this file):
 * a run's record of one stage (wall stresses, trajectories, the velocity field, coloured
 * layers), its figures (the paper's Figs. 3-5), a report with the paper's checks, and the
 * comparison of two runs. It sees a run only through the public API (granite.h). */
#ifndef GR_BELT_VORTEX_H
#define GR_BELT_VORTEX_H

#include <granite/granite.h>

/* the study a scenario names with study = { name = "belt_vortex"; ... } */
extern const gr_study gr_belt_vortex_study;
/* the names (fnmatch patterns) of the files it writes into a run's folder; NULL-terminated */
extern const char *const gr_belt_vortex_files[];

/* figures.c: the paper's pictures, drawn with cairo */
int bv_fig_layers(gr_sim *sim, const double box[4], const char *caption, const char *path,
                  int w, int h, gr_diag *d);
/* tracks: ntrack polylines of nsamp points, xy[(t * nsamp + s) * 2 + {0,1}] */
int bv_fig_tracks(const double *xy, int ntrack, int nsamp, const double box[4],
                  const char *caption, const char *path, int w, int h, gr_diag *d);
int bv_fig_stresses(const double *t, int n, const double *const *sn, const double *const *tau,
                    const char *const *names, int ns, double weight, const char *path, int w,
                    int h, gr_diag *d);

/* compare.c: two run folders side by side (stresses, trajectories); writes DIR_B/compare.md
 * and prints it; returns a CLI exit code */
int bv_compare(const char *dir_a, const char *dir_b);

#endif
