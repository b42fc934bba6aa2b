/* granite compare DIR_A DIR_B: quantify how two runs of the same scene differ (the paper's
 * psi = 0 against psi = 20 deg, Fig. 4a/b): time-averaged wall stresses over the second half
 * of each record, and statistics of the tracked trajectories. Writes DIR_B/compare.md. */
#include "belt_vortex.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MAXW 16

typedef struct wall_mean {
    char name[32];
    double sn, tau;
    int n;
} wall_mean;

typedef struct run_stats {
    wall_mean w[MAXW];
    int nw;
    double speed, straightness, rise;   /* means over the tracked particles */
    int ntracks;
} run_stats;

/* mean sigma_n and tau per wall over rows with time >= half of the last time */
static int read_walls(const char *dir, run_stats *rs)
{
    char path[4200], line[1024];
    snprintf(path, sizeof path, "%s/walls.csv", dir);
    FILE *f = fopen(path, "r");
    if (!f)
        return -1;
    double tmax = 0;
    while (fgets(line, sizeof line, f))
        if (line[0] != '#' && line[0] != 't')
            tmax = fmax(tmax, atof(line));
    rewind(f);
    while (fgets(line, sizeof line, f)) {
        if (line[0] == '#' || line[0] == 't')
            continue;
        char stage[64], name[32];
        double t, v[9];
        int c;
        if (sscanf(line, "%lf,%63[^,],%31[^,],%d,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf", &t, stage,
                   name, &c, &v[0], &v[1], &v[2], &v[3], &v[4], &v[5], &v[6], &v[7]) < 12 ||
            t < 0.5 * tmax)
            continue;
        int k = 0;
        while (k < rs->nw && strcmp(rs->w[k].name, name))
            k++;
        if (k == rs->nw && rs->nw < MAXW)
            snprintf(rs->w[rs->nw++].name, sizeof rs->w[0].name, "%s", name);
        if (k < MAXW) {
            rs->w[k].sn += v[6];
            rs->w[k].tau += v[7];
            rs->w[k].n++;
        }
    }
    fclose(f);
    for (int k = 0; k < rs->nw; k++) {
        rs->w[k].sn /= rs->w[k].n ? rs->w[k].n : 1;
        rs->w[k].tau /= rs->w[k].n ? rs->w[k].n : 1;
    }
    return 0;
}

/* speed = path length / time; straightness = net displacement / path length; rise = the
 * vertical extent each particle sweeps */
static int read_tracks(const char *dir, run_stats *rs)
{
    char path[4200], line[256];
    snprintf(path, sizeof path, "%s/tracks.csv", dir);
    FILE *f = fopen(path, "r");
    if (!f)
        return -1;
    enum { MAXT = 64 };
    int ids[MAXT], nt = 0;
    /* times are run time: the tracks' duration is from the first sample to the last */
    double x0[MAXT], y0[MAXT], xl[MAXT], yl[MAXT], len[MAXT], ylo[MAXT], yhi[MAXT], tl = 0;
    double tf = INFINITY;
    while (fgets(line, sizeof line, f)) {
        double t, x, y;
        int id;
        if (sscanf(line, "%lf,%d,%lf,%lf", &t, &id, &x, &y) != 4 || isnan(x))
            continue;
        int k = 0;
        while (k < nt && ids[k] != id)
            k++;
        if (k == nt) {
            if (nt == MAXT)
                continue;
            ids[nt] = id;
            x0[nt] = xl[nt] = x;
            y0[nt] = yl[nt] = ylo[nt] = yhi[nt] = y;
            len[nt++] = 0;
        }
        len[k] += hypot(x - xl[k], y - yl[k]);
        xl[k] = x;
        yl[k] = y;
        ylo[k] = fmin(ylo[k], y);
        yhi[k] = fmax(yhi[k], y);
        tl = fmax(tl, t);
        tf = fmin(tf, t);
    }
    fclose(f);
    tl = nt ? tl - tf : 0;
    for (int k = 0; k < nt; k++) {
        rs->speed += tl > 0 ? len[k] / tl / nt : 0;
        rs->straightness += len[k] > 0 ? hypot(xl[k] - x0[k], yl[k] - y0[k]) / len[k] / nt : 0;
        rs->rise += (yhi[k] - ylo[k]) / nt;
    }
    rs->ntracks = nt;
    return 0;
}

