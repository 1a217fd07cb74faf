/* shifted.c: sparse helpers of the reduce module.
 *
 * rd_shifted_new forms A = K - s M column by column by merging the sorted row
 * lists of K and M (both symmetric, lower triangle stored), so A has the
 * union pattern with sorted rows: the form CHOLMOD (stype = -1) and the
 * MUMPS triplet conversion take.  Cost O(nnz(K) + nnz(M)), no workspace
 * beyond the result.  rd_sparse_mv is y = A x for the symmetric storage
 * (each off-diagonal entry used twice); rd_sparse_mm_rm and rd_sparse_mm
 * do the same for b vectors in one pass over A (the vectors interleaved,
 * row-major, so that each stored entry updates b contiguous values: the
 * pass over A, memory-bound, is shared by all b).  rd_sparse_check refuses a matrix
 * whose layout breaks the pz_sparse contract (core/mm.h) before CHOLMOD or
 * MUMPS see it.
 */
#include <math.h>
#include <string.h>

#include "rd_internal.h"

void rd_sparse_free(pz_ctx *c, pz_sparse **A)
{
    if (A == NULL || *A == NULL) return;
    pz_free(c, (*A)->p);
    pz_free(c, (*A)->i);
    pz_free(c, (*A)->x);
    PZ_FREE(c, A);
}

int rd_sparse_check(pz_ctx *c, const pz_sparse *A, const char *what)
{
    if (A == NULL || A->p == NULL)
        return PZ_ERROR(c, PZ_ERR_INPUT, "%s is missing", what);
    if (A->m != A->n || A->n < 1)
        return PZ_ERROR(c, PZ_ERR_INPUT, "%s is %d x %d, not square", what,
                        A->m, A->n);
    if (!A->symmetric)
        return PZ_ERROR(c, PZ_ERR_INPUT,
                        "%s is not stored as symmetric (lower triangle)",
                        what);
    if (A->p[0] != 0)
        return PZ_ERROR(c, PZ_ERR_INPUT, "%s: column pointers do not start"
                        " at 0", what);
    for (int j = 0; j < A->n; j++) {
        if (A->p[j + 1] < A->p[j])
            return PZ_ERROR(c, PZ_ERR_INPUT, "%s: column pointer %d decreases",
                            what, j + 1);
        for (int64_t p = A->p[j]; p < A->p[j + 1]; p++) {
            int64_t i = A->i[p];
            if (i < j || i >= A->n)
                return PZ_ERROR(c, PZ_ERR_INPUT, "%s: entry (%lld, %d) outside"
                                " the lower triangle", what,
                                (long long)i + 1, j + 1);
            if (p > A->p[j] && A->i[p - 1] >= i)
                return PZ_ERROR(c, PZ_ERR_INPUT, "%s: rows of column %d not"
                                " sorted or duplicated", what, j + 1);
            if (!isfinite(A->x[p]))
                return PZ_ERROR(c, PZ_ERR_INPUT, "%s: entry (%lld, %d) is not"
                                " finite", what, (long long)i + 1, j + 1);
        }
    }
    return PZ_OK;
}

int rd_shifted_new(pz_ctx *c, const pz_sparse *K, const pz_sparse *M,
                   double s, pz_sparse **A)
{
    int st = PZ_OK, n = K->n;
    int64_t nzmax = K->p[n] + M->p[n], q = 0;
    pz_sparse *R = NULL;

    *A = NULL;
    R = (pz_sparse *)pz_calloc(c, 1, sizeof *R);
    if (R == NULL) { st = PZ_ERR_NOMEM; goto done; }
    R->m = n; R->n = n; R->symmetric = 1;
    R->p = (int64_t *)pz_malloc(c, (size_t)n + 1, sizeof(int64_t));
    R->i = (int64_t *)pz_malloc(c, (size_t)nzmax, sizeof(int64_t));
    R->x = (double *)pz_malloc(c, (size_t)nzmax, sizeof(double));
    if (R->p == NULL || R->i == NULL || R->x == NULL) {
        st = PZ_ERR_NOMEM;
        goto done;
    }
    for (int j = 0; j < n; j++) {
        int64_t a = K->p[j], ae = K->p[j + 1], b = M->p[j], be = M->p[j + 1];
        R->p[j] = q;
        while (a < ae || b < be) {             /* merge two sorted lists */
            if (b >= be || (a < ae && K->i[a] < M->i[b])) {
                R->i[q] = K->i[a]; R->x[q++] = K->x[a++];
            } else if (a >= ae || M->i[b] < K->i[a]) {
                R->i[q] = M->i[b]; R->x[q++] = -s * M->x[b++];
            } else {                           /* A(i,j) = K(i,j) - s M(i,j) */
                R->i[q] = K->i[a]; R->x[q++] = K->x[a++] - s * M->x[b++];
            }
        }
    }
    R->p[n] = q;
    *A = R;
    R = NULL;
done:
    rd_sparse_free(c, &R);
    return st;
}

