/* rd_testmat.h: small test models for the reduce tests.
 *
 * Spring-mass chains with deterministic, unequal masses and springs (so that
 * no eigenvalue repeats by accident), built dense (column-major, n x n) and
 * converted to core's pz_sparse (symmetric lower CSC, int64) by hand, so the
 * tests do not depend on core's sparse routines; and the dense reference
 * solve (LAPACKE_dsygvd) the tests compare against.
 */
#ifndef RD_TESTMAT_H
#define RD_TESTMAT_H

#include "core/ctx.h"
#include "core/mm.h"

#define RDT_2PI 6.283185307179586476925286766559   /* 2 pi */

/* Chain of n masses m_i = 1 + 0.37 frac(i * 0.618..), springs
 * k_i = 100 (1 + 0.53 frac(i * 0.414..)) between neighbours; ground spring
 * at the left end when fixed (k_0), none when free.  K, M: new n*n arrays
 * (free()). */
void rdt_chain(int n, int fixed, double **K, double **M);
/* Block diagonal [A 0; 0 A] of a dense n x n: new 2n x 2n array. */
double *rdt_blkdiag2(int n, const double *A);
/* pz_sparse (lower triangle of the dense symmetric D), allocated through c. */
pz_sparse *rdt_sparse(pz_ctx *c, int n, const double *D);
void rdt_sparse_free(pz_ctx *c, pz_sparse **A);
/* All eigenvalues of K x = lambda M x, ascending (w: n), by dsygvd; the
 * eigenvectors (M-orthonormal) into V (n*n) when V is not NULL. */
void rdt_dense_eig(int n, const double *K, const double *M, double *w,
                   double *V);

#endif
