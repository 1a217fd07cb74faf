/* rt_sim.c: closed-loop simulation of the target-side loop against the
 * plant simulator, the metrics, and the closed-loop spectral radius (see
 * runtime/rt_sim.h).
 *
 * Workspace: the log (n ticks x (nw + ny + nu + nm) doubles, 8.6 MB for a
 * simulated minute of the synthetic truth model at 1 kHz); per tick no
 * allocation.  Failure modes: bad settings (PZ_ERR_INPUT), allocation
 * (PZ_ERR_NOMEM), eigenvalue solver failure (PZ_ERR_NUMERIC).
 */
#include "runtime/rt_sim.h"

#include <math.h>
#include <string.h>

#include <lapacke.h>

#include "design/expm.h"

void rt_sim_cfg_default(rt_sim_cfg *cfg)
{
    rt_loop_cfg lc;
    memset(cfg, 0, sizeof(*cfg));
    rt_loop_cfg_default(&lc, 1, 1);
    cfg->T = 1.0e-3;
    cfg->duration = 10.0;
    cfg->control_on = 5.0;
    rt_chain_default(&cfg->chain);
    cfg->seed = 1;
    cfg->ny = 1;
    cfg->nu = 1;
    cfg->stuck_samples = lc.stuck_samples;
    cfg->max_dropped = lc.max_dropped;
    cfg->recover_samples = lc.recover_samples;
    cfg->safe_policy = lc.safe_policy;
    cfg->log = 1;
}

void rt_sim_log_free(pz_ctx *c, rt_sim_log **lp)
{
    rt_sim_log *l;
    if (lp == NULL || *lp == NULL) return;
    l = *lp;
    pz_free(c, l->w);
    pz_free(c, l->y);
    pz_free(c, l->u);
    pz_free(c, l->m);
    pz_free(c, l->flags);
    pz_free(c, l);
    *lp = NULL;
}

/* ---- the simulated HAL --------------------------------------------------- */

typedef struct rt_simhal {
    const rt_sim_cfg *cfg;
    rt_plant *p;
    double t;                      /* time of the tick                      */
    const double *y_adc;           /* ADC readings of every plant sensor    */
    double last[RT_MAX_NY];        /* last value the read returned          */
    double *u_plant;               /* plant input (nu of the plant)         */
} rt_simhal;

static int rt_inj_active(const rt_inject *in, double t, int ch)
{
    return t >= in->t0 && t < in->t1 && (in->channel < 0 || in->channel == ch);
}

static int rt_simhal_read(void *user, double *y)
{
    rt_simhal *h = (rt_simhal *)user;
    const rt_sim_cfg *cfg = h->cfg;
    int j, k;
    for (k = 0; k < cfg->ninj; k++)
        if (cfg->inj[k].kind == RT_INJ_DROP && rt_inj_active(&cfg->inj[k],
                                                             h->t, -1))
            return 1;                                 /* the sample is lost */
    for (j = 0; j < cfg->ny; j++) {
        double v = h->y_adc[cfg->sensor[j]];
        for (k = 0; k < cfg->ninj; k++) {
            const rt_inject *in = &cfg->inj[k];
            if (!rt_inj_active(in, h->t, j)) continue;
            if (in->kind == RT_INJ_NAN) v = NAN;
            else if (in->kind == RT_INJ_STUCK) v = h->last[j];
            else if (in->kind == RT_INJ_VALUE) v = in->value;
        }
        h->last[j] = v;
        y[j] = v;
    }
    return 0;
}

static int rt_simhal_write(void *user, const double *u, double *u_applied)
{
    rt_simhal *h = (rt_simhal *)user;
    const rt_sim_cfg *cfg = h->cfg;
    int i;
    for (i = 0; i < cfg->nu; i++) {
        double ua = rt_chain_actuate(&cfg->chain, u[i], NULL);
        h->u_plant[cfg->actuator[i]] = ua;
        u_applied[i] = ua;
    }
    rt_plant_hold(h->p, h->u_plant);
    return 0;
}

static long rt_simhal_wait(void *user)
{
    (void)user;
    return 0;
}

