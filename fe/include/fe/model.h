/* model.h: the structural model (sections, patches, channels, supports,
 * shaker, measurement points), its assembly into the matrices of eq.
 * (1.1)-(1.2), loads and the static solve.
 *
 * A model is a plain description: the case-file glue (stage.c) or a test
 * fills an fe_model whose arrays it owns; fe_assemble reads it with the mesh
 * and returns an fe_system that owns everything it holds.
 *
 * Equations (the paper's (1.1)-(1.2), with electrodes condensed):
 *   M q'' + Dd q' + K q = Bu u + Ew w,     y = Cy q,
 * q the n nodal DOFs after supports (6 per shell node, global axes: ux uy
 * uz rx ry rz), u the actuator channel voltages [V], w the shaker forces
 * [N], y the sensor channel outputs (charge [C] or voltage [V]).
 * Piezo patches: one potential DOF per patch (an equipotential electrode
 * over its elements), the voltage of the outer electrode (away from the
 * shell) against the inner one.  The patch's electric enthalpy gives
 *   [K  Kuv; Kuv' -Cp] [q; V] = [f; -Q],
 * Kuv (n x npatch), Cp the blocked capacitances eps33* A / h.  Channels:
 *   actuator (patches in parallel, one voltage):  Bu(:,a) = -sum Kuv(:,p);
 *   sensor, charge (short circuit, V = 0):        Cy(s,:) = -sum Kuv(:,p)';
 *   sensor, voltage (open circuit, Q = 0, the electrode DOF condensed):
 *     V = k' q / C with k = sum Kuv(:,p), C = sum Cp,  Cy(s,:) = k' / C,
 *     and K gets the stiffening k k' / C.
 * Patches in no channel are short-circuited (no condensation).
 */
#ifndef FE_MODEL_H
#define FE_MODEL_H

#include <stdint.h>

#include "core/ctx.h"
#include "core/mm.h"
#include "fe/mesh.h"
#include "fe/shell.h"

