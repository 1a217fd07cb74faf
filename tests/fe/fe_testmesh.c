/* fe_testmesh.c: structured shell meshes for the fe tests (see .h). */
#include "fe_testmesh.h"

#include <stdlib.h>

int fe_test_node(int nv, int i, int j) { return i * (nv + 1) + j; }

int fe_test_grid(pz_ctx *c, int nu, int nv, int tri, fe_test_surface X,
                 const void *data, fe_mesh **mesh)
{
    int nn = (nu + 1) * (nv + 1);
    int ncell = nu * nv, nsurf = tri ? 2 * ncell : ncell;
    int nline = 2 * nu + 2 * nv, ne = nsurf + nline + 4;
    double *xyz = (double *)malloc(3 * (size_t)nn * sizeof(double));
    int *type = (int *)malloc((size_t)ne * sizeof(int));
    int *nodes = (int *)malloc(4 * (size_t)ne * sizeof(int));
    int *list = (int *)malloc((size_t)ne * sizeof(int));
    int i, j, e = 0, p = 0, st = PZ_OK, k, n;
    const char *edge[4] = {"s0", "s1", "t0", "t1"};
    const char *corner[4] = {"c00", "c10", "c01", "c11"};
    int first_line, first_point;
    *mesh = NULL;
    if (!xyz || !type || !nodes || !list) { st = PZ_ERR_NOMEM; goto done; }
    for (i = 0; i <= nu; i++)
        for (j = 0; j <= nv; j++)
            X((double)i / nu, (double)j / nv, data,
              xyz + 3 * fe_test_node(nv, i, j));
    for (i = 0; i < nu; i++)
        for (j = 0; j < nv; j++) {
            int a = fe_test_node(nv, i, j), b = fe_test_node(nv, i + 1, j);
            int cc = fe_test_node(nv, i + 1, j + 1), d = fe_test_node(nv, i, j + 1);
            if (!tri) {
                type[e++] = FE_QUAD4;
                nodes[p++] = a; nodes[p++] = b; nodes[p++] = cc; nodes[p++] = d;
            } else if ((i + j) % 2 == 0) {
                type[e++] = FE_TRI3;
                nodes[p++] = a; nodes[p++] = b; nodes[p++] = cc;
                type[e++] = FE_TRI3;
                nodes[p++] = a; nodes[p++] = cc; nodes[p++] = d;
            } else {
                type[e++] = FE_TRI3;
                nodes[p++] = a; nodes[p++] = b; nodes[p++] = d;
                type[e++] = FE_TRI3;
                nodes[p++] = b; nodes[p++] = cc; nodes[p++] = d;
            }
        }
    first_line = e;
    for (j = 0; j < nv; j++) {           /* s0: i = 0 */
        type[e++] = FE_LINE2;
        nodes[p++] = fe_test_node(nv, 0, j); nodes[p++] = fe_test_node(nv, 0, j + 1);
    }
    for (j = 0; j < nv; j++) {           /* s1: i = nu */
        type[e++] = FE_LINE2;
        nodes[p++] = fe_test_node(nv, nu, j); nodes[p++] = fe_test_node(nv, nu, j + 1);
    }
    for (i = 0; i < nu; i++) {           /* t0: j = 0 */
        type[e++] = FE_LINE2;
        nodes[p++] = fe_test_node(nv, i, 0); nodes[p++] = fe_test_node(nv, i + 1, 0);
    }
    for (i = 0; i < nu; i++) {           /* t1: j = nv */
        type[e++] = FE_LINE2;
        nodes[p++] = fe_test_node(nv, i, nv); nodes[p++] = fe_test_node(nv, i + 1, nv);
    }
    first_point = e;
    type[e++] = FE_POINT; nodes[p++] = fe_test_node(nv, 0, 0);
    type[e++] = FE_POINT; nodes[p++] = fe_test_node(nv, nu, 0);
    type[e++] = FE_POINT; nodes[p++] = fe_test_node(nv, 0, nv);
    type[e++] = FE_POINT; nodes[p++] = fe_test_node(nv, nu, nv);
    st = fe_mesh_build(c, nn, xyz, e, type, nodes, mesh);
    if (st) goto done;
    for (k = 0; k < nsurf; k++) list[k] = k;
    st = fe_mesh_group_add(c, *mesh, "shell", 2, nsurf, list);
    for (k = 0, n = first_line; k < 4 && !st; k++) {
        int cnt = k < 2 ? nv : nu, q;
        for (q = 0; q < cnt; q++) list[q] = n++;
        st = fe_mesh_group_add(c, *mesh, edge[k], 1, cnt, list);
    }
    for (k = 0; k < 4 && !st; k++) {
        list[0] = first_point + k;
        st = fe_mesh_group_add(c, *mesh, corner[k], 0, 1, list);
    }
    if (st) fe_mesh_free(c, mesh);
done:
    free(xyz);
    free(type);
    free(nodes);
    free(list);
    return st;
}

int fe_test_group_where(pz_ctx *c, fe_mesh *m, const char *name,
                        int (*inside)(const double *x, const void *data),
                        const void *data)
{
    int *list = (int *)malloc((size_t)m->nelem * sizeof(int) + 1);
    int e, n = 0, st;
    if (list == NULL) return PZ_ERR_NOMEM;
    for (e = 0; e < m->nelem; e++) {
        double x[3] = {0, 0, 0};
        int a, nv = m->eptr[e + 1] - m->eptr[e];
        if (fe_elem_dim(m->etype[e]) != 2) continue;
        for (a = 0; a < nv; a++) {
            const double *p = m->xyz + 3 * m->enode[m->eptr[e] + a];
            x[0] += p[0] / nv; x[1] += p[1] / nv; x[2] += p[2] / nv;
        }
        if (inside(x, data)) list[n++] = e;
    }
    st = fe_mesh_group_add(c, m, name, 2, n, list);
    free(list);
    return st;
}
