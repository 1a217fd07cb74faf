/* block.c: block shift-invert Lanczos with thick restarts for
 * K phi = lambda M phi, on the same CHOLMOD factor and the same
 * standard-form operator as the single-vector path (lanczos.cpp):
 *     C y = theta y,   C = L^{-1} P M P' L^{-T},   theta = 1/(lambda - sigma),
 *     phi = P' L^{-T} y,
 * with K - sigma M = P' L L' P.  C is symmetric in the Euclidean inner
 * product, so the basis is orthonormal in the plain sense and all of its
 * algebra is BLAS 3.
 *
 * Why a block method: one application of C to p vectors costs one forward
 * and one backward solve with p right-hand sides and one pass over M.
 * CHOLMOD's supernodal solve with p right-hand sides is a sequence of
 * dense triangular solves and products on p columns (BLAS 3) instead of p
 * memory-bound BLAS 2 sweeps over L: measured on the funnel refined to
 * 3.6e5 DOF (nnz(L) 8.4e7), 0.157 s for one vector, 0.042 s per vector
 * with p = 8 and 0.029 s per vector with p = 16 (bench/reduce/results.md).
 * The block Krylov space needs somewhat more vectors than single-vector
 * Lanczos for the same pairs, so the gain is in the solves' cost per
 * vector, and grows with the number of modes.
 *
 * Method (block Krylov-Schur form; Zhou and Saad, "Block Krylov-Schur
 * method for large symmetric eigenvalue problems", Numer. Algorithms 47,
 * 2008, and Stewart's Krylov-Schur restart, SIAM J. Matrix Anal. Appl. 23,
 * 2002):
 *   - V = [V_1 .. V_j] (n x m, m = j p, orthonormal), H = V' C V (m x m,
 *     dense: block tridiagonal, or an arrow after a restart), and
 *     C V = V H + W R E_j' with W orthonormal (n x p) orthogonal to V;
 *   - a step: W = C V_j; two passes of block classical Gram-Schmidt against
 *     all of V (full reorthogonalization, two dgemm each); W = Q R
 *     (Cholesky QR twice, Householder QR for a nearly dependent W); a
 *     column whose R diagonal falls below the rounding level of C has found an invariant subspace and is replaced by a random
 *     vector orthogonal to V (its R row is zero);
 *   - the Ritz pairs of H (dsyevd); pair i has residual
 *     ||C y_i - theta_i y_i|| = ||R s_i(last p rows)||, and is converged
 *     when that is below tol |theta_i| (Spectra's test);
 *   - when the basis is full: keep the l = nev + p (at most m - p) Ritz
 *     vectors of the largest theta (V <- V S(:, 1:l), in place, a few
 *     thousand rows at a time), H <- [diag(theta) b'; b ..] with the
 *     coupling b = R S(last p rows, 1:l), and go on from W;
 *   - deflated vectors (Q, n x q, orthonormal) are kept out: the start
 *     block and every W are projected, so the method works on
 *     (I - Q Q') C (I - Q Q') as lanczos.cpp does.
 * Workspace (counted in the memory budget by modes.c): V (n x (mmax + p)),
 * three n x p blocks, H and its eigenvectors ((mmax + p)^2 each).
 * Determinism: the start block and the replacement vectors come from a
 * fixed-seed generator; with the same BLAS and thread count the results
 * are the same run after run.
 */
#include <float.h>
#include <math.h>
#include <string.h>
#include <time.h>

#include <cblas.h>
#include <lapacke.h>

#include "rd_internal.h"
#include "reduce/modes.h"


static double rd_block_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

typedef struct rd_block_ws {
    rd_factor *F;
    const pz_sparse *M;
    const int64_t *perm;
    const double *Q;            /* deflated vectors, n x nq, or NULL       */
    int nq;
    int n, p;
    double *t1, *t2;            /* n x p each                              */
    double *hq;                 /* nq x p                                  */
    double t_solve, t_m, t_gs;
    long nops;
    unsigned long long seed;
} rd_block_ws;

/* uniform in [-0.5, 0.5): a 64-bit linear congruential generator (Knuth's
 * MMIX constants), the top 53 bits */
static double rd_block_rand(rd_block_ws *w)
{
    w->seed = w->seed * 6364136223846793005ULL + 1442695040888963407ULL;
    return (double)(w->seed >> 11) / 9007199254740992.0 - 0.5;
}

