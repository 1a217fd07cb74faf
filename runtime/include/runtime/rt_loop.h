/* rt_loop.h: the target-side fixed-rate control loop, its HAL interface
 * and its fault handling.  C99, no heap, no stdio, no libm, no host
 * dependency: the same file runs in the host simulator, on the Linux
 * real-time harness and on a microcontroller.
 *
 * One tick of the loop (rt_loop_tick), in this order:
 *   1. read the sensors (hal.read); a read that fails is a dropped sample;
 *   2. check every sensor sample: NaN (float builds), outside the valid
 *      range (at or beyond the ADC rails), stuck (bit-identical to the
 *      previous sample for cfg.stuck_samples ticks in a row);
 *   3. in normal operation: u = controller output(y) right after sampling
 *      (ctrl.output), clipped to [u_min, u_max] (saturation), written
 *      (hal.write, which reports the value actually applied: the DAC code
 *      and the amplifier limit), then ctrl.update(y, u_applied), so that
 *      the estimator and the anti-windup see what the actuator did;
 *   4. in the safe state: u = 0 is written and the controller is not
 *      updated (its state is frozen: a NaN or a rail value must not enter
 *      it); after cfg.recover_samples consecutive good ticks the loop
 *      leaves the safe state and, with RT_SAFE_RESET, resets the controller
 *      (ctrl.reset) so that it starts from zero as at switch-on, rather
 *      than from an estimate that is stale by the length of the fault.
 * When the controller's status word shows a bit of ctrl.reset_mask after
 * an update (the generated fixed-point code saturated a state store: the
 * disturbance exceeded the bound its scaling was made for, and the state
 * no longer means anything), the loop resets the controller at once
 * (RT_F_CTRL | RT_F_CRESET, counted in ctrl_resets) and control goes on
 * from a zero state.
 * Then the caller waits for the next tick (hal.wait, in rt_loop_run); a
 * wait that reports missed ticks is an overrun: counted and flagged, the
 * loop continues at the next tick (no catch-up burst of I/O).  The missed
 * ticks are handled as dropped samples whose command could not be
 * written: while control is on, the controller is stepped once per missed
 * tick (ctrl.output, then ctrl.update with the held sample and the command
 * the actuator still holds), so that its internal model keeps time with
 * the plant instead of slipping 2 pi f T in phase per tone (cfg.step_missed;
 * off for a lock-step plant, whose time waits for the controller).  An
 * overrun that
 * missed more than cfg.max_missed ticks (the process was descheduled for
 * that long: the controller's state is as stale as after a drop-out) is
 * treated as a drop-out: RT_F_DROPOUT, the safe state, and the same
 * recovery.
 *
 * A dropped sample (hal.read fails) holds the last good sample for up to
 * cfg.max_dropped consecutive ticks (the controller runs on it); more in a
 * row is a fault (safe state).  Every condition sets a sticky bit in
 * flags (cleared only by rt_loop_clear_flags) and a live bit in active.
 *
 * The loop is disabled (control off: u = 0, controller not stepped) until
 * rt_loop_enable; enabling resets the controller.
 */
#ifndef RT_LOOP_H
#define RT_LOOP_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* The sample type of the loop: double unless the build defines RT_REAL
 * (float on an FPU-single target such as the Cortex-M4F).  The host side
 * (simulator, stage) is built with double. */
#ifndef RT_REAL
#define RT_REAL double
#endif
typedef RT_REAL rt_real;

#define RT_MAX_NY 16   /* sensors the loop handles                          */
#define RT_MAX_NU 16   /* actuators                                         */

/* Status bits (flags: sticky; active: this tick). */
enum {
    RT_F_NAN = 1u << 0,        /* a sensor sample was NaN                   */
    RT_F_RANGE = 1u << 1,      /* a sensor sample at or beyond a rail       */
    RT_F_STUCK = 1u << 2,      /* a sensor repeated its sample too long     */
    RT_F_DROPPED = 1u << 3,    /* a sensor read failed (sample held)        */
    RT_F_DROPOUT = 1u << 4,    /* more than max_dropped reads in a row      */
    RT_F_SAT = 1u << 5,        /* an actuator command was clipped           */
    RT_F_OVERRUN = 1u << 6,    /* a tick was missed                         */
    RT_F_SAFE = 1u << 7,       /* the loop is (was) in the safe state       */
    RT_F_CTRL = 1u << 8,       /* the controller's status word was nonzero  */
    RT_F_WRITE = 1u << 9,      /* an actuator write failed                  */
    RT_F_CRESET = 1u << 10     /* the controller was reset (reset_mask)     */
};

/* What happens to the controller state when the loop leaves the safe
 * state (while in it the state is always frozen). */
enum { RT_SAFE_RESET = 0, RT_SAFE_FREEZE = 1 };

