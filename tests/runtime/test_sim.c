/* test_sim.c: the closed-loop simulation (runtime/rt_sim.h) on the
 * synthetic model (tests/data/synthetic, README there), with the
 * reference double controller of tests/support/rt_refctrl (development
 * stand-in for the generated code: same contract, the brief's controller
 * form).  Pair A2R (plant input u5) / S2L (plant output y2).
 *
 * Oracles:
 *  - nominal spectral radius: design model + controller, analysis.yaml
 *    closed_loop.spectral_radius = 0.998655787022596 (scipy, generate.py);
 *  - nominal tone rejection: an internal model rejects its tones exactly in
 *    steady state (analysis.yaml: |T_wy| / |G_wy| ~ 1e-18), so the tone
 *    amplitudes at the feedback sensor (least-squares fit of sin/cos at the
 *    three tones over the last second) must fall below 1e-3 of the
 *    uncontrolled ones once the slowest closed-loop mode has decayed: with
 *    rho = 0.998656 per 1 ms sample, 1e-3 takes ln(1e-3) / ln(rho) = 5136
 *    samples = 5.1 s; the switch-on transient starts at up to a few times
 *    the uncontrolled amplitude, so the run goes on 12 s after switch-on
 *    (rho^11000 = 3.8e-7 at the start of the last second);
 *  - truth model: closed-loop spectral radius < 1; metrics reported;
 *  - faults (truth model, default signal chain): the applied u stays within
 *    the actuator limits, the flags are set, and the loop recovers: the
 *    feedback sensor's RMS over [12, 14) s is back below 10 % of the
 *    uncontrolled RMS over the same window.
 */
#include "pz_test.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include <lapacke.h>

#include "core/dense.h"
#include "rt_refctrl.h"
#include "runtime/rt_plant.h"
#include "runtime/rt_sim.h"

#define PI 3.14159265358979323846
static const double TONES[3] = {9.573, 23.333, 31.439};
enum { FB = 1, ACT = 4 };            /* S2L, A2R (0-based plant channels) */

typedef struct setup {
    rt_model *m;
    rt_plant *p;
    rt_refctrl *r;
    rt_ctrl ops;
    rt_excitation exc[4];
    rt_sim_cfg cfg;
} setup;

static void setup_open(pz_ctx *c, setup *s, const char *model)
{
    memset(s, 0, sizeof *s);
    assert_int_equal(rt_model_load(c, pz_test_src(model), &s->m), PZ_OK);
    assert_int_equal(rt_plant_new(c, s->m, 1e-3, 1, &s->p), PZ_OK);
    assert_int_equal(rt_refctrl_load(c, pz_test_src("tests/data/synthetic/design"),
                                     &s->r), PZ_OK);
    rt_refctrl_ops(s->r, &s->ops);
    rt_sim_cfg_default(&s->cfg);
    s->cfg.ny = 1;
    s->cfg.nu = 1;
    s->cfg.sensor[0] = FB;
    s->cfg.actuator[0] = ACT;
    s->cfg.exc = s->exc;
}

static void setup_close(pz_ctx *c, setup *s)
{
    rt_plant_free(c, &s->p);
    rt_model_free(c, &s->m);
    rt_refctrl_free(c, &s->r);
}

static void add_sine(setup *s, double f, double a)
{
    rt_excitation *e = &s->exc[s->cfg.nexc++];
    memset(e, 0, sizeof *e);
    e->kind = RT_EX_SINE;
    e->f = f;
    e->amplitude = a;
}

/* amplitudes of the three tones in column j of y over ticks [k0, k1), by
 * least squares on [sin cos] of each tone */
static void tone_amplitudes(const rt_sim_log *log, int j, long k0, long k1,
                            double amp[3])
{
    int n = (int)(k1 - k0), i, t;
    double *A = test_calloc((size_t)n * 6, sizeof(double));
    double *b = test_calloc((size_t)n, sizeof(double));
    for (i = 0; i < n; i++) {
        double tt = (double)(k0 + i) * log->T;
        for (t = 0; t < 3; t++) {
            A[(size_t)(2 * t) * (size_t)n + (size_t)i] = sin(2 * PI * TONES[t] * tt);
            A[(size_t)(2 * t + 1) * (size_t)n + (size_t)i] = cos(2 * PI * TONES[t] * tt);
        }
        b[i] = log->y[(size_t)(k0 + i) * (size_t)log->ny + (size_t)j];
    }
    assert_int_equal(LAPACKE_dgels(LAPACK_COL_MAJOR, 'N', n, 6, 1, A, n, b, n), 0);
    for (t = 0; t < 3; t++) amp[t] = hypot(b[2 * t], b[2 * t + 1]);
    test_free(A);
    test_free(b);
}

