/* test_funnel.c: codegen's acceptance on the funnel (issue 6, "What it
 * must show"), on the calibrated case meshes/funnel/funnel.yaml.
 *
 * fe and reduce run once per process (PZ_BINARY_DIR/bin/piezoshell, a few
 * seconds), then for each of the funnel designs
 *   order 8 (tone f1 = 9.573 Hz) and order 12 (f1, f2, f3 = 9.573, 23.333,
 *   31.439 Hz), rotation internal model, Q = I, R = 10 (the paper's), at
 *   1 kHz and at 10 kHz sampling,
 * the design stage (--set overrides) and the codegen stage in double,
 * float, fixed 32/32 and fixed 16/32 (coefficient/state bits), each
 * emitted folder compiled with the closed-loop harness cl_harness.c
 * against the design's double plant (Phi, Gamma, Eps of design/, C of
 * reduce/: the design model, eq. 2.2), with the signal chain of the case's
 * hardware section (ADC 16 bit over +-10 V with 1 mV RMS noise, DAC 16 bit,
 * amplifier 20 V/V clamped at 200 V) and the case's excitation (sim
 * section: 0.1 N at each design tone) from switch-on at t = 0.
 * Asserted, per design and variant (issue 6):
 *  - each design tone at S2L over the window [10 s, 20 s] after switch-on
 *    attenuated by >= 60 dB relative to open loop, or to within 3 dB of
 *    the double controller, whichever is weaker;
 *  - broadband residual (RMS of S2L with the fitted tones removed) within
 *    6 dB of the double controller's;
 *  - no state saturation (status word) in those runs, and, for the fixed
 *    variants, none on the worst-case input: for every controller state i
 *    the disturbance and sensor-noise sequences that maximize |z_i| in the
 *    linear closed loop (signs of its impulse responses, amplitudes
 *    hardware.disturbance.amplitude_max and the scaling's noise peak) are
 *    run through the generator's fixed-point emulation with the plant,
 *    (a) scaled down to the largest amplitude the actuator passes
 *    linearly (the loop the L1 bound is for): |z_i| reaches at least 0.9
 *    of its bound (so it is the worst case) and no state saturates;
 *    (b) at full amplitude through the amplifier clamp and the
 *    internal-model hold (the funnel's linear worst case needs 4-9x the
 *    200 V limit: the linear loop passes 0.11-0.25 of it): no state
 *    saturates (the stage's x4 headroom, codegen/src/scale.c; measured
 *    peaks up to 1.7x the linear bound; this test's messages, 2026-12-13,
 *    shaker at 67.5 deg; 5-7x and 2.3x on an earlier funnel model);
 *  - the internal-model poles exactly on the unit circle in the emitted
 *    integer coefficients (<prefix>_model.txt): the magic circle
 *    x1 += c1 x2, x2 += c2 x1_new has the matrix [1 c1; c2 1 + c1 c2],
 *    determinant 1 for any c1, c2, and complex poles on the unit circle iff
 *    -4 < c1 c2 < 0, checked in exact integer arithmetic; the quantized
 *    tone within 1e-6 relative of the design tone.
 * Word lengths: 16/16 must be refused by the codegen stage with exit 2
 * from its rounding bound; forced through (cg_impl_build_ex, force = 1)
 * it is simulated the same way and the result is reported (docs/codegen.md
 * "Word lengths"); the simulation must confirm the refusal (measured: a
 * tone or the broadband residual misses its bar on all four designs).
 * design.truth_check = warn: the 10 kHz funnel designs spill over on the
 * 25-mode truth model (closed-loop radius 1.00008 for order 8, 1.00062 for
 * order 12, worst poles at 68.8 and 69.8 Hz: `piezoshell design` on the
 * case with design.T=1.0e-4, 2026-12-13); codegen's acceptance is against the double design plant, as
 * the issue states, not against the truth model (the sim stage's part).
 * CPU: about 16 s (fe + reduce, four designs, 20 codegen runs, 24
 * harness builds and runs, the worst-case runs): not "long". */
