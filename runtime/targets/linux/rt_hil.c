/* rt_hil.c: the plant process on its own clock and the loop on its own
 * clock, over UDP on 127.0.0.1 (see rt_hil.h for the protocol, the timing
 * and the fault policy).
 *
 * POSIX + Linux: clock_nanosleep, SO_TIMESTAMPNS (kernel receive time of a
 * datagram, CLOCK_REALTIME, mapped onto CLOCK_MONOTONIC by the offset of
 * the two clocks read together), prctl(PR_SET_PDEATHSIG) so that the
 * plant dies with its parent, mmap(MAP_SHARED | MAP_ANONYMOUS) for the
 * plant's statistics and log.
 * Workspace: allocated by the parent before the fork (the child uses it
 * and allocates nothing); the shared log is n (ny + nu + nm) doubles.
 * Failure modes: socket, mmap, fork, clock failures (PZ_ERR_IO); at run
 * time only counters and flags.
 */
#include "rt_hil.h"

#include <errno.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stddef.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/wait.h>

enum { RT_HIL_Y = 0x59, RT_HIL_U = 0x55, RT_HIL_MSG_MAX = 64,
       RT_HIL_QUEUE = 256 };

typedef struct rt_hil_msg {
    uint32_t type, seq;         /* RT_HIL_Y / RT_HIL_U; seq: plant tick     */
    int32_t n, pad;
    double v[RT_HIL_MSG_MAX];   /* y (every plant sensor) or u (nu)         */
} rt_hil_msg;

/* A command waiting for the sub-step it arrived in. */
typedef struct rt_hil_cmd {
    double arrival;             /* CLOCK_MONOTONIC (s)                      */
    uint32_t seq;
    int n;
    double v[RT_MAX_NU];
} rt_hil_cmd;

/* A sample to be sent late. */
typedef struct rt_hil_late {
    double when;                /* CLOCK_MONOTONIC (s)                      */
    rt_hil_msg m;
} rt_hil_late;

/* What the plant process reports (shared memory). */
typedef struct rt_hil_shm {
    rt_rt_stats plant;
    long sent, withheld, delayed, commands;
    double cmd_delay_max_us, cmd_delay_sum_us;
    long pauses;                /* pause mode: the plant's late wakes       */
    int64_t shift;              /* pause mode: periods the time base moved
                                   (atomic: the plant writes, the
                                   controller reads)                        */
    int64_t ctrl_ns;            /* the controller's latest wake (ns, atomic) */
    int64_t req, ack;           /* pause mode: a late controller asks, the
                                   plant answers once its base is final    */
    int64_t seen_ns;            /* the plant's latest wake (CLOCK_MONOTONIC
                                   ns, atomic)                              */
    int done;
} rt_hil_shm;

/* The parent's workspace for the child (allocated before the fork). */
typedef struct rt_hil_ws {
    double *wsub;               /* substeps x nw shaker force of a period   */
    double *yt, *yadc, *mv, *up;
    rt_hil_cmd *q;              /* ring of RT_HIL_QUEUE commands            */
    rt_hil_late *late;          /* RT_HIL_MAX_EVENTS late samples           */
} rt_hil_ws;

/* The controller's side of the HAL. */
typedef struct rt_hil_hal {
    int fd;
    const rt_hil_cfg *cfg;
    rt_hil_shm *sh;             /* pause mode: the plant's base, heartbeat */
    double t00;                 /* the original time base                  */
    double t0;
    long idx;                   /* deadline index of the tick               */
    long lost, stale;
} rt_hil_hal;