static void ideal_chain(rt_chain *ch)
{
    rt_chain_default(ch);
    ch->dac_bits = 0;
    ch->adc_bits = 0;
    ch->noise_rms = 0.0;
    ch->dac_min = -1e6;
    ch->dac_max = 1e6;
    ch->amp_limit = 1e9;
    ch->adc_min = -1e6;
    ch->adc_max = 1e6;
}

static void test_nominal_radius(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    setup s;
    double rho;
    int sens = FB, act = ACT;
    setup_open(c, &s, "tests/data/synthetic/reduce");
    assert_int_equal(rt_closed_loop_radius(c, s.m, 1e-3, s.r->Ac, s.r->Bc,
                                           s.r->Cc, s.r->Dc, &sens, &act, &rho),
                     PZ_OK);
    print_message("nominal closed-loop spectral radius %.15f\n", rho);
    /* analysis.yaml closed_loop.spectral_radius (scipy); the extra u[k-1]
     * states add zero eigenvalues (D = 0) */
    assert_close(rho, 0.998655787022596, 1e-9, 0);
    setup_close(c, &s);
}

static void test_nominal_rejection(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    setup s;
    rt_sim_log *off = NULL, *on = NULL;
    double a_off[3], a_on[3];
    long n;
    int t;
    setup_open(c, &s, "tests/data/synthetic/reduce");   /* plant = design */
    ideal_chain(&s.cfg.chain);
    s.cfg.stuck_samples = 0;
    for (t = 0; t < 3; t++) add_sine(&s, TONES[t], 1.0);
    s.cfg.duration = 14.0;
    s.cfg.control_on = 1e9;                              /* never */
    assert_int_equal(rt_sim_run(c, &s.cfg, s.p, &s.ops, &off, NULL), PZ_OK);
    s.cfg.control_on = 2.0;
    assert_int_equal(rt_sim_run(c, &s.cfg, s.p, &s.ops, &on, NULL), PZ_OK);
    n = on->n;
    tone_amplitudes(off, FB, n - 1000, n, a_off);
    tone_amplitudes(on, FB, n - 1000, n, a_on);
    for (t = 0; t < 3; t++) {
        print_message("tone %.3f Hz: uncontrolled %.4g V, controlled %.3g V, "
                      "ratio %.3g (last second, 12 s after switch-on)\n",
                      TONES[t], a_off[t], a_on[t], a_on[t] / a_off[t]);
        assert_true(a_on[t] < 1e-3 * a_off[t]);
    }
    rt_sim_log_free(c, &off);
    rt_sim_log_free(c, &on);
    setup_close(c, &s);
}

static void test_truth_metrics(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    setup s;
    rt_sim_log *log = NULL;
    rt_metrics mt;
    rt_loop L;
    double rho;
    int sens = FB, act = ACT, i;
    setup_open(c, &s, "tests/data/synthetic/reduce/truth");
    assert_int_equal(rt_closed_loop_radius(c, s.m, 1e-3, s.r->Ac, s.r->Bc,
                                           s.r->Cc, s.r->Dc, &sens, &act, &rho),
                     PZ_OK);
    print_message("truth closed-loop spectral radius %.12f\n", rho);
    assert_true(rho < 1.0);
    add_sine(&s, TONES[0], 1.0);
    s.cfg.duration = 10.0;
    s.cfg.control_on = 5.0;
    assert_int_equal(rt_sim_run(c, &s.cfg, s.p, &s.ops, &log, &L), PZ_OK);
    assert_int_equal(rt_metrics_compute(c, log, &s.cfg, FB, &mt), PZ_OK);
    print_message("truth, f1 sine 1 N: amplitude_ratio %.4g, u_rms %.3g V, "
                  "u_peak %.3g V, sat %ld\n", mt.amplitude_ratio, mt.u_rms,
                  mt.u_peak, mt.sat_ticks);
    for (i = 0; i < mt.ny; i++)
        print_message("  y%d ratio %.4g\n", i + 1, mt.y_ratio[i]);
    for (i = 0; i < mt.nm; i++)
        print_message("  m%d ratio %.4g\n", i + 1, mt.m_ratio[i]);
    assert_true(mt.amplitude_ratio < 0.05);
    assert_int_equal(L.safe_entries, 0);
    rt_metrics_free(c, &mt);
    rt_sim_log_free(c, &log);
    /* metrics need 2 s before and 3 s after switch-on */
    s.cfg.duration = 7.0;
    assert_int_equal(rt_sim_run(c, &s.cfg, s.p, &s.ops, &log, NULL), PZ_OK);
    assert_status_msg(c, rt_metrics_compute(c, log, &s.cfg, FB, &mt),
                      PZ_ERR_INPUT, "sim.duration|8");
    rt_sim_log_free(c, &log);
    setup_close(c, &s);
}