/* B = A' for A m x k column-major (B k x m column-major), by tiles of 64
 * rows of A so that both sides stay in cache */
static void rd_block_transpose(const double *A, int m, int k, double *B)
{
    const size_t sm = (size_t)m, sk = (size_t)k;
    for (int i0 = 0; i0 < m; i0 += 64) {
        const int i1 = m - i0 < 64 ? m : i0 + 64;
        for (int j = 0; j < k; j++)
            for (int i = i0; i < i1; i++)
                B[(size_t)i * sk + (size_t)j] = A[(size_t)j * sm + (size_t)i];
    }
}

/* X <- (I - Q Q') X for p columns (twice: one pass loses orthogonality
 * when X is nearly in span Q) */
static void rd_block_project(rd_block_ws *w, double *X, int p)
{
    if (w->nq == 0) return;
    for (int pass = 0; pass < 2; pass++) {
        cblas_dgemm(CblasColMajor, CblasTrans, CblasNoTrans, w->nq, p, w->n,
                    1.0, w->Q, w->n, X, w->n, 0.0, w->hq, w->nq);
        cblas_dgemm(CblasColMajor, CblasNoTrans, CblasNoTrans, w->n, p, w->nq,
                    -1.0, w->Q, w->n, w->hq, w->nq, 1.0, X, w->n);
    }
}

/* Y = C X for p columns (n x p, column-major; X and Y distinct).  The
 * product with M is one pass over M's stored lower triangle for all p
 * columns: the block is transposed to row-major with P' folded in, each
 * entry M(i, j) adds M(i, j) x_j to y_i and M(i, j) x_i to y_j, and the
 * result goes back through P.  Where supersolve.c's kernels serve p
 * (rd_factor_rm_served), the block stays row-major from the first solve
 * to the second: one transpose in, one out, the permutations by rows. */
static int rd_block_apply(rd_block_ws *w, const double *X, double *Y, int p)
{
    const int n = w->n;
    const int64_t *perm = w->perm;
    const pz_sparse *M = w->M;
    const size_t sp = (size_t)p, sn = (size_t)n;
    double *zr = w->t2, *yr = Y, t = rd_block_now();
    int st;
    if (rd_factor_rm_served(w->F, p)) {
        double *W = w->t1;
        rd_block_transpose(X, n, p, W);                       /* W = X'  */
        w->t_m += rd_block_now() - t;
        t = rd_block_now();
        st = rd_factor_solve_rm(w->F, RD_SOLVE_LT, W, p);  /* L^{-T} X  */
        w->t_solve += rd_block_now() - t;
        if (st != PZ_OK) return st;
        t = rd_block_now();
        for (int k = 0; k < n; k++)                           /* P' W    */
            memcpy(zr + (size_t)(perm != NULL ? perm[k] : k) * sp,
                   W + (size_t)k * sp, sp * sizeof *zr);
        rd_sparse_mm_rm(M, p, zr, yr);
        for (int k = 0; k < n; k++)                           /* P M P'W */
            memcpy(W + (size_t)k * sp,
                   yr + (size_t)(perm != NULL ? perm[k] : k) * sp,
                   sp * sizeof *W);
        w->t_m += rd_block_now() - t;
        t = rd_block_now();
        st = rd_factor_solve_rm(w->F, RD_SOLVE_L, W, p);
        w->t_solve += rd_block_now() - t;
        if (st != PZ_OK) return st;
        t = rd_block_now();
        rd_block_transpose(W, p, n, Y);                       /* Y = W'  */
        w->t_m += rd_block_now() - t;
    } else {
        st = rd_factor_solve_sys(w->F, RD_SOLVE_LT, X, w->t1, p);
        w->t_solve += rd_block_now() - t;
        if (st != PZ_OK) return st;
        t = rd_block_now();
        for (int k = 0; k < n; k++) {                 /* zr = (P' t1)'      */
            double *z = zr + (size_t)(perm != NULL ? perm[k] : k) * sp;
            for (int c = 0; c < p; c++) z[c] = w->t1[(size_t)c * sn + (size_t)k];
        }
        rd_sparse_mm_rm(M, p, zr, yr);                /* yr = (M z)'        */
        for (int k = 0; k < n; k++) {                 /* t1 = P (M z)       */
            const double *y = yr + (size_t)(perm != NULL ? perm[k] : k) * sp;
            for (int c = 0; c < p; c++) w->t1[(size_t)c * sn + (size_t)k] = y[c];
        }
        w->t_m += rd_block_now() - t;
        t = rd_block_now();
        st = rd_factor_solve_sys(w->F, RD_SOLVE_L, w->t1, Y, p);
        w->t_solve += rd_block_now() - t;
        if (st != PZ_OK) return st;
    }
    w->nops += p;
    rd_block_project(w, Y, p);
    return PZ_OK;
}

