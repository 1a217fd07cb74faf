/* dense.c: the pz_mat dense matrix: allocation, blocks, BLAS products and
 * norms.  Products go to CBLAS dgemm (OpenBLAS); everything else is plain
 * loops over column-major storage. */
#include "core/dense.h"

#include <cblas.h>
#include <float.h>
#include <math.h>
#include <string.h>

int pz_mat_new(pz_ctx *c, int m, int n, pz_mat **A)
{
    pz_mat *M;
    *A = NULL;
    if (m < 0 || n < 0)
        return PZ_ERROR(c, PZ_ERR_INTERNAL, "negative size %d x %d", m, n);
    M = (pz_mat *)pz_malloc(c, 1, sizeof(pz_mat));
    if (M == NULL) return PZ_ERR_NOMEM;
    M->m = m;
    M->n = n;
    M->x = (double *)pz_calloc(c, (size_t)m * (size_t)n, sizeof(double));
    if (M->x == NULL) {
        pz_free(c, M);
        return PZ_ERR_NOMEM;
    }
    *A = M;
    return PZ_OK;
}

void pz_mat_free(pz_ctx *c, pz_mat **A)
{
    if (A == NULL || *A == NULL) return;
    pz_free(c, (*A)->x);
    pz_free(c, *A);
    *A = NULL;
}

int pz_mat_eye(pz_ctx *c, int n, pz_mat **A)
{
    int st = pz_mat_new(c, n, n, A), i;
    if (st != PZ_OK) return st;
    for (i = 0; i < n; i++) PZ_AT(*A, i, i) = 1.0;
    return PZ_OK;
}

int pz_mat_dup(pz_ctx *c, const pz_mat *A, pz_mat **B)
{
    int st = pz_mat_new(c, A->m, A->n, B);
    if (st != PZ_OK) return st;
    if ((size_t)A->m * (size_t)A->n > 0)
        memcpy((*B)->x, A->x, sizeof(double) * (size_t)A->m * (size_t)A->n);
    return PZ_OK;
}

int pz_mat_copy(pz_ctx *c, const pz_mat *A, pz_mat *B)
{
    if (A->m != B->m || A->n != B->n)
        return PZ_ERROR(c, PZ_ERR_INTERNAL, "copy %dx%d into %dx%d", A->m,
                        A->n, B->m, B->n);
    if ((size_t)A->m * (size_t)A->n > 0)
        memcpy(B->x, A->x, sizeof(double) * (size_t)A->m * (size_t)A->n);
    return PZ_OK;
}

int pz_mat_sub(pz_ctx *c, const pz_mat *A, int i0, int j0, int m, int n,
               pz_mat **B)
{
    int st, i, j;
    *B = NULL;
    if (i0 < 0 || j0 < 0 || m < 0 || n < 0 || i0 + m > A->m || j0 + n > A->n)
        return PZ_ERROR(c, PZ_ERR_INTERNAL,
                        "block (%d,%d) %dx%d outside %dx%d", i0, j0, m, n,
                        A->m, A->n);
    st = pz_mat_new(c, m, n, B);
    if (st != PZ_OK) return st;
    for (j = 0; j < n; j++)
        for (i = 0; i < m; i++) PZ_AT(*B, i, j) = PZ_AT(A, i0 + i, j0 + j);
    return PZ_OK;
}

int pz_mat_set_block(pz_ctx *c, pz_mat *D, int i0, int j0, const pz_mat *S)
{
    int i, j;
    if (i0 < 0 || j0 < 0 || i0 + S->m > D->m || j0 + S->n > D->n)
        return PZ_ERROR(c, PZ_ERR_INTERNAL,
                        "block %dx%d at (%d,%d) outside %dx%d", S->m, S->n,
                        i0, j0, D->m, D->n);
    for (j = 0; j < S->n; j++)
        for (i = 0; i < S->m; i++) PZ_AT(D, i0 + i, j0 + j) = PZ_AT(S, i, j);
    return PZ_OK;
}

int pz_mat_transpose(pz_ctx *c, const pz_mat *A, pz_mat **T)
{
    int st = pz_mat_new(c, A->n, A->m, T), i, j;
    if (st != PZ_OK) return st;
    for (j = 0; j < A->n; j++)
        for (i = 0; i < A->m; i++) PZ_AT(*T, j, i) = PZ_AT(A, i, j);
    return PZ_OK;
}

