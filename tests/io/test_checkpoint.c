/* Checkpoint files that are truncated, corrupt, or from another scene are refused with a
 * message and never half-loaded: after a refusal the simulation holds exactly the state it
 * had before (same time, particle count and positions, bit for bit). The checksum catches
 * truncation and flipped bytes; a file whose checksum was recomputed after a change (what
 * a buggy writer or a deliberate edit produces) is still refused by the validation of every
 * count and value. The file comes from a real `granite run`. Header layout: docs/stability.md.
 */
#include "support.h"

#include <dirent.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define SCENE_TEXT(walls)                                                                    \
    "dimension = 2;\n"                                                                       \
    "gravity = [0.0, -9.81];\n"                                                              \
    "materials = ( { name = \"glass\"; density = 2500.0; E = 1.0e7; nu = 0.25; } );\n"      \
    "contact = { normal = { law = \"hertz\"; }; damping = { law = \"tsuji\"; e = 0.5; };\n"  \
    "  tangential = { law = \"coulomb\"; mu = 0.5; }; rolling = { law = \"a\"; mu_r = 0.2; };" \
    " };\n"                                                                                  \
    "walls = (\n"                                                                            \
    "  { name = \"floor\"; law = \"wall\"; point = [0.0, 0.0]; normal = [0.0, 1.0]; }" walls   \
    ");\n"                                                                                   \
    "particles = ( { generator = \"random\"; count = 120; min = [-0.03, 0.0];\n"             \
    "  max = [0.03, 0.15]; radius = [0.002, 0.003]; seed = 3; material = \"glass\"; } );\n"  \
    "time = { step = \"auto\"; };\n"                                                         \
    "output = { every = 0.01; figures = false; vtk = false; };\n"                            \
    "stages = ( { name = \"fall\"; duration = 0.05; } );\n"

static const char *SCENE = SCENE_TEXT("");
/* the same particles and laws with one wall more: another scene */
static const char *OTHER = SCENE_TEXT(",\n  { name = \"side\"; law = \"wall\"; point = "
                                      "[-0.03, 0.0]; normal = [1.0, 0.0]; }");

typedef struct blob {
    unsigned char *p;
    size_t n;
} blob;

static blob read_blob(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        fail_msg("missing %s", path);
    fseek(f, 0, SEEK_END);
    blob b = {malloc((size_t)ftell(f) + 1), (size_t)ftell(f)};
    fseek(f, 0, SEEK_SET);
    assert_int_equal(fread(b.p, 1, b.n, f), b.n);
    fclose(f);
    return b;
}

static const char *write_blob(const unsigned char *p, size_t n)
{
    static char path[600];
    snprintf(path, sizeof path, "%s", t_write("bad.ckpt", ""));
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(p, 1, n, f), n);
    fclose(f);
    return path;
}

/* a real checkpoint: the end state of a short run (forces, pairs and wall history) */
static blob real_checkpoint(void)
{
    static blob b;
    if (b.p)
        return b;
    char dir[400], args[1200], path[600], *out;
    snprintf(dir, sizeof dir, "%s/run", t_tmpdir());
    snprintf(args, sizeof args, "run %s -o %s -q", t_write("ckpt.cfg", SCENE), dir);
    int rc = t_cli("GRANITE_THREADS=1 GRANITE_NO_CACHE=1", args, &out);
    if (rc)
        fail_msg("run failed (%d): %s", rc, out);
    free(out);
    snprintf(path, sizeof path, "%s/checkpoint.ckpt", dir);
    b = read_blob(path);
    print_message("checkpoint of a real run: %zu bytes\n", b.n);
    return b;
}

/* the same FNV-1a 64 the writer appends (src/io/checkpoint.c) */
static void reseal(unsigned char *p, size_t n)
{
    uint64_t h = 1469598103934665603ull;
    for (size_t k = 0; k + 8 < n; k++)
        h = (h ^ p[k]) * 1099511628211ull;
    memcpy(p + n - 8, &h, 8);
}

/* what must not change when a file is refused */
typedef struct snapshot {
    double time;
    size_t n;
    long steps;
    unsigned char *x;
} snapshot;

