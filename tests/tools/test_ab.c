/* `granite ab`: variants of --set overrides on paired replicates, through the CLI.
 * A small heap (scenarios/pile_rolling.cfg with 200 grains) for the statistics: identical
 * variants differ by exactly zero, model A's mu_r = 0.364 raises the angle of repose
 * significantly against mu_r = 0 over four seeds, a killed comparison resumed gives the same
 * tables as one never stopped. A small belt box for the shared packing: variants that change
 * only the laws start from the same packing (the same particles), one that changes the
 * material packs its own and the table says so. */
#include "support.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#define SCENE GR_SOURCE_DIR "/scenarios/pile_rolling.cfg"
#define BELT GR_SOURCE_DIR "/studies/belt_vortex/scenarios/belt_vortex_small.cfg"
#define HEAP SCENE " -s particles.[0].count=200 --threads 1 -q"

static void print_lines(const char *out)
{
    for (const char *line = out, *nl; line && *line; line = nl ? nl + 1 : NULL) {
        nl = strchr(line, '\n');   /* line by line: print_message truncates long text */
        print_message("%.*s\n", nl ? (int)(nl - line) : (int)strlen(line), line);
    }
}

/* runs granite ab ARGS -o DIR; fails the test unless it exits with 0 */
static void ab(const char *args, const char *dir)
{
    char cmd[4096], *out;
    snprintf(cmd, sizeof cmd, "ab %s -o %s", args, dir);
    int rc = t_cli(NULL, cmd, &out);
    if (rc) {
        print_lines(out);
        fail_msg("granite %s: exit %d", cmd, rc);
    }
    free(out);
}

static char *read_in(const char *dir, const char *name)
{
    char path[600];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    char *s = t_read(path);
    if (!s)
        fail_msg("%s was not written", path);
    return s;
}

/* field k (0-based) of the ab.csv row of observable obs and variant v, into buf */
static int csv_field(const char *csv, const char *obs, const char *v, int k, char *buf,
                     size_t n)
{
    char key[200];
    snprintf(key, sizeof key, "\n%s,", obs);
    for (const char *p = strstr(csv, key); p; p = strstr(p + 1, key)) {
        const char *line = p + 1, *end = strchr(line, '\n');
        char row[1024];
        snprintf(row, sizeof row, "%.*s", (int)(end ? end - line : (long)strlen(line)), line);
        /* the label is quoted and holds no comma; count fields */
        char *f[20];
        int nf = 0;
        for (char *q = row, *c; nf < 20; q = c + 1) {
            f[nf++] = q;
            if (!(c = strchr(q, ',')))
                break;
            *c = 0;
        }
        if (nf > 3 && !strcmp(f[3], v) && k < nf) {
            snprintf(buf, n, "%s", f[k]);
            return 0;
        }
    }
    return -1;
}

static double csv_num(const char *csv, const char *obs, const char *v, int k)
{
    char buf[64];
    if (csv_field(csv, obs, v, k, buf, sizeof buf))
        fail_msg("ab.csv has no row %s / %s", obs, v);
    return buf[0] ? strtod(buf, NULL) : NAN;
}

enum { F_N = 4, F_MEAN, F_HALF, F_WITHIN, F_NPAIRS, F_DIFF, F_DHALF, F_PT, F_PFLIP, F_SIG };

static void no_nan(const char *what, const char *text)
{
    for (const char *p = text; *p; p++)
        if (!strncasecmp(p, "nan", 3) || !strncasecmp(p, "inf", 3))
            fail_msg("%s holds '%.12s'", what, p);
}

static void usage_errors(void **state)
{
    (void)state;
    char *out;
    assert_int_equal(t_cli(NULL, "ab --help", &out), 0);
    assert_non_null(strstr(out, "usage: granite ab SCENARIO"));
    free(out);
    const struct {
        const char *args, *says;
        int rc;
    } bad[] = {
        {SCENE " a:contact.rolling.mu_r=0.1", "at least two variants", 2},
        {SCENE " a:mu_r b:x=1", "expected key=value", 2},
        {SCENE " :x=1 b:x=1", "expected NAME or NAME:key=value", 2},
        {SCENE " --a contact.rolling.mu_r=0 b", "unknown option '--a'", 2},
        {SCENE " a b --seeds 0", "--seeds needs a whole number in [1, 1000] (got '0')", 2},
        {SCENE " a b --threads x", "--threads needs a whole number", 2},
        {SCENE " a b --seeds", "--seeds needs a value", 2},
        {SCENE " a b --observe bogus", "unknown observable 'bogus'", 2},
        {SCENE " a b --observe sigma_n:XX", "'sigma_n:XX' names no wall of the scene "
         "(walls: floor)", 2},
        {SCENE " a b:contact.rolling.mu=1", "variant b: error:", 3},
        {SCENE " a b --preset soft", "unknown preset 'soft' (known: fast, stiff, paper)", 2},
    };
    const char *dir = t_tmpdir();
    for (size_t k = 0; k < sizeof bad / sizeof *bad; k++) {
        char args[2048];
        snprintf(args, sizeof args, "ab -o %s/out %s", dir, bad[k].args);
        int rc = t_cli(NULL, args, &out);
        if (rc != bad[k].rc || !strstr(out, bad[k].says))
            fail_msg("granite %s: exit %d, expected %d with '%s':\n%s", args, rc, bad[k].rc,
                     bad[k].says, out);
        free(out);
        char path[600];   /* refused before anything was written */
        snprintf(path, sizeof path, "%s/out", dir);
        struct stat st;
        if (stat(path, &st) == 0)
            fail_msg("granite %s wrote %s", args, path);
    }
    /* the scene's observables, by name */
    assert_int_equal(t_cli(NULL, "ab " SCENE " a b --observe list", &out), 0);
    assert_non_null(strstr(out, "repose"));
    assert_non_null(strstr(out, "default here: particles,repose,settle"));
    free(out);
}

