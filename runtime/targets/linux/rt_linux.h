/* rt_linux.h: the Linux real-time harness -- the target-side loop
 * (runtime/rt_loop.h) paced by clock_nanosleep at the sample time, with
 * the plant simulator in a separate process connected over a socket pair
 * (a hardware-in-the-loop stand-in).
 *
 * Pacing: absolute deadlines k T on CLOCK_MONOTONIC (TIMER_ABSTIME, so
 * errors do not accumulate).  The wake-up latency (actual wake - deadline)
 * of every tick goes into a histogram.  When a tick's work ends after the
 * next deadline, the deadlines that passed are missed ticks: the loop is
 * told (rt_loop_waited: RT_F_OVERRUN) and resumes at the next future
 * deadline, with no catch-up burst.
 *
 * The plant process (fork of the caller, so it inherits the discretized
 * plant): a lock-step server on an AF_UNIX SOCK_SEQPACKET socket pair.
 *   SAMPLE(seq)  -> reply Y(seq, ADC readings of every sensor at the
 *                   present state, through the signal chain);
 *   WRITE(u)     -> hold u (through the DAC/amplifier chain), advance one
 *                   period;
 *   STOP         -> exit.
 * The HAL read sends SAMPLE and waits for the reply with a timeout
 * (default T/2): a reply that does not come in time is a dropped sample
 * (the loop holds the last good one); a late reply that arrives afterwards
 * carries an old sequence number and is discarded.  For tests the server
 * can be told to drop or delay the replies of given ticks.
 * Lock-step means the simulated plant advances one period per write, not
 * by the wall clock: the harness exercises the pacing, the IPC and the
 * loop's tolerance of lost and late samples, not plant timing.
 */
#ifndef RT_LINUX_H
#define RT_LINUX_H

#include <stddef.h>
#include <stdint.h>
#include <sys/types.h>

#include "core/ctx.h"
#include "runtime/rt_loop.h"
#include "runtime/rt_plant.h"
#include "runtime/rt_signal.h"

#ifdef __cplusplus
extern "C" {
#endif

enum { RT_HIST_BINS = 64, RT_PROC_MAX_EVENTS = 16 };

typedef struct rt_rt_stats {
    long ticks;                 /* ticks run                               */
    long overruns;              /* ticks whose work overran the deadline   */
    long missed;                /* deadlines skipped                        */
    long missed_max;            /* most deadlines one overrun skipped       */
    double bin_us;              /* histogram bin width (us)                 */
    long hist[RT_HIST_BINS];    /* wake latency; last bin: >= its start     */
    double max_us, mean_us;     /* wake latency                             */
    double work_max_us;         /* longest tick (read to write+update)      */
    double wall_s;              /* elapsed                                  */
} rt_rt_stats;

/* Reply faults the plant server injects (tick = sequence number). */
typedef struct rt_proc_faults {
    int ndrop;
    long drop[RT_PROC_MAX_EVENTS];     /* ticks whose reply is not sent     */
    int ndelay;
    long delay[RT_PROC_MAX_EVENTS];    /* ticks whose reply comes late      */
    double delay_s;                    /* by this much                      */
} rt_proc_faults;

typedef struct rt_plant_proc {
    pid_t pid;
    int fd;                     /* the parent's end of the socket pair     */
    uint32_t seq;               /* next sample's sequence number           */
    double timeout_s;           /* how long a read waits for its reply     */
    int ny, nu;                 /* controller channels                     */
    int sensor[RT_MAX_NY];      /* plant output of controller input j      */
    int actuator[RT_MAX_NU];
    int ny_plant;
    rt_chain chain;
    long timeouts, stale;       /* replies not in time / discarded late    */
    double *trace;              /* optional: the feedback reading per tick */
    long ntrace, trace_cap;
} rt_plant_proc;

/* Fork the plant server for plant p (already discretized, state reset)
 * with signal chain ch, excitations exc[0..nexc) (prepared by the caller
 * for steps of p->h), ADC noise seed, and reply faults f (may be NULL).
 * sensor/actuator map ny/nu controller channels to plant channels.
 * PZ_ERR_IO when socketpair or fork fails.  Allocates *pp. */
int rt_plant_proc_start(pz_ctx *c, rt_plant *p, const rt_chain *ch,
                        rt_excitation *exc, int nexc, uint64_t seed,
                        const rt_proc_faults *f, int ny, const int *sensor,
                        int nu, const int *actuator, rt_plant_proc **pp);
/* Stop the server (STOP, then wait for it; SIGKILL after 1 s). */
void rt_plant_proc_stop(pz_ctx *c, rt_plant_proc **pp);
/* Record the first controller input of every successful read (at most cap
 * values) in pp->trace (freed by rt_plant_proc_stop).  PZ_ERR_NOMEM. */
int rt_plant_proc_trace(pz_ctx *c, rt_plant_proc *pp, long cap);
/* The HAL for the loop (read and write over the socket; wait NULL: the
 * pacing is rt_linux_run's). */
void rt_plant_proc_hal(rt_plant_proc *pp, rt_hal *hal);

/* Opt in to real-time scheduling for the calling process: lock its
 * memory (mlockall) and run it SCHED_FIFO at priority prio (1-99).
 * Returns 0, or -1 with the reason in why (an unprivileged user gets
 * EPERM).  Nothing is changed on failure beyond what succeeded. */
int rt_linux_realtime(int prio, char *why, size_t size);

/* Run n ticks of L paced at T seconds; control switched on at tick
 * on_tick (-1: never).  Fills st.  Returns 0, or -1 when the clock fails. */
int rt_linux_run(rt_loop *L, double T, long n, long on_tick, rt_rt_stats *st);

#ifdef __cplusplus
}
#endif
#endif /* RT_LINUX_H */
