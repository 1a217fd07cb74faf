/* ss.h: modal damping and the state-space model of the reduced structure
 * (eq. 1.3, 1.5-1.8), with an optional static correction.
 *
 * With the r retained modes Phi_r (n x r, Phi_r' M Phi_r = I,
 * Phi_r' K Phi_r = Omega_r = diag(omega_i^2)) and x = [z_r; dz_r/dt] (1.5):
 *   A = [0 I; -Omega_r -Delta_r]          (2r x 2r)               (1.6-1.7)
 *   B = [0; Phi_r' Bu],  E = [0; Phi_r' Ew]
 *   C = [Cy Phi_r, 0],   Cm = [Cm_fe Phi_r, 0]                    (1.8)
 *   D = 0, F = 0, or with the static correction (residual flexibility of
 *   the truncated modes)
 *     D = Cy G Bu,  F = Cy G Ew,
 *     G = K^{-1} - Phi_r Omega_r^{-1} Phi_r'                 (K nonsingular)
 *     G = (K - s M)^{-1} - Phi_r (Omega_r - s I)^{-1} Phi_r'  (free: s < 0)
 *   computed with a CHOLMOD factorization of K itself, or of K - s M when
 *   the structure is free (K singular); the second is the exact residual of
 *   the shifted flexibility, so the static response of each truncated mode
 *   is weighted 1/(omega_i^2 - s) instead of 1/omega_i^2 (relative error
 *   |s| / omega_i^2, small for a shift well below the truncated modes).
 * Damping: Delta_r = diag(2 zeta_i omega_i) for modal damping (one ratio for
 * all modes or one per mode), or Delta_r = Phi_r' Dd Phi_r (1.3) for fe's
 * damping matrix (Rayleigh alpha M + beta K makes it diagonal); its
 * diagonal gives the reported ratios zeta_i = Delta_ii / (2 omega_i)
 * (0 for a rigid-body mode).
 * Units: u in the units of Bu's columns (V), w in Ew's (N), y in Cy's rows
 * (V or C), z in sqrt(kg) m (mass-normalized modal coordinates).
 */
#ifndef RD_SS_H
#define RD_SS_H

#include "core/ctx.h"
#include "core/dense.h"
#include "core/mm.h"
#include "reduce/modes.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
    RD_DAMP_ZETA = 0,        /* one ratio zeta for every mode              */
    RD_DAMP_ZETAS = 1,       /* one ratio per retained mode                */
    RD_DAMP_MATRIX = 2       /* Delta = Phi' Dd Phi (fe's Rayleigh Dd)     */
} rd_damp_kind;

typedef struct rd_ss_opts {
    rd_damp_kind damping;    /* kind of damping                            */
    double zeta;             /* ZETA: ratio, >= 0                           */
    const double *zetas;     /* ZETAS: r ratios, >= 0                       */
    int nzetas;              /* ZETAS: entries (must be r)                  */
    const pz_sparse *Dd;     /* MATRIX: n x n symmetric lower, N s/m        */
    int static_correction;   /* 1: residual flexibility in D and F          */
    int free;                /* 1: K singular (free structure): the static
                                correction uses K - sigma M                */
    double sigma;            /* free: the shift (< 0); 0: modes->sigma      */
} rd_ss_opts;

/* Defaults: ZETA 0.01, no static correction, not free. */
void rd_ss_opts_init(rd_ss_opts *o);

typedef struct rd_ss {
    int r, nx;               /* modes, states (2r)                          */
    int nu, nw, ny, nm;      /* inputs, disturbances, outputs, measurements */
    pz_mat *A, *B, *E;       /* nx x nx, nx x nu, nx x nw                   */
    pz_mat *C, *D, *F;       /* ny x nx, ny x nu, ny x nw                   */
    pz_mat *Cm;              /* nm x nx (0 x nx when no measurement points) */
    pz_mat *Delta;           /* r x r modal damping matrix, 1/s             */
    double *zeta;            /* r damping ratios                            */
    int static_correction;   /* 1 when D, F hold the residual flexibility   */
    double sc_shift;         /* 0: G from K; s < 0: G from K - s M          */
} rd_ss;

/* Build the state-space model above.  K, M: n x n (symmetric lower), used
 * only for the static correction (may be NULL without it).  Bu: n x nu,
 * Ew: n x nw (NULL: nw = 0), Cy: ny x n, Cm: nm x n (NULL: nm = 0).  *ss is
 * new (rd_ss_free).  Status: PZ_ERR_INPUT for sizes that do not match, a
 * negative or non-finite damping ratio, a ZETAS list whose length is not r,
 * a missing Dd, K singular in a structure not declared free (naming the
 * DOF); PZ_ERR_NUMERIC for a failed solve; PZ_ERR_NOMEM. */
int rd_ss_build(pz_ctx *c, const pz_sparse *K, const pz_sparse *M,
                const rd_modes *modes, const pz_mat *Bu, const pz_mat *Ew,
                const pz_mat *Cy, const pz_mat *Cm, const rd_ss_opts *o,
                rd_ss **ss);

void rd_ss_free(pz_ctx *c, rd_ss **ss);

#ifdef __cplusplus
}
#endif
#endif /* RD_SS_H */