/* ---- fault injection on the truth model --------------------------------- */

static double uncontrolled_rms(pz_ctx *c, setup *s)
{
    rt_sim_log *log = NULL;
    double on = s->cfg.control_on, r;
    s->cfg.control_on = 1e9;
    assert_int_equal(rt_sim_run(c, &s->cfg, s->p, &s->ops, &log, NULL), PZ_OK);
    r = rt_log_rms(log->y, log->ny, FB, 12000, 14000);
    rt_sim_log_free(c, &log);
    s->cfg.control_on = on;
    return r;
}

static void run_fault(pz_ctx *c, const rt_inject *inj, int ninj,
                      double amp_limit, uint32_t want, rt_loop *L)
{
    setup s;
    rt_sim_log *log = NULL;
    double ref, rec, ulo, uhi, umax = 0.0;
    long k;
    setup_open(c, &s, "tests/data/synthetic/reduce/truth");
    add_sine(&s, TONES[0], 1.0);
    s.cfg.chain.amp_limit = amp_limit;
    s.cfg.duration = 14.0;
    s.cfg.control_on = 2.0;
    s.cfg.stuck_samples = 50;
    if (ninj > 0 && inj[0].kind == RT_INJ_SHAKE) {
        /* a 30 N burst at f1 for 3 s: more than the actuator can cancel */
        rt_excitation *e = &s.exc[s.cfg.nexc++];
        memset(e, 0, sizeof *e);
        e->kind = RT_EX_SINE;
        e->f = TONES[0];
        e->amplitude = inj[0].value;
        e->t0 = inj[0].t0;
        e->t1 = inj[0].t1;
    } else {
        s.cfg.inj = inj;
        s.cfg.ninj = ninj;
    }
    ref = uncontrolled_rms(c, &s);
    assert_int_equal(rt_sim_run(c, &s.cfg, s.p, &s.ops, &log, L), PZ_OK);
    rt_chain_u_limits(&s.cfg.chain, &ulo, &uhi);
    for (k = 0; k < log->n; k++) {
        double u = log->u[(size_t)k * (size_t)log->nu + ACT];
        assert_true(u >= ulo && u <= uhi);           /* bounded */
        umax = fmax(umax, fabs(u));
    }
    rec = rt_log_rms(log->y, log->ny, FB, 12000, 14000);
    print_message("flags %#x, safe entries %ld, safe ticks %ld, sat ticks %ld, "
                  "|u| max %.1f V; RMS [12,14) s %.3g V vs uncontrolled %.3g V\n",
                  L->flags, L->safe_entries, L->safe_ticks, L->sat_count, umax,
                  rec, ref);
    assert_true((L->flags & want) == want);          /* flagged */
    assert_true(rec < 0.1 * ref);                    /* recovered */
    assert_false(L->safe);
    rt_sim_log_free(c, &log);
    setup_close(c, &s);
}

static void test_fault_nan(void **state)
{
    rt_inject in = {RT_INJ_NAN, 0, 4.0, 4.5, 0.0};
    rt_loop L;
    run_fault((pz_ctx *)*state, &in, 1, 200.0, RT_F_NAN | RT_F_SAFE, &L);
    assert_int_equal(L.nan_count, 500);
    assert_int_equal(L.safe_entries, 1);
}

