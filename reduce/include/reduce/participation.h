/* participation.h: how strongly each patch and channel drives and sees
 * each of the first modes (the basis of the paper's placement criterion,
 * "overlapped deformation over the first five eigenmodes"; see
 * docs/reduce.md).
 *
 * For mode i (mass-normalized phi_i, 1 <= i <= P) and an input column b_j
 * (a patch's or an actuator channel's generalized force per volt) or an
 * output row c_j (a patch's or a sensor channel's output per displacement):
 *   drive_abs(j, i) = |phi_i' b_j|      modal force per volt, N/(V sqrt(kg))
 *   sense_abs(j, i) = |c_j phi_i|       output per modal coordinate
 *   normalized per mode over the items of the same table:
 *   drive(j, i) = drive_abs(j, i) / max_q drive_abs(q, i)   (0 when the max is 0)
 *   score(j)    = (1/P) sum_i drive(j, i)                   in [0, 1]
 * (and the same for sense).  A score of 1 means the item is the best of its
 * table for every one of the P modes.
 */
#ifndef RD_PARTICIPATION_H
#define RD_PARTICIPATION_H

#include "core/ctx.h"
#include "core/dense.h"
#include "core/yaml.h"
#include "reduce/modes.h"

#ifdef __cplusplus
extern "C" {
#endif

/* One table: k items by P modes.  Exactly one of X (n x k, input side) and
 * Y (k x n, output side) is given.  raw, norm: new k x P; score: new k
 * doubles (pz_free).  P <= modes->r.  PZ_ERR_INPUT on sizes, PZ_ERR_NOMEM. */
int rd_participation_table(pz_ctx *c, const rd_modes *modes, int P,
                           const pz_mat *X, const pz_mat *Y, pz_mat **raw,
                           pz_mat **norm, double **score);

/* The participation.yaml tree: modes, frequencies, patches (drive from the
 * columns of Bu_patch, sense from the rows of Cy_patch; names np), actuator
 * channels (Bu, names nu), sensor channels (Cy, names ny).  Any of the
 * matrices may be NULL (its table is left out).  P = min(P, r).  *root is
 * a new mapping (pz_ynode_free).  PZ_ERR_INPUT on sizes, PZ_ERR_NOMEM. */
int rd_participation_yaml(pz_ctx *c, const rd_modes *modes, int P,
                          const pz_mat *Bu_patch, const pz_mat *Cy_patch,
                          const char *const *patch_names, const pz_mat *Bu,
                          const char *const *act_names, const pz_mat *Cy,
                          const char *const *sens_names, pz_ynode **root);

/* Add the strain-energy overlap (reduce/energy.h, rd_patch_energy) to the
 * patches of a participation tree: for each patch j (row j of energy,
 * npatch x P), patches.<name>.energy_abs (the fractions phi_i' K_p phi_i /
 * omega_i^2), energy (normalized per mode over the patches, as drive),
 * score_energy (their mean over the P modes) and area_m2 (area[j], may be
 * NULL), and the root key definition_energy.  PZ_ERR_NOMEM. */
int rd_participation_add_energy(pz_ctx *c, pz_ynode *root,
                                const char *const *patch_names,
                                const pz_mat *energy, const double *area);

#ifdef __cplusplus
}
#endif
#endif /* RD_PARTICIPATION_H */
