/* dare.c: the discrete algebraic Riccati equation (LQ (2.8) and Kalman
 * (2.12)) by the balanced extended-pencil QZ method and by the
 * structure-preserving doubling algorithm, with the checks of every
 * solution.  See dare.h for the equation and references.
 *
 * QZ (van Dooren 1981; Arnold & Laub 1984): the (2n+m) pencil
 *     H - z J,  H = [A 0 B; -Q I 0; 0 0 R],  J = [I 0 0; 0 A' 0; 0 -B' 0]
 * has the deflating subspace of its n eigenvalues inside the unit circle
 * spanned by [I; P; -K] (up to a basis change).  Balancing: dgebal's
 * power-of-two scaling of |H| + |J| (diagonal ignored) is made symplectic
 * by giving the state and the costate block opposite exponents
 * s_i = round((e_{n+i} - e_i) / 2), so that the scaled P is D1^-1 P D1^-1
 * with D1 = diag(2^s) (the idea of scipy's solve_discrete_are; this is an
 * independent implementation).  The input columns are compressed by a QR
 * of the last m columns of H: H2 = Q2' H(:, 1:2n), J2 = Q2' J(:, 1:2n)
 * with Q2 the orthogonal complement; dgges computes the real QZ form,
 * dtgsen moves the eigenvalues with |alpha| < |beta| to the top, and
 * P = U21 U11^-1 from the leading n Schur vectors (rcond of U11 checked).
 *
 * SDA (Chu, Fan, Lin et al.): with G = B R^-1 B',
 *     W = I + G_k H_k,
 *     A_{k+1} = A_k W^-1 A_k,  G_{k+1} = G_k + A_k W^-1 G_k A_k',
 *     H_{k+1} = H_k + A_k' H_k W^-1 A_k,      H_0 = Q, G_0 = G, A_0 = A,
 * H_k -> P quadratically when (A, B) is stabilizable and (Q, A) detectable.
 *
 * Checks: residual, asymmetry, eigenvalues of P, spectral radius of
 * A - BK, and a condition estimate
 *     cond = ||Omega^-1|| (||Q|| + 2 ||A|| ||Acl|| ||P|| + ||Acl||^2 ||P||^2
 *            ||G||) / ||P||       (2-norms),  Omega(X) = X - Acl' X Acl,
 * the first-order bound of the relative change of P per relative change of
 * A, G and Q; ||Omega^-1|| = ||Omega^-1(I)|| because Omega^-1 is a positive
 * map (Russo-Dye), computed by Stein doubling.  It is evaluated in the state
 * scaling that gives P a unit diagonal (so that the units of modal
 * coordinates do not dominate it).
 * Workspace: O((2n+m)^2) doubles.  Failure modes are in dare.h.
 */
#include "design/dare.h"

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include <cblas.h>
#include <lapacke.h>

#include "dsn_internal.h"

void dsn_dare_opts_init(dsn_dare_opts *o)
{
    memset(o, 0, sizeof(*o));
    o->method = DSN_DARE_QZ;
    o->balance = 1;
    o->crosscheck = 1;
    o->sda_maxit = 60;
    o->warn_digits = 8.0;
    o->max_residual = 1e-3;
}

/* ---- small helpers ---------------------------------------------------- */

/* 2-norm estimate of a general matrix: power iteration on A'A (40 steps
 * from a fixed start; a lower bound that is within a few percent on these
 * matrices, which is all a condition estimate needs) */
static int norm2(pz_ctx *c, const pz_mat *A, double *v)
{
    int m = A->m, n = A->n, i, it;
    double *x = NULL, *y = NULL, nx, est = 0.0;
    *v = 0.0;
    if (m == 0 || n == 0) return PZ_OK;
    x = (double *)pz_malloc(c, (size_t)(m + n), sizeof(double));
    if (x == NULL) return PZ_ERR_NOMEM;
    y = x + n;
    for (i = 0; i < n; i++) x[i] = 1.0 + 0.01 * (double)(i % 7);
    for (it = 0; it < 40; it++) {
        nx = 0.0;
        for (i = 0; i < n; i++) nx += x[i] * x[i];
        nx = sqrt(nx);
        if (!(nx > 0.0)) break;
        for (i = 0; i < n; i++) x[i] /= nx;
        cblas_dgemv(CblasColMajor, CblasNoTrans, m, n, 1.0, A->x, m, x, 1,
                    0.0, y, 1);
        cblas_dgemv(CblasColMajor, CblasTrans, m, n, 1.0, A->x, m, y, 1, 0.0,
                    x, 1);
        nx = 0.0;
        for (i = 0; i < n; i++) nx += x[i] * x[i];
        est = sqrt(sqrt(nx));        /* ||A'A x|| ~ sigma_max^2 */
    }
    *v = est;
    pz_free(c, x);
    return PZ_OK;
}

/* S = sum_k F^k C F'^k (solves S = F S F' + C) by doubling, until the
 * last increment is below rtol ||S||_F; PZ_ERR_NUMERIC (unrecorded) when F
 * is not stable (the sum does not converge) */
static int stein_doubling(pz_ctx *c, const pz_mat *F0, const pz_mat *C0,
                          double rtol, pz_mat **S)
{
    int n = F0->n, st, it;
    pz_mat *F = NULL, *T1 = NULL, *T2 = NULL, *F2 = NULL;
    *S = NULL;
    if ((st = pz_mat_dup(c, F0, &F)) != PZ_OK) goto done;
    if ((st = pz_mat_dup(c, C0, S)) != PZ_OK) goto done;
    if ((st = pz_mat_new(c, n, n, &T1)) != PZ_OK) goto done;
    if ((st = pz_mat_new(c, n, n, &T2)) != PZ_OK) goto done;
    if ((st = pz_mat_new(c, n, n, &F2)) != PZ_OK) goto done;
    for (it = 0; it < 100; it++) {
        double add, sn;
        /* S <- S + F S F' ;  F <- F^2 */
        if ((st = pz_mat_gemm(c, 0, 0, 1.0, F, *S, 0.0, T1)) != PZ_OK) goto done;
        if ((st = pz_mat_gemm(c, 0, 1, 1.0, T1, F, 0.0, T2)) != PZ_OK) goto done;
        add = pz_mat_norm_fro(T2);
        if ((st = pz_mat_axpy(c, 1.0, T2, *S)) != PZ_OK) goto done;
        dsn_symmetrize(*S);
        sn = pz_mat_norm_fro(*S);
        if (!isfinite(sn) || sn > 1e300) break;
        if (add <= rtol * sn) goto done;
        if ((st = pz_mat_gemm(c, 0, 0, 1.0, F, F, 0.0, F2)) != PZ_OK) goto done;
        memcpy(F->x, F2->x, sizeof(double) * (size_t)n * (size_t)n);
    }
    st = PZ_ERR_NUMERIC;   /* not stable: the caller records the error */
done:
    pz_mat_free(c, &F);
    pz_mat_free(c, &T1);
    pz_mat_free(c, &T2);
    pz_mat_free(c, &F2);
    if (st != PZ_OK) pz_mat_free(c, S);
    return st;
}

int dsn_dare_gain(pz_ctx *c, const pz_mat *A, const pz_mat *B,
                  const pz_mat *R, const pz_mat *P, pz_mat **K)
{
    pz_mat *PB = NULL, *S = NULL, *BPA = NULL;
    int st;
    *K = NULL;
    if ((st = pz_mat_mul(c, 0, 0, P, B, &PB)) != PZ_OK) goto done;
    if ((st = pz_mat_dup(c, R, &S)) != PZ_OK) goto done;
    if ((st = pz_mat_gemm(c, 1, 0, 1.0, B, PB, 1.0, S)) != PZ_OK) goto done;
    dsn_symmetrize(S);
    if ((st = pz_mat_mul(c, 1, 0, PB, A, &BPA)) != PZ_OK) goto done;
    st = dsn_solve(c, S, BPA, "R + B'PB", K, NULL);
done:
    pz_mat_free(c, &PB);
    pz_mat_free(c, &S);
    pz_mat_free(c, &BPA);
    return st;
}

