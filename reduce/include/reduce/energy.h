/* energy.h: the overlap of the modes' strain with each patch region --
 * the strain-energy fraction of a mode inside a patch (the basis of the
 * paper's placement criterion, "overlapped deformation over the first five
 * eigenmodes"; docs/reduce.md, "Participation").
 *
 * For patch p with region R_p (the shell elements of its mesh group, with
 * every layer they carry: the wall and the patches on either face) and
 * mass-normalized mode i (phi_i' K phi_i = lambda_i = omega_i^2):
 *   energy(p, i) = phi_i' K_p phi_i / lambda_i,
 *   K_p = sum over e in R_p of the element stiffness matrices (fe's kernel,
 *         fe_shell_element, through fe_assemble on the region alone),
 * the fraction of the mode's strain energy stored in the patch region, in
 * [0, 1] (K - K_p is positive semi-definite: the other elements, springs,
 * the open-circuit stiffening of voltage sensors).  Disjoint regions that
 * cover the whole shell sum to 1 when K holds nothing else.  Unlike the
 * drive |phi_i' b_p| (the integral of the signed membrane strain sum e11 +
 * e22 at the piezo layer, which cancels across a nodal line of strain),
 * the energy fraction is positive wherever the region deforms, in any
 * strain component (membrane, bending, transverse shear).
 * Built only with fe (reduce links pz_fe; the CMake target defines
 * RD_HAVE_FE).
 */
#ifndef RD_ENERGY_H
#define RD_ENERGY_H

#include "core/ctx.h"
#include "core/dense.h"
#include "fe/mesh.h"
#include "fe/model.h"
#include "reduce/modes.h"

#ifdef __cplusplus
extern "C" {
#endif

/* energy (new npatch x P, npatch = model->npatch) and area (new npatch
 * doubles, m^2: the area of each region; pz_free) for the first P modes of
 * md (1 <= P <= md->r), whose rows are fe's DOFs (dofmap: n x 2, node tag
 * and component 1-6, named dofmap_name in messages).  A rigid-body mode
 * (lambda <= 0) gets 0.  mesh and model are those fe assembled (the case's
 * fe sections).  Status: PZ_ERR_INPUT for a patch group the mesh lacks, a
 * dofmap that does not fit the mesh (size, a node tag the mesh lacks, a
 * component outside 1-6), the errors of fe_assemble on a region;
 * PZ_ERR_NOMEM. */
int rd_patch_energy(pz_ctx *c, const fe_mesh *mesh, const fe_model *model,
                    const pz_mat *dofmap, const char *dofmap_name,
                    const rd_modes *md, int P, pz_mat **energy,
                    double **area);

/* The part of rd_patch_energy a distributed program sums over its ranks:
 * raw(p, i) = x_i' K_p' x_i (not divided by lambda_i) and area[p] over
 * the elements e of patch p's region with emask[e] != 0 (emask NULL: all
 * of them; mesh->nelem flags), x_i the mode values X(full[6 k + comp - 1],
 * i) at region node k (mesh index) and component comp, 0 where full is
 * -1.  raw (npatch x P, P <= X->n) and area (npatch) are filled; a patch
 * with no element in emask gets 0.  Allocates nothing that survives.
 * Status: as rd_patch_energy. */
int rd_patch_energy_raw(pz_ctx *c, const fe_mesh *mesh,
                        const fe_model *model, const unsigned char *emask,
                        const int *full, const pz_mat *X, int P,
                        pz_mat *raw, double *area);

#ifdef __cplusplus
}
#endif
#endif /* RD_ENERGY_H */
