/* lqg.h: the LQ gain of the design model (2.8-2.9) and the Kalman
 * estimator (2.10-2.12).
 *
 * Estimator forms (do not confuse them):
 *  - CURRENT estimator (2.10), the one the controller uses:
 *        x_bar[k] = Phi x_hat[k-1] + Gamma u[k-1]
 *        x_hat[k] = x_bar[k] + Lest (y[k] - C x_bar[k])
 *    with Lest = P C' Rv^-1 = M C' (C M C' + Rv)^-1 (2.11), M the a-priori
 *    and P the a-posteriori covariance (2.12).
 *  - PREDICTOR form (python-control's dlqe, MATLAB's kalman 'delayed'):
 *        x_bar[k+1] = Phi x_bar[k] + Gamma u[k] + Lp (y[k] - C x_bar[k]),
 *    Lp = Phi Lest.  Offered by dsn_kalman_predictor_gain only.
 * Process noise enters through Eps (the disturbance input of (2.1)) with
 * covariance Qw; measurement noise has covariance Rv (V^2).
 */
#ifndef DSN_LQG_H
#define DSN_LQG_H

#include "core/ctx.h"
#include "core/dense.h"
#include "design/dare.h"

#ifdef __cplusplus
extern "C" {
#endif

/* LQ gain (2.8-2.9) of the design model: P from the DARE of (Phi_d,
 * Gamma_d, Q, R), L = (R + Gd' P Gd)^-1 Gd' P Phi_d (nu x nd), L1 = first n
 * columns (plant states), L2 = the rest (internal model).  *P, *L, *L1,
 * *L2 allocated (each pointer may be NULL if not wanted, except L).
 * Returns the status of dsn_dare_solve (PZ_OK, PZ_WARNING, errors). */
int dsn_lq_gain(pz_ctx *c, const pz_mat *Phi_d, const pz_mat *Gamma_d,
                const pz_mat *Q, const pz_mat *R, int n,
                const dsn_dare_opts *o, pz_mat **P, pz_mat **L, pz_mat **L1,
                pz_mat **L2, dsn_dare_info *info);

/* Steady-state CURRENT-estimator gain (2.11) from the filter DARE
 *     M = Phi M Phi' - Phi M C' (C M C' + Rv)^-1 C M Phi' + Eps Qw Eps'
 * (the fixed point of (2.12)): Lest = M C' (C M C' + Rv)^-1 (n x ny),
 * P = (I - Lest C) M.  Phi n x n, C ny x n, Eps n x nw, Qw nw x nw
 * (symmetric PSD), Rv ny x ny (symmetric PD).  *M and *P may be NULL.
 * Errors as dsn_dare_solve, with Qw/Rv named "design.Qw"/"design.Rv". */
int dsn_kalman_steady(pz_ctx *c, const pz_mat *Phi, const pz_mat *C,
                      const pz_mat *Eps, const pz_mat *Qw, const pz_mat *Rv,
                      const dsn_dare_opts *o, pz_mat **Lest, pz_mat **M,
                      pz_mat **P, dsn_dare_info *info);

/* PREDICTOR gain Lp = Phi Lest (see above). */
int dsn_kalman_predictor_gain(pz_ctx *c, const pz_mat *Phi,
                              const pz_mat *Lest, pz_mat **Lp);

/* The time-varying recursion (2.11)-(2.12) for nsteps steps from the
 * a-priori covariance M0 (n x n), with the a-posteriori update in Joseph
 * form P = (I - K C) M (I - K C)' + K Rv K' (symmetric PSD in rounding).
 * On return *Lest is the gain Lest[nsteps-1] and *M the a-priori
 * covariance M[nsteps] (both allocated; *P, may be NULL, the last P).
 * For simulation and analysis; the controller uses the steady state. */
int dsn_kalman_recursion(pz_ctx *c, const pz_mat *Phi, const pz_mat *C,
                         const pz_mat *Eps, const pz_mat *Qw,
                         const pz_mat *Rv, const pz_mat *M0, int nsteps,
                         pz_mat **Lest, pz_mat **M, pz_mat **P);

#ifdef __cplusplus
}
#endif
#endif /* DSN_LQG_H */