/* X (n x p) <- its part orthogonal to V (n x m) by classical Gram-Schmidt,
 * a second pass when the first cancelled much of a column (Kahan's "twice
 * is enough" test, per block: a column whose norm fell below 1/sqrt(2) of
 * what it was; Giraud, Langou, Rozloznik, Comput. Math. Appl. 50, 2005);
 * h (m x p) += the coefficients.
 * local > 0: first a pass against the last 'local' columns of V only.  In
 * Lanczos the new block's large components lie along the last two blocks
 * (the three-term recurrence), so that pass does the cancelling and the
 * full pass after it cancels little: on the 1e5-DOF funnel (50 pairs) the
 * second full pass, one more sweep over all of V, ran for 25 of 26 blocks
 * without it, and with it for 1 (the block after the thick restart, which
 * has components along all the kept Ritz vectors).  The test of the full
 * pass is the same. */
static void rd_block_cgs2(int n, int m, int p, const double *V, double *X,
                          double *h, double *hw, int local)
{
    double before[RD_BLOCK_MAX];
    if (m == 0) return;
    if (local > 0 && local < m) {
        const double *Vl = V + (size_t)(m - local) * (size_t)n;
        cblas_dgemm(CblasColMajor, CblasTrans, CblasNoTrans, local, p, n, 1.0,
                    Vl, n, X, n, 0.0, hw, local);
        cblas_dgemm(CblasColMajor, CblasNoTrans, CblasNoTrans, n, p, local,
                    -1.0, Vl, n, hw, local, 1.0, X, n);
        if (h != NULL)
            for (int j = 0; j < p; j++)
                for (int i = 0; i < local; i++)
                    h[(size_t)(m - local + i) + (size_t)j * (size_t)m] +=
                        hw[(size_t)i + (size_t)j * (size_t)local];
    }
    for (int j = 0; j < p; j++)
        before[j] = cblas_dnrm2(n, X + (size_t)j * (size_t)n, 1);
    for (int pass = 0; pass < 2; pass++) {
        int again = 0;
        cblas_dgemm(CblasColMajor, CblasTrans, CblasNoTrans, m, p, n, 1.0, V,
                    n, X, n, 0.0, hw, m);
        cblas_dgemm(CblasColMajor, CblasNoTrans, CblasNoTrans, n, p, m, -1.0,
                    V, n, hw, m, 1.0, X, n);
        if (h != NULL)
            for (size_t q = 0; q < (size_t)m * (size_t)p; q++) h[q] += hw[q];
        if (pass == 1) break;
        for (int j = 0; j < p && !again; j++)
            again = cblas_dnrm2(n, X + (size_t)j * (size_t)n, 1) <
                    M_SQRT1_2 * before[j];
        if (!again) break;
    }
}

/* X = Q R by Cholesky QR twice (CholQR2: Yamamoto, Nakatsukasa,
 * Yanagisawa and Fukaya, ETNA 44, 2015): G = X' X = R1' R1, X <- X R1^{-1},
 * once more, R = R2 R1.  Two passes over X with BLAS 3 (dsyrk, dtrsm)
 * against Householder's column sweeps (dgeqrf + dorgqr: 0.03-0.05 s
 * against 0.016-0.03 s for n = 4.1e5, p = 8, measured); orthogonal to
 * rounding when cond(X) is below about eps^{-1/2}.  Returns 0 with X and
 * R set; 1, X untouched, when the first Cholesky fails, its condition
 * estimate (dtrcon) exceeds 1e6 or a diagonal is at most small (a nearly
 * dependent block: the caller takes Householder's path, which refills);
 * -1 if the second Cholesky fails (after a first pass of condition
 * below 1e6 it cannot, to rounding). */
