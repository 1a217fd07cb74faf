/* rd_block.c: a measurement, not (yet) a solver of the product -- block
 * shift-invert Lanczos (unrestarted, full reorthogonalization by block
 * classical Gram-Schmidt twice, BLAS 3) on the same CHOLMOD factor and the
 * same standard-form operator C = L^{-1} P M P' L^{-T} as reduce's
 * single-vector path (reduce/src/lanczos.cpp), against rd_modes_compute in
 * the same process.
 *
 * usage: rd_block K.mtx M.mtx k [p] [mmax]
 *   p: block size (default 16), mmax: largest basis (default 8 k + 64).
 * The basis grows by p vectors a step; every step the Ritz values of the
 * block-tridiagonal (here: dense, from the Gram-Schmidt coefficients)
 * projection are tested like Spectra's: ||B_{j+1} s_last|| < 1e-10 theta
 * for the k largest theta = 1/(lambda - sigma).  Then phi = P' L^{-T} V s,
 * lambda = sigma + 1/theta, and the residual of reduce/modes.h,
 * ||K phi - lambda M phi|| / (||K phi|| + |lambda| ||M phi||).
 * Prints one JSON line: times (factor, iteration, of which solves), basis
 * size, residual, the largest relative frequency difference from
 * rd_modes_compute's modes, and rd_modes_compute's own factor + Lanczos time.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <cblas.h>
#include <lapacke.h>

#include "core/mm.h"
#include "reduce/modes.h"
#include "rd_internal.h"

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double t_solves, t_gs;

/* W = C X for p columns (n x p each, column-major); tmp, tmp2: n x p.
 * The product with M is one pass over M for all p columns: the block is
 * transposed to row-major (n rows of p, the permutation P' folded in), each
 * stored entry M(i, j) (lower) adds M(i, j) x_j to y_i and M(i, j) x_i to
 * y_j, and the result goes back through P. */
static void apply_C(rd_factor *F, const pz_sparse *M, const int64_t *perm,
                    int n, int p, const double *X, double *W, double *tmp,
                    double *tmp2)
{
    double t0 = now();
    rd_factor_solve_sys(F, RD_SOLVE_LT, X, tmp, p);
    t_solves += now() - t0;
    for (int j = 0; j < p; j++)                       /* tmp2 = (P' tmp)' */
        for (int k = 0; k < n; k++)
            tmp2[(size_t)(perm ? perm[k] : k) * p + j] = tmp[(size_t)j * n + k];
    memset(tmp, 0, (size_t)n * p * sizeof *tmp);       /* tmp = (M Z)' */
    for (int64_t j = 0; j < M->n; j++) {
        const double *xj = tmp2 + (size_t)j * p;
        double *yj = tmp + (size_t)j * p;
        for (int64_t q = M->p[j]; q < M->p[j + 1]; q++) {
            int64_t i = M->i[q];
            double v = M->x[q];
            double *yi = tmp + (size_t)i * p;
            const double *xi = tmp2 + (size_t)i * p;
            for (int c = 0; c < p; c++) yi[c] += v * xj[c];
            if (i != j)
                for (int c = 0; c < p; c++) yj[c] += v * xi[c];
        }
    }
    for (int j = 0; j < p; j++)                       /* W = P (M Z) */
        for (int k = 0; k < n; k++)
            W[(size_t)j * n + k] = tmp[(size_t)(perm ? perm[k] : k) * p + j];
    memcpy(tmp, W, (size_t)n * p * sizeof *W);
    t0 = now();
    rd_factor_solve_sys(F, RD_SOLVE_L, tmp, W, p);
    t_solves += now() - t0;
}

/* Q R = W (n x p): W overwritten by Q, R (p x p, upper) */
static void qr(int n, int p, double *W, double *R)
{
    double tau[256];
    LAPACKE_dgeqrf(LAPACK_COL_MAJOR, n, p, W, n, tau);
    memset(R, 0, (size_t)p * p * sizeof *R);
    for (int j = 0; j < p; j++)
        for (int i = 0; i <= j; i++) R[i + (size_t)j * p] = W[i + (size_t)j * n];
    LAPACKE_dorgqr(LAPACK_COL_MAJOR, n, p, p, W, n, tau);
}

