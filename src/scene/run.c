/* A run's life: made from a scenario (build.c), followed by observers, described for
 * `granite check`, and the accessors an observer reads it through. */
#include "scene/scene.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

int gr_run_create(gr_scenario *sc, const gr_registry *reg, const gr_run_options *opt,
                  gr_run **out, gr_diag *d)
{
    *out = NULL;
    gr_run *run = calloc(1, sizeof *run);
    if (!run)
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
    run->sc = sc;
    run->reg = reg;
    if (opt)
        run->opt = *opt;
    run->log = run->opt.log ? run->opt.log : stderr;
    run->last_ckpt = -1;
    int rc = run->opt.out_dir ? gr_frames_init(&run->frames, run->opt.out_dir, d) : GR_OK;
    if (!rc)
        rc = gr_run_build(run, d);
    if (!rc)
        rc = gr_run_identity_make(run, d);
    if (rc) {
        gr_run_destroy(run);
        return rc;
    }
    *out = run;
    return GR_OK;
}

int gr_run_validate(const gr_run *run, gr_diag *d)
{
    if (run->no_plan) {
        const config_setting_t *ss = config_lookup(&run->sc->cfg, "stages");
        return gr_diag_set(d, GR_ERR_INVALID, "%s: nothing to run: give time.duration (s) or a "
                           "stages list%s", run->sc->path, ss ? " (stages is empty)" : "");
    }
    return GR_OK;
}

void gr_run_destroy(gr_run *run)
{
    if (!run)
        return;
    for (int k = 0; k < run->nobs; k++)
        if (run->obs[k].ops->destroy)
            run->obs[k].ops->destroy(run->obs[k].self);
    gr_walls_csv_close(run->csv);
    gr_frames_free(&run->frames);
    gr_sim_destroy(run->sim);
    for (int k = 0; k < run->nstages; k++)
        free(run->stages[k].name);
    free(run->stages);
    free(run->wall_group);
    gr_sources_free(&run->src);
    free(run->identity);
    free(run->flat);
    free(run->accepted);
    free(run);
}

int gr_run_observe(gr_run *run, const gr_observer *ops, void *self, gr_diag *d)
{
    if (run->nobs == GR_MAX_OBSERVERS) {
        if (ops->destroy)
            ops->destroy(self);
        return gr_diag_set(d, GR_ERR_INVALID, "at most %d observers follow a run",
                           GR_MAX_OBSERVERS);
    }
    run->obs[run->nobs++] = (gr_obs){ops, self};
    return GR_OK;
}

gr_sim *gr_run_sim(gr_run *run) { return run->sim; }
const gr_scenario *gr_run_scenario(const gr_run *run) { return run->sc; }
const char *gr_run_out_dir(const gr_run *run) { return run->opt.out_dir; }
FILE *gr_run_log(const gr_run *run) { return run->log; }
int gr_run_stage_count(const gr_run *run) { return run->nstages; }
double gr_run_stage_start(const gr_run *run) { return run->stage_t0; }

const char *gr_run_title(const gr_run *run)
{
    const char *title = NULL;
    config_lookup_string(&run->sc->cfg, "title", &title);
    return title ? title : run->sc->path;
}

const char *gr_run_stage_name(const gr_run *run, int k)
{
    return k >= 0 && k < run->nstages ? run->stages[k].name : NULL;
}

double gr_run_stage_duration(const gr_run *run, int k)
{
    return k >= 0 && k < run->nstages ? run->stages[k].duration : 0;
}

void gr_run_loop_time(const gr_run *run, double *wall, double *cpu, double *psteps)
{
    *wall = run->loop_wall;
    *cpu = run->loop_cpu;
    *psteps = run->loop_psteps;
}

/* what `granite run` will do about wall totals: walls.csv, or an observer that reads them;
 * an embedding program that writes no output folder always gets them (gr_sim_wall_stats) */
static const char *wall_measurement(const gr_run *run)
{
    if (!run->nwalls)
        return "";
    if (run->walls_csv)
        return " wall-measurement(walls.csv)";
    bool obs = false;
    for (int k = 0; k < run->nobs; k++)
        obs |= run->obs[k].ops->needs_wall_totals != 0;
    return obs ? " wall-measurement(figures)" : "";
}

