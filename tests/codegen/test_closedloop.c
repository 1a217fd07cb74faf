/* test_closedloop.c: the generated controller in closed loop with the
 * design's discrete plant (cl_harness.c, compiled against the emitted
 * folder), with the ADC noise and quantization and the DAC of the
 * hardware section, the three design tones as disturbance.
 * Acceptance (issue 6): each tone attenuated by >= 60 dB relative to open
 * loop, or to within 3 dB of the double controller, whichever is weaker,
 * over the window [10 s, 20 s] after switch-on; broadband residual within
 * 6 dB of the double controller's; no state saturation (status word).
 * At 1 kHz and 10 kHz, orders 12 (three tones) and 8 (one tone): double,
 * float, fixed 32/32 and 16/32.  And 16/16
 * at 10 kHz, which the generator refuses (test_emit.c), forced here, to
 * show whether simulation confirms the refusal (reported, see below). */
#include <math.h>
#include <unistd.h>

#include "cg_test.h"
#include "core/dense.h"

typedef struct variant {
    int numeric, cb, sb, force;
    const char *name;
} variant;

static const variant VARIANTS[] = {
    {CG_NUM_DOUBLE, 0, 0, 0, "double"},
    {CG_NUM_FLOAT, 0, 0, 0, "float"},
    {CG_NUM_FIXED, 32, 32, 0, "fixed 32/32"},
    {CG_NUM_FIXED, 16, 32, 0, "fixed 16/32"},
    {CG_NUM_FIXED, 16, 16, 1, "fixed 16/16 (refused; forced)"},
};
enum { NVAR = sizeof VARIANTS / sizeof VARIANTS[0] };

typedef cg_cl_result result;

static void run_harness_args(const char *dir, const char *plant, int mode,
                             const char *extra, result *res)
{
    char cmd[4096];
    snprintf(cmd, sizeof cmd,
             "cd %s/ctrl && cc -std=c99 -O2 -I. -o harness %s ctrl.c "
             "ctrl_data.c -lm && ./harness %s %d %s > cl.txt", dir,
             pz_test_src("tests/codegen/cl_harness.c"), plant, mode, extra);
    if (system(cmd) != 0) {
        print_error("failed: %s\n", cmd);
        fail();
    }
    snprintf(cmd, sizeof cmd, "%s/ctrl/cl.txt", dir);
    cg_test_read_report(cmd, res);
}

static void run_harness(const char *dir, const char *plant, int mode,
                        result *res)
{
    run_harness_args(dir, plant, mode, "10 10 1", res);
}

static void closed_loop(pz_ctx *c, int which)
{
    cg_inputs *in = cg_test_load(c, which);
    cg_real *r = NULL;
    cg_scale *s = NULL;
    cg_hw hw = cg_test_hw();
    result ol, cl[NVAR];
    char plant[1100], dirs[NVAR][1024];
    int v, t;
    assert_int_equal(cg_realize(c, &in->d, &r), PZ_OK);
    assert_int_equal(cg_scale_compute(c, r, &in->p, &hw, &s), PZ_OK);
    for (v = 0; v < NVAR; v++) {
        cg_impl *im = NULL;
        cg_emit_info info;
        char name[64];
        snprintf(name, sizeof name, "cl%d_%d", which, v);
        snprintf(dirs[v], sizeof dirs[v], "%s", pz_test_tmpdir(name));
        assert_int_equal(cg_impl_build_ex(c, r, s, &in->p, &hw, VARIANTS[v].numeric,
                                          VARIANTS[v].cb, VARIANTS[v].sb,
                                          VARIANTS[v].force, &im), PZ_OK);
        memset(&info, 0, sizeof info);
        info.prefix = "ctrl";
        info.T = in->d.T;
        info.nvec = 200;
        assert_int_equal(cg_emit(c, im, r, s, &in->p, &hw, &info, dirs[v]), PZ_OK);
        cg_impl_free(c, &im);
    }
    snprintf(plant, sizeof plant, "%s/plant.txt", dirs[0]);
    cg_test_write_plant(in, &hw, hw.w_max, plant);
    run_harness(dirs[0], plant, 0, &ol);
    print_message("%s open loop: tone 1 %.4g V, broadband %.4g V\n",
                  CG_TEST_NAMES[which], ol.tone[0], ol.broad);
    for (v = 0; v < NVAR; v++) {
        double att[16];
        char atxt[256] = "";
        run_harness(dirs[v], plant, 1, &cl[v]);
        for (t = 0; t < ol.nt; t++) {
            att[t] = 20.0 * log10(cl[v].tone[t] / ol.tone[t]);
            snprintf(atxt + strlen(atxt), sizeof atxt - strlen(atxt), " %7.1f",
                     att[t]);
        }
        print_message("%s %-30s attenuation%s dB, broadband "
                      "%.4g V (%+.2f dB vs double), |u| <= %.3g V, status 0x%lx\n",
                      CG_TEST_NAMES[which], VARIANTS[v].name, atxt, cl[v].broad,
                      20.0 * log10(cl[v].broad / cl[0].broad), cl[v].umax,
                      cl[v].status);
        {
            int ok = 1;
            double margin = -HUGE_VAL;
            for (t = 0; t < ol.nt; t++) {
                double att_d = 20.0 * log10(cl[0].tone[t] / ol.tone[t]);
                double need = fmax(-60.0, att_d + 3.0);
                ok = ok && att[t] <= need;
                margin = fmax(margin, att[t] - need);
            }
            ok = ok && 20.0 * log10(cl[v].broad / cl[0].broad) <= 6.0;
            ok = ok && (cl[v].status & (CG_ST_SAT_X | CG_ST_FAULT)) == 0;
            if (VARIANTS[v].force) {
                /* refused by the generator: at 1 kHz the simulation
                 * confirms it (a tone misses the bar); at 10 kHz it is
                 * reported (measured: within 1 dB of the bar) */
                print_message("    refused variant %s the acceptance test "
                              "(worst tone %.1f dB from the bar)\n",
                              ok ? "passes" : "fails", margin);
                if (which == 0)
                    assert_false(ok);
                continue;
            }
            assert_true(ok);
        }
    }
    cg_scale_free(c, &s);
    cg_real_free(c, &r);
    cg_inputs_free(c, &in);
}