static snapshot take(const gr_sim *sim)
{
    snapshot s = {gr_sim_time(sim), gr_sim_count(sim), gr_sim_steps(sim), NULL};
    s.x = malloc(2 * s.n * sizeof(double) + 1);
    for (int a = 0; a < 2; a++)
        memcpy(s.x + (size_t)a * s.n * sizeof(double), gr_sim_field(sim, GR_FIELD_POSITION, a),
               s.n * sizeof(double));
    return s;
}

static void same_state(const snapshot *a, const gr_sim *sim)
{
    snapshot b = take(sim);
    assert_true(a->time == b.time);
    assert_int_equal(a->n, b.n);
    assert_int_equal(a->steps, b.steps);
    assert_memory_equal(a->x, b.x, 2 * a->n * sizeof(double));
    free(b.x);
}

/* resume from these bytes must fail with `expect` in the message and leave sim as it was */
static void refused(t_sim *t, const unsigned char *p, size_t n, const char *expect,
                    const char *what)
{
    snapshot s = take(t->sim);
    gr_diag d = {0};
    int rc = gr_run_resume(t->run, write_blob(p, n), &d);
    static int shown;
    if (shown++ < 40)
        print_message("%s: %s\n", what, strrchr(d.msg, ':') ? strrchr(d.msg, ':') + 2 : d.msg);
    if (rc == GR_OK)
        fail_msg("%s: accepted", what);
    assert_int_equal(rc, GR_ERR_INVALID);
    assert_non_null(strstr(d.msg, "not a usable checkpoint"));
    if (expect && !strstr(d.msg, expect))
        fail_msg("%s: message lacks '%s': %s", what, expect, d.msg);
    same_state(&s, t->sim);
    free(s.x);
}

static void truncated_files_refused(void **state)
{
    (void)state;
    blob b = real_checkpoint();
    t_sim t;
    t_sim_open(&t, SCENE, NULL, 0);
    size_t cuts[] = {0, 7, 8, 60, 135, 136, 137, b.n / 4, b.n / 2, b.n - 9, b.n - 8, b.n - 1};
    for (size_t k = 0; k < sizeof cuts / sizeof *cuts; k++) {
        char what[64];
        snprintf(what, sizeof what, "cut to %zu of %zu bytes", cuts[k], b.n);
        refused(&t, b.p, cuts[k], NULL, what);
    }
    t_sim_close(&t);
}

static void flipped_bytes_refused(void **state)
{
    (void)state;
    blob b = real_checkpoint();
    unsigned char *c = malloc(b.n);
    t_sim t;
    t_sim_open(&t, SCENE, NULL, 0);
    int tried = 0;
    for (size_t at = 0; at < b.n; at += b.n / 17 + 1, tried++) {
        memcpy(c, b.p, b.n);
        c[at] ^= 0x01;   /* one bit: the smallest corruption */
        char what[64];
        snprintf(what, sizeof what, "bit flipped at byte %zu", at);
        refused(&t, c, b.n, at < 8 ? "magic" : "checksum", what);
    }
    memcpy(c, b.p, b.n);
    c[b.n - 1] ^= 0x80;   /* in the checksum itself */
    refused(&t, c, b.n, "checksum", "bit flipped in the checksum");
    print_message("%d single-bit corruptions refused\n", tried + 1);
    t_sim_close(&t);
    free(c);
}

/* resealed edits reach the validation behind the checksum */
static void resealed_edit(t_sim *t, const blob *b, size_t off, const void *val, size_t len,
                          const char *expect, const char *what)
{
    unsigned char *c = malloc(b->n);
    if (!c || off + len > b->n)
        fail_msg("resealed edit at %zu (+%zu) of a %zu-byte checkpoint", off, len, b->n);
    memcpy(c, b->p, b->n);
    memcpy(c + off, val, len);
    reseal(c, b->n);
    refused(t, c, b->n, expect, what);
    free(c);
}

