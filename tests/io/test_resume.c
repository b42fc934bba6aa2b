/* Checkpoint and restart through the CLI. A run killed with SIGKILL part-way (after it has
 * written a few periodic checkpoints, so walls.csv and the frames have gone on past the last
 * one) and continued with `granite run --resume DIR` ends with exactly the files of the run
 * that was never stopped: walls.csv, every particles_NNNNN.vtp, particles.pvd and the final
 * checkpoint, byte for byte. The comparison is exact, not a tolerance: the resumed run must
 * rebuild the same neighbour list, history and clocks, so any difference is a bug. SIGINT
 * and SIGTERM finish the step, save a checkpoint and exit with 130 and 143. Both runs use
 * the same worker count (GRANITE_THREADS=2), which is what makes them comparable. */
#include "support.h"

#include <errno.h>
#include <stdint.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

/* A reduced belt scene: packing with the belts still, then loading; contact history in
 * every slot (coulomb spring, rolling), per-stage wall overrides, deletion above a height,
 * a cached stage, output every 0.02 s and checkpoints every 0.05 s (so rows and frames are
 * written between checkpoints, and a resume must drop and rewrite them). About 2 s of CPU. */
static const char *SCENE =
    "dimension = 2;\n"
    "gravity = [0.0, -9.81];\n"
    "materials = ( { name = \"glass\"; density = 2500.0; E = 1.0e7; nu = 0.25; } );\n"
    "contact = { normal = { law = \"hertz\"; }; damping = { law = \"tsuji\"; e = 0.5; };\n"
    "  tangential = { law = \"coulomb\"; mu = 0.5774; }; rolling = { law = \"a\"; mu_r = 0.3; };"
    " };\n"
    "walls = (\n"
    "  { name = \"AB\"; law = \"belt\"; point = [-0.05, 0.0]; normal = [1.0, 0.0]; speed = 0.05; },\n"
    "  { name = \"BC\"; law = \"belt\"; point = [0.0, 0.0]; normal = [0.0, 1.0]; speed = 0.05;\n"
    "    measure_length = 0.1; },\n"
    "  { name = \"CD\"; law = \"belt\"; point = [0.05, 0.0]; normal = [-1.0, 0.0]; speed = 0.05; }\n"
    ");\n"
    "particles = ( { generator = \"random\"; count = 300; min = [-0.05, 0.0]; max = [0.05, 0.2];\n"
    "  radius = [0.002, 0.003]; seed = 7; material = \"glass\"; } );\n"
    "time = { step = \"auto\"; fraction = 0.2; };\n"
    "output = { every = 0.02; checkpoint_every = 0.05; };\n"
    "study = { name = \"belt_vortex\"; snapshots = 3; picture_size = [200, 150]; };\n"
    "stages = (\n"
    "  { name = \"packing\"; duration = 0.3; delete_above = 0.06; layers = 4; cache = true;\n"
    "    walls = { AB = { speed = 0.0; }; BC = { speed = 0.0; }; CD = { speed = 0.0; }; }; },\n"
    "  { name = \"loading\"; duration = 0.2; }\n"
    ");\n";

static const char *scene_path(void)
{
    static char path[600];
    if (!path[0])
        snprintf(path, sizeof path, "%s", t_write("resume.cfg", SCENE));
    return path;
}

/* one temporary folder for the whole test (t_tmpdir makes a new one per call) */
static const char *base(void)
{
    static char dir[300];
    if (!dir[0])
        snprintf(dir, sizeof dir, "%s", t_tmpdir());
    return dir;
}

static char env_buf[800];

static const char *run_env(void)
{
    snprintf(env_buf, sizeof env_buf, "GRANITE_THREADS=2 GRANITE_NO_CACHE=1 "
             "GRANITE_CACHE_DIR=%s/cache", base());
    return env_buf;
}

/* the uninterrupted run, once */
static const char *reference(void)
{
    static char dir[400];
    if (dir[0])
        return dir;
    snprintf(dir, sizeof dir, "%s/full", base());
    char args[1200], *out;
    snprintf(args, sizeof args, "run %s -o %s -q", scene_path(), dir);
    int rc = t_cli(run_env(), args, &out);
    if (rc)
        fail_msg("uninterrupted run failed (%d):\n%s", rc, out);
    free(out);
    return dir;
}

