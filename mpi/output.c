/* output.c: what piezoshell-mpi writes from the distributed shapes
 * (pzm.h): the VTK pieces of the mode shapes and the strain-energy overlap
 * of the patch regions.  Both work on a rank's own elements with the mode
 * values at their nodes (owned and ghost) gathered from the distributed
 * eigenvectors by one PETSc VecScatter; the pieces are written here as
 * VTK XML with zlib-compressed appended binary data (vtu_write_binary),
 * the masters by reduce's writers (reduce/modeview.h), the pictures by
 * reduce's renderer on rank 0, the energy terms by reduce's
 * rd_patch_energy_raw (reduce/energy.h).
 * Memory per rank: the nodes of its elements times the modes.
 */
#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <zlib.h>

#include "core/stage.h"
#include "reduce/energy.h"
#include "reduce/modeview.h"
#include "pzm.h"

/* X (nd x ncols, new): X(j, k) = phi[cols[k]] at fe DOF dofs[j].
 * Collective (the scatter). */
static int ghost_values(pz_ctx *c, pzm_model *m, const pzm_modes *p,
                        const int *cols, int ncols, int nd, const int *dofs,
                        pz_mat **X)
{
    int st = PZ_OK;
    PetscInt *idx = NULL;
    IS from = NULL;
    Vec loc = NULL;
    VecScatter sc = NULL;
    const PetscScalar *a;

    *X = NULL;
    st = pz_mat_new(c, nd > 0 ? nd : 1, ncols, X);
    /* this rank's objects, then the status of all before the scatter */
    PZM_TRY(c, st, PetscMalloc1(nd + 1, &idx));
    for (int j = 0; st == PZ_OK && j < nd; j++) idx[j] = m->perm[dofs[j]];
    PZM_TRY(c, st, ISCreateGeneral(PETSC_COMM_SELF, nd, idx,
                                   PETSC_COPY_VALUES, &from));
    PZM_TRY(c, st, VecCreateSeq(PETSC_COMM_SELF, nd, &loc));
    st = pzm_agree(c, st);
    if (st < 0) goto done;
    PZM_CALL(c, st, VecScatterCreate(p->phi[0], from, loc, NULL, &sc));
    for (int k = 0; k < ncols; k++) {
        PZM_CALL(c, st, VecScatterBegin(sc, p->phi[cols[k]], loc,
                                        INSERT_VALUES, SCATTER_FORWARD));
        PZM_CALL(c, st, VecScatterEnd(sc, p->phi[cols[k]], loc,
                                      INSERT_VALUES, SCATTER_FORWARD));
        PZM_CALL(c, st, VecGetArrayRead(loc, &a));
        for (int j = 0; j < nd; j++) PZ_AT(*X, j, k) = a[j];
        PZM_CALL(c, st, VecRestoreArrayRead(loc, &a));
    }
done:
    st = pzm_agree(c, st);
    if (st < 0) pz_mat_free(c, X);
    VecScatterDestroy(&sc);
    VecDestroy(&loc);
    ISDestroy(&from);
    if (idx) PetscFree(idx);
    return st;
}

/* The nodes of this rank's elements (ascending mesh indices): *node (new,
 * *nn of them), pos[k] their index or -1 (new, mesh->nnode). */
static int own_nodes(pz_ctx *c, const pzm_model *m, int **node, int *nn,
                     int **pos)
{
    const fe_mesh *mesh = m->mesh;
    int k = 0;
    *nn = 0;
    *node = NULL;
    *pos = (int *)pz_malloc(c, (size_t)mesh->nnode + 1, sizeof(int));
    if (*pos == NULL) return PZ_ERR_NOMEM;
    for (int v = 0; v < mesh->nnode; v++) (*pos)[v] = -1;
    for (int j = 0; j < m->nelem_local; j++) {
        int e = m->mine[j];
        for (int a = mesh->eptr[e]; a < mesh->eptr[e + 1]; a++)
            (*pos)[mesh->enode[a]] = 0;
    }
    for (int v = 0; v < mesh->nnode; v++) k += (*pos)[v] == 0;
    *node = (int *)pz_malloc(c, (size_t)k + 1, sizeof(int));
    if (*node == NULL) { PZ_FREE(c, pos); return PZ_ERR_NOMEM; }
    k = 0;
    for (int v = 0; v < mesh->nnode; v++)
        if ((*pos)[v] == 0) {
            (*pos)[v] = k;
            (*node)[k++] = v;
        }
    *nn = k;
    return PZ_OK;
}

