/* rt_plant.h: the plant simulator -- a reduced (truth) state-space model
 * discretized exactly and advanced at the control rate or faster.
 *
 * Model (paper eq. 1.7-1.8, reduce/ and reduce/truth/ artifacts):
 *     x' = A x + B u + E w,   y = C x + D u + F w,   m = Cm x
 * x = [z; dz/dt] modal (1.5), u patch volts (nu), w shaker force (nw),
 * y ADC-input volts (ny), m measurement-point displacements (nm, m).
 *
 * Discretization: exact zero-order hold (2.1-2.2) over a sub-step
 * h = T / substeps by the Van Loan block exponential (design's dsn_zoh):
 *     x(t + h) = Phi_h x(t) + Gamma_h u + Eps_h w,
 * exact for u and w constant over the sub-step.  The actuator command is
 * held over the whole control period T (the DAC is a ZOH); the disturbance
 * is held over each sub-step, so substeps > 1 samples the shaker signal
 * faster than the controller.
 *
 * Sampling order (the hardware's, not an algebraic loop): at tick k the
 * sensors are sampled first, y[k] = C x[k] + D u[k-1] + F w(kT), with the
 * still-held previous command u[k-1]; then the new command u[k] is written
 * and held over [kT, (k+1)T).  So a nonzero D acts through the held u[k-1].
 *
 * Mismatch: rt_model_perturb scales every modal frequency by (1 + p)
 * (stiffness by (1 + p)^2, damping term 2 zeta w by (1 + p), zeta kept).
 */
#ifndef RT_PLANT_H
#define RT_PLANT_H

#include "core/ctx.h"
#include "core/dense.h"

#ifdef __cplusplus
extern "C" {
#endif

/* A continuous state-space model (owned matrices). */
typedef struct rt_model {
    int nx, nu, nw, ny, nm;
    pz_mat *A, *B, *E, *C, *D, *F, *Cm;   /* F, Cm may be NULL (nw/nm 0) */
} rt_model;

/* Read A B E C D F Cm .mtx from folder dir (reduce/ or reduce/truth/) with
 * core's Matrix Market reader; D and F default to zero when absent, Cm to
 * no measurement points.  Checks the sizes (PZ_ERR_INPUT naming the file
 * and the dimension) and finiteness.  Allocates *m (rt_model_free). */
int rt_model_load(pz_ctx *c, const char *dir, rt_model **m);
void rt_model_free(pz_ctx *c, rt_model **m);

/* Scale every modal frequency of a modal model by (1 + p), |p| < 0.5.
 * PZ_ERR_INPUT when A is not of the modal form [0 I; -Omega -Delta] with
 * diagonal Omega, Delta ("A is not modal"), or p is out of range. */
int rt_model_perturb(pz_ctx *c, rt_model *m, double p);

/* The discrete plant: state, held input, sub-step matrices. */
typedef struct rt_plant {
    int nx, nu, nw, ny, nm;
    int substeps;          /* sub-steps per control period                */
    double T, h;           /* control period, sub-step (s)                */
    pz_mat *Phi, *Gamma, *Eps;    /* sub-step ZOH (nx x nx, nu, nw)       */
    pz_mat *C, *D, *F, *Cm;       /* copies of the output matrices        */
    double *x;             /* state (nx)                                  */
    double *u;             /* held input (nu)                             */
    double *tmp;           /* workspace (nx)                              */
    int *phi_p, *phi_i;    /* Phi's exact nonzeros, compressed by column  */
    double *phi_x;         /*  (a modal Phi has 4 per mode: the step is
                               O(nx), and gives the dense product's bits) */
} rt_plant;

/* Discretize m for control period T (s, > 0) with substeps >= 1 sub-steps.
 * Allocates *p (rt_plant_free).  Errors of dsn_zoh; PZ_ERR_INPUT for bad T
 * or substeps. */
int rt_plant_new(pz_ctx *c, const rt_model *m, double T, int substeps,
                 rt_plant **p);
void rt_plant_free(pz_ctx *c, rt_plant **p);
/* x = 0, u = 0. */
void rt_plant_reset(rt_plant *p);
/* Sample: y = C x + D u_held + F w (w: nw values at the sampling instant,
 * may be NULL for zero), m = Cm x (m may be NULL).  No allocation. */
void rt_plant_sample(const rt_plant *p, const double *w, double *y,
                     double *m);
/* Hold u (nu patch volts) from now on. */
void rt_plant_hold(rt_plant *p, const double *u);
/* Advance one control period with the held u and the disturbance w given
 * per sub-step (w[j * nw + l], j < substeps; NULL for zero). */
void rt_plant_advance(rt_plant *p, const double *w);
/* Advance one sub-step h with the held u and the disturbance ws (nw
 * values, NULL for zero): rt_plant_advance is substeps of these (same
 * bits).  The real-time plant process (rt_hil.h) uses it to change the
 * held u inside a period, at the sub-step a command arrives. */
void rt_plant_step(rt_plant *p, const double *ws);

#ifdef __cplusplus
}
#endif
#endif /* RT_PLANT_H */