/* law = "none" leaves the slot empty, also when --set turns off a law the file names */
static void none_empties_a_slot(void **state)
{
    (void)state;
    char *out;
    assert_int_equal(t_cli(NULL, "check " SCENE " --set contact.rolling.law=none", &out), 0);
    if (!strstr(out, "rolling    (none)"))
        fail_msg("rolling slot not empty:\n%s", out);
    free(out);
    assert_int_equal(t_cli(NULL, "check " SCENE, &out), 0);
    assert_non_null(strstr(out, "rolling    a "));
    free(out);
}

/* the same laws twice on paired replicates: every difference is exactly zero */
static void identical_variants(void **state)
{
    (void)state;
    const char *dir = t_tmpdir();
    ab(HEAP " a:contact.rolling.mu_r=0.2 b:contact.rolling.mu_r=0.2 --seeds 3", dir);
    char *csv = read_in(dir, "ab.csv"), *md = read_in(dir, "ab.md");
    char *runs = read_in(dir, "runs.csv");
    no_nan("ab.csv", csv);
    no_nan("ab.md", md);
    const char *obs[] = {"particles", "repose", "settle"};
    for (int k = 0; k < 3; k++) {
        if (csv_num(csv, obs[k], "b", F_NPAIRS) != 3)
            fail_msg("%s: not 3 pairs", obs[k]);
        if (csv_num(csv, obs[k], "b", F_DIFF) != 0 || csv_num(csv, obs[k], "b", F_DHALF) != 0)
            fail_msg("%s: identical variants differ", obs[k]);
        if (csv_num(csv, obs[k], "b", F_PT) != 1 || csv_num(csv, obs[k], "b", F_PFLIP) != 1)
            fail_msg("%s: p is not 1 for no difference", obs[k]);
        char sig[16];
        csv_field(csv, obs[k], "b", F_SIG, sig, sizeof sig);
        assert_string_equal(sig, "no");
    }
    /* the replicates are independent packings: the angle differs between seeds */
    if (!(csv_num(csv, "repose", "a", F_HALF) > 0))
        fail_msg("the three seeds gave the same angle of repose:\n%s", runs);
    assert_non_null(strstr(md, "| angle of repose | b | 3 | 0 ± 0 | +0 % | 1.0000 | 1.0000 | "
                               "no |"));
    free(csv);
    free(md);
    free(runs);
}

/* model A's rolling resistance steepens the heap: significant over four seeds */
static void rolling_raises_repose(void **state)
{
    (void)state;
    const char *dir = t_tmpdir();
    ab(HEAP " mu0:contact.rolling.mu_r=0 mu364:contact.rolling.mu_r=0.364 --seeds 4 --jobs 2",
       dir);
    char *csv = read_in(dir, "ab.csv"), *md = read_in(dir, "ab.md");
    print_lines(md);
    double a = csv_num(csv, "repose", "mu0", F_MEAN), b = csv_num(csv, "repose", "mu364", F_MEAN);
    double d = csv_num(csv, "repose", "mu364", F_DIFF), h = csv_num(csv, "repose", "mu364", F_DHALF);
    double p = csv_num(csv, "repose", "mu364", F_PT);
    print_message("angle of repose %.2f -> %.2f deg, paired difference %.2f +- %.2f, p = %.4g\n",
                  a, b, d, h, p);
    if (!(d - h > 0 && p < 0.05))
        fail_msg("mu_r = 0.364 does not raise the angle significantly: %g +- %g, p = %g", d, h,
                 p);
    /* four replicates: the exact sign-flip test can give no less than 2/16 */
    assert_true(fabs(csv_num(csv, "repose", "mu364", F_PFLIP) - 0.125) < 1e-12);
    char *png = read_in(dir, "ab.png");
    assert_memory_equal(png + 1, "PNG", 3);
    free(png);
    free(csv);
    free(md);
}