/* fe's mesh.vtu restricted to the ne elements elem[] (mesh indices) and
 * the nn points node[] (pos: mesh node -> point), as an rd_vtu_mesh: cell
 * data section, patch_top, patch_bottom, element_tag as fe/src/stage.c
 * writes them.  This rank's piece: its elements and their nodes; the
 * whole mesh.vtu: every shell element and every node. */
static int piece_mesh(pz_ctx *c, const pzm_model *m, const int *elem, int ne,
                      const int *node, int nn, const int *pos,
                      rd_vtu_mesh **out)
{
    static const char *const cdn[4] = {"section", "patch_top",
                                       "patch_bottom", "element_tag"};
    const fe_mesh *mesh = m->mesh;
    int64_t q = 0;
    rd_vtu_mesh *v = (rd_vtu_mesh *)pz_calloc(c, 1, sizeof *v);
    *out = NULL;
    if (v == NULL) return PZ_ERR_NOMEM;
    v->nnode = nn;
    v->ncell = ne;
    v->xyz = (double *)pz_malloc(c, 3 * (size_t)nn + 1, sizeof(double));
    v->ntag = (int64_t *)pz_malloc(c, (size_t)nn + 1, sizeof(int64_t));
    v->off = (int64_t *)pz_malloc(c, (size_t)ne + 1, sizeof(int64_t));
    v->type = (int *)pz_malloc(c, (size_t)ne + 1, sizeof(int));
    v->cd_name = (char **)pz_calloc(c, 4, sizeof(char *));
    v->cd = (int64_t **)pz_calloc(c, 4, sizeof(int64_t *));
    if (!v->xyz || !v->ntag || !v->off || !v->type || !v->cd_name || !v->cd)
        goto nomem;
    for (int k = 0; k < nn; k++) {
        memcpy(v->xyz + 3 * k, mesh->xyz + 3 * node[k], 3 * sizeof(double));
        v->ntag[k] = mesh->ntag[node[k]];
    }
    v->off[0] = 0;
    for (int j = 0; j < ne; j++) {
        int e = elem[j];
        q += mesh->eptr[e + 1] - mesh->eptr[e];
        v->off[j + 1] = q;
        v->type[j] = mesh->etype[e] == FE_QUAD4 ? 9 : 5;
    }
    v->conn = (int64_t *)pz_malloc(c, (size_t)q + 1, sizeof(int64_t));
    if (v->conn == NULL) goto nomem;
    q = 0;
    for (int j = 0; j < ne; j++) {
        int e = elem[j];
        for (int a = mesh->eptr[e]; a < mesh->eptr[e + 1]; a++)
            v->conn[q++] = pos[mesh->enode[a]];
    }
    for (int t = 0; t < 4; t++) {
        v->cd_name[t] = pz_asprintf(c, "%s", cdn[t]);
        v->cd[t] = (int64_t *)pz_malloc(c, (size_t)ne + 1, sizeof(int64_t));
        v->ncd = t + 1;
        if (v->cd_name[t] == NULL || v->cd[t] == NULL) goto nomem;
        for (int j = 0; j < ne; j++) {
            int e = elem[j];
            v->cd[t][j] = t == 0 ? m->L->elem_section[e]
                        : t == 1 ? m->L->ptop[e]
                        : t == 2 ? m->L->pbot[e] : (int64_t)mesh->etag[e];
        }
    }
    *out = v;
    return PZ_OK;
nomem:
    rd_vtu_mesh_free(c, &v);
    return PZ_ERR_NOMEM;
}

/* ---- the pieces in VTK XML, appended binary data, zlib ----------------- */

/* VTK's zlib block layout (vtkZLibDataCompressor, header_type UInt64): the
 * array's bytes in blocks of PZM_VTK_BLOCK, each compressed on its own;
 * in front of them UInt64 [number of blocks, block size, size of a
 * partial last block (0: the last is full), compressed size of each
 * block]. */