/* Res = A'PA - P - A'PB (R + B'PB)^-1 B'PA + Q (allocated); *rel its
 * relative Frobenius norm */
static int residual_mat(pz_ctx *c, const pz_mat *A, const pz_mat *B,
                        const pz_mat *Q, const pz_mat *R, const pz_mat *P,
                        double *rel, pz_mat **Rout)
{
    pz_mat *PA = NULL, *Res = NULL, *BPA = NULL, *K = NULL;
    double np;
    int st;
    *rel = HUGE_VAL;
    if ((st = pz_mat_mul(c, 0, 0, P, A, &PA)) != PZ_OK) goto done;
    if ((st = pz_mat_mul(c, 1, 0, A, PA, &Res)) != PZ_OK) goto done;
    if ((st = pz_mat_mul(c, 1, 0, B, PA, &BPA)) != PZ_OK) goto done;
    if ((st = dsn_dare_gain(c, A, B, R, P, &K)) != PZ_OK) goto done;
    /* Res = A'PA - P - (B'PA)' K + Q */
    if ((st = pz_mat_axpy(c, -1.0, P, Res)) != PZ_OK) goto done;
    if ((st = pz_mat_gemm(c, 1, 0, -1.0, BPA, K, 1.0, Res)) != PZ_OK)
        goto done;
    if ((st = pz_mat_axpy(c, 1.0, Q, Res)) != PZ_OK) goto done;
    np = pz_mat_norm_fro(P);
    *rel = pz_mat_norm_fro(Res) / (np > 0.0 ? np : 1.0);
    if (Rout != NULL) { *Rout = Res; Res = NULL; }
done:
    pz_mat_free(c, &PA);
    pz_mat_free(c, &Res);
    pz_mat_free(c, &BPA);
    pz_mat_free(c, &K);
    return st;
}

int dsn_dare_residual(pz_ctx *c, const pz_mat *A, const pz_mat *B,
                      const pz_mat *Q, const pz_mat *R, const pz_mat *P,
                      double *rel)
{
    return residual_mat(c, A, B, Q, R, P, rel, NULL);
}

int dsn_pbh_stabilizable(pz_ctx *c, const pz_mat *A, const pz_mat *B,
                         int *ok, double *lre, double *lim, double *smin)
{
    int n = A->n, m = B->n, st = PZ_OK, k, i, j;
    double *wr = NULL, *cn = NULL, tol, anorm;
    double complex *M = NULL;
    *ok = 1;
    if (lre) *lre = 0.0;
    if (lim) *lim = 0.0;
    if (smin) *smin = HUGE_VAL;
    if (n == 0) return PZ_OK;
    wr = (double *)pz_malloc(c, 2 * (size_t)n, sizeof(double));
    cn = (double *)pz_malloc(c, (size_t)m + 1, sizeof(double));
    M = (double complex *)pz_malloc(c, (size_t)n * (size_t)(n + m),
                                    sizeof(double complex));
    if (wr == NULL || cn == NULL || M == NULL) { st = PZ_ERR_NOMEM; goto done; }
    if ((st = dsn_eigvals(c, A, wr, wr + n)) != PZ_OK) goto done;
    for (j = 0; j < m; j++) {
        double s = 0.0;
        for (i = 0; i < n; i++) s += PZ_AT(B, i, j) * PZ_AT(B, i, j);
        cn[j] = s > 0.0 ? 1.0 / sqrt(s) : 0.0;
    }
    anorm = pz_mat_norm_fro(A);
    tol = 1e3 * DBL_EPSILON * (anorm > 1.0 ? anorm : 1.0);
    for (k = 0; k < n; k++) {
        double complex lam = wr[k] + wr[n + k] * _Complex_I;
        double smax, sm;
        if (cabs(lam) < 1.0 - 1e-9) continue;
        if (wr[n + k] < 0.0) continue;       /* conjugate: same rank */
        for (j = 0; j < n; j++)
            for (i = 0; i < n; i++)
                M[i + (size_t)j * n] = PZ_AT(A, i, j) - (i == j ? lam : 0.0);
        for (j = 0; j < m; j++)
            for (i = 0; i < n; i++)
                M[i + (size_t)(n + j) * n] = PZ_AT(B, i, j) * cn[j];
        if ((st = dsn_zsvd_minmax(c, n, n + m, M, &smax, &sm)) != PZ_OK)
            goto done;
        if (smin && sm < *smin) *smin = sm;
        if (sm <= tol && *ok) {
            *ok = 0;
            if (lre) *lre = wr[k];
            if (lim) *lim = wr[n + k];
        }
    }
done:
    pz_free(c, wr);
    pz_free(c, cn);
    pz_free(c, M);
    return st;
}

/* Extended precision for the LQ cost: the Stein sum of a badly conditioned
 * closed loop (the companion designs) loses all digits in double. */
#if defined(__SIZEOF_FLOAT128__)
__extension__ typedef __float128 qreal;
#else
typedef long double qreal;
#endif

/* C = A B for n x n qreal matrices (column-major) */
static void qmul(int n, const qreal *A, const qreal *B, qreal *C, int tb)
{
    int i, j, k;
    for (j = 0; j < n; j++)
        for (i = 0; i < n; i++) {
            qreal s = 0;
            for (k = 0; k < n; k++)
                s += A[i + (size_t)k * n]
                     * (tb ? B[j + (size_t)k * n] : B[k + (size_t)j * n]);
            C[i + (size_t)j * n] = s;
        }
}

int dsn_lq_cost(pz_ctx *c, const pz_mat *A, const pz_mat *B, const pz_mat *Q,
                const pz_mat *R, const pz_mat *K, double *J)
{
    int n = A->n, m = B->n, st = PZ_OK, i, j, k, l, it;
    size_t nn = (size_t)n * (size_t)n;
    qreal *F = NULL, *S = NULL, *T1 = NULL, *T2 = NULL, tr;
    pz_mat *Acl = NULL;
    double rho = 0.0;
    *J = HUGE_VAL;
    if ((st = pz_mat_dup(c, A, &Acl)) != PZ_OK) goto done;
    if ((st = pz_mat_gemm(c, 0, 0, -1.0, B, K, 1.0, Acl)) != PZ_OK) goto done;
    if ((st = dsn_spectral_radius(c, Acl, &rho)) != PZ_OK) goto done;
    if (!(rho < 1.0)) {
        st = PZ_ERROR(c, PZ_ERR_NUMERIC, "LQ cost: the closed loop A - BK "
                      "is not stable (spectral radius %.17g)", rho);
        goto done;
    }
    F = (qreal *)pz_malloc(c, 4 * nn + 1, sizeof(qreal));
    if (F == NULL) { st = PZ_ERR_NOMEM; goto done; }
    S = F + nn;
    T1 = S + nn;
    T2 = T1 + nn;
    /* F = Acl' = (A - B K)' and S = Q + K' R K, formed in extended
     * precision from the double data */
    for (j = 0; j < n; j++)
        for (i = 0; i < n; i++) {
            qreal a = (qreal)PZ_AT(A, i, j), w = (qreal)PZ_AT(Q, i, j);
            for (k = 0; k < m; k++) {
                a -= (qreal)PZ_AT(B, i, k) * (qreal)PZ_AT(K, k, j);
                for (l = 0; l < m; l++)
                    w += (qreal)PZ_AT(K, k, i) * (qreal)PZ_AT(R, k, l)
                         * (qreal)PZ_AT(K, l, j);
            }
            F[j + (size_t)i * n] = a;
            S[i + (size_t)j * n] = w;
        }
    for (it = 0; it < 200; it++) {
        qreal add = 0, sn = 0;
        size_t q;
        qmul(n, F, S, T1, 0);         /* T1 = F S    */
        qmul(n, T1, F, T2, 1);        /* T2 = F S F' */
        for (q = 0; q < nn; q++) {
            S[q] += T2[q];
            add += T2[q] * T2[q];
            sn += S[q] * S[q];
        }
        if (!(sn < (qreal)1e300)) break;
        if (add <= (qreal)1e-60 * sn) {
            tr = 0;
            for (i = 0; i < n; i++) tr += S[i + (size_t)i * n];
            *J = (double)tr;
            goto done;
        }
        qmul(n, F, F, T1, 0);
        memcpy(F, T1, nn * sizeof(qreal));
    }
    st = PZ_ERROR(c, PZ_ERR_NUMERIC, "LQ cost: the Stein sum did not "
                  "converge (spectral radius %.17g)", rho);
done:
    pz_mat_free(c, &Acl);
    pz_free(c, F);
    return st;
}

