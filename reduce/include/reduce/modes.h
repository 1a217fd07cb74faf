/* modes.h: the lowest modes of K phi = omega^2 M phi (eq. 1.3-1.4), found
 * by shift-invert Lanczos on a CHOLMOD factorization, every one accounted
 * for by an inertia count, every pair checked.
 *
 * rd_modes_compute selects modes by count (the r lowest), by band (all with
 * f < fmax) or by an explicit list of mode numbers (1-based positions in the
 * ascending spectrum), and then
 *   1. factors K - sigma M = L L' (sigma < 0, CHOLMOD supernodal);
 *   2. runs shift-invert Lanczos on the standard form L^{-1} P M P' L^{-T}
 *      of (K - sigma M)^{-1} M: block Lanczos with thick restarts in blocks
 *      of opts.block vectors (block.c, the default), or Spectra's
 *      single-vector SymEigsSolver (lanczos.cpp; opts.block = 0, and models
 *      too small for blocks);
 *   3. counts the eigenvalues below the band edge (or just above the highest
 *      mode wanted) from the inertia of K - s M (sequential MUMPS LDL') and,
 *      when Lanczos found fewer, runs Lanczos again with the found vectors
 *      deflated (at most opts.max_restarts times): a mode still missing is
 *      PZ_ERR_NUMERIC.  Degenerate pairs are therefore found in full;
 *   4. Rayleigh-Ritz on all vectors found (dense dsygvd on Phi' K Phi,
 *      Phi' M Phi): Phi_m' M Phi_m = I, Phi_m' K Phi_m = Omega (1.3);
 *   5. checks every pair: relative residual
 *        ||K phi - lambda M phi|| / (||K phi|| + |lambda| ||M phi||)
 *      (for a rigid-body mode, whose K phi is rounding noise, the backward
 *      error ||K phi - lambda M phi|| / ((||K||_1 + |lambda| ||M||_1)
 *      ||phi||)), and M-orthonormality max |Phi' M Phi - I|; either beyond
 *      opts.tol is PZ_ERR_NUMERIC -- a residual is judged against the
 *      larger of tol and its own rounding floor, 16 eps || |K||phi| +
 *      |lambda| |M||phi| || over the same denominator (the error of
 *      evaluating K phi - lambda M phi at all: it grows with the mesh's
 *      conditioning, 1.4e-6 measured on a 4e5-DOF shell panel).
 * Before the checks, one step of inverse iteration on every vector and a
 * last Rayleigh-Ritz polish the vectors (Spectra's test bounds the residual
 * of the shift-inverted operator, which the high modes' stiffness amplifies
 * in K phi - lambda M phi).
 * A rigid-body mode's eigenvalue (|lambda| <= 1e-12 max K_jj/M_jj) is
 * reported as exactly 0 (what the solver returns there is rounding noise of
 * either sign).
 * Vectors are signed so that their largest-magnitude entry is positive
 * (deterministic artifacts).  Units: K in N/m (generalized), M in kg,
 * lambda = omega^2 in rad^2/s^2, frequencies in Hz.
 */
#ifndef RD_MODES_H
#define RD_MODES_H

/* Block Lanczos (rd_modes_opts.block): automatic block size (the
 * default), the largest accepted, the automatic size for nev pairs and the
 * default basis for nev pairs in blocks of p.  Measured on the funnel
 * refined to 1e5 and 4.1e5 DOF (bench/reduce/funnel.md): the block Krylov
 * space needs more vectors the larger the block (80 / 104 / 176 for 20
 * pairs in blocks of 4 / 8 / 16 without restarts), but a vector of a block
 * solve costs less the wider the block (at 4.1e5 DOF 0.099 / 0.048 / 0.036
 * s against 0.22 s single).  For 20 pairs blocks of 8 take 8.3-8.6 s of
 * Lanczos at 4.1e5 DOF against 11.3-13.8 s in blocks of 4 (at 1e5 DOF the
 * two are within noise, 1.7-1.9 s); for 50 pairs blocks of 8 and 16 are
 * within 10 %.  The basis: 120 vectors for 20 pairs in blocks of 8 (no
 * restart), 152 for 50 (one restart), which rd_modes_compute widens up to
 * 3.5 nev while the basis stays within 0.45 of the bytes of K, M and L
 * (160 at 4.1e5 DOF: 216 vectors instead of 232); the peak memory stays within 2x of
 * K, M and L (1.55x and 1.70x at 4.1e5 DOF). */