#include <math.h>
#include <stdint.h>
#include <sys/wait.h>
#include <unistd.h>

#include "cg_test.h"
#include "core/dense.h"
#include "core/yaml.h"

static char g_bin[1024], g_case[1024], g_out[1024], g_log[1024];
static cg_hw g_hw;
static double g_exc;        /* the case's excitation amplitude per tone (N) */

typedef struct fdesign {
    const char *name, *tag, *freqs, *T;
    int ntones;
} fdesign;

static const fdesign DESIGNS[] = {
    {"order 8, 1 kHz", "o8_1k", "[9.573]", "1.0e-3", 1},
    {"order 12, 1 kHz", "o12_1k", "[9.573, 23.333, 31.439]", "1.0e-3", 3},
    {"order 8, 10 kHz", "o8_10k", "[9.573]", "1.0e-4", 1},
    {"order 12, 10 kHz", "o12_10k", "[9.573, 23.333, 31.439]", "1.0e-4", 3},
};

typedef struct variant {
    const char *numeric;
    int cb, sb;
    const char *name;
} variant;

static const variant VARIANTS[] = {
    {"double", 32, 32, "double"},
    {"float", 32, 32, "float"},
    {"fixed", 32, 32, "fixed 32/32"},
    {"fixed", 16, 32, "fixed 16/32"},
};
enum { NVAR = sizeof VARIANTS / sizeof VARIANTS[0] };

typedef cg_cl_result result;

static int run_cmd(const char *cmd)
{
    int st = system(cmd);
    if (st == -1 || !WIFEXITED(st))
        return -1;
    return WEXITSTATUS(st);
}

static void print_log(void)
{
    FILE *f = fopen(g_log, "r");
    char line[1024];
    if (!f)
        return;
    while (fgets(line, sizeof line, f))
        print_error("  %s", line);
    fclose(f);
}

static int log_has(const char *words)
{
    FILE *f = fopen(g_log, "r");
    char line[2048];
    int found = 0;
    if (!f)
        return 0;
    while (!found && fgets(line, sizeof line, f))
        found = strstr(line, words) != NULL;
    fclose(f);
    return found;
}

static double ynum(const pz_ynode *root, const char *path)
{
    const pz_ynode *n = pz_ynode_at(root, path);
    if (!n || n->kind != PZ_Y_SCALAR) {
        print_error("funnel.yaml: %s missing\n", path);
        return NAN;
    }
    return strtod(n->str, NULL);
}

/* fe and reduce once; the hardware section and the excitation of the
 * case, read from the file itself (not restated here) */
