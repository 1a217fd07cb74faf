/* fz_gmsh.c: fuzz target for fe's Gmsh reader, MSH 2.2 and 4.1 ASCII
 * (fe_mesh_parse; fe/mesh.h).
 *
 * Contract checked beyond the sanitizers: the status contract of
 * fz_common.h (a refused mesh leaves *mesh NULL and a one-line message);
 * an accepted mesh is consistent as mesh.h describes it: finite
 * coordinates, supported element types with the right node count, node
 * indices in range, element lines positive, tags unique (the tag lookup
 * gives back each node's own index), groups named, their element and node
 * lists ascending, unique, in range, and of the group's dimension; every
 * group can be found by its name.  Nothing is left allocated. */
#include <math.h>
#include <string.h>

#include "fe/mesh.h"
#include "fz_common.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static void fz_ascending(const int *v, int n, int bound, const char *what)
{
    int k;
    for (k = 0; k < n; k++) {
        if (v[k] < 0 || v[k] >= bound)
            fz_fail("%s: index %d out of range 0..%d", what, v[k], bound - 1);
        if (k > 0 && v[k] <= v[k - 1])
            fz_fail("%s: not ascending and unique at %d", what, k);
    }
}

static void fz_mesh_check(const fe_mesh *m)
{
    int e, k, g;
    if (m->nnode < 0 || m->nelem < 0 || m->ngroup < 0)
        fz_fail("mesh: counts %d %d %d", m->nnode, m->nelem, m->ngroup);
    for (k = 0; k < 3 * m->nnode; k++)
        if (!isfinite(m->xyz[k])) fz_fail("mesh: non-finite coordinate");
    for (k = 0; k < m->nnode; k++)
        if (fe_mesh_node_index(m, m->ntag[k]) != k)
            fz_fail("mesh: tag %lld of node %d looks up as %d",
                    (long long)m->ntag[k], k,
                    fe_mesh_node_index(m, m->ntag[k]));
    if (m->nelem > 0 && m->eptr[0] != 0) fz_fail("mesh: eptr[0] != 0");
    for (e = 0; e < m->nelem; e++) {
        int nn = fe_elem_nnodes(m->etype[e]);
        if (nn <= 0) fz_fail("mesh: element %d of type %d", e, m->etype[e]);
        if (m->eptr[e + 1] - m->eptr[e] != nn)
            fz_fail("mesh: element %d has %d nodes, type %d needs %d", e,
                    m->eptr[e + 1] - m->eptr[e], m->etype[e], nn);
        for (k = m->eptr[e]; k < m->eptr[e + 1]; k++)
            if (m->enode[k] < 0 || m->enode[k] >= m->nnode)
                fz_fail("mesh: element %d node index %d", e, m->enode[k]);
        if (m->eline != NULL && m->eline[e] < 1)
            fz_fail("mesh: element %d read at line %d", e, m->eline[e]);
    }
    for (g = 0; g < m->ngroup; g++) {
        const fe_group *gr = &m->group[g];
        if (gr->name == NULL) fz_fail("mesh: group %d without a name", g);
        fz_ascending(gr->elem, gr->nelem, m->nelem, "group elements");
        fz_ascending(gr->node, gr->nnode, m->nnode, "group nodes");
        for (k = 0; k < gr->nelem; k++)
            if (fe_elem_dim(m->etype[gr->elem[k]]) != gr->dim)
                fz_fail("mesh: group '%s' of dimension %d holds an element "
                        "of dimension %d", gr->name, gr->dim,
                        fe_elem_dim(m->etype[gr->elem[k]]));
        if (fe_mesh_group(m, gr->name) == NULL)
            fz_fail("mesh: group '%s' not found by name", gr->name);
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    pz_ctx c;
    fe_mesh *m = NULL;
    int st;
    fz_ctx_begin(&c);
    st = fe_mesh_parse(&c, "fuzz.msh", (const char *)data, size, &m);
    fz_check_status(&c, st, "fe_mesh_parse");
    if (st < 0 && m != NULL) fz_fail("fe_mesh_parse: error and a mesh");
    if (st >= 0) {
        if (m == NULL) fz_fail("fe_mesh_parse: ok without a mesh");
        fz_mesh_check(m);
        fe_mesh_free(&c, &m);
    }
    fz_check_peak(&c, size, 64, "fe_mesh_parse");
    fz_ctx_end(&c, st, "fe_mesh_parse");
    return 0;
}
