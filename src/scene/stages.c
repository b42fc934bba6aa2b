/* The stage loop: every stage of the scenario in turn, its wall overrides at the start, the
 * steps until its duration (or an early end on kinetic energy), output instants (files,
 * then the observers), periodic checkpoints and the one a signal asks for, progress, and
 * at its end the deletions, the colouring and the packing cache. */
#include "scene/scene.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define WHERE(s) gr_sc_where(run->sc, (s), where, sizeof where)

/* ---- wall overrides ------------------------------------------------------------------- */

/* A stage may change a wall's parameters (belts still while packing): the wall's values are
 * parsed again with the stage's given values on top, and the plugin is created anew. */
static int wall_instance(gr_run *run, int q, const config_setting_t *over, void **self,
                         gr_value **vals, int *nvals, gr_diag *d)
{
    char who[300], where[600];
    const gr_plugin *pl = gr_sim_wall_plugin(run->sim, q);
    const char *file = run->sc->path;
    snprintf(who, sizeof who, "boundary '%s' (wall '%s')", pl->name,
             gr_sim_wall_name(run->sim, q));
    gr_value *base, *top;
    int nb, nt;
    int rc = gr_params_parse(pl, pl->params, run->wall_group[q], "law,name,material,contact", file,
                             who, 0, &base, &nb, d);
    if (rc)
        return rc;
    if ((rc = gr_params_parse(pl, pl->params, over, NULL, file, who, 1, &top, &nt, d))) {
        gr_values_free(base, nb);
        return rc;
    }
    for (int k = 0; k < nb; k++)
        if (top[k].given) {
            free((void *)base[k].vec);
            base[k] = top[k];
            top[k].vec = NULL;
        }
    gr_values_free(top, nt);
    gr_params p = {.spec = pl->params, .v = base, .n = nb, .dim = run->dim,
                   .normal_exponent = 1.5,
                   .where = WHERE(over ? over : run->wall_group[q])};
    *self = NULL;
    rc = pl->create(&p, self, d);
    if (rc) {
        gr_values_free(base, nb);
        return rc;
    }
    *vals = base;
    *nvals = nb;
    return GR_OK;
}

/* names first, so a typo is an error, not a no-op */
static int stage_wall_names(const gr_run *run, const config_setting_t *over, gr_diag *d)
{
    char where[600];
    int n = over ? config_setting_length(over) : 0;
    if (over && !config_setting_is_group(over))
        return gr_diag_set(d, GR_ERR_INVALID, "%s: a stage's walls must be a group of walls by "
                           "name (walls = { AB = { speed = 0.0; }; })", WHERE(over));
    for (int k = 0; k < n; k++) {
        const config_setting_t *o = config_setting_get_elem(over, (unsigned)k);
        const char *name = config_setting_name(o);
        int found = 0;
        for (int q = 0; name && q < run->nwalls; q++)
            found |= !strcmp(gr_sim_wall_name(run->sim, q), name);
        if (!found)
            return gr_diag_set(d, GR_ERR_INVALID, "%s: stage names unknown wall '%s'", WHERE(o),
                               name ? name : "?");
    }
    return GR_OK;
}

int gr_run_apply_stage_walls(gr_run *run, const config_setting_t *over, gr_diag *d)
{
    int rc = stage_wall_names(run, over, d);
    /* each stage starts from the walls' own values: overrides do not leak into the next */
    for (int q = 0; !rc && q < run->nwalls; q++) {
        const char *name = gr_sim_wall_name(run->sim, q);
        void *self;
        gr_value *v;
        int nv;
        rc = wall_instance(run, q, over ? config_setting_get_member(over, name) : NULL, &self,
                           &v, &nv, d);
        if (!rc)
            gr_sim_wall_rebind(run->sim, q, self, v, nv);
    }
    return rc;
}

/* every stage's overrides parsed and their plugins made (then dropped) when the run is
 * created: a typo in the last stage's walls used to surface at that stage's start, after
 * run.args, walls.csv and the checkpoint of an earlier run had been overwritten */