static double rel(double a, double b)
{
    return b != 0 ? 100 * (a - b) / fabs(b) : 0;
}

static void write_table(FILE *f, const char *a, const char *b, const run_stats *A,
                        const run_stats *B)
{
    fprintf(f, "# granite compare\n\nA = `%s`, B = `%s`. Stresses are means over the second "
            "half of each record (walls.csv); trajectories are the tracked particles "
            "(tracks.csv).\n\n| quantity | A | B | B - A |\n|---|---|---|---|\n", a, b);
    for (int k = 0; k < A->nw; k++)
        for (int q = 0; q < B->nw; q++)
            if (!strcmp(A->w[k].name, B->w[q].name)) {
                fprintf(f, "| sigma_n %s, N/m | %.4g | %.4g | %+.1f%% |\n", A->w[k].name,
                        A->w[k].sn, B->w[q].sn, rel(B->w[q].sn, A->w[k].sn));
                fprintf(f, "| tau %s, N/m | %.4g | %.4g | %+.1f%% |\n", A->w[k].name,
                        A->w[k].tau, B->w[q].tau, rel(B->w[q].tau, A->w[k].tau));
            }
    fprintf(f, "| mean particle speed along its path, m/s | %.4g | %.4g | %+.1f%% |\n",
            A->speed, B->speed, rel(B->speed, A->speed));
    fprintf(f, "| straightness (net displacement / path length) | %.3f | %.3f | %+.1f%% |\n",
            A->straightness, B->straightness, rel(B->straightness, A->straightness));
    fprintf(f, "| vertical extent swept per particle, m | %.4g | %.4g | %+.1f%% |\n", A->rise,
            B->rise, rel(B->rise, A->rise));
}

/* A folder whose run.args carries a run identity (granite writes an "id" line) but no
 * "finished" line holds a run that stopped before its end (interrupted, or refused by a
 * guard): its records are not the scenario's. Older folders, without an id, pass. */
static int unfinished(const char *dir)
{
    char path[4200], line[512];
    snprintf(path, sizeof path, "%s/run.args", dir);
    FILE *f = fopen(path, "r");
    int id = 0, done = 0;
    while (f && fgets(line, sizeof line, f)) {
        id |= !strncmp(line, "id ", 3);
        done |= !strncmp(line, "finished ", 9);
    }
    if (f)
        fclose(f);
    return id && !done;
}

/* returns the CLI's exit codes: 0, 3 (a run that did not finish), 5 (a file could not be
 * read or written) */
int bv_compare(const char *dir_a, const char *dir_b)
{
    const char *dirs[2] = {dir_a, dir_b};
    run_stats A = {0}, B = {0};
    for (int k = 0; k < 2; k++)
        if (unfinished(dirs[k])) {
            fprintf(stderr, "granite compare: %s/run.args: the run in %s did not finish "
                    "(interrupted or stopped by an error: no 'finished' line); an interrupted "
                    "run continues with granite run --resume %s\n", dirs[k], dirs[k], dirs[k]);
            return 3;
        }
    for (int k = 0; k < 2; k++)
        if (read_walls(dirs[k], k == 0 ? &A : &B) || read_tracks(dirs[k], k == 0 ? &A : &B)) {
            fprintf(stderr, "granite compare: %s has no walls.csv or tracks.csv (run it with "
                    "granite run -o %s)\n", dirs[k], dirs[k]);
            return 5;
        }
    char path[4200];
    snprintf(path, sizeof path, "%s/compare.md", dir_b);
    FILE *f = fopen(path, "w");
    if (!f) {
        fprintf(stderr, "granite compare: cannot write %s\n", path);
        return 5;
    }
    write_table(f, dir_a, dir_b, &A, &B);
    fclose(f);
    write_table(stdout, dir_a, dir_b, &A, &B);
    return 0;
}
