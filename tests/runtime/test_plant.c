/* test_plant.c: the plant simulator and the signal chain.
 *
 * Oracles:
 *  - exact discretization: the ZOH plant against a classical 4th-order
 *    Runge-Kutta integration of x' = A x + B u + E w with 2000 steps per
 *    period (for the truth model's fastest mode, 192.8 Hz, w h = 6e-4 rad:
 *    RK4's local error (w h)^5 / 120 ~ 7e-19 per step, far below the
 *    tolerance), inputs held over the period;
 *  - sub-steps: with inputs constant over the period, substeps 10 must give
 *    the same state as one step (Phi_h^10 = Phi_T);
 *  - sampling order: y = C x + D u[k-1]: with x = 0 the sample is D u;
 *  - perturbation: the modal entries scale by (1+p)^2 and (1+p);
 *  - quantizer: codes and rails counted by hand; noise RMS within 3 % (1e5
 *    samples: the standard error of an RMS estimate is ~1/sqrt(2 n) =
 *    0.2 %, the band-pass adds correlation, 3 % is a loose bound).
 */
#include "pz_test.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/dense.h"
#include "runtime/rt_plant.h"
#include "runtime/rt_signal.h"

#define RT_TEST_PI 3.14159265358979323846

static const char *truth_dir(void)
{
    return pz_test_src("tests/data/synthetic/reduce/truth");
}

/* x' = A x + B u + E w */
static void deriv(const rt_model *m, const double *x, const double *u,
                  const double *w, double *dx)
{
    int i, j;
    for (i = 0; i < m->nx; i++) {
        double s = 0.0;
        for (j = 0; j < m->nx; j++) s += PZ_AT(m->A, i, j) * x[j];
        for (j = 0; j < m->nu; j++) s += PZ_AT(m->B, i, j) * u[j];
        for (j = 0; j < m->nw; j++) s += PZ_AT(m->E, i, j) * w[j];
        dx[i] = s;
    }
}

