/* rt_hil.h: hardware in the loop on one Linux machine -- the plant in a
 * separate process on ITS OWN clock, like a rig's I/O board, and the
 * target-side loop (runtime/rt_loop.h) in the calling process on its own
 * clock, connected over UDP on 127.0.0.1 (a lost datagram is a lost
 * sample).
 *
 * The plant process (a fork of the caller: it inherits the discretized
 * plant, the excitations and the signal chain) wakes by clock_nanosleep
 * (CLOCK_MONOTONIC, TIMER_ABSTIME) at every sample time t0 + k T and
 *   1. advances the plant over the period that just ended, sub-step by
 *      sub-step (h = T / substeps), holding at each sub-step the last
 *      command that had ARRIVED by the start of that sub-step (the arrival
 *      time is the kernel's receive timestamp, SO_TIMESTAMPNS): the DAC is
 *      written when the controller's datagram comes, not at the tick;
 *   2. evaluates the shaker force over the next period's sub-steps and
 *      samples every sensor, y = C x + D u_held + F w(kT), through the ADC
 *      chain (noise, clip, quantize), in the same order and with the same
 *      random stream as the lock-step simulation (rt_sim_run), so that
 *      with no control the two give the same bits;
 *   3. sends Y(k, y) -- unless the fault list withholds sample k (lost) or
 *      delays it (sent at t0 + k T + delay, within the plant's own
 *      schedule).
 * A plant wake that comes a whole period or more late advances the plant
 * through the periods it slept over and does not send their samples (a
 * board that cannot keep up loses samples; the simulated time stays
 * locked to the wall clock): counted as the plant's overruns and missed
 * ticks.
 *
 * The controller (the calling process) wakes at t0 + k T + phase and
 * ticks the loop: the HAL read takes sample k (or a newer one), waiting
 * for it until t0 + k T + read_wait at most; when it is not there, the
 * read fails and the loop's own policy applies (rt_loop.h: the last good
 * sample is held for up to max_dropped ticks, counted and flagged as
 * RT_F_DROPPED; more in a row is a drop-out: the safe state, u = 0, and
 * recovery after recover_samples good ticks with a controller reset).  A
 * sample that arrives after its read gave up is discarded when it is
 * found (counted: stale).  The write sends U(k, u) and reports as applied
 * what the DAC and amplifier make of u.  A controller wake a whole period
 * late skips the deadlines that passed (no catch-up burst): an overrun,
 * told to the loop (rt_loop_waited).
 *
 * Pause mode (cfg.pause, for a host that is not real time: a shared or
 * virtual machine that freezes both processes for ~100 ms at times): a
 * plant wake a period or more late moves the common time base (t0 + shift
 * T, in shared memory) by the whole periods it was late, so that the
 * simulated time stands still while the machine is frozen; a controller
 * wake as late waits (up to 5 T) for the plant's next wake and takes the
 * moved base, so that when both were frozen neither loses a tick; a read
 * that finds the plant frozen (no plant wake for 1.5 T) waits for the
 * sample on the moved base (up to 1 s) instead of giving up.  A plant
 * that finds the controller frozen (no controller wake for 2 T) waits for
 * it (up to 1 s) and moves the base by the periods it waited, so that the
 * plant does not run on with a held command while the controller is
 * frozen; the controller then misses about one tick (stepped through by
 * the loop).  So in pause mode the simulated time runs only while both
 * processes run: a stand-in for a rig on a host that freezes, not a
 * model of a rig.  The default (0) is the physical mode: the plant's time
 * runs on whatever the controller does.
 *
 * Both clocks keep a wake-latency histogram (10 us bins), the longest
 * tick and the overrun counts.  The plant process writes its statistics
 * and (optionally) a per-tick log of every sensor's ADC reading, every
 * measurement point and the held plant input into shared memory
 * (mmap MAP_SHARED), which rt_hil_run copies out for the caller.
 */
#ifndef RT_HIL_H
#define RT_HIL_H

#include <stdint.h>

#include "core/ctx.h"
#include "rt_linux.h"
#include "runtime/rt_loop.h"
#include "runtime/rt_plant.h"
#include "runtime/rt_signal.h"