/* `granite run SCENE -o dir -q` as a child, for signals */
static pid_t spawn_run(const char *dir)
{
    char log[600];
    snprintf(log, sizeof log, "%s.log", dir);
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        setenv("GRANITE_THREADS", "2", 1);
        setenv("GRANITE_NO_CACHE", "1", 1);
        char cache[400];
        snprintf(cache, sizeof cache, "%s/cache", base());
        setenv("GRANITE_CACHE_DIR", cache, 1);
        setenv("GRANITE_PLUGIN_PATH", "", 1);
        setenv("LTDL_LIBRARY_PATH", "", 1);
        FILE *f = freopen(log, "w", stderr);
        (void)f;
        alarm(120);   /* kept across exec: a run that never ends is killed by SIGALRM */
        execl(GR_CLI, "granite", "run", scene_path(), "-o", dir, "-q", (char *)NULL);
        _exit(127);
    }
    return pid;
}

static void sleep_ms(long ms)
{
    struct timespec ts = {ms / 1000, (ms % 1000) * 1000000L};
    nanosleep(&ts, NULL);
}

/* the simulated time a checkpoint holds (the header's time field, after the 8-byte magic
 * and 40 bytes of counts; see docs/stability.md), or -1 while there is none */
static double checkpoint_time(const char *path)
{
    FILE *f = fopen(path, "rb");
    double t = -1;
    if (!f)
        return -1;
    if (fseek(f, 48, SEEK_SET) || fread(&t, sizeof t, 1, f) != 1)
        t = -1;
    fclose(f);
    return t;
}

/* the walls.csv length a checkpoint recorded (header offset 120, docs/stability.md) */
static long checkpoint_csv_bytes(const char *path)
{
    FILE *f = fopen(path, "rb");
    uint64_t n = 0;
    if (!f)
        return -1;
    if (fseek(f, 120, SEEK_SET) || fread(&n, sizeof n, 1, f) != 1)
        n = 0;
    fclose(f);
    return (long)n;
}

/* wait until the run has saved a checkpoint at t >= t_min (renamed into place, so a read
 * sees a whole file) */
static void wait_checkpoint(const char *dir, pid_t pid, double t_min)
{
    char path[600];
    snprintf(path, sizeof path, "%s/checkpoint.ckpt", dir);
    double t = -1;
    for (int k = 0; k < 60000 && t < t_min; k++) {
        int status;
        if (waitpid(pid, &status, WNOHANG) == pid)
            fail_msg("the run ended (status %d) before a checkpoint at t >= %g s", status,
                     t_min);
        sleep_ms(2);
        t = checkpoint_time(path);
    }
    if (t < t_min)
        fail_msg("no checkpoint at t >= %g s appeared in %s", t_min, path);
    print_message("checkpoint at t = %g s in %s\n", t, dir);
}

static int file_size(const char *path)
{
    struct stat st;
    return stat(path, &st) ? -1 : (int)st.st_size;
}

static void same_file(const char *a_dir, const char *b_dir, const char *name)
{
    char pa[700], pb[700];
    snprintf(pa, sizeof pa, "%s/%s", a_dir, name);
    snprintf(pb, sizeof pb, "%s/%s", b_dir, name);
    int na = file_size(pa), nb = file_size(pb);
    if (na < 0 || nb < 0)
        fail_msg("%s missing (%d, %d bytes)", name, na, nb);
    char *a = t_read(pa), *b = t_read(pb);
    if (na != nb || memcmp(a, b, (size_t)na) != 0)
        fail_msg("%s differs between the uninterrupted and the resumed run (%d vs %d bytes)",
                 name, na, nb);
    free(a);
    free(b);
}

/* The checkpoints of two runs of one scene: equal byte for byte but for the run's id in
 * the run record (the 16 hex digits after "id " in its identity section, docs/stability.md)
 * and so the checksum. A resumed run keeps its own id (its run.args'). */
static void same_checkpoint(const char *a_dir, const char *b_dir)
{
    char pa[700], pb[700];
    snprintf(pa, sizeof pa, "%s/checkpoint.ckpt", a_dir);
    snprintf(pb, sizeof pb, "%s/checkpoint.ckpt", b_dir);
    int na = file_size(pa), nb = file_size(pb);
    if (na < 0 || na != nb)
        fail_msg("checkpoint.ckpt sizes differ (%d vs %d bytes)", na, nb);
    char *a = t_read(pa), *b = t_read(pb);
    size_t id = 0;
    for (size_t k = 0; k + 15 < (size_t)na; k++)   /* the last identity section */
        if (!memcmp(a + k, "IDEN", 4) && !memcmp(a + k + 12, "id ", 3))
            id = k + 15;
    assert_true(id > 0 && id + 16 + 8 <= (size_t)na);
    memcpy(b + id, a + id, 16);
    if (memcmp(a, b, (size_t)na - 8) != 0)
        fail_msg("checkpoint.ckpt differs between the uninterrupted and the resumed run beyond "
                 "the run id");
    free(a);
    free(b);
}

