/* design.h: the whole design of the paper's section 2 (eq. 2.1-2.12) from a
 * reduced continuous model to the controller, as one call:
 *
 *   select the actuator columns of B and sensor rows of C by channel name,
 *   ZOH (2.1-2.2) -> internal model (2.3-2.5) -> design model (2.6-2.7)
 *   -> LQ gain (2.8-2.9) -> Kalman current estimator (2.10-2.12)
 *   -> controller (Ac Bc Cc Dc Bcu) -> analysis,
 *
 * with every input checked and every numerical result checked where it is
 * made.  Used by the 'design' stage (design/stage.h) and by the tests.
 */
#ifndef DSN_DESIGN_H
#define DSN_DESIGN_H

#include "core/ctx.h"
#include "core/dense.h"
#include "design/analysis.h"
#include "design/controller.h"
#include "design/dare.h"
#include "design/intmodel.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The reduced model (reduce/ artifacts, (1.7)-(1.8)): continuous
 * x' = A x + B u + E w, y = C x + D u + F w.  D and F may be NULL (zero). */
typedef struct dsn_model {
    const pz_mat *A, *B, *E, *C, *D, *F;
    int nu, ny;                       /* columns of B, rows of C            */
    const char *const *input_names;   /* nu channel names ("A2R"), or NULL  */
    const char *const *output_names;  /* ny channel names ("S2L"), or NULL  */
    const char *where;                /* where the model came from, for
                                         messages ("out/funnel/reduce")     */
} dsn_model;

/* A weight from the case file: identity, a number times identity, a
 * diagonal (n values), or a full symmetric matrix (n*n values,
 * column-major). */
typedef enum {
    DSN_W_IDENTITY = 0, DSN_W_SCALAR, DSN_W_DIAG, DSN_W_FULL
} dsn_weight_kind;
typedef struct dsn_weight {
    dsn_weight_kind kind;
    double s;                         /* DSN_W_SCALAR                        */
    const double *v;                  /* DSN_W_DIAG / DSN_W_FULL values      */
    int nv;
} dsn_weight;

typedef struct dsn_options {
    double T;                         /* sample time, s (> 0)               */
    const char *const *actuators;     /* channel names (or "u3" by index)    */
    int nact;
    const char *const *sensors;
    int nsens;
    const double *freq_hz;            /* design tones, Hz                    */
    const char *const *freq_where;    /* their positions for messages
                                         ("case.yaml:7:17"), or NULL         */
    const char *T_where;              /* the position of T, or NULL          */
    const int *mult;                  /* multiplicities (NULL: all 1)        */
    int ntones;
    dsn_im_form form;                 /* rotation (default) or companion    */
    dsn_weight Q, R, Qw, Rv;          /* LQ (2.8) and Kalman weights         */
    dsn_dare_method solver;           /* preferred DARE solver               */
    double im_rtol;                   /* eig(Phi_a) tolerance (0: 1e-6)      */
    int analysis;                     /* 1: run the analysis (default 1)     */
} dsn_options;

/* Defaults: T = 1e-3, rotation, Q = I, R = 10 (the paper), Qw = 1,
 * Rv = 1e-6 V^2, QZ, analysis on. */
void dsn_options_init(dsn_options *o);

typedef struct dsn_design {
    double T;
    int n, nu, ny, nw;                /* plant order (of the estimator:
                                         n_model + nu with held_input),
                                         chosen channels                    */
    int n_model;                      /* order of the reduced model         */
    int held_input;                   /* 1: D != 0 between the channels: the
                                         plant state is [x; u[k-1]] (y[k] is
                                         sampled before u[k] is written, so
                                         D acts through the held input):
                                         Phi = [Phi_zoh 0; 0 0], Gamma =
                                         [Gamma_zoh; I], Eps = [Eps_zoh; 0],
                                         Cy = [C D]                         */
    int *iu, *iy;                     /* chosen columns of B / rows of C     */
    pz_mat *Phi, *Gamma, *Eps;        /* (2.2): Gamma of the chosen inputs
                                         (augmented when held_input)        */
    pz_mat *Cy, *Fy;                  /* chosen rows of C and F (Fy or NULL) */
    dsn_intmodel *im;                 /* (2.3)-(2.5)                         */
    pz_mat *Phi_d, *Gamma_d;          /* (2.7)                               */
    pz_mat *Q, *R, *Qw, *Rv;          /* the weights as used                 */
    pz_mat *P, *L, *L1, *L2;          /* (2.8)-(2.9)                          */
    dsn_dare_info lq;
    pz_mat *Lest, *M, *Pk;            /* (2.11), a-priori / a-posteriori     */
    dsn_dare_info kf;
    dsn_controller *ctrl;             /* THE CONTROLLER FORM                 */
    dsn_analysis *an;                 /* NULL when not asked for             */
} dsn_design;

/* Run the design.  Allocates *d (dsn_design_free).  Returns PZ_OK or
 * PZ_WARNING (ill-conditioned Riccati solutions: the warnings say how many
 * digits the gains have).  PZ_ERR_INPUT, with a message naming the key or
 * channel: T <= 0; an unknown channel; no actuator/sensor; a tone <= 0 or
 * >= Nyquist, repeated, or one the companion form cannot carry at this T;
 * Q not PSD, R not PD (also Qw, Rv), weights of the wrong size; a
 * non-finite feedthrough D (a finite nonzero D between the chosen channels
 * is carried through the held input, see held_input); an actuator/sensor
 * choice or
 * tone that leaves the design model unstabilizable or the plant
 * undetectable (PBH test, naming the channels and the frequency); a sample
 * time at which no stabilizing gain can be computed (naming design.T).
 * PZ_ERR_NUMERIC for numerical failures no input explains. */
int dsn_design_run(pz_ctx *c, const dsn_model *m, const dsn_options *o,
                   dsn_design **d);
void dsn_design_free(pz_ctx *c, dsn_design **d);

/* Expand a weight to an n x n matrix ('what' names it in messages:
 * "design.Q").  PZ_ERR_INPUT for a wrong count or a non-finite value. */
int dsn_weight_matrix(pz_ctx *c, const dsn_weight *w, int n,
                      const char *what, pz_mat **M);

#ifdef __cplusplus
}
#endif
#endif /* DSN_DESIGN_H */
