/* rd_internal.h: what the files of the reduce module share.
 *
 *   shifted.c   A = K - s M as a new symmetric CSC (lower), y = A x
 *   factor.c    CHOLMOD supernodal LL' of an SPD matrix, solves
 *   inertia.c   number of negative eigenvalues of a symmetric matrix
 *               (sequential MUMPS LDL')
 *   lanczos.cpp shift-invert Lanczos (Spectra) on an rd_factor
 *
 * Nothing here appears in a public header: CHOLMOD and MUMPS types stay
 * inside factor.c and inertia.c.
 */
#ifndef RD_INTERNAL_H
#define RD_INTERNAL_H

#include <stdint.h>

#include "core/ctx.h"
#include "core/dense.h"
#include "core/mm.h"
#include "core/case.h"
#include "core/stage.h"
#include "core/yaml.h"
#include "reduce/ss.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Mode pictures: mode_<k>.png of the first RD_PICTURES modes
 * (reduce/modeview.h), for piezoshell reduce and piezoshell-mpi. */
#define RD_PICTURES 6
/* The manifest's list of them: data.mode_view.pictures, the npng names
 * mode_<number[i]>.png, and data.mode_view.pictures_skipped when npng is 0
 * (gnuplot missing or failed).  PZ_ERR_NOMEM (stage.c). */
int rd_pictures_manifest(pz_ctx *c, pz_ynode *man, const int *number,
                         int npng);

/* What to change when the model does not fit (core/mem.h). */
#define RD_MEM_HINT "fewer DOFs (a coarser mesh), fewer modes " \
    "(reduce.modes), or a machine with more memory"

/* ---- shifted.c ------------------------------------------------------- */

/* A = K - s M, both symmetric lower CSC of the same size n; the result is a
 * new symmetric lower CSC on the union of the patterns (rows sorted).
 * Allocates *A (free with rd_sparse_free).  PZ_ERR_NOMEM. */
int rd_shifted_new(pz_ctx *c, const pz_sparse *K, const pz_sparse *M,
                   double s, pz_sparse **A);
/* Free a pz_sparse made by this module (also one built by hand in tests). */
void rd_sparse_free(pz_ctx *c, pz_sparse **A);
/* y = A x for a symmetric lower CSC (the mirrored upper part included), or
 * a general one.  x: n, y: m (overwritten). */
void rd_sparse_mv(const pz_sparse *A, const double *x, double *y);
/* Y = A X for b vectors stored row-major (interleaved: X[i b + c] is
 * entry i of vector c), one pass over A; A symmetric lower CSC or general,
 * m x n; X: n x b, Y: m x b (overwritten). */
void rd_sparse_mm_rm(const pz_sparse *A, int b, const double *X, double *Y);
/* The width (>= b) at which rd_sparse_mm_rm has a vectorized kernel: 4, 8,
 * 16, 24 or 32 for b up to 32, else b. */
int rd_sparse_mm_width(int b);
/* Y = A X and, Z not NULL, Z = |A| |X| in the same pass over A, for k
 * column-major vectors: column q of Y, Z (n x k,
 * overwritten) from column cols[q] of X (cols NULL: column q), A square,
 * through the row-major kernels in chunks of RD_MM_CHUNK columns
 * (workspace 2 or 3 n RD_MM_CHUNK doubles).  PZ_ERR_NOMEM. */
#define RD_MM_CHUNK 32
int rd_sparse_mm(pz_ctx *c, const pz_sparse *A, int k, const double *X,
                 const int *cols, double *Y, double *Z);
/* V(:, 0:l) <- V(:, 0:m) S(:, 0:l) in place (n x m column-major, S m x m,
 * l <= m), RD_BLOCK_ROWS rows at a time through chunk (RD_BLOCK_ROWS x l
 * doubles): a rotation of a basis that takes no second n x l block
 * (block.c). */
#define RD_BLOCK_ROWS 4096
void rd_block_rotate(int n, int m, int l, double *V, const double *S,
                     double *chunk);
/* Check the layout of a pz_sparse: square n x n, symmetric lower storage,
 * p monotone, rows sorted in range, values finite.  what names the matrix
 * in the message ("K").  PZ_ERR_INPUT. */
int rd_sparse_check(pz_ctx *c, const pz_sparse *A, const char *what);

/* ---- factor.c -------------------------------------------------------- */

typedef struct rd_factor rd_factor;