static int group_setup(void **state)
{
    const char *bin = getenv("PZ_BINARY_DIR");
    const char *dir;
    char cmd[16000];
    pz_ctx cx, *c = &cx;
    pz_ydoc *doc = NULL;
    const pz_ynode *ex;
    int rc, k;
    (void)state;
    if (!bin)
        return -1;
    snprintf(g_bin, sizeof g_bin, "%s/bin/piezoshell", bin);
    if (access(g_bin, X_OK) != 0) {
        print_error("%s is not built (it is part of this build)\n", g_bin);
        return -1;
    }
    snprintf(g_case, sizeof g_case, "%s",
             pz_test_src("meshes/funnel/funnel.yaml"));
    dir = pz_test_tmpdir("funnel");
    snprintf(g_out, sizeof g_out, "%s/out", dir);
    snprintf(g_log, sizeof g_log, "%s/log.txt", dir);
    snprintf(cmd, sizeof cmd,
             "'%s' -q fe '%s' -o '%s' >'%s' 2>&1 && "
             "'%s' -q reduce '%s' -o '%s' >>'%s' 2>&1",
             g_bin, g_case, g_out, g_log, g_bin, g_case, g_out, g_log);
    rc = run_cmd(cmd);
    if (rc != 0) {
        print_error("funnel fe/reduce: exit %d\n", rc);
        print_log();
        return -1;
    }
    pz_ctx_init(c);
    if (pz_yaml_load_file(c, g_case, &doc)) {
        print_error("%s\n", c->msg);
        return -1;
    }
    g_hw.y_fs = ynum(doc->root, "hardware.adc.range.1");
    g_hw.u_fs = ynum(doc->root, "hardware.dac.range.1");
    g_hw.amp_gain = ynum(doc->root, "hardware.amplifier.gain");
    g_hw.amp_limit = ynum(doc->root, "hardware.amplifier.limit");
    g_hw.noise_rms = ynum(doc->root, "hardware.adc.noise_rms");
    g_hw.w_max = ynum(doc->root, "hardware.disturbance.amplitude_max");
    g_hw.adc_bits = (int)ynum(doc->root, "hardware.adc.bits");
    g_hw.dac_bits = (int)ynum(doc->root, "hardware.dac.bits");
    /* the funnel's excitation: one amplitude for all its sines */
    g_exc = NAN;
    ex = pz_ynode_at(doc->root, "sim.excitation");
    for (k = 0; ex && k < ex->n; k++) {
        double a = ynum(ex->vals[k], "amplitude");
        if (k == 0)
            g_exc = a;
        else if (a != g_exc)
            g_exc = NAN;
    }
    pz_ydoc_free(c, &doc);
    print_message("funnel hardware: ADC +-%g V %d bit, noise %g V RMS; DAC "
                  "+-%g V %d bit; amplifier %g V/V, %g V; w_max %g N; "
                  "excitation %g N per tone\n", g_hw.y_fs, g_hw.adc_bits,
                  g_hw.noise_rms, g_hw.u_fs, g_hw.dac_bits, g_hw.amp_gain,
                  g_hw.amp_limit, g_hw.w_max, g_exc);
    return isfinite(g_hw.y_fs + g_hw.u_fs + g_hw.amp_gain + g_hw.amp_limit
                    + g_hw.noise_rms + g_hw.w_max + g_exc) ? 0 : -1;
}

/* compile the harness against dir/ctrl, run it, parse its report */
static void run_harness(const char *dir, const char *plant, int mode,
                        result *res)
{
    char cmd[16000];
    snprintf(cmd, sizeof cmd,
             "cd '%s/ctrl' && { test -x harness || cc -std=c99 -O2 -I. -o "
             "harness '%s' ctrl.c ctrl_data.c -lm; } && ./harness '%s' %d "
             "10 10 1 > cl%d.txt", dir,
             pz_test_src("tests/codegen/cl_harness.c"), plant, mode, mode);
    if (run_cmd(cmd) != 0) {
        print_error("failed: %s\n", cmd);
        fail();
    }
    snprintf(cmd, sizeof cmd, "%s/ctrl/cl%d.txt", dir, mode);
    cg_test_read_report(cmd, res);
}

/* Unit circle in the emitted integers: dir/ctrl/ctrl_model.txt, every
 * resonator block (kind 2): rows "row F sa sb sg hi lo ...", coefficient
 * E = hi 2^esplit + lo on the other state, value E 2^-(F - sa). */