/* every output of the resumed run equals the uninterrupted run's: the files the run
 * writes as it goes and the study's records of the loading stage (tracks, figures, report) */
static void same_outputs(const char *a_dir, const char *b_dir)
{
    static const char *const records[] = {"tracks.csv", "report.md", "fig4_trajectories.png",
                                          "fig5_stresses.png", "fig3_layers_0.png",
                                          "fig3_layers_1.png", "fig3_layers_2.png"};
    for (size_t k = 0; k < sizeof records / sizeof *records; k++)
        same_file(a_dir, b_dir, records[k]);
    same_file(a_dir, b_dir, "walls.csv");
    same_file(a_dir, b_dir, "particles.pvd");
    same_file(a_dir, b_dir, "contacts.pvd");
    same_checkpoint(a_dir, b_dir);
    int frames = 0;
    for (;; frames++) {
        char name[64], pa[700], pb[700];
        snprintf(name, sizeof name, "contacts_%05d.vtp", frames);
        snprintf(pa, sizeof pa, "%s/%s", a_dir, name);
        if (file_size(pa) >= 0)
            same_file(a_dir, b_dir, name);
        snprintf(name, sizeof name, "particles_%05d.vtp", frames);
        snprintf(pa, sizeof pa, "%s/%s", a_dir, name);
        snprintf(pb, sizeof pb, "%s/%s", b_dir, name);
        if (file_size(pa) < 0) {
            if (file_size(pb) >= 0)
                fail_msg("the resumed run wrote an extra frame %s", name);
            break;
        }
        same_file(a_dir, b_dir, name);
    }
    char csv[700];
    snprintf(csv, sizeof csv, "%s/walls.csv", a_dir);
    print_message("identical: walls.csv (%d bytes), particles.pvd, contacts.pvd, "
                  "checkpoint.ckpt (but for the run id), %d frames of particles and contacts, "
                  "tracks.csv, report.md and the figures\n", file_size(csv), frames);
    assert_true(frames > 20);
}

static void resume(const char *dir)
{
    char args[800], *out;
    snprintf(args, sizeof args, "run --resume %s -q", dir);
    int rc = t_cli(run_env(), args, &out);
    if (rc)
        fail_msg("resume failed (%d):\n%s", rc, out);
    assert_non_null(strstr(out, "resuming from"));
    free(out);
}

/* killed after a checkpoint at t >= t_min, once walls.csv has gone on past it */
static void kill9_after(const char *name, double t_min)
{
    const char *full = reference();
    char dir[400], csv[500], csv_full[500];
    snprintf(dir, sizeof dir, "%s/%s", base(), name);
    snprintf(csv_full, sizeof csv_full, "%s/walls.csv", full);
    pid_t pid = spawn_run(dir);
    char ckpt[500];
    snprintf(ckpt, sizeof ckpt, "%s/checkpoint.ckpt", dir);
    snprintf(csv, sizeof csv, "%s/walls.csv", dir);
    wait_checkpoint(dir, pid, t_min);
    /* kill once walls.csv has rows past the checkpoint: the resumed run must drop them */
    for (int k = 0; k < 60000 && file_size(csv) <= checkpoint_csv_bytes(ckpt); k++)
        sleep_ms(1);
    kill(pid, SIGKILL);
    int status;
    waitpid(pid, &status, 0);
    if (!WIFSIGNALED(status) || WTERMSIG(status) != SIGKILL)
        fail_msg("the run was not killed mid-way (status %d)", status);
    print_message("killed at checkpoint t = %g s with walls.csv at %d bytes, %ld of them saved "
                  "(the whole run writes %d)\n", checkpoint_time(ckpt), file_size(csv),
                  checkpoint_csv_bytes(ckpt), file_size(csv_full));
    assert_true(file_size(csv) > checkpoint_csv_bytes(ckpt));
    assert_true(checkpoint_time(ckpt) >= t_min);
    resume(dir);
    same_outputs(full, dir);
}

/* in the packing stage: the stage's cache, deletion and colouring still ahead */
static void kill9_then_resume(void **state)
{
    (void)state;
    kill9_after("killed", 0.05);
}