/* ---- QZ on the balanced extended pencil ------------------------------- */

static lapack_logical sel_none(const double *ar, const double *ai,
                               const double *b)
{
    (void)ar; (void)ai; (void)b;
    return 0;
}

/* Returns PZ_OK with *P, or PZ_ERR_NUMERIC with the reason in why (the
 * context's message is left untouched: the caller decides). */
static int qz_solve(pz_ctx *c, const pz_mat *A, const pz_mat *B,
                    const pz_mat *Q, const pz_mat *R, int balance,
                    pz_mat **P, char *why, size_t whysz)
{
    int n = A->n, m = B->n, N = 2 * n + m, n2 = 2 * n, st = PZ_OK, i, j, k;
    pz_mat *H = NULL, *J = NULL, *Qf = NULL, *H2 = NULL, *J2 = NULL,
           *Z = NULL, *VL = NULL, *U11 = NULL, *U21 = NULL, *X = NULL,
           *Hs = NULL, *Js = NULL, *Sym = NULL;
    double *d = NULL, *tau = NULL, *ar = NULL, *ai = NULL, *be = NULL;
    lapack_logical *sel = NULL;
    lapack_int sdim = 0, info, msel = 0;
    double pl, pr, dif[2], rc = 0.0, u1n, asym;
    *P = NULL;
    why[0] = '\0';
    if ((st = pz_mat_new(c, N, N, &H)) != PZ_OK) goto done;
    if ((st = pz_mat_new(c, N, N, &J)) != PZ_OK) goto done;
    d = (double *)pz_malloc(c, (size_t)N, sizeof(double));
    tau = (double *)pz_malloc(c, (size_t)m + 1, sizeof(double));
    ar = (double *)pz_malloc(c, 3 * (size_t)n2, sizeof(double));
    sel = (lapack_logical *)pz_calloc(c, (size_t)n2, sizeof(lapack_logical));
    if (d == NULL || tau == NULL || ar == NULL || sel == NULL) {
        st = PZ_ERR_NOMEM;
        goto done;
    }
    ai = ar + n2;
    be = ai + n2;
    /* H = [A 0 B; -Q I 0; 0 0 R], J = [I 0 0; 0 A' 0; 0 -B' 0] */
    for (j = 0; j < n; j++)
        for (i = 0; i < n; i++) {
            PZ_AT(H, i, j) = PZ_AT(A, i, j);
            PZ_AT(H, n + i, j) = -PZ_AT(Q, i, j);
            PZ_AT(J, n + i, n + j) = PZ_AT(A, j, i);
        }
    for (i = 0; i < n; i++) {
        PZ_AT(H, n + i, n + i) = 1.0;
        PZ_AT(J, i, i) = 1.0;
    }
    for (j = 0; j < m; j++)
        for (i = 0; i < n; i++) {
            PZ_AT(H, i, n2 + j) = PZ_AT(B, i, j);
            PZ_AT(J, n2 + j, n + i) = -PZ_AT(B, i, j);
        }
    for (j = 0; j < m; j++)
        for (i = 0; i < m; i++) PZ_AT(H, n2 + i, n2 + j) = PZ_AT(R, i, j);
    for (i = 0; i < N; i++) d[i] = 1.0;
    if (balance) {
        pz_mat *M = NULL;
        lapack_int ilo, ihi;
        if ((st = pz_mat_new(c, N, N, &M)) != PZ_OK) goto done;
        for (j = 0; j < N; j++)
            for (i = 0; i < N; i++)
                PZ_AT(M, i, j) = i == j ? 0.0
                                 : fabs(PZ_AT(H, i, j)) + fabs(PZ_AT(J, i, j));
        info = LAPACKE_dgebal(LAPACK_COL_MAJOR, 'S', N, M->x, N, &ilo, &ihi, d);
        pz_mat_free(c, &M);
        if (info != 0) {
            st = PZ_ERROR(c, PZ_ERR_INTERNAL, "dgebal info %d", (int)info);
            goto done;
        }
        /* symplectic: state 2^s, costate 2^-s, inputs as dgebal said */
        for (i = 0; i < n; i++) {
            int e1, e2;
            double s;
            (void)frexp(d[i], &e1);
            (void)frexp(d[n + i], &e2);
            s = floor(0.5 * (double)(e2 - e1) + 0.5);
            d[i] = ldexp(1.0, (int)s);
            d[n + i] = ldexp(1.0, -(int)s);
        }
        /* H <- D H D^-1, J <- D J D^-1 (exact: powers of two) */
        for (j = 0; j < N; j++)
            for (i = 0; i < N; i++) {
                PZ_AT(H, i, j) *= d[i] / d[j];
                PZ_AT(J, i, j) *= d[i] / d[j];
            }
    }
    /* compress the input columns: QR of H(:, 2n:N) = Qf R; the pencil
     * restricted to the orthogonal complement of its range is rows m..N-1
     * of Qf' [H J](:, 0:2n), applied by reflectors (dormqr), never formed */
    if ((st = pz_mat_new(c, N, m > 0 ? m : 1, &Qf)) != PZ_OK) goto done;
    for (j = 0; j < m; j++)
        for (i = 0; i < N; i++) PZ_AT(Qf, i, j) = PZ_AT(H, i, n2 + j);
    if ((st = pz_mat_sub(c, H, 0, 0, N, n2, &Hs)) != PZ_OK) goto done;
    if ((st = pz_mat_sub(c, J, 0, 0, N, n2, &Js)) != PZ_OK) goto done;
    if (m > 0) {
        info = LAPACKE_dgeqrf(LAPACK_COL_MAJOR, N, m, Qf->x, N, tau);
        if (info == 0)
            info = LAPACKE_dormqr(LAPACK_COL_MAJOR, 'L', 'T', N, n2, m, Qf->x,
                                  N, tau, Hs->x, N);
        if (info == 0)
            info = LAPACKE_dormqr(LAPACK_COL_MAJOR, 'L', 'T', N, n2, m, Qf->x,
                                  N, tau, Js->x, N);
        if (info != 0) {
            st = PZ_ERROR(c, PZ_ERR_INTERNAL, "dgeqrf/dormqr info %d",
                          (int)info);
            goto done;
        }
    }
    if ((st = pz_mat_sub(c, Hs, m, 0, n2, n2, &H2)) != PZ_OK) goto done;
    if ((st = pz_mat_sub(c, Js, m, 0, n2, n2, &J2)) != PZ_OK) goto done;
    if ((st = pz_mat_new(c, n2, n2, &Z)) != PZ_OK) goto done;
    if ((st = pz_mat_new(c, 1, 1, &VL)) != PZ_OK) goto done;   /* unused Q */
    /* dgges3: blocked Hessenberg-triangular reduction (dgghd3) and, since
     * LAPACK 3.10, the multishift QZ with aggressive early deflation
     * (dlaqz0); about twice as fast as dgges at n = 200 */
    info = LAPACKE_dgges3(LAPACK_COL_MAJOR, 'N', 'V', 'N', sel_none, n2,
                          H2->x, n2, J2->x, n2, &sdim, ar, ai, be, VL->x, 1,
                          Z->x, n2);
    if (info != 0) {
        snprintf(why, whysz, "QZ iteration failed (dgges3 info %d)",
                 (int)info);
        st = PZ_ERR_NUMERIC;
        goto done;
    }
    /* select |alpha| < |beta| (inside the unit circle) */
    k = 0;
    for (i = 0; i < n2; i++) {
        sel[i] = (ar[i] * ar[i] + ai[i] * ai[i] < be[i] * be[i]) ? 1 : 0;
        k += sel[i] ? 1 : 0;
    }
    if (k != n) {
        snprintf(why, whysz, "the pencil has %d eigenvalues inside the unit "
                 "circle, not %d (eigenvalues on the unit circle: the pair is"
                 " not stabilizable or not detectable there, or nearly so)",
                 k, n);
        st = PZ_ERR_NUMERIC;
        goto done;
    }
    /* dtgsen through the LAPACK interface with our own workspace:
     * LAPACKE_dtgsen (Debian 12's liblapacke 3.11) crashes for ijob = 0 */
    {
        lapack_int ijob = 0, wq = 0, wz = 1, nn = n2, lw = 4 * n2 + 16,
                   liw = 1, one = 1;
        double *work = (double *)pz_malloc(c, (size_t)lw, sizeof(double));
        lapack_int *iwork = (lapack_int *)pz_malloc(c, 2, sizeof(lapack_int));
        if (work == NULL || iwork == NULL) {
            pz_free(c, work);
            pz_free(c, iwork);
            st = PZ_ERR_NOMEM;
            goto done;
        }
        info = 0;
        LAPACK_dtgsen(&ijob, &wq, &wz, sel, &nn, H2->x, &nn, J2->x, &nn, ar,
                      ai, be, VL->x, &one, Z->x, &nn, &msel, &pl, &pr, dif,
                      work, &lw, iwork, &liw, &info);
        pz_free(c, work);
        pz_free(c, iwork);
    }
    if (info != 0 || msel != n) {
        snprintf(why, whysz, "reordering the generalized Schur form failed "
                 "(dtgsen info %d, %d of %d selected): eigenvalues too close "
                 "to swap", (int)info, (int)msel, n);
        st = PZ_ERR_NUMERIC;
        goto done;
    }
    if ((st = pz_mat_sub(c, Z, 0, 0, n, n, &U11)) != PZ_OK) goto done;
    if ((st = pz_mat_sub(c, Z, n, 0, n, n, &U21)) != PZ_OK) goto done;
    /* symmetry of U11' U21 (the subspace is Lagrangian in exact arithmetic) */
    if ((st = pz_mat_mul(c, 1, 0, U11, U21, &Sym)) != PZ_OK) goto done;
    u1n = pz_mat_norm_1(Sym);
    asym = 0.0;
    for (j = 0; j < n; j++) {
        double s = 0.0;
        for (i = 0; i < n; i++) s += fabs(PZ_AT(Sym, i, j) - PZ_AT(Sym, j, i));
        if (s > asym) asym = s;
    }
    /* X U11 = U21 */
    {
        int st2 = dsn_solve_right(c, U11, U21, NULL, &X, &rc);
        if (st2 != PZ_OK || rc < DBL_EPSILON) {
            snprintf(why, whysz, "the stable deflating subspace has a "
                     "singular U11 (rcond %.3g): no finite solution", rc);
            st = st2 == PZ_ERR_NOMEM ? PZ_ERR_NOMEM : PZ_ERR_NUMERIC;
            goto done;
        }
    }
    if (asym > 0.1 * u1n && asym > 1000.0 * DBL_EPSILON) {
        snprintf(why, whysz, "the computed stable subspace is not Lagrangian "
                 "(||U11'U21 - U21'U11||_1 = %.3g of %.3g): eigenvalues too "
                 "close to the unit circle", asym, u1n);
        st = PZ_ERR_NUMERIC;
        goto done;
    }
    /* undo the balancing: P = D1 X D1 */
    for (j = 0; j < n; j++)
        for (i = 0; i < n; i++) PZ_AT(X, i, j) *= d[i] * d[j];
    *P = X;
    X = NULL;
done:
    pz_mat_free(c, &H); pz_mat_free(c, &J); pz_mat_free(c, &Qf);
    pz_mat_free(c, &H2); pz_mat_free(c, &J2); pz_mat_free(c, &Z);
    pz_mat_free(c, &VL); pz_mat_free(c, &U11); pz_mat_free(c, &U21);
    pz_mat_free(c, &X); pz_mat_free(c, &Hs); pz_mat_free(c, &Js);
    pz_mat_free(c, &Sym);
    pz_free(c, d); pz_free(c, tau); pz_free(c, ar); pz_free(c, sel);
    return st;
}

