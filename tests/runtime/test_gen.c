/* test_gen.c: the loop runs the generated code itself.
 *
 * The synthetic design (tests/data/synthetic/design) is emitted by the
 * codegen module's own API (cg_inputs_load, cg_realize, cg_scale_compute,
 * cg_impl_build, cg_emit) in double, float, fixed 32/32 and fixed 16/32,
 * then compiled with the system C compiler into a shared object and
 * loaded (runtime/rt_gen.h).  Oracles:
 *  - the emitted test vectors (made by the generator's reference
 *    arithmetic): driven through the same shim the simulation uses, u must
 *    equal the vectors bit for bit in fixed point and in double, and within
 *    <PREFIX>_VEC_TOL of the RMS of u in float (codegen issue 6: float
 *    within 1e-5 of double relative to RMS);
 *  - in closed loop with the 20-mode truth model (f1 sine, default signal
 *    chain), every build gives the reference double controller's
 *    amplitude_ratio to within 1 % and a u trajectory within 1 % RMS
 *    (the builds differ by rounding far below the 16-bit DAC's LSB, so the
 *    two loops see nearly the same ADC codes).
 */
#include "pz_test.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "codegen/cg.h"
#include "rt_refctrl.h"
#include "runtime/rt_gen.h"
#include "runtime/rt_plant.h"
#include "runtime/rt_sim.h"

enum { FB = 1, ACT = 4 };

typedef struct variant {
    int numeric, cb, sb;
    const char *name;
} variant;

static const variant VARIANTS[] = {
    {CG_NUM_DOUBLE, 0, 0, "double"},
    {CG_NUM_FLOAT, 0, 0, "float"},
    {CG_NUM_FIXED, 32, 32, "fixed 32/32"},
    {CG_NUM_FIXED, 16, 32, "fixed 16/32"},
};
#define NVAR ((int)(sizeof VARIANTS / sizeof VARIANTS[0]))

static cg_hw test_hw(double w_max)
{
    cg_hw hw;
    rt_chain ch;
    rt_chain_default(&ch);               /* the same chain the sim uses */
    hw.y_fs = ch.adc_max;
    hw.u_fs = ch.dac_max;
    hw.amp_gain = ch.amp_gain;
    hw.amp_limit = ch.amp_limit;
    hw.noise_rms = ch.noise_rms;
    hw.w_max = w_max;
    hw.adc_bits = ch.adc_bits;
    hw.dac_bits = ch.dac_bits;
    return hw;
}

/* Emit variant v of the synthetic design into dir/ctrl/. */
static void emit(pz_ctx *c, const variant *v, const char *dir, double w_max)
{
    cg_inputs *in = NULL;
    cg_real *r = NULL;
    cg_scale *s = NULL;
    cg_impl *im = NULL;
    cg_hw hw = test_hw(w_max);
    cg_emit_info info;
    char dd[2048], rd[2048];
    int st;
    snprintf(dd, sizeof dd, "%s", pz_test_src("tests/data/synthetic/design"));
    snprintf(rd, sizeof rd, "%s", pz_test_src("tests/data/synthetic/reduce"));
    assert_int_equal(cg_inputs_load(c, dd, rd, &in), PZ_OK);
    assert_int_equal(cg_realize(c, &in->d, &r), PZ_OK);
    assert_int_equal(cg_scale_compute(c, r, &in->p, &hw, &s), PZ_OK);
    st = cg_impl_build(c, r, s, &in->p, &hw, v->numeric, v->cb, v->sb, &im);
    if (st != PZ_OK) print_error("%s\n", c->msg);
    assert_int_equal(st, PZ_OK);
    memset(&info, 0, sizeof info);
    info.prefix = "ctrl";
    info.casename = "synthetic";
    info.input_hash = "0123456789abcdef";
    info.ynames = (const char *const *)in->ynames;
    info.unames = (const char *const *)in->unames;
    info.T = in->d.T;
    info.nvec = 1000;
    assert_int_equal(cg_emit(c, im, r, s, &in->p, &hw, &info, dir), PZ_OK);
    cg_impl_free(c, &im);
    cg_scale_free(c, &s);
    cg_real_free(c, &r);
    cg_inputs_free(c, &in);
}

