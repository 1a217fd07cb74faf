/* test_funnel.c: the nominal case of issue 7 on the funnel (plant = the
 * design model, sim.model: design), with the generated controller (the
 * emitted double build, compiled and loaded by sim as it always is), through
 * the command (fe, reduce, design, codegen, sim of meshes/funnel/funnel.yaml,
 * the paper's f1-f3 design, A2R-S2L):
 *
 *   the design tones fall below 1e-3 of their uncontrolled amplitude at the
 *   feedback sensor over the last second of a run long enough for the
 *   slowest closed-loop mode to decay that far.
 *
 * How long: the design-model closed loop's spectral radius rho (design/
 * analysis.yaml, spectral_radius_design_model: 0.99990267 per 1 ms sample
 * for the case, shaker at 67.5 deg) decays by 1e-3 in ln(1e-3) / ln(rho)
 * samples = 71.0 s (this test prints both; 0.99990095 and 69.7 s with the
 * shaker at 90 deg, before 2026-12-13); the
 * run switches control on at 12 s (the uncontrolled response has settled:
 * 1 % damping, the slowest open-loop decay time 1/(zeta omega_1) = 1.7 s)
 * and lasts 100 s, so the last second starts 87 s after switch-on; the test
 * asserts that this is longer than the decay time it reads.
 *
 * The signal chain is ideal here (no ADC noise, 32-bit converters): 1e-3 of
 * f3 at S2L is 39 uV (uncontrolled 0.039 V), below the about 45 uV
 * (sqrt(2 / 1000) x 1 mV) a 1 s fit resolves through the case's ADC
 * noise.  Amplitudes by least squares on [sin cos] of the three tones,
 * before over [10, 12) s, after over [99, 100) s.  Measured (this test's
 * messages, 2026-12-13, shaker at 67.5 deg): 8.2e-9, 3.4e-8, 2.0e-4. */
#include "pz_test.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <lapacke.h>

#include "core/case.h"
#include "core/stage.h"

#include "rt_paper_run.h"

#define PI 3.14159265358979323846
static const double TONES[3] = {9.573, 23.333, 31.439};

typedef struct series {
    double *t, *y;
    long n;
} series;

/* the time and the S2L column of sim/log.csv */
static void read_log(pz_ctx *c, const char *path, series *s)
{
    char *text = NULL, *p, *line, *save = NULL, *hs = NULL;
    size_t len = 0;
    int col = -1, k = 0;
    long cap = 0;
    assert_int_equal(pz_read_file(c, path, &text, &len), PZ_OK);
    line = strtok_r(text, "\n", &save);
    assert_non_null(line);
    /* the header names the columns: "t [s],w1 shaker [N],y1 S1R [V],..." */
    for (p = strtok_r(line, ",", &hs); p != NULL;
         p = strtok_r(NULL, ",", &hs), k++)
        if (p[0] == 'y' && strstr(p, " S2L [V]") != NULL) col = k;
    assert_true(col > 0);
    memset(s, 0, sizeof *s);
    while ((line = strtok_r(NULL, "\n", &save)) != NULL) {
        char *q = line;
        if (s->n == cap) {
            cap = cap ? 2 * cap : 1 << 17;
            s->t = test_realloc(s->t, (size_t)cap * sizeof(double));
            s->y = test_realloc(s->y, (size_t)cap * sizeof(double));
        }
        s->t[s->n] = strtod(q, NULL);
        for (k = 0; k < col; k++) {
            q = strchr(q, ',');
            assert_non_null(q);
            q++;
        }
        s->y[s->n] = strtod(q, NULL);
        s->n++;
    }
    pz_free(c, text);
}

static void amplitudes(const series *s, double t0, double t1, double a[3])
{
    long i, m = 0, k0 = -1;
    int t;
    double *A, *b;
    for (i = 0; i < s->n; i++)
        if (s->t[i] >= t0 && s->t[i] < t1) {
            if (k0 < 0) k0 = i;
            m++;
        }
    assert_true(m > 500);
    A = test_calloc((size_t)m * 6, sizeof(double));
    b = test_calloc((size_t)m, sizeof(double));
    for (i = 0; i < m; i++) {
        double tt = s->t[k0 + i];
        for (t = 0; t < 3; t++) {
            A[(size_t)(2 * t) * (size_t)m + (size_t)i] =
                sin(2 * PI * TONES[t] * tt);
            A[(size_t)(2 * t + 1) * (size_t)m + (size_t)i] =
                cos(2 * PI * TONES[t] * tt);
        }
        b[i] = s->y[k0 + i];
    }
    assert_int_equal(LAPACKE_dgels(LAPACK_COL_MAJOR, 'N', (int)m, 6, 1, A,
                                   (int)m, b, (int)m), 0);
    for (t = 0; t < 3; t++) a[t] = hypot(b[2 * t], b[2 * t + 1]);
    test_free(A);
    test_free(b);
}

