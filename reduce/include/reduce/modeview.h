/* modeview.h: mode pictures -- the mode shapes Phi_m (eq. 1.4) on fe's
 * shell mesh, for ParaView (VTK XML) and as PNG pictures (gnuplot).
 *
 * The mesh comes from fe's own artifact mesh.vtu (an ASCII VTK XML
 * UnstructuredGrid: Points, Cells, CellData section / patch_top /
 * patch_bottom / element_tag, PointData node_tag); each row d of Phi_m is
 * the DOF (node tag, component 1-6) of row d of fe's dofmap.mtx.  Only the
 * translations (components 1-3: ux uy uz, global axes, m) are drawn; fixed
 * DOFs, absent from the dofmap, are 0.
 *
 * Written into a folder dir (the reduce stage folder):
 *   modes.vtu            the mesh with one point-data vector per mode,
 *                        "mode_1" ... "mode_r", the mass-normalized
 *                        translations of Phi_m (m / sqrt(kg)), and field
 *                        data freq_hz and mode_number;
 *   modes/mode_<k>.vtu   one file per mode with the vector "displacement"
 *                        scaled to a largest translation of 1
 *                        (dimensionless) and field data freq_hz,
 *                        mode_number;
 *   modes.pvd            a ParaView collection, one DataSet per mode
 *                        (timestep = mode number) pointing at
 *                        modes/mode_<k>.vtu: ParaView's PVD reader loads
 *                        the file of the current time step, so one
 *                        "Warp By Vector" on "displacement" steps through
 *                        the modes with the time controls (a collection
 *                        whose entries all point at modes.vtu would show
 *                        the same arrays at every step);
 *   mode_<k>.png         for the first npng modes: the deformed mesh edges
 *                        (largest translation 10% of the mesh's bounding
 *                        box diagonal) coloured by |u|, over the undeformed
 *                        edges in grey, the frequency in the title
 *                        (gnuplot pngcairo; the data and the script stay in
 *                        modes/: mesh.dat, mode_<k>.dat, modes.gp).
 * All text is deterministic: coordinates %.17g (read back exactly),
 * displacements %.9g, in the order of mesh.vtu.
 */
#ifndef RD_MODEVIEW_H
#define RD_MODEVIEW_H

#include <stdint.h>

#include "core/ctx.h"
#include "core/dense.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct rd_vtu_mesh {
    int nnode;               /* points                                      */
    double *xyz;             /* 3 nnode coordinates, m                      */
    int64_t *ntag;           /* nnode node tags (PointData node_tag)        */
    int ncell;               /* cells                                       */
    int64_t *off;            /* ncell + 1 offsets, off[0] = 0               */
    int64_t *conn;           /* off[ncell] point indices (0-based)          */
    int *type;               /* ncell VTK cell types (5 triangle, 9 quad)   */
    int ncd;                 /* integer cell-data arrays kept               */
    char **cd_name;          /* their names                                 */
    int64_t **cd;            /* ncd arrays of ncell values                  */
} rd_vtu_mesh;

/* Read fe's mesh.vtu (ASCII VTK XML UnstructuredGrid with one Piece).
 * *m is new (rd_vtu_mesh_free).  PZ_ERR_INPUT "path:LINE: ..." for a file
 * that is not such a grid: a missing Piece, Points, connectivity, offsets,
 * types or node_tag array, a binary or appended format, a count that does
 * not match NumberOfPoints / NumberOfCells, a bad or non-finite number,
 * offsets that decrease, a point index out of range; PZ_ERR_IO when it
 * cannot be read; PZ_ERR_NOMEM. */
int rd_vtu_mesh_read(pz_ctx *c, const char *path, rd_vtu_mesh **m);
void rd_vtu_mesh_free(pz_ctx *c, rd_vtu_mesh **m);

/* U (3 nnode x r, rows x y z per point, column i = mode i) from Phi
 * (n x r) through dofmap (n x 2: node tag, component 1-6; dofmap.mtx):
 * U(3 p + k - 1, i) = Phi(d, i) for the row d with (ntag[p], k), k = 1..3.
 * *U is new.  PZ_ERR_INPUT (naming dofmap_name and the row) for a dofmap
 * that is not n x 2, a component outside 1-6, a node tag the mesh lacks,
 * a (tag, component) twice; PZ_ERR_NOMEM. */
int rd_modes_on_mesh(pz_ctx *c, const rd_vtu_mesh *m, const pz_mat *dofmap,
                     const char *dofmap_name, const pz_mat *Phi, pz_mat **U);

/* Write modes.vtu, modes/mode_<k>.vtu, modes.pvd and (npng > 0) the PNG
 * pictures of the first min(npng, r) modes into dir (see the file
 * comment).  U from rd_modes_on_mesh; freq_hz, number: r values.
 * *npng_done (may be NULL): pictures written.  Returns PZ_OK, or
 * PZ_WARNING (a warning recorded, the .vtu/.pvd files written) when gnuplot
 * is missing or fails; PZ_ERR_IO, PZ_ERR_NOMEM. */
int rd_modes_view_write(pz_ctx *c, const char *dir, const rd_vtu_mesh *m,
                        const pz_mat *U, const double *freq_hz,
                        const int *number, int npng, int *npng_done);
/* The pictures alone (what rd_modes_view_write adds after the VTK files):
 * mode_<k>.png of the first min(npng, r) modes of U into dir, their data
 * and gnuplot script into dir/modes/ (made when missing).  The same
 * returns, PZ_WARNING when gnuplot is missing or fails. */
int rd_modes_pictures_write(pz_ctx *c, const char *dir, const rd_vtu_mesh *m,
                            const pz_mat *U, const double *freq_hz,
                            const int *number, int npng, int *npng_done);

/* The pieces of rd_modes_view_write, for a writer of VTK's parallel
 * format (piezoshell-mpi, docs/mpi.md):
 * rd_modes_vtu_write: one VTU at path -- the mesh m, field data freq_hz
 * and mode_number of modes i0..i1-1, point data node_tag and the vectors
 * names[i] = column i0 + i of U times scale[i].  PZ_ERR_IO. */
int rd_modes_vtu_write(pz_ctx *c, const char *path, const rd_vtu_mesh *m,
                       const pz_mat *U, int i0, int i1,
                       const char *const *names, const double *scale,
                       const double *freq_hz, const int *number);
/* Largest translation |u_p| over the points of column i of U. */
double rd_modes_umax(const pz_mat *U, int i);
/* modes.pvd at path: one DataSet per mode, file modes/mode_<k>.<ext>
 * (ext "vtu", or "pvtu" for parallel pieces).  PZ_ERR_IO. */
int rd_modes_pvd_write(pz_ctx *c, const char *path, int r,
                       const int *number, const char *ext);
/* A PUnstructuredGrid master at path over npieces pieces
 * "<piece_prefix><k>.vtu" (relative to path's folder), declaring the cell
 * data of m and the point data node_tag and the nvec vectors names[]
 * (as rd_modes_vtu_write writes them).  PZ_ERR_IO. */
int rd_modes_pvtu_write(pz_ctx *c, const char *path, const rd_vtu_mesh *m,
                        int nvec, const char *const *names, int npieces,
                        const char *piece_prefix);

#ifdef __cplusplus
}
#endif
#endif /* RD_MODEVIEW_H */