/* ---- structure-preserving doubling ------------------------------------ */

static int sda_solve(pz_ctx *c, const pz_mat *A, const pz_mat *B,
                     const pz_mat *Q, const pz_mat *R, int maxit, pz_mat **P,
                     int *iters, char *why, size_t whysz)
{
    int n = A->n, st = PZ_OK, it;
    pz_mat *Ak = NULL, *Gk = NULL, *Hk = NULL, *W = NULL, *Y1 = NULL,
           *Y2 = NULL, *T1 = NULL, *RiBt = NULL, *Bt = NULL;
    double prev = HUGE_VAL;
    int stall = 0;
    *P = NULL;
    *iters = 0;
    why[0] = '\0';
    if ((st = pz_mat_dup(c, A, &Ak)) != PZ_OK) goto done;
    if ((st = pz_mat_dup(c, Q, &Hk)) != PZ_OK) goto done;
    if ((st = pz_mat_transpose(c, B, &Bt)) != PZ_OK) goto done;
    if ((st = dsn_solve(c, R, Bt, "R", &RiBt, NULL)) != PZ_OK) goto done;
    if ((st = pz_mat_mul(c, 0, 0, B, RiBt, &Gk)) != PZ_OK) goto done;
    dsn_symmetrize(Gk);
    if ((st = pz_mat_new(c, n, n, &T1)) != PZ_OK) goto done;
    for (it = 1; it <= maxit; it++) {
        double dn, hn;
        pz_mat *An = NULL;
        /* W = I + G H */
        if ((st = pz_mat_eye(c, n, &W)) != PZ_OK) goto done;
        if ((st = pz_mat_gemm(c, 0, 0, 1.0, Gk, Hk, 1.0, W)) != PZ_OK)
            goto done;
        {
            /* one LU of W for both right-hand sides [A_k G_k] */
            pz_mat *RHS = NULL, *Y = NULL;
            st = pz_mat_new(c, n, 2 * n, &RHS);
            if (st == PZ_OK) st = pz_mat_set_block(c, RHS, 0, 0, Ak);
            if (st == PZ_OK) st = pz_mat_set_block(c, RHS, 0, n, Gk);
            if (st == PZ_OK) st = dsn_solve_quiet(c, W, RHS, &Y, NULL);
            if (st == PZ_OK) st = pz_mat_sub(c, Y, 0, 0, n, n, &Y1);
            if (st == PZ_OK) st = pz_mat_sub(c, Y, 0, n, n, n, &Y2);
            pz_mat_free(c, &RHS);
            pz_mat_free(c, &Y);
        }
        if (st != PZ_OK) {
            if (st == PZ_ERR_NOMEM) goto done;
            snprintf(why, whysz, "I + G H singular at iteration %d", it);
            st = PZ_ERR_NUMERIC;
            goto done;
        }
        /* G <- G + A W^-1 G A' */
        if ((st = pz_mat_gemm(c, 0, 0, 1.0, Ak, Y2, 0.0, T1)) != PZ_OK)
            goto done;
        if ((st = pz_mat_gemm(c, 0, 1, 1.0, T1, Ak, 1.0, Gk)) != PZ_OK)
            goto done;
        dsn_symmetrize(Gk);
        /* H <- H + A' H W^-1 A  (dn = ||increment||) */
        if ((st = pz_mat_gemm(c, 0, 0, 1.0, Hk, Y1, 0.0, T1)) != PZ_OK)
            goto done;
        {
            pz_mat *D = NULL;
            if ((st = pz_mat_mul(c, 1, 0, Ak, T1, &D)) != PZ_OK) goto done;
            dsn_symmetrize(D);
            dn = pz_mat_norm_fro(D);
            st = pz_mat_axpy(c, 1.0, D, Hk);
            pz_mat_free(c, &D);
            if (st != PZ_OK) goto done;
        }
        /* A <- A W^-1 A */
        if ((st = pz_mat_mul(c, 0, 0, Ak, Y1, &An)) != PZ_OK) goto done;
        pz_mat_free(c, &Ak);
        Ak = An;
        pz_mat_free(c, &W);
        pz_mat_free(c, &Y1);
        pz_mat_free(c, &Y2);
        hn = pz_mat_norm_fro(Hk);
        *iters = it;
        if (!pz_mat_all_finite(Hk) || !pz_mat_all_finite(Ak)) {
            snprintf(why, whysz, "doubling diverged at iteration %d", it);
            st = PZ_ERR_NUMERIC;
            goto done;
        }
        if (dn <= 2.0 * DBL_EPSILON * hn) break;
        /* rounding floor reached: the increment stopped shrinking */
        if (dn < 1e-10 * hn && dn >= 0.5 * prev) {
            if (++stall >= 2) break;
        } else {
            stall = 0;
        }
        prev = dn;
        if (it == maxit) {
            snprintf(why, whysz, "doubling did not converge in %d "
                     "iterations (last relative step %.3g)", maxit, dn / hn);
            st = PZ_ERR_NUMERIC;
            goto done;
        }
    }
    *P = Hk;
    Hk = NULL;
done:
    pz_mat_free(c, &Ak); pz_mat_free(c, &Gk); pz_mat_free(c, &Hk);
    pz_mat_free(c, &W); pz_mat_free(c, &Y1); pz_mat_free(c, &Y2);
    pz_mat_free(c, &T1); pz_mat_free(c, &RiBt); pz_mat_free(c, &Bt);
    return st;
}