static int check_unit_circle(const char *dir, const fdesign *fd,
                             const double *freq, double T)
{
    char path[1200], line[8192];
    FILE *f;
    int esplit = -1, nblk = 0, kind[64], start[64], nrow = 0, k, nres = 0;
    static long long rowv[256][6];
    snprintf(path, sizeof path, "%s/ctrl/ctrl_model.txt", dir);
    f = fopen(path, "r");
    assert_non_null(f);
    while (fgets(line, sizeof line, f)) {
        int a, b;
        long long v[6];
        if (sscanf(line, "esplit %d", &a) == 1)
            esplit = a;
        else if (sscanf(line, "block %d %d", &a, &b) == 2 && nblk < 64) {
            kind[nblk] = a;
            start[nblk++] = b;
        } else if (sscanf(line, "row %lld %lld %lld %lld %lld %lld", &v[0],
                          &v[1], &v[2], &v[3], &v[4], &v[5]) == 6
                   && nrow < 256)
            memcpy(rowv[nrow++], v, sizeof v);
    }
    fclose(f);
    assert_true(esplit >= 0 && esplit < 31);
    for (k = 0; k < nblk; k++) {
        long long *r1, *r2, E1, E2, f1, f2;
        double prod, fq;
        if (kind[k] != 2)
            continue;
        assert_true(start[k] + 1 < nrow);
        r1 = rowv[start[k]];
        r2 = rowv[start[k] + 1];
        E1 = r1[4] * (1LL << esplit) + r1[5];
        E2 = r2[4] * (1LL << esplit) + r2[5];
        f1 = r1[0] - r1[1];
        f2 = r2[0] - r2[1];
        /* c1 c2 = E1 E2 2^-(f1 + f2): |E| < 2^31, the product is exact in
         * int64, the power of two exact in double; -4 < c1 c2 < 0 as
         * integers: E1 E2 < 0 and |E1 E2| < 2^(f1 + f2 + 2) */
        assert_true(E1 != 0 && E2 != 0);
        assert_true(llabs(E1) < (1LL << 31) && llabs(E2) < (1LL << 31));
        assert_true((E1 < 0) != (E2 < 0));
        assert_true(f1 + f2 + 2 > 62
                    || llabs(E1 * E2) < (1LL << (f1 + f2 + 2)));
        prod = ldexp((double)(E1 * E2), -(int)(f1 + f2));
        fq = acos(1.0 + 0.5 * prod) / (2.0 * M_PI * T);
        assert_true(nres < fd->ntones);
        print_message("    tone %d: c1 c2 = %lld * %lld * 2^-%lld: "
                      "%.9f Hz quantized (design %.6f Hz, %.1e rel)\n",
                      nres + 1, E1, E2, f1 + f2, fq, freq[nres],
                      fabs(fq - freq[nres]) / freq[nres]);
        assert_true(fabs(fq - freq[nres]) <= 1e-6 * freq[nres]);
        nres++;
    }
    assert_int_equal(nres, fd->ntones);
    return 0;
}

/* the stage's choice of realization (codegen/src/stage.c): the first
 * cluster threshold that agrees with the design to 1e-9, else the best */
static cg_real *realize(pz_ctx *c, const cg_inputs *in)
{
    const double lims[3] = {CG_CLUSTER_XMAX, 1e2, 1e1};
    double best = HUGE_VAL;
    cg_real *r = NULL;
    int li;
    for (li = 0; li < 3 && best >= 1e-9; li++) {
        cg_real *rt = NULL;
        double e = HUGE_VAL;
        assert_int_equal(cg_realize_ex(c, &in->d, lims[li], &rt), PZ_OK);
        assert_int_equal(cg_real_check(c, &in->d, rt, 400, &e), PZ_OK);
        if (e < best) {
            cg_real_free(c, &r);
            r = rt;
            best = e;
        } else
            cg_real_free(c, &rt);
    }
    return r;
}

/* One closed-loop step of plant + emulated controller.  x plant state
 * (np), w disturbance (N), v sensor noise (V); fixed: integer signals. */