/* Emit build k scaled for shaker forces up to w_max N
 * (hardware.disturbance.amplitude_max), compile and load it. */
static rt_gen *emit_and_load_w(pz_ctx *c, int k, double w_max)
{
    char name[64], dir[4096];
    rt_gen *g = NULL;
    int st;
    snprintf(name, sizeof name, "gen_%d_%g", k, w_max);
    snprintf(dir, sizeof dir, "%s", pz_test_tmpdir(name));
    emit(c, &VARIANTS[k], dir, w_max);
    strncat(dir, "/ctrl", sizeof dir - strlen(dir) - 1);
    st = rt_gen_load(c, dir, "ctrl", 20.0, &g);
    if (st != PZ_OK) print_error("%s\n", c->msg);
    assert_int_equal(st, PZ_OK);
    return g;
}

static rt_gen *emit_and_load(pz_ctx *c, int k)
{
    return emit_and_load_w(c, k, 1.0);
}

static void test_vectors(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    int k;
    for (k = 0; k < NVAR; k++) {
        rt_gen *g = emit_and_load(c, k);
        long n = rt_gen_nvec(g), i;
        double y[RT_MAX_NY], ua[RT_MAX_NU], uref[RT_MAX_NU], u[RT_MAX_NU];
        double maxerr = 0.0, ss = 0.0;
        int j, nu = rt_gen_nu(g);
        assert_int_equal(rt_gen_ny(g), 1);
        assert_int_equal(nu, 1);
        assert_true(n > 0);
        rt_gen_reset(g);
        for (i = 0; i < n; i++) {
            rt_gen_vec(g, i, y, ua, uref);
            rt_gen_output_frac(g, y, u);
            for (j = 0; j < nu; j++) {
                maxerr = fmax(maxerr, fabs(u[j] - uref[j]));
                ss += uref[j] * uref[j];
            }
            rt_gen_update_frac(g, y, ua);
        }
        ss = sqrt(ss / (double)(n * nu));
        print_message("%-12s %ld vectors: max |u - vec_u| = %.3g (%.3g of RMS "
                      "%.3g), state %d bytes\n", VARIANTS[k].name, n, maxerr,
                      maxerr / ss, ss, rt_gen_nx_bytes(g));
        if (VARIANTS[k].numeric == CG_NUM_FLOAT)
            assert_true(maxerr <= 1e-5 * ss);
        else
            assert_true(maxerr == 0.0);           /* bit for bit */
        rt_gen_free(c, &g);
    }
}

