/* walls.csv: a row per wall at every output instant (the wall's contact count, force sums,
 * torque, h' and the stresses), flushed each time so a crash loses nothing written; and
 * walls.json, its sidecar: columns with units and meaning, the walls, the time base. */
#include "io/io.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

struct gr_walls_csv {
    FILE *f;
    char *path;
};

int gr_io_mkdir_p(const char *dir)
{
    char buf[4096];
    snprintf(buf, sizeof buf, "%s", dir);
    for (char *p = buf + 1; *p; p++)
        if (*p == '/') {
            *p = 0;
            mkdir(buf, 0777);
            *p = '/';
        }
    return mkdir(buf, 0777) == 0 || errno == EEXIST ? 0 : -1;
}

/* --resume: the file goes on from the length it had at the checkpoint */
static FILE *reopen(const char *path, long bytes, gr_diag *d)
{
    struct stat st;
    if (stat(path, &st) || st.st_size < bytes) {
        gr_diag_set(d, GR_ERR_IO, "cannot resume: %s is missing or shorter (%lld bytes) than "
                    "when the checkpoint was written (%ld bytes)", path,
                    stat(path, &st) ? -1LL : (long long)st.st_size, bytes);
        return NULL;
    }
    if (truncate(path, (off_t)bytes)) {
        gr_diag_set(d, GR_ERR_IO, "cannot resume: truncating %s: %s", path, strerror(errno));
        return NULL;
    }
    FILE *f = fopen(path, "a");
    if (!f)
        gr_diag_set(d, GR_ERR_IO, "cannot append to %s: %s", path, strerror(errno));
    return f;
}

int gr_walls_csv_open(const char *path, long resume_bytes, gr_walls_csv **out, gr_diag *d)
{
    *out = NULL;
    FILE *f = resume_bytes >= 0 ? reopen(path, resume_bytes, d) : fopen(path, "w");
    if (!f)
        return resume_bytes >= 0 ? d->status
                                 : gr_diag_set(d, GR_ERR_IO, "cannot write %s: %s", path,
                                               strerror(errno));
    gr_walls_csv *c = calloc(1, sizeof *c);
    if (!c || !(c->path = strdup(path))) {
        fclose(f);
        free(c);
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
    }
    c->f = f;
    /* the header line alone, so numpy.genfromtxt(names=True) and pandas read the file as
     * it is; what the columns mean goes to walls.json beside it (gr_walls_meta_write) */
    if (resume_bytes < 0)
        fprintf(f, "time_s,stage,wall,contacts,fn_sum_N,ft_sum_N,fx_N,fy_N,torque_Nm,height_m,"
                "sigma_n_N_per_m,tau_N_per_m,escaped\n");
    *out = c;
    return GR_OK;
}

/* name, unit, meaning: the columns of walls.csv in order (docs/outputs.md says the same) */
static const char *const columns[][3] = {
    {"time_s", "s", "run time: simulated time since the run began"},
    {"stage", "", "name of the stage that is running"},
    {"wall", "", "the wall's name"},
    {"contacts", "1", "particle contacts with this wall"},
    {"fn_sum_N", "N", "sum of f.(-n): normal force pressing on the wall, > 0 in compression"},
    {"ft_sum_N", "N", "sum of f.t: tangential force along the wall tangent t"},
    {"fx_N", "N", "x component of the total force of the particles on the wall"},
    {"fy_N", "N", "y component of the total force of the particles on the wall"},
    {"torque_Nm", "N m", "z moment of the force about measure.moment_point"},
    {"height_m", "m", "h': highest contact point above measure.floor; 0 without contact"},
    {"sigma_n_N_per_m", "N/m", "fn_sum_N / L"},
    {"tau_N_per_m", "N/m", "ft_sum_N / L"},
    {"escaped", "1", "particles deleted so far after tunnelling through this wall"},
};

/* a JSON string body: the names come from scenarios, so quotes and controls are escaped */
static void json_str(FILE *f, const char *s)
{
    fputc('"', f);
    for (; *s; s++) {
        unsigned char c = (unsigned char)*s;
        if (c == '"' || c == '\\')
            fprintf(f, "\\%c", c);
        else if (c < 0x20)
            fprintf(f, "\\u%04x", c);
        else
            fputc(c, f);
    }
    fputc('"', f);
}

int gr_walls_meta_write(const char *path, const gr_sim *sim, const char *scenario,
                        gr_diag *d)
{
    FILE *f = fopen(path, "w");
    if (!f)
        return gr_diag_set(d, GR_ERR_IO, "cannot write %s: %s", path, strerror(errno));
    fprintf(f, "{\n  \"file\": \"walls.csv\",\n  \"producer\": \"granite " GRANITE_VERSION
            "\",\n  \"scenario\": ");
    json_str(f, scenario ? scenario : "");
    fprintf(f, ",\n  \"dimension\": %d,\n  \"time_base\": \"run time (s): simulated time "
            "since the run began, the same in every output of the run\",\n", gr_sim_dim(sim));
    fprintf(f, "  \"stress\": \"sigma_n = fn_sum_N / L, tau = ft_sum_N / L; L = the wall's "
            "measure_length when > 0, else h' (height_m); forces per unit length of wall in "
            "the plane problem\",\n  \"columns\": [\n");
    size_t nc = sizeof columns / sizeof columns[0];
    for (size_t k = 0; k < nc; k++)
        fprintf(f, "    {\"name\": \"%s\", \"unit\": \"%s\", \"meaning\": \"%s\"}%s\n",
                columns[k][0], columns[k][1], columns[k][2], k + 1 < nc ? "," : "");
    fprintf(f, "  ],\n  \"walls\": [\n");
    for (int w = 0; w < gr_sim_wall_count(sim); w++) {
        gr_wall_stats s;
        gr_sim_wall_stats(sim, w, &s);
        fprintf(f, "    {\"name\": ");
        json_str(f, s.name);
        fprintf(f, ", \"measure_length_m\": %.9g}%s\n", gr_sim_wall_measure_length(sim, w),
                w + 1 < gr_sim_wall_count(sim) ? "," : "");
    }
    fprintf(f, "  ]\n}\n");
    int bad = ferror(f);
    if (fclose(f) || bad)
        return gr_diag_set(d, GR_ERR_IO, "cannot write %s: %s", path, strerror(errno));
    return GR_OK;
}

int gr_walls_csv_write(gr_walls_csv *c, const gr_sim *sim, const char *stage, gr_diag *d)
{
    for (int k = 0; k < gr_sim_wall_count(sim); k++) {
        gr_wall_stats s;
        gr_sim_wall_stats(sim, k, &s);
        fprintf(c->f, "%.9g,%s,%s,%d,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%ld\n",
                gr_sim_time(sim), stage, s.name, s.contacts, s.fn, s.ft, s.force[0],
                s.force[1], s.torque, s.height, s.sigma_n, s.tau, s.escaped);
    }
    if (fflush(c->f) || ferror(c->f))
        return gr_diag_set(d, GR_ERR_IO, "cannot write %s: %s", c->path, strerror(errno));
    return GR_OK;
}

long gr_walls_csv_bytes(const gr_walls_csv *c)
{
    long n = c ? ftell(c->f) : 0;
    return n > 0 ? n : 0;
}

void gr_walls_csv_close(gr_walls_csv *c)
{
    if (!c)
        return;
    fclose(c->f);
    free(c->path);
    free(c);
}
