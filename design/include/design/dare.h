/* dare.h: the discrete algebraic Riccati equation of the LQ design (2.8)
 * and of the steady-state Kalman filter (2.12):
 *
 *     A' P A - P - A' P B (R + B' P B)^-1 B' P A + Q = 0,
 *     K = (R + B' P B)^-1 B' P A,  u = -K x,  A - B K stable.
 *
 * Two solvers, each the other's cross-check:
 *  - DSN_DARE_QZ: the ordered generalized Schur (QZ) method on the extended
 *    (van Dooren) pencil
 *        [A 0 B; -Q I 0; 0 0 R] - z [I 0 0; 0 A' 0; 0 -B' 0],
 *    balanced by a symplectic (x, costate) power-of-two scaling derived from
 *    dgebal, compressed to 2n x 2n by a QR of the input columns, reduced by
 *    dgges and reordered by dtgsen (|z| < 1 first); P = U21 U11^-1.
 *  - DSN_DARE_SDA: the structure-preserving doubling algorithm (E. K.-W.
 *    Chu, H.-Y. Fan, W.-W. Lin, "A structure-preserving doubling algorithm
 *    for continuous-time algebraic Riccati equations", Linear Algebra Appl.
 *    396, 2005, and its discrete form, Chu et al. 2004), quadratically
 *    convergent, with G = B R^-1 B'.
 * Every solution is checked: relative residual, symmetry, definiteness,
 * closed-loop spectral radius, and a condition estimate (see dsn_dare_info).
 */
#ifndef DSN_DARE_H
#define DSN_DARE_H

#include "core/ctx.h"
#include "core/dense.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum { DSN_DARE_QZ = 0, DSN_DARE_SDA = 1 } dsn_dare_method;

typedef struct dsn_dare_opts {
    dsn_dare_method method; /* preferred solver                            */
    int balance;            /* QZ: symplectic balancing (1, the default)    */
    int crosscheck;         /* when the other solver runs: 2 always; 1 (the
                               default) when the preferred one fails a
                               check, its a-posteriori error estimate gives
                               fewer than warn_digits digits, or its
                               residual is above 1e-12; 0 only when the
                               preferred one fails (the fallback)          */
    int sda_maxit;          /* SDA iterations (0: 60)                       */
    double warn_digits;     /* warn when the gain has fewer digits (0: 8)   */
    double max_residual;    /* refuse a larger relative residual (0: 1e-3)  */
    const char *what;       /* name of the equation in messages, e.g.
                               "LQ Riccati equation (2.8)"; NULL: "DARE"   */
    const char *what_Q;     /* names of Q and R in messages ("design.Q")    */
    const char *what_R;
} dsn_dare_opts;

/* Defaults (QZ, balanced, cross-check when needed: crosscheck = 1). */
void dsn_dare_opts_init(dsn_dare_opts *o);

typedef struct dsn_dare_info {
    dsn_dare_method method; /* solver whose P was returned                  */
    int fallback;           /* 1: the preferred solver failed (warning);
                               2: its residual was > 10x the other's and
                               > 1e-13, so the other's P was taken        */
    int newton_steps;       /* 1: a residual above 1e-12 was reduced by one
                               Newton (Kleinman-Hewer) step on the solver's
                               P, X - Acl' X Acl = Res(P), P + X           */
    double residual;        /* ||Res(P)||_F / ||P||_F                       */
    double asymmetry;       /* max|P - P'| / max|P| before symmetrizing      */
    double min_eig, max_eig;/* extreme eigenvalues of P                     */
    double cond_P;          /* max_eig / min_eig (inf when min_eig <= 0)    */
    double cond;            /* relative condition estimate of the DARE      */
    double sep_inv;         /* ||Omega^-1||_2 of X -> X - Acl' X Acl       */
    double spectral_radius; /* max |eig(A - B K)|                           */
    double error_estimate;  /* a-posteriori relative error estimate:
                               the norm-wise bound ||Omega^-1|| ||Res|| /
                               ||P|| (at least cond eps; in the scaling of
                               the condition estimate), or, when that
                               bound leaves fewer than warn_digits digits,
                               the relative gain change of one Newton step
                               computed in the eigenbasis of A - BK
                               (newton_estimate = 1)                      */
    int newton_estimate;    /* 1: error_estimate is the Newton gain change */
    double digits;          /* estimated correct significant digits of K:
                               -log10 max(QZ/SDA gain difference, residual)
                               when the other solver ran; -log10 max(
                               error_estimate, residual) when it did not */
    int sda_iterations;     /* doubling steps (when SDA ran)                */
    double qz_residual;     /* residual of each solver (-1: did not run,    */
    double sda_residual;    /*  inf: failed)                                */
    double crosscheck_diff; /* ||K_qz - K_sda||_F / ||K||_F (-1: none)      */
    char qz_failure[200];   /* why QZ failed ("" when it did not)           */
    char sda_failure[200];
} dsn_dare_info;

