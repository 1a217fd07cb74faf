/* stage.h: the fe stage (`piezoshell fe CASE.yaml`) and the case-file
 * model it reads.
 *
 * fe_stage (core/pipeline.h) declares the case sections mesh geometry
 * materials sections patches channels supports shaker measurements damping
 * (every key: fe_keys, documented in docs/fe.md) and writes OUTDIR/fe/:
 *   M.mtx K.mtx [Dd.mtx]          n x n coordinate symmetric (lower)
 *   Bu.mtx Ew.mtx Bu_patch.mtx     n x k coordinate general
 *   Cy.mtx Cm.mtx Cy_patch.mtx     k x n coordinate general
 *   dofmap.mtx                     n x 2 array: node tag, component 1-6
 *   mesh.vtu                       the shell mesh (VTK XML), sections and
 *                                  patches as cell data
 *   mesh.msh                       when the case names a .geo
 *   manifest data: ndof, nnode, nelem, free, mass, area, inputs
 *   {u1: "A1L [V]"}, disturbances {w1: "shaker [N]"}, outputs
 *   {y1: "S1L [V]" | "[C]"}, measurements {m1: "P1 [m]"}, patches
 *   {p1: "A1L_1 [V]"}, channels (role, output, patches, capacitance).
 * fe_static_command (`piezoshell static CASE.yaml`) solves K u = f for the
 * loads of the case's static section and reports displacements at named
 * points (no folder is written).
 */
#ifndef FE_STAGE_H
#define FE_STAGE_H

#include "core/case.h"
#include "core/ctx.h"
#include "core/pipeline.h"
#include "fe/mesh.h"
#include "fe/model.h"

#ifdef __cplusplus
extern "C" {
#endif

extern const pz_stage_def fe_stage;
extern const pz_stage_def fe_static_command;
extern const pz_keydef fe_keys[];
extern const int fe_nkeys;

/* A model read from a case: the fe_model and the storage behind it. */
typedef struct fe_case_model fe_case_model;
struct fe_case_model {
    fe_model model;
    int free;                   /* supports.free: rigid modes expected    */
    char *mesh_path;            /* resolved path of the mesh (.msh/.geo)  */
    /* storage */
    int nmat;
    char **mat_name;
    fe_material *mat;
    fe_section_def *sec;
    fe_ply **ply;
    fe_patch_def *patch;
    fe_channel_def *chan;
    int **chan_patch;
    fe_support_def *sup;
    fe_point_def *shaker;
    fe_point_def *meas;
    char **strings;             /* every string the defs point at         */
    int nstrings, capstrings;
};

/* Read the fe sections of a checked case into *cm (fe_case_model_free).
 * PZ_ERR_INPUT "case.yaml:L:C: key: ..." for values the registry cannot
 * judge alone (a material type without its constants, a section naming an
 * unknown material, a channel naming an unknown patch, ...). */
int fe_case_model_read(pz_ctx *c, const pz_case *cs, fe_case_model **cm);
void fe_case_model_free(pz_ctx *c, fe_case_model **cm);

/* The mesh of the case: read the .msh, or mesh the .geo with gmsh into
 * folder dir (mesh.msh; gmsh.log only while it runs), passing every geometry.* value with
 * -setnumber.  PZ_ERR_INPUT when gmsh fails (naming its log), or the file
 * is missing. */
int fe_case_mesh(pz_ctx *c, const pz_case *cs, const fe_case_model *cm,
                 const char *dir, fe_mesh **mesh);

/* The input record of everything that reads the case's mesh (the fe stage,
 * calibrate): the mesh file named by the case, hashed.  A pz_stage_def
 * record hook. */
int fe_record_mesh(pz_ctx *c, const pz_case *cs, const char *outdir,
                   pz_record *rec);

/* Write mesh.vtu: the shell elements of sys with their section index and
 * top/bottom patch index (-1 none) as cell data. */
int fe_write_vtu(pz_ctx *c, const char *path, const fe_mesh *mesh,
                 const fe_model *md, const fe_system *sys);

#ifdef __cplusplus
}
#endif
#endif /* FE_STAGE_H */
