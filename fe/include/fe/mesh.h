/* mesh.h: the finite-element mesh of fe -- nodes, elements, physical groups.
 *
 * Read from Gmsh MSH files (4.1 ASCII or binary, 2.2 ASCII) or built in
 * memory (tests,
 * generated verification meshes).  Element types are those of the shell
 * element family and its loads and supports, with Gmsh's type codes:
 *   FE_LINE2 (1) 2-node line, FE_TRI3 (2) 3-node triangle,
 *   FE_QUAD4 (3) 4-node quadrangle, FE_POINT (15) 1-node point.
 * Any other type is refused with its line.  Node and element tags may be
 * sparse (any positive 64-bit integers); fe works with 0-based indices and
 * keeps the tags for messages and for dofmap.mtx.
 *
 * Physical groups are kept by name (Gmsh "Physical Surface("wall")").  The
 * nodes of a group are the union of its elements' nodes: in MSH 4.1 a node
 * is stored with the lowest-dimensional entity it lies on, so the node
 * blocks of an entity do not list all the nodes of its elements.
 *
 * Errors (PZ_ERR_INPUT, message "file.msh:LINE: ..." naming the item):
 * missing or unsupported $MeshFormat (version; binary other than 4.1 with
 * 8-byte sizes in this machine's byte order), truncated sections (binary
 * sections are reported by byte offset), counts that exceed the file,
 * counts that do not match, bad numbers, NaN or infinite coordinates,
 * duplicate node or element tags, elements that reference missing nodes,
 * unknown element types, physical tags without a name, partitioned meshes.
 */
#ifndef FE_MESH_H
#define FE_MESH_H

#include <stdint.h>

#include "core/ctx.h"

#ifdef __cplusplus
extern "C" {
#endif

enum {
    FE_LINE2 = 1,      /* Gmsh type 1  */
    FE_TRI3 = 2,       /* Gmsh type 2  */
    FE_QUAD4 = 3,      /* Gmsh type 3  */
    FE_POINT = 15      /* Gmsh type 15 */
};

typedef struct fe_group {
    char *name;        /* physical name                                    */
    int dim;           /* 0 points, 1 lines, 2 surfaces                   */
    int tag;           /* physical tag in the file (0 when built)         */
    int nelem;         /* elements of the group                           */
    int *elem;         /* their indices, ascending                        */
    int nnode;         /* nodes of those elements                         */
    int *node;         /* their indices, ascending, unique                */
} fe_group;

typedef struct fe_mesh {
    char *path;        /* file read (or "built"), for messages            */
    int nnode;         /* number of nodes                                 */
    int64_t *ntag;     /* node tags, size nnode                           */
    double *xyz;       /* coordinates [m], 3*nnode (x y z per node)       */
    int nelem;         /* number of elements (all dimensions)             */
    int *etype;        /* FE_* type per element                           */
    int64_t *etag;     /* element tags                                    */
    int *eline;        /* line of the element in the file (0 if built)    */
    int *eptr;         /* element e has nodes enode[eptr[e] .. eptr[e+1]) */
    int *enode;        /* node indices                                    */
    int ngroup;        /* physical groups                                 */
    fe_group *group;
    /* private: tag -> index lookup */
    int64_t *sorted_tag;   /* node tags ascending                         */
    int *sorted_idx;       /* their indices                               */
} fe_mesh;

/* Number of nodes of an element type (0 for an unsupported type). */
int fe_elem_nnodes(int type);
/* Dimension of an element type (-1 for an unsupported type). */
int fe_elem_dim(int type);

/* Read a Gmsh MSH file (4.1 ASCII or binary, 2.2 ASCII).  Allocates *mesh (free with
 * fe_mesh_free).  Returns PZ_OK, PZ_ERR_INPUT (message "path:line: ...")
 * for any fault of the file, PZ_ERR_IO when it cannot be read,
 * PZ_ERR_NOMEM. */
int fe_mesh_read(pz_ctx *c, const char *path, fe_mesh **mesh);

/* The same from a buffer of len bytes; name is used in messages. */
int fe_mesh_parse(pz_ctx *c, const char *name, const char *buf, size_t len,
                  fe_mesh **mesh);

/* Build a mesh in memory: nnode nodes with coordinates xyz (3*nnode) and
 * tags 1..nnode, nelem elements of types etype with node indices (0-based)
 * enode, packed (fe_elem_nnodes(etype[e]) per element), tags 1..nelem.
 * PZ_ERR_INPUT for an unsupported type or an index out of range. */
int fe_mesh_build(pz_ctx *c, int nnode, const double *xyz, int nelem,
                  const int *etype, const int *enode, fe_mesh **mesh);

/* Add a physical group of the given element indices (any order; must all
 * have dimension dim) to a built mesh. */
int fe_mesh_group_add(pz_ctx *c, fe_mesh *mesh, const char *name, int dim,
                      int nelem, const int *elem);

/* The group with this name, or NULL. */
const fe_group *fe_mesh_group(const fe_mesh *mesh, const char *name);

/* Index of the node with this tag, or -1. */
int fe_mesh_node_index(const fe_mesh *mesh, int64_t tag);

/* Free *mesh (NULL fine) and set it to NULL. */
void fe_mesh_free(pz_ctx *c, fe_mesh **mesh);

#ifdef __cplusplus
}
#endif
#endif /* FE_MESH_H */
