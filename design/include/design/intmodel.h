/* intmodel.h: the additional dynamics (internal model of the sine
 * disturbances, paper eq. 2.3-2.5) and the design model (2.6-2.7).
 *
 * For design tones f_i (Hz) with multiplicities m_i and sample time T the
 * poles are z = e^{+-j theta_i}, theta_i = 2 pi f_i T, and
 *     delta(z) = prod_i (z^2 - 2 cos(theta_i) z + 1)^{m_i}
 *              = z^s + delta_1 z^{s-1} + ... + delta_s,   s = 2 sum m_i  (2.3)
 * Two realizations of one output's internal model (order s, one input):
 *  - DSN_IM_COMPANION: Phi_a, Gamma_a exactly as (2.4): first column
 *    -delta_1..-delta_s, ones on the superdiagonal, Gamma_a = first column.
 *  - DSN_IM_ROTATION: per tone one 2x2 block R(theta) = [cos t, sin t;
 *    -sin t, cos t] with input vector [0; 1]; a tone of multiplicity m is m
 *    such blocks in cascade (block k > 1 is driven by the first state of
 *    block k-1 instead of y), which realizes (z^2 - 2 cos t z + 1)^m.
 * Both are replicated once per controlled output (2.5), output-major:
 * output 1's states first.  The internal model is driven by the measured
 * y[k]: xa[k+1] = Phi_a xa[k] + Gamma_a y[k] (the paper's r - y with r = 0
 * enters with the sign absorbed into L2; see docs/design.md).
 */
#ifndef DSN_INTMODEL_H
#define DSN_INTMODEL_H

#include "core/ctx.h"
#include "core/dense.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum { DSN_IM_ROTATION = 0, DSN_IM_COMPANION = 1 } dsn_im_form;

/* One 2x2 section of the rotation form (or, for the companion form, one
 * tone of one output with the states of that output's companion block). */
typedef struct dsn_im_block {
    double freq_hz;     /* design tone, Hz (exactly as given)               */
    double theta;       /* 2 pi f T, rad per sample                          */
    int tone;           /* index of the tone in the list, 0-based            */
    int section;        /* 0..m-1: position in the cascade of a repeated tone */
    int output;         /* controlled output, 0-based                        */
    int state0, nstates;/* states [state0, state0+nstates) in xa             */
} dsn_im_block;

typedef struct dsn_intmodel {
    dsn_im_form form;
    double T;           /* sample time, s                                    */
    int ntones;         /* distinct tones                                    */
    double *freq_hz;    /* ntones design frequencies, Hz                     */
    int *mult;          /* ntones multiplicities (>= 1)                      */
    int s;              /* order per output, 2 sum mult                      */
    int ny;             /* outputs (replicas)                                */
    double *delta;      /* s+1 coefficients of delta(z), delta[0] = 1 (2.3) */
    pz_mat *Phi_a;      /* (ny s) x (ny s), (2.4)/(2.5) or rotation blocks   */
    pz_mat *Gamma_a;    /* (ny s) x ny                                       */
    int nblocks;
    dsn_im_block *blocks; /* rotation: one per section and output;
                             companion: one per tone and output             */
    double eig_err;     /* max |lambda - e^{j theta}| of eig(Phi_a) matched
                           to the tones (dsn_intmodel_new fills it)          */
    double freq_err_hz; /* max frequency error of eig(Phi_a), Hz             */
    double radius_err;  /* max ||lambda| - 1|                                */
} dsn_intmodel;

/* Build the internal model for ntones tones freq_hz (Hz, each in
 * (0, 1/(2T))), multiplicities mult (NULL: all 1), sample time T (s), ny
 * outputs, in the given form.  Checks eig(Phi_a) against the tones: the
 * eigenvalues must match e^{+-j theta_i} (with multiplicity) to a relative
 * frequency error of at most freq_rtol (<= 0: 1e-6) and a radius error of at
 * most freq_rtol as well; otherwise PZ_ERR_INPUT naming the tone, the error
 * and the sample time (the companion coefficients cannot carry the tones at
 * that rate: use the rotation form).  Allocates *im (dsn_intmodel_free).
 * Returns PZ_OK; PZ_ERR_INPUT for T <= 0, no tones, a tone <= 0 Hz or at or
 * above Nyquist, a repeated tone (use design.multiplicity), a multiplicity
 * < 1, ny < 1; PZ_ERR_NUMERIC; PZ_ERR_NOMEM.  where (NULL, or one string
 * per tone) and T_where (NULL or a string) are the positions of the tones
 * and of T in the caller's input ("case.yaml:7:17"), put into the messages
 * about them. */
int dsn_intmodel_new(pz_ctx *c, dsn_im_form form, const double *freq_hz,
                     const int *mult, int ntones, double T, int ny,
                     double freq_rtol, const char *const *where,
                     const char *T_where, dsn_intmodel **im);
void dsn_intmodel_free(pz_ctx *c, dsn_intmodel **im);

/* Design model (2.7): Phi_d = [Phi 0; Gamma_a C Phi_a], Gamma_d = [Gamma; 0]
 * for the plant (Phi n x n, Gamma n x nu, C ny x n) and the internal model
 * (ny outputs).  Allocates *Phi_d ((n + ny s) square) and *Gamma_d.
 * Returns PZ_OK, PZ_ERR_INPUT for mismatched sizes, PZ_ERR_NOMEM. */
int dsn_design_model(pz_ctx *c, const pz_mat *Phi, const pz_mat *Gamma,
                     const pz_mat *C, const dsn_intmodel *im, pz_mat **Phi_d,
                     pz_mat **Gamma_d);

#ifdef __cplusplus
}
#endif
#endif /* DSN_INTMODEL_H */