static int rd_block_cholqr2(int n, int p, double *X, double *R, double small)
{
    double G[RD_BLOCK_MAX * RD_BLOCK_MAX], R1[RD_BLOCK_MAX * RD_BLOCK_MAX];
    double rcond = 0.0;
    cblas_dsyrk(CblasColMajor, CblasUpper, CblasTrans, p, n, 1.0, X, n, 0.0,
                R1, p);
    if (LAPACKE_dpotrf(LAPACK_COL_MAJOR, 'U', p, R1, p) != 0) return 1;
    if (LAPACKE_dtrcon(LAPACK_COL_MAJOR, '1', 'U', 'N', p, R1, p, &rcond) != 0
        || !(rcond > 1e-6))
        return 1;
    for (int j = 0; j < p; j++)
        if (!(fabs(R1[j + (size_t)j * (size_t)p]) > small)) return 1;
    cblas_dtrsm(CblasColMajor, CblasRight, CblasUpper, CblasNoTrans,
                CblasNonUnit, n, p, 1.0, R1, p, X, n);
    cblas_dsyrk(CblasColMajor, CblasUpper, CblasTrans, p, n, 1.0, X, n, 0.0,
                G, p);
    if (LAPACKE_dpotrf(LAPACK_COL_MAJOR, 'U', p, G, p) != 0) return -1;
    cblas_dtrsm(CblasColMajor, CblasRight, CblasUpper, CblasNoTrans,
                CblasNonUnit, n, p, 1.0, G, p, X, n);
    for (int j = 0; j < p; j++)             /* R = R2 R1, upper triangular */
        for (int i = 0; i < p; i++) {
            double a = 0.0;
            for (int q = i; q <= j; q++)
                a += G[i + (size_t)q * (size_t)p] * R1[q + (size_t)j * (size_t)p];
            R[i + (size_t)j * (size_t)p] = a;
        }
    return 0;
}

/* X = Q R (n x p, X overwritten by Q, R p x p upper triangular), with the
 * columns of Q orthogonal to V (n x m) too.  A column with |R_ii| <=
 * small (it lay in span(V, previous columns)) is replaced by a random
 * vector orthogonal to V and the other columns; its R row is set to 0. */
static int rd_block_qr(pz_ctx *c, rd_block_ws *w, int m, const double *V,
                       double *X, double *R, double small, double *tau,
                       double *hw)
{
    const int n = w->n, p = w->p;
    lapack_int info;
    int cq = rd_block_cholqr2(n, p, X, R, small);
    if (cq == 0) return PZ_OK;
    if (cq < 0)
        return PZ_ERROR(c, PZ_ERR_NUMERIC, "block Lanczos: the second pass"
                        " of Cholesky QR failed (a %d-column block)", p);
    info = LAPACKE_dgeqrf(LAPACK_COL_MAJOR, n, p, X, n, tau);
    if (info != 0)
        return PZ_ERROR(c, PZ_ERR_INTERNAL, "block Lanczos: dgeqrf info %d",
                        (int)info);
    memset(R, 0, (size_t)p * (size_t)p * sizeof *R);
    for (int j = 0; j < p; j++)
        for (int i = 0; i <= j; i++)
            R[i + (size_t)j * (size_t)p] = X[i + (size_t)j * (size_t)n];
    info = LAPACKE_dorgqr(LAPACK_COL_MAJOR, n, p, p, X, n, tau);
    if (info != 0)
        return PZ_ERROR(c, PZ_ERR_INTERNAL, "block Lanczos: dorgqr info %d",
                        (int)info);
    for (int j = 0; j < p; j++) {
        double *x = X + (size_t)j * (size_t)n, nrm = 0.0;
        if (fabs(R[j + (size_t)j * (size_t)p]) > small) continue;
        for (int i = 0; i < p; i++) R[j + (size_t)i * (size_t)p] = 0.0;
        for (int tries = 0; tries < 3; tries++) {
            for (int k = 0; k < n; k++) x[k] = rd_block_rand(w);
            rd_block_project(w, x, 1);
            rd_block_cgs2(n, m, 1, V, x, NULL, hw, 0);
            /* against the other columns of the block (all orthonormal but
             * this one) */
            for (int pass = 0; pass < 2; pass++)
                for (int i = 0; i < p; i++) {
                    const double *xi = X + (size_t)i * (size_t)n;
                    double d;
                    if (i == j) continue;
                    d = cblas_ddot(n, xi, 1, x, 1);
                    cblas_daxpy(n, -d, xi, 1, x, 1);
                }
            nrm = cblas_dnrm2(n, x, 1);
            if (nrm > 1e-3) break;
        }
        if (!(nrm > 1e-3))
            return PZ_ERROR(c, PZ_ERR_NUMERIC, "block Lanczos: no direction"
                            " left orthogonal to the %d-vector basis (n = %d)",
                            m, n);
        cblas_dscal(n, 1.0 / nrm, x, 1);
    }
    return PZ_OK;
}

