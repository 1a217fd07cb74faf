/* rt_linux.c: clock_nanosleep pacing, jitter histogram, and the plant
 * server process over a socket pair (see rt_linux.h).
 *
 * POSIX + Linux (prctl(PR_SET_PDEATHSIG) so that the server dies with its
 * parent).  Failure modes: socketpair/fork failures (PZ_ERR_IO); at run
 * time only counters and flags.
 */
#include "rt_linux.h"

#include <errno.h>
#include <math.h>
#include <poll.h>
#include <sched.h>
#include <stdio.h>
#include <signal.h>
#include <string.h>
#include <sys/prctl.h>
#include <sys/mman.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

enum { RT_MSG_SAMPLE = 1, RT_MSG_WRITE = 2, RT_MSG_STOP = 3, RT_MSG_Y = 4 };

typedef struct rt_msg {
    uint32_t type, seq;
    int32_t n;
    int32_t pad;
    double v[64];               /* u (WRITE) or y (Y), n values            */
} rt_msg;

static double rt_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int rt_listed(const long *v, int n, long x)
{
    int k;
    for (k = 0; k < n; k++)
        if (v[k] == x) return 1;
    return 0;
}

/* ---- the server (child process) ------------------------------------------ */

static void rt_server(int fd, rt_plant *p, const rt_chain *ch,
                      rt_excitation *exc, int nexc, uint64_t seed,
                      const rt_proc_faults *f, int nu, const int *actuator)
{
    rt_rng rng;
    double wsub[1024], y[64], u[64];
    long k = 0;                 /* periods advanced                        */
    int i, j, S = p->substeps, nw = p->nw;
    rt_msg m, r;
    rt_rng_seed(&rng, seed);
    memset(u, 0, sizeof u);
    for (;;) {
        double t = (double)k * p->T;
        ssize_t got = recv(fd, &m, sizeof m, 0);
        if (got <= 0) _exit(got == 0 ? 0 : 1);   /* parent gone */
        for (j = 0; j < S && j * nw < 1024; j++) {
            double *ws = wsub + (size_t)j * (size_t)nw;
            for (i = 0; i < nw; i++) ws[i] = 0.0;
            for (i = 0; i < nexc; i++)
                ws[exc[i].channel] += rt_excitation_next(&exc[i], t + j * p->h);
        }
        if (m.type == RT_MSG_SAMPLE) {
            rt_plant_sample(p, wsub, y, NULL);
            memset(&r, 0, sizeof r);
            r.type = RT_MSG_Y;
            r.seq = m.seq;
            r.n = p->ny;
            for (i = 0; i < p->ny && i < 64; i++)
                r.v[i] = rt_chain_sense(ch, &rng, y[i]);
            if (f != NULL && rt_listed(f->drop, f->ndrop, (long)m.seq)) {
                /* the reply is lost */
            } else {
                if (f != NULL && rt_listed(f->delay, f->ndelay, (long)m.seq)) {
                    struct timespec d;
                    d.tv_sec = (time_t)f->delay_s;
                    d.tv_nsec = (long)((f->delay_s - (double)d.tv_sec) * 1e9);
                    nanosleep(&d, NULL);
                }
                if (send(fd, &r, sizeof r, 0) < 0) _exit(1);
            }
            /* the excitation generators were stepped for this period: the
             * WRITE that follows must not step them again */
            got = recv(fd, &m, sizeof m, 0);
            if (got <= 0) _exit(got == 0 ? 0 : 1);
        }
        if (m.type == RT_MSG_WRITE) {
            for (i = 0; i < nu && i < m.n; i++)
                u[actuator[i]] = rt_chain_actuate(ch, m.v[i], NULL);
            rt_plant_hold(p, u);
            rt_plant_advance(p, wsub);
            k++;
        } else if (m.type == RT_MSG_STOP) {
            _exit(0);
        }
    }
}