/* ---- the run ------------------------------------------------------------- */

static int rt_sim_check(pz_ctx *c, const rt_sim_cfg *cfg, const rt_plant *p,
                        const rt_ctrl *ctrl)
{
    int i, st;
    if (!(cfg->duration > 0.0) || !isfinite(cfg->duration)
        || cfg->duration / cfg->T > 1e9)
        return PZ_ERROR(c, PZ_ERR_INPUT, "sim.duration = %g s: must be > 0 "
                        "and at most 1e9 periods", cfg->duration);
    if (!(cfg->control_on >= 0.0))
        return PZ_ERROR(c, PZ_ERR_INPUT, "sim.control_on = %g s: must be >= "
                        "0", cfg->control_on);
    if (fabs(cfg->T - p->T) > 1e-12 * p->T)
        return PZ_ERROR(c, PZ_ERR_INPUT, "sim: the plant was discretized for "
                        "T = %g s, the loop runs at %g s", p->T, cfg->T);
    if (cfg->ny < 1 || cfg->ny > RT_MAX_NY || cfg->nu < 1
        || cfg->nu > RT_MAX_NU || ctrl->ny != cfg->ny || ctrl->nu != cfg->nu)
        return PZ_ERROR(c, PZ_ERR_INPUT, "sim: the controller has %d inputs "
                        "and %d outputs, the loop %d and %d", ctrl->ny,
                        ctrl->nu, cfg->ny, cfg->nu);
    for (i = 0; i < cfg->ny; i++)
        if (cfg->sensor[i] < 0 || cfg->sensor[i] >= p->ny)
            return PZ_ERROR(c, PZ_ERR_INPUT, "sim: controller input %d reads "
                            "plant output %d of %d", i + 1, cfg->sensor[i] + 1,
                            p->ny);
    for (i = 0; i < cfg->nu; i++)
        if (cfg->actuator[i] < 0 || cfg->actuator[i] >= p->nu)
            return PZ_ERROR(c, PZ_ERR_INPUT, "sim: controller output %d drives "
                            "plant input %d of %d", i + 1,
                            cfg->actuator[i] + 1, p->nu);
    for (i = 0; i < cfg->nexc; i++)
        if (cfg->exc[i].channel < 0 || cfg->exc[i].channel >= p->nw)
            return PZ_ERROR(c, PZ_ERR_INPUT, "sim.excitation[%d]: channel %d "
                            "does not exist (%d disturbance inputs)", i,
                            cfg->exc[i].channel + 1, p->nw);
    if ((st = rt_chain_check(c, &cfg->chain)) != PZ_OK) return st;
    if (cfg->stuck_samples < 0)
        return PZ_ERROR(c, PZ_ERR_INPUT, "sim.stuck_samples = %ld: must be "
                        ">= 0", cfg->stuck_samples);
    return PZ_OK;
}

