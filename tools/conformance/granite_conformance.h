/* granite's plugin conformance harness as a library, for a plugin's own CI: the checks of
 * `granite plugin-check` (contract of plugin.h on canonical contact batches in 2D and 3D,
 * parameter ranges through the core's parser, boundary contacts) on one plugin file.
 * Installed with the SDK (libgranite_conformance, CMake target granite::conformance). */
#ifndef GRANITE_CONFORMANCE_H
#define GRANITE_CONFORMANCE_H

#include <granite/granite.h>
#include <stdio.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct grc_result {
    int checks;               /* checks run */
    int failed;               /* of them failed */
} grc_result;

/* Loads file (through the same validation as the search path, alone: nothing else is
 * loaded) and checks every plugin in it, one line per check to out. params: values for the
 * plugins' parameters in scenario syntax ("k_n = 2e5; e = 0.3;"), or NULL. Returns the
 * load's status (GR_OK when the file loaded; then res says how the checks went). */
int grc_check_file(const char *file, const char *params, FILE *out, grc_result *res,
                   gr_diag *d);

#ifdef __cplusplus
}
#endif
#endif