/* Supernodal Cholesky A = L L' (CHOLMOD, int64) of the SPD matrix A
 * (symmetric lower CSC, kept by reference only during the call).  When A is
 * not positive definite: PZ_ERR_NUMERIC, *bad_col (may be NULL) set to the
 * 0-based original column at which the factorization broke down, and NO
 * message recorded: the caller words it (it knows what the matrix is).
 * PZ_ERR_NOMEM. */
int rd_factor_new(pz_ctx *c, const pz_sparse *A, rd_factor **F,
                  int64_t *bad_col);
/* x = A^{-1} b for nrhs right-hand sides (n x nrhs, column-major); x and b
 * may not overlap.  PZ_ERR_NOMEM. */
int rd_factor_solve(rd_factor *F, const double *b, double *x, int nrhs);
/* The half solves, with A(p, p) = L L' (p = rd_factor_perm):
 * RD_SOLVE_L: x = L^{-1} b, RD_SOLVE_LT: x = L^{-T} b, both in the permuted
 * order (no permutation applied); RD_SOLVE_A: x = A^{-1} b. */
enum { RD_SOLVE_A = 0, RD_SOLVE_L = 1, RD_SOLVE_LT = 2 };
int rd_factor_solve_sys(rd_factor *F, int sys, const double *b, double *x,
                        int nrhs);
/* The fill-reducing permutation p (n entries: row k of L L' is row p[k] of
 * A), or NULL for the natural order. */
const int64_t *rd_factor_perm(const rd_factor *F);
/* Nonzeros of L (for memory reports), and the order of A. */
double rd_factor_nnz(const rd_factor *F);
int64_t rd_factor_n(const rd_factor *F);
void rd_factor_free(pz_ctx *c, rd_factor **F);
/* Which code solves blocks of RD_SOLVE_A: -1 (the default) the fastest
 * this CPU has (rd_super_kernel), 0 CHOLMOD always, or an RD_SIMD_*
 * kernel where it serves (for tests and benchmarks).  Returns the previous
 * setting. */
int rd_factor_set_kernel(rd_factor *F, int kernel);
/* The threads of the kernels' block solves: 2 (the default when OpenBLAS
 * runs 2 or more) or 1; returns the previous setting.  rd_factor_threads:
 * what the solves will use (1 also when L's tree has no split). */
int rd_factor_set_threads(rd_factor *F, int threads);
int rd_factor_threads(const rd_factor *F);
/* 1 if blocks of p right-hand sides go to a supersolve.c kernel (then
 * rd_factor_solve_rm serves them), else 0. */
int rd_factor_rm_served(const rd_factor *F, int p);
/* The half solves and the full one of rd_factor_solve_sys, in place on a
 * row-major block X (n x p, row i the p values of unknown i) in L's
 * permuted order (RD_SOLVE_A included: no permutation applied), where
 * rd_factor_rm_served(F, p); else PZ_ERR_INTERNAL. */
int rd_factor_solve_rm(rd_factor *F, int sys, double *X, int p);

/* ---- supersolve.c ---------------------------------------------------- */

/* CHOLMOD's supernodal L as plain arrays (int64 indices): supernode s has
 * columns super[s] .. super[s+1]-1, rows s[pi[s] .. pi[s+1]-1] (its own
 * columns first) and the column-major values x[px[s] ..]. */
typedef struct rd_super {
    int64_t nsuper;
    const int64_t *super, *pi, *px, *s;
    const double *x;
    /* two threads (rd_super_plan): supernodes [0, split) on one, [split,
     * top) on the other (disjoint subtrees), [top, nsuper) the chain above
     * them; T: the second thread's updates of the chain's rows, Tp
     * right-hand sides wide.  threads < 2 or split = 0: one thread. */
    int64_t top, split;
    int threads, Tp;
    double *T;
} rd_super;
/* The split of the supernodal tree for two threads: below the chain of
 * single children from the root, the subtrees of its first branching
 * supernode in two parts of about equal entries of L (top and split set;
 * split = 0 when the tree is a chain or not postordered).  n: the order
 * of L.  PZ_ERR_NOMEM. */
int rd_super_plan(pz_ctx *c, rd_super *S, int64_t n);
/* The stored entries of supernode s (its dense nsrow x nscol block). */
static inline double rd_super_entries(const rd_super *S, int64_t s)
{
    return (double)(S->pi[s + 1] - S->pi[s]) *
           (double)(S->super[s + 1] - S->super[s]);
}
/* The instruction sets with kernels of their own (supersolve.c, and the
 * sparse products of shifted.c), compiled where GCC or Clang target
 * x86-64 and chosen at run time: 1 if this CPU (and this build) has
 * level, else 0. */