void gr_run_describe(const gr_run *run, FILE *f)
{
    const gr_sim *sim = run->sim;
    fprintf(f, "scenario   %s\n", run->sc->path);
    fprintf(f, "dimension  %d\nparticles  %zu\nmaterials  %d\n", run->dim, gr_sim_count(sim),
            run->nmats);
    for (int k = 0; k < run->nmats; k++)
        fprintf(f, "  %-12s density %g kg/m^3, E %g Pa, nu %g\n", run->mats[k].name,
                run->mats[k].density, run->mats[k].young, run->mats[k].poisson);
    const char *integ = run->integrator ? "symplectic Euler" : "velocity Verlet";
    if (isfinite(run->rayleigh))
        fprintf(f, "time step  %g s (%.3f of the Rayleigh time %g s), %s\n", run->dt,
                run->dt / run->rayleigh, run->rayleigh, integ);
    else
        fprintf(f, "time step  %g s (no particles: no Rayleigh time), %s\n", run->dt, integ);
    fprintf(f, "contact chain (particle-particle):\n");
    gr_chain_describe(gr_sim_chain(sim), f, "  ");
    for (int k = 0; k < run->nwalls; k++) {
        const gr_slot *sl = gr_sim_wall_slot(sim, k);
        bool own;
        const gr_chain *ch = gr_sim_wall_chain(sim, k, &own);
        fprintf(f, "wall %s: boundary %s %s  %s\n", gr_sim_wall_name(sim, k), sl->desc->name,
                sl->desc->version, sl->file);
        gr_slot_describe_values(sl, f, "");
        if (own)
            gr_chain_describe(ch, f, "  ");
        else
            fprintf(f, "  (particle-particle chain)\n");
    }
    gr_sim_describe_fields(sim, f);
    gr_sim_describe_passes(sim, wall_measurement(run), f);
    fprintf(f, "stages    ");
    for (int k = 0; k < run->nstages; k++)
        fprintf(f, " %s(%g s)", run->stages[k].name, run->stages[k].duration);
    fprintf(f, "\n");
}

/* ---- sharing a packing between runs of different laws (granite ab) -------------------- */

int gr_run_packing_stage(const gr_run *run)
{
    for (int k = run->nstages - 1; k >= 0; k--)
        if (run->stages[k].cache)
            return k;
    return -1;
}

static int same_stages(const gr_run *run, const gr_run *from, gr_diag *d)
{
    if (from->nstages != run->nstages)
        return gr_diag_set(d, GR_ERR_INVALID, "%s has %d stages, %s %d: a run continues "
                           "another's state only over the same stages", from->sc->path,
                           from->nstages, run->sc->path, run->nstages);
    for (int k = 0; k < run->nstages; k++)
        if (strcmp(run->stages[k].name, from->stages[k].name))
            return gr_diag_set(d, GR_ERR_INVALID, "stage %d is '%s' in one run and '%s' in "
                               "the other: a run continues another's state only over the "
                               "same stages", k + 1, from->stages[k].name,
                               run->stages[k].name);
    return GR_OK;
}

int gr_run_adopt(gr_run *run, const gr_run *from, gr_diag *d)
{
    if (run->started || run->resumed || gr_sim_steps(run->sim) != 0)
        return gr_diag_set(d, GR_ERR_INVALID, "a run takes another's state only before it "
                           "starts");
    int rc = same_stages(run, from, d);
    if (rc)
        return rc;
    if (from->stage >= run->nstages)
        return gr_diag_set(d, GR_ERR_INVALID, "%s has run every stage: nothing is left to "
                           "run from its state", from->sc->path);
    char what[600];
    snprintf(what, sizeof what, "the state of %s before stage '%s'", from->sc->path,
             from->stages[from->stage].name);
    if ((rc = gr_sim_adopt(run->sim, from->sim, what, d)))
        return rc;
    run->stage = from->stage;
    run->stage_t0 = from->stage_t0;
    run->adopted = true;
    fprintf(run->log, "granite: starting from %s (%zu particles, t = %g s)\n", what,
            gr_sim_count(run->sim), gr_sim_time(run->sim));
    return GR_OK;
}