/* One pass over A for B interleaved vectors, B a compile-time constant in
 * the instances below, so that the compiler unrolls and vectorizes the
 * loops over the B values of a row (measured on the 3.6e5-DOF funnel's M:
 * 3 GFlop/s with the width a run-time loop bound).  The mirrored updates
 * of row j gather in a local accumulator (the diagonal entry's row is
 * row j itself).  WZ (a constant 0 or 1): also Z = |A| |X| in the same
 * pass (the products and their rounding scales for the residual checks
 * of modes.c: one sweep over A and X for both). */
#define RD_MM_RM_KERNEL(NAME, B, WZ, ATTR)                                   \
    ATTR static void NAME(const pz_sparse *A, const double *restrict X,      \
                     double *restrict Y, double *restrict Z)                 \
    {                                                                        \
        for (int j = 0; j < A->n; j++) {                                     \
            const double *restrict xj = X + (size_t)j * (B);                 \
            double acc[B], acz[B];                                           \
            for (int c = 0; c < (B); c++) acc[c] = acz[c] = 0.0;             \
            for (int64_t q = A->p[j]; q < A->p[j + 1]; q++) {                \
                const int64_t i = A->i[q];                                   \
                const double v = A->x[q], va = fabs(v);                      \
                double *restrict yi = Y + (size_t)i * (B);                   \
                const double *restrict xi = X + (size_t)i * (B);             \
                for (int c = 0; c < (B); c++) yi[c] += v * xj[c];            \
                if (WZ) {                                                    \
                    double *restrict zi = Z + (size_t)i * (B);               \
                    for (int c = 0; c < (B); c++) zi[c] += va * fabs(xj[c]); \
                }                                                            \
                if (A->symmetric && i != j) {                                \
                    for (int c = 0; c < (B); c++) acc[c] += v * xi[c];       \
                    if (WZ)                                                  \
                        for (int c = 0; c < (B); c++)                        \
                            acz[c] += va * fabs(xi[c]);                      \
                }                                                            \
            }                                                                \
            for (int c = 0; c < (B); c++) Y[(size_t)j * (B) + c] += acc[c];  \
            if (WZ)                                                          \
                for (int c = 0; c < (B); c++) Z[(size_t)j * (B) + c] += acz[c]; \
        }                                                                    \
    }
/* The ten widths (4 .. 32, without and with Z) for one instruction set:
 * compiled for the baseline x86-64 (SSE2) and, where the compiler can
 * target them, AVX2 + FMA and AVX-512, picked at run time
 * (rd_simd_supported).  Measured on the 4.1e5-DOF funnel's M, one core:
 * 8 vectors 0.052 s baseline, 0.034 s AVX2, 0.032 s AVX-512; 16 vectors
 * 0.105, 0.090 and 0.055 s. */