static void cl_step(cg_emu *e, const cg_plant *p, const cg_hw *hw,
                    int linear, double *x, double *xn, double w, double v)
{
    const cg_impl *im = e->im;
    int np = p->Phi->m, i, j, ny = im->ny, nu = im->nu;
    double yf[8], uf[8], patch[8];
    for (j = 0; j < ny; j++) {
        double y = v;
        for (i = 0; i < np; i++)
            y += PZ_AT(p->C, j, i) * x[i];
        yf[j] = y / hw->y_fs;
    }
    if (im->numeric == CG_NUM_FIXED) {
        int64_t yq[8], uq[8];
        double one = (double)im->xmax;
        for (j = 0; j < ny; j++) {
            double q = floor(yf[j] * one + 0.5);
            yq[j] = (int64_t)fmax(-one, fmin(one, q));
        }
        assert_int_equal(cg_emu_output_q(e, yq, uq), PZ_OK);
        if (linear)             /* unclamped (within +-2 full scale) */
            memcpy(uq, e->ulinq, (size_t)nu * sizeof(int64_t));
        assert_int_equal(cg_emu_update_q(e, yq, uq), PZ_OK);
        for (j = 0; j < nu; j++)
            uf[j] = (double)uq[j] / one;
    } else {
        cg_emu_output(e, yf, uf);
        if (linear)
            memcpy(uf, e->ulin, (size_t)nu * sizeof(double));
        cg_emu_update(e, yf, uf);
    }
    for (j = 0; j < nu; j++) {
        patch[j] = uf[j] * hw->u_fs * hw->amp_gain;
        if (!linear)
            patch[j] = fmax(-hw->amp_limit, fmin(hw->amp_limit, patch[j]));
    }
    for (i = 0; i < np; i++) {
        double s = 0.0;
        for (j = 0; j < np; j++)
            s += PZ_AT(p->Phi, i, j) * x[j];
        for (j = 0; j < nu; j++)
            s += PZ_AT(p->Gamma, i, j) * patch[j];
        s += PZ_AT(p->Eps, i, 0) * w;
        xn[i] = s;
    }
    memcpy(x, xn, (size_t)np * sizeof(double));
}

static double state_frac(const cg_emu *e, int i)
{
    return e->im->numeric == CG_NUM_FIXED
           ? (double)e->xq[i] / (double)e->im->xmax : e->x[i];
}

/* No state overflow on the worst-case input (see the top): impulse
 * responses of every state to w (w_max) and to v (v_peak) in the double
 * emulation, then for each state i the sign sequences of length N_i (the
 * response summed to 99.9 % of its L1 norm) through the fixed-point
 * emulation (coef_bits/state_bits). */