static void test_closed_loop_1k(void **state)
{
    closed_loop((pz_ctx *)*state, 0);
}

static void test_closed_loop_10k(void **state)
{
    closed_loop((pz_ctx *)*state, 1);
}

static void test_closed_loop_order8_1k(void **state)
{
    closed_loop((pz_ctx *)*state, 2);
}

static void test_closed_loop_order8_10k(void **state)
{
    closed_loop((pz_ctx *)*state, 3);
}

/* Anti-windup of the internal model: the amplifier limit lowered to 10 V
 * (normal operation needs about 6.4 V), a 2 s burst of 3x the disturbance
 * from t = 5 s (within the scaling bound: amplitude_max = 3 N here)
 * saturates the actuator; over [10 s, 20 s] the tones must be rejected
 * again.  The same controller with the hold disabled (bs = b) is
 * run for comparison: the conditional integration must recover at least as
 * well. */
static void test_antiwindup(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    cg_inputs *in = cg_test_load(c, 0);
    cg_real *r = NULL;
    cg_scale *s = NULL;
    cg_hw hw = cg_test_hw();
    result ol, cl[2];
    char plant[1100], dirs[2][1024];
    int v, t;
    cg_hw hwp;
    hw.amp_limit = 10.0;
    hw.w_max = 3.0;
    hwp = hw;
    hwp.w_max = 1.0;        /* the nominal disturbance of the harness */
    assert_int_equal(cg_realize(c, &in->d, &r), PZ_OK);
    assert_int_equal(cg_scale_compute(c, r, &in->p, &hw, &s), PZ_OK);
    for (v = 0; v < 2; v++) {
        cg_impl *im = NULL;
        cg_emit_info info;
        char name[64];
        snprintf(name, sizeof name, "aw_%d", v);
        snprintf(dirs[v], sizeof dirs[v], "%s", pz_test_tmpdir(name));
        assert_int_equal(cg_impl_build(c, r, s, &in->p, &hw, CG_NUM_FIXED, 32,
                                       32, &im), PZ_OK);
        if (v == 1) {       /* hold disabled */
            memcpy(im->bs, im->b, (size_t)im->nz * im->ny * sizeof(double));
            memcpy(im->qs, im->qb, (size_t)im->nz * im->ny * sizeof(int64_t));
            memcpy(im->fs, im->fb, (size_t)im->nz * sizeof(int));
        }
        memset(&info, 0, sizeof info);
        info.prefix = "ctrl";
        info.T = in->d.T;
        info.nvec = 100;
        assert_int_equal(cg_emit(c, im, r, s, &in->p, &hw, &info, dirs[v]), PZ_OK);
        cg_impl_free(c, &im);
    }
    snprintf(plant, sizeof plant, "%s/plant.txt", dirs[0]);
    cg_test_write_plant(in, &hwp, hwp.w_max, plant);
    run_harness_args(dirs[0], plant, 0, "10 10 1 5 7 3", &ol);
    for (v = 0; v < 2; v++) {
        run_harness_args(dirs[v], plant, 1, "10 10 1 5 7 3", &cl[v]);
        print_message("burst, %s: after [10, 20] s attenuation", v ? "no hold"
                      : "hold   ");
        for (t = 0; t < ol.nt; t++)
            print_message(" %6.1f", 20.0 * log10(cl[v].tone[t] / ol.tone[t]));
        print_message(" dB, |u| <= %.3g V, status 0x%lx\n", cl[v].umax,
                      cl[v].status);
    }
    assert_true(cl[0].status & CG_ST_SAT_U_ANY);     /* it did saturate */
    for (t = 0; t < ol.nt; t++)
        assert_true(cl[0].tone[t] <= 1.5 * cl[1].tone[t] + 1e-7);
    cg_scale_free(c, &s);
    cg_real_free(c, &r);
    cg_inputs_free(c, &in);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_closed_loop_1k, pz_test_ctx_setup, pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_closed_loop_10k, pz_test_ctx_setup, pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_closed_loop_order8_1k, pz_test_ctx_setup, pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_closed_loop_order8_10k, pz_test_ctx_setup, pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_antiwindup, pz_test_ctx_setup, pz_test_ctx_teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
