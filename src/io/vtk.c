/* Particle snapshots and the contact network as VTK XML PolyData (.vtp) that ParaView and
 * VTK show as they open them: every particle a point with a vertex cell (surface and
 * geometry filters keep them), every touching pair a line between the two centres. Arrays
 * are binary, appended and zlib-compressed by default (VTK's vtkZLibDataCompressor layout:
 * UInt64 header of block count, block size, last block's size and each block's compressed
 * size, then the blocks), or ASCII on request. One .pvd collection per series is rewritten
 * after each frame. The writer is a few dozen lines of a documented format around zlib;
 * VTK's own writers are C++ and would make libgranite a C++ library with VTK's weight. */
#include "io/io.h"

#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <zlib.h>

#define BLOCK 32768u            /* VTK's own default block size */

enum { T_F64, T_I32 };
enum { S_FIELD, S_POINTDATA, S_CELLDATA, S_POINTS, S_VERTS, S_LINES, S_POLYS, S_N };
static const char *const section_tag[S_N] = {"FieldData", "PointData", "CellData", "Points",
                                             "Verts", "Lines", "Polys"};

typedef struct varr {
    const char *name;
    int type, ncomp, section;
    size_t tuples;
    void *data;                 /* owned: tuples * ncomp values */
    unsigned char *blob;        /* binary: header and (compressed) blocks */
    size_t blob_len, offset;
} varr;

#define MAX_ARRAYS 24
typedef struct vtp {
    varr a[MAX_ARRAYS];
    int n;
    size_t npoints, ncells[S_N];
    int format;                 /* GR_VTK_BINARY or GR_VTK_ASCII */
    const char *scalars;        /* PointData's active scalars */
    int failed;                 /* out of memory on the way */
} vtp;

static size_t type_size(int t) { return t == T_F64 ? sizeof(double) : sizeof(int32_t); }

/* a new array of the section; its data is zeroed and filled by the caller */
static void *vtp_add(vtp *v, int section, const char *name, int type, int ncomp, size_t tuples)
{
    if (v->n == MAX_ARRAYS) {
        v->failed = 1;
        return NULL;
    }
    varr *a = &v->a[v->n];
    *a = (varr){.name = name, .type = type, .ncomp = ncomp, .section = section,
                .tuples = tuples};
    a->data = calloc(tuples * (size_t)ncomp + 1, type_size(type));
    if (!a->data) {
        v->failed = 1;
        return NULL;
    }
    v->n++;
    return a->data;
}

static void vtp_free(vtp *v)
{
    for (int k = 0; k < v->n; k++) {
        free(v->a[k].data);
        free(v->a[k].blob);
    }
    v->n = 0;
}

/* 3 components from up to 3 axis arrays (NULL axes are 0): VTK's vectors are 3D */
static void vtp_vec3(vtp *v, int section, const char *name, const double *const ax[3], size_t n)
{
    double *out = vtp_add(v, section, name, T_F64, 3, n);
    for (int c = 0; out && c < 3; c++)
        for (size_t i = 0; ax[c] && i < n; i++)
            out[3 * i + (size_t)c] = ax[c][i];
}

static void vtp_f64(vtp *v, int section, const char *name, const double *x, size_t n)
{
    double *out = vtp_add(v, section, name, T_F64, 1, n);
    if (out && n)
        memcpy(out, x, n * sizeof *x);
}

static void vtp_i32(vtp *v, int section, const char *name, const int32_t *x, size_t n)
{
    int32_t *out = vtp_add(v, section, name, T_I32, 1, n);
    if (out && n)
        memcpy(out, x, n * sizeof *x);
}

/* cells of `per` points each, point indices given (NULL: 0, 1, 2... in order) */
static void vtp_cells(vtp *v, int section, const int32_t *conn, size_t ncells, int per)
{
    size_t m = ncells * (size_t)per;
    int32_t *c = vtp_add(v, section, "connectivity", T_I32, 1, m);
    int32_t *o = vtp_add(v, section, "offsets", T_I32, 1, ncells);
    for (size_t k = 0; c && k < m; k++)
        c[k] = conn ? conn[k] : (int32_t)k;
    for (size_t k = 0; o && k < ncells; k++)
        o[k] = (int32_t)((k + 1) * (size_t)per);
    v->ncells[section] = ncells;
}