int rt_plant_proc_start(pz_ctx *c, rt_plant *p, const rt_chain *ch,
                        rt_excitation *exc, int nexc, uint64_t seed,
                        const rt_proc_faults *f, int ny, const int *sensor,
                        int nu, const int *actuator, rt_plant_proc **out)
{
    rt_plant_proc *pp;
    int sv[2], i;
    pid_t pid;
    *out = NULL;
    if (ny < 1 || ny > RT_MAX_NY || nu < 1 || nu > RT_MAX_NU || p->ny > 64
        || p->nu > 64 || p->substeps * p->nw > 1024)
        return PZ_ERROR(c, PZ_ERR_INPUT, "plant server: sizes %d/%d "
                        "channels, plant %d x %d: beyond the message size",
                        ny, nu, p->ny, p->nu);
    pp = (rt_plant_proc *)pz_calloc(c, 1, sizeof(*pp));
    if (pp == NULL) return PZ_ERR_NOMEM;
    if (socketpair(AF_UNIX, SOCK_SEQPACKET, 0, sv) != 0) {
        pz_free(c, pp);
        return PZ_ERROR(c, PZ_ERR_IO, "plant server: socketpair: %s",
                        strerror(errno));
    }
    pid = fork();
    if (pid < 0) {
        close(sv[0]);
        close(sv[1]);
        pz_free(c, pp);
        return PZ_ERROR(c, PZ_ERR_IO, "plant server: fork: %s",
                        strerror(errno));
    }
    if (pid == 0) {
        close(sv[0]);
        prctl(PR_SET_PDEATHSIG, SIGKILL);
        rt_server(sv[1], p, ch, exc, nexc, seed, f, nu, actuator);
        _exit(0);
    }
    close(sv[1]);
    pp->pid = pid;
    pp->fd = sv[0];
    pp->timeout_s = 0.5 * p->T;
    pp->ny = ny;
    pp->nu = nu;
    pp->ny_plant = p->ny;
    pp->chain = *ch;
    for (i = 0; i < ny; i++) pp->sensor[i] = sensor[i];
    for (i = 0; i < nu; i++) pp->actuator[i] = actuator[i];
    *out = pp;
    return PZ_OK;
}

int rt_plant_proc_trace(pz_ctx *c, rt_plant_proc *pp, long cap)
{
    pz_free(c, pp->trace);
    pp->trace = (double *)pz_malloc(c, (size_t)cap + 1, sizeof(double));
    pp->ntrace = 0;
    pp->trace_cap = pp->trace != NULL ? cap : 0;
    return pp->trace != NULL ? PZ_OK : PZ_ERR_NOMEM;
}

void rt_plant_proc_stop(pz_ctx *c, rt_plant_proc **ppp)
{
    rt_plant_proc *pp;
    rt_msg m;
    int status, k;
    if (ppp == NULL || *ppp == NULL) return;
    pp = *ppp;
    memset(&m, 0, sizeof m);
    m.type = RT_MSG_STOP;
    (void)send(pp->fd, &m, sizeof m, MSG_NOSIGNAL);
    close(pp->fd);
    for (k = 0; k < 100; k++) {            /* up to 1 s */
        if (waitpid(pp->pid, &status, WNOHANG) == pp->pid) break;
        usleep(10000);
    }
    if (k == 100) {
        kill(pp->pid, SIGKILL);
        waitpid(pp->pid, &status, 0);
    }
    pz_free(c, pp->trace);
    pz_free(c, pp);
    *ppp = NULL;
}

/* ---- the HAL ---------------------------------------------------------------- */

static int rt_proc_read(void *user, double *y)
{
    rt_plant_proc *pp = (rt_plant_proc *)user;
    rt_msg m, r;
    double deadline;
    uint32_t seq = pp->seq++;
    int j;
    memset(&m, 0, sizeof m);
    m.type = RT_MSG_SAMPLE;
    m.seq = seq;
    if (send(pp->fd, &m, sizeof m, MSG_NOSIGNAL) < 0) return 1;
    deadline = rt_now() + pp->timeout_s;
    for (;;) {
        struct pollfd pf;
        double left = deadline - rt_now();
        int ms = left > 0.0 ? (int)ceil(left * 1e3) : 0, rc;
        pf.fd = pp->fd;
        pf.events = POLLIN;
        rc = poll(&pf, 1, ms);
        if (rc <= 0) {
            pp->timeouts++;
            return 1;                              /* lost or late */
        }
        if (recv(pp->fd, &r, sizeof r, 0) <= 0) return 1;
        if (r.type != RT_MSG_Y || r.seq != seq) {
            pp->stale++;                           /* a late reply: drop */
            continue;
        }
        for (j = 0; j < pp->ny; j++) y[j] = r.v[pp->sensor[j]];
        if (pp->trace != NULL && pp->ntrace < pp->trace_cap)
            pp->trace[pp->ntrace++] = y[0];
        return 0;
    }
}