int rt_sim_run(pz_ctx *c, const rt_sim_cfg *cfg, rt_plant *p,
               const rt_ctrl *ctrl, rt_sim_log **logp, rt_loop *loop_out)
{
    rt_sim_log *log = NULL;
    rt_loop L;
    rt_loop_cfg lc;
    rt_hal hal;
    rt_simhal sh;
    rt_rng rng;
    double *wsub = NULL, *yt = NULL, *yadc = NULL, *mv = NULL, *up = NULL;
    double ylo, yhi, ulo, uhi;
    long n, k, kon, pending = 0;
    int st, i, j, l;
    const int nw = p->nw, S = p->substeps;

    if (logp != NULL) *logp = NULL;
    if ((st = rt_sim_check(c, cfg, p, ctrl)) != PZ_OK) return st;
    for (i = 0; i < cfg->nexc; i++)
        if ((st = rt_excitation_prepare(c, &cfg->exc[i], i, p->h)) != PZ_OK)
            return st;
    n = (long)floor(cfg->duration / cfg->T + 0.5);
    kon = (long)ceil(cfg->control_on / cfg->T - 1e-9);

    wsub = (double *)pz_calloc(c, (size_t)S * (size_t)nw + 1, sizeof(double));
    yt = (double *)pz_calloc(c, (size_t)p->ny + 1, sizeof(double));
    yadc = (double *)pz_calloc(c, (size_t)p->ny + 1, sizeof(double));
    mv = (double *)pz_calloc(c, (size_t)p->nm + 1, sizeof(double));
    up = (double *)pz_calloc(c, (size_t)p->nu + 1, sizeof(double));
    if (wsub == NULL || yt == NULL || yadc == NULL || mv == NULL || up == NULL) {
        st = PZ_ERR_NOMEM;
        goto done;
    }
    if (cfg->log) {
        log = (rt_sim_log *)pz_calloc(c, 1, sizeof(*log));
        if (log == NULL) { st = PZ_ERR_NOMEM; goto done; }
        log->n = n;
        log->nw = nw;
        log->ny = p->ny;
        log->nu = p->nu;
        log->nm = p->nm;
        log->T = cfg->T;
        log->w = (double *)pz_malloc(c, (size_t)n * (size_t)nw + 1,
                                     sizeof(double));
        log->y = (double *)pz_malloc(c, (size_t)n * (size_t)p->ny + 1,
                                     sizeof(double));
        log->u = (double *)pz_malloc(c, (size_t)n * (size_t)p->nu + 1,
                                     sizeof(double));
        log->m = (double *)pz_malloc(c, (size_t)n * (size_t)p->nm + 1,
                                     sizeof(double));
        log->flags = (uint32_t *)pz_malloc(c, (size_t)n + 1, sizeof(uint32_t));
        if (log->w == NULL || log->y == NULL || log->u == NULL
            || log->m == NULL || log->flags == NULL) {
            st = PZ_ERR_NOMEM;
            goto done;
        }
    }

    /* the loop, with the HAL's ranges from the signal chain */
    rt_loop_cfg_default(&lc, cfg->ny, cfg->nu);
    rt_chain_adc_rails(&cfg->chain, &ylo, &yhi);
    rt_chain_u_limits(&cfg->chain, &ulo, &uhi);
    for (j = 0; j < cfg->ny; j++) {
        lc.y_min[j] = ylo;              /* a reading at a rail is clipped */
        lc.y_max[j] = yhi;
    }
    for (i = 0; i < cfg->nu; i++) {
        lc.u_min[i] = ulo;
        lc.u_max[i] = uhi;
    }
    lc.stuck_samples = cfg->stuck_samples;
    lc.max_dropped = cfg->max_dropped;
    lc.recover_samples = cfg->recover_samples;
    lc.safe_policy = cfg->safe_policy;
    memset(&sh, 0, sizeof sh);
    sh.cfg = cfg;
    sh.p = p;
    sh.y_adc = yadc;
    sh.u_plant = up;
    hal.user = &sh;
    hal.read = rt_simhal_read;
    hal.write = rt_simhal_write;
    hal.wait = rt_simhal_wait;
    if (rt_loop_init(&L, &lc, &hal, ctrl) != 0) {
        st = PZ_ERROR(c, PZ_ERR_INPUT, "sim: the loop refused its "
                      "configuration (sizes %d x %d, ranges, counts)", cfg->ny,
                      cfg->nu);
        goto done;
    }
    rt_plant_reset(p);
    rt_rng_seed(&rng, cfg->seed);

    for (k = 0; k < n; k++) {
        double t = (double)k * cfg->T;
        int missed = 0;
        uint32_t fl;
        /* 1. shaker force over the sub-steps */
        for (j = 0; j < S; j++) {
            double ts = t + (double)j * p->h;
            double *ws = wsub + (size_t)j * (size_t)nw;
            for (l = 0; l < nw; l++) ws[l] = 0.0;
            for (i = 0; i < cfg->nexc; i++)
                ws[cfg->exc[i].channel] += rt_excitation_next(&cfg->exc[i], ts);
            for (i = 0; i < cfg->ninj; i++)
                if (cfg->inj[i].kind == RT_INJ_SHAKE
                    && rt_inj_active(&cfg->inj[i], ts, -1))
                    for (l = 0; l < nw; l++)
                        if (cfg->inj[i].channel < 0 || cfg->inj[i].channel == l)
                            ws[l] += cfg->inj[i].value;
        }
        /* 2. sample every sensor with the held u[k-1], through the ADC */
        rt_plant_sample(p, wsub, yt, mv);
        for (i = 0; i < p->ny; i++)
            yadc[i] = rt_chain_sense(&cfg->chain, &rng, yt[i]);
        if (k == kon) rt_loop_enable(&L, 1);
        for (i = 0; i < cfg->ninj; i++)
            if (cfg->inj[i].kind == RT_INJ_OVERRUN
                && rt_inj_active(&cfg->inj[i], t, -1))
                missed = 1;
        /* 3-4. the loop, unless this tick is missed */
        sh.t = t;
        if (missed) {
            pending++;
            fl = RT_F_OVERRUN;
        } else {
            if (pending > 0) rt_loop_waited(&L, pending);
            pending = 0;
            fl = rt_loop_tick(&L) | (L.active & RT_F_OVERRUN);
        }
        if (log != NULL) {
            memcpy(log->w + (size_t)k * (size_t)nw, wsub,
                   (size_t)nw * sizeof(double));
            memcpy(log->y + (size_t)k * (size_t)p->ny, yadc,
                   (size_t)p->ny * sizeof(double));
            memcpy(log->u + (size_t)k * (size_t)p->nu, up,
                   (size_t)p->nu * sizeof(double));
            memcpy(log->m + (size_t)k * (size_t)p->nm, mv,
                   (size_t)p->nm * sizeof(double));
            log->flags[k] = fl;
        }
        /* 5. advance one period with the held command */
        rt_plant_advance(p, wsub);
    }
    if (pending > 0) rt_loop_waited(&L, pending);
    if (loop_out != NULL) *loop_out = L;
    st = PZ_OK;
done:
    pz_free(c, wsub);
    pz_free(c, yt);
    pz_free(c, yadc);
    pz_free(c, mv);
    pz_free(c, up);
    if (st != PZ_OK || logp == NULL)
        rt_sim_log_free(c, &log);
    else
        *logp = log;
    return st;
}