#define PZM_VTK_BLOCK 32768
#define PZM_VTK_LEVEL 1             /* zlib's fastest */

typedef struct vtk_enc {
    unsigned char *b;        /* header + compressed blocks */
    uint64_t len;
} vtk_enc;

static int vtk_encode(pz_ctx *c, const void *data, uint64_t nbytes,
                      vtk_enc *e)
{
    uint64_t nb = (nbytes + PZM_VTK_BLOCK - 1) / PZM_VTK_BLOCK, *h;
    uLong bound = compressBound(PZM_VTK_BLOCK);
    size_t cap = (size_t)(8 * (3 + nb)) + (size_t)nb * bound + 1;
    e->len = 0;
    e->b = (unsigned char *)pz_malloc(c, cap, 1);
    if (e->b == NULL) return PZ_ERR_NOMEM;
    h = (uint64_t *)(void *)e->b;
    h[0] = nb;
    h[1] = PZM_VTK_BLOCK;
    h[2] = nbytes % PZM_VTK_BLOCK;
    e->len = 8 * (3 + nb);
    for (uint64_t k = 0; k < nb; k++) {
        uLong in = (uLong)(k + 1 < nb || h[2] == 0 ? PZM_VTK_BLOCK : h[2]);
        uLongf out = bound;
        if (compress2(e->b + e->len, &out,
                      (const Bytef *)data + k * PZM_VTK_BLOCK, in,
                      PZM_VTK_LEVEL) != Z_OK)
            return PZ_ERROR(c, PZ_ERR_INTERNAL, "zlib compress2 failed");
        h[3 + k] = out;
        e->len += out;
    }
    return PZ_OK;
}

static void vtk_head(FILE *f, const char *type, const char *name, int ncomp,
                     uint64_t *off, const vtk_enc *e)
{
    fprintf(f, "<DataArray type=\"%s\"", type);
    if (name != NULL) fprintf(f, " Name=\"%s\"", name);
    if (ncomp > 1) fprintf(f, " NumberOfComponents=\"%d\"", ncomp);
    fprintf(f, " format=\"appended\" offset=\"%llu\"/>\n",
            (unsigned long long)*off);
    *off += e->len;
}

/* One piece at path, the layout and array types of reduce's
 * rd_modes_vtu_write (field data freq_hz, mode_number; Points Float64;
 * Cells connectivity and offsets Int64, types UInt8; the cell data Int64;
 * point data node_tag Int64 and the Float64 vectors names[i] = column
 * i0 + i of U times scale[i]: the .pvtu masters of rd_modes_pvtu_write
 * declare these), every array but the small field data (ASCII) in one
 * <AppendedData encoding="raw"> section, zlib-compressed
 * (compressor="vtkZLibDataCompressor", header_type="UInt64", the machine's
 * byte order as byte_order says; offset= counts from the byte after the
 * '_').  The doubles are stored bit for bit.  PZ_ERR_IO "cannot write
 * PATH: ...", PZ_ERR_NOMEM. */