static void test_closed_loop_builds(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    rt_model *m = NULL;
    rt_plant *p = NULL;
    rt_refctrl *ref = NULL;
    rt_excitation exc;
    rt_sim_cfg cfg;
    rt_sim_log *lref = NULL;
    rt_metrics mref;
    rt_ctrl ops;
    rt_loop L;
    int k;
    assert_int_equal(rt_model_load(c, pz_test_src("tests/data/synthetic/reduce/truth"),
                                   &m), PZ_OK);
    assert_int_equal(rt_plant_new(c, m, 1e-3, 1, &p), PZ_OK);
    assert_int_equal(rt_refctrl_load(c, pz_test_src("tests/data/synthetic/design"),
                                     &ref), PZ_OK);
    rt_sim_cfg_default(&cfg);
    memset(&exc, 0, sizeof exc);
    exc.kind = RT_EX_SINE;
    exc.f = 9.573;
    exc.amplitude = 1.0;
    cfg.exc = &exc;
    cfg.nexc = 1;
    cfg.sensor[0] = FB;
    cfg.actuator[0] = ACT;
    cfg.duration = 10.0;
    cfg.control_on = 5.0;
    rt_refctrl_ops(ref, &ops);
    assert_int_equal(rt_sim_run(c, &cfg, p, &ops, &lref, NULL), PZ_OK);
    assert_int_equal(rt_metrics_compute(c, lref, &cfg, FB, &mref), PZ_OK);
    print_message("reference double: amplitude_ratio %.5g\n",
                  mref.amplitude_ratio);
    for (k = 0; k < NVAR; k++) {
        rt_gen *g = emit_and_load(c, k);
        rt_sim_log *log = NULL;
        rt_metrics mt;
        double du = 0.0, uu = 0.0;
        long i;
        rt_gen_ops(g, &ops);
        assert_int_equal(rt_sim_run(c, &cfg, p, &ops, &log, &L), PZ_OK);
        assert_int_equal(rt_metrics_compute(c, log, &cfg, FB, &mt), PZ_OK);
        for (i = 0; i < log->n; i++) {
            double a = log->u[(size_t)i * 6 + ACT], b = lref->u[(size_t)i * 6 + ACT];
            du += (a - b) * (a - b);
            uu += b * b;
        }
        print_message("%-12s amplitude_ratio %.5g, u_rms %.4g V, u diff %.3g "
                      "of RMS, loop flags %#x\n", VARIANTS[k].name,
                      mt.amplitude_ratio, mt.u_rms, sqrt(du / uu), L.flags);
        assert_close(mt.amplitude_ratio, mref.amplitude_ratio, 0.01, 0);
        assert_true(sqrt(du / uu) < 0.01);
        assert_false(L.flags & (RT_F_SAFE | RT_F_CTRL));
        rt_metrics_free(c, &mt);
        rt_sim_log_free(c, &log);
        rt_gen_free(c, &g);
    }
    rt_metrics_free(c, &mref);
    rt_sim_log_free(c, &lref);
    rt_refctrl_free(c, &ref);
    rt_plant_free(c, &p);
    rt_model_free(c, &m);
}

static void test_load_errors(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    rt_gen *g = NULL;
    const char *dir = pz_test_tmpdir("gen_bad");
    char path[4096];
    int st = rt_gen_load(c, dir, "ctrl", 20.0, &g);
    assert_status_msg(c, st, PZ_ERR_INPUT, "ctrl.h|missing");
    assert_null(g);
    pz_ctx_clear(c);
    st = rt_gen_load(c, dir, "Bad-Name", 20.0, &g);
    assert_status_msg(c, st, PZ_ERR_INPUT, "sim.controller|Bad-Name");
    pz_ctx_clear(c);
    /* a folder whose code does not compile */
    snprintf(path, sizeof path, "%s/ctrl.h", dir);
    pz_test_write(path, "#error broken header\n");
    snprintf(path, sizeof path, "%s/ctrl_vectors.h", dir);
    pz_test_write(path, "\n");
    snprintf(path, sizeof path, "%s/ctrl.c", dir);
    pz_test_write(path, "\n");
    snprintf(path, sizeof path, "%s/ctrl_data.c", dir);
    pz_test_write(path, "\n");
    snprintf(path, sizeof path, "%s/ctrl_vectors.c", dir);
    pz_test_write(path, "\n");
    st = rt_gen_load(c, dir, "ctrl", 20.0, &g);
    assert_status_msg(c, st, PZ_ERR_INPUT, "does not compile|broken header");
    assert_null(g);
}

/* The nominal case with the generated code itself: plant = design model,
 * ideal signal chain (no quantization, no noise), three tones of 1 N; the
 * tone amplitudes at S2L over the last second, 12 s after switch-on, fall
 * below 1e-3 of the uncontrolled ones (why 12 s: test_sim.c) -- for the
 * double and the fixed 32/32 builds. */
