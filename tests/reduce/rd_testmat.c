/* rd_testmat.c: see rd_testmat.h. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <lapacke.h>

#include "pz_test.h"
#include "rd_testmat.h"

static double rdt_frac(double x) { return x - floor(x); }

void rdt_chain(int n, int fixed, double **Kp, double **Mp)
{
    double *K = calloc((size_t)n * (size_t)n, sizeof *K);
    double *M = calloc((size_t)n * (size_t)n, sizeof *M);
    assert_non_null(K);
    assert_non_null(M);
    for (int i = 0; i < n; i++) {
        M[i + (size_t)i * n] = 1.0 + 0.37 * rdt_frac((i + 1) * 0.6180339887);
        /* spring i connects mass i-1 (or ground) and mass i */
        double k = 100.0 * (1.0 + 0.53 * rdt_frac((i + 1) * 0.4142135624));
        if (i == 0) {
            if (fixed) K[0] += k;
        } else {
            K[(i - 1) + (size_t)(i - 1) * n] += k;
            K[i + (size_t)i * n] += k;
            K[i + (size_t)(i - 1) * n] -= k;
            K[(i - 1) + (size_t)i * n] -= k;
        }
    }
    *Kp = K;
    *Mp = M;
}

double *rdt_blkdiag2(int n, const double *A)
{
    int N = 2 * n;
    double *B = calloc((size_t)N * (size_t)N, sizeof *B);
    assert_non_null(B);
    for (int j = 0; j < n; j++)
        for (int i = 0; i < n; i++) {
            B[i + (size_t)j * N] = A[i + (size_t)j * n];
            B[(i + n) + (size_t)(j + n) * N] = A[i + (size_t)j * n];
        }
    return B;
}

pz_sparse *rdt_sparse(pz_ctx *c, int n, const double *D)
{
    pz_sparse *A = pz_calloc(c, 1, sizeof *A);
    int64_t nnz = 0, q = 0;
    assert_non_null(A);
    for (int j = 0; j < n; j++)
        for (int i = j; i < n; i++) nnz += D[i + (size_t)j * n] != 0.0 || i == j;
    A->m = A->n = n;
    A->symmetric = 1;
    A->p = pz_malloc(c, (size_t)n + 1, sizeof(int64_t));
    A->i = pz_malloc(c, (size_t)nnz, sizeof(int64_t));
    A->x = pz_malloc(c, (size_t)nnz, sizeof(double));
    assert_non_null(A->p);
    assert_non_null(A->i);
    assert_non_null(A->x);
    for (int j = 0; j < n; j++) {
        A->p[j] = q;
        for (int i = j; i < n; i++)
            if (D[i + (size_t)j * n] != 0.0 || i == j) {
                A->i[q] = i;
                A->x[q++] = D[i + (size_t)j * n];
            }
    }
    A->p[n] = q;
    return A;
}

void rdt_sparse_free(pz_ctx *c, pz_sparse **A)
{
    if (*A == NULL) return;
    pz_free(c, (*A)->p);
    pz_free(c, (*A)->i);
    pz_free(c, (*A)->x);
    pz_free(c, *A);
    *A = NULL;
}

void rdt_dense_eig(int n, const double *K, const double *M, double *w,
                   double *V)
{
    double *A = malloc((size_t)n * (size_t)n * sizeof *A);
    double *B = malloc((size_t)n * (size_t)n * sizeof *B);
    assert_non_null(A);
    assert_non_null(B);
    memcpy(A, K, (size_t)n * (size_t)n * sizeof *A);
    memcpy(B, M, (size_t)n * (size_t)n * sizeof *B);
    assert_int_equal(LAPACKE_dsygvd(LAPACK_COL_MAJOR, 1, V ? 'V' : 'N', 'L',
                                    n, A, n, B, n, w), 0);
    if (V) memcpy(V, A, (size_t)n * (size_t)n * sizeof *A);
    free(A);
    free(B);
}
