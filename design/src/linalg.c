/* linalg.c: small LAPACKE wrappers of the design module (dsn_internal.h).
 *
 * Every routine copies its inputs into a workspace allocated through the
 * context, so callers' matrices are never overwritten; every LAPACK info
 * code is checked.  Failure modes: PZ_ERR_NOMEM, PZ_ERR_NUMERIC (singular
 * matrix, non-converged eigenvalue iteration).
 */
#include <complex.h>
#include <float.h>
#include <math.h>
#include <string.h>

#include <lapacke.h>

#include "dsn_internal.h"

int dsn_eigvals(pz_ctx *c, const pz_mat *A, double *wr, double *wi)
{
    pz_mat *W = NULL;
    lapack_int info;
    int st;
    if (A->m != A->n)
        return PZ_ERROR(c, PZ_ERR_INTERNAL, "eigenvalues of a %dx%d matrix",
                        A->m, A->n);
    if (A->n == 0) return PZ_OK;
    if ((st = pz_mat_dup(c, A, &W)) != PZ_OK) return st;
    info = LAPACKE_dgeev(LAPACK_COL_MAJOR, 'N', 'N', W->n, W->x, W->m, wr,
                         wi, NULL, 1, NULL, 1);
    pz_mat_free(c, &W);
    if (info != 0)
        return PZ_ERROR(c, PZ_ERR_NUMERIC,
                        "dgeev failed (info %d) on a %dx%d matrix", (int)info,
                        A->n, A->n);
    return PZ_OK;
}

int dsn_spectral_radius(pz_ctx *c, const pz_mat *A, double *rho)
{
    double *w = NULL;
    int st, i, n = A->n;
    *rho = 0.0;
    w = (double *)pz_malloc(c, 2 * (size_t)n + 1, sizeof(double));
    if (w == NULL) return PZ_ERR_NOMEM;
    st = dsn_eigvals(c, A, w, w + n);
    if (st == PZ_OK)
        for (i = 0; i < n; i++) {
            double r = hypot(w[i], w[n + i]);
            if (r > *rho) *rho = r;
        }
    pz_free(c, w);
    return st;
}

static int solve_impl(pz_ctx *c, const pz_mat *A, const pz_mat *B,
                      const char *what, pz_mat **X, double *rcond, int quiet)
{
    pz_mat *LU = NULL;
    lapack_int *ipiv = NULL, info;
    double anorm, rc = 0.0;
    int st;
    *X = NULL;
    if (A->m != A->n || B->m != A->n)
        return PZ_ERROR(c, PZ_ERR_INTERNAL, "solve %dx%d \\ %dx%d (%s)",
                        A->m, A->n, B->m, B->n, what);
    if ((st = pz_mat_dup(c, A, &LU)) != PZ_OK) goto done;
    if ((st = pz_mat_dup(c, B, X)) != PZ_OK) goto done;
    ipiv = (lapack_int *)pz_malloc(c, (size_t)A->n + 1, sizeof(lapack_int));
    if (ipiv == NULL) { st = PZ_ERR_NOMEM; goto done; }
    if (A->n == 0) goto done;
    anorm = pz_mat_norm_1(A);
    info = LAPACKE_dgetrf(LAPACK_COL_MAJOR, A->n, A->n, LU->x, A->n, ipiv);
    if (info > 0) {
        st = quiet ? PZ_ERR_NUMERIC
                   : PZ_ERROR(c, PZ_ERR_NUMERIC, "%s is singular (dgetrf: "
                              "U(%d,%d) = 0)", what, (int)info, (int)info);
        goto done;
    }
    if (info < 0) {
        st = PZ_ERROR(c, PZ_ERR_INTERNAL, "dgetrf info %d", (int)info);
        goto done;
    }
    if (LAPACKE_dgecon(LAPACK_COL_MAJOR, '1', A->n, LU->x, A->n, anorm, &rc)
        != 0)
        rc = 0.0;
    if (B->n > 0) {
        info = LAPACKE_dgetrs(LAPACK_COL_MAJOR, 'N', A->n, B->n, LU->x, A->n,
                              ipiv, (*X)->x, A->n);
        if (info != 0) {
            st = PZ_ERROR(c, PZ_ERR_INTERNAL, "dgetrs info %d", (int)info);
            goto done;
        }
    }
    if (!pz_mat_all_finite(*X)) {
        st = quiet ? PZ_ERR_NUMERIC
                   : PZ_ERROR(c, PZ_ERR_NUMERIC, "%s: solution not finite "
                              "(rcond %.3g)", what, rc);
        goto done;
    }
done:
    if (rcond != NULL) *rcond = rc;
    pz_mat_free(c, &LU);
    pz_free(c, ipiv);
    if (st != PZ_OK) pz_mat_free(c, X);
    return st;
}