static void tones_ls(const rt_sim_log *log, long k0, long k1, double amp[3])
{
    static const double f[3] = {9.573, 23.333, 31.439};
    double G[36], r[6];
    int i, j, t;
    long k;
    memset(G, 0, sizeof G);
    memset(r, 0, sizeof r);
    for (k = k0; k < k1; k++) {          /* normal equations, 6 x 6 */
        double tt = (double)k * log->T, b[6];
        double y = log->y[(size_t)k * (size_t)log->ny + FB];
        for (t = 0; t < 3; t++) {
            b[2 * t] = sin(2 * 3.14159265358979323846 * f[t] * tt);
            b[2 * t + 1] = cos(2 * 3.14159265358979323846 * f[t] * tt);
        }
        for (i = 0; i < 6; i++) {
            r[i] += b[i] * y;
            for (j = 0; j < 6; j++) G[i * 6 + j] += b[i] * b[j];
        }
    }
    for (i = 0; i < 6; i++) {            /* Gauss-Jordan (G is SPD) */
        double piv = G[i * 6 + i];
        for (j = 0; j < 6; j++) G[i * 6 + j] /= piv;
        r[i] /= piv;
        for (k = 0; k < 6; k++)
            if (k != i) {
                double fct = G[k * 6 + i];
                for (j = 0; j < 6; j++) G[k * 6 + j] -= fct * G[i * 6 + j];
                r[k] -= fct * r[i];
            }
    }
    for (t = 0; t < 3; t++) amp[t] = hypot(r[2 * t], r[2 * t + 1]);
}

static void test_nominal_generated(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    rt_model *m = NULL;
    rt_plant *p = NULL;
    rt_excitation exc[3];
    rt_sim_cfg cfg;
    rt_ctrl ops;
    rt_sim_log *off = NULL;
    double a_off[3];
    static const double f[3] = {9.573, 23.333, 31.439};
    int k, t, builds[2] = {0, 2};
    assert_int_equal(rt_model_load(c, pz_test_src("tests/data/synthetic/reduce"),
                                   &m), PZ_OK);
    assert_int_equal(rt_plant_new(c, m, 1e-3, 1, &p), PZ_OK);
    rt_sim_cfg_default(&cfg);
    rt_chain_default(&cfg.chain);
    cfg.chain.dac_bits = 0;
    cfg.chain.adc_bits = 0;
    cfg.chain.noise_rms = 0.0;
    cfg.stuck_samples = 0;
    for (t = 0; t < 3; t++) {
        memset(&exc[t], 0, sizeof exc[t]);
        exc[t].kind = RT_EX_SINE;
        exc[t].f = f[t];
        exc[t].amplitude = 1.0;
    }
    cfg.exc = exc;
    cfg.nexc = 3;
    cfg.sensor[0] = FB;
    cfg.actuator[0] = ACT;
    cfg.duration = 14.0;
    for (k = 0; k < 2; k++) {
        rt_gen *g = emit_and_load(c, builds[k]);
        rt_sim_log *on = NULL;
        double a_on[3];
        rt_gen_ops(g, &ops);
        if (off == NULL) {
            cfg.control_on = 1e9;
            assert_int_equal(rt_sim_run(c, &cfg, p, &ops, &off, NULL), PZ_OK);
            tones_ls(off, off->n - 1000, off->n, a_off);
        }
        cfg.control_on = 2.0;
        assert_int_equal(rt_sim_run(c, &cfg, p, &ops, &on, NULL), PZ_OK);
        tones_ls(on, on->n - 1000, on->n, a_on);
        for (t = 0; t < 3; t++) {
            print_message("%-12s tone %.3f Hz: %.3g of uncontrolled (%.4g V)\n",
                          VARIANTS[builds[k]].name, f[t], a_on[t] / a_off[t],
                          a_off[t]);
            assert_true(a_on[t] < 1e-3 * a_off[t]);
        }
        rt_sim_log_free(c, &on);
        rt_gen_free(c, &g);
    }
    rt_sim_log_free(c, &off);
    rt_plant_free(c, &p);
    rt_model_free(c, &m);
}

/* NaN on the sensor with the float build: the loop holds it off the
 * generated code (safe state, u = 0), and control resumes after it. */