static int vtu_write_binary(pz_ctx *c, const char *path, const rd_vtu_mesh *v,
                            const pz_mat *U, int i0, int i1,
                            const char *const *names, const double *scale,
                            const double *freq_hz, const int *number)
{
    const uint16_t one = 1;
    const char *order = *(const unsigned char *)&one ? "LittleEndian"
                                                      : "BigEndian";
    uint64_t off = 0, nn = (uint64_t)v->nnode, nc = (uint64_t)v->ncell;
    uint64_t nconn = (uint64_t)v->off[v->ncell];
    int na = 5 + v->ncd + (i1 - i0), k = 0, st = PZ_OK, bad;
    unsigned char *types = NULL;
    double *buf = NULL;
    vtk_enc *e = NULL;
    FILE *f = NULL;

    types = (unsigned char *)pz_malloc(c, (size_t)nc + 1, 1);
    buf = (double *)pz_malloc(c, 3 * (size_t)nn + 1, sizeof(double));
    e = (vtk_enc *)pz_calloc(c, (size_t)na, sizeof *e);
    if (types == NULL || buf == NULL || e == NULL) {
        st = PZ_ERR_NOMEM;
        goto done;
    }
    for (uint64_t q = 0; q < nc; q++) types[q] = (unsigned char)v->type[q];
    /* the arrays, encoded in the order of the file */
    st = vtk_encode(c, v->xyz, 24 * nn, &e[k++]);
    if (st == PZ_OK) st = vtk_encode(c, v->conn, 8 * nconn, &e[k++]);
    if (st == PZ_OK) st = vtk_encode(c, v->off + 1, 8 * nc, &e[k++]);
    if (st == PZ_OK) st = vtk_encode(c, types, nc, &e[k++]);
    for (int a = 0; st == PZ_OK && a < v->ncd; a++)
        st = vtk_encode(c, v->cd[a], 8 * nc, &e[k++]);
    if (st == PZ_OK) st = vtk_encode(c, v->ntag, 8 * nn, &e[k++]);
    for (int i = i0; st == PZ_OK && i < i1; i++) {
        double sc = scale[i - i0];
        for (uint64_t q = 0; q < 3 * nn; q++)
            buf[q] = sc == 1.0 ? PZ_AT(U, q, i) : sc * PZ_AT(U, q, i);
        st = vtk_encode(c, buf, 24 * nn, &e[k++]);
    }
    if (st != PZ_OK) goto done;
    f = fopen(path, "wb");
    if (f == NULL) {
        st = PZ_ERROR(c, PZ_ERR_IO, "cannot write %s: %s", path,
                      strerror(errno));
        goto done;
    }
    k = 0;
    fprintf(f, "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\""
            " version=\"1.0\" byte_order=\"%s\" header_type=\"UInt64\""
            " compressor=\"vtkZLibDataCompressor\">\n<UnstructuredGrid>\n"
            "<FieldData>\n<DataArray type=\"Float64\" Name=\"freq_hz\""
            " NumberOfTuples=\"%d\" format=\"ascii\">\n", order, i1 - i0);
    for (int i = i0; i < i1; i++) fprintf(f, "%.17g\n", freq_hz[i]);
    fprintf(f, "</DataArray>\n<DataArray type=\"Int64\" Name=\"mode_number\""
            " NumberOfTuples=\"%d\" format=\"ascii\">\n", i1 - i0);
    for (int i = i0; i < i1; i++) fprintf(f, "%d\n", number[i]);
    fprintf(f, "</DataArray>\n</FieldData>\n<Piece NumberOfPoints=\"%d\""
            " NumberOfCells=\"%d\">\n<Points>\n", v->nnode, v->ncell);
    vtk_head(f, "Float64", NULL, 3, &off, &e[k++]);
    fprintf(f, "</Points>\n<Cells>\n");
    vtk_head(f, "Int64", "connectivity", 1, &off, &e[k++]);
    vtk_head(f, "Int64", "offsets", 1, &off, &e[k++]);
    vtk_head(f, "UInt8", "types", 1, &off, &e[k++]);
    fprintf(f, "</Cells>\n");
    if (v->ncd > 0) {
        fprintf(f, "<CellData Scalars=\"%s\">\n", v->cd_name[0]);
        for (int a = 0; a < v->ncd; a++)
            vtk_head(f, "Int64", v->cd_name[a], 1, &off, &e[k++]);
        fprintf(f, "</CellData>\n");
    }
    fprintf(f, "<PointData Scalars=\"node_tag\" Vectors=\"%s\">\n",
            names[0]);
    vtk_head(f, "Int64", "node_tag", 1, &off, &e[k++]);
    for (int i = i0; i < i1; i++)
        vtk_head(f, "Float64", names[i - i0], 3, &off, &e[k++]);
    fprintf(f, "</PointData>\n</Piece>\n</UnstructuredGrid>\n"
            "<AppendedData encoding=\"raw\">\n_");
    for (k = 0; k < na; k++) fwrite(e[k].b, 1, (size_t)e[k].len, f);
    fprintf(f, "\n</AppendedData>\n</VTKFile>\n");
done:
    if (f != NULL) {
        bad = ferror(f);
        if ((fclose(f) != 0 || bad) && st == PZ_OK)
            st = PZ_ERROR(c, PZ_ERR_IO, "cannot write %s: %s", path,
                          strerror(errno));
    }
    for (k = 0; e != NULL && k < na; k++) pz_free(c, e[k].b);
    pz_free(c, e);
    pz_free(c, types);
    pz_free(c, buf);
    return st;
}

