/* fe_testmesh.h: structured shell meshes for the fe tests.
 *
 * fe_test_grid builds an (nu x nv)-quad grid (or 2 triangles per cell) on a
 * parametric surface X(s, t), s, t in [0, 1], with physical groups
 *   "shell" (all 2-D elements), edges "s0" "s1" "t0" "t1" (2-node lines),
 *   corner points "c00" "c10" "c01" "c11" (1-node points).
 * Node (i, j) (i along s, j along t) has index i * (nv + 1) + j.
 */
#ifndef FE_TESTMESH_H
#define FE_TESTMESH_H

#include "fe/mesh.h"

typedef void (*fe_test_surface)(double s, double t, const void *data,
                                double x[3]);

int fe_test_grid(pz_ctx *c, int nu, int nv, int tri, fe_test_surface X,
                 const void *data, fe_mesh **mesh);

/* Index of grid node (i, j). */
int fe_test_node(int nv, int i, int j);

/* Add a group of the elements whose centroid satisfies inside(x). */
int fe_test_group_where(pz_ctx *c, fe_mesh *m, const char *name,
                        int (*inside)(const double *x, const void *data),
                        const void *data);

#endif
