/* test_kernels.c: the sparse block products and the sliced block solves
 * that the eigen-solver's hot loops run on (reduce/src/shifted.c,
 * reduce/src/factor.c; declared in reduce/src/rd_internal.h).
 *
 * Oracles are dense computations of the same quantities:
 *   - rd_sparse_mm: Y = A X, alone or with Z = |A| |X| in the same pass,
 *     for widths 1 to 50, across the kernels' fixed widths 4, 8, 16,
 *     24, 32 (with zero padding in between) and the chunks of RD_MM_CHUNK,
 *     with and without a column selection, against the dense products of
 *     the full matrix L + L' - diag(L) (sums of at most ~30 terms each:
 *     agreement to 1e-13 of |A| |X|, the rounding scale);
 *   - rd_block_run on a Krylov space that becomes invariant (the QR's
 *     Householder path and its refill);
 *   - rd_block_run's step of inverse iteration from the Krylov relation
 *     (Phi diag(theta) + Z B) against a solve with M Phi;
 *   - rd_factor_solve: nrhs = 1 to 50 right-hand sides at once (sliced
 *     into equal widths of at most 16 columns) against one column at a
 *     time; and the residual A x - b to 1e-12 of |A| |x| + |b|;
 *   - supersolve.c's row-major block solves (8 and 16 right-hand sides,
 *     each instruction set this CPU has; the others are reported as
 *     skipped), the full solve and both half solves, against CHOLMOD's on
 *     the same factor, on a 3-D grid Laplacian (separators of 90-110
 *     columns: the kernels' blocks of 8 columns and their tails) and a
 *     random sparse matrix, on one thread and on two (the grid's tree
 *     split below its top separator, rd_super_plan).
 *   - rd_block_run in blocks of 8 through the kernels' row-major operator
 *     (one thread and two) against CHOLMOD's column-major one.
 * test_sparse_mm runs under each instruction-set cap (rd_simd_cap) this
 * CPU supports: the baseline kernels, AVX2 and AVX-512.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "pz_test.h"
#include "core/mm.h"
#include "../../reduce/src/rd_internal.h"

/* A random symmetric, diagonally dominant (so positive definite) n x n
 * matrix in lower CSC storage, about 'per' off-diagonal entries per
 * column, from the deterministic generator state s. */
static pz_sparse *rand_spd(pz_ctx *c, int n, int per, unsigned *s)
{
    pz_sparse *A = NULL;
    double *rowsum = calloc((size_t)n, sizeof *rowsum);
    int64_t q = 0;
    assert_non_null(rowsum);
    assert_int_equal(pz_sparse_new(c, n, n, (int64_t)n * (per + 1), 1, &A),
                     PZ_OK);
    for (int j = 0; j < n; j++) {
        int last = j;
        A->p[j] = q;
        A->i[q] = j;                        /* the diagonal, set below    */
        A->x[q++] = 0.0;
        for (int t = 0; t < per && last < n - 1; t++) {
            int step;
            *s = *s * 1103515245u + 12345u;
            step = 1 + (int)((*s >> 8) % 9u);
            if (last + step >= n) break;
            last += step;
            *s = *s * 1103515245u + 12345u;
            A->i[q] = last;
            A->x[q] = ((double)((*s >> 8) & 0xffff) / 65536.0) - 0.5;
            rowsum[j] += fabs(A->x[q]);
            rowsum[last] += fabs(A->x[q]);
            q++;
        }
    }
    A->p[n] = q;
    for (int j = 0; j < n; j++) A->x[A->p[j]] = 1.0 + rowsum[j];
    free(rowsum);
    return A;
}

static double *rand_mat(int n, int k, unsigned *s)
{
    double *X = malloc((size_t)n * (size_t)k * sizeof *X);
    assert_non_null(X);
    for (size_t q = 0; q < (size_t)n * (size_t)k; q++) {
        *s = *s * 1103515245u + 12345u;
        X[q] = ((double)((*s >> 8) & 0xffff) / 32768.0) - 1.0;
    }
    return X;
}