/* The hardware: the target, the Linux harness or the simulator fills it. */
typedef struct rt_hal {
    void *user;
    /* Sample every sensor: y[0..ny) in volts at the ADC input.  Returns 0,
     * or nonzero when the sample is lost (y untouched). */
    int (*read)(void *user, rt_real *y);
    /* Write every actuator: u[0..nu) commanded patch volts; u_applied gets
     * the values actually applied (after DAC quantization and amplifier
     * limit).  Returns 0, or nonzero when the write failed. */
    int (*write)(void *user, const rt_real *u, rt_real *u_applied);
    /* Block until the next tick.  Returns the number of ticks missed since
     * the last call (0: on time), or a negative value on failure. */
    long (*wait)(void *user);
} rt_hal;

/* The controller: an adapter over the generated <prefix>_* API (or any
 * controller with the same contract), in volts at its boundary. */
typedef struct rt_ctrl {
    void *s;                                  /* controller state          */
    int ny, nu;
    void (*reset)(void *s);
    void (*output)(void *s, const rt_real *y, rt_real *u);
    void (*update)(void *s, const rt_real *y, const rt_real *u_applied);
    uint32_t (*status)(const void *s);        /* may be NULL               */
    uint32_t reset_mask;    /* status bits that mean the controller state is
                               no longer valid (a fixed-point state store
                               saturated): the loop then resets it         */
} rt_ctrl;

typedef struct rt_loop_cfg {
    int ny, nu;                     /* <= RT_MAX_NY, RT_MAX_NU               */
    rt_real y_min[RT_MAX_NY];       /* valid sample y_min < y < y_max (V):   */
    rt_real y_max[RT_MAX_NY];       /*  the ADC rails are out of range       */
    rt_real u_min[RT_MAX_NU];       /* actuator limits (patch V)             */
    rt_real u_max[RT_MAX_NU];
    long stuck_samples;             /* identical samples = stuck; 0: off     */
    long max_dropped;               /* dropped reads held before a fault     */
    long max_missed;                /* ticks one overrun may miss before the
                                       controller state counts as stale (a
                                       drop-out: safe state); 0: never      */
    int step_missed;                /* 1: step the controller through missed
                                       ticks (the plant's time ran on); 0:
                                       count only (a lock-step plant that
                                       waited for the controller)           */
    long recover_samples;           /* good ticks before leaving safe state  */
    int safe_policy;                /* RT_SAFE_RESET or RT_SAFE_FREEZE       */
} rt_loop_cfg;

typedef struct rt_loop {
    rt_loop_cfg cfg;
    rt_hal hal;
    rt_ctrl ctrl;
    int enabled;                    /* control on                            */
    int safe;                       /* in the safe state                     */
    uint32_t flags;                 /* sticky RT_F_* bits                    */
    uint32_t active;                /* RT_F_* bits of the last tick          */
    rt_real y[RT_MAX_NY];           /* the sample the controller used        */
    rt_real y_good[RT_MAX_NY];      /* last good sample (held when dropped)  */
    rt_real y_prev[RT_MAX_NY];      /* previous raw sample (stuck detection) */
    long same[RT_MAX_NY];           /* ticks the sample has repeated         */
    long dropped_run;               /* consecutive dropped reads             */
    long good_run;                  /* consecutive good ticks in safe state  */
    rt_real u_cmd[RT_MAX_NU];       /* controller output, before clipping    */
    rt_real u[RT_MAX_NU];           /* written (clipped) command             */
    rt_real u_applied[RT_MAX_NU];   /* what the HAL says was applied         */
    /* counters since rt_loop_init */
    long ticks, nan_count, range_count, stuck_count, dropped_count;
    long dropout_count, sat_count, overrun_count, safe_entries, safe_ticks;
    long write_failures, ctrl_resets;
} rt_loop;

/* Initialize L with cfg, hal and ctrl (copied).  The loop starts disabled.
 * Returns 0, or -1 when a size exceeds the RT_MAX_* limits, ctrl's sizes
 * differ from cfg's, a function pointer is missing, or a range is empty. */
int rt_loop_init(rt_loop *L, const rt_loop_cfg *cfg, const rt_hal *hal,
                 const rt_ctrl *ctrl);

/* Switch control on (resets the controller) or off (u = 0). */
void rt_loop_enable(rt_loop *L, int on);

/* One tick: read, check, output, clip, write, update (see the top).
 * Returns the RT_F_* bits of this tick. */
uint32_t rt_loop_tick(rt_loop *L);

/* Account for the result of hal.wait (missed ticks, or < 0 on failure):
 * count and flag it, step the controller through the missed ticks, or
 * enter the safe state when more than cfg.max_missed were missed (see the
 * top). */
void rt_loop_waited(rt_loop *L, long missed);

/* Run n ticks: tick, then wait, n times.  Returns the sticky flags. */
uint32_t rt_loop_run(rt_loop *L, long n);

/* Clear the sticky flags (not the counters). */
void rt_loop_clear_flags(rt_loop *L);

/* Default configuration for ny sensors and nu actuators: ranges [-10, 10]
 * V and [-200, 200] V, stuck after 200 samples, 2 dropped samples held,
 * an overrun of more than 50 ticks a drop-out, missed ticks stepped
 * through, 100 good ticks to recover, RT_SAFE_RESET. */
void rt_loop_cfg_default(rt_loop_cfg *cfg, int ny, int nu);

#ifdef __cplusplus
}
#endif
#endif /* RT_LOOP_H */