/* ---- encoding ------------------------------------------------------------------------ */

/* VTK's compressed layout for one array; returns 0, or -1 for want of memory */
static int encode(varr *a)
{
    size_t bytes = a->tuples * (size_t)a->ncomp * type_size(a->type);
    size_t nb = (bytes + BLOCK - 1) / BLOCK, head = (3 + nb) * sizeof(uint64_t);
    uLong bound = compressBound(BLOCK);
    a->blob = malloc(head + nb * bound + 1);
    if (!a->blob)
        return -1;
    uint64_t *h = (uint64_t *)a->blob;
    h[0] = nb;
    h[1] = BLOCK;
    h[2] = bytes % BLOCK;
    size_t at = head;
    for (size_t b = 0; b < nb; b++) {
        size_t len = b + 1 < nb || !h[2] ? BLOCK : h[2];
        uLongf out = bound;
        if (compress2(a->blob + at, &out, (const Bytef *)a->data + b * BLOCK, (uLong)len,
                      Z_DEFAULT_COMPRESSION) != Z_OK)
            return -1;
        h[3 + b] = out;
        at += out;
    }
    a->blob_len = at;
    return 0;
}

static const char *type_name(int t) { return t == T_F64 ? "Float64" : "Int32"; }

static void write_ascii_values(FILE *f, const varr *a)
{
    size_t m = a->tuples * (size_t)a->ncomp;
    for (size_t k = 0; k < m; k++) {
        if (a->type == T_F64)
            fprintf(f, "%.17g", ((const double *)a->data)[k]);
        else
            fprintf(f, "%d", ((const int32_t *)a->data)[k]);
        fputc((k + 1) % (size_t)a->ncomp == 0 ? '\n' : ' ', f);
    }
}

static void write_array(FILE *f, const vtp *v, const varr *a)
{
    fprintf(f, "<DataArray type=\"%s\" Name=\"%s\" NumberOfComponents=\"%d\"", type_name(a->type),
            a->name, a->ncomp);
    if (a->section == S_FIELD)
        fprintf(f, " NumberOfTuples=\"%zu\"", a->tuples);
    if (v->format == GR_VTK_BINARY) {
        fprintf(f, " format=\"appended\" offset=\"%zu\"/>\n", a->offset);
        return;
    }
    fprintf(f, " format=\"ascii\">\n");
    write_ascii_values(f, a);
    fprintf(f, "</DataArray>\n");
}

static void write_section(FILE *f, const vtp *v, int s)
{
    int any = 0;
    for (int k = 0; k < v->n; k++)
        any |= v->a[k].section == s;
    if (!any)
        return;
    if (s == S_POINTDATA && v->scalars)
        fprintf(f, "<PointData Scalars=\"%s\">\n", v->scalars);
    else
        fprintf(f, "<%s>\n", section_tag[s]);
    for (int k = 0; k < v->n; k++)
        if (v->a[k].section == s)
            write_array(f, v, &v->a[k]);
    fprintf(f, "</%s>\n", section_tag[s]);
}

static int little_endian(void)
{
    const uint16_t one = 1;
    return *(const unsigned char *)&one == 1;
}