/* b = R s(last p rows) for Ritz vector q (R p x p upper triangular, S
 * m x m): the coupling of y_q = V s_q to the residual block W, C y_q =
 * theta_q y_q + W b (its norm the pair's residual) */
static void rd_block_coupling(int p, int m, const double *R, const double *S,
                              int q, double *b)
{
    for (int i = 0; i < p; i++) {
        double a = 0.0;
        for (int j = i; j < p; j++)
            a += R[i + (size_t)j * (size_t)p] *
                 S[(m - p + j) + (size_t)q * (size_t)m];
        b[i] = a;
    }
}

/* in place, by rows (rd_internal.h) */
void rd_block_rotate(int n, int m, int l, double *V, const double *S,
                     double *chunk)
{
    for (int r0 = 0; r0 < n; r0 += RD_BLOCK_ROWS) {
        int nr = n - r0 < RD_BLOCK_ROWS ? n - r0 : RD_BLOCK_ROWS;
        cblas_dgemm(CblasColMajor, CblasNoTrans, CblasNoTrans, nr, l, m, 1.0,
                    V + r0, n, S, m, 0.0, chunk, nr);
        for (int j = 0; j < l; j++)
            memcpy(V + (size_t)r0 + (size_t)j * (size_t)n,
                   chunk + (size_t)j * (size_t)nr, (size_t)nr * sizeof *chunk);
    }
}

void rd_block_next_free(pz_ctx *c, rd_block_next *next)
{
    if (next == NULL) return;
    pz_mat_free(c, &next->Z);
    pz_mat_free(c, &next->B);
    pz_free(c, next->theta);
    next->theta = NULL;
}