int gr_run_check_stage_walls(gr_run *run, gr_diag *d)
{
    for (int k = 0; k < run->nstages; k++) {
        const config_setting_t *over = run->stages[k].walls;
        int rc = over ? stage_wall_names(run, over, d) : GR_OK;
        for (int q = 0; !rc && over && q < run->nwalls; q++) {
            const config_setting_t *o = config_setting_get_member(over,
                                                                  gr_sim_wall_name(run->sim, q));
            void *self;
            gr_value *v;
            int nv;
            if (!o || (rc = wall_instance(run, q, o, &self, &v, &nv, d)))
                continue;
            const gr_plugin *pl = gr_sim_wall_plugin(run->sim, q);
            if (pl->destroy)
                pl->destroy(self);
            gr_values_free(v, nv);
        }
        if (rc)   /* the message names the override's file and line */
            return rc;
    }
    return GR_OK;
}

/* ---- output instants ------------------------------------------------------------------ */

static const char *stage_label(const gr_run *run)
{
    return run->stages[run->stage < run->nstages ? run->stage : run->nstages - 1].name;
}

/* the files of an output instant; never the same instant twice (stage boundaries meet
 * output instants) */
static int write_output(gr_run *run, gr_diag *d)
{
    double t = gr_sim_time(run->sim), dt = gr_sim_dt(run->sim);
    if (run->wrote_out && run->last_out == t)
        return GR_OK;
    while (run->next_out <= t + 0.5 * dt)
        run->next_out += run->out_every;
    run->wrote_out = true;
    run->last_out = t;
    if (!run->opt.out_dir)
        return GR_OK;
    int rc = gr_sim_check_output(run->sim, d);   /* the guards, before a byte is written */
    if (!rc && run->csv)
        rc = gr_walls_csv_write(run->csv, run->sim, stage_label(run), d);
    if (!rc && run->vtk)
        rc = gr_frames_write(&run->frames, run->sim, d);
    return rc;
}

/* every output instant: files, then the observers */
static int output_now(gr_run *run, gr_diag *d)
{
    int rc = write_output(run, d);
    for (int k = 0; !rc && k < run->nobs; k++)
        if (run->obs[k].ops->tick)
            rc = run->obs[k].ops->tick(run->obs[k].self, run, d);
    return rc;
}

/* what a viewer needs once: the walls and the ParaView script */
static int write_scene_files(gr_run *run, gr_diag *d)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/walls.vtp", run->opt.out_dir);
    int rc = run->nwalls ? gr_vtk_write_walls(run->sim, path, run->frames.format, d) : GR_OK;
    return rc ? rc : gr_paraview_script_write(run->opt.out_dir, run->dim,
                                              run->frames.contacts, d);
}

/* the output folder, walls.csv and the frame index, once a run starts */
static int open_outputs(gr_run *run, gr_diag *d)
{
    if (!run->resumed)   /* a resumed run keeps the instants the checkpoint had */
        run->next_out = gr_sim_time(run->sim);
    if (!run->opt.out_dir)
        return GR_OK;
    if (gr_io_mkdir_p(run->opt.out_dir))
        return gr_diag_set(d, GR_ERR_IO, "cannot create output folder %s: %s",
                           run->opt.out_dir, strerror(errno));
    int rc = GR_OK;
    if (run->resumed && run->vtk && run->frames.n > 0)
        rc = gr_frames_write_index(&run->frames, d);
    if (!rc && run->vtk && !run->resumed)
        rc = write_scene_files(run, d);
    /* wall totals are summed only for a reader: walls.csv or an observer */
    bool measure = run->walls_csv;
    for (int k = 0; k < run->nobs; k++)
        measure |= run->obs[k].ops->needs_wall_totals != 0;
    gr_sim_measure_walls(run->sim, measure);
    if (rc || !run->nwalls || !run->walls_csv)
        return rc;
    char path[4096];
    snprintf(path, sizeof path, "%s/walls.json", run->opt.out_dir);
    if ((rc = gr_walls_meta_write(path, run->sim, run->sc->path, d)))
        return rc;
    snprintf(path, sizeof path, "%s/walls.csv", run->opt.out_dir);
    return gr_walls_csv_open(path, run->resumed ? run->resume_csv : -1, &run->csv, d);
}

/* ---- checkpoints ---------------------------------------------------------------------- */

/* output.checkpoint_every: seconds of simulated time; by default a tenth of the stage */
static double checkpoint_period(const gr_run *run)
{
    return run->ckpt_every < 0 ? 0.1 * run->stages[run->stage].duration : run->ckpt_every;
}