/* dense full matrix of the lower storage */
static double *dense_of(const pz_sparse *A)
{
    const int n = A->n;
    double *D = calloc((size_t)n * (size_t)n, sizeof *D);
    assert_non_null(D);
    for (int j = 0; j < n; j++)
        for (int64_t q = A->p[j]; q < A->p[j + 1]; q++) {
            int64_t i = A->i[q];
            D[(size_t)i + (size_t)j * (size_t)n] = A->x[q];
            D[(size_t)j + (size_t)i * (size_t)n] = A->x[q];
        }
    return D;
}

static void sparse_mm_check(pz_ctx *c)
{
    unsigned s = 12345u;
    const int n = 301, widths[] = {1, 3, 4, 5, 8, 13, 16, 24, 31, 32, 33, 50};
    pz_sparse *A = rand_spd(c, n, 6, &s);
    double *D = dense_of(A);
    for (size_t w = 0; w < sizeof widths / sizeof widths[0]; w++) {
        const int k = widths[w], kx = k + 5;
        double *X = rand_mat(n, kx, &s);
        double *Y = malloc((size_t)n * (size_t)k * sizeof *Y);
        double *Z = malloc((size_t)n * (size_t)k * sizeof *Z);
        double *Y1 = malloc((size_t)n * (size_t)k * sizeof *Y1);
        int *cols = malloc((size_t)k * sizeof *cols);
        assert_true(Y && Z && Y1 && cols);
        for (int q = 0; q < k; q++) cols[q] = (7 * q + 3) % kx;  /* a selection */
        for (int sel = 0; sel < 2; sel++) {
            const int *cs = sel ? cols : NULL;
            assert_int_equal(rd_sparse_mm(c, A, k, X, cs, Y, Z), PZ_OK);
            assert_int_equal(rd_sparse_mm(c, A, k, X, cs, Y1, NULL), PZ_OK);
            for (int q = 0; q < k; q++) {
                const double *x = X + (size_t)(cs ? cs[q] : q) * (size_t)n;
                for (int i = 0; i < n; i++) {
                    double y = 0.0, z = 0.0;
                    size_t at = (size_t)i + (size_t)q * (size_t)n;
                    for (int j = 0; j < n; j++) {
                        double a = D[(size_t)i + (size_t)j * (size_t)n];
                        y += a * x[j];
                        z += fabs(a) * fabs(x[j]);
                    }
                    assert_true(fabs(Y[at] - y) <= 1e-13 * z);
                    assert_true(fabs(Y1[at] - y) <= 1e-13 * z);
                    assert_true(fabs(Z[at] - z) <= 1e-13 * z);
                }
            }
        }
        free(X);
        free(Y);
        free(Z);
        free(Y1);
        free(cols);
    }
    free(D);
    pz_sparse_free(c, &A);
}

static void test_sparse_mm(void **state)
{
    pz_ctx *c = *state;
    const int caps[] = {0, RD_SIMD_AVX2, RD_SIMD_AVX512};
    int old = rd_simd_cap(0);
    for (size_t k = 0; k < sizeof caps / sizeof caps[0]; k++) {
        rd_simd_cap(caps[k]);
        if (caps[k] > 0 && !rd_simd_supported(caps[k])) {
            print_message("sparse_mm: level %d not on this CPU\n", caps[k]);
            continue;
        }
        sparse_mm_check(c);
    }
    rd_simd_cap(old);
}

/* The 7-point Laplacian of an nx x ny x nz grid plus 0.01 I (lower CSC) */
static pz_sparse *grid_spd(pz_ctx *c, int nx, int ny, int nz)
{
    const int n = nx * ny * nz;
    pz_sparse *A = NULL;
    int64_t q = 0;
    assert_int_equal(pz_sparse_new(c, n, n, (int64_t)n * 4, 1, &A), PZ_OK);
    for (int k = 0; k < nz; k++)
        for (int j = 0; j < ny; j++)
            for (int i = 0; i < nx; i++) {
                const int col = i + nx * (j + ny * k);
                A->p[col] = q;
                A->i[q] = col;
                A->x[q++] = 6.01;
                if (i + 1 < nx) { A->i[q] = col + 1; A->x[q++] = -1.0; }
                if (j + 1 < ny) { A->i[q] = col + nx; A->x[q++] = -1.0; }
                if (k + 1 < nz) { A->i[q] = col + nx * ny; A->x[q++] = -1.0; }
            }
    A->p[n] = q;
    return A;
}