#if defined(__GNUC__) && defined(__x86_64__)
#define RD_SIMD_X86 1
#define RD_SIMD_AVX512_ATTR __attribute__((target("avx512f")))
#define RD_SIMD_AVX2_ATTR __attribute__((target("avx2,fma")))
#endif
enum { RD_SIMD_AVX512 = 1, RD_SIMD_AVX2 = 2 };
int rd_simd_supported(int level);
/* The highest level the kernels may use from now on: RD_SIMD_AVX512 (the
 * default: any), RD_SIMD_AVX2 (not AVX-512) or 0 (the baseline code and
 * CHOLMOD only), so that tests reach every variant.  Returns the previous
 * cap.  Not thread-safe: a process-wide setting. */
int rd_simd_cap(int level);
/* The highest level this CPU has under the cap (AVX-512 first), or 0. */
int rd_simd_best(void);
/* The kernel (an RD_SIMD_* level) for blocks of p right-hand sides here
 * (p = 8 or 16, AVX-512 first), or 0 where CHOLMOD's solve is faster. */
int rd_super_kernel(int p);
/* X <- L^{-1} X (sys RD_SOLVE_L), L^{-T} X (RD_SOLVE_LT) or (L L')^{-1} X
 * (RD_SOLVE_A) in place, X row-major n x p (row i holds the p values of
 * unknown i, in L's permuted order), with the given kernel; -1 (and X
 * untouched) when the kernel does not serve p here. */
int rd_super_solve(const rd_super *S, int kernel, int sys, int p, double *X);

/* ---- inertia.c ------------------------------------------------------- */

/* *neg = number of negative eigenvalues of the symmetric matrix A
 * (symmetric lower CSC), counted as the negative pivots of MUMPS's LDL'
 * (INFOG(12)) -- Sylvester's law of inertia.  A singular A (a zero pivot)
 * is PZ_ERR_NUMERIC: shift the count point.  PZ_ERR_NOMEM. */
int rd_inertia_count(pz_ctx *c, const pz_sparse *A, int64_t *neg);

/* ---- lanczos.cpp ----------------------------------------------------- */

typedef struct rd_lanczos_in {
    rd_factor *F;             /* factorization of K - sigma M              */
    const pz_sparse *M;       /* mass matrix (symmetric lower)             */
    double sigma;             /* the shift of F, rad^2/s^2                 */
    int nev;                  /* eigenpairs wanted (1 <= nev < n)          */
    int ncv;                  /* Lanczos basis (nev < ncv <= n)            */
    double tol;               /* Spectra's relative tolerance on Ritz values */
    int maxit;                /* restarts                                  */
    const pz_mat *defl;       /* n x k M-orthonormal vectors deflated out,
                                 or NULL                                   */
    const pz_mat *Mdefl;      /* M * defl (n x k), or NULL                 */
    int block;                /* 0: single-vector Spectra (lanczos.cpp);
                                 p > 0: block Lanczos in blocks of p
                                 (block.c), ncv then the largest basis     */
} rd_lanczos_in;

/* The nev eigenvalues of K phi = lambda M phi nearest sigma (largest
 * theta = 1/(lambda - sigma)) with K - sigma M = F = P' L L' P, by
 * Spectra's SymEigsSolver on C = L^{-1} P M P' L^{-T} (phi = P' L^{-T} y);
 * with defl the operator is (I - Q Q') C (I - Q Q'), Q = orth(L^{-1} P M
 * defl), so the deflated vectors' eigenvalues are mapped to 0 and not found
 * again.
 * lambda (nev) ascending, *V a new n x nconv matrix (orthonormal in
 * K - sigma M, phi' (K - sigma M) phi = 1; the caller's Rayleigh-Ritz
 * normalizes in M), *nconv converged pairs (<= nev), *nops operator applications,
 * *t_solve the seconds spent in them (the rest is Spectra's own work).
 * Spectra's exceptions are caught here: PZ_ERR_NOMEM for std::bad_alloc,
 * PZ_ERR_INTERNAL otherwise; a solve failure keeps its status. */
int rd_lanczos_run(pz_ctx *c, const rd_lanczos_in *in, double *lambda,
                   pz_mat **V, int *nconv, long *nops, double *t_solve);

/* ---- modes.c --------------------------------------------------------- */

