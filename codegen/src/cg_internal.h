/* cg_internal.h: private helpers shared by the codegen sources. */
#ifndef CG_INTERNAL_H
#define CG_INTERNAL_H

#include "codegen/cg.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* Closed loop of the plant x+ = Phi x + ku Gamma u + Eps w, y = C x / ky
 * with the controller z+ = A z + B y, u = Cz z + D y (unsaturated):
 * Acl = [Phi + ku Gamma D C/ky, ku Gamma Cz; B C/ky, A] (np + nz square).
 * New matrix in *Acl. */
int cg_cl_build(pz_ctx *c, const cg_plant *p, double ku, double ky,
                const pz_mat *A, const pz_mat *B, const pz_mat *Cz,
                const pz_mat *D, pz_mat **Acl);
/* Largest |eigenvalue| of a square matrix (dgeev). */
int cg_spectral_radius(pz_ctx *c, const pz_mat *A, double *rho);
/* Discrete Gramian P = sum_k A^k Q A'^k (Smith doubling, 40 squarings);
 * PZ_ERR_NUMERIC when it does not converge (A not stable). */
int cg_gramian(pz_ctx *c, const pz_mat *A, const pz_mat *Q, pz_mat **P);



/* L1 += sum_k |Co Acl^k X0| entrywise (no x ni, column-major), summed
 * until |Acl^k X0| has decayed to 1e-10 of |X0|; *steps the number of
 * terms.  PZ_ERR_NUMERIC when it does not decay in 5e7 steps. */
int cg_l1_gain(pz_ctx *c, const pz_mat *Acl, const pz_mat *X0,
               const pz_mat *Co, double *L1, long *steps);

/* Templates embedded at build time (embed.cmake), NULL-terminated. */
typedef struct cg_template {
    const char *name;       /* file name in codegen/templates/            */
    const char *text;       /* NUL-terminated contents                     */
} cg_template;
extern const cg_template cg_templates[];
#endif /* CG_INTERNAL_H */
