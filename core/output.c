/* Results written as the run goes: the wall stress CSV gets a row per output instant and is
 * flushed each time; particle dumps are VTK XML (.vtu) files ParaView opens, one per frame,
 * indexed by a .pvd collection rewritten after each frame. */
#include "internal.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

typedef struct out_cfg {
    double every, ckpt;
    int vtk, walls, figures;
} out_cfg;

static int mkdir_p(const char *dir)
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

static int read_out_cfg(gr_sim *sim, out_cfg *oc, gr_diag *d)
{
    const config_setting_t *o = config_lookup(&sim->sc->cfg, "output");
    oc->every = 0;
    oc->vtk = 1;
    oc->walls = 1;
    oc->figures = 1;
    oc->ckpt = -1;
    int rc = gr_check_keys(sim, o, "every,vtk,walls,figures,snapshots,picture_size,record,"
                           "checkpoint_every", "output", d);
    if (!rc)
        rc = gr_get_number(sim, o, "every", 0, 1e300, &oc->every, d);
    if (!rc)
        rc = gr_get_number(sim, o, "checkpoint_every", 0, 1e300, &oc->ckpt, d);
    if (o) {
        config_setting_lookup_bool(o, "vtk", &oc->vtk);
        config_setting_lookup_bool(o, "walls", &oc->walls);
        config_setting_lookup_bool(o, "figures", &oc->figures);
    }
    return rc;
}

static int write_pvd(gr_sim *sim, gr_diag *d);

/* --resume: walls.csv goes on from the length it had at the checkpoint (rows written after
 * it are written again by the resumed run), and the .pvd lists the frames so far */
static int reopen_walls(gr_sim *sim, const char *path, gr_diag *d)
{
    struct stat st;
    if (stat(path, &st) || st.st_size < sim->resume_csv)
        return gr_diag_set(d, GR_ERR_IO, "cannot resume: %s is missing or shorter (%lld "
                           "bytes) than when the checkpoint was written (%ld bytes)", path,
                           stat(path, &st) ? -1LL : (long long)st.st_size, sim->resume_csv);
    if (truncate(path, (off_t)sim->resume_csv))
        return gr_diag_set(d, GR_ERR_IO, "cannot resume: truncating %s: %s", path,
                           strerror(errno));
    sim->wall_csv = fopen(path, "a");
    if (!sim->wall_csv)
        return gr_diag_set(d, GR_ERR_IO, "cannot append to %s: %s", path, strerror(errno));
    return GR_OK;
}

int gr_output_open(gr_sim *sim, gr_diag *d)
{
    out_cfg oc;
    int rc = read_out_cfg(sim, &oc, d);
    if (rc)
        return rc;
    sim->out_every = oc.every > 0 ? oc.every : INFINITY;
    if (!sim->resumed)   /* a resumed run keeps the instants the checkpoint had */
        sim->next_out = sim->time;
    sim->vtk = oc.vtk;
    sim->ckpt_every = oc.ckpt;
    if (!sim->opt.out_dir)
        return GR_OK;
    if (mkdir_p(sim->opt.out_dir))
        return gr_diag_set(d, GR_ERR_IO, "cannot create output folder %s: %s",
                           sim->opt.out_dir, strerror(errno));
    if (sim->resumed && sim->vtk && sim->frame > 0 && (rc = write_pvd(sim, d)))
        return rc;
    /* wall totals are summed only for a reader: walls.csv, or the 2D figures (report.c) */
    sim->measure_walls = sim->nwalls > 0 && (oc.walls || (oc.figures && sim->dim == 2));
    if (!sim->nwalls || !oc.walls)
        return GR_OK;
    char path[4096];
    snprintf(path, sizeof path, "%s/walls.csv", sim->opt.out_dir);
    if (sim->resumed)
        return reopen_walls(sim, path, d);
    sim->wall_csv = fopen(path, "w");
    if (!sim->wall_csv)
        return gr_diag_set(d, GR_ERR_IO, "cannot write %s: %s", path, strerror(errno));
    fprintf(sim->wall_csv, "# granite wall measurement; sigma_n = sum(f.n)/L, tau = sum(f.t)/L,"
            " L = measure length or h' (height of the highest contact); per unit depth\n");
    fprintf(sim->wall_csv, "time_s,stage,wall,contacts,fn_sum_N,ft_sum_N,fx_N,fy_N,torque_Nm,"
            "height_m,sigma_n_N_per_m,tau_N_per_m,escaped\n");
    return GR_OK;
}

static void write_walls(gr_sim *sim)
{
    for (int k = 0; k < sim->nwalls; k++) {
        const gr_wall_stats *s = &sim->walls[k].stats;
        fprintf(sim->wall_csv, "%.9g,%s,%s,%d,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%ld\n",
                sim->time, sim->stages[sim->stage < sim->nstages ? sim->stage
                                       : sim->nstages - 1].name, s->name, s->contacts, s->fn,
                s->ft, s->force[0], s->force[1], s->torque, s->height, s->sigma_n, s->tau,
                s->escaped);
    }
    fflush(sim->wall_csv);
}