static void write_xml(FILE *f, const vtp *v)
{
    fprintf(f, "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" "
            "byte_order=\"%s\" header_type=\"UInt64\"%s>\n<PolyData>\n",
            little_endian() ? "LittleEndian" : "BigEndian",
            v->format == GR_VTK_BINARY ? " compressor=\"vtkZLibDataCompressor\"" : "");
    write_section(f, v, S_FIELD);
    fprintf(f, "<Piece NumberOfPoints=\"%zu\" NumberOfVerts=\"%zu\" NumberOfLines=\"%zu\" "
            "NumberOfStrips=\"0\" NumberOfPolys=\"%zu\">\n", v->npoints, v->ncells[S_VERTS],
            v->ncells[S_LINES], v->ncells[S_POLYS]);
    for (int s = S_POINTDATA; s < S_N; s++)
        write_section(f, v, s);
    fprintf(f, "</Piece>\n</PolyData>\n");
    if (v->format == GR_VTK_BINARY) {
        fprintf(f, "<AppendedData encoding=\"raw\">\n_");
        for (int k = 0; k < v->n; k++)
            fwrite(v->a[k].blob, 1, v->a[k].blob_len, f);
        fprintf(f, "\n</AppendedData>\n");
    }
    fprintf(f, "</VTKFile>\n");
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

static int vtp_write(vtp *v, const char *path, gr_diag *d)
{
    size_t off = 0;
    /* the appended offsets follow the arrays' order, which is the order written above */
    for (int s = 0; s < S_N; s++)
        for (int k = 0; v->format == GR_VTK_BINARY && k < v->n; k++) {
            varr *a = &v->a[k];
            if (a->section != s)
                continue;
            if (!v->failed && encode(a))
                v->failed = 1;
            a->offset = off;
            off += a->blob_len;
        }
    if (v->failed)
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory writing %s", path);
    /* appended data in the same order as the offsets: sort the arrays by section */
    vtp sorted = *v;
    int m = 0;
    for (int s = 0; s < S_N; s++)
        for (int k = 0; k < v->n; k++)
            if (v->a[k].section == s)
                sorted.a[m++] = v->a[k];
    char tmp[4200];
    snprintf(tmp, sizeof tmp, "%s.tmp", path);
    FILE *f = fopen(tmp, "wb");
    if (!f)
        return gr_diag_set(d, GR_ERR_IO, "cannot write %s: %s", tmp, strerror(errno));
    write_xml(f, &sorted);
    return finish(f, tmp, path, d);
}

/* ---- particles ----------------------------------------------------------------------- */

static void axes(const gr_sim *sim, gr_field fl, int in_plane_only, const double *ax[3])
{
    int dim = gr_sim_dim(sim);
    for (int a = 0; a < 3; a++) {
        bool exists = in_plane_only ? a < dim : dim == 3 || a == 2;
        ax[a] = exists && gr_sim_has_field(sim, fl) ? gr_sim_field(sim, fl, a) : NULL;
    }
}

static void time_field(vtp *v, const gr_sim *sim)
{
    double t = gr_sim_time(sim);
    vtp_f64(v, S_FIELD, "TIME", &t, 1);
}

static void particle_arrays(vtp *v, gr_sim *sim)
{
    size_t n = gr_sim_count(sim);
    const double *ax[3];
    axes(sim, GR_FIELD_POSITION, 1, ax);
    vtp_vec3(v, S_POINTS, "position", ax, n);
    vtp_cells(v, S_VERTS, NULL, n, 1);
    vtp_i32(v, S_POINTDATA, "id", gr_sim_ids(sim), n);
    vtp_f64(v, S_POINTDATA, "radius", gr_sim_field(sim, GR_FIELD_RADIUS, 0), n);
    vtp_f64(v, S_POINTDATA, "mass", gr_sim_field(sim, GR_FIELD_MASS, 0), n);
    vtp_i32(v, S_POINTDATA, "material", gr_sim_materials(sim), n);
    vtp_i32(v, S_POINTDATA, "layer", gr_sim_layers(sim), n);
    int32_t *cc = vtp_add(v, S_POINTDATA, "contacts", T_I32, 1, n);
    if (cc)
        gr_sim_contact_counts(sim, cc);
    static const gr_field in_plane[] = {GR_FIELD_VELOCITY, GR_FIELD_FORCE};
    static const char *const in_plane_name[] = {"velocity", "force"};
    for (int k = 0; k < 2; k++) {
        axes(sim, in_plane[k], 1, ax);
        vtp_vec3(v, S_POINTDATA, in_plane_name[k], ax, n);
    }
    if (gr_sim_has_field(sim, GR_FIELD_OMEGA)) {   /* spin only where a law makes it */
        axes(sim, GR_FIELD_OMEGA, 0, ax);
        vtp_vec3(v, S_POINTDATA, "spin", ax, n);
        axes(sim, GR_FIELD_TORQUE, 0, ax);
        vtp_vec3(v, S_POINTDATA, "torque", ax, n);
    }
}

int gr_vtk_write(gr_sim *sim, const char *path, int format, gr_diag *d)
{
    vtp v = {.format = format, .npoints = gr_sim_count(sim), .scalars = "radius"};
    time_field(&v, sim);
    particle_arrays(&v, sim);
    int rc = vtp_write(&v, path, d);
    vtp_free(&v);
    return rc;
}

/* ---- the contact network ------------------------------------------------------------- */

int gr_vtk_write_contacts(gr_sim *sim, const char *path, int format, gr_diag *d)
{
    const gr_pair_force *pf;
    size_t np, n = gr_sim_count(sim);
    int recorded;
    int rc = gr_sim_pair_forces(sim, &pf, &np, &recorded, d);
    if (rc)
        return rc;
    vtp v = {.format = format, .npoints = n};
    time_field(&v, sim);
    const double *ax[3];
    axes(sim, GR_FIELD_POSITION, 1, ax);
    vtp_vec3(&v, S_POINTS, "position", ax, n);
    vtp_i32(&v, S_POINTDATA, "id", gr_sim_ids(sim), n);
    int32_t *conn = malloc((2 * np + 1) * sizeof *conn);
    double *fn = vtp_add(&v, S_CELLDATA, "fn", T_F64, 1, np);
    double *ft = vtp_add(&v, S_CELLDATA, "ft", T_F64, 1, np);
    if (!conn)
        v.failed = 1;
    for (size_t k = 0; conn && fn && ft && k < np; k++) {
        conn[2 * k] = pf[k].i;
        conn[2 * k + 1] = pf[k].j;
        fn[k] = pf[k].fn;
        ft[k] = pf[k].ft;
    }
    vtp_cells(&v, S_LINES, conn, conn ? np : 0, 2);
    free(conn);
    rc = vtp_write(&v, path, d);
    vtp_free(&v);
    return rc;
}

/* ---- walls --------------------------------------------------------------------------- */

/* A wall is drawn from its parameters by the bundled boundaries' conventions: `point` and
 * `normal` (wall, belt) make a plane, `x_min`, `x_max`, `y` (rough-floor) a floor at y.
 * Other boundaries are not drawn (the ABI has no geometry to ask for). */
static const gr_value *param(const gr_slot *sl, const char *name)
{
    for (int k = 0; sl->desc->params && sl->desc->params[k].name && k < sl->nvalues; k++)
        if (!strcmp(sl->desc->params[k].name, name))
            return &sl->values[k];
    return NULL;
}

typedef struct poly {
    double x[12][3];
    int n;
} poly;

/* 2D: the segment of the line through p along t inside box [lo, hi] */
static void clip_line(const double p[3], const double t[3], const double lo[3],
                      const double hi[3], poly *out)
{
    double s0 = -INFINITY, s1 = INFINITY;
    for (int a = 0; a < 2; a++) {
        if (fabs(t[a]) < 1e-300) {
            if (p[a] < lo[a] || p[a] > hi[a])
                return;
            continue;
        }
        double u = (lo[a] - p[a]) / t[a], w = (hi[a] - p[a]) / t[a];
        s0 = fmax(s0, fmin(u, w));
        s1 = fmin(s1, fmax(u, w));
    }
    if (!(s0 < s1))
        return;
    for (int e = 0; e < 2; e++)
        for (int a = 0; a < 3; a++)
            out->x[e][a] = a < 2 ? p[a] + (e ? s1 : s0) * t[a] : 0;
    out->n = 2;
}

/* 3D: the polygon where the plane (p, nrm) cuts the box, corners in order around it */
static void clip_plane(const double p[3], const double nrm[3], const double lo[3],
                       const double hi[3], poly *out)
{
    double c[3] = {0};
    for (int e = 0; e < 12; e++) {   /* the box's edges: axis a, the other two at lo or hi */
        int a = e / 4, b = (a + 1) % 3, q = (a + 2) % 3;
        double x0[3], x1[3];
        x0[b] = x1[b] = e & 1 ? hi[b] : lo[b];
        x0[q] = x1[q] = e & 2 ? hi[q] : lo[q];
        x0[a] = lo[a];
        x1[a] = hi[a];
        double f0 = 0, f1 = 0;
        for (int k = 0; k < 3; k++) {
            f0 += (x0[k] - p[k]) * nrm[k];
            f1 += (x1[k] - p[k]) * nrm[k];
        }
        if ((f0 < 0) == (f1 < 0) || f0 == f1)
            continue;
        double s = f0 / (f0 - f1);
        for (int k = 0; k < 3; k++) {
            out->x[out->n][k] = x0[k] + s * (x1[k] - x0[k]);
            c[k] += out->x[out->n][k];
        }
        out->n++;
    }
    if (out->n < 3) {
        out->n = 0;
        return;
    }
    /* order by angle about the centre, in a basis (u, w) of the plane */
    double u[3] = {0}, w[3], ang[12];
    for (int k = 0; k < 3; k++)
        c[k] /= out->n;
    u[fabs(nrm[0]) < 0.9 ? 0 : 1] = 1;
    double un = u[0] * nrm[0] + u[1] * nrm[1] + u[2] * nrm[2];
    for (int k = 0; k < 3; k++)
        u[k] -= un * nrm[k];
    w[0] = nrm[1] * u[2] - nrm[2] * u[1];
    w[1] = nrm[2] * u[0] - nrm[0] * u[2];
    w[2] = nrm[0] * u[1] - nrm[1] * u[0];
    for (int k = 0; k < out->n; k++) {
        double du = 0, dw = 0;
        for (int a = 0; a < 3; a++) {
            du += (out->x[k][a] - c[a]) * u[a];
            dw += (out->x[k][a] - c[a]) * w[a];
        }
        ang[k] = atan2(dw, du);
    }
    for (int k = 1; k < out->n; k++)   /* insertion sort of at most 6 corners */
        for (int m = k; m > 0 && ang[m] < ang[m - 1]; m--) {
            double ta = ang[m], tx[3];
            ang[m] = ang[m - 1];
            ang[m - 1] = ta;
            memcpy(tx, out->x[m], sizeof tx);
            memcpy(out->x[m], out->x[m - 1], sizeof tx);
            memcpy(out->x[m - 1], tx, sizeof tx);
        }
}

static void wall_shape(const gr_sim *sim, int w, const double lo[3], const double hi[3],
                       poly *out)
{
    const gr_slot *sl = gr_sim_wall_slot(sim, w);
    const gr_value *pt = param(sl, "point"), *nv = param(sl, "normal");
    const gr_value *x0 = param(sl, "x_min"), *x1 = param(sl, "x_max"), *y = param(sl, "y");
    int dim = gr_sim_dim(sim);
    double p[3] = {0}, nrm[3] = {0};
    out->n = 0;
    if (pt && nv && pt->vec && nv->vec && pt->vec_len >= dim && nv->vec_len >= dim) {
        double len = 0;
        for (int a = 0; a < dim; a++) {
            p[a] = pt->vec[a];
            nrm[a] = nv->vec[a];
            len += nrm[a] * nrm[a];
        }
        if (!(len > 0))
            return;
        for (int a = 0; a < 3; a++)
            nrm[a] /= sqrt(len);
    } else if (x0 && x1 && y) {   /* a floor at y, over its x range */
        double box_lo[3] = {x0->num, lo[1], lo[2]}, box_hi[3] = {x1->num, hi[1], hi[2]};
        p[1] = y->num;
        nrm[1] = 1;
        lo = box_lo;
        hi = box_hi;
        if (dim == 2) {
            clip_line(p, (double[3]){1, 0, 0}, lo, hi, out);
            return;
        }
        clip_plane(p, nrm, lo, hi, out);
        return;
    } else {
        return;
    }
    if (dim == 2)
        clip_line(p, (double[3]){-nrm[1], nrm[0], 0}, lo, hi, out);
    else
        clip_plane(p, nrm, lo, hi, out);
}

/* the particles' box with a margin of a quarter of its size (at least 4 radii) */
static void particle_box(const gr_sim *sim, double lo[3], double hi[3])
{
    size_t n = gr_sim_count(sim);
    const double *r = gr_sim_field(sim, GR_FIELD_RADIUS, 0);
    int dim = gr_sim_dim(sim);
    double rmax = 0;
    for (int a = 0; a < 3; a++) {
        lo[a] = n ? INFINITY : -1;
        hi[a] = n ? -INFINITY : 1;
        const double *x = a < dim ? gr_sim_field(sim, GR_FIELD_POSITION, a) : NULL;
        for (size_t i = 0; x && i < n; i++) {
            lo[a] = fmin(lo[a], x[i] - r[i]);
            hi[a] = fmax(hi[a], x[i] + r[i]);
            rmax = fmax(rmax, r[i]);
        }
        if (!x)
            lo[a] = hi[a] = 0;
    }
    for (int a = 0; a < dim; a++) {
        double m = fmax(0.25 * (hi[a] - lo[a]), 4 * rmax);
        lo[a] -= m;
        hi[a] += m;
    }
}

int gr_vtk_write_walls(const gr_sim *sim, const char *path, int format, gr_diag *d)
{
    double lo[3], hi[3];
    particle_box(sim, lo, hi);
    int nw = gr_sim_wall_count(sim), dim = gr_sim_dim(sim);
    poly *shape = calloc((size_t)nw + 1, sizeof *shape);
    if (!shape)
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory writing %s", path);
    size_t np = 0, ncell = 0;
    for (int w = 0; w < nw; w++) {
        wall_shape(sim, w, lo, hi, &shape[w]);
        np += (size_t)shape[w].n;
        ncell += shape[w].n > 0;
    }
    vtp v = {.format = format, .npoints = np};
    double *x = vtp_add(&v, S_POINTS, "position", T_F64, 3, np);
    int32_t *conn = vtp_add(&v, dim == 2 ? S_LINES : S_POLYS, "connectivity", T_I32, 1, np);
    int32_t *off = vtp_add(&v, dim == 2 ? S_LINES : S_POLYS, "offsets", T_I32, 1, ncell);
    int32_t *wall = vtp_add(&v, S_CELLDATA, "wall", T_I32, 1, ncell);
    size_t at = 0, c = 0;
    for (int w = 0; x && conn && off && wall && w < nw; w++) {
        if (!shape[w].n)
            continue;
        for (int k = 0; k < shape[w].n; k++, at++) {
            memcpy(x + 3 * at, shape[w].x[k], 3 * sizeof *x);
            conn[at] = (int32_t)at;
        }
        off[c] = (int32_t)at;
        wall[c++] = w;   /* the wall's index: walls.json names it */
    }
    v.ncells[dim == 2 ? S_LINES : S_POLYS] = ncell;
    free(shape);
    int rc = vtp_write(&v, path, d);
    vtp_free(&v);
    return rc;
}

/* ---- the frame series and their .pvd ------------------------------------------------- */

static int write_pvd(const gr_frames *fr, const char *series, gr_diag *d)
{
    char path[4096], tmp[4200];
    snprintf(path, sizeof path, "%s/%s.pvd", fr->dir, series);
    snprintf(tmp, sizeof tmp, "%s.tmp", path);
    FILE *f = fopen(tmp, "w");
    if (!f)
        return gr_diag_set(d, GR_ERR_IO, "cannot write %s: %s", tmp, strerror(errno));
    fprintf(f, "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n"
            "<Collection>\n");
    for (int k = 0; k < fr->n; k++)
        fprintf(f, "<DataSet timestep=\"%.17g\" file=\"%s_%05d.vtp\"/>\n", fr->time[k], series,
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
    int rc = write_pvd(fr, "particles", d);
    return rc || !fr->contacts ? rc : write_pvd(fr, "contacts", d);
}

int gr_frames_write(gr_frames *fr, gr_sim *sim, gr_diag *d)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/particles_%05d.vtp", fr->dir, fr->n);
    int rc = gr_vtk_write(sim, path, fr->format, d);
    snprintf(path, sizeof path, "%s/contacts_%05d.vtp", fr->dir, fr->n);
    if (!rc && fr->contacts)
        rc = gr_vtk_write_contacts(sim, path, fr->format, d);
    if (rc)
        return rc;
    double *t = realloc(fr->time, (size_t)(fr->n + 1) * sizeof *t);
    if (!t)
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
    fr->time = t;
    t[fr->n++] = gr_sim_time(sim);
    return gr_frames_write_index(fr, d);
}

void gr_frames_free(gr_frames *fr)
{
    free(fr->dir);
    free(fr->time);
    memset(fr, 0, sizeof *fr);
}
