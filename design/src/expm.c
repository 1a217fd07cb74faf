/* expm.c: matrix exponential by scaling and squaring with Pade approximants
 * (Higham 2005, Alg. 2.3) and the zero-order hold of (2.2) by the Van Loan
 * block exponential.
 *
 * Method.  r_m(A) = q_m(A)^-1 p_m(A) with p_m(x) = sum_j b_j x^j and
 * q_m(x) = p_m(-x); split p_m(A) = U + V with U the odd part, V the even
 * part, so r_m = (V - U)^-1 (V + U).  Degree m in {3,5,7,9} is used without
 * scaling when ||A||_1 <= theta_m; otherwise A is scaled by 2^-s so that
 * ||A/2^s||_1 <= theta_13, r_13 is formed and squared s times.  The theta_m
 * are the largest norms for which the backward error of r_m is below
 * u = 2^-53 (Higham 2005, Table 2.3); the b_j are the Pade coefficients
 * b_j = (2m-j)! m! / ((2m)! j! (m-j)!) scaled to integers.
 * A is first balanced by a power-of-two diagonal similarity (dgebal, scaling
 * only; Higham 2005, sec. 5, preprocessing), which is exact and keeps the
 * lightly damped modal blocks from being over-scaled.
 * Workspace: about ten n x n matrices.  Failure modes: singular q_m(A)
 * (cannot happen for ||A|| <= theta_13 in exact arithmetic), overflow.
 */
#include "design/expm.h"

#include <float.h>
#include <math.h>
#include <string.h>

#include <lapacke.h>

#include "dsn_internal.h"

/* Pade coefficients b_0..b_m (Higham 2005, eq. 2.4 and Alg. 2.3) */
static const double pade3[] = {120.0, 60.0, 12.0, 1.0};
static const double pade5[] = {30240.0, 15120.0, 3360.0, 420.0, 30.0, 1.0};
static const double pade7[] = {17297280.0, 8648640.0, 1995840.0, 277200.0,
                               25200.0, 1512.0, 56.0, 1.0};
static const double pade9[] = {17643225600.0, 8821612800.0, 2075673600.0,
                               302702400.0, 30270240.0, 2162160.0, 110880.0,
                               3960.0, 90.0, 1.0};
static const double pade13[] = {
    64764752532480000.0, 32382376266240000.0, 7771770303897600.0,
    1187353796428800.0, 129060195264000.0, 10559470521600.0,
    670442572800.0, 33522128640.0, 1323241920.0, 40840800.0, 960960.0,
    16380.0, 182.0, 1.0};
/* theta_m for m = 3, 5, 7, 9, 13 (Higham 2005, Table 2.3) */
static const double theta[] = {1.495585217958292e-2, 2.539398330063230e-1,
                               9.504178996162932e-1, 2.097847961257068e0,
                               5.371920351148152e0};

/* Y = sum_k a_k X_k over the given terms (all n x n); Y overwritten */
static void lincomb(pz_mat *Y, int nt, const double *a, pz_mat *const *X)
{
    size_t i, len = (size_t)Y->m * (size_t)Y->n;
    int k;
    for (i = 0; i < len; i++) {
        double s = 0.0;
        for (k = 0; k < nt; k++) s += a[k] * X[k]->x[i];
        Y->x[i] = s;
    }
}