static void vtk_array(FILE *f, const char *name, int comps, const double *const *a, size_t n,
                      int dim)
{
    fprintf(f, "<DataArray type=\"Float64\" Name=\"%s\" NumberOfComponents=\"%d\" "
            "format=\"ascii\">\n", name, comps);
    for (size_t i = 0; i < n; i++) {
        for (int c = 0; c < comps; c++)
            fprintf(f, "%.9g ", (c < dim || comps == 1) && a[c] ? a[c][i] : 0.0);
        fputc('\n', f);
    }
    fprintf(f, "</DataArray>\n");
}

int gr_output_vtk(const gr_sim *sim, const char *path, gr_diag *d)
{
    const gr_particles *p = &sim->p;
    char tmp[4200];
    snprintf(tmp, sizeof tmp, "%s.tmp", path);
    FILE *f = fopen(tmp, "w");
    if (!f)
        return gr_diag_set(d, GR_ERR_IO, "cannot write %s: %s", tmp, strerror(errno));
    fprintf(f, "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"0.1\">\n"
            "<UnstructuredGrid>\n<Piece NumberOfPoints=\"%zu\" NumberOfCells=\"0\">\n<Points>\n",
            p->n);
    const double *x[3] = {p->x[0], p->x[1], sim->dim == 3 ? p->x[2] : NULL};
    vtk_array(f, "position", 3, x, p->n, sim->dim);
    fprintf(f, "</Points>\n<PointData Scalars=\"radius\">\n");
    const double *r[1] = {p->r};
    vtk_array(f, "radius", 1, r, p->n, 1);
    const double *v[3] = {p->v[0], p->v[1], sim->dim == 3 ? p->v[2] : NULL};
    vtk_array(f, "velocity", 3, v, p->n, sim->dim);
    if (p->rot) {
        const double *w[3] = {sim->dim == 3 ? p->w[0] : NULL, sim->dim == 3 ? p->w[1] : NULL,
                              p->w[2]};
        vtk_array(f, "spin", 3, w, p->n, 3);
    }
    fprintf(f, "<DataArray type=\"Int32\" Name=\"id\" format=\"ascii\">\n");
    for (size_t i = 0; i < p->n; i++)
        fprintf(f, "%d\n", p->id[i]);
    fprintf(f, "</DataArray>\n<DataArray type=\"Int32\" Name=\"layer\" format=\"ascii\">\n");
    for (size_t i = 0; i < p->n; i++)
        fprintf(f, "%d\n", p->layer[i]);
    fprintf(f, "</DataArray>\n</PointData>\n<Cells>\n"
            "<DataArray type=\"Int32\" Name=\"connectivity\" format=\"ascii\"></DataArray>\n"
            "<DataArray type=\"Int32\" Name=\"offsets\" format=\"ascii\"></DataArray>\n"
            "<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\"></DataArray>\n"
            "</Cells>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n");
    int bad = ferror(f);
    bad |= fclose(f);
    if (bad || rename(tmp, path))
        return gr_diag_set(d, GR_ERR_IO, "cannot write %s: %s", path, strerror(errno));
    return GR_OK;
}

static int write_pvd(gr_sim *sim, gr_diag *d)
{
    /* written aside and renamed: a run killed mid-write leaves the previous list whole */
    char path[4096], tmp[4200];
    snprintf(path, sizeof path, "%s/particles.pvd", sim->opt.out_dir);
    snprintf(tmp, sizeof tmp, "%s.tmp", path);
    FILE *f = fopen(tmp, "w");
    if (!f)
        return gr_diag_set(d, GR_ERR_IO, "cannot write %s: %s", tmp, strerror(errno));
    fprintf(f, "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n"
            "<Collection>\n");
    for (int k = 0; k < sim->frame; k++)
        fprintf(f, "<DataSet timestep=\"%.9g\" file=\"particles_%05d.vtu\"/>\n",
                sim->frame_time[k], k);
    fprintf(f, "</Collection>\n</VTKFile>\n");
    int bad = ferror(f);
    bad |= fclose(f);
    if (bad || rename(tmp, path))
        return gr_diag_set(d, GR_ERR_IO, "cannot write %s: %s", path, strerror(errno));
    return GR_OK;
}

static int write_frame(gr_sim *sim, gr_diag *d)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/particles_%05d.vtu", sim->opt.out_dir, sim->frame);
    int rc = gr_output_vtk(sim, path, d);
    if (rc)
        return rc;
    double *ft = realloc(sim->frame_time, (size_t)(sim->frame + 1) * sizeof *ft);
    if (!ft)
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
    sim->frame_time = ft;
    ft[sim->frame++] = sim->time;
    return write_pvd(sim, d);
}

int gr_output_write(gr_sim *sim, gr_diag *d)
{
    /* never write the same instant twice (stage boundaries meet output instants) */
    if (sim->wrote_out && sim->last_out == sim->time)   /* VTK off: no frame_time to ask */
        return GR_OK;
    while (sim->next_out <= sim->time + 0.5 * sim->dt)
        sim->next_out += sim->out_every;
    sim->wrote_out = true;
    sim->last_out = sim->time;
    if (!sim->opt.out_dir)
        return GR_OK;
    if (sim->wall_csv)
        write_walls(sim);
    return sim->vtk ? write_frame(sim, d) : GR_OK;
}

void gr_output_close(gr_sim *sim)
{
    if (sim->wall_csv)
        fclose(sim->wall_csv);
    sim->wall_csv = NULL;
    free(sim->frame_time);
    sim->frame_time = NULL;
}