static void worst_case(pz_ctx *c, const cg_inputs *in, const cg_real *r,
                       const cg_scale *s, int cb, int sb, const char *who)
{
    const cg_plant *p = &in->p;
    cg_impl *imd = NULL, *imq = NULL;
    cg_emu *e = NULL;
    int np = p->Phi->m, nz = r->nz, i, k, inp, lin, nclamped = 0, nsat = 0;
    long N = s->steps + 2, n, Ni;
    double *h[2], *x = pz_calloc(c, (size_t)np, sizeof(double));
    double *xn = pz_calloc(c, (size_t)np, sizeof(double)), worst_ratio = HUGE_VAL;
    double amp[2], max_clamped = 0.0, kappa;
    amp[0] = g_hw.w_max;
    amp[1] = s->v_peak;
    assert_true(in->d.ntones >= 1 && p->Eps->n == 1 && r->ny == 1);
    h[0] = pz_calloc(c, (size_t)N * nz, sizeof(double));
    h[1] = pz_calloc(c, (size_t)N * nz, sizeof(double));
    assert_true(x && xn && h[0] && h[1]);
    assert_int_equal(cg_impl_build(c, r, s, p, &g_hw, CG_NUM_DOUBLE, 32, 32,
                                   &imd), PZ_OK);
    assert_int_equal(cg_emu_new(c, imd, &e), PZ_OK);
    print_message("    L1 bounds: |y| <= %.4g V (ADC +-%g V), |u| <= %.4g V "
                  "(patch), %ld steps, v_peak %.3g V\n", s->ybound[0],
                  g_hw.y_fs, s->ubound[0], s->steps, s->v_peak);
    /* the linear runs at the largest amplitude that keeps u inside the
     * actuator's range (0.98 of the clamp) */
    kappa = fmin(1.0, 0.98 * imd->ulim * g_hw.u_fs * g_hw.amp_gain
                          / s->ubound[0]);
    for (inp = 0; inp < 2; inp++) {
        cg_emu_reset(e);
        memset(x, 0, (size_t)np * sizeof(double));
        for (n = 0; n < N; n++) {
            /* h[inp][n][i]: z_i at time n + 1 after an impulse at 0 */
            cl_step(e, p, &g_hw, 1, x, xn, inp == 0 && n == 0 ? amp[0] : 0.0,
                    inp == 1 && n == 0 ? amp[1] : 0.0);
            for (i = 0; i < nz; i++)
                h[inp][(size_t)n * nz + i] = state_frac(e, i);
        }
    }
    cg_emu_free(c, &e);
    assert_int_equal(cg_impl_build(c, r, s, p, &g_hw, CG_NUM_FIXED, cb, sb,
                                   &imq), PZ_OK);
    assert_int_equal(cg_emu_new(c, imq, &e), PZ_OK);
    for (i = 0; i < nz; i++) {
        double tot = 0.0, acc = 0.0;
        for (inp = 0; inp < 2; inp++)
            for (n = 0; n < N; n++)
                tot += fabs(h[inp][(size_t)n * nz + i]);
        for (Ni = 0; Ni < N && acc < 0.999 * tot; Ni++)
            for (inp = 0; inp < 2; inp++)
                acc += fabs(h[inp][(size_t)Ni * nz + i]);
        /* input k drives z_i(Ni) with weight h[Ni - 1 - k]; run 0: the
         * linear loop the bound is for (u applied unclamped), run 1: the
         * real chain (amplifier clamp, internal-model hold) */
        for (lin = 1; lin >= 0; lin--) {
            double peak = 0.0, ratio;
            cg_emu_reset(e);
            memset(x, 0, (size_t)np * sizeof(double));
            for (k = 0; k < Ni; k++) {
                double sw = h[0][(size_t)(Ni - 1 - k) * nz + i];
                double sv = h[1][(size_t)(Ni - 1 - k) * nz + i];
                double kap = lin ? kappa : 1.0;
                cl_step(e, p, &g_hw, lin, x, xn,
                        kap * (sw > 0 ? amp[0] : sw < 0 ? -amp[0] : 0),
                        kap * (sv > 0 ? amp[1] : sv < 0 ? -amp[1] : 0));
                peak = fmax(peak, fabs(state_frac(e, i)));
            }
            ratio = peak / ((lin ? kappa : 1.0) * s->bound[i] / s->S[i]);
            if (lin)
                worst_ratio = fmin(worst_ratio, ratio);
            else {
                max_clamped = fmax(max_clamped, ratio);
                nclamped += (e->status & CG_ST_SAT_U_ANY) != 0;
                nsat += (e->status & CG_ST_SAT_X) != 0;
            }
            if ((e->status & CG_ST_SAT_X) || (lin && ratio < 0.9))
                print_error("%s state %d (%s): peak %.4g of its L1 bound, "
                            "status 0x%x\n", who, i, lin ? "linear"
                            : "clamped", ratio, e->status);
            assert_false(e->status & CG_ST_SAT_X);
            assert_true(peak < 1.0);
            if (lin) {
                assert_false(e->status & CG_ST_SAT_U_ANY);
                assert_true(ratio >= 0.9);
            }
        }
    }
    print_message("    worst-case input, fixed %d/%d: linear loop at %.3f of"
                  " it, every state reaches >= %.3f of its L1 bound, no state saturates"
                  " (scales >= 2x bound); with the amplifier clamp (%d of %d"
                  " runs clamp) at most %.3f of the bound, %d saturate "
                  "(headroom x%g)\n", cb, sb, kappa, worst_ratio, nclamped,
                  nz, max_clamped, nsat, s->headroom);
    cg_emu_free(c, &e);
    cg_impl_free(c, &imq);
    cg_impl_free(c, &imd);
    pz_free(c, h[0]);
    pz_free(c, h[1]);
    pz_free(c, x);
    pz_free(c, xn);
}

