/* analysis.h: closed-loop analysis of a design (issue 5, item 6).
 *
 *  - poles of the design-model loop Phi_d - Gamma_d L and of plant plus
 *    controller; the separation check (plant + controller poles = LQ poles
 *    U estimator poles eig(Phi (I - Lest C)));
 *  - gain, phase and disk margins at the plant input, loop at a time, from
 *    a frequency sweep of the loop transfer Lo(z) = -K(z) P(z) (negative
 *    feedback convention; K the controller y -> u, P the plant u -> y):
 *    channel i sees l_i = 1/[(I + Lo)^-1]_ii - 1; balanced (sigma = 0) disk
 *    margin alpha_i = 1 / max_w |1/(1 + l_i) - 1/2| (Seiler, Packard,
 *    Gahinet, "An introduction to disk margins", IEEE Control Systems 2020),
 *    and the full-block multi-loop disk margin 1/max_w sigma_max(S - I/2);
 *  - frequency responses from each disturbance to each sensor, open loop
 *    C (zI - Phi)^-1 Eps (+ F) and closed loop, and the attenuation
 *    |closed| / |open| at each design tone.
 * Frequencies in Hz, z = e^{j 2 pi f T}.
 */
#ifndef DSN_ANALYSIS_H
#define DSN_ANALYSIS_H

#include "core/ctx.h"
#include "core/dense.h"
#include "core/yaml.h"
#include "design/controller.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Plant + controller, state [x; s]:
 *   Acl = [Phi + Gamma Dc C, Gamma Cc; Bc C, Ac]
 *   Bw  = [Eps + Gamma Dc F; Bc F],  Cw = [C, 0],  Dw = F
 * (y = C x + F w; F may be NULL for zero).  All four allocated. */
int dsn_closed_loop(pz_ctx *c, const pz_mat *Phi, const pz_mat *Gamma,
                    const pz_mat *Eps, const pz_mat *C, const pz_mat *F,
                    const dsn_controller *k, pz_mat **Acl, pz_mat **Bw,
                    pz_mat **Cw, pz_mat **Dw);

/* |G(e^{j 2 pi f T})| entries of the discrete system (A, B, Cm, D) at
 * f Hz into mag (p x m, column-major).  D may be NULL. */
int dsn_freq_mag(pz_ctx *c, const pz_mat *A, const pz_mat *B,
                 const pz_mat *Cm, const pz_mat *D, double T, double f,
                 double *mag);

typedef struct dsn_margin {
    double gm_up_db, f_gm_up;    /* gain increase to instability (dB, Hz);
                                    inf when the phase never crosses -180  */
    double gm_low_db, f_gm_low;  /* gain decrease to instability (<= 0 dB) */
    double pm_deg, f_pm;         /* smallest phase margin and where        */
    double disk_alpha, f_disk;   /* balanced disk margin and where         */
    double disk_gm_db, disk_pm_deg; /* its gain and phase variations       */
} dsn_margin;

typedef struct dsn_tone_att {
    double freq_hz;
    int sensor, dist;            /* 0-based                                */
    double open_loop, closed_loop, ratio;
} dsn_tone_att;

typedef struct dsn_analysis {
    double T;
    int nd;  double *dm_re, *dm_im;   /* eig(Phi_d - Gamma_d L)           */
    double rho_design;
    int ncl; double *cl_re, *cl_im;   /* eig(Acl), plant + controller     */
    double rho_closed, rho_estimator, separation_error;
    double rho_controller;            /* max |eig(Ac)|                    */
    int ctrl_unstable;                /* eigenvalues of Ac with |z| > 1 +
                                         1e-9 (besides the internal model) */
    int nu; dsn_margin *margin;       /* per actuator channel             */
    double mimo_disk_alpha;
    int natt; dsn_tone_att *att;      /* per tone, sensor and disturbance  */
    double max_ratio;                 /* worst attenuation ratio           */
    int nf, ny, nw;                   /* sweep: nf frequencies             */
    double *f;                        /* nf, Hz                            */
    double *ol, *cl;                  /* nf x (ny nw): |G| open / closed   */
} dsn_analysis;

/* Run the analysis of a design (inputs as produced by the design stage;
 * F may be NULL; freqs the design tones, ntones).  Allocates *a
 * (dsn_analysis_free).  PZ_ERR_NUMERIC when the nominal closed loop is not
 * stable (which the design must never produce). */
int dsn_analysis_run(pz_ctx *c, const pz_mat *Phi, const pz_mat *Gamma,
                     const pz_mat *Eps, const pz_mat *C, const pz_mat *F,
                     const pz_mat *Phi_d, const pz_mat *Gamma_d,
                     const pz_mat *L, const pz_mat *Lest,
                     const dsn_controller *k, const double *freqs, int ntones,
                     double T, dsn_analysis **a);
void dsn_analysis_free(pz_ctx *c, dsn_analysis **a);

/* The analysis as a YAML mapping (new tree; pz_ynode_free it). */
int dsn_analysis_yaml(pz_ctx *c, const dsn_analysis *a, pz_ynode **node);

#ifdef __cplusplus
}
#endif
#endif /* DSN_ANALYSIS_H */
