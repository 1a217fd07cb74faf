/* rt_refctrl.h: a reference controller in double with the generated API's
 * contract, for developing and testing the runtime module before (and
 * besides) the generated code.  NOT the acceptance path: the sim stage runs
 * the emitted codegen/<prefix>/ folder itself.
 *
 * The brief's CONTROLLER FORM (design/ artifacts Ac Bc Cc Dc Bcu):
 *     u[k]   = Cc s[k] + Dc y[k]                               (output)
 *     s[k+1] = Ac s[k] + Bc y[k] + Bcu (u_app[k] - u[k])       (update)
 * so that with u_app = u it is the LTI controller and under saturation the
 * estimator sees the applied value (anti-windup through Bcu).
 */
#ifndef RT_REFCTRL_H
#define RT_REFCTRL_H

#include "core/ctx.h"
#include "core/dense.h"
#include "runtime/rt_loop.h"

typedef struct rt_refctrl {
    int nx, ny, nu;
    pz_mat *Ac, *Bc, *Cc, *Dc, *Bcu;
    double *s, *s_new, *u;          /* state, workspace, last output */
} rt_refctrl;

/* Load Ac Bc Cc Dc Bcu .mtx from a design/ folder.  Allocates *r. */
int rt_refctrl_load(pz_ctx *c, const char *design_dir, rt_refctrl **r);
void rt_refctrl_free(pz_ctx *c, rt_refctrl **r);
void rt_refctrl_reset(rt_refctrl *r);
void rt_refctrl_output(rt_refctrl *r, const double *y, double *u);
void rt_refctrl_update(rt_refctrl *r, const double *y, const double *u_app);
/* Fill an rt_ctrl adapter for the loop. */
void rt_refctrl_ops(rt_refctrl *r, rt_ctrl *ops);

#endif /* RT_REFCTRL_H */
