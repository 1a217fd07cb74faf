/* rt_loop.c: the target-side fixed-rate loop and its fault handling (see
 * runtime/rt_loop.h for the contract and the order of one tick).
 *
 * C99, no heap, no stdio, no libm: NaN is detected as v != v (valid as long
 * as the target is not compiled with -ffinite-math-only / -ffast-math).
 * Failure modes: none at run time beyond the flags; rt_loop_init refuses a
 * configuration it cannot run.
 */
#include "runtime/rt_loop.h"

#include <stddef.h>

static int rt_is_nan(rt_real v) { return v != v; }

static int rt_is_finite(rt_real v)
{
    return !rt_is_nan(v) && v - v == (rt_real)0;   /* Inf - Inf is NaN */
}

void rt_loop_cfg_default(rt_loop_cfg *cfg, int ny, int nu)
{
    int i;
    cfg->ny = ny;
    cfg->nu = nu;
    for (i = 0; i < RT_MAX_NY; i++) {
        cfg->y_min[i] = (rt_real)-10;
        cfg->y_max[i] = (rt_real)10;
    }
    for (i = 0; i < RT_MAX_NU; i++) {
        cfg->u_min[i] = (rt_real)-200;
        cfg->u_max[i] = (rt_real)200;
    }
    cfg->stuck_samples = 200;
    cfg->max_dropped = 2;
    cfg->max_missed = 50;
    cfg->step_missed = 1;
    cfg->recover_samples = 100;
    cfg->safe_policy = RT_SAFE_RESET;
}

int rt_loop_init(rt_loop *L, const rt_loop_cfg *cfg, const rt_hal *hal,
                 const rt_ctrl *ctrl)
{
    int i;
    if (L == NULL || cfg == NULL || hal == NULL || ctrl == NULL) return -1;
    if (cfg->ny < 1 || cfg->ny > RT_MAX_NY || cfg->nu < 1
        || cfg->nu > RT_MAX_NU)
        return -1;
    if (ctrl->ny != cfg->ny || ctrl->nu != cfg->nu) return -1;
    if (hal->read == NULL || hal->write == NULL || ctrl->reset == NULL
        || ctrl->output == NULL || ctrl->update == NULL)
        return -1;
    for (i = 0; i < cfg->ny; i++)
        if (!(cfg->y_min[i] < cfg->y_max[i])) return -1;
    for (i = 0; i < cfg->nu; i++)
        if (!(cfg->u_min[i] <= (rt_real)0 && (rt_real)0 <= cfg->u_max[i]))
            return -1;
    if (cfg->stuck_samples < 0 || cfg->max_dropped < 0 || cfg->max_missed < 0
        || cfg->recover_samples < 0)
        return -1;
    {   /* zero the whole struct without memset (no libc needed) */
        unsigned char *p = (unsigned char *)L;
        size_t k;
        for (k = 0; k < sizeof(*L); k++) p[k] = 0;
    }
    L->cfg = *cfg;
    L->hal = *hal;
    L->ctrl = *ctrl;
    for (i = 0; i < cfg->ny; i++) {
        L->y[i] = (rt_real)0;
        L->y_good[i] = (rt_real)0;
        L->y_prev[i] = (rt_real)0;
    }
    for (i = 0; i < cfg->nu; i++) {
        L->u_cmd[i] = (rt_real)0;
        L->u[i] = (rt_real)0;
        L->u_applied[i] = (rt_real)0;
    }
    L->ctrl.reset(L->ctrl.s);
    return 0;
}

void rt_loop_enable(rt_loop *L, int on)
{
    if (on && !L->enabled) L->ctrl.reset(L->ctrl.s);
    L->enabled = on ? 1 : 0;
}

void rt_loop_clear_flags(rt_loop *L) { L->flags = 0; }

/* Check one raw sample of sensor i; returns its fault bits. */
static uint32_t rt_check_sample(rt_loop *L, int i, rt_real v)
{
    uint32_t bits = 0;
    if (rt_is_nan(v)) {
        bits |= RT_F_NAN;
        L->same[i] = 0;           /* NaN != NaN: the stuck count restarts */
    } else {
        if (!(v > L->cfg.y_min[i] && v < L->cfg.y_max[i])) bits |= RT_F_RANGE;
        if (L->ticks > 1 && v == L->y_prev[i])
            L->same[i]++;
        else
            L->same[i] = 1;
        if (L->cfg.stuck_samples > 0 && L->same[i] >= L->cfg.stuck_samples)
            bits |= RT_F_STUCK;
    }
    L->y_prev[i] = v;
    return bits;
}

