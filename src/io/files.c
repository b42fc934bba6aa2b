/* The names of the files a run writes into its output folder, in one list, so a tool that
 * clears a folder (granite run --overwrite) removes what the writers here make, and a new
 * output added to src/io is added to this list beside it. */
#include "io/io.h"

#include <granite/granite.h>

static const char *const run_files[] = {
    "walls.csv", "walls.json",                                    /* walls_csv.c */
    "walls.vtp", "walls.vtp.tmp",                                 /* vtk.c */
    "particles.pvd", "particles.pvd.tmp", "particles_[0-9]*.vtp", "particles_[0-9]*.vtp.tmp",
    "contacts.pvd", "contacts.pvd.tmp", "contacts_[0-9]*.vtp", "contacts_[0-9]*.vtp.tmp",
    "open_in_paraview.py",                                        /* paraview.c */
    "checkpoint.ckpt", "checkpoint.ckpt.tmp*",                    /* checkpoint.c */
    NULL};

const char *const *gr_run_output_files(void) { return run_files; }