/* in the loading stage (0.3 s to 0.5 s), which the study records: its samples, tracks and
 * snapshots up to the checkpoint come back from it, so the records equal the whole run's */
static void kill9_in_recorded_stage(void **state)
{
    (void)state;
    kill9_after("killed_recording", 0.36);
}

static void signal_then_resume(int sig, int want_rc)
{
    const char *full = reference();
    char dir[400], log[500];
    snprintf(dir, sizeof dir, "%s/sig%d", base(), sig);
    pid_t pid = spawn_run(dir);
    wait_checkpoint(dir, pid, 0.05);
    kill(pid, sig);
    int status;
    waitpid(pid, &status, 0);
    snprintf(log, sizeof log, "%s.log", dir);
    char *text = t_read(log);
    print_message("signal %d: exit status %d, said: %s", sig,
                  WIFEXITED(status) ? WEXITSTATUS(status) : -1, text);
    assert_true(WIFEXITED(status));
    assert_int_equal(WEXITSTATUS(status), want_rc);
    assert_non_null(strstr(text, "interrupted"));
    assert_non_null(strstr(text, "--resume"));
    free(text);
    resume(dir);
    same_outputs(full, dir);
}

static void sigint_saves_and_exits_130(void **state)
{
    (void)state;
    signal_then_resume(SIGINT, 130);
}

static void sigterm_saves_and_exits_143(void **state)
{
    (void)state;
    signal_then_resume(SIGTERM, 143);
}

/* a finished run resumes to nothing: exit 0, no file changes */
static void resume_finished_run_is_noop(void **state)
{
    (void)state;
    const char *full = reference();
    char copy[400], cmd[1200];
    snprintf(copy, sizeof copy, "%s/again", base());
    snprintf(cmd, sizeof cmd, "cp -r %s %s", full, copy);
    assert_int_equal(system(cmd), 0);
    resume(copy);
    same_outputs(full, copy);
    same_file(full, copy, "checkpoint.ckpt");   /* its own id: exactly the same file */
}

/* an image of every file of a folder, to show a refused resume touched none */
static char *folder_image(const char *dir)
{
    char cmd[1600], path[700];
    snprintf(path, sizeof path, "%.600s.image", dir);
    snprintf(cmd, sizeof cmd, "cd '%s' && for f in $(ls | sort); do echo \"== $f\"; "
             "cksum < \"$f\"; done > '%s'", dir, path);
    assert_int_equal(system(cmd), 0);
    return t_read(path);
}

/* run.args of dir naming another scenario file (for an edited copy of the scene) */
static void point_run_args_at(const char *dir, const char *scenario)
{
    char path[600], *text;
    snprintf(path, sizeof path, "%s/run.args", dir);
    text = t_read(path);
    assert_non_null(text);
    char *line = strstr(text, "\nscenario ");
    assert_non_null(line);
    char *end = strchr(line + 1, '\n');
    FILE *f = fopen(path, "w");
    fprintf(f, "%.*s\nscenario %s%s", (int)(line - text), text, scenario, end);
    fclose(f);
    free(text);
}

/* the run's identity: a checkpoint of another run of the same scene is refused, and so is
 * a scenario edited since, unless --accept-changes, which run.args then records */