static void test_fault_stuck(void **state)
{
    rt_inject in = {RT_INJ_STUCK, 0, 4.0, 5.0, 0.0};
    rt_loop L;
    run_fault((pz_ctx *)*state, &in, 1, 200.0, RT_F_STUCK | RT_F_SAFE, &L);
    /* the read repeats the sample of t = 3.999 s: 1001 identical samples,
     * stuck from the 50th */
    assert_int_equal(L.stuck_count, 1001 - 49);
}

static void test_fault_range(void **state)
{
    rt_inject in = {RT_INJ_VALUE, 0, 4.0, 4.2, 12.0};   /* beyond +10 V */
    rt_loop L;
    run_fault((pz_ctx *)*state, &in, 1, 200.0, RT_F_RANGE | RT_F_SAFE, &L);
    assert_int_equal(L.range_count, 200);
}

static void test_fault_dropped(void **state)
{
    /* single lost samples (held) and a 100 ms drop-out (safe state) */
    rt_inject in[3] = {{RT_INJ_DROP, -1, 3.0, 3.001, 0.0},
                       {RT_INJ_DROP, -1, 3.5, 3.002, 0.0},
                       {RT_INJ_DROP, -1, 4.0, 4.1, 0.0}};
    rt_loop L;
    in[1].t1 = 3.502;
    run_fault((pz_ctx *)*state, in, 3, 200.0,
              RT_F_DROPPED | RT_F_DROPOUT | RT_F_SAFE, &L);
    assert_int_equal(L.dropout_count, 1);
    assert_int_equal(L.safe_entries, 1);
}

static void test_fault_overrun(void **state)
{
    rt_inject in[2] = {{RT_INJ_OVERRUN, -1, 4.0, 4.003, 0.0},
                       {RT_INJ_OVERRUN, -1, 5.0, 5.001, 0.0}};
    rt_loop L;
    run_fault((pz_ctx *)*state, in, 2, 200.0, RT_F_OVERRUN, &L);
    assert_int_equal(L.overrun_count, 4);
    assert_int_equal(L.safe_entries, 0);
}

static void test_fault_saturation(void **state)
{
    /* 30 N at f1 for 3 s needs ~225 V of A2R: clipped at 200 V */
    rt_inject in = {RT_INJ_SHAKE, 0, 4.0, 7.0, 30.0};
    rt_loop L;
    run_fault((pz_ctx *)*state, &in, 1, 200.0, RT_F_SAT, &L);
    assert_true(L.sat_count > 1000);
    assert_int_equal(L.safe_entries, 0);
}

/* The other excitations in closed loop (truth model): a chirp through the
 * band and band-limited noise run, stay bounded and give finite metrics;
 * with the shaker sampled 10 times per period (substeps 10) the f1-sine
 * amplitude_ratio stays within 2 % of the one-step plant (the ZOH of the
 * actuator is exact either way; only the shaker's sampling changes). */