/* rd_factor_solve and rd_factor_solve_rm through a kernel against
 * CHOLMOD's solves on the same factor F of A */
static int supersolve_check(pz_ctx *c, const pz_sparse *A, rd_factor *F,
                            unsigned *s, int threads)
{
    const int n = A->n, levels[] = {RD_SIMD_AVX512, RD_SIMD_AVX2};
    const int sys[] = {RD_SOLVE_L, RD_SOLVE_LT, RD_SOLVE_A};
    int ran = 0;
    rd_factor_set_kernel(F, 0);
    assert_false(rd_factor_rm_served(F, 8));
    rd_factor_set_threads(F, threads);
    for (size_t l = 0; l < 2; l++) {
        if (!rd_simd_supported(levels[l])) {
            print_message("supersolve: level %d not on this CPU\n", levels[l]);
            continue;
        }
        for (int p = 8; p <= 16; p += 8) {
            double *B = rand_mat(n, p, s);
            double *X0 = malloc((size_t)n * (size_t)p * sizeof *X0);
            double *X1 = malloc((size_t)n * (size_t)p * sizeof *X1);
            double *W = malloc((size_t)n * (size_t)p * sizeof *W);
            double *r = malloc((size_t)n * (size_t)p * sizeof *r);
            double *ra = malloc((size_t)n * (size_t)p * sizeof *ra);
            assert_true(X0 && X1 && W && r && ra);
            /* the full solve, column-major in and out */
            rd_factor_set_kernel(F, 0);
            assert_int_equal(rd_factor_solve(F, B, X0, p), PZ_OK);
            rd_factor_set_kernel(F, levels[l]);
            assert_true(rd_factor_rm_served(F, p));
            assert_false(rd_factor_rm_served(F, 4));
            assert_int_equal(rd_factor_solve(F, B, X1, p), PZ_OK);
            assert_int_equal(rd_sparse_mm(c, A, p, X1, NULL, r, ra), PZ_OK);
            for (size_t q = 0; q < (size_t)n * (size_t)p; q++) {
                assert_true(fabs(r[q] - B[q]) <= 1e-12 * (ra[q] + fabs(B[q])));
                assert_true(fabs(X1[q] - X0[q]) <= 1e-12 * (fabs(X0[q]) + 1.0));
            }
            /* the half solves and the full one, row-major in L's order */
            for (size_t t = 0; t < 3; t++) {
                double err = 0.0, scale = 0.0;
                rd_factor_set_kernel(F, 0);
                assert_int_equal(rd_factor_solve_sys(F, sys[t] == RD_SOLVE_A
                                                     ? RD_SOLVE_LT : sys[t],
                                                     B, X0, p), PZ_OK);
                if (sys[t] == RD_SOLVE_A) {          /* L^{-T} L^{-1} B */
                    assert_int_equal(rd_factor_solve_sys(F, RD_SOLVE_L, B, X1,
                                                         p), PZ_OK);
                    assert_int_equal(rd_factor_solve_sys(F, RD_SOLVE_LT, X1,
                                                         X0, p), PZ_OK);
                }
                for (int i = 0; i < n; i++)
                    for (int k = 0; k < p; k++)
                        W[(size_t)i * (size_t)p + (size_t)k] =
                            B[(size_t)k * (size_t)n + (size_t)i];
                rd_factor_set_kernel(F, levels[l]);
                assert_int_equal(rd_factor_solve_rm(F, sys[t], W, p), PZ_OK);
                for (int i = 0; i < n; i++)
                    for (int k = 0; k < p; k++) {
                        double x0 = X0[(size_t)k * (size_t)n + (size_t)i];
                        double e = fabs(W[(size_t)i * (size_t)p + (size_t)k] - x0);
                        if (e > err) err = e;
                        if (fabs(x0) > scale) scale = fabs(x0);
                    }
                assert_true(err <= 1e-13 * scale);
            }
            free(B);
            free(X0);
            free(X1);
            free(W);
            free(r);
            free(ra);
            ran++;
        }
    }
    rd_factor_set_kernel(F, -1);
    return ran;
}

/* rd_block_run in blocks of 8 through the row-major operator (the kernels
 * of supersolve.c, on one thread and on two) and through CHOLMOD's
 * column-major solves: the same 12 eigenvalues to 1e-12 and the same
 * Ritz vectors up to sign to 1e-9 (both converged to tol 1e-12) */