/* instants counted from the stage start, so a resumed run keeps the same ones */
static void schedule_checkpoints(gr_run *run)
{
    double every = checkpoint_period(run);
    if (!(every > 0) || !run->opt.out_dir) {
        run->next_ckpt = INFINITY;
        return;
    }
    double t = gr_sim_time(run->sim), dt = gr_sim_dt(run->sim);
    double k = floor((t - run->stage_t0 + 0.5 * dt) / every) + 1;
    run->next_ckpt = run->stage_t0 + k * every;
}

void gr_run_clocks(const gr_run *run, int stage, gr_ckpt_run *c)
{
    *c = (gr_ckpt_run){.next_out = run->next_out, .stage_t0 = run->stage_t0,
                       .last_out = run->last_out, .stage = stage,
                       .wrote_out = run->wrote_out, .begun = run->begun == stage + 1,
                       .nthreads = (uint32_t)gr_sim_threads(run->sim),
                       .csv_bytes = (uint64_t)gr_walls_csv_bytes(run->csv),
                       .frame = run->frames.time ? run->frames.n : 0,
                       .frame_time = run->frames.time};
}

/* DIR/checkpoint.ckpt, after the guards: a bad state never replaces a good one */
static int write_checkpoint(gr_run *run, gr_diag *d)
{
    if (!run->opt.out_dir)
        return GR_OK;
    int rc = gr_sim_check_output(run->sim, d);
    char path[4096];
    snprintf(path, sizeof path, "%s/checkpoint.ckpt", run->opt.out_dir);
    gr_ckpt_run c;
    gr_run_clocks(run, run->stage, &c);
    unsigned char *rec = NULL;
    size_t nrec = 0;
    if (!rc)   /* the run's identity, scenario and observers travel with the state */
        rc = gr_run_record_make(run, &rec, &nrec, d);
    c.record = rec;
    c.record_n = nrec;
    if (!rc)
        rc = gr_checkpoint_write(run->sim, &c, path, d);
    free(rec);
    if (!rc)
        run->last_ckpt = gr_sim_time(run->sim);
    return rc;
}

/* the instants the run loop acts on, shared with must_settle() */
static bool due(const gr_run *run, double at)
{
    return gr_sim_time(run->sim) >= at - 0.5 * gr_sim_dt(run->sim);
}

static bool output_due(const gr_run *run) { return due(run, run->next_out); }
static bool ckpt_due(const gr_run *run) { return due(run, run->next_ckpt); }
static int stop_requested(const gr_run *run) { return run->opt.stop ? (int)*run->opt.stop : 0; }

/* periodic checkpoints, and the one a signal asks for before the run stops */
static int checkpoint_due(gr_run *run, gr_diag *d)
{
    int sig = stop_requested(run);
    if (!sig && !ckpt_due(run))
        return GR_OK;
    int rc = write_checkpoint(run, d);
    schedule_checkpoints(run);
    if (rc || !sig)
        return rc;
    long step = gr_sim_steps(run->sim);
    double t = gr_sim_time(run->sim);
    if (!run->opt.out_dir)
        return gr_diag_set(d, GR_ERR_INTERRUPTED, "interrupted (signal %d) at step %ld, t = %g "
                           "s (no output folder: nothing saved)", sig, step, t);
    return gr_diag_set(d, GR_ERR_INTERRUPTED, "interrupted (signal %d) at step %ld, t = %g s: "
                       "the state is saved in %s/checkpoint.ckpt; continue with granite run "
                       "--resume %s", sig, step, t, run->opt.out_dir, run->opt.out_dir);
}

/* a run stopped by a numerical failure says which checkpoint is still good */
static void name_last_checkpoint(const gr_run *run, gr_diag *d)
{
    size_t n = strlen(d->msg);
    if (d->status != GR_ERR_NUMERIC || !run->opt.out_dir || n + 1 >= sizeof d->msg)
        return;
    if (run->last_ckpt >= 0)
        snprintf(d->msg + n, sizeof d->msg - n, "; the last good checkpoint (t = %g s) is kept "
                 "in %s/checkpoint.ckpt", run->last_ckpt, run->opt.out_dir);
    else
        snprintf(d->msg + n, sizeof d->msg - n, "; no checkpoint was written before it");
}

