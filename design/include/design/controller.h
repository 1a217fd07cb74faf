/* controller.h: the whole compensator from the sensor voltages y to the
 * actuator voltages u in one discrete state space, assembled directly (no
 * transfer function), in THE CONTROLLER FORM of the team brief:
 *
 *   controller state s[k] = [x_bar[k]; xa[k]]   (n estimator states, then
 *                                                the internal-model states)
 *   Cc  = [-L1 (I - Lest C), -L2]          Dc = -L1 Lest
 *   A0  = [Phi (I - Lest C), 0; 0, Phi_a]   B0 = [Phi Lest; Gamma_a]
 *   Bcu = [Gamma; 0]
 *   Ac  = A0 + Bcu Cc,   Bc = B0 + Bcu Dc
 *   u[k] = Cc s[k] + Dc y[k]    (= -L1 x_hat[k] - L2 xa[k], (2.9)-(2.10))
 *   s[k+1] = A0 s[k] + B0 y[k] + Bcu u_app[k]
 *          = Ac s[k] + Bc y[k] + Bcu (u_app[k] - u[k])
 * where u_app is the value the actuator actually applied (saturation).
 */
#ifndef DSN_CONTROLLER_H
#define DSN_CONTROLLER_H

#include "core/ctx.h"
#include "core/dense.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct dsn_controller {
    int n_est;     /* estimator states (plant order n)                      */
    int n_im;      /* internal-model states (ny s)                          */
    int ny, nu;    /* controller inputs (sensors), outputs (actuators)      */
    pz_mat *Ac, *Bc, *Cc, *Dc, *Bcu;  /* the controller (see above)         */
    pz_mat *A0, *B0;                  /* the pieces before closing Bcu      */
} dsn_controller;

/* Assemble the controller from the plant (Phi n x n, Gamma n x nu, C
 * ny x n), the internal model (Phi_a na x na, Gamma_a na x ny), the LQ gain
 * L (nu x (n + na)) and the steady-state current-estimator gain Lest
 * (n x ny).  Allocates *k (dsn_controller_free).  Returns PZ_OK,
 * PZ_ERR_INPUT on mismatched sizes, PZ_ERR_NOMEM. */
int dsn_controller_build(pz_ctx *c, const pz_mat *Phi, const pz_mat *Gamma,
                         const pz_mat *C, const pz_mat *Phi_a,
                         const pz_mat *Gamma_a, const pz_mat *L,
                         const pz_mat *Lest, dsn_controller **k);
void dsn_controller_free(pz_ctx *c, dsn_controller **k);

#ifdef __cplusplus
}
#endif
#endif /* DSN_CONTROLLER_H */