static void test_block_paths(void **state)
{
    pz_ctx *c = *state;
    unsigned s = 99u;
    const int n = 900, nev = 12;
    pz_sparse *K = grid_spd(c, 10, 10, 9), *M = rand_spd(c, n, 3, &s);
    rd_factor *F = NULL;
    double lam0[12], lam1[12];
    pz_mat *V0 = NULL;
    int ran = 0;
    assert_int_equal(rd_factor_new(c, K, &F, NULL), PZ_OK);
    for (int path = 0; path < 3; path++) {
        rd_lanczos_in in;
        pz_mat *V = NULL;
        double *lam = path == 0 ? lam0 : lam1, tsol = 0.0;
        int nconv = 0;
        long nops = 0;
        rd_factor_set_kernel(F, path == 0 ? 0 : -1);
        rd_factor_set_threads(F, path == 2 ? 2 : 1);
        if (path > 0 && !rd_factor_rm_served(F, 8)) {
            print_message("block_paths: no kernel on this CPU\n");
            break;
        }
        memset(&in, 0, sizeof in);
        in.F = F;
        in.M = M;
        in.nev = nev;
        in.ncv = 40;
        in.tol = 1e-12;
        in.maxit = 200;
        in.block = 8;
        assert_int_equal(rd_block_run(c, &in, lam, &V, &nconv, &nops, &tsol,
                                      NULL), PZ_OK);
        assert_int_equal(nconv, nev);
        if (path == 0) {
            V0 = V;
            continue;
        }
        ran++;
        for (int j = 0; j < nev; j++) {
            double dot = 0.0, e = 0.0;
            assert_true(fabs(lam1[j] - lam0[j]) <= 1e-12 * fabs(lam0[j]));
            for (int i = 0; i < n; i++) dot += PZ_AT(V, i, j) * PZ_AT(V0, i, j);
            for (int i = 0; i < n; i++)
                e = fmax(e, fabs(PZ_AT(V, i, j) - (dot < 0 ? -1.0 : 1.0) *
                                 PZ_AT(V0, i, j)));
            assert_true(e <= 1e-9);
        }
        pz_mat_free(c, &V);
    }
    pz_mat_free(c, &V0);
    rd_factor_free(c, &F);
    pz_sparse_free(c, &K);
    pz_sparse_free(c, &M);
    if (ran == 0) skip();
}

static void test_supersolve(void **state)
{
    pz_ctx *c = *state;
    unsigned s = 4242u;
    int ran = 0;
    pz_sparse *A[2];
    A[0] = grid_spd(c, 11, 10, 9);
    A[1] = rand_spd(c, 700, 8, &s);
    for (int m = 0; m < 2; m++) {
        rd_factor *F = NULL;
        assert_int_equal(rd_factor_new(c, A[m], &F, NULL), PZ_OK);
        for (int t = 1; t <= 2; t++) {
            rd_factor_set_threads(F, t);
            /* the grid's tree splits below its top separator (where a
             * kernel exists to split for) */
            if (m == 0 && rd_super_kernel(8) != 0)
                assert_int_equal(rd_factor_threads(F), t);
            ran += supersolve_check(c, A[m], F, &s, t);
        }
        rd_factor_free(c, &F);
        pz_sparse_free(c, &A[m]);
    }
    if (ran == 0) skip();          /* neither AVX-512 nor AVX2 here */
}