/* ---- metrics ------------------------------------------------------------- */

double rt_log_rms(const double *v, int ncol, int j, long k0, long k1)
{
    double s = 0.0;
    long k;
    if (k1 <= k0) return 0.0;
    for (k = k0; k < k1; k++) {
        double x = v[(size_t)k * (size_t)ncol + (size_t)j];
        s += x * x;
    }
    return sqrt(s / (double)(k1 - k0));
}

void rt_metrics_free(pz_ctx *c, rt_metrics *mt)
{
    PZ_FREE(c, &mt->y_before);
    PZ_FREE(c, &mt->y_after);
    PZ_FREE(c, &mt->y_ratio);
    PZ_FREE(c, &mt->m_before);
    PZ_FREE(c, &mt->m_after);
    PZ_FREE(c, &mt->m_ratio);
}

static double rt_ratio(double after, double before)
{
    return before > 0.0 ? after / before : (after > 0.0 ? HUGE_VAL : 0.0);
}

int rt_metrics_compute(pz_ctx *c, const rt_sim_log *log,
                       const rt_sim_cfg *cfg, int fb, rt_metrics *mt)
{
    long kon, k0, a0, a1, k;
    int i;
    double ton = cfg->control_on, T = log->T;
    memset(mt, 0, sizeof(*mt));
    if (ton < 2.0 - 1e-9)
        return PZ_ERROR(c, PZ_ERR_INPUT, "sim.control_on = %g s: the metrics "
                        "need 2 s of uncontrolled response before switch-on",
                        ton);
    if (cfg->duration < ton + 3.0 - 1e-9)
        return PZ_ERROR(c, PZ_ERR_INPUT, "sim.duration = %g s: the metrics "
                        "need the run to last until sim.control_on + 3 s = %g "
                        "s", cfg->duration, ton + 3.0);
    if (fb < 0 || fb >= log->ny)
        return PZ_ERROR(c, PZ_ERR_INTERNAL, "metrics: feedback sensor %d of "
                        "%d", fb, log->ny);
    kon = (long)ceil(ton / T - 1e-9);
    k0 = kon - (long)floor(2.0 / T + 0.5);
    a0 = kon + (long)floor(1.0 / T + 0.5);
    a1 = kon + (long)floor(3.0 / T + 0.5);
    if (a1 > log->n) a1 = log->n;
    mt->ny = log->ny;
    mt->nm = log->nm;
    mt->fb = fb;
    mt->t_on = ton;
    mt->y_before = (double *)pz_calloc(c, (size_t)log->ny + 1, sizeof(double));
    mt->y_after = (double *)pz_calloc(c, (size_t)log->ny + 1, sizeof(double));
    mt->y_ratio = (double *)pz_calloc(c, (size_t)log->ny + 1, sizeof(double));
    mt->m_before = (double *)pz_calloc(c, (size_t)log->nm + 1, sizeof(double));
    mt->m_after = (double *)pz_calloc(c, (size_t)log->nm + 1, sizeof(double));
    mt->m_ratio = (double *)pz_calloc(c, (size_t)log->nm + 1, sizeof(double));
    if (mt->y_before == NULL || mt->y_after == NULL || mt->y_ratio == NULL
        || mt->m_before == NULL || mt->m_after == NULL || mt->m_ratio == NULL) {
        rt_metrics_free(c, mt);
        return PZ_ERR_NOMEM;
    }
    for (i = 0; i < log->ny; i++) {
        mt->y_before[i] = rt_log_rms(log->y, log->ny, i, k0, kon);
        mt->y_after[i] = rt_log_rms(log->y, log->ny, i, a0, a1);
        mt->y_ratio[i] = rt_ratio(mt->y_after[i], mt->y_before[i]);
    }
    for (i = 0; i < log->nm; i++) {
        mt->m_before[i] = rt_log_rms(log->m, log->nm, i, k0, kon);
        mt->m_after[i] = rt_log_rms(log->m, log->nm, i, a0, a1);
        mt->m_ratio[i] = rt_ratio(mt->m_after[i], mt->m_before[i]);
    }
    mt->amplitude_ratio = mt->y_ratio[fb];
    for (i = 0; i < cfg->nu; i++) {
        int j = cfg->actuator[i];
        double r = rt_log_rms(log->u, log->nu, j, a0, a1);
        if (r > mt->u_rms) mt->u_rms = r;
        for (k = kon; k < log->n; k++) {
            double v = fabs(log->u[(size_t)k * (size_t)log->nu + (size_t)j]);
            if (v > mt->u_peak) mt->u_peak = v;
        }
    }
    for (k = 0; k < log->n; k++)
        if (log->flags[k] & RT_F_SAT) mt->sat_ticks++;
    return PZ_OK;
}