static void test_nan_float_build(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    rt_model *m = NULL;
    rt_plant *p = NULL;
    rt_gen *g = emit_and_load(c, 1);
    rt_excitation exc;
    rt_inject inj = {RT_INJ_NAN, 0, 4.0, 4.3, 0.0};
    rt_sim_cfg cfg;
    rt_sim_log *log = NULL;
    rt_ctrl ops;
    rt_loop L;
    double rec, pre;
    long k;
    assert_int_equal(rt_model_load(c, pz_test_src("tests/data/synthetic/reduce/truth"),
                                   &m), PZ_OK);
    assert_int_equal(rt_plant_new(c, m, 1e-3, 1, &p), PZ_OK);
    rt_gen_ops(g, &ops);
    rt_sim_cfg_default(&cfg);
    memset(&exc, 0, sizeof exc);
    exc.kind = RT_EX_SINE;
    exc.f = 9.573;
    exc.amplitude = 1.0;
    cfg.exc = &exc;
    cfg.nexc = 1;
    cfg.inj = &inj;
    cfg.ninj = 1;
    cfg.sensor[0] = FB;
    cfg.actuator[0] = ACT;
    cfg.duration = 14.0;
    cfg.control_on = 2.0;
    assert_int_equal(rt_sim_run(c, &cfg, p, &ops, &log, &L), PZ_OK);
    for (k = 0; k < log->n; k++) {
        double u = log->u[(size_t)k * 6 + ACT];
        assert_true(u == u && fabs(u) <= 200.0);
        if (k >= 4000 && k < 4300) assert_true(u == 0.0);   /* safe: u = 0 */
    }
    pre = rt_log_rms(log->y, log->ny, FB, 1000, 2000);
    rec = rt_log_rms(log->y, log->ny, FB, 12000, 14000);
    print_message("float build, NaN for 0.3 s: flags %#x, status %#x, RMS "
                  "[12,14) s %.3g V (before switch-on %.3g V)\n", L.flags,
                  rt_gen_status(g), rec, pre);
    assert_true(L.flags & RT_F_NAN);
    assert_int_equal(L.nan_count, 300);
    assert_false(L.safe);
    assert_false(rt_gen_status(g) & 16u);    /* no NaN reached the code */
    assert_true(rec < 0.05 * pre);
    rt_sim_log_free(c, &log);
    rt_gen_free(c, &g);
    rt_plant_free(c, &p);
    rt_model_free(c, &m);
}

/* Every injected fault with the generated fixed 32/32 build (the same
 * faults as test_sim.c with the reference controller): the applied u stays
 * within the actuator limits, the flags are set, and the loop recovers
 * (feedback RMS over the last 2 s below 10 % of the uncontrolled RMS).
 * The saturation case is a 30 N burst at f1 for 3 s, more than A2R can
 * cancel at 200 V, with a build scaled for it (amplitude_max 40 N): the
 * generated code's anti-windup (through Bcu) has to bring the loop back.
 * The last case is the same burst with the build scaled for 1 N: beyond
 * its bound a state store saturates (status SAT_X), the loop resets the
 * controller (RT_F_CRESET), the ADC clips (safe state), and once the
 * burst is over the loop recovers (a 20 s run: the restart converges in
 * about 5 s after the burst). */