int pzm_write_modes_vtk(pz_ctx *c, pzm_model *m, const pzm_modes *p,
                        const int *cols, int ncols, const double *freq_hz,
                        const int *number, const char *dir)
{
    int st = PZ_OK, nn = 0, nd = 0, *node = NULL, *pos = NULL, *dofs = NULL;
    int *row = NULL;
    rd_vtu_mesh *v = NULL;
    pz_mat *X = NULL, *U = NULL;
    char **names = NULL, *path = NULL, *pre = NULL;
    double *one = NULL, *mx = NULL, *gmx = NULL;

    st = own_nodes(c, m, &node, &nn, &pos);
    if (st == PZ_OK)
        st = piece_mesh(c, m, m->mine, m->nelem_local, node, nn, pos, &v);
    if (st == PZ_OK) {
        dofs = (int *)pz_malloc(c, 3 * (size_t)nn + 1, sizeof(int));
        row = (int *)pz_malloc(c, 3 * (size_t)nn + 1, sizeof(int));
        names = (char **)pz_calloc(c, (size_t)ncols + 1, sizeof(char *));
        one = (double *)pz_malloc(c, (size_t)ncols + 1, sizeof(double));
        mx = (double *)pz_calloc(c, (size_t)ncols + 1, sizeof(double));
        gmx = (double *)pz_calloc(c, (size_t)ncols + 1, sizeof(double));
        if (!dofs || !row || !names || !one || !mx || !gmx) st = PZ_ERR_NOMEM;
    }
    for (int i = 0; st == PZ_OK && i < ncols; i++) {
        names[i] = pz_asprintf(c, "mode_%d", number[i]);
        if (names[i] == NULL) st = PZ_ERR_NOMEM;
        one[i] = 1.0;
    }
    /* translations of the piece's nodes (fixed DOFs: 0) */
    for (int k = 0; st == PZ_OK && k < nn; k++)
        for (int a = 0; a < 3; a++) {
            int d = m->L->node_dof[6 * node[k] + a];
            row[3 * k + a] = d >= 0 ? nd : -1;
            if (d >= 0) dofs[nd++] = d;
        }
    st = pzm_agree(c, st);
    if (st < 0) goto done;
    st = ghost_values(c, m, p, cols, ncols, nd, dofs, &X);
    if (st < 0) goto done;
    st = pz_mat_new(c, 3 * (nn > 0 ? nn : 1), ncols, &U);
    for (int i = 0; st == PZ_OK && i < ncols; i++) {
        for (int q = 0; q < 3 * nn; q++)
            PZ_AT(U, q, i) = row[q] >= 0 ? PZ_AT(X, row[q], i) : 0.0;
        mx[i] = nn > 0 ? rd_modes_umax(U, i) : 0.0;
    }
    st = pzm_agree(c, st);
    if (st < 0) goto done;
    MPI_Allreduce(mx, gmx, ncols, MPI_DOUBLE, MPI_MAX, PETSC_COMM_WORLD);
    if (pzm_rank == 0) {
        path = pz_asprintf(c, "%s/modes", dir);
        st = path ? pz_mkdirs(c, path) : PZ_ERR_NOMEM;
        PZ_FREE(c, &path);
    }
    st = pzm_agree(c, st);
    if (st < 0) goto done;
    /* every mode in one set of pieces */
    path = pz_asprintf(c, "%s/modes/modes_p%d.vtu", dir, pzm_rank);
    st = path ? vtu_write_binary(c, path, v, U, 0, ncols,
                                 (const char *const *)names, one, freq_hz,
                                 number) : PZ_ERR_NOMEM;
    PZ_FREE(c, &path);
    /* one set per mode, "displacement" scaled by the global largest */
    for (int i = 0; st == PZ_OK && i < ncols; i++) {
        const char *disp = "displacement";
        double s1 = gmx[i] > 0 ? 1.0 / gmx[i] : 1.0;
        path = pz_asprintf(c, "%s/modes/mode_%d_p%d.vtu", dir, number[i],
                           pzm_rank);
        st = path ? vtu_write_binary(c, path, v, U, i, i + 1, &disp, &s1,
                                     freq_hz, number) : PZ_ERR_NOMEM;
        PZ_FREE(c, &path);
    }
    if (st == PZ_OK && pzm_rank == 0) {
        const char *disp = "displacement";
        path = pz_asprintf(c, "%s/modes.pvtu", dir);
        st = path ? rd_modes_pvtu_write(c, path, v, ncols,
                                        (const char *const *)names, pzm_size,
                                        "modes/modes_p") : PZ_ERR_NOMEM;
        PZ_FREE(c, &path);
        for (int i = 0; st == PZ_OK && i < ncols; i++) {
            path = pz_asprintf(c, "%s/modes/mode_%d.pvtu", dir, number[i]);
            pre = pz_asprintf(c, "mode_%d_p", number[i]);
            st = path && pre ? rd_modes_pvtu_write(c, path, v, 1, &disp,
                                                   pzm_size, pre)
                             : PZ_ERR_NOMEM;
            PZ_FREE(c, &path);
            PZ_FREE(c, &pre);
        }
        if (st == PZ_OK) {
            path = pz_asprintf(c, "%s/modes.pvd", dir);
            st = path ? rd_modes_pvd_write(c, path, ncols, number, "pvtu")
                      : PZ_ERR_NOMEM;
            PZ_FREE(c, &path);
        }
    }
done:
    st = pzm_agree(c, st);
    for (int i = 0; names && i < ncols; i++) pz_free(c, names[i]);
    pz_free(c, names);
    pz_free(c, path);
    pz_free(c, pre);
    pz_free(c, one);
    pz_free(c, mx);
    pz_free(c, gmx);
    pz_free(c, node);
    pz_free(c, pos);
    pz_free(c, dofs);
    pz_free(c, row);
    rd_vtu_mesh_free(c, &v);
    pz_mat_free(c, &X);
    pz_mat_free(c, &U);
    return st;
}