int dsn_expm(pz_ctx *c, const pz_mat *A, pz_mat **E, int *degree,
             int *squarings)
{
    int n = A->n, st = PZ_OK, m = 13, s = 0, k, i;
    pz_mat *As = NULL, *I = NULL, *A2 = NULL, *A4 = NULL, *A6 = NULL,
           *A8 = NULL, *U = NULL, *V = NULL, *W = NULL, *T1 = NULL,
           *P = NULL, *Q = NULL, *X = NULL;
    const double *b = NULL;
    double nrm, *dsc = NULL;
    *E = NULL;
    if (A->m != n)
        return PZ_ERROR(c, PZ_ERR_INTERNAL, "expm of a %dx%d matrix", A->m, n);
    if (!pz_mat_all_finite(A))
        return PZ_ERROR(c, PZ_ERR_INPUT,
                        "matrix exponential: A has a non-finite entry");
    if ((st = pz_mat_dup(c, A, &As)) != PZ_OK) goto done;
    dsc = (double *)pz_malloc(c, (size_t)n + 1, sizeof(double));
    if (dsc == NULL) { st = PZ_ERR_NOMEM; goto done; }
    /* balance: As = D^-1 A D with D a power-of-two diagonal (dgebal, 'S'),
     * so that ||As||_1 reflects the spectrum (modal blocks [0 1; -w^2 ..]
     * would otherwise be over-scaled); e^A = D e^As D^-1, exactly */
    for (i = 0; i < n; i++) dsc[i] = 1.0;
    if (n > 0) {
        lapack_int ilo, ihi;
        if (LAPACKE_dgebal(LAPACK_COL_MAJOR, 'S', n, As->x, n, &ilo, &ihi,
                           dsc) != 0) {
            st = PZ_ERROR(c, PZ_ERR_INTERNAL, "dgebal failed");
            goto done;
        }
    }
    nrm = pz_mat_norm_1(As);
    if ((st = pz_mat_eye(c, n, &I)) != PZ_OK) goto done;
    if ((st = pz_mat_new(c, n, n, &A2)) != PZ_OK) goto done;
    if ((st = pz_mat_new(c, n, n, &U)) != PZ_OK) goto done;
    if ((st = pz_mat_new(c, n, n, &V)) != PZ_OK) goto done;
    if ((st = pz_mat_new(c, n, n, &W)) != PZ_OK) goto done;
    if (nrm <= theta[0]) { m = 3; b = pade3; }
    else if (nrm <= theta[1]) { m = 5; b = pade5; }
    else if (nrm <= theta[2]) { m = 7; b = pade7; }
    else if (nrm <= theta[3]) { m = 9; b = pade9; }
    else {
        m = 13;
        b = pade13;
        s = (int)ceil(log2(nrm / theta[4]));
        if (s < 0) s = 0;
        if (s > 1000) {
            st = PZ_ERROR(c, PZ_ERR_NUMERIC, "matrix exponential: ||A||_1 "
                          "= %.3g is too large", nrm);
            goto done;
        }
        pz_mat_scale(As, ldexp(1.0, -s));
    }
    if ((st = pz_mat_gemm(c, 0, 0, 1.0, As, As, 0.0, A2)) != PZ_OK) goto done;
    if (m <= 9) {
        /* W = sum_{j odd} b_j A^{j-1}, V = sum_{j even} b_j A^j, U = A W */
        pz_mat *pw[5];
        double aw[5], av[5];
        int np = 1;
        pw[0] = I;
        if (m >= 5) {
            if ((st = pz_mat_new(c, n, n, &A4)) != PZ_OK) goto done;
            if ((st = pz_mat_gemm(c, 0, 0, 1.0, A2, A2, 0.0, A4)) != PZ_OK)
                goto done;
        }
        if (m >= 7) {
            if ((st = pz_mat_new(c, n, n, &A6)) != PZ_OK) goto done;
            if ((st = pz_mat_gemm(c, 0, 0, 1.0, A4, A2, 0.0, A6)) != PZ_OK)
                goto done;
        }
        if (m >= 9) {
            if ((st = pz_mat_new(c, n, n, &A8)) != PZ_OK) goto done;
            if ((st = pz_mat_gemm(c, 0, 0, 1.0, A6, A2, 0.0, A8)) != PZ_OK)
                goto done;
        }
        pw[1] = A2;
        pw[2] = A4;
        pw[3] = A6;
        pw[4] = A8;
        np = (m - 1) / 2 + 1;
        for (k = 0; k < np; k++) {
            aw[k] = b[2 * k + 1];
            av[k] = b[2 * k];
        }
        lincomb(W, np, aw, pw);
        lincomb(V, np, av, pw);
        if ((st = pz_mat_gemm(c, 0, 0, 1.0, As, W, 0.0, U)) != PZ_OK)
            goto done;
    } else {
        pz_mat *pw[4];
        double a1[4];
        if ((st = pz_mat_new(c, n, n, &A4)) != PZ_OK) goto done;
        if ((st = pz_mat_new(c, n, n, &A6)) != PZ_OK) goto done;
        if ((st = pz_mat_new(c, n, n, &T1)) != PZ_OK) goto done;
        if ((st = pz_mat_gemm(c, 0, 0, 1.0, A2, A2, 0.0, A4)) != PZ_OK)
            goto done;
        if ((st = pz_mat_gemm(c, 0, 0, 1.0, A4, A2, 0.0, A6)) != PZ_OK)
            goto done;
        pw[0] = A6; pw[1] = A4; pw[2] = A2; pw[3] = I;
        /* U = A [A6 (b13 A6 + b11 A4 + b9 A2) + b7 A6 + b5 A4 + b3 A2 + b1 I] */
        a1[0] = b[13]; a1[1] = b[11]; a1[2] = b[9];
        lincomb(T1, 3, a1, pw);
        a1[0] = b[7]; a1[1] = b[5]; a1[2] = b[3]; a1[3] = b[1];
        lincomb(W, 4, a1, pw);
        if ((st = pz_mat_gemm(c, 0, 0, 1.0, A6, T1, 1.0, W)) != PZ_OK)
            goto done;
        if ((st = pz_mat_gemm(c, 0, 0, 1.0, As, W, 0.0, U)) != PZ_OK)
            goto done;
        /* V = A6 (b12 A6 + b10 A4 + b8 A2) + b6 A6 + b4 A4 + b2 A2 + b0 I */
        a1[0] = b[12]; a1[1] = b[10]; a1[2] = b[8];
        lincomb(T1, 3, a1, pw);
        a1[0] = b[6]; a1[1] = b[4]; a1[2] = b[2]; a1[3] = b[0];
        lincomb(V, 4, a1, pw);
        if ((st = pz_mat_gemm(c, 0, 0, 1.0, A6, T1, 1.0, V)) != PZ_OK)
            goto done;
    }
    /* r_m = (V - U)^-1 (V + U) */
    if ((st = dsn_mat_add(c, V, -1.0, U, &Q)) != PZ_OK) goto done;
    if ((st = dsn_mat_add(c, V, 1.0, U, &P)) != PZ_OK) goto done;
    if ((st = dsn_solve(c, Q, P, "matrix exponential: Pade denominator",
                        &X, NULL)) != PZ_OK)
        goto done;
    /* r_m(A/2^s)^(2^s) */
    for (i = 0; i < s; i++) {
        if ((st = pz_mat_gemm(c, 0, 0, 1.0, X, X, 0.0, W)) != PZ_OK) goto done;
        memcpy(X->x, W->x, sizeof(double) * (size_t)n * (size_t)n);
    }
    if (!pz_mat_all_finite(X)) {
        st = PZ_ERROR(c, PZ_ERR_NUMERIC, "matrix exponential overflowed "
                      "(||A||_1 = %.3g)", nrm);
        goto done;
    }
    for (k = 0; k < n; k++)
        for (i = 0; i < n; i++) PZ_AT(X, i, k) *= dsc[i] / dsc[k];
    *E = X;
    X = NULL;
    if (degree != NULL) *degree = m;
    if (squarings != NULL) *squarings = s;
done:
    pz_mat_free(c, &As); pz_mat_free(c, &I); pz_mat_free(c, &A2);
    pz_mat_free(c, &A4); pz_mat_free(c, &A6); pz_mat_free(c, &A8);
    pz_mat_free(c, &U); pz_mat_free(c, &V); pz_mat_free(c, &W);
    pz_mat_free(c, &T1); pz_mat_free(c, &P); pz_mat_free(c, &Q);
    pz_mat_free(c, &X);
    pz_free(c, dsc);
    return st;
}