static int run_codegen(const char *numeric, int cb, int sb)
{
    char cmd[16000];
    snprintf(cmd, sizeof cmd,
             "'%s' -q codegen '%s' -o '%s' --force "
             "--set codegen.numeric=%s --set codegen.coef_bits=%d "
             "--set codegen.state_bits=%d --set codegen.prefix=ctrl "
             "--set codegen.vectors=50 >'%s' 2>&1",
             g_bin, g_case, g_out, numeric, cb, sb, g_log);
    return run_cmd(cmd);
}

static void funnel(pz_ctx *c, const fdesign *fd)
{
    char cmd[16000], dirs[NVAR + 1][1024], plant[1200], dd[1200], rd[1200];
    cg_inputs *in = NULL;
    cg_real *r = NULL;
    cg_scale *s = NULL;
    result ol, cl[NVAR + 1];
    int rc, v, t;

    /* the design (truth_check warn: see the top) */
    snprintf(cmd, sizeof cmd,
             "'%s' -q design '%s' -o '%s' --force "
             "--set design.internal_model=rotation "
             "--set 'design.frequencies=%s' --set design.T=%s "
             "--set design.Q=identity --set design.R=10 "
             "--set design.truth_check=warn >'%s' 2>&1",
             g_bin, g_case, g_out, fd->freqs, fd->T, g_log);
    rc = run_cmd(cmd);
    if (rc != 0)
        print_log();
    assert_int_equal(rc, 0);
    snprintf(dd, sizeof dd, "%s/design", g_out);
    snprintf(rd, sizeof rd, "%s/reduce", g_out);
    assert_int_equal(cg_inputs_load(c, dd, rd, &in), PZ_OK);
    assert_int_equal(in->d.ntones, fd->ntones);

    /* the codegen stage, each variant; the folder kept per variant */
    for (v = 0; v < NVAR; v++) {
        char name[64];
        snprintf(name, sizeof name, "%s_%d", fd->tag, v);
        snprintf(dirs[v], sizeof dirs[v], "%s", pz_test_tmpdir(name));
        rc = run_codegen(VARIANTS[v].numeric, VARIANTS[v].cb, VARIANTS[v].sb);
        if (rc != 0) {
            print_error("%s %s: codegen exit %d\n", fd->name,
                        VARIANTS[v].name, rc);
            print_log();
        }
        assert_int_equal(rc, 0);
        snprintf(cmd, sizeof cmd, "rm -rf '%s/ctrl' && cp -r '%s/codegen/ctrl'"
                 " '%s/ctrl'", dirs[v], g_out, dirs[v]);
        assert_int_equal(run_cmd(cmd), 0);
    }
    /* 16/16: refused from the rounding bound, exit 2 naming the key */
    rc = run_codegen("fixed", 16, 16);
    if (rc != 2)
        print_log();
    assert_int_equal(rc, 2);
    assert_true(log_has("codegen.state_bits = 16 is too short"));

    /* 16/16 forced through, for the simulation */
    r = realize(c, in);
    assert_int_equal(cg_scale_compute(c, r, &in->p, &g_hw, &s), PZ_OK);
    {
        cg_impl *im = NULL;
        cg_emit_info info;
        char name[64];
        snprintf(name, sizeof name, "%s_f16", fd->tag);
        snprintf(dirs[NVAR], sizeof dirs[NVAR], "%s", pz_test_tmpdir(name));
        /* x2 headroom, as the stage falls back to for a word length that
         * cannot carry x4: the smaller rounding of the two */
        assert_true(s->headroom == 4.0);
        cg_scale_rescale(r, s, 2.0);
        assert_int_equal(cg_impl_build_ex(c, r, s, &in->p, &g_hw,
                                          CG_NUM_FIXED, 16, 16, 1, &im),
                         PZ_OK);
        print_message("%s: 16/16 rounding bound at S2L %.3g V worst case "
                      "(%.3g V RMS) against the ADC noise %.3g V: refused\n",
                      fd->name, im->yround[0], im->ynoise[0],
                      im->noise_floor);
        memset(&info, 0, sizeof info);
        info.prefix = "ctrl";
        info.T = in->d.T;
        info.nvec = 50;
        assert_int_equal(cg_emit(c, im, r, s, &in->p, &g_hw, &info,
                                 dirs[NVAR]), PZ_OK);
        cg_impl_free(c, &im);
        cg_scale_rescale(r, s, 4.0);
    }

    /* closed loop with the double design plant */
    snprintf(plant, sizeof plant, "%s/plant.txt", dirs[0]);
    cg_test_write_plant(in, &g_hw, g_exc * in->d.ntones, plant);
    run_harness(dirs[0], plant, 0, &ol);
    assert_int_equal(ol.nt, fd->ntones);
    for (v = 0; v <= NVAR; v++) {
        double att[16], margin = -HUGE_VAL, bb;
        char atxt[256] = "";
        int ok = 1;
        run_harness(dirs[v], plant, 1, &cl[v]);
        for (t = 0; t < ol.nt; t++) {
            double att_d, need;
            att[t] = 20.0 * log10(cl[v].tone[t] / ol.tone[t]);
            att_d = 20.0 * log10(cl[0].tone[t] / ol.tone[t]);
            need = fmax(-60.0, att_d + 3.0);
            ok = ok && att[t] <= need;
            margin = fmax(margin, att[t] - need);
            snprintf(atxt + strlen(atxt), sizeof atxt - strlen(atxt),
                     " %7.1f", att[t]);
        }
        bb = 20.0 * log10(cl[v].broad / cl[0].broad);
        ok = ok && bb <= 6.0;
        ok = ok && (cl[v].status & (CG_ST_SAT_X | CG_ST_FAULT)) == 0;
        print_message("%s %-24s attenuation%s dB, broadband %.4g V (%+.2f "
                      "dB vs double), |u| <= %.3g V, status 0x%lx: %s\n",
                      fd->name, v < NVAR ? VARIANTS[v].name
                      : "fixed 16/16 (forced)", atxt, cl[v].broad, bb,
                      cl[v].umax, cl[v].status, ok ? "pass" : "FAIL");
        if (v == NVAR) {
            print_message("    refused 16/16 %s the acceptance in simulation "
                          "(worst tone %+.1f dB from its bar)\n",
                          ok ? "would pass" : "fails", margin);
            /* measured: it fails on all four funnel designs */
            assert_false(ok);
            continue;
        }
        assert_true(ok);
    }
    print_message("%s open loop: tone 1 %.4g V, broadband %.4g V\n",
                  fd->name, ol.tone[0], ol.broad);

    /* internal-model poles on the unit circle in the emitted integers */
    for (v = 2; v <= NVAR; v++)
        check_unit_circle(dirs[v], fd, in->freq_hz, in->d.T);
    /* no state overflow on the worst-case input (fixed variants) */
    worst_case(c, in, r, s, 32, 32, fd->name);
    worst_case(c, in, r, s, 16, 32, fd->name);

    cg_scale_free(c, &s);
    cg_real_free(c, &r);
    cg_inputs_free(c, &in);
}

static void test_order8_1k(void **state)
{
    funnel((pz_ctx *)*state, &DESIGNS[0]);
}

static void test_order12_1k(void **state)
{
    funnel((pz_ctx *)*state, &DESIGNS[1]);
}

static void test_order8_10k(void **state)
{
    funnel((pz_ctx *)*state, &DESIGNS[2]);
}

static void test_order12_10k(void **state)
{
    funnel((pz_ctx *)*state, &DESIGNS[3]);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_order8_1k, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_order12_1k, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_order8_10k, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_order12_10k, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
    };
    return cmocka_run_group_tests(tests, group_setup, NULL);
}