static void test_factor_slices(void **state)
{
    pz_ctx *c = *state;
    unsigned s = 777u;
    const int n = 420, nrhs[] = {1, 2, 15, 16, 17, 33, 50};
    pz_sparse *A = rand_spd(c, n, 8, &s);
    rd_factor *F = NULL;
    assert_int_equal(rd_factor_new(c, A, &F, NULL), PZ_OK);
    for (size_t t = 0; t < sizeof nrhs / sizeof nrhs[0]; t++) {
        const int k = nrhs[t];
        double *B = rand_mat(n, k, &s);
        double *Xb = malloc((size_t)n * (size_t)k * sizeof *Xb);
        double *x1 = malloc((size_t)n * sizeof *x1);
        double *r = malloc((size_t)n * (size_t)k * sizeof *r);
        double *ra = malloc((size_t)n * (size_t)k * sizeof *ra);
        assert_true(Xb && x1 && r && ra);
        assert_int_equal(rd_factor_solve(F, B, Xb, k), PZ_OK);
        /* A x - b against the rounding scale |A| |x| + |b| */
        assert_int_equal(rd_sparse_mm(c, A, k, Xb, NULL, r, ra), PZ_OK);
        for (size_t q = 0; q < (size_t)n * (size_t)k; q++)
            assert_true(fabs(r[q] - B[q]) <= 1e-12 * (ra[q] + fabs(B[q])));
        /* each column as a solve of its own: the same to rounding */
        for (int q = 0; q < k; q++) {
            const double *b = B + (size_t)q * (size_t)n;
            const double *xb = Xb + (size_t)q * (size_t)n;
            assert_int_equal(rd_factor_solve(F, b, x1, 1), PZ_OK);
            for (int i = 0; i < n; i++)
                assert_true(fabs(xb[i] - x1[i]) <= 1e-13 * (fabs(x1[i]) + 1e-3));
        }
        free(B);
        free(Xb);
        free(x1);
        free(r);
        free(ra);
    }
    rd_factor_free(c, &F);
    pz_sparse_free(c, &A);
}

/* 6 pairs of K (factored in F, sigma = 0) and M in blocks of 3 */
static rd_lanczos_in block_in(rd_factor *F, const pz_sparse *M, int ncv,
                              double tol)
{
    rd_lanczos_in in;
    memset(&in, 0, sizeof in);
    in.F = F;
    in.M = M;
    in.sigma = 0.0;
    in.nev = 6;
    in.ncv = ncv;
    in.tol = tol;
    in.maxit = 200;
    in.block = 3;
    return in;
}

/* The step of inverse iteration the block Krylov relation gives
 * (rd_block_run's next): Phi diag(theta) + Z B against a solve of
 * (K - sigma M) X = M Phi: Z B is X - Phi diag(theta) to 1e-5, here
 * with sigma = 0 (K = A) and 6 pairs in blocks of 3 (a restart included:
 * basis 12). */
static void test_block_next(void **state)
{
    pz_ctx *c = *state;
    unsigned s = 4242u;
    const int n = 420;
    pz_sparse *K = rand_spd(c, n, 8, &s), *M = rand_spd(c, n, 3, &s);
    rd_factor *F = NULL;
    rd_lanczos_in in;
    rd_block_next nx;
    pz_mat *Phi = NULL;
    double lam[6], *MPhi, *X;
    int nconv = 0;
    long nops = 0;
    double tsol = 0.0, cmax = 0.0;
    assert_int_equal(rd_factor_new(c, K, &F, NULL), PZ_OK);
    /* a loose tol: the step's change stays resolved */
    in = block_in(F, M, 12, 1e-6);
    assert_int_equal(rd_block_run(c, &in, lam, &Phi, &nconv, &nops, &tsol,
                                  &nx), PZ_OK);
    assert_int_equal(nconv, 6);
    assert_true(nops > 12);                             /* it restarted */
    assert_non_null(nx.Z);
    assert_int_equal(nx.Z->m, n);
    assert_int_equal(nx.Z->n, 3);
    assert_int_equal(nx.B->m, 3);
    assert_int_equal(nx.B->n, 6);
    MPhi = malloc((size_t)n * 6 * sizeof *MPhi);
    X = malloc((size_t)n * 6 * sizeof *X);
    assert_true(MPhi && X);
    assert_int_equal(rd_sparse_mm(c, M, 6, Phi->x, NULL, MPhi, NULL), PZ_OK);
    assert_int_equal(rd_factor_solve(F, MPhi, X, 6), PZ_OK);
    for (int j = 0; j < 6; j++) {
        double d2 = 0.0, c2 = 0.0, x2 = 0.0;
        assert_true(fabs(lam[j] - 1.0 / nx.theta[j]) <= 1e-12 * fabs(lam[j]));
        for (int i = 0; i < n; i++) {
            double y = nx.theta[j] * PZ_AT(Phi, i, j), x = X[(size_t)j * n + i];
            c2 += (x - y) * (x - y);     /* the step's change, X - theta phi */
            for (int q = 0; q < 3; q++) y += PZ_AT(nx.Z, i, q) * PZ_AT(nx.B, q, j);
            d2 += (y - x) * (y - x);
            x2 += x * x;
        }
        /* Z B gives the change to 1e-5, or to the solve's rounding for
         * the pairs converged far past tol */
        assert_true(sqrt(d2) <= 1e-5 * sqrt(c2) + 1e-13 * sqrt(x2));
        if (sqrt(c2 / x2) > cmax) cmax = sqrt(c2 / x2);
    }
    assert_true(cmax >= 1e-9);          /* some change far above rounding */
    free(MPhi);
    free(X);
    rd_block_next_free(c, &nx);
    assert_null(nx.Z);
    pz_mat_free(c, &Phi);
    rd_factor_free(c, &F);
    pz_sparse_free(c, &K);
    pz_sparse_free(c, &M);
}

