/* expm.h: the matrix exponential and the zero-order-hold discretization.
 *
 * dsn_expm computes e^A by scaling and squaring with diagonal Pade
 * approximants of degree 3, 5, 7, 9 or 13 chosen from the 1-norm of A and
 * Higham's theta_m table (N. J. Higham, "The scaling and squaring method for
 * the matrix exponential revisited", SIAM J. Matrix Anal. Appl. 26(4),
 * 2005, Alg. 2.3), with the Pade denominator solved by LU (dgesv).
 *
 * dsn_zoh discretizes x' = A x + B u + E w for a sample time T with the
 * input held over each sample (paper eq. 2.1-2.2) through the Van Loan block
 * exponential
 *     expm([A B E; 0 0 0; 0 0 0] T) = [Phi Gamma Eps; 0 I 0; 0 0 I].
 */
#ifndef DSN_EXPM_H
#define DSN_EXPM_H

#include "core/ctx.h"
#include "core/dense.h"

#ifdef __cplusplus
extern "C" {
#endif

/* *E = e^A for square A (n x n, any n >= 0).  Allocates *E (caller frees
 * with pz_mat_free).  *degree and *squarings (each may be NULL) get the
 * Pade degree m and the number of squarings s used.
 * Returns PZ_OK; PZ_ERR_INPUT when A is not finite ("what" is not known
 * here, so the message says "matrix exponential: A has a non-finite
 * entry"); PZ_ERR_NUMERIC when the Pade denominator is singular or the
 * result is not finite (||A|| too large); PZ_ERR_NOMEM. */
int dsn_expm(pz_ctx *c, const pz_mat *A, pz_mat **E, int *degree,
             int *squarings);

/* Zero-order hold (2.2): Phi = e^{A T} (n x n), Gamma = int_0^T e^{A t} dt B
 * (n x m), Eps = int_0^T e^{A t} dt E (n x l).  E may be NULL (then *Eps is
 * left NULL and Eps may be NULL).  T in seconds, T > 0 and finite.
 * Allocates the outputs (caller frees).  Returns PZ_OK; PZ_ERR_INPUT for
 * T <= 0 or not finite ("design.T"), mismatched sizes; errors of dsn_expm. */
int dsn_zoh(pz_ctx *c, const pz_mat *A, const pz_mat *B, const pz_mat *E,
            double T, pz_mat **Phi, pz_mat **Gamma, pz_mat **Eps);

#ifdef __cplusplus
}
#endif
#endif /* DSN_EXPM_H */