/* ---- checks and the driver -------------------------------------------- */

typedef struct cand {
    pz_mat *P, *K;
    double residual, asym, min_eig, max_eig, rho;
    int ok;
    int refined;       /* 1: one Newton step was applied                 */
    char why[200];
} cand;

static void cand_free(pz_ctx *c, cand *x)
{
    pz_mat_free(c, &x->P);
    pz_mat_free(c, &x->K);
}

/* residual, symmetry, eigenvalues and (want_rho) closed-loop radius of
 * x->P; x->ok = 1 when it passes (stabilizing when the radius was
 * computed, PSD, residual <= maxres) */
static int cand_check(pz_ctx *c, const pz_mat *A, const pz_mat *B,
                      const pz_mat *Q, const pz_mat *R, double maxres,
                      int want_rho, cand *x)
{
    int n = A->n, st;
    double *w = NULL, pmax;
    pz_mat *Acl = NULL;
    x->ok = 0;
    if (!pz_mat_all_finite(x->P)) {
        snprintf(x->why, sizeof(x->why), "solution not finite");
        return PZ_OK;
    }
    x->asym = pz_mat_asymmetry(x->P);
    dsn_symmetrize(x->P);
    w = (double *)pz_malloc(c, (size_t)n + 1, sizeof(double));
    if (w == NULL) return PZ_ERR_NOMEM;
    if ((st = dsn_sym_eigvals(c, x->P, w)) != PZ_OK) goto done;
    x->min_eig = n > 0 ? w[0] : 0.0;
    x->max_eig = n > 0 ? w[n - 1] : 0.0;
    if ((st = dsn_dare_residual(c, A, B, Q, R, x->P, &x->residual)) != PZ_OK)
        goto done;
    if ((st = dsn_dare_gain(c, A, B, R, x->P, &x->K)) != PZ_OK) goto done;
    x->rho = -1.0;                   /* not computed (dgeev is the costly part) */
    if (want_rho) {
        if ((st = pz_mat_dup(c, A, &Acl)) != PZ_OK) goto done;
        if ((st = pz_mat_gemm(c, 0, 0, -1.0, B, x->K, 1.0, Acl)) != PZ_OK)
            goto done;
        if ((st = dsn_spectral_radius(c, Acl, &x->rho)) != PZ_OK) goto done;
    }
    pmax = fabs(x->max_eig) > fabs(x->min_eig) ? fabs(x->max_eig)
                                               : fabs(x->min_eig);
    if (!(x->rho < 1.0))
        snprintf(x->why, sizeof(x->why), "not stabilizing: spectral radius "
                 "of A - BK = %.17g", x->rho);
    else if (x->min_eig < -1e3 * DBL_EPSILON * n * pmax)
        snprintf(x->why, sizeof(x->why), "P is not positive semi-definite "
                 "(min eigenvalue %.3g, max %.3g)", x->min_eig, x->max_eig);
    else if (!(x->residual <= maxres))
        snprintf(x->why, sizeof(x->why), "relative residual %.3g > %.3g",
                 x->residual, maxres);
    else if (x->asym > 1e-2)
        snprintf(x->why, sizeof(x->why), "P not symmetric (%.3g)", x->asym);
    else
        x->ok = 1;
done:
    pz_free(c, w);
    pz_mat_free(c, &Acl);
    return st;
}

/* relative condition estimate of the DARE at P (see the file header) */
static int dare_cond(pz_ctx *c, const pz_mat *A0, const pz_mat *B0,
                     const pz_mat *Q0, const pz_mat *R, const pz_mat *P0,
                     const pz_mat *K0, double *cond, double *sep_inv,
                     double *err)
{
    pz_mat *Acl = NULL, *AclT = NULL, *Id = NULL, *S = NULL, *G = NULL,
           *Bt = NULL, *RiBt = NULL, *A = NULL, *B = NULL, *Q = NULL,
           *P = NULL, *K = NULL;
    double nA, nAcl, nP, nQ, nG, nS, *d = NULL;
    int st, i, j, n = A0->n;
    *cond = HUGE_VAL;
    *sep_inv = HUGE_VAL;
    *err = HUGE_VAL;
    /* state scaling x = D xs, D = diag(P_ii^-1/2), which gives the scaled
     * solution Ps = D P D a unit diagonal: the norm-wise estimate is then
     * not dominated by the units of the modal coordinates */
    d = (double *)pz_malloc(c, (size_t)n + 1, sizeof(double));
    if (d == NULL) { st = PZ_ERR_NOMEM; goto done; }
    for (i = 0; i < n; i++)
        d[i] = PZ_AT(P0, i, i) > 0.0 ? 1.0 / sqrt(PZ_AT(P0, i, i)) : 1.0;
    if ((st = pz_mat_dup(c, A0, &A)) != PZ_OK) goto done;
    if ((st = pz_mat_dup(c, B0, &B)) != PZ_OK) goto done;
    if ((st = pz_mat_dup(c, Q0, &Q)) != PZ_OK) goto done;
    if ((st = pz_mat_dup(c, P0, &P)) != PZ_OK) goto done;
    if ((st = pz_mat_dup(c, K0, &K)) != PZ_OK) goto done;
    for (j = 0; j < n; j++)
        for (i = 0; i < n; i++) {
            PZ_AT(A, i, j) *= d[j] / d[i];            /* D^-1 A D */
            PZ_AT(Q, i, j) *= d[i] * d[j];            /* D Q D    */
            PZ_AT(P, i, j) *= d[i] * d[j];            /* D P D    */
        }
    for (j = 0; j < B->n; j++)
        for (i = 0; i < n; i++) PZ_AT(B, i, j) /= d[i];  /* D^-1 B */
    for (j = 0; j < n; j++)
        for (i = 0; i < K->m; i++) PZ_AT(K, i, j) *= d[j]; /* K D */
    if ((st = pz_mat_dup(c, A, &Acl)) != PZ_OK) goto done;
    if ((st = pz_mat_gemm(c, 0, 0, -1.0, B, K, 1.0, Acl)) != PZ_OK) goto done;
    if ((st = pz_mat_transpose(c, Acl, &AclT)) != PZ_OK) goto done;
    if ((st = pz_mat_eye(c, A->n, &Id)) != PZ_OK) goto done;
    st = stein_doubling(c, AclT, Id, 1e-6, &S);   /* an estimate */
    if (st == PZ_ERR_NUMERIC) { st = PZ_OK; goto done; }   /* cond = inf */
    if (st != PZ_OK) goto done;
    if ((st = pz_mat_transpose(c, B, &Bt)) != PZ_OK) goto done;
    if ((st = dsn_solve(c, R, Bt, "R", &RiBt, NULL)) != PZ_OK) goto done;
    if ((st = pz_mat_mul(c, 0, 0, B, RiBt, &G)) != PZ_OK) goto done;
    if ((st = norm2(c, A, &nA)) != PZ_OK) goto done;
    if ((st = norm2(c, Acl, &nAcl)) != PZ_OK) goto done;
    if ((st = norm2(c, P, &nP)) != PZ_OK) goto done;
    if ((st = norm2(c, Q, &nQ)) != PZ_OK) goto done;
    if ((st = norm2(c, G, &nG)) != PZ_OK) goto done;
    if ((st = norm2(c, S, &nS)) != PZ_OK) goto done;
    *sep_inv = nS;
    if (nP > 0.0) {
        double rs, npf = pz_mat_norm_fro(P);
        *cond = nS * (nQ + 2.0 * nA * nAcl * nP + nAcl * nAcl * nP * nP * nG)
                / nP;
        /* a-posteriori error estimate of P (the size of one Newton step,
         * ||Omega^-1(Res)|| <= ||Omega^-1|| ||Res||), floored by the
         * rounding level of the residual itself (cond eps) */
        if ((st = dsn_dare_residual(c, A, B, Q, R, P, &rs)) != PZ_OK)
            goto done;
        *err = nS * rs * npf / nP;
        if (*cond * DBL_EPSILON > *err) *err = *cond * DBL_EPSILON;
    }
done:
    pz_mat_free(c, &Acl); pz_mat_free(c, &AclT); pz_mat_free(c, &Id);
    pz_mat_free(c, &S); pz_mat_free(c, &G); pz_mat_free(c, &Bt);
    pz_mat_free(c, &RiBt);
    pz_mat_free(c, &A); pz_mat_free(c, &B); pz_mat_free(c, &Q);
    pz_mat_free(c, &P); pz_mat_free(c, &K);
    pz_free(c, d);
    return st;
}