int pz_mat_gemm(pz_ctx *c, int ta, int tb, double alpha, const pz_mat *A,
                const pz_mat *B, double beta, pz_mat *C)
{
    int m = ta ? A->n : A->m, k = ta ? A->m : A->n;
    int kb = tb ? B->n : B->m, n = tb ? B->m : B->n;
    if (k != kb || C->m != m || C->n != n)
        return PZ_ERROR(c, PZ_ERR_INTERNAL,
                        "gemm sizes: op(A) %dx%d, op(B) %dx%d, C %dx%d", m, k,
                        kb, n, C->m, C->n);
    if (m == 0 || n == 0) return PZ_OK;
    if (k == 0) {
        pz_mat_scale(C, beta);
        return PZ_OK;
    }
    cblas_dgemm(CblasColMajor, ta ? CblasTrans : CblasNoTrans,
                tb ? CblasTrans : CblasNoTrans, m, n, k, alpha, A->x,
                A->m > 0 ? A->m : 1, B->x, B->m > 0 ? B->m : 1, beta, C->x,
                C->m > 0 ? C->m : 1);
    return PZ_OK;
}

int pz_mat_mul(pz_ctx *c, int ta, int tb, const pz_mat *A, const pz_mat *B,
               pz_mat **C)
{
    int st = pz_mat_new(c, ta ? A->n : A->m, tb ? B->m : B->n, C);
    if (st != PZ_OK) return st;
    st = pz_mat_gemm(c, ta, tb, 1.0, A, B, 0.0, *C);
    if (st != PZ_OK) pz_mat_free(c, C);
    return st;
}

int pz_mat_axpy(pz_ctx *c, double alpha, const pz_mat *X, pz_mat *Y)
{
    size_t k, N;
    if (X->m != Y->m || X->n != Y->n)
        return PZ_ERROR(c, PZ_ERR_INTERNAL, "axpy %dx%d into %dx%d", X->m,
                        X->n, Y->m, Y->n);
    N = (size_t)X->m * (size_t)X->n;
    for (k = 0; k < N; k++) Y->x[k] += alpha * X->x[k];
    return PZ_OK;
}

void pz_mat_scale(pz_mat *A, double alpha)
{
    size_t k, N = (size_t)A->m * (size_t)A->n;
    for (k = 0; k < N; k++) A->x[k] *= alpha;
}

double pz_mat_norm_max(const pz_mat *A)
{
    size_t k, N = (size_t)A->m * (size_t)A->n;
    double r = 0.0;
    for (k = 0; k < N; k++)
        if (fabs(A->x[k]) > r) r = fabs(A->x[k]);
    return r;
}

double pz_mat_norm_fro(const pz_mat *A)
{
    /* scaled sum of squares, as LAPACK's dlassq, to avoid overflow */
    size_t k, N = (size_t)A->m * (size_t)A->n;
    double scale = 0.0, ssq = 1.0;
    for (k = 0; k < N; k++) {
        double a = fabs(A->x[k]);
        if (a == 0.0) continue;
        if (scale < a) {
            ssq = 1.0 + ssq * (scale / a) * (scale / a);
            scale = a;
        } else {
            ssq += (a / scale) * (a / scale);
        }
    }
    return scale * sqrt(ssq);
}

double pz_mat_norm_1(const pz_mat *A)
{
    int i, j;
    double r = 0.0;
    for (j = 0; j < A->n; j++) {
        double s = 0.0;
        for (i = 0; i < A->m; i++) s += fabs(PZ_AT(A, i, j));
        if (s > r) r = s;
    }
    return r;
}

double pz_mat_asymmetry(const pz_mat *A)
{
    int i, j;
    double d = 0.0, a = pz_mat_norm_max(A);
    if (A->m != A->n) return HUGE_VAL;
    for (j = 0; j < A->n; j++)
        for (i = j + 1; i < A->m; i++) {
            double e = fabs(PZ_AT(A, i, j) - PZ_AT(A, j, i));
            if (e > d) d = e;
        }
    return d / (a > DBL_MIN ? a : DBL_MIN);
}

int pz_mat_all_finite(const pz_mat *A)
{
    size_t k, N = (size_t)A->m * (size_t)A->n;
    for (k = 0; k < N; k++)
        if (!isfinite(A->x[k])) return 0;
    return 1;
}