static int count_results(const char *dir)
{
    int n = 0;
    char path[700];
    for (int v = 0; v < 2; v++)
        for (int k = 0; k < 8; k++) {
            snprintf(path, sizeof path, "%s/runs/%c/seed-%d.result", dir, "ab"[v], k);
            n += access(path, F_OK) == 0;
        }
    return n;
}

/* killed with SIGKILL after its first result, then the same command: the same tables */
static void killed_and_resumed(void **state)
{
    (void)state;
    const char *args = HEAP " a:contact.rolling.mu_r=0 b:contact.rolling.mu_r=0.2 --seeds 8 "
                       "--jobs 1";
    char one[300], two[300], cmd[4096];
    snprintf(one, sizeof one, "%s", t_tmpdir());
    snprintf(two, sizeof two, "%s", t_tmpdir());
    ab(args, one);
    snprintf(cmd, sizeof cmd, "env GRANITE_PLUGIN_PATH= LTDL_LIBRARY_PATH= %s ab %s -o %s "
             ">/dev/null 2>&1 & pid=$!; n=0; while [ ! -e %s/runs/a/seed-0.result ] && "
             "[ $n -lt 600 ]; do sleep 0.05; n=$((n+1)); done; kill -9 $pid; wait $pid; "
             "exit 0", GR_CLI, args, two, two);
    assert_int_equal(system(cmd), 0);
    int kept = count_results(two);
    print_message("killed with %d of 16 runs finished\n", kept);
    if (kept < 1 || kept >= 16)
        fail_msg("the kill came at %d of 16 runs: nothing to resume", kept);
    char first[700];   /* a finished run is kept, not run again */
    snprintf(first, sizeof first, "%s/runs/a/seed-0.result", two);
    struct stat before, after;
    assert_int_equal(stat(first, &before), 0);
    ab(args, two);
    assert_int_equal(stat(first, &after), 0);
    assert_true(before.st_ino == after.st_ino && before.st_mtime == after.st_mtime);
    const char *files[] = {"ab.csv", "ab.md", "runs.csv"};
    for (int k = 0; k < 3; k++) {
        char *x = read_in(one, files[k]), *y = read_in(two, files[k]);
        if (strcmp(x, y))
            fail_msg("%s differs between the run never stopped and the resumed one:\n%s\n---\n"
                     "%s", files[k], x, y);
        free(x);
        free(y);
    }
}

/* the belt box: the law variants share each seed's packing, a material variant packs its
 * own; the walls' and the flow's observables are there */
static void shared_packing(void **state)
{
    (void)state;
    const char *dir = t_tmpdir();
    ab(BELT " --threads 1 -q -s particles.[0].count=900 -s stages.loading.duration=0.25 "
            "--samples 100 --seeds 2 psi0:contact.rolling.mu_r=0 psi20:contact.rolling.mu_r=0.364 "
            "soft:materials.[0].E=5e6", dir);
    char *csv = read_in(dir, "ab.csv"), *md = read_in(dir, "ab.md");
    print_lines(md);
    no_nan("ab.md", md);
    assert_non_null(strstr(md, "| psi20 | `contact.rolling.mu_r=0.364` | shared packing |"));
    assert_non_null(strstr(md, "| soft | `materials.[0].E=5e6` | own packing: "
                               "`materials.[0].E` changes what the packing depends on |"));
    /* the same packing: the same particles (the packing deletes those above the box) */
    if (csv_num(csv, "particles", "psi20", F_DIFF) != 0 ||
        csv_num(csv, "particles", "psi20", F_NPAIRS) != 2)
        fail_msg("psi0 and psi20 did not start from the same packings");
    if (!(csv_num(csv, "particles", "psi0", F_HALF) > 0))
        fail_msg("the two seeds packed the same number of particles: not independent");
    const char *rows[] = {"ratio:CD/AB,\"sigma_n CD / AB\"", "floor_share,", "circulation,",
                          "sigma_n:BC,"};
    for (int k = 0; k < 4; k++)
        if (!strstr(csv, rows[k]))
            fail_msg("ab.csv has no row %s", rows[k]);
    double share = csv_num(csv, "floor_share", "psi0", F_MEAN);
    if (!(share > 0.5 && share < 1.5))
        fail_msg("floor share %g: the floor was not found", share);
    free(csv);
    free(md);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(usage_errors),
        cmocka_unit_test(none_empties_a_slot),
        cmocka_unit_test(identical_variants),
        cmocka_unit_test(rolling_raises_repose),
        cmocka_unit_test(killed_and_resumed),
        cmocka_unit_test(shared_packing),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