/* input checks: sizes, finiteness, Q symmetric PSD, R symmetric PD */
static int dare_check_inputs(pz_ctx *c, const pz_mat *A, const pz_mat *B,
                             const pz_mat *Q, const pz_mat *R,
                             const char *wq, const char *wr)
{
    int n = A->n, m = B->n, st = PZ_OK;
    double *w = NULL, qmax;
    if (A->m != n || B->m != n || Q->m != n || Q->n != n || R->m != m
        || R->n != m || m < 1)
        return PZ_ERROR(c, PZ_ERR_INPUT, "Riccati equation: sizes A %dx%d, "
                        "B %dx%d, %s %dx%d, %s %dx%d do not match", A->m, A->n,
                        B->m, B->n, wq, Q->m, Q->n, wr, R->m, R->n);
    if (!pz_mat_all_finite(A) || !pz_mat_all_finite(B))
        return PZ_ERROR(c, PZ_ERR_INPUT, "Riccati equation: the model has "
                        "non-finite entries");
    if (!pz_mat_all_finite(Q) || pz_mat_asymmetry(Q) > 1e-12)
        return PZ_ERROR(c, PZ_ERR_INPUT, "%s is not a finite symmetric "
                        "matrix", wq);
    if (!pz_mat_all_finite(R) || pz_mat_asymmetry(R) > 1e-12)
        return PZ_ERROR(c, PZ_ERR_INPUT, "%s is not a finite symmetric "
                        "matrix", wr);
    w = (double *)pz_malloc(c, (size_t)(n > m ? n : m) + 1, sizeof(double));
    if (w == NULL) return PZ_ERR_NOMEM;
    if ((st = dsn_sym_eigvals(c, R, w)) != PZ_OK) goto done;
    if (!(w[0] > 1e3 * DBL_EPSILON * fabs(w[m - 1])) || !(w[0] > 0.0)) {
        st = PZ_ERROR(c, PZ_ERR_INPUT, "%s is not positive definite (smallest"
                      " eigenvalue %.3g, largest %.3g)", wr, w[0], w[m - 1]);
        goto done;
    }
    if ((st = dsn_sym_eigvals(c, Q, w)) != PZ_OK) goto done;
    qmax = fabs(w[n - 1]) > fabs(w[0]) ? fabs(w[n - 1]) : fabs(w[0]);
    if (w[0] < -1e3 * DBL_EPSILON * n * qmax || !(qmax > 0.0)) {
        st = PZ_ERROR(c, PZ_ERR_INPUT, "%s is not positive semi-definite "
                      "(smallest eigenvalue %.3g, largest %.3g)", wq, w[0],
                      w[n - 1]);
        goto done;
    }
done:
    pz_free(c, w);
    return st;
}

/* One Newton (Kleinman-Hewer) step on a checked solution whose residual
 * is above 1e-12: with Acl = A - B K(P), the correction X solves the Stein
 * equation X - Acl' X Acl = Res(P) (Stein doubling), P1 = P + X.  P1 is
 * checked like any solution and replaces P only when it passes with a
 * smaller residual; otherwise P is kept.  The badly scaled modal designs
 * (funnel, cond(P) ~ 4e12) come out of QZ with residuals of 1e-11..1e-10,
 * and one step brings them to the rounding level. */
static int newton_refine(pz_ctx *c, const pz_mat *A, const pz_mat *B,
                         const pz_mat *Q, const pz_mat *R,
                         const dsn_dare_opts *o, int want_rho, cand *x)
{
    pz_mat *Acl = NULL, *AclT = NULL, *Res = NULL, *X = NULL;
    cand y;
    double rel;
    int st;
    memset(&y, 0, sizeof(y));
    if ((st = pz_mat_dup(c, A, &Acl)) != PZ_OK) goto done;
    if ((st = pz_mat_gemm(c, 0, 0, -1.0, B, x->K, 1.0, Acl)) != PZ_OK)
        goto done;
    if ((st = pz_mat_transpose(c, Acl, &AclT)) != PZ_OK) goto done;
    if ((st = residual_mat(c, A, B, Q, R, x->P, &rel, &Res)) != PZ_OK)
        goto done;
    st = stein_doubling(c, AclT, Res, 1e-8, &X);
    if (st == PZ_ERR_NUMERIC) { st = PZ_OK; goto done; }  /* keep P */
    if (st != PZ_OK) goto done;
    if ((st = pz_mat_dup(c, x->P, &y.P)) != PZ_OK) goto done;
    if ((st = pz_mat_axpy(c, 1.0, X, y.P)) != PZ_OK) goto done;
    dsn_symmetrize(y.P);
    if ((st = cand_check(c, A, B, Q, R, o->max_residual, want_rho, &y))
        != PZ_OK)
        goto done;
    if (y.ok && y.residual < x->residual) {
        y.refined = 1;
        y.asym = x->asym;       /* the solver's own asymmetry */
        cand_free(c, x);
        *x = y;
        memset(&y, 0, sizeof(y));
    }
done:
    cand_free(c, &y);
    pz_mat_free(c, &Acl);
    pz_mat_free(c, &AclT);
    pz_mat_free(c, &Res);
    pz_mat_free(c, &X);
    return st;
}

/* The gain change of one Newton step, ||K(P + X) - K(P)||_F / ||K||_F,
 * with X - Acl' X Acl = Res(P), Acl = A - B K: an a-posteriori estimate of
 * the error of K (first order in the error of P) that, unlike the
 * norm-wise bound ||Omega^-1|| ||Res||, follows the actual residual.  X is
 * computed in the eigenbasis of Acl (dgeev): Acl = V L V^-1 gives
 * X = V^-T Y V^-1, Y_ij = (V' Res V)_ij / (1 - l_i l_j), O(n^3) in a few
 * complex products -- several times cheaper than the SDA cross-check at
 * n = 200.  *est = -1 (not available) when V is too ill-conditioned
 * (rcond < 1e-10, e.g. the companion designs) or the eigenproblem fails;
 * the caller then keeps the bound. */