/* Solve the DARE for A (n x n), B (n x m), Q (n x n, symmetric PSD), R
 * (m x m, symmetric PD).  *P (n x n, symmetric) and *K (m x n, may be NULL)
 * are allocated (caller frees).  info (may be NULL) gets the checks.
 * Returns PZ_OK, or PZ_WARNING (with a line in c->warnings) when the
 * solution is ill-conditioned (fewer than warn_digits digits in K), its
 * residual exceeds 1e-10, or the preferred solver failed and the other one
 * was used.  Errors: PZ_ERR_INPUT for a Q that is not symmetric PSD, an R
 * that is not symmetric PD, non-finite data, mismatched sizes (named with
 * what_Q / what_R); PZ_ERR_NUMERIC when no solver produced a stabilizing,
 * symmetric PSD solution with a residual below max_residual (the message
 * gives both solvers' reasons and the spectral radius); PZ_ERR_NOMEM. */
int dsn_dare_solve(pz_ctx *c, const pz_mat *A, const pz_mat *B,
                   const pz_mat *Q, const pz_mat *R, const dsn_dare_opts *o,
                   pz_mat **P, pz_mat **K, dsn_dare_info *info);

/* Relative residual ||A'PA - P - A'PB (R + B'PB)^-1 B'PA + Q||_F / ||P||_F
 * of a given P.  Allocates nothing it keeps. */
int dsn_dare_residual(pz_ctx *c, const pz_mat *A, const pz_mat *B,
                      const pz_mat *Q, const pz_mat *R, const pz_mat *P,
                      double *rel);

/* K = (R + B'PB)^-1 B'PA (m x n), allocated. */
int dsn_dare_gain(pz_ctx *c, const pz_mat *A, const pz_mat *B,
                  const pz_mat *R, const pz_mat *P, pz_mat **K);

/* PBH test of (A, B) at the eigenvalues of A with |lambda| >= 1 - 1e-9
 * (unstable or on the unit circle): *ok = 1 when rank [A - lambda I, B] = n
 * at all of them (B's columns normalized first; rank decided at
 * 1e3 eps max(1, ||A||_F)).  Otherwise *ok = 0 and *lre, *lim get the
 * offending eigenvalue, *smin the smallest singular value found.  For
 * detectability of (C, A) pass A' and C'.  Allocates nothing it keeps. */
int dsn_pbh_stabilizable(pz_ctx *c, const pz_mat *A, const pz_mat *B,
                         int *ok, double *lre, double *lim, double *smin);

/* Closed-loop cost J = trace(X), X = Acl' X Acl + Q + K' R K, Acl = A - BK
 * (the LQ cost (2.8) without the 1/2, summed over unit initial states):
 * the measure to compare gains of ill-conditioned problems.  Solved by
 * Stein doubling in extended precision (__float128 where the compiler has
 * it, else long double) from the double data, because for the companion
 * designs the sum loses every digit in double.  PZ_ERR_NUMERIC when Acl is
 * not stable. */
int dsn_lq_cost(pz_ctx *c, const pz_mat *A, const pz_mat *B, const pz_mat *Q,
                const pz_mat *R, const pz_mat *K, double *J);

#ifdef __cplusplus
}
#endif
#endif /* DSN_DARE_H */