static void rk4(const rt_model *m, double *x, const double *u, const double *w,
                double h, int steps)
{
    int n = m->nx, s, i;
    double *k1 = calloc((size_t)n, sizeof(double));
    double *k2 = calloc((size_t)n, sizeof(double));
    double *k3 = calloc((size_t)n, sizeof(double));
    double *k4 = calloc((size_t)n, sizeof(double));
    double *t = calloc((size_t)n, sizeof(double));
    for (s = 0; s < steps; s++) {
        deriv(m, x, u, w, k1);
        for (i = 0; i < n; i++) t[i] = x[i] + 0.5 * h * k1[i];
        deriv(m, t, u, w, k2);
        for (i = 0; i < n; i++) t[i] = x[i] + 0.5 * h * k2[i];
        deriv(m, t, u, w, k3);
        for (i = 0; i < n; i++) t[i] = x[i] + h * k3[i];
        deriv(m, t, u, w, k4);
        for (i = 0; i < n; i++)
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    free(k1); free(k2); free(k3); free(k4); free(t);
}

static void test_load_truth(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    rt_model *m = NULL;
    assert_int_equal(rt_model_load(c, truth_dir(), &m), PZ_OK);
    assert_int_equal(m->nx, 40);
    assert_int_equal(m->nu, 6);
    assert_int_equal(m->nw, 1);
    assert_int_equal(m->ny, 6);
    assert_int_equal(m->nm, 3);
    /* static correction present: D nonzero and small (README: 2.9e-6) */
    assert_true(pz_mat_norm_max(m->D) > 1e-7);
    assert_true(pz_mat_norm_max(m->D) < 1e-5);
    rt_model_free(c, &m);
    assert_null(m);
}

static void test_zoh_vs_rk4(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    rt_model *m = NULL;
    rt_plant *p = NULL, *p10 = NULL;
    const double T = 1e-3;
    double x[40], u[6] = {0, 0, 0, 0, 50.0, 0}, w[1] = {0.7};
    double wsub[10];
    int i, k;
    assert_int_equal(rt_model_load(c, truth_dir(), &m), PZ_OK);
    assert_int_equal(rt_plant_new(c, m, T, 1, &p), PZ_OK);
    assert_int_equal(rt_plant_new(c, m, T, 10, &p10), PZ_OK);
    rt_plant_reset(p);
    rt_plant_reset(p10);
    for (i = 0; i < 40; i++) {
        x[i] = 1e-3 * sin(0.7 * i + 0.3);
        p->x[i] = x[i];
        p10->x[i] = x[i];
    }
    rt_plant_hold(p, u);
    rt_plant_hold(p10, u);
    for (i = 0; i < 10; i++) wsub[i] = w[0];
    for (k = 0; k < 50; k++) {
        if (k == 25) {                 /* change the inputs mid-run */
            u[4] = -80.0;
            u[0] = 20.0;
            w[0] = -0.4;
            for (i = 0; i < 10; i++) wsub[i] = w[0];
            rt_plant_hold(p, u);
            rt_plant_hold(p10, u);
        }
        rk4(m, x, u, w, T / 2000.0, 2000);
        rt_plant_advance(p, w);
        rt_plant_advance(p10, wsub);
    }
    {
        double nx = 0.0, e1 = 0.0, e10 = 0.0;
        for (i = 0; i < 40; i++) {
            nx = fmax(nx, fabs(x[i]));
            e1 = fmax(e1, fabs(p->x[i] - x[i]));
            e10 = fmax(e10, fabs(p10->x[i] - p->x[i]));
        }
        print_message("ZOH vs RK4 after 50 periods: max err %.3g (|x| %.3g),"
                      " substeps 10 vs 1: %.3g\n", e1, nx, e10);
        assert_true(e1 <= 1e-11 * nx);
        assert_true(e10 <= 1e-12 * nx);
    }
    rt_plant_free(c, &p);
    rt_plant_free(c, &p10);
    rt_model_free(c, &m);
}

static void test_sample_order_D(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    rt_model *m = NULL;
    rt_plant *p = NULL;
    double u[6] = {1, 0, 0, 0, 0, 0}, y[6], mm[3];
    int i;
    assert_int_equal(rt_model_load(c, truth_dir(), &m), PZ_OK);
    assert_int_equal(rt_plant_new(c, m, 1e-3, 1, &p), PZ_OK);
    rt_plant_reset(p);
    rt_plant_sample(p, NULL, y, mm);
    for (i = 0; i < 6; i++) assert_true(y[i] == 0.0);
    rt_plant_hold(p, u);
    /* sampled before the state moves: y = D u[k-1] exactly */
    rt_plant_sample(p, NULL, y, mm);
    for (i = 0; i < 6; i++) assert_true(y[i] == PZ_AT(m->D, i, 0));
    for (i = 0; i < 3; i++) assert_true(mm[i] == 0.0);
    rt_plant_free(c, &p);
    rt_model_free(c, &m);
}

static void test_perturb(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    rt_model *m = NULL, *m0 = NULL;
    int n, i, st;
    assert_int_equal(rt_model_load(c, truth_dir(), &m), PZ_OK);
    assert_int_equal(rt_model_load(c, truth_dir(), &m0), PZ_OK);
    n = m->nx / 2;
    assert_int_equal(rt_model_perturb(c, m, 0.03), PZ_OK);
    for (i = 0; i < n; i++) {
        assert_close(PZ_AT(m->A, n + i, i), PZ_AT(m0->A, n + i, i) * 1.0609,
                     1e-15, 0);
        assert_close(PZ_AT(m->A, n + i, n + i),
                     PZ_AT(m0->A, n + i, n + i) * 1.03, 1e-15, 0);
    }
    st = rt_model_perturb(c, m, 0.7);
    assert_status_msg(c, st, PZ_ERR_INPUT, "sim.perturb|(-0.5, 0.5)");
    pz_ctx_clear(c);
    PZ_AT(m0->A, 0, 3) = 0.5;                 /* no longer modal */
    st = rt_model_perturb(c, m0, 0.01);
    assert_status_msg(c, st, PZ_ERR_INPUT, "not modal|(1,4)");
    rt_model_free(c, &m);
    rt_model_free(c, &m0);
}

static void test_load_errors(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    rt_model *m = NULL;
    const char *dir = pz_test_tmpdir("plant_bad");
    char path[4096];
    int st = rt_model_load(c, "/nonexistent/folder", &m);
    assert_status_msg(c, st, PZ_ERR_INPUT, "/nonexistent/folder/A.mtx");
    assert_null(m);
    pz_ctx_clear(c);
    snprintf(path, sizeof path, "%s/A.mtx", dir);
    pz_test_write(path, "%%MatrixMarket matrix array real general\n2 2\n0\n-1\n1\n0\n");
    snprintf(path, sizeof path, "%s/B.mtx", dir);
    pz_test_write(path, "%%MatrixMarket matrix array real general\n3 1\n0\n1\n2\n");
    st = rt_model_load(c, dir, &m);
    assert_status_msg(c, st, PZ_ERR_INPUT, "B.mtx|3 x 1|expected 2 x 1");
    assert_null(m);
}

static void test_quantize_chain(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    rt_chain ch;
    double lo, hi;
    int clip, sat;
    rt_chain_default(&ch);
    assert_int_equal(rt_chain_check(c, &ch), PZ_OK);
    /* 16 bits over 20 V: LSB = 20 / 65536 */
    assert_close(rt_quantize(1.0, -10, 10, 16, &clip),
                 floor(1.0 / (20.0 / 65536) + 0.5) * (20.0 / 65536), 0, 1e-15);
    assert_int_equal(clip, 0);
    rt_chain_adc_rails(&ch, &lo, &hi);
    assert_close(lo, -10.0, 0, 0);
    assert_close(hi, 10.0 - 20.0 / 65536, 0, 1e-15);
    assert_close(rt_quantize(12.0, -10, 10, 16, &clip), hi, 0, 0);
    assert_int_equal(clip, 1);
    assert_close(rt_quantize(12.0, -10, 10, 0, &clip), 10.0, 0, 0);
    /* actuator: 250 V asked, DAC 10 V x 20 = 200 V, amplifier limit 200 V */
    assert_close(rt_chain_actuate(&ch, 250.0, &sat), 200.0 - 20.0 * 20.0 / 65536,
                 0, 1e-12);
    assert_int_equal(sat, 1);
    ch.amp_limit = 150.0;
    assert_close(rt_chain_actuate(&ch, -250.0, &sat), -150.0, 0, 0);
    assert_int_equal(sat, 1);
    assert_close(rt_chain_actuate(&ch, 10.0, &sat), 10.0, 0, 20.0 * 20.0 / 65536);
    assert_int_equal(sat, 0);
    ch.amp_gain = 0.0;
    assert_status_msg(c, rt_chain_check(c, &ch), PZ_ERR_INPUT,
                      "hardware.amplifier.gain");
    pz_ctx_clear(c);
    rt_chain_default(&ch);
    ch.dac_min = 1.0;
    assert_status_msg(c, rt_chain_check(c, &ch), PZ_ERR_INPUT,
                      "hardware.dac.range|contain 0");
}

static void test_excitations(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    rt_excitation e, e2;
    const double dt = 1e-3;
    double s = 0.0, d = 0.0;
    long k, n = 100000;
    int st;
    memset(&e, 0, sizeof e);
    e.kind = RT_EX_NOISE;
    e.amplitude = 0.5;
    e.f_lo = 5.0;
    e.f_hi = 50.0;
    e.seed = 42;
    e2 = e;
    assert_int_equal(rt_excitation_prepare(c, &e, 0, dt), PZ_OK);
    assert_int_equal(rt_excitation_prepare(c, &e2, 0, dt), PZ_OK);
    for (k = 0; k < n; k++) {
        double v = rt_excitation_next(&e, (double)k * dt);
        double v2 = rt_excitation_next(&e2, (double)k * dt);
        s += v * v;
        d = fmax(d, fabs(v - v2));
    }
    print_message("band-limited noise RMS %.4f (wanted 0.5)\n", sqrt(s / (double)n));
    assert_close(sqrt(s / (double)n), 0.5, 0.03, 0);
    assert_true(d == 0.0);                     /* seeded: repeatable */
    /* sine and chirp */
    memset(&e, 0, sizeof e);
    e.kind = RT_EX_SINE;
    e.f = 9.573;
    e.amplitude = 2.0;
    assert_int_equal(rt_excitation_prepare(c, &e, 0, dt), PZ_OK);
    assert_close(rt_excitation_next(&e, 0.01), 2.0 * sin(2 * RT_TEST_PI * 9.573 * 0.01),
                 1e-15, 0);
    e.f = 600.0;
    st = rt_excitation_prepare(c, &e, 3, dt);
    assert_status_msg(c, st, PZ_ERR_INPUT, "sim.excitation[3]|600|Nyquist");
    pz_ctx_clear(c);
    memset(&e, 0, sizeof e);
    e.kind = RT_EX_CHIRP;
    e.amplitude = 1.0;
    e.f0 = 5.0;
    e.f1 = 40.0;
    e.t0 = 1.0;
    e.t1 = 11.0;
    assert_int_equal(rt_excitation_prepare(c, &e, 0, dt), PZ_OK);
    assert_true(rt_excitation_next(&e, 0.5) == 0.0);
    /* instantaneous frequency f0 + rate tau: phase at tau = 2 s */
    assert_close(rt_excitation_next(&e, 3.0),
                 sin(2 * RT_TEST_PI * (5.0 * 2.0 + 0.5 * 3.5 * 4.0)), 1e-12, 1e-12);
    e.t1 = 1.0;
    st = rt_excitation_prepare(c, &e, 1, dt);
    assert_status_msg(c, st, PZ_ERR_INPUT, "sim.excitation[1]|empty");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_load_truth, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_zoh_vs_rk4, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_sample_order_D, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_perturb, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_load_errors, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_quantize_chain, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_excitations, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
    };
    return cmocka_run_group_tests_name("runtime.plant", tests, NULL, NULL);
}
