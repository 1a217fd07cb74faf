/* rt_sim.h: the closed-loop simulation -- the target-side loop (rt_loop)
 * running a controller against the plant simulator through a simulated
 * HAL with the hardware signal chain, fault injection, the log and the
 * metrics fixed in the sim issue.
 *
 * One control period k (t = k T), in the order the hardware has:
 *   1. shaker force w over the period's sub-steps (the excitations);
 *   2. sample every plant sensor, y = C x + D u[k-1] + F w(kT), through the
 *      ADC chain (noise, clip, quantize); measurement points m = Cm x;
 *   3. injected faults change what the controller's HAL read returns (NaN,
 *      stuck, a forced value, a lost read) or skip the tick (overrun);
 *   4. the loop ticks (rt_loop_tick): output, clip, write through the DAC
 *      and amplifier (what is applied is held by the plant), update;
 *   5. the plant advances one period.  A skipped tick (overrun) leaves the
 *      previous command held one more period, as on the hardware, and the
 *      next wait reports one missed tick.
 * Control is off (u = 0) until cfg.control_on, then on.
 *
 * Metrics (sim issue, fixed before any result was seen): RMS over the 2 s
 * before switch-on, [t_on - 2, t_on), against RMS over [t_on + 1, t_on + 3)
 * after it, at the feedback sensor (their ratio: amplitude_ratio), at every
 * other sensor and at every measurement point; RMS of the control voltage
 * over the same after-window and its peak over [t_on, end); saturation
 * count; fault counters; the closed-loop spectral radius of the plant
 * (truth) with the controller (rt_closed_loop_radius).
 */
#ifndef RT_SIM_H
#define RT_SIM_H

#include <stdint.h>

#include "core/ctx.h"
#include "core/dense.h"
#include "runtime/rt_loop.h"
#include "runtime/rt_plant.h"
#include "runtime/rt_signal.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Fault injection at the HAL of the controller's sensors / the clock. */
enum {
    RT_INJ_NAN = 0,      /* the read returns NaN on the channel              */
    RT_INJ_STUCK = 1,    /* the read repeats the channel's last value        */
    RT_INJ_VALUE = 2,    /* the read returns 'value' (e.g. beyond a rail)    */
    RT_INJ_DROP = 3,     /* the read fails (a lost sample)                   */
    RT_INJ_OVERRUN = 4,  /* the tick is missed (the loop does not run)       */
    RT_INJ_SHAKE = 5     /* an extra shaker force 'value' (N), e.g. to
                            saturate the actuator                            */
};

typedef struct rt_inject {
    int kind;            /* RT_INJ_*                                         */
    int channel;         /* controller input (0-based); -1: every channel   */
    double t0, t1;       /* active for t0 <= t < t1 (s)                     */
    double value;        /* RT_INJ_VALUE, RT_INJ_SHAKE                      */
} rt_inject;

typedef struct rt_sim_cfg {
    double T;                   /* control period (s)                       */
    double duration;            /* simulated time (s)                       */
    double control_on;          /* switch-on time (s); >= duration: never   */
    rt_chain chain;
    int nexc;
    rt_excitation *exc;         /* prepared by rt_sim_run (state mutated)   */
    int ninj;
    const rt_inject *inj;
    uint64_t seed;              /* ADC noise                                */
    int ny, nu;                 /* controller inputs and outputs            */
    int sensor[RT_MAX_NY];      /* plant output of controller input j       */
    int actuator[RT_MAX_NU];    /* plant input of controller output i       */
    long stuck_samples, max_dropped, recover_samples;
    int safe_policy;
    int log;                    /* 1: keep the per-tick log                 */
} rt_sim_cfg;

/* Defaults: T 1 ms, 10 s, on at 5 s, chain defaults, no excitation,
 * loop defaults (rt_loop_cfg_default), log on. */
void rt_sim_cfg_default(rt_sim_cfg *cfg);

typedef struct rt_sim_log {
    long n;                     /* ticks                                    */
    int nw, ny, nu, nm;         /* plant sizes (all channels logged)        */
    double T;
    double *w;                  /* n x nw shaker force (N), row per tick    */
    double *y;                  /* n x ny ADC readings (V)                  */
    double *u;                  /* n x nu applied patch volts               */
    double *m;                  /* n x nm measurement points (m)            */
    uint32_t *flags;            /* n loop flags of the tick                 */
} rt_sim_log;

void rt_sim_log_free(pz_ctx *c, rt_sim_log **log);

/* Run the simulation (see the top).  The plant is reset first.  *log (may
 * be NULL when cfg->log is 0) gets the log (rt_sim_log_free); *loop (may
 * be NULL) the final loop state with its counters.  PZ_ERR_INPUT for bad
 * settings (naming the sim.* key), PZ_ERR_NOMEM. */
int rt_sim_run(pz_ctx *c, const rt_sim_cfg *cfg, rt_plant *p,
               const rt_ctrl *ctrl, rt_sim_log **log, rt_loop *loop);

typedef struct rt_metrics {
    int ny, nm, fb;             /* fb: plant output of the feedback sensor  */
    double t_on;
    double *y_before, *y_after, *y_ratio;   /* ny each                       */
    double *m_before, *m_after, *m_ratio;   /* nm each                       */
    double amplitude_ratio;     /* y_ratio[fb]                              */
    double u_rms, u_peak;       /* controller outputs (patch V), max over
                                   channels                                 */
    long sat_ticks;             /* ticks with RT_F_SAT                      */
} rt_metrics;

/* Metrics of a log (windows above).  PZ_ERR_INPUT when control_on < 2 s or
 * the run ends before control_on + 3 s ("sim.duration").  Allocates the
 * arrays (rt_metrics_free). */
int rt_metrics_compute(pz_ctx *c, const rt_sim_log *log,
                       const rt_sim_cfg *cfg, int fb, rt_metrics *mt);
void rt_metrics_free(pz_ctx *c, rt_metrics *mt);

/* RMS of column j of an n x ncol row-major log over ticks [k0, k1). */
double rt_log_rms(const double *v, int ncol, int j, long k0, long k1);

/* Spectral radius of the sampled plant (model m, period T) in closed loop
 * with the controller (Ac, Bc, Cc, Dc) (the design's form, unsaturated):
 * the held input makes y[k] = C x[k] + D u[k-1], so the closed-loop state
 * is [x; s; u[k-1]].  sensor/actuator map controller channels to plant
 * channels.  *rho gets max |lambda|.  PZ_ERR_INPUT for mismatched sizes,
 * PZ_ERR_NUMERIC when the eigenvalue solver fails. */
int rt_closed_loop_radius(pz_ctx *c, const rt_model *m, double T,
                          const pz_mat *Ac, const pz_mat *Bc,
                          const pz_mat *Cc, const pz_mat *Dc,
                          const int *sensor, const int *actuator,
                          double *rho);

#ifdef __cplusplus
}
#endif
#endif /* RT_SIM_H */