static void resealed_edits_refused(void **state)
{
    (void)state;
    blob b = real_checkpoint();
    t_sim t;
    t_sim_open(&t, SCENE, NULL, 0);
    uint32_t v2 = 2, dim3 = 3;
    uint64_t huge = 1ull << 30, count;   /* under the header's limit: the size check */
    memcpy(&count, b.p + 24, 8);
    double dt, nan = NAN, far = 1e200;
    memcpy(&dt, b.p + 56, 8);
    dt *= 1.5;
    int32_t frames = 1 << 30;
    resealed_edit(&t, &b, 8, &v2, 4, "format version", "version 2");
    resealed_edit(&t, &b, 12, &dim3, 4, "different scene", "dimension 3");
    resealed_edit(&t, &b, 24, &huge, 8, "particle count", "2^30 particles");
    resealed_edit(&t, &b, 56, &dt, 8, "time step", "time step x 1.5");
    resealed_edit(&t, &b, 92, &frames, 4, "frame", "2^30 frames");
    resealed_edit(&t, &b, 136, &nan, 8, "not finite", "NaN position");
    resealed_edit(&t, &b, 136 + 8, &far, 8, "out of range", "position 1e200 m");
    /* ids follow the (4 dim + 6) double arrays of a 2D scene with spin: particle 1 takes
     * particle 0's id */
    size_t ids = 136 + (size_t)(4 * 2 + 6) * count * 8;
    int32_t id0;
    memcpy(&id0, b.p + ids, 4);
    resealed_edit(&t, &b, ids + 4, &id0, 4, "share an id", "duplicate id");
    int32_t mat = 5;
    resealed_edit(&t, &b, ids + count * 4, &mat, 4, "material", "material 5 of 1");
    print_message("%llu particles in the file\n", (unsigned long long)count);
    t_sim_close(&t);
}

static void other_scene_refused(void **state)
{
    (void)state;
    blob b = real_checkpoint();
    t_sim t;
    t_sim_open(&t, OTHER, NULL, 0);
    refused(&t, b.p, b.n, "different scene", "a scene with another wall");
    t_sim_close(&t);
}

/* the untouched file loads: the refusals above are not a reader that refuses everything */
static void real_file_loads(void **state)
{
    (void)state;
    blob b = real_checkpoint();
    t_sim t;
    t_sim_open(&t, SCENE, NULL, 0);
    gr_diag d = {0};
    uint64_t n;
    double time;
    memcpy(&n, b.p + 24, 8);
    memcpy(&time, b.p + 48, 8);
    int rc = gr_run_resume(t.run, write_blob(b.p, b.n), &d);
    if (rc)
        fail_msg("refused: %s", d.msg);
    print_message("loaded: t = %g s, %zu particles\n", gr_sim_time(t.sim), gr_sim_count(t.sim));
    assert_true(gr_sim_time(t.sim) == time);
    assert_int_equal(gr_sim_count(t.sim), n);
    t_sim_close(&t);
}

/* a corrupt packing cache is ignored (the stage is packed again), never half-used */
static void corrupt_cache_is_ignored(void **state)
{
    (void)state;
    const char *tmp = t_tmpdir();
    char scene[600], env[600], args[1400], cache[500], *out;
    snprintf(scene, sizeof scene, "%s", t_write("cached.cfg", SCENE));
    snprintf(cache, sizeof cache, "%s/cache", tmp);
    snprintf(env, sizeof env, "GRANITE_THREADS=1 GRANITE_CACHE_DIR=%s", cache);
    snprintf(args, sizeof args, "run %s --set stages.[0].cache=true -o %s/a -q", scene, tmp);
    int rc = t_cli(env, args, &out);
    assert_int_equal(rc, 0);
    assert_non_null(strstr(out, "saved the settled packing"));
    free(out);
    DIR *dir = opendir(cache);
    assert_non_null(dir);
    struct dirent *e;
    char path[1200] = "";
    while ((e = readdir(dir)))
        if (strstr(e->d_name, ".ckpt"))
            snprintf(path, sizeof path, "%s/%s", cache, e->d_name);
    closedir(dir);
    assert_true(path[0]);
    blob b = read_blob(path);
    b.p[b.n / 2] ^= 0x04;
    FILE *f = fopen(path, "wb");
    fwrite(b.p, 1, b.n, f);
    fclose(f);
    free(b.p);
    snprintf(args, sizeof args, "run %s --set stages.[0].cache=true -o %s/b -q", scene, tmp);
    rc = t_cli(env, args, &out);
    print_message("run with a corrupt cache entry: exit %d: %s", rc, out);
    assert_int_equal(rc, 0);
    assert_non_null(strstr(out, "ignoring packing cache"));
    assert_non_null(strstr(out, "checksum mismatch"));
    free(out);
    char a_csv[600], b_csv[600];
    snprintf(a_csv, sizeof a_csv, "%s/a/walls.csv", tmp);
    snprintf(b_csv, sizeof b_csv, "%s/b/walls.csv", tmp);
    char *x = t_read(a_csv), *y = t_read(b_csv);
    assert_string_equal(x, y);   /* packed again: the same run as the first */
    free(x);
    free(y);
}