static void resume_checks_identity(void **state)
{
    (void)state;
    const char *full = reference();
    char other[400], copy[400], cmd[2000], args[1400], *out;
    snprintf(other, sizeof other, "%s/other", base());
    snprintf(args, sizeof args, "run %s -o %s -q", scene_path(), other);   /* the same scene */
    assert_int_equal(t_cli(run_env(), args, &out), 0);
    free(out);
    snprintf(copy, sizeof copy, "%s/foreign", base());
    snprintf(cmd, sizeof cmd, "cp -r %s %s && cp %s/checkpoint.ckpt %s/", full, copy, other,
             copy);
    assert_int_equal(system(cmd), 0);
    char *before = folder_image(copy);
    snprintf(args, sizeof args, "run --resume %s -q", copy);
    int rc = t_cli(run_env(), args, &out);
    print_message("another run's checkpoint: exit %d: %s", rc, out);
    assert_int_equal(rc, 3);
    assert_non_null(strstr(out, "the checkpoint belongs to another run"));
    free(out);
    char *after = folder_image(copy);
    assert_string_equal(before, after);   /* walls.csv not cut back, nothing written */
    free(before);
    free(after);

    /* the scenario edited: gravity, friction, the particle count and a belt's speed */
    snprintf(copy, sizeof copy, "%s/edited", base());
    snprintf(cmd, sizeof cmd, "cp -r %s %s", full, copy);
    assert_int_equal(system(cmd), 0);
    char *text = strdup(SCENE), *p;
    assert_non_null(p = strstr(text, "-9.81"));
    memcpy(p, "-9.00", 5);
    assert_non_null(p = strstr(text, "mu = 0.5774"));
    memcpy(p, "mu = 0.4000", 11);
    assert_non_null(p = strstr(text, "count = 300"));
    memcpy(p, "count = 299", 11);
    assert_non_null(p = strstr(text, "speed = 0.05; },\n  { name = \"BC\""));
    memcpy(p, "speed = 0.06", 12);
    point_run_args_at(copy, t_write("edited.cfg", text));
    free(text);
    before = folder_image(copy);
    snprintf(args, sizeof args, "run --resume %s -q", copy);
    rc = t_cli(run_env(), args, &out);
    print_message("edited scenario: exit %d: %s", rc, out);
    assert_int_equal(rc, 3);
    assert_non_null(strstr(out, "the scenario changed since the checkpoint was written: "));
    assert_non_null(strstr(out, "gravity = [0, -9.81] -> [0, -9]"));
    assert_non_null(strstr(out, "contact.tangential.mu = 0.5774 -> 0.4"));
    assert_non_null(strstr(out, "particles.[0].count = 300 -> 299"));
    assert_non_null(strstr(out, "walls.AB.speed = 0.05 -> 0.06"));
    assert_non_null(strstr(out, "--accept-changes"));
    free(out);
    after = folder_image(copy);
    assert_string_equal(before, after);
    free(before);
    free(after);
    snprintf(args, sizeof args, "run --resume %s -q --accept-changes", copy);
    rc = t_cli(run_env(), args, &out);
    print_message("accepted: exit %d: %s", rc, out);
    assert_int_equal(rc, 0);
    assert_non_null(strstr(out, "resuming with a changed scenario (accepted)"));
    free(out);
    snprintf(cmd, sizeof cmd, "%s/run.args", copy);
    text = t_read(cmd);
    print_message("run.args after: %s", text);
    assert_non_null(strstr(text, "\naccepted "));
    assert_non_null(strstr(text, "gravity = [0, -9.81] -> [0, -9]"));
    free(text);
    /* accepted once, the run now is the edited one: a second resume has nothing to say */
    snprintf(args, sizeof args, "run --resume %s -q", copy);
    assert_int_equal(t_cli(run_env(), args, &out), 0);
    free(out);
}

/* refusals: a corrupt checkpoint, a folder that is no run, extra arguments */
static void resume_refusals(void **state)
{
    (void)state;
    const char *full = reference();
    char copy[400], cmd[1200], args[1400], path[600], *out;
    snprintf(copy, sizeof copy, "%s/corrupt", base());
    snprintf(cmd, sizeof cmd, "cp -r %s %s", full, copy);
    assert_int_equal(system(cmd), 0);
    snprintf(path, sizeof path, "%s/checkpoint.ckpt", copy);
    FILE *f = fopen(path, "r+b");
    assert_non_null(f);
    fseek(f, 200, SEEK_SET);
    int c = fgetc(f);
    fseek(f, 200, SEEK_SET);
    fputc(c ^ 0x10, f);
    fclose(f);
    snprintf(args, sizeof args, "run --resume %s -q", copy);
    int rc = t_cli(run_env(), args, &out);
    print_message("corrupt checkpoint: exit %d: %s", rc, out);
    assert_int_equal(rc, 3);
    assert_non_null(strstr(out, "checksum mismatch"));
    free(out);
    same_file(full, copy, "walls.csv");   /* refused before the output was touched */

    snprintf(args, sizeof args, "run --resume %s/nothing-here", base());
    rc = t_cli(run_env(), args, &out);
    print_message("no run folder: exit %d: %s", rc, out);
    assert_int_equal(rc, 5);
    assert_non_null(strstr(out, "run.args"));
    free(out);

    snprintf(args, sizeof args, "run %s --resume %s", scene_path(), copy);
    rc = t_cli(run_env(), args, &out);
    assert_int_equal(rc, 2);
    free(out);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(kill9_then_resume),
        cmocka_unit_test(kill9_in_recorded_stage),
        cmocka_unit_test(sigint_saves_and_exits_130),
        cmocka_unit_test(sigterm_saves_and_exits_143),
        cmocka_unit_test(resume_finished_run_is_noop),
        cmocka_unit_test(resume_refusals),
        cmocka_unit_test(resume_checks_identity),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
