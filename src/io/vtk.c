/* Particle snapshots: VTK XML unstructured grids (.vtu) ParaView opens, one per output
 * instant, indexed by a .pvd collection rewritten after each frame. */
#include "io/io.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>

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

static void int_array(FILE *f, const char *name, const int32_t *a, size_t n)
{
    fprintf(f, "<DataArray type=\"Int32\" Name=\"%s\" format=\"ascii\">\n", name);
    for (size_t i = 0; i < n; i++)
        fprintf(f, "%d\n", a[i]);
    fprintf(f, "</DataArray>\n");
}

static void write_points(FILE *f, const gr_sim *sim)
{
    size_t n = gr_sim_count(sim);
    int dim = gr_sim_dim(sim);
    const double *x[3], *v[3], *w[3], *r[1] = {gr_sim_field(sim, GR_FIELD_RADIUS, 0)};
    for (int a = 0; a < 3; a++) {
        x[a] = gr_sim_field(sim, GR_FIELD_POSITION, a);
        v[a] = gr_sim_field(sim, GR_FIELD_VELOCITY, a);
        w[a] = dim == 3 || a == 2 ? gr_sim_field(sim, GR_FIELD_OMEGA, a) : NULL;
    }
    fprintf(f, "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"0.1\">\n"
            "<UnstructuredGrid>\n<Piece NumberOfPoints=\"%zu\" NumberOfCells=\"0\">\n<Points>\n",
            n);
    vtk_array(f, "position", 3, x, n, dim);
    fprintf(f, "</Points>\n<PointData Scalars=\"radius\">\n");
    vtk_array(f, "radius", 1, r, n, 1);
    vtk_array(f, "velocity", 3, v, n, dim);
    if (gr_sim_has_field(sim, GR_FIELD_OMEGA))
        vtk_array(f, "spin", 3, w, n, 3);
    int_array(f, "id", gr_sim_ids(sim), n);
    int_array(f, "layer", gr_sim_layers((gr_sim *)sim), n);
    fprintf(f, "</PointData>\n<Cells>\n"
            "<DataArray type=\"Int32\" Name=\"connectivity\" format=\"ascii\"></DataArray>\n"
            "<DataArray type=\"Int32\" Name=\"offsets\" format=\"ascii\"></DataArray>\n"
            "<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\"></DataArray>\n"
            "</Cells>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n");
}

/* written aside and renamed: a run killed mid-write leaves the previous file whole */
static int finish(FILE *f, const char *tmp, const char *path, gr_diag *d)
{
    int bad = ferror(f);
    bad |= fclose(f);
    if (bad || rename(tmp, path))
        return gr_diag_set(d, GR_ERR_IO, "cannot write %s: %s", path, strerror(errno));
    return GR_OK;
}

int gr_vtk_write(const gr_sim *sim, const char *path, gr_diag *d)
{
    char tmp[4200];
    snprintf(tmp, sizeof tmp, "%s.tmp", path);
    FILE *f = fopen(tmp, "w");
    if (!f)
        return gr_diag_set(d, GR_ERR_IO, "cannot write %s: %s", tmp, strerror(errno));
    write_points(f, sim);
    return finish(f, tmp, path, d);
}

static int write_pvd(const gr_frames *fr, gr_diag *d)
{
    char path[4096], tmp[4200];
    snprintf(path, sizeof path, "%s/particles.pvd", fr->dir);
    snprintf(tmp, sizeof tmp, "%s.tmp", path);
    FILE *f = fopen(tmp, "w");
    if (!f)
        return gr_diag_set(d, GR_ERR_IO, "cannot write %s: %s", tmp, strerror(errno));
    fprintf(f, "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n"
            "<Collection>\n");
    for (int k = 0; k < fr->n; k++)
        fprintf(f, "<DataSet timestep=\"%.9g\" file=\"particles_%05d.vtu\"/>\n", fr->time[k],
                k);
    fprintf(f, "</Collection>\n</VTKFile>\n");
    return finish(f, tmp, path, d);
}

int gr_frames_init(gr_frames *fr, const char *dir, gr_diag *d)
{
    memset(fr, 0, sizeof *fr);
    fr->dir = strdup(dir);
    return fr->dir ? GR_OK : gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
}

int gr_frames_write_index(const gr_frames *fr, gr_diag *d)
{
    return write_pvd(fr, d);
}

int gr_frames_write(gr_frames *fr, const gr_sim *sim, gr_diag *d)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/particles_%05d.vtu", fr->dir, fr->n);
    int rc = gr_vtk_write(sim, path, d);
    if (rc)
        return rc;
    double *t = realloc(fr->time, (size_t)(fr->n + 1) * sizeof *t);
    if (!t)
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
    fr->time = t;
    t[fr->n++] = gr_sim_time(sim);
    return write_pvd(fr, d);
}

void gr_frames_free(gr_frames *fr)
{
    free(fr->dir);
    free(fr->time);
    memset(fr, 0, sizeof *fr);
}
