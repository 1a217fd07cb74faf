/* supersolve.c: L L' X = B for a block of p right-hand sides on CHOLMOD's
 * supernodal factor, X stored row-major (the p values of a row side by
 * side), one pass over L forward and one backward.
 *
 * Why not cholmod_l_solve2: for a block, CHOLMOD gathers each supernode's
 * rows and calls dtrsm and dgemm on them; OpenBLAS packs the supernode's
 * block of L for every such call, so L is read about twice per pass.  Here
 * each entry of L is read once and applied to all p values of its row in
 * SIMD registers, JB columns of L at a time, so that a row of X is loaded
 * and stored once per JB columns.  Measured on the 4.1e5-DOF funnel (L
 * 1.12e8 entries, one core): 8 right-hand sides 0.22 s against CHOLMOD's
 * 0.33 s, 16 right-hand sides 0.36 s against 0.50 s; a single one takes
 * 0.16 s in CHOLMOD (the memory-bound floor of a pass over L), so 8 cost
 * 1.4 single solves instead of 2.1.  Without the wide registers the
 * kernels are slower than CHOLMOD, so they exist only where the CPU has
 * them (AVX-512 or AVX2 with FMA, asked of the CPU at run time by
 * rd_simd_supported, which shifted.c's products use too); else
 * rd_super_kernel returns 0 and factor.c calls CHOLMOD.
 *
 * The supernodal layout (CHOLMOD's cholmod_factor, is_super): supernode s
 * holds columns super[s] .. super[s+1]-1; its row indices are
 * s[pi[s] .. pi[s+1]-1], the first of them its own columns in order; its
 * values are the dense column-major block x[px[s] ..], nsrow x nscol.
 */
#include <string.h>

#include "rd_internal.h"

#ifdef RD_SIMD_X86

typedef double rd_v8 __attribute__((vector_size(64), aligned(8), may_alias));
typedef double rd_v4 __attribute__((vector_size(32), aligned(8), may_alias));

#define RD_LD(VT, p) (*(const VT *)(const void *)(p))
#define RD_ST(VT, p, v) (*(VT *)(void *)(p) = (v))

/* Forward, columns j0 .. j0+JW-1 of the supernode (the ones before are
 * done): their final values x_j = (b_j - sum_{q<j} L(j,q) x_q) / L(j,j),
 * kept in registers, then every row i below takes b_i -= sum_j L(i,j)
 * x_j. */
#define RD_FWD_COLS(VT, W, P, JW)                                           \
    do {                                                                    \
        VT xr[JW][(P) / (W)];                                               \
        _Pragma("GCC unroll 8")                                             \
        for (int j = 0; j < (JW); j++) {                                    \
            const double *cj = A + (j0 + j) * nsrow;                        \
            double *xj = X + (k1 + j0 + j) * (P);                           \
            const double d = 1.0 / cj[j0 + j];                              \
            for (int v = 0; v < (P) / (W); v++) {                           \
                VT t = RD_LD(VT, xj + v * (W));                             \
                for (int q = 0; q < j; q++)                                 \
                    t -= A[(j0 + q) * nsrow + j0 + j] * xr[q][v];           \
                t *= d;                                                     \
                xr[j][v] = t;                                               \
                RD_ST(VT, xj + v * (W), t);                                 \
            }                                                               \
        }                                                                   \
        for (int64_t i = j0 + (JW); i < nsrow; i++) {                       \
            double *xi = X + ri[i] * (P);                                   \
            const double *ai = A + j0 * nsrow + i;                          \
            _Pragma("GCC unroll 4")                                         \
            for (int v = 0; v < (P) / (W); v++) {                           \
                VT a = RD_LD(VT, xi + v * (W));                             \
                _Pragma("GCC unroll 8")                                     \
                for (int j = 0; j < (JW); j++) a -= ai[j * nsrow] * xr[j][v]; \
                RD_ST(VT, xi + v * (W), a);                                 \
            }                                                               \
        }                                                                   \
    } while (0)

/* Backward, columns j0 .. j0+JW-1 (the ones after, and all rows below,
 * are final): x_j = (y_j - sum_{i>j} L(i,j) x_i) / L(j,j), the rows below
 * first, then the triangle from the last column back. */
#define RD_BWD_COLS(VT, W, P, JW)                                           \
    do {                                                                    \
        VT acc[JW][(P) / (W)];                                              \
        _Pragma("GCC unroll 8")                                             \
        for (int j = 0; j < (JW); j++)                                      \
            for (int v = 0; v < (P) / (W); v++)                             \
                acc[j][v] = RD_LD(VT, X + (k1 + j0 + j) * (P) + v * (W));   \
        for (int64_t i = j0 + (JW); i < nsrow; i++) {                       \
            const double *xi = X + ri[i] * (P);                             \
            const double *ai = A + j0 * nsrow + i;                          \
            _Pragma("GCC unroll 4")                                         \
            for (int v = 0; v < (P) / (W); v++) {                           \
                const VT a = RD_LD(VT, xi + v * (W));                       \
                _Pragma("GCC unroll 8")                                     \
                for (int j = 0; j < (JW); j++) acc[j][v] -= ai[j * nsrow] * a; \
            }                                                               \
        }                                                                   \
        _Pragma("GCC unroll 8")                                             \
        for (int j = (JW) - 1; j >= 0; j--) {                               \
            const double *cj = A + (j0 + j) * nsrow;                        \
            const double d = 1.0 / cj[j0 + j];                              \
            for (int v = 0; v < (P) / (W); v++) {                           \
                VT t = acc[j][v];                                           \
                for (int q = j + 1; q < (JW); q++)                          \
                    t -= cj[j0 + q] * acc[q][v];                            \
                acc[j][v] = t * d;                                          \
                RD_ST(VT, X + (k1 + j0 + j) * (P) + v * (W), acc[j][v]);    \
            }                                                               \
        }                                                                   \
    } while (0)

