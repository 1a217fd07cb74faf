/* dense.h: a dense column-major matrix of doubles that LAPACK takes as is.
 *
 * pz_mat holds m rows and n columns in x, column-major with leading
 * dimension m: entry (i,j) is x[i + j*m] (0-based), see PZ_AT.  A vector is
 * an m x 1 matrix.  The storage is allocated through the context.
 */
#ifndef PZ_DENSE_H
#define PZ_DENSE_H

#include "core/ctx.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct pz_mat {
    int m;        /* rows                                  */
    int n;        /* columns                               */
    double *x;    /* m*n entries, column-major, ld = m     */
} pz_mat;

#define PZ_AT(A, i, j) ((A)->x[(size_t)(j) * (size_t)(A)->m + (size_t)(i)])

/* New m x n matrix of zeros (m, n >= 0).  *A is set to NULL on failure.
 * Returns PZ_OK or PZ_ERR_NOMEM (or PZ_ERR_INTERNAL for negative sizes). */
int pz_mat_new(pz_ctx *c, int m, int n, pz_mat **A);
/* Free *A (NULL fine) and set it to NULL. */
void pz_mat_free(pz_ctx *c, pz_mat **A);
/* New n x n identity. */
int pz_mat_eye(pz_ctx *c, int n, pz_mat **A);
/* New copy of A. */
int pz_mat_dup(pz_ctx *c, const pz_mat *A, pz_mat **B);
/* Copy A into B of the same size. */
int pz_mat_copy(pz_ctx *c, const pz_mat *A, pz_mat *B);
/* New rows i0..i0+m-1, columns j0..j0+n-1 of A. */
int pz_mat_sub(pz_ctx *c, const pz_mat *A, int i0, int j0, int m, int n,
               pz_mat **B);
/* Write S into D at rows i0.., columns j0.. (must fit). */
int pz_mat_set_block(pz_ctx *c, pz_mat *D, int i0, int j0, const pz_mat *S);
/* New transpose of A. */
int pz_mat_transpose(pz_ctx *c, const pz_mat *A, pz_mat **T);

/* C = alpha * op(A) * op(B) + beta * C, op = transpose when ta/tb is
 * nonzero (BLAS dgemm).  C must exist with the right size. */
int pz_mat_gemm(pz_ctx *c, int ta, int tb, double alpha, const pz_mat *A,
                const pz_mat *B, double beta, pz_mat *C);
/* New product op(A) * op(B). */
int pz_mat_mul(pz_ctx *c, int ta, int tb, const pz_mat *A, const pz_mat *B,
               pz_mat **C);
/* Y = Y + alpha * X (same size). */
int pz_mat_axpy(pz_ctx *c, double alpha, const pz_mat *X, pz_mat *Y);
/* A = alpha * A. */
void pz_mat_scale(pz_mat *A, double alpha);

/* Norms: largest absolute entry, Frobenius, 1-norm (max column sum). */
double pz_mat_norm_max(const pz_mat *A);
double pz_mat_norm_fro(const pz_mat *A);
double pz_mat_norm_1(const pz_mat *A);
/* max |A - A'| / max(max|A|, tiny) for square A; 0 for a symmetric one. */
double pz_mat_asymmetry(const pz_mat *A);
/* 1 when every entry is finite. */
int pz_mat_all_finite(const pz_mat *A);

#ifdef __cplusplus
}
#endif
#endif /* PZ_DENSE_H */
