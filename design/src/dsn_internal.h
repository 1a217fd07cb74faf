/* dsn_internal.h: helpers shared by the files of the design module.
 *
 * Small wrappers over LAPACKE for the dense steps every file needs
 * (eigenvalues, linear solves, symmetric eigenvalues), each taking a pz_ctx
 * and returning a status; none of them modifies its inputs.
 */
#ifndef DSN_INTERNAL_H
#define DSN_INTERNAL_H

#include <complex.h>
#undef I /* the imaginary unit is _Complex_I here; I names identities */

#include "core/ctx.h"
#include "core/dense.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* Eigenvalues of square A (dgeev, no vectors) into wr, wi (n each). */
int dsn_eigvals(pz_ctx *c, const pz_mat *A, double *wr, double *wi);
/* Spectral radius max |lambda_i(A)| (dgeev). */
int dsn_spectral_radius(pz_ctx *c, const pz_mat *A, double *rho);
/* X = A^-1 B by LU with partial pivoting (dgesv); PZ_ERR_NUMERIC naming
 * 'what' when A is exactly singular.  *rcond (may be NULL) gets the
 * reciprocal 1-norm condition estimate of A (dgecon). */
int dsn_solve(pz_ctx *c, const pz_mat *A, const pz_mat *B, const char *what,
              pz_mat **X, double *rcond);
/* As dsn_solve, but a singular A returns PZ_ERR_NUMERIC without recording
 * an error in c (for solvers that try an alternative). */
int dsn_solve_quiet(pz_ctx *c, const pz_mat *A, const pz_mat *B, pz_mat **X,
                    double *rcond);
/* X = B A^-1 (solve A' X' = B'); what == NULL: quiet as dsn_solve_quiet. */
int dsn_solve_right(pz_ctx *c, const pz_mat *A, const pz_mat *B,
                    const char *what, pz_mat **X, double *rcond);
/* Eigenvalues (ascending) of the symmetric part of S (dsyev). */
int dsn_sym_eigvals(pz_ctx *c, const pz_mat *S, double *w);
/* S = (S + S')/2 in place. */
void dsn_symmetrize(pz_mat *S);
/* New A + alpha*B (same sizes). */
int dsn_mat_add(pz_ctx *c, const pz_mat *A, double alpha, const pz_mat *B,
                pz_mat **C);
/* New product op(A) op(B) op(C) (three factors). */
int dsn_mat_mul3(pz_ctx *c, int ta, const pz_mat *A, int tb, const pz_mat *B,
                 int tc, const pz_mat *C, pz_mat **D);
/* Largest singular value of a complex m x n column-major matrix (zgesvd);
 * *smin (may be NULL) gets the smallest of the min(m,n) singular values. */
int dsn_zsvd_minmax(pz_ctx *c, int m, int n, const double complex *Z,
                    double *smax, double *smin);
/* Transfer matrix G(z) = C (zI - A)^-1 B + D at z (complex), into the
 * p x m column-major array G.  D may be NULL. */
int dsn_tf_eval(pz_ctx *c, const pz_mat *A, const pz_mat *B, const pz_mat *C,
                const pz_mat *D, double complex z, double complex *G);

/* As dsn_tf_eval, but z on a pole returns PZ_ERR_NUMERIC unrecorded. */
int dsn_tf_eval_quiet(pz_ctx *c, const pz_mat *A, const pz_mat *B,
                      const pz_mat *C, const pz_mat *D, double complex z,
                      double complex *G);

#endif /* DSN_INTERNAL_H */
