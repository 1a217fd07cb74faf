/* truth.h: the designed controller against the truth model (spillover
 * check).
 *
 * The design model keeps the few modes the tones need; reduce/truth/ has
 * every mode up to truth_fmax and the static correction of the rest in D.
 * Modes the design leaves out can be destabilized by the controller
 * (spillover).  dsn_truth_loop closes the loop of the truth plant,
 * discretized exactly with a zero-order hold (2.1)-(2.2), and the
 * controller (Ac, Bc, Cc, Dc), with the sample taken before the actuator
 * write as the sim stage does, so that the truth D acts through the held
 * input:
 *     y[k]    = C x[k] + D u[k-1]
 *     u[k]    = Cc s[k] + Dc y[k]
 *     x[k+1]  = Phi x[k] + Gamma u[k],   s[k+1] = Ac s[k] + Bc y[k]
 * Closed-loop state [x; u[k-1]; s]:
 *     [Phi + G Dc C,  G Dc D,  G Cc]
 *     [Dc C,          Dc D,    Cc  ]
 *     [Bc C,          Bc D,    Ac  ]
 */
#ifndef DSN_TRUTH_H
#define DSN_TRUTH_H

#include "core/ctx.h"
#include "core/dense.h"
#include "design/controller.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct dsn_truth_result {
    double rho;        /* spectral radius of the closed loop above           */
    double re, im;     /* the pole of largest modulus (im >= 0)              */
    double freq_hz;    /* its frequency |arg z| / (2 pi T), Hz               */
    int unstable;      /* poles with |z| >= 1                                */
    int n;             /* truth plant states                                 */
    int ncl;           /* closed-loop states (n + nu + controller states)    */
} dsn_truth_result;

/* Spectral radius of truth plant + controller (see above).  A (n x n), B
 * (n x m), C (p x n), D (p x m, or NULL for 0): the truth model of
 * reduce/truth/; iu[0..nu-1] the chosen columns of B (actuators),
 * iy[0..ny-1] the chosen rows of C (sensors), as in the design; T > 0 the
 * sample time, s; k the controller (k->nu == nu, k->ny == ny).  Fills *r;
 * allocates nothing that outlives the call.  Returns PZ_OK (whether the
 * loop is stable or not: the caller decides), PZ_ERR_INPUT for sizes that do
 * not match or a channel index out of range ("reduce/truth" named),
 * PZ_ERR_NUMERIC (eigenvalues), PZ_ERR_NOMEM. */
int dsn_truth_loop(pz_ctx *c, const pz_mat *A, const pz_mat *B,
                   const pz_mat *C, const pz_mat *D, const int *iu, int nu,
                   const int *iy, int ny, double T, const dsn_controller *k,
                   dsn_truth_result *r);

#ifdef __cplusplus
}
#endif
#endif /* DSN_TRUTH_H */