int dsn_zoh(pz_ctx *c, const pz_mat *A, const pz_mat *B, const pz_mat *E,
            double T, pz_mat **Phi, pz_mat **Gamma, pz_mat **Eps)
{
    int n = A->n, m = B->n, l = E != NULL ? E->n : 0, N, i, j, st;
    pz_mat *M = NULL, *X = NULL;
    *Phi = NULL;
    *Gamma = NULL;
    if (Eps != NULL) *Eps = NULL;
    if (!(T > 0.0) || !isfinite(T))
        return PZ_ERROR(c, PZ_ERR_INPUT, "design.T = %g s: the sample time "
                        "must be > 0 and finite", T);
    if (A->m != n || B->m != n || (E != NULL && E->m != n))
        return PZ_ERROR(c, PZ_ERR_INPUT, "zero-order hold: sizes A %dx%d, "
                        "B %dx%d, E %dx%d do not match", A->m, A->n, B->m,
                        B->n, E ? E->m : 0, l);
    N = n + m + l;
    if ((st = pz_mat_new(c, N, N, &M)) != PZ_OK) goto done;
    for (j = 0; j < n; j++)
        for (i = 0; i < n; i++) PZ_AT(M, i, j) = T * PZ_AT(A, i, j);
    for (j = 0; j < m; j++)
        for (i = 0; i < n; i++) PZ_AT(M, i, n + j) = T * PZ_AT(B, i, j);
    for (j = 0; j < l; j++)
        for (i = 0; i < n; i++) PZ_AT(M, i, n + m + j) = T * PZ_AT(E, i, j);
    if ((st = dsn_expm(c, M, &X, NULL, NULL)) != PZ_OK) goto done;
    if ((st = pz_mat_sub(c, X, 0, 0, n, n, Phi)) != PZ_OK) goto done;
    if ((st = pz_mat_sub(c, X, 0, n, n, m, Gamma)) != PZ_OK) goto done;
    if (E != NULL && Eps != NULL)
        if ((st = pz_mat_sub(c, X, 0, n + m, n, l, Eps)) != PZ_OK) goto done;
done:
    pz_mat_free(c, &M);
    pz_mat_free(c, &X);
    if (st != PZ_OK) {
        pz_mat_free(c, Phi);
        pz_mat_free(c, Gamma);
        if (Eps != NULL) pz_mat_free(c, Eps);
    }
    return st;
}