int rd_block_run(pz_ctx *c, const rd_lanczos_in *in, double *lambda,
                 pz_mat **Vout, int *nconv, long *nops, double *t_solve,
                 rd_block_next *next)
{
    int st = PZ_OK, n = in->M->n, p = in->block, nev = in->nev, m, l, it;
    int mmax = in->ncv, ld, conv = 0, nd;
    double *V = NULL, *W = NULL, *H = NULL, *S = NULL, *theta = NULL;
    double *R = NULL, *h = NULL, *hw = NULL, *tau = NULL, *Qd = NULL;
    double *chunk = NULL, thmax = 0.0, t_it, t_start = rd_block_now();
    int nrestart = 0;
    rd_block_ws w;
    pz_mat *Phi = NULL;

    *Vout = NULL;
    if (next != NULL) memset(next, 0, sizeof *next);
    *nconv = 0;
    *nops = 0;
    *t_solve = 0.0;
    memset(&w, 0, sizeof w);
    if (p < 1 || nev < 1 || nev >= n)
        return PZ_ERROR(c, PZ_ERR_INTERNAL, "block Lanczos: p = %d, nev = %d,"
                        " n = %d", p, nev, n);
    /* the basis: at least nev + 2 p, a multiple of p, at most n - q - p
     * (room for the residual block W orthogonal to it and to the q
     * deflated vectors) */
    nd = n - (in->defl != NULL ? in->defl->n : 0);
    if (mmax < nev + 2 * p) mmax = nev + 2 * p;
    mmax = (mmax + p - 1) / p * p;
    while (mmax + p > nd && mmax > p) mmax -= p;
    if (mmax <= nev) {
        /* too small a model for blocks of p: use p = 1 widths */
        return PZ_ERROR(c, PZ_ERR_INTERNAL, "block Lanczos: n = %d too small"
                        " for %d pairs in blocks of %d", n, nev, p);
    }
    ld = mmax + p;
    V = (double *)pz_malloc(c, (size_t)n * (size_t)mmax, sizeof *V);
    W = (double *)pz_malloc(c, (size_t)n * (size_t)p, sizeof *W);
    w.t1 = (double *)pz_malloc(c, (size_t)n * (size_t)p, sizeof *w.t1);
    w.t2 = (double *)pz_malloc(c, (size_t)n * (size_t)p, sizeof *w.t2);
    H = (double *)pz_calloc(c, (size_t)ld * (size_t)ld, sizeof *H);
    S = (double *)pz_malloc(c, (size_t)ld * (size_t)ld, sizeof *S);
    theta = (double *)pz_malloc(c, (size_t)ld, sizeof *theta);
    R = (double *)pz_malloc(c, (size_t)p * (size_t)p, sizeof *R);
    h = (double *)pz_malloc(c, (size_t)ld * (size_t)p, sizeof *h);
    hw = (double *)pz_malloc(c, (size_t)ld * (size_t)p, sizeof *hw);
    tau = (double *)pz_malloc(c, (size_t)p, sizeof *tau);
    chunk = (double *)pz_malloc(c, (size_t)RD_BLOCK_ROWS * (size_t)mmax,
                                sizeof *chunk);
    if (V == NULL || W == NULL || w.t1 == NULL || w.t2 == NULL || H == NULL ||
        S == NULL || theta == NULL || R == NULL || h == NULL || hw == NULL ||
        tau == NULL || chunk == NULL) {
        st = PZ_ERR_NOMEM;
        goto done;
    }
    w.F = in->F;
    w.M = in->M;
    w.perm = rd_factor_perm(in->F);
    w.n = n;
    w.p = p;
    w.seed = 0x9e3779b97f4a7c15ULL;

    /* Q = orth(L^{-1} P M defl): the images of the deflated vectors */
    if (in->defl != NULL && in->defl->n > 0) {
        const int q = in->Mdefl->n;
        double *Z = (double *)pz_malloc(c, (size_t)n * (size_t)q, sizeof *Z);
        double *tq = (double *)pz_malloc(c, (size_t)q, sizeof *tq);
        Qd = (double *)pz_malloc(c, (size_t)n * (size_t)q, sizeof *Qd);
        w.hq = (double *)pz_malloc(c, (size_t)q * (size_t)p, sizeof *w.hq);
        if (Z == NULL || tq == NULL || Qd == NULL || w.hq == NULL) {
            pz_free(c, Z);
            pz_free(c, tq);
            st = PZ_ERR_NOMEM;
            goto done;
        }
        for (int j = 0; j < q; j++)
            for (int k = 0; k < n; k++)
                Z[(size_t)j * (size_t)n + (size_t)k] =
                    in->Mdefl->x[(size_t)j * (size_t)n +
                                 (size_t)(w.perm != NULL ? w.perm[k] : k)];
        st = rd_factor_solve_sys(in->F, RD_SOLVE_L, Z, Qd, q);
        if (st == PZ_OK &&
            (LAPACKE_dgeqrf(LAPACK_COL_MAJOR, n, q, Qd, n, tq) != 0 ||
             LAPACKE_dorgqr(LAPACK_COL_MAJOR, n, q, q, Qd, n, tq) != 0))
            st = PZ_ERROR(c, PZ_ERR_INTERNAL, "block Lanczos: QR of the"
                          " deflated vectors failed");
        pz_free(c, Z);
        pz_free(c, tq);
        if (st != PZ_OK) goto done;
        w.Q = Qd;
        w.nq = q;
    }

    /* the start block: random, orthogonal to Q, orthonormal */
    for (size_t q = 0; q < (size_t)n * (size_t)p; q++) V[q] = rd_block_rand(&w);
    rd_block_project(&w, V, p);
    st = rd_block_qr(c, &w, 0, V, V, R, 0.0, tau, hw);
    if (st != PZ_OK) goto done;
    m = p;
    l = 0;                        /* leading Ritz vectors kept at a restart */
    for (it = 0; it <= in->maxit; it++) {
        double *Vj = V + (size_t)(m - p) * (size_t)n, small;
        int nt;
        st = rd_block_apply(&w, Vj, W, p);
        if (st != PZ_OK) goto done;
        /* H(0:m, m-p:m) = V' W, W <- W - V V' W */
        memset(h, 0, (size_t)m * (size_t)p * sizeof *h);
        t_it = rd_block_now();
        rd_block_cgs2(n, m, p, V, W, h, hw, 2 * p);
        for (int j = 0; j < p; j++)
            for (int i = 0; i < m; i++) {
                double v = h[i + (size_t)j * (size_t)m];
                int col = m - p + j;
                if (i >= m - p) {       /* the diagonal block: symmetrize */
                    int jj = i - (m - p);
                    if (jj > j) continue;
                    v = 0.5 * (v + h[(m - p + j) + (size_t)jj * (size_t)m]);
                }
                H[i + (size_t)col * (size_t)ld] = v;
                H[col + (size_t)i * (size_t)ld] = v;
            }
        for (int i = 0; i < m; i++)
            if (fabs(H[i + (size_t)i * (size_t)ld]) > thmax)
                thmax = fabs(H[i + (size_t)i * (size_t)ld]);
        /* W = Q R; a rank-deficient W (an invariant subspace) is refilled */
        small = 64.0 * DBL_EPSILON * thmax;
        st = rd_block_qr(c, &w, m, V, W, R, small, tau, hw);
        w.t_gs += rd_block_now() - t_it;
        if (st != PZ_OK) goto done;
        /* Ritz pairs of H(0:m, 0:m), theta descending */
        for (int j = 0; j < m; j++)
            memcpy(S + (size_t)j * (size_t)m, H + (size_t)j * (size_t)ld,
                   (size_t)m * sizeof *S);
        if (LAPACKE_dsyevd(LAPACK_COL_MAJOR, 'V', 'U', m, S, m, theta) != 0) {
            st = PZ_ERROR(c, PZ_ERR_NUMERIC, "block Lanczos: dsyevd failed on"
                          " the %d x %d projection", m, m);
            goto done;
        }
        for (int j = 0; j < m / 2; j++) {             /* reverse: descending */
            double t = theta[j];
            theta[j] = theta[m - 1 - j];
            theta[m - 1 - j] = t;
            for (int i = 0; i < m; i++) {
                double *a = S + i + (size_t)j * (size_t)m;
                double *b = S + i + (size_t)(m - 1 - j) * (size_t)m;
                double u = *a;
                *a = *b;
                *b = u;
            }
        }
        conv = 0;
        nt = nev < m ? nev : m;
        for (int q = 0; q < nt; q++) {
            double b[RD_BLOCK_MAX], r2 = 0.0;        /* ||R s(last p rows)|| */
            rd_block_coupling(p, m, R, S, q, b);
            for (int i = 0; i < p; i++) r2 += b[i] * b[i];
            if (sqrt(r2) <= in->tol * fabs(theta[q])) conv++;
            else break;                  /* converged in order only      */
        }
        if (conv >= nev) break;
        if (m + p <= mmax) {                          /* extend the basis */
            memcpy(V + (size_t)m * (size_t)n, W,
                   (size_t)n * (size_t)p * sizeof *W);
            for (int j = 0; j < p; j++)
                for (int i = 0; i < p; i++) {
                    H[(m + i) + (size_t)(m - p + j) * (size_t)ld] =
                        R[i + (size_t)j * (size_t)p];
                    H[(m - p + j) + (size_t)(m + i) * (size_t)ld] =
                        R[i + (size_t)j * (size_t)p];
                }
            m += p;
            continue;
        }
        if (it == in->maxit) break;
        /* thick restart: keep the l leading Ritz vectors */
        nrestart++;
        l = nev + p;
        if (l > m - p) l = m - p;
        rd_block_rotate(n, m, l, V, S, chunk);
        memset(H, 0, (size_t)ld * (size_t)ld * sizeof *H);
        for (int q = 0; q < l; q++) {
            double b[RD_BLOCK_MAX];
            H[q + (size_t)q * (size_t)ld] = theta[q];
            rd_block_coupling(p, m, R, S, q, b);
            for (int i = 0; i < p; i++) {
                H[(l + i) + (size_t)q * (size_t)ld] = b[i];
                H[q + (size_t)(l + i) * (size_t)ld] = b[i];
            }
        }
        memcpy(V + (size_t)l * (size_t)n, W, (size_t)n * (size_t)p * sizeof *W);
        m = l + p;
    }
    *nops = w.nops;

    /* Ritz vectors y = V s (the first conv, in place by rows), phi = P'
     * L^{-T} y by one block solve into the basis' next columns (or a new
     * block when the basis is too narrow), permuted back into the first k,
     * and the basis shrunk to them: the result takes no memory beyond the
     * basis.  With next, W goes through the same solve (columns k .. k +
     * p - 1), Z = P' L^{-T} W, and B = R S(last p rows, 1:k). */
    if (conv > 0) {
        int k = conv > nev ? nev : conv, e = 0;
        double *dst = NULL, *tmp = NULL;
        rd_block_rotate(n, m, k, V, S, chunk);
        if (next != NULL && w.nq == 0) {
            e = p;
            st = pz_mat_new(c, n, p, &next->Z);
            if (st == PZ_OK) st = pz_mat_new(c, p, k, &next->B);
            next->theta = (double *)pz_malloc(c, (size_t)k, sizeof *theta);
            if (st == PZ_OK && next->theta == NULL) st = PZ_ERR_NOMEM;
            if (st != PZ_OK) goto done;
            memcpy(V + (size_t)k * (size_t)n, W,
                   (size_t)n * (size_t)p * sizeof *W);
            for (int q = 0; q < k; q++) {
                next->theta[q] = theta[q];
                rd_block_coupling(p, m, R, S, q, &PZ_AT(next->B, 0, q));
            }
        }
        if (2 * (k + e) <= mmax) {
            dst = V + (size_t)(k + e) * (size_t)n;
        } else {
            tmp = (double *)pz_malloc(c, (size_t)n * (size_t)(k + e),
                                      sizeof *tmp);
            if (tmp == NULL) { st = PZ_ERR_NOMEM; goto done; }
            dst = tmp;
        }
        {
            double t = rd_block_now();
            st = rd_factor_solve_sys(in->F, RD_SOLVE_LT, V, dst, k + e);
            w.t_solve += rd_block_now() - t;
        }
        if (st == PZ_OK)               /* V(:, j) = P' dst, Z likewise */
            for (int j = 0; j < k + e; j++) {
                double *x = j < k ? V + (size_t)j * (size_t)n
                                  : next->Z->x + (size_t)(j - k) * (size_t)n;
                const double *y = dst + (size_t)j * (size_t)n;
                if (w.perm != NULL)
                    for (int i = 0; i < n; i++) x[w.perm[i]] = y[i];
                else
                    memcpy(x, y, (size_t)n * sizeof *x);
            }
        pz_free(c, tmp);
        if (st != PZ_OK) goto done;
        Phi = (pz_mat *)pz_malloc(c, 1, sizeof *Phi);
        if (Phi == NULL) { st = PZ_ERR_NOMEM; goto done; }
        Phi->x = (double *)pz_realloc(c, V, (size_t)n * (size_t)k,
                                      sizeof *Phi->x);
        if (Phi->x == NULL) {       /* V untouched, freed below */
            pz_free(c, Phi);
            Phi = NULL;
            st = PZ_ERR_NOMEM;
            goto done;
        }
        V = NULL;
        Phi->m = n;
        Phi->n = k;
        for (int j = 0; j < k; j++) lambda[j] = in->sigma + 1.0 / theta[j];
        conv = k;
    } else {
        st = pz_mat_new(c, n, 0, &Phi);
        if (st != PZ_OK) goto done;
    }
    *Vout = Phi;
    Phi = NULL;
    *nconv = conv;
    pz_log(c, 2, "reduce: block Lanczos, blocks of %d, basis %d: %ld vectors,"
           " %d restarts, %.2f s (solves %.2f s, M and permutations %.2f s,"
           " Gram-Schmidt and QR %.2f s)", p, mmax, w.nops, nrestart,
           rd_block_now() - t_start, w.t_solve, w.t_m, w.t_gs);
done:
    if (st != PZ_OK) rd_block_next_free(c, next);
    *t_solve = w.t_solve;
    pz_mat_free(c, &Phi);
    pz_free(c, V);
    pz_free(c, W);
    pz_free(c, w.t1);
    pz_free(c, w.t2);
    pz_free(c, w.hq);
    pz_free(c, Qd);
    pz_free(c, H);
    pz_free(c, S);
    pz_free(c, theta);
    pz_free(c, R);
    pz_free(c, h);
    pz_free(c, hw);
    pz_free(c, tau);
    pz_free(c, chunk);
    return st;
}