/* The pair of passes for P right-hand sides in vectors of W doubles (type
 * VT), JB columns of L at a time (JB * P / W vectors in registers: 16 of
 * the 32 AVX-512 registers, 8 of the 16 AVX2 ones), the last nscol % JB
 * columns of a supernode one by one. */
#define RD_SUPER_PASSES(SUF, ATTR, VT, W, P, JB)                            \
    ATTR static void rd_lsolve_##SUF(const rd_super *S, double *X)          \
    {                                                                       \
        for (int64_t s = 0; s < S->nsuper; s++) {                           \
            const int64_t k1 = S->super[s], nscol = S->super[s + 1] - k1;   \
            const int64_t nsrow = S->pi[s + 1] - S->pi[s];                  \
            const int64_t *ri = S->s + S->pi[s];                            \
            const double *A = S->x + S->px[s];                              \
            int64_t j0 = 0;                                                 \
            for (; j0 + (JB) <= nscol; j0 += (JB)) RD_FWD_COLS(VT, W, P, JB); \
            for (; j0 < nscol; j0++) RD_FWD_COLS(VT, W, P, 1);              \
        }                                                                   \
    }                                                                       \
    ATTR static void rd_ltsolve_##SUF(const rd_super *S, double *X)         \
    {                                                                       \
        for (int64_t s = S->nsuper - 1; s >= 0; s--) {                      \
            const int64_t k1 = S->super[s], nscol = S->super[s + 1] - k1;   \
            const int64_t nsrow = S->pi[s + 1] - S->pi[s];                  \
            const int64_t *ri = S->s + S->pi[s];                            \
            const double *A = S->x + S->px[s];                              \
            const int64_t nfull = nscol / (JB) * (JB);                      \
            int64_t j0 = nscol - 1;                                         \
            for (; j0 >= nfull; j0--) RD_BWD_COLS(VT, W, P, 1);             \
            for (j0 = nfull - (JB); j0 >= 0; j0 -= (JB))                    \
                RD_BWD_COLS(VT, W, P, JB);                                  \
        }                                                                   \
    }

RD_SUPER_PASSES(avx512_8, RD_SIMD_AVX512_ATTR, rd_v8, 8, 8, 8)
RD_SUPER_PASSES(avx512_16, RD_SIMD_AVX512_ATTR, rd_v8, 8, 16, 8)
RD_SUPER_PASSES(avx2_8, RD_SIMD_AVX2_ATTR, rd_v4, 4, 8, 4)
RD_SUPER_PASSES(avx2_16, RD_SIMD_AVX2_ATTR, rd_v4, 4, 16, 2)

/* rd_simd_cap: the highest level the kernels may use (tests lower it) */
static int rd_simd_top = RD_SIMD_AVX512;

int rd_simd_cap(int level)
{
    int old = rd_simd_top;
    rd_simd_top = level;
    return old;
}

int rd_simd_supported(int level)
{
    if (level <= 0 || rd_simd_top <= 0) return 0;
    if (level == RD_SIMD_AVX512 && rd_simd_top != RD_SIMD_AVX512) return 0;
    __builtin_cpu_init();
    switch (level) {
    case RD_SIMD_AVX512: return __builtin_cpu_supports("avx512f") != 0;
    case RD_SIMD_AVX2:
        return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
    default: return 0;
    }
}

#else /* not x86-64 GCC / Clang: CHOLMOD serves every block */

int rd_simd_cap(int level)
{
    (void)level;
    return 0;
}

int rd_simd_supported(int level)
{
    (void)level;
    return 0;
}

#endif

int rd_super_kernel(int p)
{
    if (p != 8 && p != 16) return 0;
    if (rd_simd_supported(RD_SIMD_AVX512)) return RD_SIMD_AVX512;
    if (rd_simd_supported(RD_SIMD_AVX2)) return RD_SIMD_AVX2;
    return 0;
}

int rd_super_solve(const rd_super *S, int kernel, int sys, int p, double *X)
{
    if ((p != 8 && p != 16) || !rd_simd_supported(kernel)) return -1;
#ifdef RD_SIMD_X86
    {
        void (*fwd)(const rd_super *, double *), (*bwd)(const rd_super *, double *);
        if (kernel == RD_SIMD_AVX512) {
            fwd = p == 8 ? rd_lsolve_avx512_8 : rd_lsolve_avx512_16;
            bwd = p == 8 ? rd_ltsolve_avx512_8 : rd_ltsolve_avx512_16;
        } else {
            fwd = p == 8 ? rd_lsolve_avx2_8 : rd_lsolve_avx2_16;
            bwd = p == 8 ? rd_ltsolve_avx2_8 : rd_ltsolve_avx2_16;
        }
        if (sys != RD_SOLVE_LT) fwd(S, X);
        if (sys != RD_SOLVE_L) bwd(S, X);
    }
#else
    (void)S;
    (void)sys;
    (void)X;
#endif
    return 0;
}
