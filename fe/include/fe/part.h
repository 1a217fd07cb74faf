/* part.h: the model of fe/model.h assembled in parts (element subsets), for
 * distributed assembly (piezoshell-mpi, docs/mpi.md).
 *
 * fe_assemble builds the whole fe_system in one process.  A distributed
 * program instead
 *   1. numbers the DOFs of the whole model (fe_layout_build: sections,
 *      patch faces, supports -> node_dof, exactly fe_assemble's numbering
 *      and its checks of groups, sections and patches);
 *   2. assembles, on each process, the elements it owns (fe_part_assemble:
 *      fe_assemble itself on a mesh of those elements, with the sections
 *      and patches that meet them and no supports, springs or channels;
 *      the part's DOFs are mapped to the global numbering by gdof);
 *   3. sums the parts' patch couplings Kuv and capacitances, and builds the
 *      rest from them (fe_part_finish: springs, the open-circuit stiffening
 *      k k'/C of voltage sensors, Bu, Cy, Bu_patch, Cy_patch, Ew, Cm), as
 *      fe_assemble does (model.h's equations).
 * Then K = sum of the parts' K + finish's K, M = sum of the parts' M, and
 * every other matrix is finish's; tests/fe/test_part.c checks this against
 * fe_assemble.
 */
#ifndef FE_PART_H
#define FE_PART_H

#include <stdint.h>

#include "core/ctx.h"
#include "core/mm.h"
#include "fe/mesh.h"
#include "fe/model.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct fe_layout {
    int n;                 /* free DOFs of the model                       */
    int nnode, nelem;      /* of the mesh                                  */
    int nshell;            /* elements in a section                        */
    int *node_dof;         /* 6*nnode: DOF of (node, comp), -1 fixed/none  */
    int *active;           /* nnode: 1 for a node of a section element     */
    int *elem_section;     /* nelem: section index or -1                   */
    int *ptop, *pbot;      /* nelem: patch on the top / bottom face, -1    */
} fe_layout;

/* The DOF numbering and the checks of the model's groups, sections,
 * patches and supports (PZ_ERR_INPUT): fe_assemble's own first step, so
 * the distributed assembly numbers exactly as it does.
 * Allocates *L (fe_layout_free).  PZ_ERR_NOMEM. */
int fe_layout_build(pz_ctx *c, const fe_mesh *mesh, const fe_model *md,
                    fe_layout **L);
void fe_layout_free(pz_ctx *c, fe_layout **L);

/* The mesh's physical group `group`, or NULL with *st = PZ_ERR_INPUT (the
 * message names who, the group and the mesh file) when it is missing or
 * empty: the check fe_assemble makes of every group the model names. */
const fe_group *fe_group_need(pz_ctx *c, const fe_mesh *mesh,
                              const char *group, const char *who, int *st);

typedef struct fe_part {
    fe_system *sys;        /* fe_assemble of the part (local DOFs), or
                              NULL for an empty part                       */
    int *gdof;             /* sys->n: global DOF of each local DOF, -1 for
                              a DOF the supports fix                       */
    int *gpatch;           /* sys->npatch: global patch of each column     */
} fe_part;

/* Assemble the nel elements elem[] (mesh indices; those outside every
 * section are skipped) as in the file comment.  Element errors name the
 * mesh file, line and element tag as fe_assemble's do.  Allocates *P
 * (fe_part_free).  PZ_ERR_INPUT, PZ_ERR_NOMEM, PZ_ERR_NUMERIC. */
int fe_part_assemble(pz_ctx *c, const fe_mesh *mesh, const fe_model *md,
                     const fe_layout *L, int nel, const int *elem,
                     fe_part **P);
void fe_part_free(pz_ctx *c, fe_part **P);

/* The non-element part of the system from the summed patch coupling Kuv
 * (L->n x npatch, global DOFs) and blocked capacitances cap (npatch, F):
 * a new fe_system (fe_system_free) with n, nnode, node_dof, dof_tag,
 * dof_comp, K (springs and open-circuit stiffening only, symmetric
 * lower), M NULL, Kuv (a copy), Bu_patch, Cy_patch, cap, Bu, Cy, Ew, Cm.
 * PZ_ERR_INPUT for the channel, shaker, measurement and spring faults of
 * fe_assemble; PZ_ERR_NOMEM. */
int fe_part_finish(pz_ctx *c, const fe_mesh *mesh, const fe_model *md,
                   const fe_layout *L, const pz_sparse *Kuv,
                   const double *cap, fe_system **sys);

#ifdef __cplusplus
}
#endif
#endif /* FE_PART_H */