int gr_run_resume(gr_run *run, const char *path, gr_diag *d)
{
    gr_ckpt_run c;
    run->resume_path = path;
    int rc = gr_checkpoint_read(run->sim, path, run->nstages, gr_run_record_accept, run, &c,
                                NULL, d);
    if (!rc)
        rc = gr_run_record_restore(run, c.record, (size_t)c.record_n, d);
    free(c.record);
    c.record = NULL;
    run->resume_path = NULL;
    if (rc) {
        gr_ckpt_run_free(&c);
        return rc;
    }
    run->resumed = true;
    run->stage = c.stage;
    run->stage_t0 = c.stage_t0;
    run->next_out = c.next_out;
    run->wrote_out = c.wrote_out;
    run->last_out = c.last_out;
    run->begun = c.begun ? c.stage + 1 : 0;
    run->resume_csv = (long)c.csv_bytes;
    run->resume_threads = (int)c.nthreads;
    free(run->frames.time);
    run->frames.time = c.frame_time;
    run->frames.n = c.frame;
    double t = gr_sim_time(run->sim);
    run->last_ckpt = t;
    int threads = gr_sim_threads(run->sim);
    if (run->resume_threads && run->resume_threads != threads)
        fprintf(run->log, "granite: warning: the run was started with %d worker threads and "
                "resumes with %d: it will not be bit-identical to an uninterrupted run\n",
                run->resume_threads, threads);
    fprintf(run->log, "granite: resuming from %s at t = %g s, step %ld (%s '%s')\n", path, t,
            gr_sim_steps(run->sim), run->stage < run->nstages ? "stage" : "finished after",
            stage_label(run));
    return GR_OK;
}

/* ---- stages --------------------------------------------------------------------------- */

static int observers_begin(gr_run *run, int resumed, gr_diag *d)
{
    int rc = GR_OK;
    for (int k = 0; !rc && k < run->nobs; k++)
        if (run->obs[k].ops->stage_begin)
            rc = run->obs[k].ops->stage_begin(run->obs[k].self, run, run->stage, resumed, d);
    return rc;
}

static int stage_begin(gr_run *run, gr_diag *d)
{
    gr_stage *st = &run->stages[run->stage];
    run->stage_t0 = gr_sim_time(run->sim);
    run->next_out = run->stage_t0;   /* output instants count from each stage's start */
    int rc = run->any_stage_walls ? gr_run_apply_stage_walls(run, st->walls, d) : GR_OK;
    if (!rc)   /* a settled packing is reordered once at the start */
        rc = gr_sim_reorder(run->sim, d);
    if (!rc)
        rc = gr_sim_check_escapes(run->sim, d);
    if (!rc)
        rc = gr_sim_ensure_forces(run->sim, d);
    if (!rc)
        rc = observers_begin(run, 0, d);
    run->begun = run->stage + 1;
    schedule_checkpoints(run);
    return rc;
}

/* a resumed run re-enters the stage it was saved in: the stage's wall parameters again,
 * but its clocks, output instants and forces come from the checkpoint */
static int stage_continue(gr_run *run, gr_diag *d)
{
    gr_stage *st = &run->stages[run->stage];
    int rc = run->any_stage_walls ? gr_run_apply_stage_walls(run, st->walls, d) : GR_OK;
    if (!rc)
        rc = observers_begin(run, 1, d);
    schedule_checkpoints(run);
    return rc;
}

/* an observer may want the stage's last instant as an output instant (a record's end) */
static bool end_tick_wanted(const gr_run *run)
{
    bool want = false;
    for (int k = 0; k < run->nobs; k++)
        if (run->obs[k].ops->end_tick)
            want |= run->obs[k].ops->end_tick(run->obs[k].self, run->stage) != 0;
    return want;
}