int main(int argc, char **argv)
{
    pz_ctx c;
    pz_sparse *K = NULL, *M = NULL, *A = NULL;
    rd_factor *F = NULL;
    rd_modes_opts o;
    rd_modes *md = NULL;
    int k, p, mmax, n, m = 0, conv = 0;
    double sigma, t0, t_fac, t_it, *V, *W, *tmp, *tmp2, *H, *S, *theta, R[256 * 256];
    const int64_t *perm;

    if (argc < 4) {
        fprintf(stderr, "usage: rd_block K.mtx M.mtx k [p] [mmax]\n");
        return 2;
    }
    pz_ctx_init(&c);
    pz_suitesparse_install(&c);
    if (pz_mm_read_sparse(&c, argv[1], &K) || pz_mm_read_sparse(&c, argv[2], &M)) {
        fprintf(stderr, "rd_block: %s\n", c.msg);
        return 1;
    }
    k = atoi(argv[3]);
    p = argc > 4 ? atoi(argv[4]) : 16;
    mmax = argc > 5 ? atoi(argv[5]) : 8 * k + 64;
    mmax = (mmax / p + 1) * p;
    n = K->n;

    /* the single-vector path, first (its sigma is the one used below) */
    rd_modes_opts_init(&o);
    o.count = k;
    if (rd_modes_compute(&c, K, M, &o, &md) < 0) {
        fprintf(stderr, "rd_block: %s\n", c.msg);
        return 1;
    }
    sigma = md->sigma;

    t0 = now();
    if (rd_shifted_new(&c, K, M, sigma, &A) || rd_factor_new(&c, A, &F, NULL)) {
        fprintf(stderr, "rd_block: %s\n", c.msg);
        return 1;
    }
    rd_sparse_free(&c, &A);
    t_fac = now() - t0;
    perm = rd_factor_perm(F);

    V = malloc((size_t)n * (mmax + p) * sizeof *V);
    W = malloc((size_t)n * p * sizeof *W);
    tmp = malloc((size_t)n * p * sizeof *tmp);
    tmp2 = malloc((size_t)n * p * sizeof *tmp2);
    H = calloc((size_t)(mmax + p) * (mmax + p), sizeof *H);
    S = malloc((size_t)(mmax + p) * (mmax + p) * sizeof *S);
    theta = malloc((size_t)(mmax + p) * sizeof *theta);
    if (!V || !W || !tmp || !tmp2 || !H || !S || !theta) return 1;

    t0 = now();
    t_solves = 0;
    {
        unsigned long long s = 12345;                 /* deterministic start */
        for (size_t q = 0; q < (size_t)n * p; q++) {
            s = s * 6364136223846793005ULL + 1442695040888963407ULL;
            V[q] = (double)(s >> 11) / 9007199254740992.0 - 0.5;
        }
        qr(n, p, V, R);
    }
    m = p;
    int ld = mmax + p;
    while (1) {
        double *Vj = V + (size_t)(m - p) * n, *h = tmp2;
        apply_C(F, M, perm, n, p, Vj, W, tmp, tmp2);
        /* two passes of block classical Gram-Schmidt against V(:, 0:m) */
        double tg = now();
        for (int pass = 0; pass < 2; pass++) {
            cblas_dgemm(CblasColMajor, CblasTrans, CblasNoTrans, m, p, n, 1.0,
                        V, n, W, n, 0.0, h, m);
            cblas_dgemm(CblasColMajor, CblasNoTrans, CblasNoTrans, n, p, m, -1.0,
                        V, n, h, m, 1.0, W, n);
            for (int j = 0; j < p; j++)
                for (int i = 0; i < m; i++)
                    H[i + (size_t)(m - p + j) * ld] += h[i + (size_t)j * m];
        }
        qr(n, p, W, R);                                /* V_{j+1} B_{j+1} */
        t_gs += now() - tg;
        for (int j = 0; j < p; j++)
            for (int i = 0; i < p; i++)
                H[(m + i) + (size_t)(m - p + j) * ld] = R[i + (size_t)j * p];
        /* Ritz values of the m x m projection (symmetrized) */
        if (m >= k + p) {
            for (int j = 0; j < m; j++)
                for (int i = 0; i < m; i++)
                    S[i + (size_t)j * m] = 0.5 * (H[i + (size_t)j * ld] +
                                                  H[j + (size_t)i * ld]);
            LAPACKE_dsyevd(LAPACK_COL_MAJOR, 'V', 'U', m, S, m, theta);
            conv = 0;
            for (int q = 0; q < k; q++) {          /* largest theta last */
                int col = m - 1 - q;
                double r2 = 0;
                /* ||B_{j+1} s_last||, B upper triangular */
                for (int i = 0; i < p; i++) {
                    double a = 0;
                    for (int j = i; j < p; j++)
                        a += R[i + (size_t)j * p] * S[(m - p + j) + (size_t)col * m];
                    r2 += a * a;
                }
                if (sqrt(r2) < 1e-10 * fabs(theta[col])) conv++;
            }
            if (conv == k || m + p > mmax) break;
        }
        memcpy(V + (size_t)m * n, W, (size_t)n * p * sizeof *W);
        m += p;
    }
    t_it = now() - t0;

    /* Ritz vectors phi = P' L^{-T} V s, residuals, frequencies */
    {
        double *Y = malloc((size_t)n * k * sizeof *Y), *Phi = malloc((size_t)n * k * sizeof *Y);
        double *kx = malloc((size_t)n * sizeof *kx), *mx = malloc((size_t)n * sizeof *mx);
        double maxres = 0, fdiff = 0, t1 = now();
        for (int q = 0; q < k; q++)
            cblas_dgemv(CblasColMajor, CblasNoTrans, n, m, 1.0, V, n,
                        S + (size_t)(m - 1 - q) * m, 1, 0.0, Y + (size_t)q * n, 1);
        for (int q0 = 0; q0 < k; q0 += p) {
            int nb = k - q0 < p ? k - q0 : p;
            rd_factor_solve_sys(F, RD_SOLVE_LT, Y + (size_t)q0 * n, tmp, nb);
            for (int q = 0; q < nb; q++)
                for (int i = 0; i < n; i++)
                    Phi[(perm ? perm[i] : i) + (size_t)(q0 + q) * n] =
                        tmp[i + (size_t)q * n];
        }
        t_it += now() - t1;
        for (int q = 0; q < k; q++) {
            double *x = Phi + (size_t)q * n, lam = sigma + 1.0 / theta[m - 1 - q];
            double nk = 0, nm = 0, nr = 0;
            rd_sparse_mv(K, x, kx);
            rd_sparse_mv(M, x, mx);
            for (int i = 0; i < n; i++) {
                double r = kx[i] - lam * mx[i];
                nr += r * r;
                nk += kx[i] * kx[i];
                nm += mx[i] * mx[i];
            }
            nr = sqrt(nr) / (sqrt(nk) + fabs(lam) * sqrt(nm));
            if (nr > maxres) maxres = nr;
            if (q < md->r) {
                double f = sqrt(fabs(lam)) / (2 * M_PI);
                double d = fabs(f - md->freq_hz[q]) / md->freq_hz[q];
                if (d > fdiff) fdiff = d;
            }
        }
        printf("{\"n\": %d, \"k\": %d, \"p\": %d, \"basis\": %d, \"converged\": %d,"
               " \"t_factor\": %.4f, \"t_block\": %.4f, \"t_block_solves\": %.4f,"
               " \"t_block_gs\": %.4f, \"block_total\": %.4f, \"block_resid\": %.3g,"
               " \"single_factor\": %.4f, \"single_lanczos\": %.4f,"
               " \"single_solves\": %.4f, \"single_nops\": %ld,"
               " \"single_total\": %.4f, \"single_resid\": %.3g,"
               " \"ratio\": %.3f, \"max_rel_freq_diff\": %.3g}\n",
               n, k, p, m, conv, t_fac, t_it, t_solves, t_gs, t_fac + t_it, maxres,
               md->t_factor, md->t_lanczos, md->t_solve, md->nops,
               md->t_factor + md->t_lanczos, md->max_resid,
               (t_fac + t_it) / (md->t_factor + md->t_lanczos), fdiff);
        free(Y);
        free(Phi);
        free(kx);
        free(mx);
    }
    return 0;
}