/* The shift of rd_modes_compute: o->sigma, or automatic (see modes.h),
 * from rmax = max K_jj/M_jj and the band edge lam_b (rad^2/s^2; for a
 * band selection). */
double rd_modes_shift(const rd_modes_opts *o, double rmax, double lam_b);
/* How many of the lowest modes the selection needs (*want), with nb the
 * inertia count below the band edge for a band (else unused):
 * PZ_ERR_INPUT for an empty band or more modes than an n-DOF model
 * gives. */
int rd_modes_want(pz_ctx *c, const rd_modes_opts *o, int n, long nb,
                  int *want);
/* Which of the nf pairs found (lam ascending, complete below the count
 * point by the inertia count cnt) the selection of o keeps: keep[0..*r)
 * (indices into lam), and *nrigid rigid-body modes (|lambda| <= 1e-12
 * rmax, rmax = max K_jj/M_jj).  PZ_WARNING when a count cuts a degenerate
 * pair (both kept); PZ_ERR_INPUT for a negative eigenvalue or rigid-body
 * modes in a model not declared free.  Shared by rd_modes_compute and
 * piezoshell-mpi. */
int rd_modes_keep(pz_ctx *c, const rd_modes_opts *o, const double *lam,
                  int nf, long cnt, double rmax, int *keep, int *r,
                  int *nrigid);
/* lambda, or exactly 0 for a rigid-body mode (|lambda| <= 1e-12 rmax: the
 * solver's value there is rounding noise of either sign). */
double rd_modes_rigid_zero(double lambda, double rmax);

/* ---- stage.c --------------------------------------------------------- */

/* The damping options of the case's reduce.damping for r modes: one ratio
 * (default 0.01), a list of ratios (entries beyond it repeat the last),
 * or rayleigh (RD_DAMP_MATRIX; the caller sets o->Dd or projects its own
 * damping matrix).  have_dd: a Rayleigh damping matrix exists; no_dd says
 * why not in the message.  *zetas: a new array for a list (free it),
 * else NULL.  PZ_ERR_INPUT naming the case file and line, PZ_ERR_NOMEM. */
int rd_damping_opts(pz_ctx *c, const pz_case *cs, int r, int have_dd,
                    const char *no_dd, rd_ss_opts *o, double **zetas);
/* Write the state-space files of ss and freq_hz of md under prefix ("" or
 * "truth/") of the stage folder being written. */
int rd_write_ss(pz_ctx *c, pz_stage_writer *w, const char *prefix,
                const rd_modes *md, const rd_ss *ss);

/* ---- block.c --------------------------------------------------------- */

/* The same contract as rd_lanczos_run, by block Lanczos with thick
 * restarts in blocks of in->block vectors (CHOLMOD's multiple-right-hand-
 * side solves, BLAS 3 orthogonalization): the nev largest theta of the
 * same operator C (or its deflated form), basis at most in->ncv vectors
 * (raised to nev + 2 p, a multiple of p, and kept below n - p), at most
 * in->maxit restarts, Spectra's convergence test with in->tol.
 * PZ_ERR_INTERNAL when n is too small for the block size (the caller
 * chooses the single-vector path there), PZ_ERR_NUMERIC when no direction
 * is left to extend the basis, PZ_ERR_NOMEM; a solve failure keeps its
 * status. */
typedef struct rd_block_next {
    pz_mat *Z;                /* n x p: P' L^{-T} W, W the residual block   */
    pz_mat *B;                /* p x k: R S(last p rows, 1:k)               */
    double *theta;            /* k Ritz values theta_j = 1/(lambda_j - sigma) */
} rd_block_next;

/* next (may be NULL): for the undeflated operator (in->defl NULL) the
 * step of inverse iteration the Krylov relation gives without a solve:
 * C V = V H + W R E' makes C y_j = theta_j y_j + W b_j for the Ritz
 * vectors, so (K - sigma M)^{-1} M Phi = Phi diag(theta) + Z B, to the
 * relation's rounding, at the cost of p more back-solves in the final
 * L^{-T}.  Left zero when deflated; free with rd_block_next_free. */
int rd_block_run(pz_ctx *c, const rd_lanczos_in *in, double *lambda,
                 pz_mat **V, int *nconv, long *nops, double *t_solve,
                 rd_block_next *next);
void rd_block_next_free(pz_ctx *c, rd_block_next *next);

#ifdef __cplusplus
}
#endif
#endif /* RD_INTERNAL_H */