/* The flow field an observer keeps in a checkpoint: saved and loaded back it gives the same
 * vortex and the same bytes; bytes cut short or with a wrong grid are refused by name. */
static void flow_field_round_trip(void **state)
{
    (void)state;
    t_sim t;
    t_sim_open(&t, "dimension = 2;\n"
               "materials = ( { name = \"g\"; density = 2500.0; E = 1.0e7; nu = 0.25; } );\n"
               "contact = { normal = { law = \"hertz\"; }; };\n"
               "particles = ( { generator = \"random\"; count = 200; min = [0.0, 0.0]; "
               "max = [0.1, 0.1]; radius = [0.002, 0.002]; seed = 5;\n"
               "  velocity = [0.1, 0.0]; } );\n"
               "time = { step = 1.0e-6; duration = 1.0e-5; };\n", NULL, 0);
    gr_diag d = {0};
    gr_flow_field *ff, *back;
    const double box[4] = {0.0, 0.0, 0.1, 0.1};
    assert_int_equal(gr_flow_field_new(box, 0.01, &ff, &d), GR_OK);
    for (int k = 0; k < 70; k++)   /* past the first 64 samples' room */
        assert_int_equal(gr_flow_field_sample(ff, t.sim, &d), GR_OK);
    void *a, *b;
    size_t na, nb;
    assert_int_equal(gr_flow_field_save(ff, &a, &na, &d), GR_OK);
    assert_int_equal(gr_flow_field_load(a, na, "test", &back, &d), GR_OK);
    assert_int_equal(gr_flow_field_samples(back), 70);
    assert_int_equal(gr_flow_field_save(back, &b, &nb, &d), GR_OK);
    assert_int_equal(na, nb);
    assert_memory_equal(a, b, na);
    gr_vortex v1 = gr_flow_field_vortex(ff, 10, 70, 0.6, 1), v2 = gr_flow_field_vortex(back, 10, 70, 0.6, 1);
    assert_int_equal(v1.valid, v2.valid);
    assert_true(v1.cx == v2.cx || (isnan(v1.cx) && isnan(v2.cx)));
    gr_flow_field *none = NULL;
    assert_int_equal(gr_flow_field_load(a, na - 8, "cut.ckpt", &none, &d), GR_ERR_INVALID);
    print_message("cut short: %s\n", d.msg);
    assert_non_null(strstr(d.msg, "cut.ckpt: not a flow field"));
    assert_null(none);
    int32_t huge = 100000;   /* the grid's width, after the box */
    memcpy((char *)a + 4 * sizeof(double), &huge, sizeof huge);
    assert_int_equal(gr_flow_field_load(a, na, "wide.ckpt", &none, &d), GR_ERR_INVALID);
    assert_non_null(strstr(d.msg, "grid 100000 x"));
    assert_int_equal(gr_flow_field_load(a, 3, "tiny.ckpt", &none, &d), GR_ERR_INVALID);
    assert_non_null(strstr(d.msg, "tiny.ckpt: the flow field is truncated"));
    free(a);
    free(b);
    gr_flow_field_free(ff);
    gr_flow_field_free(back);
    t_sim_close(&t);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(truncated_files_refused),
        cmocka_unit_test(flipped_bytes_refused),
        cmocka_unit_test(resealed_edits_refused),
        cmocka_unit_test(other_scene_refused),
        cmocka_unit_test(real_file_loads),
        cmocka_unit_test(corrupt_cache_is_ignored),
        cmocka_unit_test(flow_field_round_trip),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