static int newton_gain_estimate(pz_ctx *c, const pz_mat *A, const pz_mat *B,
                                const pz_mat *Q, const pz_mat *R,
                                const pz_mat *P, const pz_mat *K, double *est)
{
    int n = A->n, st = PZ_OK, i, j;
    size_t nn = (size_t)n * (size_t)n;
    double *a = NULL, *wr = NULL, *wi = NULL, *vr = NULL, rel, vn, rc = 0.0;
    double complex *V = NULL, *W = NULL, *T = NULL, *M = NULL, *lam = NULL;
    double complex one = 1.0, zero = 0.0;
    lapack_int *ipiv = NULL, info;
    pz_mat *Res = NULL, *P1 = NULL, *K1 = NULL, *D = NULL;
    *est = -1.0;
    a = (double *)pz_malloc(c, 3 * nn + 2 * (size_t)n + 1, sizeof(double));
    V = (double complex *)pz_malloc(c, 4 * nn + (size_t)n + 1,
                                    sizeof(double complex));
    ipiv = (lapack_int *)pz_malloc(c, (size_t)n + 1, sizeof(lapack_int));
    if (a == NULL || V == NULL || ipiv == NULL) { st = PZ_ERR_NOMEM; goto done; }
    vr = a + nn;
    wr = vr + nn;
    wi = wr + n;
    W = V + nn;
    T = W + nn;
    M = T + nn;
    lam = M + nn;
    /* Acl = A - B K */
    memcpy(a, A->x, nn * sizeof(double));
    cblas_dgemm(CblasColMajor, CblasNoTrans, CblasNoTrans, n, n, B->n, -1.0,
                B->x, n, K->x, K->m, 1.0, a, n);
    info = LAPACKE_dgeev(LAPACK_COL_MAJOR, 'N', 'V', n, a, n, wr, wi, NULL, 1,
                         vr, n);
    if (info != 0) goto done;
    for (j = 0; j < n; j++) {
        if (wi[j] == 0.0 || j == n - 1) {
            lam[j] = wr[j];
            for (i = 0; i < n; i++) V[i + (size_t)j * n] = vr[i + (size_t)j * n];
        } else {
            lam[j] = wr[j] + wi[j] * _Complex_I;
            lam[j + 1] = wr[j] - wi[j] * _Complex_I;
            for (i = 0; i < n; i++) {
                double re = vr[i + (size_t)j * n], im = vr[i + (size_t)(j + 1) * n];
                V[i + (size_t)j * n] = re + im * _Complex_I;
                V[i + (size_t)(j + 1) * n] = re - im * _Complex_I;
            }
            j++;
        }
    }
    /* W = V^-1, with its condition checked */
    memcpy(W, V, nn * sizeof(double complex));
    vn = LAPACKE_zlange(LAPACK_COL_MAJOR, '1', n, n, W, n);
    info = LAPACKE_zgetrf(LAPACK_COL_MAJOR, n, n, W, n, ipiv);
    if (info != 0) goto done;
    info = LAPACKE_zgecon(LAPACK_COL_MAJOR, '1', n, W, n, vn, &rc);
    if (info != 0 || !(rc >= 1e-10)) goto done;
    info = LAPACKE_zgetri(LAPACK_COL_MAJOR, n, W, n, ipiv);
    if (info != 0) goto done;
    /* M = V^T Res V */
    if ((st = residual_mat(c, A, B, Q, R, P, &rel, &Res)) != PZ_OK) goto done;
    for (i = 0; i < (int)nn; i++) M[i] = Res->x[i];
    cblas_zgemm(CblasColMajor, CblasNoTrans, CblasNoTrans, n, n, n, &one, M,
                n, V, n, &zero, T, n);
    cblas_zgemm(CblasColMajor, CblasTrans, CblasNoTrans, n, n, n, &one, V, n,
                T, n, &zero, M, n);
    /* Y_ij = M_ij / (1 - l_i l_j) */
    for (j = 0; j < n; j++)
        for (i = 0; i < n; i++) {
            double complex den = 1.0 - lam[i] * lam[j];
            if (!(cabs(den) > 0.0)) goto done;
            M[i + (size_t)j * n] /= den;
        }
    /* X = W^T Y W */
    cblas_zgemm(CblasColMajor, CblasNoTrans, CblasNoTrans, n, n, n, &one, M,
                n, W, n, &zero, T, n);
    cblas_zgemm(CblasColMajor, CblasTrans, CblasNoTrans, n, n, n, &one, W, n,
                T, n, &zero, M, n);
    if ((st = pz_mat_dup(c, P, &P1)) != PZ_OK) goto done;
    for (i = 0; i < (int)nn; i++) P1->x[i] += creal(M[i]);
    dsn_symmetrize(P1);
    if ((st = dsn_dare_gain(c, A, B, R, P1, &K1)) != PZ_OK) {
        if (st == PZ_ERR_NUMERIC) { pz_ctx_clear(c); st = PZ_OK; }
        goto done;
    }
    if ((st = dsn_mat_add(c, K1, -1.0, K, &D)) != PZ_OK) goto done;
    *est = pz_mat_norm_fro(D) / pz_mat_norm_fro(K);
    if (!isfinite(*est)) *est = -1.0;
done:
    pz_free(c, a);
    pz_free(c, V);
    pz_free(c, ipiv);
    pz_mat_free(c, &Res);
    pz_mat_free(c, &P1);
    pz_mat_free(c, &K1);
    pz_mat_free(c, &D);
    return st;
}

/* run one solver into x (solution and checks); PZ_OK unless memory or an
 * internal error (a solver failure is x->ok = 0 with x->why) */
static int run_solver(pz_ctx *c, const pz_mat *A, const pz_mat *B,
                      const pz_mat *Q, const pz_mat *R, const dsn_dare_opts *o,
                      dsn_dare_method m, int want_rho, cand *x, int *iters)
{
    int st;
    *iters = 0;
    if (m == DSN_DARE_QZ)
        st = qz_solve(c, A, B, Q, R, o->balance, &x->P, x->why,
                      sizeof(x->why));
    else
        st = sda_solve(c, A, B, Q, R, o->sda_maxit, &x->P, iters, x->why,
                       sizeof(x->why));
    if (st == PZ_ERR_NOMEM || st == PZ_ERR_INTERNAL) return st;
    if (x->P == NULL) return PZ_OK;
    if ((st = cand_check(c, A, B, Q, R, o->max_residual, want_rho, x))
        != PZ_OK)
        return st;
    if (x->ok && x->residual > 1e-12) return newton_refine(c, A, B, Q, R, o,
                                                           want_rho, x);
    return PZ_OK;
}