int dsn_solve(pz_ctx *c, const pz_mat *A, const pz_mat *B, const char *what,
              pz_mat **X, double *rcond)
{
    return solve_impl(c, A, B, what, X, rcond, 0);
}

int dsn_solve_quiet(pz_ctx *c, const pz_mat *A, const pz_mat *B, pz_mat **X,
                    double *rcond)
{
    return solve_impl(c, A, B, "", X, rcond, 1);
}

int dsn_solve_right(pz_ctx *c, const pz_mat *A, const pz_mat *B,
                    const char *what, pz_mat **X, double *rcond)
{
    pz_mat *At = NULL, *Bt = NULL, *Xt = NULL;
    int st;
    *X = NULL;
    if ((st = pz_mat_transpose(c, A, &At)) != PZ_OK) goto done;
    if ((st = pz_mat_transpose(c, B, &Bt)) != PZ_OK) goto done;
    st = what != NULL ? dsn_solve(c, At, Bt, what, &Xt, rcond)
                      : dsn_solve_quiet(c, At, Bt, &Xt, rcond);
    if (st != PZ_OK) goto done;
    st = pz_mat_transpose(c, Xt, X);
done:
    pz_mat_free(c, &At);
    pz_mat_free(c, &Bt);
    pz_mat_free(c, &Xt);
    return st;
}

int dsn_sym_eigvals(pz_ctx *c, const pz_mat *S, double *w)
{
    pz_mat *W = NULL;
    lapack_int info;
    int st;
    if (S->n == 0) return PZ_OK;
    if ((st = pz_mat_dup(c, S, &W)) != PZ_OK) return st;
    dsn_symmetrize(W);
    info = LAPACKE_dsyev(LAPACK_COL_MAJOR, 'N', 'U', W->n, W->x, W->n, w);
    pz_mat_free(c, &W);
    if (info != 0)
        return PZ_ERROR(c, PZ_ERR_NUMERIC, "dsyev failed (info %d)",
                        (int)info);
    return PZ_OK;
}

void dsn_symmetrize(pz_mat *S)
{
    int i, j;
    for (j = 0; j < S->n; j++)
        for (i = j + 1; i < S->n; i++) {
            double a = 0.5 * (PZ_AT(S, i, j) + PZ_AT(S, j, i));
            PZ_AT(S, i, j) = a;
            PZ_AT(S, j, i) = a;
        }
}

int dsn_mat_add(pz_ctx *c, const pz_mat *A, double alpha, const pz_mat *B,
                pz_mat **C)
{
    int st = pz_mat_dup(c, A, C);
    if (st != PZ_OK) return st;
    st = pz_mat_axpy(c, alpha, B, *C);
    if (st != PZ_OK) pz_mat_free(c, C);
    return st;
}

int dsn_mat_mul3(pz_ctx *c, int ta, const pz_mat *A, int tb, const pz_mat *B,
                 int tc, const pz_mat *C, pz_mat **D)
{
    pz_mat *AB = NULL;
    int st;
    *D = NULL;
    if ((st = pz_mat_mul(c, ta, tb, A, B, &AB)) != PZ_OK) return st;
    st = pz_mat_mul(c, 0, tc, AB, C, D);
    pz_mat_free(c, &AB);
    return st;
}