static int stage_end(gr_run *run, gr_diag *d)
{
    int rc = end_tick_wanted(run) ? output_now(run, d) : GR_OK;
    for (int k = 0; !rc && k < run->nobs; k++)
        if (run->obs[k].ops->stage_end)
            rc = run->obs[k].ops->stage_end(run->obs[k].self, run, run->stage, d);
    gr_stage *st = &run->stages[run->stage];
    if (!rc && st->has_delete_above) {
        size_t n = 0;
        if ((rc = gr_sim_delete_above(run->sim, st->delete_above, &n, d)))
            return rc;
        fprintf(run->log, "granite: stage '%s': deleted %zu particles above %g m, %zu remain\n",
                st->name, n, st->delete_above, gr_sim_count(run->sim));
    }
    if (!rc && st->layers > 0)
        gr_sim_colour_layers(run->sim, st->layers);
    /* Deleting particles invalidated the forces: they are evaluated again now, with the
     * walls of the stage that ends, so the next stage starts from the same forces whether
     * or not this state is saved to (or later loaded from) the packing cache. */
    if (!rc)
        rc = gr_sim_ensure_forces(run->sim, d);
    if (!rc && st->cache)
        rc = gr_run_cache_save(run, run->stage, d);
    return rc;
}

/* a stage ends at its duration, or early once the kinetic energy per particle is small */
static bool stage_time_up(const gr_run *run)
{
    const gr_stage *st = &run->stages[run->stage];
    return gr_sim_time(run->sim) - run->stage_t0 >= st->duration - 0.5 * gr_sim_dt(run->sim);
}

/* a stage that ends on kinetic energy tests it every 200 steps after its min_time */
static bool ke_test_due(const gr_run *run)
{
    const gr_stage *st = &run->stages[run->stage];
    return st->until_ke > 0 && gr_sim_time(run->sim) - run->stage_t0 >= st->min_time &&
           gr_sim_steps(run->sim) % 200 == 0;
}

static bool stage_done(const gr_run *run)
{
    if (stage_time_up(run))
        return true;
    size_t n = gr_sim_count(run->sim);
    if (ke_test_due(run) && n)
        return gr_sim_kinetic_energy(run->sim) / (double)n < run->stages[run->stage].until_ke;
    return false;
}

/* whether anything after the step just taken reads the particles: a caller's hook, an
 * output instant, a checkpoint (or a signal's), the stage's end test. Then the step's
 * deferred finish is done at once; otherwise the next step's first pass does it. */
static bool must_settle(const gr_run *run)
{
    return run->opt.on_step || stop_requested(run) || output_due(run) || ckpt_due(run) ||
           stage_time_up(run) || ke_test_due(run);
}

/* The contact network needs the pair forces of the states it writes; the pair pass keeps
 * them only when told, so it is told for a step after which the loop may write (an output
 * instant, the stage's end or its energy test), with the clocks that step will have.
 * Between stages (deletions, the next stage's start) recording stays on. */
static bool writes_contacts(const gr_run *run)
{
    return run->frames.contacts && run->opt.out_dir;
}

static void record_pairs_for_next_step(gr_run *run)
{
    if (!writes_contacts(run))
        return;
    const gr_stage *st = &run->stages[run->stage];
    double dt = gr_sim_dt(run->sim), t = gr_sim_time(run->sim) + dt;
    bool out = t >= run->next_out - 0.5 * dt;
    bool end = t - run->stage_t0 >= st->duration - 0.5 * dt;
    bool ke = st->until_ke > 0 && t - run->stage_t0 >= st->min_time &&
              (gr_sim_steps(run->sim) + 1) % 200 == 0;
    gr_sim_record_pair_forces(run->sim, out || end || ke);
}