static void test_faults_generated(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    static const struct { rt_inject inj[2]; int n; uint32_t want; const char *name; } F[] = {
        {{{RT_INJ_NAN, 0, 4.0, 4.5, 0.0}}, 1, RT_F_NAN | RT_F_SAFE, "nan"},
        {{{RT_INJ_STUCK, 0, 4.0, 5.0, 0.0}}, 1, RT_F_STUCK | RT_F_SAFE, "stuck"},
        {{{RT_INJ_VALUE, 0, 4.0, 4.2, 12.0}}, 1, RT_F_RANGE | RT_F_SAFE, "range"},
        {{{RT_INJ_DROP, -1, 3.0, 3.002, 0.0}, {RT_INJ_DROP, -1, 4.0, 4.1, 0.0}}, 2,
         RT_F_DROPPED | RT_F_DROPOUT | RT_F_SAFE, "dropped"},
        {{{RT_INJ_OVERRUN, -1, 4.0, 4.003, 0.0}}, 1, RT_F_OVERRUN, "overrun"},
        {{{RT_INJ_SHAKE, 0, 4.0, 7.0, 30.0}}, 1, RT_F_SAT, "saturation"},
        {{{RT_INJ_SHAKE, 0, 4.0, 7.0, 30.0}}, 1, RT_F_SAT | RT_F_CRESET,
         "beyond"},
    };
    rt_model *m = NULL;
    rt_plant *p = NULL;
    rt_gen *g = emit_and_load(c, 2), *g40 = emit_and_load_w(c, 2, 40.0);
    rt_excitation exc[2];
    rt_sim_cfg cfg;
    rt_ctrl ops;
    rt_sim_log *log = NULL;
    rt_loop L;
    double ref = 0.0, lo, hi;
    size_t f;
    long k;
    assert_int_equal(rt_model_load(c, pz_test_src("tests/data/synthetic/reduce/truth"),
                                   &m), PZ_OK);
    assert_int_equal(rt_plant_new(c, m, 1e-3, 1, &p), PZ_OK);
    for (f = 0; f <= sizeof F / sizeof F[0]; f++) {
        const char *name = f > 0 ? F[f - 1].name : "";
        int beyond = strcmp(name, "beyond") == 0;
        rt_gen *gg = strcmp(name, "saturation") == 0 ? g40 : g;
        rt_gen_ops(gg, &ops);
        rt_sim_cfg_default(&cfg);
        memset(exc, 0, sizeof exc);
        exc[0].kind = RT_EX_SINE;
        exc[0].f = 9.573;
        exc[0].amplitude = 1.0;
        cfg.exc = exc;
        cfg.nexc = 1;
        cfg.sensor[0] = FB;
        cfg.actuator[0] = ACT;
        cfg.duration = beyond ? 20.0 : 14.0;
        cfg.control_on = 2.0;
        cfg.stuck_samples = 50;
        if (f == 0) {                           /* the uncontrolled reference */
            cfg.control_on = 1e9;
            assert_int_equal(rt_sim_run(c, &cfg, p, &ops, &log, NULL), PZ_OK);
            ref = rt_log_rms(log->y, log->ny, FB, 12000, 14000);
            rt_sim_log_free(c, &log);
            continue;
        }
        if (F[f - 1].inj[0].kind == RT_INJ_SHAKE) {
            exc[1] = exc[0];
            exc[1].amplitude = F[f - 1].inj[0].value;
            exc[1].t0 = F[f - 1].inj[0].t0;
            exc[1].t1 = F[f - 1].inj[0].t1;
            cfg.nexc = 2;
        } else {
            cfg.inj = F[f - 1].inj;
            cfg.ninj = F[f - 1].n;
        }
        assert_int_equal(rt_sim_run(c, &cfg, p, &ops, &log, &L), PZ_OK);
        rt_chain_u_limits(&cfg.chain, &lo, &hi);
        for (k = 0; k < log->n; k++) {
            double u = log->u[(size_t)k * 6 + ACT];
            assert_true(u >= lo && u <= hi);
        }
        {
            double rec = rt_log_rms(log->y, log->ny, FB, log->n - 2000, log->n);
            print_message("fixed 32/32, %-10s flags %#x, safe entries %ld, sat "
                          "%ld, controller resets %ld; RMS over the last 2 s "
                          "%.3g V vs uncontrolled %.3g V\n", name, L.flags,
                          L.safe_entries, L.sat_count, L.ctrl_resets, rec, ref);
            assert_true((L.flags & F[f - 1].want) == F[f - 1].want);
            assert_false(L.safe);
            assert_true(rec < 0.1 * ref);
        }
        rt_sim_log_free(c, &log);
    }
    rt_gen_free(c, &g);
    rt_gen_free(c, &g40);
    rt_plant_free(c, &p);
    rt_model_free(c, &m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_vectors, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_closed_loop_builds,
                                        pz_test_ctx_setup, pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_nominal_generated,
                                        pz_test_ctx_setup, pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_nan_float_build,
                                        pz_test_ctx_setup, pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_faults_generated,
                                        pz_test_ctx_setup, pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_load_errors, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
    };
    return cmocka_run_group_tests_name("runtime.gen", tests, NULL, NULL);
}