int dsn_zsvd_minmax(pz_ctx *c, int m, int n, const double complex *Z,
                    double *smax, double *smin)
{
    double complex *W = NULL;
    double *s = NULL, *sup = NULL;
    int k = m < n ? m : n, st = PZ_OK;
    lapack_int info;
    *smax = 0.0;
    if (smin != NULL) *smin = 0.0;
    if (k == 0) return PZ_OK;
    W = (double complex *)pz_malloc(c, (size_t)m * (size_t)n,
                                    sizeof(double complex));
    s = (double *)pz_malloc(c, 2 * (size_t)k + 2, sizeof(double));
    if (W == NULL || s == NULL) { st = PZ_ERR_NOMEM; goto done; }
    sup = s + k + 1;
    memcpy(W, Z, sizeof(double complex) * (size_t)m * (size_t)n);
    info = LAPACKE_zgesvd(LAPACK_COL_MAJOR, 'N', 'N', m, n, W, m, s, NULL, 1,
                          NULL, 1, sup);
    if (info != 0) {
        st = PZ_ERROR(c, PZ_ERR_NUMERIC, "zgesvd failed (info %d)",
                      (int)info);
        goto done;
    }
    *smax = s[0];
    if (smin != NULL) *smin = s[k - 1];
done:
    pz_free(c, W);
    pz_free(c, s);
    return st;
}

static int tf_eval(pz_ctx *c, const pz_mat *A, const pz_mat *B,
                   const pz_mat *C, const pz_mat *D, double complex z,
                   double complex *G, int quiet)
{
    int n = A->n, m = B->n, p = C->m, i, j, k, st = PZ_OK;
    double complex *M = NULL, *X = NULL;
    lapack_int *ipiv = NULL, info;
    M = (double complex *)pz_malloc(c, (size_t)n * (size_t)n + 1,
                                    sizeof(double complex));
    X = (double complex *)pz_malloc(c, (size_t)n * (size_t)m + 1,
                                    sizeof(double complex));
    ipiv = (lapack_int *)pz_malloc(c, (size_t)n + 1, sizeof(lapack_int));
    if (M == NULL || X == NULL || ipiv == NULL) { st = PZ_ERR_NOMEM; goto done; }
    for (j = 0; j < n; j++)
        for (i = 0; i < n; i++)
            M[i + (size_t)j * n] = (i == j ? z : 0.0) - PZ_AT(A, i, j);
    for (j = 0; j < m; j++)
        for (i = 0; i < n; i++) X[i + (size_t)j * n] = PZ_AT(B, i, j);
    if (n > 0 && m > 0) {
        info = LAPACKE_zgesv(LAPACK_COL_MAJOR, n, m, M, n, ipiv, X, n);
        if (info != 0) {
            st = quiet ? PZ_ERR_NUMERIC
                       : PZ_ERROR(c, PZ_ERR_NUMERIC, "zI - A is singular at "
                                  "z = %.17g%+.17gi", creal(z), cimag(z));
            goto done;
        }
    }
    for (j = 0; j < m; j++)
        for (i = 0; i < p; i++) {
            double complex s = D != NULL ? PZ_AT(D, i, j) : 0.0;
            for (k = 0; k < n; k++) s += PZ_AT(C, i, k) * X[k + (size_t)j * n];
            G[i + (size_t)j * p] = s;
        }
done:
    pz_free(c, M);
    pz_free(c, X);
    pz_free(c, ipiv);
    return st;
}

int dsn_tf_eval(pz_ctx *c, const pz_mat *A, const pz_mat *B, const pz_mat *C,
                const pz_mat *D, double complex z, double complex *G)
{
    return tf_eval(c, A, B, C, D, z, G, 0);
}

int dsn_tf_eval_quiet(pz_ctx *c, const pz_mat *A, const pz_mat *B,
                      const pz_mat *C, const pz_mat *D, double complex z,
                      double complex *G)
{
    return tf_eval(c, A, B, C, D, z, G, 1);
}