#define RD_MM_RM_SET(SUF, ATTR)                                              \
    RD_MM_RM_KERNEL(rd_mm_rm4##SUF, 4, 0, ATTR)                              \
    RD_MM_RM_KERNEL(rd_mm_rm8##SUF, 8, 0, ATTR)                              \
    RD_MM_RM_KERNEL(rd_mm_rm16##SUF, 16, 0, ATTR)                            \
    RD_MM_RM_KERNEL(rd_mm_rm24##SUF, 24, 0, ATTR)                            \
    RD_MM_RM_KERNEL(rd_mm_rm32##SUF, 32, 0, ATTR)                            \
    RD_MM_RM_KERNEL(rd_mm_rmz4##SUF, 4, 1, ATTR)                             \
    RD_MM_RM_KERNEL(rd_mm_rmz8##SUF, 8, 1, ATTR)                             \
    RD_MM_RM_KERNEL(rd_mm_rmz16##SUF, 16, 1, ATTR)                           \
    RD_MM_RM_KERNEL(rd_mm_rmz24##SUF, 24, 1, ATTR)                           \
    RD_MM_RM_KERNEL(rd_mm_rmz32##SUF, 32, 1, ATTR)                           \
    static const rd_mm_kernel rd_mm_set##SUF[2][5] = {                       \
        {rd_mm_rm4##SUF, rd_mm_rm8##SUF, rd_mm_rm16##SUF, rd_mm_rm24##SUF,   \
         rd_mm_rm32##SUF},                                                   \
        {rd_mm_rmz4##SUF, rd_mm_rmz8##SUF, rd_mm_rmz16##SUF,                 \
         rd_mm_rmz24##SUF, rd_mm_rmz32##SUF}};

typedef void (*rd_mm_kernel)(const pz_sparse *, const double *restrict,
                             double *restrict, double *restrict);
RD_MM_RM_SET(, )
#ifdef RD_SIMD_X86
RD_MM_RM_SET(_avx2, RD_SIMD_AVX2_ATTR)
RD_MM_RM_SET(_avx512, RD_SIMD_AVX512_ATTR)
#endif

int rd_sparse_mm_width(int b)
{
    return b <= 1 ? b : b <= 4 ? 4 : b <= 8 ? 8 : b <= 16 ? 16 : b <= 24 ? 24
         : b <= 32 ? 32 : b;
}

/* Y = A X and, Z not NULL, Z = |A| |X|: row-major n x
 * b, through the fixed-width kernels or, for other widths, a run-time
 * loop. */
static void rd_sparse_mm_rmz(const pz_sparse *A, int b, const double *X,
                             double *Y, double *Z)
{
    memset(Y, 0, (size_t)A->m * (size_t)b * sizeof *Y);
    if (Z != NULL) memset(Z, 0, (size_t)A->m * (size_t)b * sizeof *Z);
    {
        const int w = b == 4 ? 0 : b == 8 ? 1 : b == 16 ? 2 : b == 24 ? 3
                    : b == 32 ? 4 : -1;
        const rd_mm_kernel(*set)[5] = rd_mm_set;
#ifdef RD_SIMD_X86
        const int best = rd_simd_best();
        if (best == RD_SIMD_AVX512) set = rd_mm_set_avx512;
        else if (best == RD_SIMD_AVX2) set = rd_mm_set_avx2;
#endif
        if (w >= 0) {
            set[Z != NULL][w](A, X, Y, Z);
            return;
        }
    }
    for (int j = 0; j < A->n; j++) {
        const double *xj = X + (size_t)j * (size_t)b;
        double *yj = Y + (size_t)j * (size_t)b;
        double *zj = Z != NULL ? Z + (size_t)j * (size_t)b : NULL;
        for (int64_t q = A->p[j]; q < A->p[j + 1]; q++) {
            const int64_t i = A->i[q];
            const double v = A->x[q], va = fabs(v);
            double *yi = Y + (size_t)i * (size_t)b;
            const double *xi = X + (size_t)i * (size_t)b;
            for (int c = 0; c < b; c++) yi[c] += v * xj[c];
            if (zj != NULL) {
                double *zi = Z + (size_t)i * (size_t)b;
                for (int c = 0; c < b; c++) zi[c] += va * fabs(xj[c]);
            }
            if (A->symmetric && i != j) {
                for (int c = 0; c < b; c++) yj[c] += v * xi[c];
                if (zj != NULL)
                    for (int c = 0; c < b; c++) zj[c] += va * fabs(xi[c]);
            }
        }
    }
}

void rd_sparse_mm_rm(const pz_sparse *A, int b, const double *X, double *Y)
{
    rd_sparse_mm_rmz(A, b, X, Y, NULL);
}

#define RD_MM_TILE 256    /* rows per tile of the transposes below         */

int rd_sparse_mm(pz_ctx *c, const pz_sparse *A, int k, const double *X,
                 const int *cols, double *Y, double *Z)
{
    const int n = A->n, nb = k < RD_MM_CHUNK ? k : RD_MM_CHUNK;
    const int wmax = rd_sparse_mm_width(nb);
    double *xr, *yr, *zr = NULL;
    if (k <= 0) return PZ_OK;
    xr = (double *)pz_malloc(c, (size_t)n * (size_t)wmax, sizeof *xr);
    yr = (double *)pz_malloc(c, (size_t)n * (size_t)wmax, sizeof *yr);
    if (Z != NULL)
        zr = (double *)pz_malloc(c, (size_t)n * (size_t)wmax, sizeof *zr);
    if (xr == NULL || yr == NULL || (Z != NULL && zr == NULL)) {
        pz_free(c, xr);
        pz_free(c, yr);
        pz_free(c, zr);
        return PZ_ERR_NOMEM;
    }
    for (int c0 = 0; c0 < k; c0 += nb) {
        /* b vectors, padded with zeros to a width the kernels have */
        const int b = k - c0 < nb ? k - c0 : nb, wd = rd_sparse_mm_width(b);
        /* the transposes go by tiles of RD_MM_TILE rows, so that the rows
         * of the row-major block stay in cache while its b columns are
         * filled (column by column over all n rows, every store touched
         * another cache line) */
        for (int i0 = 0; i0 < n; i0 += RD_MM_TILE) {
            const int i1 = n - i0 < RD_MM_TILE ? n : i0 + RD_MM_TILE;
            for (int q = 0; q < b; q++) {
                const double *x = X + (size_t)(cols != NULL ? cols[c0 + q]
                                                            : c0 + q) * (size_t)n;
                for (int i = i0; i < i1; i++)
                    xr[(size_t)i * (size_t)wd + (size_t)q] = x[i];
            }
            for (int q = b; q < wd; q++)
                for (int i = i0; i < i1; i++)
                    xr[(size_t)i * (size_t)wd + (size_t)q] = 0.0;
        }
        rd_sparse_mm_rmz(A, wd, xr, yr, zr);
        for (int i0 = 0; i0 < n; i0 += RD_MM_TILE) {
            const int i1 = n - i0 < RD_MM_TILE ? n : i0 + RD_MM_TILE;
            for (int q = 0; q < b; q++) {
                double *y = Y + (size_t)(c0 + q) * (size_t)n;
                for (int i = i0; i < i1; i++)
                    y[i] = yr[(size_t)i * (size_t)wd + (size_t)q];
                if (zr != NULL) {
                    double *z = Z + (size_t)(c0 + q) * (size_t)n;
                    for (int i = i0; i < i1; i++)
                        z[i] = zr[(size_t)i * (size_t)wd + (size_t)q];
                }
            }
        }
    }
    pz_free(c, xr);
    pz_free(c, yr);
    pz_free(c, zr);
    return PZ_OK;
}

void rd_sparse_mv(const pz_sparse *A, const double *x, double *y)
{
    memset(y, 0, (size_t)A->m * sizeof *y);
    for (int j = 0; j < A->n; j++) {
        double xj = x[j], yj = 0.0;
        for (int64_t p = A->p[j]; p < A->p[j + 1]; p++) {
            int64_t i = A->i[p];
            y[i] += A->x[p] * xj;              /* lower part: y_i += a_ij x_j */
            if (A->symmetric && i != j)
                yj += A->x[p] * x[i];          /* mirror:  y_j += a_ij x_i   */
        }
        y[j] += yj;
    }
}