#ifdef __cplusplus
extern "C" {
#endif

/* How the top side of a section is found at an element centroid xc. */
enum {
    FE_TOP_DIRECTION = 0,      /* n . d > 0 (plates)                      */
    FE_TOP_TOWARD_POINT = 1,   /* n . (P - xc) > 0                         */
    FE_TOP_AWAY_FROM_POINT = 2,/* n . (xc - P) > 0                         */
    FE_TOP_AWAY_FROM_AXIS = 3, /* n points away from the axis (P, d)       */
    FE_TOP_TOWARD_AXIS = 4     /* n points toward the axis                 */
};

typedef struct fe_ply {
    const fe_material *mat;
    double thickness;          /* [m] > 0                                  */
    double angle;              /* from the reference direction [rad]       */
} fe_ply;

typedef struct fe_section_def {
    const char *name;          /* for messages ("sections.wall")           */
    const char *group;         /* mesh group of its elements (dim 2)       */
    int nply;                  /* plies, bottom to top                     */
    const fe_ply *ply;
    double offset;             /* reference surface above the middle of the
                                  ply stack [m] (0: mid-surface)           */
    int top_kind;              /* FE_TOP_*                                 */
    double top_point[3];       /* P [m]                                    */
    double top_dir[3];         /* d                                        */
    int has_ref;               /* 1: ref given; 0: any (isotropic plies)   */
    double ref[3];             /* material reference direction; with an
                                  axis, the axis gives the meridian        */
} fe_section_def;

enum { FE_SIDE_TOP = 1, FE_SIDE_BOTTOM = -1 };
enum { FE_POLING_OUTWARD = 1, FE_POLING_INWARD = -1 };

typedef struct fe_patch_def {
    const char *name;          /* "A2R_1"                                  */
    const char *group;         /* mesh group (dim 2, inside a section)     */
    const fe_material *mat;    /* FE_MAT_PIEZO                             */
    double thickness;          /* [m] > 0                                  */
    int side;                  /* FE_SIDE_*                                */
    int poling;                /* FE_POLING_*                              */
} fe_patch_def;

enum { FE_ACTUATOR = 0, FE_SENSOR = 1 };
enum { FE_OUT_CHARGE = 0, FE_OUT_VOLTAGE = 1 };

typedef struct fe_channel_def {
    const char *name;          /* "A2R"                                    */
    int role;                  /* FE_ACTUATOR or FE_SENSOR                 */
    int output;                /* sensors: FE_OUT_CHARGE or FE_OUT_VOLTAGE */
    int npatch;
    const int *patch;          /* indices into fe_model.patch              */
} fe_channel_def;

typedef struct fe_support_def {
    const char *name;          /* "supports.mounts"                        */
    const char *group;         /* nodes of this group                      */
    unsigned fix;              /* bit k: DOF k (ux uy uz rx ry rz) fixed   */
    double spring[6];          /* springs to ground per DOF [N/m, N m/rad] */
} fe_support_def;

typedef struct fe_point_def {
    const char *name;          /* "shaker", "P1"                           */
    const char *group;         /* a mesh group with one node               */
    double dir[3];             /* direction (normalized by fe)             */
} fe_point_def;

typedef struct fe_model {
    double drill;              /* Hughes-Brezzi factor (<= 0: 0.1)         */
    int nsection;
    const fe_section_def *section;
    int npatch;
    const fe_patch_def *patch;
    int nchannel;
    const fe_channel_def *channel;
    int nsupport;
    const fe_support_def *support;
    int nshaker;
    const fe_point_def *shaker;
    int nmeas;
    const fe_point_def *meas;
    int rayleigh;              /* 1: build Dd = alpha M + beta K           */
    double alpha, beta;        /* [1/s], [s]                               */
} fe_model;

typedef struct fe_system {
    int n;                     /* DOFs after supports                      */
    int nnode;                 /* mesh nodes                               */
    int *node_dof;             /* 6*nnode: DOF index of (node, comp), -1   */
    int64_t *dof_tag;          /* n: node tag of each DOF                  */
    int *dof_comp;             /* n: component 1..6                        */
    int *elem_section;         /* per mesh element: section or -1          */
    pz_sparse *K;              /* n x n symmetric lower [N/m ...]          */
    pz_sparse *M;              /* n x n symmetric lower [kg ...]           */
    pz_sparse *Dd;             /* n x n symmetric lower, or NULL           */
    int npatch;
    pz_sparse *Kuv;            /* n x npatch electro-mechanical coupling
                                  [N/V = C/m]                              */
    pz_sparse *Bu_patch;       /* n x npatch: -Kuv, force per patch volt   */
    pz_sparse *Cy_patch;       /* npatch x n: open-circuit volts per
                                  displacement, Kuv' / Cp [V/m]            */
    double *cap;               /* npatch blocked capacitances [F]          */
    double *patch_area;        /* npatch [m^2]                             */
    int nact;
    pz_sparse *Bu;             /* n x nact [N/V]                           */
    int nsens;
    pz_sparse *Cy;             /* nsens x n [C/m or V/m]                   */
    int nshaker;
    pz_sparse *Ew;             /* n x nshaker [N/N]                        */
    int nmeas;
    pz_sparse *Cm;             /* nmeas x n [m/m]                          */
    double mass;               /* total translational mass [kg]            */
    double area;               /* shell area [m^2]                         */
    long nelem;                /* shell elements assembled                 */
} fe_system;

/* Assemble the model on the mesh: element loop (fe_shell_element) scattered
 * into the symmetric-lower CSC pattern of the node graph (extras through
 * CHOLMOD triplets), supports, patches and channels as in the file
 * comment.
 * Allocates *sys (fe_system_free).  PZ_ERR_INPUT naming the item for: a
 * group the model names that the mesh lacks or that is empty, an element in
 * two sections, a patch element outside every section, two patches on the
 * same face of an element, a degenerate element ("mesh.msh:LINE: element
 * TAG: zero-area ..."), a shaker or measurement point that is not a single
 * shell node, a channel without patches or with a patch twice.
 * PZ_ERR_NOMEM; PZ_ERR_NUMERIC when CHOLMOD fails. */
int fe_assemble(pz_ctx *c, const fe_mesh *mesh, const fe_model *model,
                fe_system **sys);

void fe_system_free(pz_ctx *c, fe_system **sys);

/* Check that K holds the model (no rigid-body or mechanism modes): a
 * CHOLMOD LL' of K and one solve with a deterministic load, whose growth
 * ||K|| ||x|| / ||b|| must stay below 1e11.  PZ_ERR_INPUT "the model has a
 * rigid-body or mechanism mode: supports do not hold it (declare the case
 * free, or add supports)" otherwise. */
int fe_system_check_supported(pz_ctx *c, const fe_system *sys);

/* Solve K u = f (n) for u (n) with CHOLMOD; checks the scaled residual
 * ||K u - f|| / (||K|| ||u|| + ||f||) < 1e-8 (PZ_ERR_NUMERIC otherwise)
 * and positive definiteness (PZ_ERR_INPUT: not supported). */
int fe_static_solve(pz_ctx *c, const fe_system *sys, const double *f,
                    double *u);

/* f += consistent nodal forces of a uniform load q [N/m^2] in direction dir
 * (normalized) over the 2-D elements of group (NULL: all sections). */
int fe_load_area(pz_ctx *c, const fe_mesh *mesh, const fe_model *model,
                 const fe_system *sys, const char *group, double q,
                 const double dir[3], double *f);

/* f += consistent nodal forces of a uniform line load q [N/m] along dir
 * (normalized) on the 2-node line elements of group (half of each
 * segment's q L to each of its nodes).  PZ_ERR_INPUT naming the group when
 * it is missing or has no line elements. */
int fe_load_line(pz_ctx *c, const fe_mesh *mesh, const fe_system *sys,
                 const char *group, double q, const double dir[3],
                 double *f);

/* f += F [N] (3 components) at node index. */
int fe_load_point(pz_ctx *c, const fe_system *sys, int node,
                  const double F[3], double *f);

/* f += Bu_patch(:, patch) * V: the force of voltage V on one patch. */
int fe_load_patch_voltage(pz_ctx *c, const fe_system *sys, int patch,
                          double V, double *f);

/* Value of DOF (node index, comp 0..5) in u, 0 for a fixed DOF. */
double fe_system_value(const fe_system *sys, const double *u, int node,
                       int comp);

#ifdef __cplusplus
}
#endif
#endif /* FE_MODEL_H */