int pzm_patch_energy(pz_ctx *c, pzm_model *m, const pzm_modes *p,
                     const int *cols, const double *lambda, int P,
                     pz_mat **energy, double **area)
{
    const fe_mesh *mesh = m->mesh;
    int st = PZ_OK, np = m->cm->model.npatch, nd = 0, *full = NULL;
    int *dofs = NULL;
    unsigned char *emask = NULL;
    pz_mat *X = NULL, *raw = NULL;
    double *ar = NULL;

    *energy = NULL;
    *area = NULL;
    emask = (unsigned char *)pz_calloc(c, (size_t)mesh->nelem + 1, 1);
    full = (int *)pz_malloc(c, 6 * (size_t)mesh->nnode + 1, sizeof(int));
    dofs = (int *)pz_malloc(c, (size_t)m->n + 1, sizeof(int));
    ar = (double *)pz_calloc(c, (size_t)np + 1, sizeof(double));
    if (!emask || !full || !dofs || !ar) st = PZ_ERR_NOMEM;
    if (st == PZ_OK) st = pz_mat_new(c, np, P, &raw);
    if (st == PZ_OK) st = pz_mat_new(c, np, P, energy);
    if (st == PZ_OK) {
        *area = (double *)pz_calloc(c, (size_t)np + 1, sizeof(double));
        if (*area == NULL) st = PZ_ERR_NOMEM;
    }
    if (st == PZ_OK) {
        for (int j = 0; j < m->nelem_local; j++) emask[m->mine[j]] = 1;
        for (size_t k = 0; k < 6 * (size_t)mesh->nnode; k++) full[k] = -1;
        /* the DOFs of the nodes of this rank's elements */
        for (int j = 0; j < m->nelem_local; j++) {
            int e = m->mine[j];
            for (int a = mesh->eptr[e]; a < mesh->eptr[e + 1]; a++)
                for (int cp = 0; cp < 6; cp++) {
                    size_t s = 6 * (size_t)mesh->enode[a] + (size_t)cp;
                    int d = m->L->node_dof[s];
                    if (d >= 0 && full[s] < 0) {
                        full[s] = nd;
                        dofs[nd++] = d;
                    }
                }
        }
    }
    st = pzm_agree(c, st);
    if (st < 0) goto done;
    st = ghost_values(c, m, p, cols, P, nd, dofs, &X);
    if (st < 0) goto done;
    st = rd_patch_energy_raw(c, mesh, &m->cm->model, emask, full, X, P, raw,
                             ar);
    st = pzm_agree(c, st);
    if (st < 0) goto done;
    MPI_Allreduce(raw->x, (*energy)->x, np * P, MPI_DOUBLE, MPI_SUM,
                  PETSC_COMM_WORLD);
    MPI_Allreduce(ar, *area, np, MPI_DOUBLE, MPI_SUM, PETSC_COMM_WORLD);
    /* fraction of the mode's strain energy, phi' K phi = lambda */
    for (int q = 0; q < np; q++)
        for (int i = 0; i < P; i++)
            PZ_AT(*energy, q, i) = lambda[i] > 0
                                   ? PZ_AT(*energy, q, i) / lambda[i] : 0.0;
done:
    if (st < 0) {
        pz_mat_free(c, energy);
        PZ_FREE(c, area);
    }
    pz_free(c, emask);
    pz_free(c, full);
    pz_free(c, dofs);
    pz_free(c, ar);
    pz_mat_free(c, &X);
    pz_mat_free(c, &raw);
    return st;
}