static int rt_proc_write(void *user, const double *u, double *ua)
{
    rt_plant_proc *pp = (rt_plant_proc *)user;
    rt_msg m;
    int i;
    memset(&m, 0, sizeof m);
    m.type = RT_MSG_WRITE;
    m.n = pp->nu;
    for (i = 0; i < pp->nu; i++) {
        m.v[i] = u[i];
        ua[i] = rt_chain_actuate(&pp->chain, u[i], NULL);   /* as applied */
    }
    return send(pp->fd, &m, sizeof m, MSG_NOSIGNAL) < 0 ? 1 : 0;
}

void rt_plant_proc_hal(rt_plant_proc *pp, rt_hal *hal)
{
    hal->user = pp;
    hal->read = rt_proc_read;
    hal->write = rt_proc_write;
    hal->wait = NULL;
}

/* ---- pacing --------------------------------------------------------------- */

int rt_linux_realtime(int prio, char *why, size_t size)
{
    struct sched_param sp;
    if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
        snprintf(why, size, "mlockall: %s", strerror(errno));
        return -1;
    }
    memset(&sp, 0, sizeof sp);
    sp.sched_priority = prio;
    if (sched_setscheduler(0, SCHED_FIFO, &sp) != 0) {
        snprintf(why, size, "sched_setscheduler(SCHED_FIFO, %d): %s", prio,
                 strerror(errno));
        return -1;
    }
    snprintf(why, size, "SCHED_FIFO priority %d, memory locked", prio);
    return 0;
}

static void rt_ts_add(struct timespec *ts, double s)
{
    double ns = (double)ts->tv_nsec + s * 1e9;
    while (ns >= 1e9) {
        ns -= 1e9;
        ts->tv_sec++;
    }
    ts->tv_nsec = (long)ns;
}

static double rt_ts_diff(const struct timespec *a, const struct timespec *b)
{
    return (double)(a->tv_sec - b->tv_sec)
           + 1e-9 * (double)(a->tv_nsec - b->tv_nsec);
}

int rt_linux_run(rt_loop *L, double T, long n, long on_tick, rt_rt_stats *st)
{
    struct timespec next, now, start;
    double sum = 0.0;
    long k;
    memset(st, 0, sizeof(*st));
    st->bin_us = 10.0;
    if (clock_gettime(CLOCK_MONOTONIC, &start) != 0) return -1;
    next = start;
    for (k = 0; k < n; k++) {
        double lat, work;
        long missed = 0;
        int rc;
        rt_ts_add(&next, T);
        do {
            rc = clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, NULL);
        } while (rc == EINTR);
        if (rc != 0) return -1;
        clock_gettime(CLOCK_MONOTONIC, &now);
        lat = rt_ts_diff(&now, &next) * 1e6;
        if (lat < 0.0) lat = 0.0;
        {
            long b = (long)(lat / st->bin_us);
            st->hist[b < RT_HIST_BINS ? b : RT_HIST_BINS - 1]++;
        }
        if (lat > st->max_us) st->max_us = lat;
        sum += lat;
        if (k == on_tick) rt_loop_enable(L, 1);
        rt_loop_tick(L);
        clock_gettime(CLOCK_MONOTONIC, &now);
        work = rt_ts_diff(&now, &next) * 1e6 - lat;
        if (work > st->work_max_us) st->work_max_us = work;
        /* deadlines that passed while this tick ran are missed */
        {
            struct timespec d = next;
            rt_ts_add(&d, T);
            while (rt_ts_diff(&now, &d) > 0.0) {
                missed++;
                rt_ts_add(&d, T);
                rt_ts_add(&next, T);
            }
        }
        if (missed > 0) {
            st->overruns++;
            st->missed += missed;
            if (missed > st->missed_max) st->missed_max = missed;
        }
        rt_loop_waited(L, missed);
        st->ticks++;
    }
    clock_gettime(CLOCK_MONOTONIC, &now);
    st->wall_s = rt_ts_diff(&now, &start);
    st->mean_us = st->ticks > 0 ? sum / (double)st->ticks : 0.0;
    return 0;
}