#ifdef __cplusplus
extern "C" {
#endif

enum { RT_HIL_MAX_EVENTS = 64 };

/* Faults the plant process injects into its own samples. */
typedef struct rt_hil_faults {
    int ndrop;
    long drop[RT_HIL_MAX_EVENTS];      /* plant ticks whose sample is lost  */
    int ndelay;
    long delay[RT_HIL_MAX_EVENTS];     /* plant ticks whose sample is late  */
    double delay_s[RT_HIL_MAX_EVENTS]; /* by this much (s, >= 0)            */
} rt_hil_faults;

typedef struct rt_hil_cfg {
    double T;                   /* sample period of both clocks (s)         */
    long n;                     /* plant ticks: the run lasts n T           */
    long on_tick;               /* control on from this tick (-1: never)    */
    double phase;               /* controller deadline after the plant's
                                   (s, 0 <= phase < T)                      */
    double read_wait;           /* a read waits for sample k until
                                   t0 + k T + read_wait (s, phase <
                                   read_wait < T)                          */
    double start_delay;         /* t0 = now + start_delay (s, > 0)          */
    rt_chain chain;
    uint64_t seed;              /* ADC noise (as rt_sim_cfg.seed)           */
    int ny, nu;                 /* controller inputs and outputs            */
    int sensor[RT_MAX_NY];      /* plant output of controller input j       */
    int actuator[RT_MAX_NU];    /* plant input of controller output i       */
    rt_hil_faults faults;
    int log;                    /* 1: keep the plant's per-tick log         */
    int pause;                  /* 1: a late wake of the plant stops the
                                   simulated time for both (see the top)   */
} rt_hil_cfg;

/* Defaults: T 1 ms, 3000 ticks, on at tick 1000, phase 0, read_wait
 * T/2, start 0.1 s, chain defaults, seed 1, 1 x 1 channels (sensor 0,
 * actuator 0), no faults, log on. */
void rt_hil_cfg_default(rt_hil_cfg *cfg);

typedef struct rt_hil_result {
    rt_rt_stats ctrl;           /* the controller's clock                   */
    rt_rt_stats plant;          /* the plant's clock (ticks: wakes)         */
    long sent;                  /* plant: samples sent (late ones too)      */
    long withheld;              /* plant: samples not sent (injected loss,
                                   or a tick the plant overran)            */
    long delayed;               /* plant: samples sent late on purpose      */
    long commands;              /* plant: commands received                 */
    long pauses;                /* plant: late wakes that moved the time
                                   base (pause mode)                        */
    double cmd_delay_max_us;    /* plant: command arrival after the tick of
                                   its sample, longest and mean            */
    double cmd_delay_mean_us;
    long lost;                  /* controller: reads with no sample in time */
    long stale;                 /* controller: late samples discarded       */
    int plant_exit;             /* the plant process's exit status          */
    /* the plant's log (cfg.log): n ticks, row-major, every plant channel */
    long n;
    int ny, nu, nm;
    double *y;                  /* n x ny ADC readings (V)                  */
    double *u;                  /* n x nu plant input held at the sample    */
    double *m;                  /* n x nm measurement points (m)            */
    uint8_t *sent_flag;         /* n: 1 sent, 0 withheld                    */
    uint32_t *flags;            /* n: the loop's RT_F_* bits of the tick at
                                   each deadline index (0: missed)          */
} rt_hil_result;

/* Run the plant process and the loop (lcfg, ctrl: as rt_loop_init; the
 * HAL is this harness's) for cfg->n ticks of the plant's clock.  The plant
 * is reset first; the excitations are prepared here for steps of p->h
 * (their state is mutated, as rt_sim_run does).  *L gets the final loop
 * with its counters, *res the statistics and the log (rt_hil_result_free).
 * PZ_ERR_INPUT for bad settings (naming the field), PZ_ERR_IO when a
 * socket, the shared memory, fork or the clock fails, PZ_ERR_NOMEM. */
int rt_hil_run(pz_ctx *c, const rt_hil_cfg *cfg, rt_plant *p,
               rt_excitation *exc, int nexc, const rt_loop_cfg *lcfg,
               const rt_ctrl *ctrl, rt_loop *L, rt_hil_result *res);
void rt_hil_result_free(pz_ctx *c, rt_hil_result *res);

#ifdef __cplusplus
}
#endif
#endif /* RT_HIL_H */