int pzm_write_pictures(pz_ctx *c, pzm_model *m, const pzm_modes *p,
                       const int *cols, int ncols, const double *freq_hz,
                       const int *number, int npic, const char *dir,
                       int *npng)
{
    const fe_mesh *mesh = m->mesh;
    int st = PZ_OK, ne = 0, *elem = NULL, *node = NULL;
    Vec z = NULL;
    VecScatter sc = NULL;
    pz_mat *U = NULL;
    rd_vtu_mesh *v = NULL;
    const PetscScalar *x;

    *npng = 0;
    if (npic > ncols) npic = ncols;
    if (npic < 1) return PZ_OK;
    if (pzm_rank == 0) st = pz_mat_new(c, 3 * mesh->nnode, npic, &U);
    st = pzm_agree(c, st);
    if (st < 0) return st;
    /* the first npic shapes, whole, on rank 0 (one vector at a time) */
    PZM_CALL(c, st, VecScatterCreateToZero(p->phi[0], &sc, &z));
    for (int k = 0; k < npic; k++) {
        PZM_CALL(c, st, VecScatterBegin(sc, p->phi[cols[k]], z, INSERT_VALUES,
                                        SCATTER_FORWARD));
        PZM_CALL(c, st, VecScatterEnd(sc, p->phi[cols[k]], z, INSERT_VALUES,
                                      SCATTER_FORWARD));
        if (pzm_rank != 0) continue;
        PZM_CALL(c, st, VecGetArrayRead(z, &x));
        /* translations in the rows of rd_modes_on_mesh: fixed DOFs 0 */
        for (int q = 0; q < mesh->nnode; q++)
            for (int a = 0; a < 3; a++) {
                int d = m->L->node_dof[6 * q + a];
                PZ_AT(U, 3 * q + a, k) = d >= 0 ? x[m->perm[d]] : 0.0;
            }
        PZM_CALL(c, st, VecRestoreArrayRead(z, &x));
    }
    if (pzm_rank != 0) goto done;
    /* fe's mesh.vtu: every node, every shell element */
    elem = (int *)pz_malloc(c, (size_t)mesh->nelem + 1, sizeof(int));
    node = (int *)pz_malloc(c, (size_t)mesh->nnode + 1, sizeof(int));
    if (elem == NULL || node == NULL) { st = PZ_ERR_NOMEM; goto done; }
    for (int e = 0; e < mesh->nelem; e++)
        if (m->L->elem_section[e] >= 0) elem[ne++] = e;
    for (int q = 0; q < mesh->nnode; q++) node[q] = q;
    st = piece_mesh(c, m, elem, ne, node, mesh->nnode, node, &v);
    if (st != PZ_OK) goto done;
    /* reduce's renderer: the pictures into dir, their data and script
     * into dir/modes/, where serial reduce leaves them */
    st = rd_modes_pictures_write(c, dir, v, U, freq_hz, number, npic, npng);
done:
    st = pzm_agree(c, st);
    VecScatterDestroy(&sc);
    VecDestroy(&z);
    pz_mat_free(c, &U);
    rd_vtu_mesh_free(c, &v);
    pz_free(c, elem);
    pz_free(c, node);
    return st;
}