#define RD_BLOCK_AUTO (-1)
#define RD_BLOCK_MAX 64
#define RD_BLOCK_SIZE(nev) ((nev) <= 64 ? 8 : 16)
#define RD_BLOCK_NCV(nev, p) \
    (3 * (nev) > (nev) + 20 + 10 * (p) ? 3 * (nev) : (nev) + 20 + 10 * (p))

#include "core/ctx.h"
#include "core/dense.h"
#include "core/mm.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
    RD_SELECT_COUNT = 0,     /* the 'count' lowest modes                     */
    RD_SELECT_BAND = 1,      /* every mode with f < fmax_hz                  */
    RD_SELECT_LIST = 2       /* the modes numbered in list (1-based)         */
} rd_select;

typedef struct rd_modes_opts {
    rd_select select;        /* how modes are chosen                         */
    int count;               /* COUNT: number of lowest modes (>= 1)         */
    double fmax_hz;          /* BAND: band edge, Hz (> 0)                    */
    const int *list;         /* LIST: mode numbers, 1-based, ascending       */
    int nlist;               /* LIST: entries in list                        */
    double sigma;            /* shift, rad^2/s^2, < 0; 0: automatic (below)  */
    double tol;              /* largest relative residual and M-orthonormality
                                error accepted; default 1e-6 (the residual's
                                rounding floor grows with the conditioning:
                                7.7e-8 measured on a 1e5-DOF shell panel)   */
    double lanczos_tol;      /* Spectra's convergence tolerance on the Ritz
                                values; default 1e-10                        */
    int ncv;                 /* Lanczos basis size; 0: max(2 nev + 1, nev + 20)
                                capped at n                                  */
    int maxit;               /* Lanczos restarts per run; default 1000       */
    int block;               /* block size p of the block Lanczos method
                                (reduce/src/block.c); 0: single-vector
                                Spectra (lanczos.cpp); RD_BLOCK_AUTO (the
                                default): RD_BLOCK_SIZE(nev).
                                Models too small for blocks of p (n < nev +
                                3 p) use the single-vector path            */
    int max_restarts;        /* deflated re-runs when the inertia count finds
                                modes Lanczos missed; default 3; 0: none     */
    int free;                /* 1: rigid-body modes are expected (a free or
                                partly free structure); 0: a rigid-body mode
                                is PZ_ERR_INPUT                              */
} rd_modes_opts;

/* Defaults: COUNT of 1, sigma automatic, tol 1e-6, lanczos_tol 1e-10,
 * maxit 1000,
 * max_restarts 3, not free.
 * Automatic sigma: -(2 pi 1 Hz)^2 = -39.48 rad^2/s^2 (structures in SI units
 * have their modes of interest above 1 Hz; K - sigma M then stays well
 * conditioned for free structures, whose rigid-body eigenvalues are
 * rounding noise of order 1e-16 max K_jj/M_jj), or -0.01 (2 pi fmax)^2 for
 * a band below 10 Hz, and never closer to 0 than -1e-10 max_j K_jj / M_jj.
 * Set it (reduce.sigma) when the lowest modes are far above 1 Hz or in
 * other units. */
void rd_modes_opts_init(rd_modes_opts *o);