/* ---- closed-loop spectral radius ------------------------------------------ */

int rt_closed_loop_radius(pz_ctx *c, const rt_model *m, double T,
                          const pz_mat *Ac, const pz_mat *Bc,
                          const pz_mat *Cc, const pz_mat *Dc,
                          const int *sensor, const int *actuator, double *rho)
{
    pz_mat *Phi = NULL, *Gam = NULL, *Eps = NULL, *M = NULL;
    double *wr = NULL, *wi = NULL;
    int nx = m->nx, ns = Ac->m, ny = Bc->n, nu = Cc->m, N, i, j, a, b;
    int st, info;
    *rho = HUGE_VAL;
    if (Ac->n != ns || Bc->m != ns || Cc->n != ns || Dc->m != nu
        || Dc->n != ny)
        return PZ_ERROR(c, PZ_ERR_INPUT, "closed loop: controller sizes Ac "
                        "%dx%d Bc %dx%d Cc %dx%d Dc %dx%d do not match",
                        Ac->m, Ac->n, Bc->m, Bc->n, Cc->m, Cc->n, Dc->m,
                        Dc->n);
    for (i = 0; i < ny; i++)
        if (sensor[i] < 0 || sensor[i] >= m->ny)
            return PZ_ERROR(c, PZ_ERR_INPUT, "closed loop: sensor %d out of "
                            "range", sensor[i] + 1);
    for (i = 0; i < nu; i++)
        if (actuator[i] < 0 || actuator[i] >= m->nu)
            return PZ_ERROR(c, PZ_ERR_INPUT, "closed loop: actuator %d out of "
                            "range", actuator[i] + 1);
    if ((st = dsn_zoh(c, m->A, m->B, NULL, T, &Phi, &Gam, NULL)) != PZ_OK)
        goto done;
    N = nx + ns + nu;
    if ((st = pz_mat_new(c, N, N, &M)) != PZ_OK) goto done;
    /* u[k] = Dc Cy x + Cc s + Dc Dy up, with Cy = C(sensor,:),
     * Dy = D(sensor, actuator): row block U = [Dc Cy, Cc, Dc Dy] */
    for (a = 0; a < nu; a++) {
        for (j = 0; j < nx; j++) {
            double v = 0.0;
            for (b = 0; b < ny; b++)
                v += PZ_AT(Dc, a, b) * PZ_AT(m->C, sensor[b], j);
            PZ_AT(M, nx + ns + a, j) = v;
        }
        for (j = 0; j < ns; j++) PZ_AT(M, nx + ns + a, nx + j) = PZ_AT(Cc, a, j);
        for (j = 0; j < nu; j++) {
            double v = 0.0;
            for (b = 0; b < ny; b++)
                v += PZ_AT(Dc, a, b) * PZ_AT(m->D, sensor[b], actuator[j]);
            PZ_AT(M, nx + ns + a, nx + ns + j) = v;
        }
    }
    /* x[k+1] = Phi x + Gamma_a u[k] */
    for (j = 0; j < N; j++)
        for (i = 0; i < nx; i++) {
            double v = j < nx ? PZ_AT(Phi, i, j) : 0.0;
            for (a = 0; a < nu; a++)
                v += PZ_AT(Gam, i, actuator[a]) * PZ_AT(M, nx + ns + a, j);
            PZ_AT(M, i, j) = v;
        }
    /* s[k+1] = Ac s + Bc (Cy x + Dy up) */
    for (i = 0; i < ns; i++) {
        for (j = 0; j < nx; j++) {
            double v = 0.0;
            for (b = 0; b < ny; b++)
                v += PZ_AT(Bc, i, b) * PZ_AT(m->C, sensor[b], j);
            PZ_AT(M, nx + i, j) = v;
        }
        for (j = 0; j < ns; j++) PZ_AT(M, nx + i, nx + j) = PZ_AT(Ac, i, j);
        for (j = 0; j < nu; j++) {
            double v = 0.0;
            for (b = 0; b < ny; b++)
                v += PZ_AT(Bc, i, b) * PZ_AT(m->D, sensor[b], actuator[j]);
            PZ_AT(M, nx + i, nx + ns + j) = v;
        }
    }
    wr = (double *)pz_malloc(c, (size_t)N + 1, sizeof(double));
    wi = (double *)pz_malloc(c, (size_t)N + 1, sizeof(double));
    if (wr == NULL || wi == NULL) { st = PZ_ERR_NOMEM; goto done; }
    info = LAPACKE_dgeev(LAPACK_COL_MAJOR, 'N', 'N', N, M->x, N, wr, wi, NULL,
                         1, NULL, 1);
    if (info != 0) {
        st = PZ_ERROR(c, PZ_ERR_NUMERIC, "closed loop: dgeev failed (info "
                      "%d) on the %d-state closed loop", info, N);
        goto done;
    }
    *rho = 0.0;
    for (i = 0; i < N; i++) {
        double r = hypot(wr[i], wi[i]);
        if (r > *rho) *rho = r;
    }
    st = PZ_OK;
done:
    pz_mat_free(c, &Phi);
    pz_mat_free(c, &Gam);
    pz_mat_free(c, &Eps);
    pz_mat_free(c, &M);
    pz_free(c, wr);
    pz_free(c, wi);
    return st;
}