/* A Krylov space that becomes invariant: K = diag with three distinct
 * values, 1 2 3 (20 times each), M = I, blocks of 3.  The block Krylov
 * space of a matrix with 3 distinct eigenvalues has at most 3 x 3
 * dimensions, so the third new block is rounding noise: Cholesky QR gives
 * way to Householder's path, which refills the block with random
 * directions orthogonal to the basis (instrumented once: the fallback
 * runs at m = 9); 6 exact pairs come out, orthonormal in K - sigma M.
 * Either path gives valid directions here (the second Gram-Schmidt pass
 * leaves the noise block orthogonal to V to its own rounding), so this
 * checks the outcome through an invariant subspace, not which path. */
static void test_block_invariant(void **state)
{
    pz_ctx *c = *state;
    const int n = 60;
    pz_sparse *K = NULL, *M = NULL;
    rd_factor *F = NULL;
    rd_lanczos_in in;
    pz_mat *Phi = NULL;
    double lam[6];
    int nconv = 0;
    long nops = 0;
    double tsol = 0.0;
    assert_int_equal(pz_sparse_new(c, n, n, n, 1, &K), PZ_OK);
    assert_int_equal(pz_sparse_new(c, n, n, n, 1, &M), PZ_OK);
    for (int j = 0; j <= n; j++) K->p[j] = M->p[j] = j;
    for (int j = 0; j < n; j++) {
        K->i[j] = M->i[j] = j;
        K->x[j] = 1.0 + (double)(j % 3);
        M->x[j] = 1.0;
    }
    assert_int_equal(rd_factor_new(c, K, &F, NULL), PZ_OK);
    in = block_in(F, M, 18, 1e-10);
    assert_int_equal(rd_block_run(c, &in, lam, &Phi, &nconv, &nops, &tsol,
                                  NULL), PZ_OK);
    assert_int_equal(nconv, 6);
    /* exact pairs of the three eigenvalues, ascending (a block of 3 sees
     * at most 3 copies of each before the refill: the rest of the
     * 20-fold lambda = 1 is the inertia count's to find, as test_modes
     * shows for degenerate pairs) */
    for (int j = 0; j < 6; j++) {
        double r2 = 0.0, e = fabs(lam[j] - floor(lam[j] + 0.5));
        assert_true(e <= 1e-10 && lam[j] > 0.5 && lam[j] < 3.5);
        if (j > 0) assert_true(lam[j] >= lam[j - 1] - 1e-10);
        for (int i = 0; i < n; i++) {
            double d = (K->x[i] - lam[j]) * PZ_AT(Phi, i, j);
            r2 += d * d;
        }
        assert_true(sqrt(r2) <= 1e-10);
    }
    assert_true(lam[0] < 1.5);
    /* Phi' K Phi = I (K - sigma M = K here), so the six are independent */
    for (int a = 0; a < 6; a++)
        for (int b = 0; b < 6; b++) {
            double g = 0.0;
            for (int i = 0; i < n; i++)
                g += PZ_AT(Phi, i, a) * K->x[i] * PZ_AT(Phi, i, b);
            assert_true(fabs(g - (a == b ? 1.0 : 0.0)) <= 1e-10);
        }
    pz_mat_free(c, &Phi);
    rd_factor_free(c, &F);
    pz_sparse_free(c, &K);
    pz_sparse_free(c, &M);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_sparse_mm, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_block_invariant, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_block_next, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_block_paths, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_supersolve, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_factor_slices, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