uint32_t rt_loop_tick(rt_loop *L)
{
    const int ny = L->cfg.ny, nu = L->cfg.nu;
    rt_real raw[RT_MAX_NY];
    uint32_t act = 0, fault;
    int i;

    L->ticks++;
    /* 1. sample */
    if (L->hal.read(L->hal.user, raw) != 0) {
        act |= RT_F_DROPPED;
        L->dropped_count++;
        L->dropped_run++;
        if (L->dropped_run > L->cfg.max_dropped) {
            if (L->dropped_run == L->cfg.max_dropped + 1) L->dropout_count++;
            act |= RT_F_DROPOUT;
        }
        for (i = 0; i < ny; i++) L->y[i] = L->y_good[i];   /* hold */
    } else {
        uint32_t bad = 0;
        L->dropped_run = 0;
        /* 2. check every channel */
        for (i = 0; i < ny; i++) bad |= rt_check_sample(L, i, raw[i]);
        if (bad & RT_F_NAN) L->nan_count++;
        if (bad & RT_F_RANGE) L->range_count++;
        if (bad & RT_F_STUCK) L->stuck_count++;
        act |= bad;
        if (bad == 0)
            for (i = 0; i < ny; i++) L->y_good[i] = raw[i];
        for (i = 0; i < ny; i++) L->y[i] = L->y_good[i];
    }

    /* safe-state transitions */
    fault = act & (RT_F_NAN | RT_F_RANGE | RT_F_STUCK | RT_F_DROPOUT);
    if (fault) {
        if (!L->safe) L->safe_entries++;
        L->safe = 1;
        L->good_run = 0;
    } else if (L->safe) {
        L->good_run++;
        if (L->good_run >= L->cfg.recover_samples) {
            L->safe = 0;
            L->good_run = 0;
            if (L->cfg.safe_policy == RT_SAFE_RESET)
                L->ctrl.reset(L->ctrl.s);
        }
    }
    if (L->safe) {
        act |= RT_F_SAFE;
        L->safe_ticks++;
    }

    if (!L->enabled || L->safe) {
        /* 4. control off or safe state: u = 0, controller frozen */
        for (i = 0; i < nu; i++) {
            L->u_cmd[i] = (rt_real)0;
            L->u[i] = (rt_real)0;
        }
        if (L->hal.write(L->hal.user, L->u, L->u_applied) != 0) {
            act |= RT_F_WRITE;
            L->write_failures++;
        }
    } else {
        /* 3. output right after sampling, clip, write, update */
        int sat = 0;
        L->ctrl.output(L->ctrl.s, L->y, L->u_cmd);
        for (i = 0; i < nu; i++) {
            rt_real v = L->u_cmd[i];
            if (!rt_is_finite(v)) {
                v = (rt_real)0;                      /* a broken output: off */
                act |= RT_F_CTRL;
            } else if (v > L->cfg.u_max[i]) {
                v = L->cfg.u_max[i];
                sat = 1;
            } else if (v < L->cfg.u_min[i]) {
                v = L->cfg.u_min[i];
                sat = 1;
            }
            L->u[i] = v;
        }
        if (sat) {
            act |= RT_F_SAT;
            L->sat_count++;
        }
        if (L->hal.write(L->hal.user, L->u, L->u_applied) != 0) {
            act |= RT_F_WRITE;
            L->write_failures++;
            for (i = 0; i < nu; i++) L->u_applied[i] = L->u[i];
        }
        L->ctrl.update(L->ctrl.s, L->y, L->u_applied);
        if (L->ctrl.status != NULL) {
            uint32_t cs = L->ctrl.status(L->ctrl.s);
            if (cs != 0) act |= RT_F_CTRL;
            if (cs & L->ctrl.reset_mask) {
                L->ctrl.reset(L->ctrl.s);     /* an invalid state: restart */
                L->ctrl_resets++;
                act |= RT_F_CRESET;
            }
        }
    }
    L->active = act;
    L->flags |= act;
    return act;
}

void rt_loop_waited(rt_loop *L, long missed)
{
    if (missed != 0) {
        L->overrun_count += missed > 0 ? missed : 1;
        L->active |= RT_F_OVERRUN;
        L->flags |= RT_F_OVERRUN;
        if (missed > 0 && L->cfg.step_missed && (L->cfg.max_missed == 0
                           || missed <= L->cfg.max_missed)
            && L->enabled && !L->safe) {
            /* the missed ticks as dropped samples whose command could not
             * be written: step the controller on the held sample with the
             * command the actuator still holds, so that its internal
             * model keeps time with the plant (a skipped step would be a
             * phase slip of 2 pi f T per tone) */
            rt_real u[RT_MAX_NU];
            long k;
            for (k = 0; k < missed; k++) {
                L->ctrl.output(L->ctrl.s, L->y, u);
                L->ctrl.update(L->ctrl.s, L->y, L->u_applied);
                if (L->ctrl.status != NULL
                    && (L->ctrl.status(L->ctrl.s) & L->ctrl.reset_mask)) {
                    L->ctrl.reset(L->ctrl.s);
                    L->ctrl_resets++;
                    L->active |= RT_F_CTRL | RT_F_CRESET;
                    L->flags |= RT_F_CTRL | RT_F_CRESET;
                    break;
                }
            }
        }
        if (L->cfg.max_missed > 0 && missed > L->cfg.max_missed) {
            /* the state is stale by more than the loop may hold: as a
             * drop-out, the safe state until recover_samples good ticks */
            L->dropout_count++;
            if (!L->safe) L->safe_entries++;
            L->safe = 1;
            L->good_run = 0;
            L->active |= RT_F_DROPOUT | RT_F_SAFE;
            L->flags |= RT_F_DROPOUT | RT_F_SAFE;
        }
    }
}

uint32_t rt_loop_run(rt_loop *L, long n)
{
    long k;
    for (k = 0; k < n; k++) {
        rt_loop_tick(L);
        rt_loop_waited(L, L->hal.wait != NULL ? L->hal.wait(L->hal.user) : 0);
    }
    return L->flags;
}
