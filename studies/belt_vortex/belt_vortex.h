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

/* figures.c: the paper's pictures, drawn with PLplot (PNG through its cairo driver).
 * A belt drawn as an arrow beside the wall it drives: the wall's name, its normal into the
 * material (axis-aligned walls are drawn at the matching edge of the box), the direction its
 * surface runs and its speed (m/s) in the recorded stage. */
typedef struct bv_belt {
    char name[32];
    double normal[2], dir[2], speed;
} bv_belt;
/* what the pictures of the box show besides the particles: the belts, and the corner
 * labels A-D of SPEC.md when the walls AB, BC and CD are there */
typedef struct bv_scene_marks {
    bv_belt belts[4];
    int nbelts, corners;
} bv_scene_marks;
/* the colour of a layer (0 the bottom, as gr_sim_layers counts): ten distinct colours,
 * repeating above ten layers */
void bv_layer_colour(int layer, double rgb[3]);
int bv_fig_layers(gr_sim *sim, const double box[4], const bv_scene_marks *marks,
                  const char *caption, const char *path, int w, int h, gr_diag *d);
/* tracks: ntrack polylines of nsamp points, xy[(t * nsamp + s) * 2 + {0,1}], ids[t] their
 * particles' ids */
int bv_fig_tracks(const double *xy, const int32_t *ids, int ntrack, int nsamp,
                  const double box[4], const bv_scene_marks *marks, const char *caption,
                  const char *path, int w, int h, gr_diag *d);
/* t: run times (s) of n samples; sn, tau: ns walls' stresses (N/m); weight: the dashed
 * level in the normal-stress panel (N/m), 0 for none */
int bv_fig_stresses(const double *t, int n, const double *const *sn, const double *const *tau,
                    const char *const *names, int ns, double weight, const char *path, int w,
                    int h, gr_diag *d);

/* compare.c: two run folders side by side (stresses, trajectories); writes DIR_B/compare.md
 * and prints it; returns a CLI exit code */
int bv_compare(const char *dir_a, const char *dir_b);

#endif