static double rt_mono(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double rt_real_clock(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Sleep until CLOCK_MONOTONIC time t (s).  0, or the clock's error. */
static int rt_sleep_until(double t)
{
    struct timespec ts;
    int rc;
    double s = floor(t);
    ts.tv_sec = (time_t)s;
    ts.tv_nsec = (long)((t - s) * 1e9);
    if (ts.tv_nsec >= 1000000000L) {
        ts.tv_sec++;
        ts.tv_nsec -= 1000000000L;
    }
    do {
        rc = clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL);
    } while (rc == EINTR);
    return rc;
}

static void rt_hist_add(rt_rt_stats *st, double lat_us, double *sum)
{
    long b;
    if (lat_us < 0.0) lat_us = 0.0;
    b = (long)(lat_us / st->bin_us);
    st->hist[b < RT_HIST_BINS ? b : RT_HIST_BINS - 1]++;
    if (lat_us > st->max_us) st->max_us = lat_us;
    *sum += lat_us;
}

static int rt_hil_listed(const long *v, int n, long x)
{
    int k;
    for (k = 0; k < n; k++)
        if (v[k] == x) return k;
    return -1;
}

static size_t rt_msg_size(int n)
{
    return offsetof(rt_hil_msg, v) + (size_t)n * sizeof(double);
}

void rt_hil_cfg_default(rt_hil_cfg *cfg)
{
    memset(cfg, 0, sizeof(*cfg));
    cfg->T = 1e-3;
    cfg->n = 3000;
    cfg->on_tick = 1000;
    cfg->phase = 0.0;
    cfg->read_wait = 0.5e-3;
    cfg->start_delay = 0.1;
    rt_chain_default(&cfg->chain);
    cfg->seed = 1;
    cfg->ny = 1;
    cfg->nu = 1;
    cfg->log = 1;
}

void rt_hil_result_free(pz_ctx *c, rt_hil_result *res)
{
    if (res == NULL) return;
    PZ_FREE(c, &res->y);
    PZ_FREE(c, &res->u);
    PZ_FREE(c, &res->m);
    PZ_FREE(c, &res->sent_flag);
    PZ_FREE(c, &res->flags);
}

/* ---- the plant process ----------------------------------------------- */

/* Receive every command that has come (non-blocking) into the ring, with
 * its kernel arrival time on CLOCK_MONOTONIC. */
static void rt_plant_drain(int fd, rt_hil_ws *ws, int *qh, int *qn,
                           rt_hil_shm *sh)
{
    for (;;) {
        rt_hil_msg m;
        struct msghdr mh;
        struct iovec io;
        union {
            char buf[CMSG_SPACE(sizeof(struct timespec))];
            struct cmsghdr align;
        } cb;
        struct cmsghdr *cm;
        double arrival = -1.0, mono, real;
        ssize_t got;
        int i;
        memset(&mh, 0, sizeof mh);
        io.iov_base = &m;
        io.iov_len = sizeof m;
        mh.msg_iov = &io;
        mh.msg_iovlen = 1;
        mh.msg_control = cb.buf;
        mh.msg_controllen = sizeof cb.buf;
        got = recvmsg(fd, &mh, MSG_DONTWAIT);
        if (got < (ssize_t)offsetof(rt_hil_msg, v)) {
            if (got < 0) return;         /* EAGAIN: nothing more */
            continue;                    /* a runt datagram */
        }
        mono = rt_mono();
        real = rt_real_clock();
        for (cm = CMSG_FIRSTHDR(&mh); cm != NULL; cm = CMSG_NXTHDR(&mh, cm))
            if (cm->cmsg_level == SOL_SOCKET
                && cm->cmsg_type == SCM_TIMESTAMPNS) {
                struct timespec ts;
                memcpy(&ts, CMSG_DATA(cm), sizeof ts);
                /* the realtime receive stamp on the monotonic clock */
                arrival = (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec
                          + (mono - real);
            }
        if (arrival < 0.0 || arrival > mono) arrival = mono;
        if (m.type != RT_HIL_U || m.n < 0 || m.n > RT_MAX_NU
            || (size_t)got < rt_msg_size(m.n))
            continue;
        sh->commands++;
        if (*qn == RT_HIL_QUEUE) {       /* full: the oldest is superseded */
            *qh = (*qh + 1) % RT_HIL_QUEUE;
            (*qn)--;
        }
        {
            rt_hil_cmd *q = &ws->q[(*qh + *qn) % RT_HIL_QUEUE];
            q->arrival = arrival;
            q->seq = m.seq;
            q->n = m.n;
            for (i = 0; i < m.n; i++) q->v[i] = m.v[i];
            (*qn)++;
        }
    }
}

static void rt_hil_plant(int fd, const rt_hil_cfg *cfg, rt_plant *p,
                         rt_excitation *exc, int nexc, double t0,
                         rt_hil_shm *sh, rt_hil_ws *ws, double *ly,
                         double *lu, double *lm, uint8_t *ls)
{
    const int S = p->substeps, nw = p->nw, nyp = p->ny, nup = p->nu;
    const int nm = p->nm;
    const double T = cfg->T;
    rt_rng rng;
    rt_hil_msg m;
    double sum = 0.0, tb = t0;  /* tb: the time base (t0 + shift T) */
    long k = 0, j;
    int qh = 0, qn = 0, nlate = 0, i, l, s;

    rt_plant_reset(p);
    rt_rng_seed(&rng, cfg->seed);
    memset(ws->up, 0, (size_t)nup * sizeof(double));
    sh->plant.bin_us = 10.0;
    while (k < cfg->n) {
        double d = tb + (double)k * T, wake, lat;
        long kk;
        if (rt_sleep_until(d) != 0) _exit(3);
        wake = rt_mono();
        lat = (wake - d) * 1e6;
        rt_hist_add(&sh->plant, lat, &sum);
        sh->plant.ticks++;
        if (cfg->pause && wake - d >= T) {
            /* pause mode: the time base moves by the whole periods this
             * wake was late; the plant loses no tick */
            long lag = (long)floor((wake - d) / T);
            tb += (double)lag * T;
            sh->pauses++;
            __atomic_store_n(&sh->shift, __atomic_load_n(&sh->shift,
                             __ATOMIC_RELAXED) + lag, __ATOMIC_RELEASE);
        }
        __atomic_store_n(&sh->seen_ns, (int64_t)(wake * 1e9),
                         __ATOMIC_RELEASE);
        if (cfg->pause && k > 0) {
            /* pause mode: a controller that has not woken for 2 T is
             * frozen: the time stands still until it wakes (at most 1 s) */
            double now = rt_mono(), give_up = now + 1.0;
            if (__atomic_load_n(&sh->req, __ATOMIC_ACQUIRE)
                == __atomic_load_n(&sh->ack, __ATOMIC_RELAXED)
                && now - (double)__atomic_load_n(&sh->ctrl_ns,
                                                 __ATOMIC_ACQUIRE) * 1e-9
                   > 2.0 * T) {
                long lag;
                while (now - (double)__atomic_load_n(&sh->ctrl_ns,
                                                     __ATOMIC_ACQUIRE) * 1e-9
                       > 2.0 * T
                       && __atomic_load_n(&sh->req, __ATOMIC_ACQUIRE)
                          == __atomic_load_n(&sh->ack, __ATOMIC_RELAXED)
                       && now < give_up) {
                    usleep(50);
                    now = rt_mono();
                    /* alive meanwhile (a waiting read must not take the
                     * plant for frozen) */
                    __atomic_store_n(&sh->seen_ns, (int64_t)(now * 1e9),
                                     __ATOMIC_RELEASE);
                }
                d = tb + (double)k * T;       /* after a first move */
                lag = (long)floor((now - d) / T);
                if (lag > 0) {
                    tb += (double)lag * T;
                    sh->pauses++;
                    __atomic_store_n(&sh->shift, __atomic_load_n(&sh->shift,
                                     __ATOMIC_RELAXED) + lag,
                                     __ATOMIC_RELEASE);
                }
                wake = now;
                __atomic_store_n(&sh->seen_ns, (int64_t)(now * 1e9),
                                 __ATOMIC_RELEASE);
            }
            /* the base is final for this tick: answer a late controller */
            __atomic_store_n(&sh->ack, __atomic_load_n(&sh->req,
                             __ATOMIC_ACQUIRE), __ATOMIC_RELEASE);
        }
        /* the latest tick whose time has come: a wake a period or more
         * late advances through the ticks it slept over, unsent */
        kk = (long)floor((wake - tb) / T);
        if (kk < k) kk = k;
        if (kk > cfg->n - 1) kk = cfg->n - 1;
        if (kk > k) {
            sh->plant.overruns++;
            sh->plant.missed += kk - k;
            if (kk - k > sh->plant.missed_max) sh->plant.missed_max = kk - k;
        }
        rt_plant_drain(fd, ws, &qh, &qn, sh);
        for (j = k; j <= kk; j++) {
            double tj = (double)j * T;
            if (j > 0) {       /* 1. the period [(j-1) T, j T) that ended */
                double tp = tb + (double)(j - 1) * T;
                for (s = 0; s < S; s++) {
                    double ts = tp + (double)s * p->h;
                    int changed = 0;
                    /* the last command that arrived by this sub-step */
                    while (qn > 0 && ws->q[qh].arrival <= ts) {
                        const rt_hil_cmd *q = &ws->q[qh];
                        double dl = fmax(0.0, q->arrival
                                         - (tb + (double)q->seq * T)) * 1e6;
                        for (i = 0; i < q->n && i < cfg->nu; i++)
                            ws->up[cfg->actuator[i]] =
                                rt_chain_actuate(&cfg->chain, q->v[i], NULL);
                        if (dl > sh->cmd_delay_max_us)
                            sh->cmd_delay_max_us = dl;
                        sh->cmd_delay_sum_us += dl;
                        qh = (qh + 1) % RT_HIL_QUEUE;
                        qn--;
                        changed = 1;
                    }
                    if (changed) rt_plant_hold(p, ws->up);
                    rt_plant_step(p, ws->wsub + (size_t)s * (size_t)nw);
                }
            }
            /* 2. shaker force over the coming period; sample (rt_sim's
             * order and random stream) */
            for (s = 0; s < S; s++) {
                double tsim = tj + (double)s * p->h;
                double *w = ws->wsub + (size_t)s * (size_t)nw;
                for (l = 0; l < nw; l++) w[l] = 0.0;
                for (i = 0; i < nexc; i++)
                    w[exc[i].channel] += rt_excitation_next(&exc[i], tsim);
            }
            rt_plant_sample(p, ws->wsub, ws->yt, ws->mv);
            for (i = 0; i < nyp; i++)
                ws->yadc[i] = rt_chain_sense(&cfg->chain, &rng, ws->yt[i]);
            if (ly != NULL) {
                memcpy(ly + (size_t)j * (size_t)nyp, ws->yadc,
                       (size_t)nyp * sizeof(double));
                memcpy(lu + (size_t)j * (size_t)nup, ws->up,
                       (size_t)nup * sizeof(double));
                memcpy(lm + (size_t)j * (size_t)nm, ws->mv,
                       (size_t)nm * sizeof(double));
                ls[j] = 0;
            }
            /* 3. send, withhold or delay sample j */
            memset(&m, 0, offsetof(rt_hil_msg, v));
            m.type = RT_HIL_Y;
            m.seq = (uint32_t)j;
            m.n = nyp;
            for (i = 0; i < nyp; i++) m.v[i] = ws->yadc[i];
            if (j < kk || rt_hil_listed(cfg->faults.drop, cfg->faults.ndrop,
                                        j) >= 0) {
                sh->withheld++;
            } else if ((l = rt_hil_listed(cfg->faults.delay,
                                          cfg->faults.ndelay, j)) >= 0
                       && nlate < RT_HIL_MAX_EVENTS) {
                ws->late[nlate].when = tb + tj + cfg->faults.delay_s[l];
                ws->late[nlate].m = m;
                nlate++;
                sh->delayed++;
                if (ls != NULL) ls[j] = 1;
            } else {
                if (send(fd, &m, rt_msg_size(nyp), 0) >= 0) sh->sent++;
                if (ls != NULL) ls[j] = 1;
            }
        }
        /* late samples due before the next tick, in time order */
        for (;;) {
            double next = tb + (double)(kk + 1) * T;
            int e, best = -1;
            for (e = 0; e < nlate; e++)
                if (ws->late[e].when < next
                    && (best < 0 || ws->late[e].when < ws->late[best].when))
                    best = e;
            if (best < 0) break;
            if (rt_sleep_until(ws->late[best].when) != 0) _exit(3);
            if (send(fd, &ws->late[best].m, rt_msg_size(nyp), 0) >= 0)
                sh->sent++;
            ws->late[best] = ws->late[--nlate];
        }
        {
            double work = (rt_mono() - wake) * 1e6;
            if (work > sh->plant.work_max_us) sh->plant.work_max_us = work;
        }
        k = kk + 1;
    }
    sh->plant.mean_us = sh->plant.ticks > 0
                        ? sum / (double)sh->plant.ticks : 0.0;
    sh->plant.wall_s = rt_mono() - t0;
    (void)tb;
    sh->done = 1;
}

/* ---- the controller's HAL ---------------------------------------------- */

static int rt_hil_read(void *user, double *y)
{
    rt_hil_hal *hh = (rt_hil_hal *)user;
    const rt_hil_cfg *cfg = hh->cfg;
    double until = hh->t0 + (double)hh->idx * cfg->T + cfg->read_wait;
    const double give_up = rt_mono() + 1.0;
    rt_hil_msg m, best;
    int have = 0, j;
    memset(&best, 0, offsetof(rt_hil_msg, v));
    for (;;) {
        struct pollfd pf;
        struct timespec to;
        double left;
        for (;;) {                        /* everything that has come */
            ssize_t got = recv(hh->fd, &m, sizeof m, MSG_DONTWAIT);
            if (got < 0) break;
            if (got < (ssize_t)offsetof(rt_hil_msg, v) || m.type != RT_HIL_Y
                || m.n < 0 || m.n > RT_HIL_MSG_MAX
                || (size_t)got < rt_msg_size(m.n))
                continue;
            if ((long)m.seq < hh->idx || (have && m.seq < best.seq)) {
                hh->stale++;              /* came after its read gave up */
                continue;
            }
            if (have) hh->stale++;        /* superseded by a newer one */
            best = m;
            have = 1;
        }
        if (have) break;
        if (cfg->pause) {
            /* pause mode: while the plant is frozen (no wake for 1.5 T)
             * the simulated time stands still: wait for sample idx on
             * the base the plant moves to (at most 1 s) */
            double now = rt_mono(), seen = (double)__atomic_load_n(
                &hh->sh->seen_ns, __ATOMIC_ACQUIRE) * 1e-9;
            until = hh->t00 + (double)__atomic_load_n(&hh->sh->shift,
                                                        __ATOMIC_ACQUIRE)
                    * cfg->T + (double)hh->idx * cfg->T + cfg->read_wait;
            /* alive meanwhile (the plant must not take a waiting read
             * for a frozen controller) */
            __atomic_store_n(&hh->sh->ctrl_ns, (int64_t)(now * 1e9),
                             __ATOMIC_RELEASE);
            if (now >= until && now - seen > 1.5 * cfg->T && now < give_up) {
                usleep(50);
                continue;
            }
        }
        left = until - rt_mono();
        if (left <= 0.0) {
            hh->lost++;
            return 1;                     /* lost or late: the loop holds */
        }
        pf.fd = hh->fd;
        pf.events = POLLIN;
        pf.revents = 0;
        to.tv_sec = (time_t)floor(left);
        to.tv_nsec = (long)((left - floor(left)) * 1e9);
        (void)ppoll(&pf, 1, &to, NULL);
    }
    for (j = 0; j < cfg->ny; j++)
        y[j] = cfg->sensor[j] < best.n ? best.v[cfg->sensor[j]] : 0.0;
    return 0;
}

static int rt_hil_write(void *user, const double *u, double *ua)
{
    rt_hil_hal *hh = (rt_hil_hal *)user;
    rt_hil_msg m;
    int i;
    memset(&m, 0, offsetof(rt_hil_msg, v));
    m.type = RT_HIL_U;
    m.seq = (uint32_t)hh->idx;
    m.n = hh->cfg->nu;
    for (i = 0; i < hh->cfg->nu; i++) {
        m.v[i] = u[i];
        ua[i] = rt_chain_actuate(&hh->cfg->chain, u[i], NULL);  /* applied */
    }
    return send(hh->fd, &m, rt_msg_size(m.n), 0) < 0 && errno != EAGAIN
           ? 1 : 0;
}

/* ---- set-up and the controller's clock ---------------------------------- */

static int rt_hil_check(pz_ctx *c, const rt_hil_cfg *cfg, const rt_plant *p,
                        const rt_excitation *exc, int nexc)
{
    int i;
    if (!(cfg->T > 0.0) || fabs(cfg->T - p->T) > 1e-12 * p->T)
        return PZ_ERROR(c, PZ_ERR_INPUT, "rt_hil: T = %g s, the plant was "
                        "discretized for %g s", cfg->T, p->T);
    if (cfg->n < 1 || cfg->n > 100000000L)
        return PZ_ERROR(c, PZ_ERR_INPUT, "rt_hil: n = %ld ticks: must be in "
                        "1..1e8", cfg->n);
    if (!(cfg->phase >= 0.0 && cfg->phase < cfg->T)
        || !(cfg->read_wait > cfg->phase && cfg->read_wait < cfg->T))
        return PZ_ERROR(c, PZ_ERR_INPUT, "rt_hil: phase %g s and read_wait "
                        "%g s: need 0 <= phase < read_wait < T", cfg->phase,
                        cfg->read_wait);
    if (!(cfg->start_delay > 0.0 && cfg->start_delay < 10.0))
        return PZ_ERROR(c, PZ_ERR_INPUT, "rt_hil: start_delay %g s: must be "
                        "in (0, 10)", cfg->start_delay);
    if (cfg->ny < 1 || cfg->ny > RT_MAX_NY || cfg->nu < 1
        || cfg->nu > RT_MAX_NU || p->ny > RT_HIL_MSG_MAX)
        return PZ_ERROR(c, PZ_ERR_INPUT, "rt_hil: %d inputs, %d outputs, %d "
                        "plant sensors: beyond the limits", cfg->ny, cfg->nu,
                        p->ny);
    for (i = 0; i < cfg->ny; i++)
        if (cfg->sensor[i] < 0 || cfg->sensor[i] >= p->ny)
            return PZ_ERROR(c, PZ_ERR_INPUT, "rt_hil: sensor[%d] = %d: the "
                            "plant has %d outputs", i, cfg->sensor[i], p->ny);
    for (i = 0; i < cfg->nu; i++)
        if (cfg->actuator[i] < 0 || cfg->actuator[i] >= p->nu)
            return PZ_ERROR(c, PZ_ERR_INPUT, "rt_hil: actuator[%d] = %d: the "
                            "plant has %d inputs", i, cfg->actuator[i], p->nu);
    for (i = 0; i < nexc; i++)
        if (exc[i].channel < 0 || exc[i].channel >= p->nw)
            return PZ_ERROR(c, PZ_ERR_INPUT, "rt_hil: excitation %d: channel "
                            "%d of %d", i, exc[i].channel, p->nw);
    if (cfg->faults.ndrop < 0 || cfg->faults.ndrop > RT_HIL_MAX_EVENTS
        || cfg->faults.ndelay < 0 || cfg->faults.ndelay > RT_HIL_MAX_EVENTS)
        return PZ_ERROR(c, PZ_ERR_INPUT, "rt_hil: faults: at most %d drops "
                        "and %d delays", RT_HIL_MAX_EVENTS, RT_HIL_MAX_EVENTS);
    for (i = 0; i < cfg->faults.ndelay; i++)
        if (!(cfg->faults.delay_s[i] >= 0.0 && cfg->faults.delay_s[i] < 1.0))
            return PZ_ERROR(c, PZ_ERR_INPUT, "rt_hil: faults.delay_s[%d] = %g "
                            "s: must be in [0, 1)", i, cfg->faults.delay_s[i]);
    return rt_chain_check(c, &cfg->chain);
}

/* Two UDP sockets on 127.0.0.1, each connected to the other. */
static int rt_udp_pair(pz_ctx *c, int fd[2])
{
    struct sockaddr_in a[2];
    socklen_t len;
    int k, one = 1;
    fd[0] = fd[1] = -1;
    for (k = 0; k < 2; k++) {
        fd[k] = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
        if (fd[k] < 0) goto fail;
        memset(&a[k], 0, sizeof a[k]);
        a[k].sin_family = AF_INET;
        a[k].sin_addr.s_addr = htonl(INADDR_LOOPBACK);
        a[k].sin_port = 0;
        if (bind(fd[k], (struct sockaddr *)&a[k], sizeof a[k]) != 0) goto fail;
        len = sizeof a[k];
        if (getsockname(fd[k], (struct sockaddr *)&a[k], &len) != 0)
            goto fail;
    }
    for (k = 0; k < 2; k++)
        if (connect(fd[k], (struct sockaddr *)&a[1 - k], sizeof a[1 - k])
            != 0)
            goto fail;
    /* the plant's end stamps every datagram with its arrival time */
    if (setsockopt(fd[1], SOL_SOCKET, SO_TIMESTAMPNS, &one, sizeof one) != 0)
        goto fail;
    return PZ_OK;
fail:
    k = errno;
    if (fd[0] >= 0) close(fd[0]);
    if (fd[1] >= 0) close(fd[1]);
    fd[0] = fd[1] = -1;
    return PZ_ERROR(c, PZ_ERR_IO, "rt_hil: UDP socket on 127.0.0.1: %s",
                    strerror(k));
}

int rt_hil_run(pz_ctx *c, const rt_hil_cfg *cfg, rt_plant *p,
               rt_excitation *exc, int nexc, const rt_loop_cfg *lcfg,
               const rt_ctrl *ctrl, rt_loop *L, rt_hil_result *res)
{
    rt_hil_ws ws;
    rt_hil_shm *sh = NULL;
    rt_hil_hal hh;
    rt_hal hal;
    double *ly = NULL, *lu = NULL, *lm = NULL, t0, sum = 0.0;
    uint8_t *ls = NULL;
    size_t shsize = 0, off;
    int fd[2] = {-1, -1}, st, i, status = 0;
    pid_t pid = -1;
    long idx, k;
    const int S = p->substeps;

    memset(res, 0, sizeof(*res));
    memset(&ws, 0, sizeof ws);
    if ((st = rt_hil_check(c, cfg, p, exc, nexc)) != PZ_OK) return st;
    for (i = 0; i < nexc; i++)
        if ((st = rt_excitation_prepare(c, &exc[i], i, p->h)) != PZ_OK)
            return st;
    ws.wsub = (double *)pz_calloc(c, (size_t)S * (size_t)p->nw + 1,
                                  sizeof(double));
    ws.yt = (double *)pz_calloc(c, (size_t)p->ny + 1, sizeof(double));
    ws.yadc = (double *)pz_calloc(c, (size_t)p->ny + 1, sizeof(double));
    ws.mv = (double *)pz_calloc(c, (size_t)p->nm + 1, sizeof(double));
    ws.up = (double *)pz_calloc(c, (size_t)p->nu + 1, sizeof(double));
    ws.q = (rt_hil_cmd *)pz_calloc(c, RT_HIL_QUEUE, sizeof(rt_hil_cmd));
    ws.late = (rt_hil_late *)pz_calloc(c, RT_HIL_MAX_EVENTS,
                                       sizeof(rt_hil_late));
    if (ws.wsub == NULL || ws.yt == NULL || ws.yadc == NULL || ws.mv == NULL
        || ws.up == NULL || ws.q == NULL || ws.late == NULL) {
        st = PZ_ERR_NOMEM;
        goto done;
    }
    /* shared memory: statistics, then the log */
    off = (sizeof(rt_hil_shm) + 63) / 64 * 64;
    shsize = off;
    if (cfg->log)
        shsize += (size_t)cfg->n * ((size_t)p->ny + (size_t)p->nu
                                    + (size_t)p->nm) * sizeof(double)
                  + (size_t)cfg->n;
    sh = (rt_hil_shm *)mmap(NULL, shsize, PROT_READ | PROT_WRITE,
                            MAP_SHARED | MAP_ANONYMOUS, -1, 0);
    if (sh == MAP_FAILED) {
        sh = NULL;
        st = PZ_ERROR(c, PZ_ERR_IO, "rt_hil: mmap of %zu bytes: %s", shsize,
                      strerror(errno));
        goto done;
    }
    if (cfg->log) {
        ly = (double *)((char *)sh + off);
        lu = ly + (size_t)cfg->n * (size_t)p->ny;
        lm = lu + (size_t)cfg->n * (size_t)p->nu;
        ls = (uint8_t *)(lm + (size_t)cfg->n * (size_t)p->nm);
    }
    if ((st = rt_udp_pair(c, fd)) != PZ_OK) goto done;
    if (cfg->log) {
        res->flags = (uint32_t *)pz_calloc(c, (size_t)cfg->n + 1,
                                           sizeof(uint32_t));
        if (res->flags == NULL) {
            st = PZ_ERR_NOMEM;
            goto done;
        }
    }

    /* the loop, with this harness's HAL */
    memset(&hh, 0, sizeof hh);
    hh.fd = fd[0];
    hh.cfg = cfg;
    hh.sh = sh;
    hal.user = &hh;
    hal.read = rt_hil_read;
    hal.write = rt_hil_write;
    hal.wait = NULL;
    if (rt_loop_init(L, lcfg, &hal, ctrl) != 0) {
        st = PZ_ERROR(c, PZ_ERR_INPUT, "rt_hil: the loop refused its "
                      "configuration (sizes %d x %d, ranges, counts)",
                      lcfg->ny, lcfg->nu);
        goto done;
    }

    t0 = rt_mono() + cfg->start_delay;
    sh->ctrl_ns = (int64_t)(t0 * 1e9);
    sh->seen_ns = (int64_t)(t0 * 1e9);
    hh.t0 = t0;
    hh.t00 = t0;
    pid = fork();
    if (pid < 0) {
        st = PZ_ERROR(c, PZ_ERR_IO, "rt_hil: fork: %s", strerror(errno));
        goto done;
    }
    if (pid == 0) {                       /* the plant process */
        close(fd[0]);
        prctl(PR_SET_PDEATHSIG, SIGKILL);
        rt_hil_plant(fd[1], cfg, p, exc, nexc, t0, sh, &ws, ly, lu, lm, ls);
        _exit(0);
    }
    close(fd[1]);
    fd[1] = -1;

    /* the controller's clock: deadlines t0 + k T + phase */
    res->ctrl.bin_us = 10.0;
    for (idx = 0; idx < cfg->n; idx++) {
        double tb = t0 + (double)__atomic_load_n(&sh->shift, __ATOMIC_ACQUIRE)
                         * cfg->T;
        double d = tb + (double)idx * cfg->T + cfg->phase, wake, work;
        long missed = 0, kk;
        if (rt_sleep_until(d) != 0) {
            st = PZ_ERROR(c, PZ_ERR_IO, "rt_hil: clock_nanosleep failed");
            goto done;
        }
        wake = rt_mono();
        __atomic_store_n(&sh->ctrl_ns, (int64_t)(wake * 1e9),
                         __ATOMIC_RELEASE);
        if (cfg->pause && wake - d >= cfg->T) {
            /* pause mode, a late wake: the plant moves the time base when
             * it was frozen too, or when it waited for this process; ask
             * it and wait (up to 1 s) for its answer, then take the base */
            double give_up = wake + 1.0;
            int64_t rq = __atomic_add_fetch(&sh->req, 1, __ATOMIC_ACQ_REL);
            while (__atomic_load_n(&sh->ack, __ATOMIC_ACQUIRE) < rq
                   && rt_mono() < give_up)
                usleep(50);
            tb = t0 + (double)__atomic_load_n(&sh->shift, __ATOMIC_ACQUIRE)
                      * cfg->T;
            d = tb + (double)idx * cfg->T + cfg->phase;
            if (d > rt_mono()) {              /* time stood still */
                if (rt_sleep_until(d) != 0) {
                    st = PZ_ERROR(c, PZ_ERR_IO, "rt_hil: clock_nanosleep "
                                  "failed");
                    goto done;
                }
                wake = rt_mono();
            }
        }
        hh.t0 = tb;
        rt_hist_add(&res->ctrl, (wake - d) * 1e6, &sum);
        /* a wake a period or more late: the deadlines that passed are
         * missed (no catch-up burst) */
        kk = (long)floor((wake - tb - cfg->phase) / cfg->T);
        if (kk > idx) {
            missed = kk - idx;
            idx = kk;
            res->ctrl.overruns++;
            res->ctrl.missed += missed;
            if (missed > res->ctrl.missed_max) res->ctrl.missed_max = missed;
            if (idx >= cfg->n) break;
        }
        hh.idx = idx;
        if (cfg->on_tick >= 0 && idx >= cfg->on_tick && !L->enabled)
            rt_loop_enable(L, 1);
        rt_loop_tick(L);
        rt_loop_waited(L, missed);
        if (res->flags != NULL) res->flags[idx] = L->active;
        res->ctrl.ticks++;
        work = (rt_mono() - wake) * 1e6;
        if (work > res->ctrl.work_max_us) res->ctrl.work_max_us = work;
    }
    res->ctrl.mean_us = res->ctrl.ticks > 0
                        ? sum / (double)res->ctrl.ticks : 0.0;
    res->ctrl.wall_s = rt_mono() - t0;
    res->lost = hh.lost;
    res->stale = hh.stale;

    /* the plant ends on its own after n ticks */
    for (k = 0; k < 2000; k++) {
        if (waitpid(pid, &status, WNOHANG) == pid) break;
        usleep(1000);
    }
    if (k == 2000) {
        kill(pid, SIGKILL);
        waitpid(pid, &status, 0);
    }
    pid = -1;
    res->plant_exit = WIFEXITED(status) ? WEXITSTATUS(status) : 128;
    if (!sh->done) {
        st = PZ_ERROR(c, PZ_ERR_IO, "rt_hil: the plant process did not "
                      "finish (exit status %d)", res->plant_exit);
        goto done;
    }
    res->plant = sh->plant;
    res->sent = sh->sent;
    res->withheld = sh->withheld;
    res->delayed = sh->delayed;
    res->commands = sh->commands;
    res->pauses = sh->pauses;
    res->cmd_delay_max_us = sh->cmd_delay_max_us;
    res->cmd_delay_mean_us = sh->commands > 0
                             ? sh->cmd_delay_sum_us / (double)sh->commands
                             : 0.0;
    if (cfg->log) {
        res->n = cfg->n;
        res->ny = p->ny;
        res->nu = p->nu;
        res->nm = p->nm;
        res->y = (double *)pz_malloc(c, (size_t)cfg->n * (size_t)p->ny + 1,
                                     sizeof(double));
        res->u = (double *)pz_malloc(c, (size_t)cfg->n * (size_t)p->nu + 1,
                                     sizeof(double));
        res->m = (double *)pz_malloc(c, (size_t)cfg->n * (size_t)p->nm + 1,
                                     sizeof(double));
        res->sent_flag = (uint8_t *)pz_malloc(c, (size_t)cfg->n + 1, 1);
        if (res->y == NULL || res->u == NULL || res->m == NULL
            || res->sent_flag == NULL) {
            st = PZ_ERR_NOMEM;
            goto done;
        }
        memcpy(res->y, ly, (size_t)cfg->n * (size_t)p->ny * sizeof(double));
        memcpy(res->u, lu, (size_t)cfg->n * (size_t)p->nu * sizeof(double));
        memcpy(res->m, lm, (size_t)cfg->n * (size_t)p->nm * sizeof(double));
        memcpy(res->sent_flag, ls, (size_t)cfg->n);
    }
    st = PZ_OK;
done:
    if (pid > 0) {
        kill(pid, SIGKILL);
        waitpid(pid, &status, 0);
    }
    if (fd[0] >= 0) close(fd[0]);
    if (fd[1] >= 0) close(fd[1]);
    if (sh != NULL) munmap(sh, shsize);
    pz_free(c, ws.wsub);
    pz_free(c, ws.yt);
    pz_free(c, ws.yadc);
    pz_free(c, ws.mv);
    pz_free(c, ws.up);
    pz_free(c, ws.q);
    pz_free(c, ws.late);
    if (st != PZ_OK) rt_hil_result_free(c, res);
    return st;
}