static void test_excitations_closed_loop(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    setup s;
    rt_sim_log *log = NULL;
    rt_metrics mt;
    rt_plant *p10 = NULL;
    double r1, r10;
    int k;
    setup_open(c, &s, "tests/data/synthetic/reduce/truth");
    s.cfg.duration = 10.0;
    s.cfg.control_on = 5.0;
    for (k = 0; k < 2; k++) {
        rt_excitation *e = &s.exc[0];
        memset(e, 0, sizeof *e);
        s.cfg.nexc = 1;
        if (k == 0) {
            e->kind = RT_EX_CHIRP;
            e->amplitude = 1.0;
            e->f0 = 5.0;
            e->f1 = 40.0;
            e->t0 = 0.0;
            e->t1 = 10.0;
        } else {
            e->kind = RT_EX_NOISE;
            e->amplitude = 1.0;
            e->f_lo = 5.0;
            e->f_hi = 50.0;
            e->seed = 3;
        }
        assert_int_equal(rt_sim_run(c, &s.cfg, s.p, &s.ops, &log, NULL), PZ_OK);
        assert_int_equal(rt_metrics_compute(c, log, &s.cfg, FB, &mt), PZ_OK);
        print_message("%s: amplitude_ratio %.4g, u_rms %.3g V, u_peak %.3g V\n",
                      k == 0 ? "chirp 5-40 Hz" : "noise 5-50 Hz",
                      mt.amplitude_ratio, mt.u_rms, mt.u_peak);
        assert_true(isfinite(mt.amplitude_ratio) && mt.amplitude_ratio > 0.0);
        assert_true(mt.u_peak <= 200.0);
        rt_metrics_free(c, &mt);
        rt_sim_log_free(c, &log);
    }
    s.cfg.nexc = 0;
    add_sine(&s, TONES[0], 1.0);
    assert_int_equal(rt_sim_run(c, &s.cfg, s.p, &s.ops, &log, NULL), PZ_OK);
    assert_int_equal(rt_metrics_compute(c, log, &s.cfg, FB, &mt), PZ_OK);
    r1 = mt.amplitude_ratio;
    rt_metrics_free(c, &mt);
    rt_sim_log_free(c, &log);
    assert_int_equal(rt_plant_new(c, s.m, 1e-3, 10, &p10), PZ_OK);
    assert_int_equal(rt_sim_run(c, &s.cfg, p10, &s.ops, &log, NULL), PZ_OK);
    assert_int_equal(rt_metrics_compute(c, log, &s.cfg, FB, &mt), PZ_OK);
    r10 = mt.amplitude_ratio;
    print_message("f1 sine: amplitude_ratio %.5g (1 step), %.5g (10 sub-steps)\n",
                  r1, r10);
    assert_close(r10, r1, 0.02, 0);
    rt_metrics_free(c, &mt);
    rt_sim_log_free(c, &log);
    rt_plant_free(c, &p10);
    setup_close(c, &s);
}

/* ---- allocation failures ------------------------------------------------- */

/* Every allocation of model loading, discretization, the reference
 * controller, a short run with its log and the spectral radius, failed in
 * turn: an error each time, nothing leaked (pz_test_alloc_loop). */
static int alloc_run(pz_ctx *c, void *data)
{
    rt_model *m = NULL;
    rt_plant *p = NULL;
    rt_refctrl *r = NULL;
    rt_sim_log *log = NULL;
    rt_sim_cfg cfg;
    rt_excitation e;
    rt_ctrl ops;
    double rho;
    int sens = FB, act = ACT, st;
    (void)data;
    st = rt_model_load(c, pz_test_src("tests/data/synthetic/reduce/truth"), &m);
    if (st == PZ_OK) st = rt_plant_new(c, m, 1e-3, 2, &p);
    if (st == PZ_OK)
        st = rt_refctrl_load(c, pz_test_src("tests/data/synthetic/design"), &r);
    if (st == PZ_OK) {
        rt_refctrl_ops(r, &ops);
        rt_sim_cfg_default(&cfg);
        memset(&e, 0, sizeof e);
        e.kind = RT_EX_SINE;
        e.f = 9.573;
        e.amplitude = 1.0;
        cfg.exc = &e;
        cfg.nexc = 1;
        cfg.sensor[0] = FB;
        cfg.actuator[0] = ACT;
        cfg.duration = 0.05;
        cfg.control_on = 0.02;
        st = rt_sim_run(c, &cfg, p, &ops, &log, NULL);
    }
    if (st == PZ_OK)
        st = rt_closed_loop_radius(c, m, 1e-3, r->Ac, r->Bc, r->Cc, r->Dc,
                                   &sens, &act, &rho);
    rt_sim_log_free(c, &log);
    rt_refctrl_free(c, &r);
    rt_plant_free(c, &p);
    rt_model_free(c, &m);
    return st;
}

static void test_alloc_failures(void **state)
{
    long n;
    (void)state;
    n = pz_test_alloc_loop(alloc_run, NULL);
    print_message("%ld allocations, each failed in turn\n", n);
    assert_true(n > 20);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_nominal_radius, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_nominal_rejection,
                                        pz_test_ctx_setup, pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_truth_metrics, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_fault_nan, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_fault_stuck, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_fault_range, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_fault_dropped, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_fault_overrun, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_fault_saturation,
                                        pz_test_ctx_setup, pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_excitations_closed_loop,
                                        pz_test_ctx_setup, pz_test_ctx_teardown),
        cmocka_unit_test(test_alloc_failures),
    };
    return cmocka_run_group_tests_name("runtime.sim", tests, NULL, NULL);
}