int dsn_dare_solve(pz_ctx *c, const pz_mat *A, const pz_mat *B,
                   const pz_mat *Q, const pz_mat *R, const dsn_dare_opts *oin,
                   pz_mat **P, pz_mat **K, dsn_dare_info *info)
{
    dsn_dare_opts o;
    dsn_dare_info inf;
    cand cq, cs;
    cand *best = NULL, *other = NULL;
    int st = PZ_OK, run_qz = 0, run_sda = 0, iters = 0;
    const char *what;
    double digits;
    memset(&cq, 0, sizeof(cq));
    memset(&cs, 0, sizeof(cs));
    memset(&inf, 0, sizeof(inf));
    *P = NULL;
    if (K != NULL) *K = NULL;
    if (oin != NULL) o = *oin; else dsn_dare_opts_init(&o);
    if (o.sda_maxit <= 0) o.sda_maxit = 60;
    if (o.warn_digits <= 0.0) o.warn_digits = 8.0;
    if (o.max_residual <= 0.0) o.max_residual = 1e-3;
    what = o.what != NULL ? o.what : "DARE";
    if ((st = dare_check_inputs(c, A, B, Q, R,
                                o.what_Q ? o.what_Q : "Q",
                                o.what_R ? o.what_R : "R")) != PZ_OK)
        return st;
    inf.qz_residual = inf.sda_residual = -1.0;
    inf.crosscheck_diff = -1.0;
    inf.error_estimate = -1.0;
    /* the preferred solver, with all its checks and the condition
     * estimate; the other one cross-checks (o.crosscheck 2: always; 1,
     * the default: when the preferred one fails a check, when its
     * a-posteriori error estimate gives fewer than warn_digits digits, or
     * when its residual is above 1e-12; 0: only as the fallback) */
    {
        cand *pref = o.method == DSN_DARE_QZ ? &cq : &cs;
        cand *alt = o.method == DSN_DARE_QZ ? &cs : &cq;
        int need_alt;
        double pcond = HUGE_VAL, psep = HUGE_VAL, perr = HUGE_VAL;
        if ((st = run_solver(c, A, B, Q, R, &o, o.method, 1, pref, &iters))
            != PZ_OK)
            goto done;
        if (o.method == DSN_DARE_QZ) run_qz = 1; else run_sda = 1;
        if (o.method == DSN_DARE_SDA) inf.sda_iterations = iters;
        if (pref->ok
            && (st = dare_cond(c, A, B, Q, R, pref->P, pref->K, &pcond, &psep,
                               &perr)) != PZ_OK)
            goto done;
        /* when the norm-wise bound cannot certify warn_digits, the gain
         * change of one Newton step is the sharper estimate */
        if (pref->ok && o.crosscheck == 1 && perr > pow(10.0, -o.warn_digits)) {
            double ng;
            if ((st = newton_gain_estimate(c, A, B, Q, R, pref->P, pref->K,
                                           &ng)) != PZ_OK)
                goto done;
            if (ng >= 0.0) {
                perr = ng > DBL_EPSILON ? ng : DBL_EPSILON;
                inf.newton_estimate = 1;
            }
        }
        need_alt = o.crosscheck >= 2 || !pref->ok
                   || (o.crosscheck == 1
                       && (perr > pow(10.0, -o.warn_digits)
                           || pref->residual > 1e-12));
        if (need_alt) {
            dsn_dare_method am = o.method == DSN_DARE_QZ ? DSN_DARE_SDA
                                                         : DSN_DARE_QZ;
            if ((st = run_solver(c, A, B, Q, R, &o, am, 0, alt, &iters))
                != PZ_OK)
                goto done;
            if (am == DSN_DARE_QZ) run_qz = 1; else run_sda = 1;
            if (am == DSN_DARE_SDA) inf.sda_iterations = iters;
        }
        /* choose: the preferred solver's checked solution, unless it
         * failed or the other one's residual is more than ten times
         * smaller (and the preferred one's above 1e-13); the other one's
         * closed-loop radius is computed only when it is taken */
        {
            int take_alt = need_alt && alt->ok
                           && (!pref->ok
                               || (alt->residual * 10.0 < pref->residual
                                   && pref->residual > 1e-13));
            if (take_alt && alt->rho < 0.0) {
                pz_mat *Acl = NULL;
                if ((st = pz_mat_dup(c, A, &Acl)) != PZ_OK) goto done;
                st = pz_mat_gemm(c, 0, 0, -1.0, B, alt->K, 1.0, Acl);
                if (st == PZ_OK) st = dsn_spectral_radius(c, Acl, &alt->rho);
                pz_mat_free(c, &Acl);
                if (st != PZ_OK) goto done;
                if (!(alt->rho < 1.0)) {
                    alt->ok = 0;
                    take_alt = 0;
                    snprintf(alt->why, sizeof(alt->why), "not stabilizing: "
                             "spectral radius of A - BK = %.17g", alt->rho);
                }
            }
            if (take_alt) {
                best = alt; other = pref;
                inf.fallback = pref->ok ? 2 : 1;
                inf.newton_estimate = 0;   /* recomputed for alt below */
            } else if (pref->ok) {
                best = pref; other = alt;
                inf.cond = pcond;
                inf.sep_inv = psep;
                inf.error_estimate = perr;
            }
        }
    }
    if (run_qz) {
        inf.qz_residual = cq.P != NULL ? cq.residual : HUGE_VAL;
        snprintf(inf.qz_failure, sizeof(inf.qz_failure), "%s",
                 cq.ok ? "" : cq.why);
    }
    if (run_sda) {
        inf.sda_residual = cs.P != NULL ? cs.residual : HUGE_VAL;
        snprintf(inf.sda_failure, sizeof(inf.sda_failure), "%s",
                 cs.ok ? "" : cs.why);
    }
    if (best == NULL) {
        st = PZ_ERROR(c, PZ_ERR_NUMERIC, "%s: no stabilizing solution (QZ: "
                      "%s; SDA: %s)", what,
                      run_qz ? cq.why : "not run",
                      run_sda ? cs.why : "not run");
        goto done;
    }
    inf.method = best == &cq ? DSN_DARE_QZ : DSN_DARE_SDA;
    inf.newton_steps = best->refined;
    inf.residual = best->residual;
    inf.asymmetry = best->asym;
    inf.min_eig = best->min_eig;
    inf.max_eig = best->max_eig;
    inf.cond_P = best->min_eig > 0.0 ? best->max_eig / best->min_eig
                                     : HUGE_VAL;
    inf.spectral_radius = best->rho;
    if (other->K != NULL && pz_mat_all_finite(other->K)) {
        pz_mat *D = NULL;
        if ((st = dsn_mat_add(c, best->K, -1.0, other->K, &D)) != PZ_OK)
            goto done;
        inf.crosscheck_diff = pz_mat_norm_fro(D) / pz_mat_norm_fro(best->K);
        pz_mat_free(c, &D);
    }
    if (inf.error_estimate < 0.0
        && (st = dare_cond(c, A, B, Q, R, best->P, best->K, &inf.cond,
                           &inf.sep_inv, &inf.error_estimate)) != PZ_OK)
        goto done;
    /* digits of K: with the cross-check, the two independent solvers'
     * disagreement (and the residual); without it, the a-posteriori error
     * estimate (which includes the rounding floor cond eps) */
    {
        double err = inf.residual;
        if (inf.crosscheck_diff >= 0.0) {
            if (inf.crosscheck_diff > err) err = inf.crosscheck_diff;
        } else if (inf.error_estimate > err) {
            err = inf.error_estimate;
        }
        if (err < DBL_EPSILON) err = DBL_EPSILON;
        digits = err > 0.0 ? -log10(err) : 16.0;
        if (digits > 16.0) digits = 16.0;
        if (digits < 0.0) digits = 0.0;
        inf.digits = digits;
    }
    *P = best->P;
    best->P = NULL;
    if (K != NULL) { *K = best->K; best->K = NULL; }
    if (inf.fallback == 1)
        st = PZ_WARN(c, "%s: solved by %s (%s %s)", what,
                     inf.method == DSN_DARE_QZ ? "QZ" : "SDA",
                     inf.method == DSN_DARE_QZ ? "SDA" : "QZ",
                     other->ok ? "had a residual more than 10x larger"
                               : other->why);
    if (inf.digits < o.warn_digits)
        st = PZ_WARN(c, "%s is ill-conditioned: the gain has about %.0f "
                     "correct significant digits (condition estimate %.3g, "
                     "relative residual %.3g, QZ/SDA gain difference %.3g, "
                     "cond(P) %.3g)", what, floor(inf.digits), inf.cond,
                     inf.residual, inf.crosscheck_diff, inf.cond_P);
    else if (inf.residual > 1e-10)
        st = PZ_WARN(c, "%s: relative residual %.3g > 1e-10", what,
                     inf.residual);
done:
    if (info != NULL) *info = inf;
    cand_free(c, &cq);
    cand_free(c, &cs);
    return st;
}