static void test_nominal_funnel(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    const char *dir = pz_test_tmpdir("runtime_funnel");
    char args[8192], out[65536], path[4200], *an = NULL;
    const char *r;
    size_t len = 0;
    series s;
    double before[3], after[3], rho, t_decay, T = 1e-3;
    const double t_on = 12.0, dur = 100.0;
    int k;
    snprintf(args, sizeof args,
             "-q run %s -o %s --set codegen.numeric=double "
             "--set hardware.adc.noise_rms=0 --set hardware.adc.bits=32 "
             "--set hardware.dac.bits=32 --set sim.model=design "
             "--set sim.duration=%g --set sim.control_on=%g "
             "--set sim.plots=false",
             pz_test_src("meshes/funnel/funnel.yaml"), dir, dur, t_on);
    if (pz_test_run_cli("", args, out, sizeof out) != 0)
        fail_msg("piezoshell %s: %s", args, out);
    /* how long the slowest closed-loop mode of the design model needs */
    snprintf(path, sizeof path, "%s/design/analysis.yaml", dir);
    assert_int_equal(pz_read_file(c, path, &an, &len), PZ_OK);
    r = strstr(an, "spectral_radius_design_model: ");
    assert_non_null(r);
    rho = strtod(r + strlen("spectral_radius_design_model: "), NULL);
    pz_free(c, an);
    assert_true(rho > 0.0 && rho < 1.0);
    t_decay = log(1e-3) / log(rho) * T;
    print_message("design-model radius %.9f: 1e-3 in %.1f s; the last "
                  "second starts %.1f s after switch-on\n", rho, t_decay,
                  dur - 1.0 - t_on);
    assert_true(dur - 1.0 - t_on > t_decay);
    snprintf(path, sizeof path, "%s/sim/log.csv", dir);
    read_log(c, path, &s);
    assert_true(s.t[s.n - 1] > dur - 0.01);
    amplitudes(&s, t_on - 2.0, t_on, before);
    amplitudes(&s, dur - 1.0, dur, after);
    for (k = 0; k < 3; k++) {
        print_message("tone %.3f Hz at S2L: uncontrolled %.4g V, last second "
                      "%.3g V, ratio %.3g\n", TONES[k], before[k], after[k],
                      after[k] / before[k]);
        assert_true(before[k] > 1e-4);       /* the tone is there at all */
        assert_true(after[k] < 1e-3 * before[k]);
    }
    test_free(s.t);
    test_free(s.y);
}

/* Issue 7's must-show on the funnel: under the case's three-sine
 * excitation (sim.excitation: 0.1 N at each of 9.573, 23.333, 31.439 Hz),
 * the f1-f3 design (e3 of runtime/paper/paper.sh) beats the f1 design (e2)
 * in the fixed-window RMS ratio over the measurement points
 * (metrics.measurement_ratio of the sim stage, issue 7 item 3: RMS over
 * [t_on - 2, t_on) against [t_on + 1, t_on + 3) at P1-P4 together).  The
 * case as it is (A2R-S2L, Q = I, R = 10, Rv = 1e-2, the fixed-point
 * controller, the truth model, the case's hardware chain); only
 * design.frequencies differs between the two, and the truth check stays
 * on (design refuses a loop that spills over), and both truth loops are
 * asserted stable.  The same code as the synthetic comparison
 * (rt_paper_run.c, test_paper.c).  fe and reduce through the command.
 * Measured (2026-12-13, shaker at 67.5 deg): e2 27.6 %, e3 14.5 %, truth
 * radii 0.998957 and 0.999776.  It can fail: run on the case before
 * (shaker at 90 deg, the first fit A; PZ_SOURCE_DIR pointed at a tree
 * holding that funnel.yaml) it fails its last assert, 19.8 % against
 * 20.7 % (radii 0.999619, 0.999775; meshes/funnel/README.md).
 * CPU about 15 s (gmsh, two design -> codegen -> sim runs). */
static void test_three_sines_funnel(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    const char *dir = pz_test_tmpdir("runtime_funnel_sines");
    char casep[4096], model[4200], args[8600], out[65536];
    pz_registry *reg = NULL;
    const char *e2[3] = {"design.frequencies=[9.573]",
                         "design.sensors=[S2L]", "sim.plots=false"};
    const char *e3[3] = {"design.frequencies=[9.573, 23.333, 31.439]",
                         "design.sensors=[S2L]", "sim.plots=false"};
    rt_paper_metrics m2, m3;
    snprintf(casep, sizeof casep, "%s",
             pz_test_src("meshes/funnel/funnel.yaml"));
    snprintf(model, sizeof model, "%s/base", dir);
    snprintf(args, sizeof args, "-q fe %s -o %s", casep, model);
    if (pz_test_run_cli("", args, out, sizeof out) != 0)
        fail_msg("piezoshell %s: %s", args, out);
    snprintf(args, sizeof args, "-q reduce %s -o %s", casep, model);
    if (pz_test_run_cli("", args, out, sizeof out) != 0)
        fail_msg("piezoshell %s: %s", args, out);
    rt_paper_registry(c, &reg);
    m2 = rt_paper_run(c, reg, casep, model, dir, "e2", e2, 3);
    m3 = rt_paper_run(c, reg, casep, model, dir, "e3", e3, 3);
    print_message("funnel, three sines: f1 design %.4g at the points (S2L "
                  "%.4g, truth radius %.6f); f1-f3 design %.4g (S2L %.4g, "
                  "radius %.6f)\n", m2.measurement_ratio, m2.amplitude_ratio,
                  m2.spectral_radius, m3.measurement_ratio,
                  m3.amplitude_ratio, m3.spectral_radius);
    pz_registry_free(c, &reg);   /* before the asserts: no leak on failure */
    assert_true(m2.spectral_radius < 1.0);
    assert_true(m3.spectral_radius < 1.0);
    assert_true(m2.measurement_ratio > 0.0);
    /* the f1-f3 design beats the f1 design at the measurement points */
    assert_true(m3.measurement_ratio < m2.measurement_ratio);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_nominal_funnel,
                                        pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_three_sines_funnel,
                                        pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
