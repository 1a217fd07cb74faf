/* supersolve.c: L L' X = B for a block of p right-hand sides on CHOLMOD's
 * supernodal factor, X stored row-major (the p values of a row side by
 * side), one pass over L forward and one backward.
 *
 * Why not cholmod_l_solve2: for a block, CHOLMOD gathers each supernode's
 * rows and calls dtrsm and dgemm on them, and a block of 8 costs 2.1
 * single solves (measured below; GEMM's packing of the supernode's block
 * of L, a second sweep over it, is the likely reason, not measured).  Here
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
#include <math.h>
#include <pthread.h>
#include <stdint.h>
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
            double *xi = ri[i] < lim ? X + ri[i] * (P)                      \
                                     : T + (ri[i] - lim) * (P);             \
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
 * columns of a supernode one by one, over the supernodes s0 .. s1-1.
 * Forward, the updates of rows from lim on go to T (row r to T + (r -
 * lim) P) instead of X: a second thread's share of the top rows. */
#define RD_SUPER_PASSES(SUF, ATTR, VT, W, P, JB)                            \
    ATTR static void rd_lsolve_##SUF(const rd_super *S, double *X,          \
                                     int64_t s0, int64_t s1, int64_t lim,   \
                                     double *T)                             \
    {                                                                       \
        for (int64_t s = s0; s < s1; s++) {                                 \
            const int64_t k1 = S->super[s], nscol = S->super[s + 1] - k1;   \
            const int64_t nsrow = S->pi[s + 1] - S->pi[s];                  \
            const int64_t *ri = S->s + S->pi[s];                            \
            const double *A = S->x + S->px[s];                              \
            int64_t j0 = 0;                                                 \
            for (; j0 + (JB) <= nscol; j0 += (JB)) RD_FWD_COLS(VT, W, P, JB); \
            for (; j0 < nscol; j0++) RD_FWD_COLS(VT, W, P, 1);              \
        }                                                                   \
    }                                                                       \
    ATTR static void rd_ltsolve_##SUF(const rd_super *S, double *X,         \
                                      int64_t s0, int64_t s1)               \
    {                                                                       \
        for (int64_t s = s1 - 1; s >= s0; s--) {                            \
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

int rd_simd_best(void)
{
    if (rd_simd_supported(RD_SIMD_AVX512)) return RD_SIMD_AVX512;
    if (rd_simd_supported(RD_SIMD_AVX2)) return RD_SIMD_AVX2;
    return 0;
}

int rd_super_kernel(int p)
{
    return p == 8 || p == 16 ? rd_simd_best() : 0;
}

typedef void (*rd_fwd_fn)(const rd_super *, double *, int64_t, int64_t,
                          int64_t, double *);
typedef void (*rd_bwd_fn)(const rd_super *, double *, int64_t, int64_t);

/* The second thread's half of a pass: the subtrees [s0, s1) */
typedef struct rd_super_job {
    const rd_super *S;
    double *X, *T;
    int64_t s0, s1, lim;
    rd_fwd_fn fwd;
    rd_bwd_fn bwd;
} rd_super_job;

static void *rd_super_job_run(void *arg)
{
    const rd_super_job *j = (const rd_super_job *)arg;
    if (j->fwd != NULL) j->fwd(j->S, j->X, j->s0, j->s1, j->lim, j->T);
    else j->bwd(j->S, j->X, j->s0, j->s1);
    return NULL;
}

/* One pass on two threads (the calling one and one more): the subtrees
 * [0, split) here, [split, top) there, then (forward) the top [top,
 * nsuper) here; backward the top first.  The forward pass of the second
 * thread adds its updates of the top's rows into S->T (zeroed first),
 * which go into X after the join: so no row is written by both, and the
 * sums are the same whatever the timing (the order of the additions is
 * fixed).  Where the thread cannot be started, the calling one does its
 * share too. */
static void rd_super_pass2(const rd_super *S, double *X, int p,
                           rd_fwd_fn fwd, rd_bwd_fn bwd)
{
    const int64_t nsup = S->nsuper, top = S->top, lim = S->super[top];
    const int64_t ntop = S->super[nsup] - lim;
    rd_super_job job;
    pthread_t th;

    job.S = S;
    job.X = X;
    job.T = S->T;
    job.s0 = S->split;
    job.s1 = top;
    job.lim = lim;
    job.fwd = fwd;
    job.bwd = bwd;
    if (fwd != NULL) {
        memset(S->T, 0, (size_t)ntop * (size_t)p * sizeof *S->T);
        if (pthread_create(&th, NULL, rd_super_job_run, &job) != 0) {
            fwd(S, X, 0, nsup, INT64_MAX, NULL);
            return;
        }
        fwd(S, X, 0, S->split, INT64_MAX, NULL);
        pthread_join(th, NULL);
        for (int64_t q = 0; q < ntop * p; q++) X[lim * p + q] += S->T[q];
        fwd(S, X, top, nsup, INT64_MAX, NULL);
    } else {
        bwd(S, X, top, nsup);
        if (pthread_create(&th, NULL, rd_super_job_run, &job) != 0) {
            bwd(S, X, 0, top);
            return;
        }
        bwd(S, X, 0, S->split);
        pthread_join(th, NULL);
    }
}

int rd_super_solve(const rd_super *S, int kernel, int sys, int p, double *X)
{
    if ((p != 8 && p != 16) || !rd_simd_supported(kernel)) return -1;
#ifdef RD_SIMD_X86
    {
        rd_fwd_fn fwd;
        rd_bwd_fn bwd;
        const int two = S->threads >= 2 && S->T != NULL && p <= S->Tp &&
                        S->split > 0 && S->split < S->top;
        if (kernel == RD_SIMD_AVX512) {
            fwd = p == 8 ? rd_lsolve_avx512_8 : rd_lsolve_avx512_16;
            bwd = p == 8 ? rd_ltsolve_avx512_8 : rd_ltsolve_avx512_16;
        } else {
            fwd = p == 8 ? rd_lsolve_avx2_8 : rd_lsolve_avx2_16;
            bwd = p == 8 ? rd_ltsolve_avx2_8 : rd_ltsolve_avx2_16;
        }
        if (sys != RD_SOLVE_LT) {
            if (two) rd_super_pass2(S, X, p, fwd, NULL);
            else fwd(S, X, 0, S->nsuper, INT64_MAX, NULL);
        }
        if (sys != RD_SOLVE_L) {
            if (two) rd_super_pass2(S, X, p, NULL, bwd);
            else bwd(S, X, 0, S->nsuper);
        }
    }
#else
    (void)S;
    (void)sys;
    (void)X;
#endif
    return 0;
}

int rd_super_plan(pz_ctx *c, rd_super *S, int64_t n)
{
    const int64_t ns = S->nsuper;
    int64_t *parent = NULL, *first = NULL, *nch = NULL, *col = NULL;
    int64_t b = -1, nroot = 0;
    int st = PZ_OK;

    S->top = ns;
    S->split = 0;
    if (ns < 3) return PZ_OK;
    parent = (int64_t *)pz_malloc(c, (size_t)ns, sizeof *parent);
    first = (int64_t *)pz_malloc(c, (size_t)ns, sizeof *first);
    nch = (int64_t *)pz_calloc(c, (size_t)ns, sizeof *nch);
    col = (int64_t *)pz_malloc(c, (size_t)n, sizeof *col);
    if (parent == NULL || first == NULL || nch == NULL || col == NULL) {
        st = PZ_ERR_NOMEM;
        goto done;
    }
    for (int64_t s = 0; s < ns; s++)
        for (int64_t k = S->super[s]; k < S->super[s + 1]; k++) col[k] = s;
    /* the supernodal tree: the parent holds the first row below the
     * diagonal block */
    for (int64_t s = 0; s < ns; s++) {
        const int64_t nscol = S->super[s + 1] - S->super[s];
        const int64_t nsrow = S->pi[s + 1] - S->pi[s];
        parent[s] = nsrow > nscol ? col[S->s[S->pi[s] + nscol]] : -1;
        first[s] = s;
    }
    for (int64_t s = 0; s < ns; s++) {
        if (parent[s] < 0) { nroot++; b = s; continue; }
        if (parent[s] <= s) goto done;           /* not topological: no split */
        nch[parent[s]]++;
        if (first[s] < first[parent[s]]) first[parent[s]] = first[s];
    }
    /* postordered: every subtree is the range [first[s], s] */
    {
        int64_t *size = col;                       /* n >= ns: reuse col */
        for (int64_t s = 0; s < ns; s++) size[s] = 1;
        for (int64_t s = 0; s < ns; s++)
            if (parent[s] >= 0) size[parent[s]] += size[s];
        for (int64_t s = 0; s < ns; s++)
            if (size[s] != s - first[s] + 1) goto done;
    }
    /* down the chain of single children from the one root, to the first
     * supernode with two or more: its subtrees split between the threads,
     * the chain is the top */
    if (nroot != 1) goto done;
    while (nch[b] == 1) b--;                /* in postorder the child is b-1 */
    if (nch[b] < 2) goto done;
    {
        /* the children of b in order; their subtrees tile [0, b).  The
         * split at the child boundary nearest half of L's entries */
        double tot = 0.0, acc = 0.0, best = HUGE_VAL;
        for (int64_t s = 0; s < b; s++) tot += rd_super_entries(S, s);
        for (int64_t s = 0; s < b; s++) {
            acc += rd_super_entries(S, s);
            if (parent[s] == b && s + 1 < b && fabs(2.0 * acc - tot) < best) {
                best = fabs(2.0 * acc - tot);
                S->split = s + 1;
            }
        }
        S->top = b;
    }
done:
    pz_free(c, parent);
    pz_free(c, first);
    pz_free(c, nch);
    pz_free(c, col);
    if (st != PZ_OK || S->split == 0) {
        S->top = ns;
        S->split = 0;
    }
    return st;
}