static double clock_s(clockid_t id)
{
    struct timespec ts;
    clock_gettime(id, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double now(void) { return clock_s(CLOCK_MONOTONIC); }

/* "HH:MM:SS", "12d 03:04:05", or "> 10000 days" (a stiff scene's estimate of years once
 * overflowed the int hours and printed negative times) */
static const char *eta_text(double eta, char *buf, size_t n)
{
    if (!(eta < 1e4 * 86400.0)) {
        snprintf(buf, n, "> 10000 days");
        return buf;
    }
    long s = (long)(eta > 0 ? eta : 0), days = s / 86400;
    if (days)
        snprintf(buf, n, "%ldd %02ld:%02ld:%02ld", days, s / 3600 % 24, s / 60 % 60, s % 60);
    else
        snprintf(buf, n, "%02ld:%02ld:%02ld", s / 3600, s / 60 % 60, s % 60);
    return buf;
}

static void progress(gr_run *run, double *last, long *last_step, bool final)
{
    double t = now();
    if (!run->opt.progress || (!final && t - *last < (run->opt.progress == 2 ? 0.5 : 10.0)))
        return;
    const gr_sim *sim = run->sim;
    gr_stage *st = &run->stages[run->stage];
    long step = gr_sim_steps(sim);
    double rate = (double)(step - *last_step) / fmax(t - *last, 1e-9);
    double left = (st->duration - (gr_sim_time(sim) - run->stage_t0)) / gr_sim_dt(sim);
    char eta[40];
    fprintf(run->log, "%sstage %s  t = %.4f s  step %ld  %.3g steps/s  %.3g particle-steps/s"
            "  %zu contacts  ETA %s%s", run->opt.progress == 2 ? "\r" : "",
            st->name, gr_sim_time(sim), step, rate, rate * (double)gr_sim_count(sim),
            gr_sim_contact_count(sim), eta_text(rate > 0 ? left / rate : 0, eta, sizeof eta),
            run->opt.progress == 2 && !final ? "   " : "\n");
    fflush(run->log);
    *last = t;
    *last_step = step;
}

/* the steps of the current stage, until it is done or something fails */
static int stage_steps(gr_run *run, gr_diag *d)
{
    gr_sim *sim = run->sim;
    double last = now();
    long last_step = gr_sim_steps(sim);
    double loop0 = now(), cpu0 = clock_s(CLOCK_PROCESS_CPUTIME_ID);
    int rc = GR_OK;
    while (!rc && !stage_done(run)) {
        run->loop_psteps += (double)gr_sim_count(sim);
        record_pairs_for_next_step(run);
        rc = gr_sim_step_deferred(sim, d);
        if (!rc && must_settle(run))
            gr_sim_settle(sim);
        if (!rc && run->opt.on_step) {
            run->opt.on_step(sim, run->opt.user);
            gr_sim_positions_changed(sim);   /* the hook may have moved particles */
        }
        if (!rc && output_due(run))
            rc = output_now(run, d);
        if (!rc)
            rc = checkpoint_due(run, d);
        progress(run, &last, &last_step, false);
    }
    gr_sim_settle(sim);   /* the loop may have ended on an error after a deferred step */
    gr_sim_record_pair_forces(sim, writes_contacts(run));   /* for the stage's end */
    run->loop_wall += now() - loop0;
    run->loop_cpu += clock_s(CLOCK_PROCESS_CPUTIME_ID) - cpu0;
    progress(run, &last, &last_step, true);
    return rc;
}

static int run_stage(gr_run *run, gr_diag *d)
{
    bool cont = run->resumed && run->begun == run->stage + 1;
    run->resumed = false;
    int rc = cont ? stage_continue(run, d) : stage_begin(run, d);
    if (rc)
        return rc;
    gr_sim_positions_changed(run->sim);   /* loaded, generated or resumed: compare at once */
    if (!cont)   /* a resumed stage wrote its first instant before it was saved */
        rc = output_now(run, d);
    if (!rc)
        rc = stage_steps(run, d);
    return rc ? rc : stage_end(run, d);
}

/* the stages from the current one up to (not including) `until`; the first call loads the
 * packing cache (unless the run resumed or adopted a state) and opens the outputs */
static int execute_stages(gr_run *run, int until, gr_diag *d)
{
    int rc = GR_OK;
    if (!run->started) {
        run->last_ckpt = run->resumed ? run->last_ckpt : -1;
        /* the first stage's start evaluates the forces an output reads */
        gr_sim_record_pair_forces(run->sim, writes_contacts(run));
        rc = gr_run_validate(run, d);
        if (!rc && gr_sim_steps(run->sim) == 0 && !run->resumed && !run->adopted)
            rc = gr_run_cache_load(run, d);
        if (!rc)
            rc = open_outputs(run, d);
        run->started = true;
    }
    for (; !rc && run->stage < until; run->stage++)
        rc = run_stage(run, d);
    return rc;
}

int gr_run_execute_until(gr_run *run, int stages, gr_diag *d)
{
    int rc = execute_stages(run, stages < run->nstages ? stages : run->nstages, d);
    if (rc)
        name_last_checkpoint(run, d);
    return rc;
}

int gr_run_execute(gr_run *run, gr_diag *d)
{
    int rc = execute_stages(run, run->nstages, d);
    if (!rc)
        rc = write_output(run, d);
    if (!rc)   /* the finished state: a --resume of it has nothing left to do */
        rc = write_checkpoint(run, d);
    if (rc)
        name_last_checkpoint(run, d);
    return rc;
}