typedef struct rd_modes {
    int n;                   /* DOFs (rows of Phi)                           */
    int r;                   /* modes kept                                   */
    int *number;             /* r mode numbers, 1-based, in the spectrum     */
    double *lambda;          /* r eigenvalues omega^2, rad^2/s^2, ascending  */
    double *freq_hz;         /* r frequencies sqrt(max(lambda, 0)) / 2 pi, Hz */
    pz_mat *Phi;             /* n x r mass-normalized shapes (Phi_m of 1.4)  */
    double *resid;           /* r relative residuals (see above)             */
    double *resid_floor;     /* r rounding floors of those residuals:
                                16 eps || |K||phi| + |lambda| |M||phi| || over
                                the same denominator                        */
    double max_resid;        /* largest of resid                             */
    double max_floor;        /* largest of resid_floor                       */
    double orth;             /* max |Phi' M Phi - I|                          */
    int nrigid;              /* modes with |lambda| <= 1e-12 max K_jj/M_jj    */
    double sigma;            /* the shift used, rad^2/s^2                    */
    double count_shift;      /* where the inertia was counted, rad^2/s^2     */
    long count_below;        /* eigenvalues below count_shift (inertia)      */
    int nfound;              /* eigenpairs found (>= r; all below count_shift) */
    int nruns;               /* Lanczos runs (1 + deflated re-runs)          */
    int block;               /* block size of the first run (0: single-vector
                                Spectra; see rd_modes_opts.block)           */
    long nops;               /* operator applications (solves with L L')     */
    double factor_nnz;       /* entries of the Cholesky factor               */
    double t_factor;         /* seconds: CHOLMOD analyze + factorize         */
    double t_lanczos;        /* seconds: Lanczos runs                        */
    double t_solve;          /* seconds: of which in the solves with L L'    */
    double t_inertia;        /* seconds: MUMPS inertia counts                */
    double t_total;          /* seconds: the whole call                      */
} rd_modes;

/* Compute the modes of (K, M) selected by o (see the file comment).
 * K, M: n x n, symmetric lower storage (core/mm.h), M positive definite,
 * K positive semi-definite.  *modes is new (rd_modes_free it).
 * Status: PZ_ERR_INPUT for bad options, matrices of the wrong shape,
 * K - sigma M not positive definite (naming the DOF), more modes than the
 * solver can give (at most n - 1), a band with no mode, rigid-body modes in
 * a model not declared free; PZ_ERR_NUMERIC for a missed mode (the inertia
 * count exceeds what Lanczos found after the re-runs), no convergence, a
 * residual or orthonormality check beyond tol; PZ_ERR_NOMEM. */
int rd_modes_compute(pz_ctx *c, const pz_sparse *K, const pz_sparse *M,
                     const rd_modes_opts *o, rd_modes **modes);

/* Check that modes holds every eigenvalue below (2 pi fmax_hz)^2: counts
 * them from the inertia of K - (2 pi fmax)^2 M and compares with the modes'
 * frequencies.  PZ_ERR_NUMERIC "missed mode" when the count is larger;
 * PZ_ERR_INPUT for fmax_hz <= 0. */
int rd_modes_check_band(pz_ctx *c, const pz_sparse *K, const pz_sparse *M,
                        const rd_modes *modes, double fmax_hz);

/* Number of eigenvalues of K phi = lambda M phi below lambda_s
 * (rad^2/s^2), from the inertia of K - lambda_s M (MUMPS).  PZ_ERR_NUMERIC
 * when lambda_s is an eigenvalue to rounding. */
int rd_modes_count_below(pz_ctx *c, const pz_sparse *K, const pz_sparse *M,
                         double lambda_s, long *count);

/* The modes o selects, taken from a set 'all' that holds every mode below
 * its count point (a band result: all->count_shift, all->count_below), so
 * that no new solve is needed: the first 'count' (and the degenerate
 * partners of the last, within the relative gap 1e-6), those below fmax, or
 * the listed numbers.  *sub is new, with the checks of 'all' recomputed over
 * the kept pairs.  Returns PZ_WARNING (and *sub NULL, nothing recorded) when
 * 'all' does not reach far enough: the caller then solves.  PZ_ERR_NOMEM. */
int rd_modes_subset(pz_ctx *c, const rd_modes *all, const rd_modes_opts *o,
                    rd_modes **sub);

void rd_modes_free(pz_ctx *c, rd_modes **modes);

#ifdef __cplusplus
}
#endif
#endif /* RD_MODES_H */
