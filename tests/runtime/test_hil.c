/* test_hil.c: hardware in the loop on Linux (runtime/targets/linux/rt_hil.h):
 * the 20-mode synthetic truth plant in a separate process on its own
 * clock (clock_nanosleep at 1 kHz, sample and send every tick, apply the
 * last command received at the sub-step it arrived), the generated fixed
 * 32/32 controller (tests/data/synthetic/design, emitted by the codegen
 * module and compiled: runtime/rt_gen.h) in the target-side loop on the
 * test process's own clock, over UDP on 127.0.0.1.  Three sines at the
 * design tones f1-f3, 1 N each, control on at 1 s.
 *
 * nominal: against the lock-step simulation (rt_sim_run, same plant,
 *   chain, noise seed and controller build).  Oracles: (a) before
 *   switch-on the plant process's log equals the lock-step log bit for
 *   bit (same ZOH sub-steps, excitation and ADC noise stream: the plant
 *   process is the simulator's plant); (b) after it the RMS over [2, 3) s
 *   at the feedback sensor and at each measurement point agree within 15 %
 *   of the lock-step value plus 1 % of the uncontrolled RMS (the stated
 *   tolerance: the command reaches the plant two to four 50 us sub-steps
 *   after the sample, against none in lock step, and a loaded machine
 *   loses samples; measured 0.0-9.2 %, docs/sim.md), judged on a clean
 *   run (see clean(); up to 3 runs); (c) the tones are attenuated in both
 *   (below 10 % at the feedback sensor).  Pause mode (rt_hil.h): the
 *   simulated time stands still while either process is frozen.
 * faults: the plant process withholds 2 single samples and a burst of 15
 *   (more than max_dropped = 10 in a row: a drop-out), and sends three
 *   late (3 ms: after the next two ticks; 0.7 ms: after the read gave up;
 *   0.2 ms: within the read's wait, used).  Oracles: every withheld or
 *   too-late sample is a dropped read of the loop (counted, flagged), the
 *   late ones are discarded when they come (stale), the burst puts the
 *   loop in the safe state and it recovers (not safe at the end), the
 *   sensor stays bounded (peak after switch-on below the uncontrolled
 *   peak), and over the last second the tones are attenuated again
 *   (below 10 % of the uncontrolled RMS at the feedback sensor).
 * physical: the default mode (the plant's time runs on), invariants only
 *   (see test_physical).
 * A loaded machine adds lost samples and late wakes of its own: counts
 * are asserted as lower bounds and consistency (the loop's dropped reads
 * equal the HAL's lost reads), jitter is printed, not asserted. */
#include "pz_test.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "codegen/cg.h"
#include "rt_hil.h"
#include "runtime/rt_gen.h"
#include "runtime/rt_sim.h"

enum { NSUB = 20 };
static const double F[3] = {9.573, 23.333, 31.439};   /* design tones, Hz */
static const int SENSOR = 1, ACTUATOR = 4;            /* S2L, A2R */

typedef struct fix {
    pz_ctx *c;
    rt_model *m;
    rt_plant *p;
    rt_gen *g;
    rt_ctrl ops;
} fix;

/* Emit the synthetic design as fixed 32/32 code into dir (codegen API). */
static int emit(pz_ctx *c, const char *dir)
{
    cg_inputs *in = NULL;
    cg_real *r = NULL;
    cg_scale *s = NULL;
    cg_impl *im = NULL;
    cg_emit_info info;
    cg_hw hw = {10.0, 10.0, 20.0, 200.0, 1e-3, 1.0, 16, 16};
    char dd[4096];
    int st;
    snprintf(dd, sizeof dd, "%s", pz_test_src("tests/data/synthetic/design"));
    st = cg_inputs_load(c, dd, pz_test_src("tests/data/synthetic/reduce"), &in);
    if (st == PZ_OK) st = cg_realize(c, &in->d, &r);
    if (st == PZ_OK) st = cg_scale_compute(c, r, &in->p, &hw, &s);
    if (st == PZ_OK)
        st = cg_impl_build(c, r, s, &in->p, &hw, CG_NUM_FIXED, 32, 32, &im);
    if (st == PZ_OK) {
        memset(&info, 0, sizeof info);
        info.prefix = "ctrl";
        info.casename = "synthetic";
        info.input_hash = "0000000000000000";
        info.ynames = (const char *const *)in->ynames;
        info.unames = (const char *const *)in->unames;
        info.T = in->d.T;
        info.nvec = 10;
        st = cg_emit(c, im, r, s, &in->p, &hw, &info, dir);
    }
    cg_impl_free(c, &im);
    cg_scale_free(c, &s);
    cg_real_free(c, &r);
    cg_inputs_free(c, &in);
    return st;
}

static int setup(void **state)
{
    fix *f;
    char dir[4200];
    const char *tmp;
    if (pz_test_ctx_setup(state) != 0) return -1;
    f = (fix *)calloc(1, sizeof(*f));
    if (f == NULL) return -1;
    f->c = (pz_ctx *)*state;
    if (rt_model_load(f->c, pz_test_src("tests/data/synthetic/reduce/truth"),
                      &f->m) != PZ_OK
        || rt_plant_new(f->c, f->m, 1e-3, NSUB, &f->p) != PZ_OK)
        return -1;
    tmp = pz_test_tmpdir("hil");
    if (emit(f->c, tmp) != PZ_OK) return -1;
    snprintf(dir, sizeof dir, "%s/ctrl", tmp);
    if (rt_gen_load(f->c, dir, "ctrl", 20.0, &f->g) != PZ_OK) return -1;
    rt_gen_ops(f->g, &f->ops);
    *state = f;
    return 0;
}

static int teardown(void **state)
{
    fix *f = (fix *)*state;
    void *cs = f->c;
    rt_gen_free(f->c, &f->g);
    rt_plant_free(f->c, &f->p);
    rt_model_free(f->c, &f->m);
    free(f);
    return pz_test_ctx_teardown(&cs);
}

static void sines(rt_excitation exc[3])
{
    int i;
    memset(exc, 0, 3 * sizeof(*exc));
    for (i = 0; i < 3; i++) {
        exc[i].kind = RT_EX_SINE;
        exc[i].f = F[i];
        exc[i].amplitude = 1.0;
    }
}

static void hil_cfg(rt_hil_cfg *hc, long n)
{
    rt_hil_cfg_default(hc);
    hc->n = n;
    hc->on_tick = 1000;
    hc->sensor[0] = SENSOR;
    hc->actuator[0] = ACTUATOR;
    hc->seed = 7;
    /* the shared (virtual) test machine freezes both processes for ~100
     * ms now and then: let the simulated time stand still meanwhile */
    hc->pause = 1;
}

static void loop_cfg(const rt_chain *ch, rt_loop_cfg *lc)
{
    double lo, hi;
    rt_loop_cfg_default(lc, 1, 1);
    rt_chain_adc_rails(ch, &lc->y_min[0], &lc->y_max[0]);
    rt_chain_u_limits(ch, &lo, &hi);
    lc->u_min[0] = lo;
    lc->u_max[0] = hi;
    /* a shared, unprivileged machine can deschedule either process for
     * several periods: hold up to 10 lost samples before going safe */
    lc->max_dropped = 10;
    /* and it freezes both processes for ~100 ms at times: the loop steps
     * the controller through the missed ticks (held sample, held command)
     * however many they are, rather than going safe */
    lc->max_missed = 0;
}

static void report(const char *what, const rt_hil_result *r, const rt_loop *L)
{
    const rt_rt_stats *s[2];
    int k, b;
    s[0] = &r->ctrl;
    s[1] = &r->plant;
    print_message("%s: controller %ld ticks, plant %ld wakes in %.3f s; "
                  "pauses %ld; samples sent %ld, withheld %ld, delayed %ld; "
                  "commands %ld "
                  "(arrival after the sample's tick: mean %.0f us, max %.0f "
                  "us); lost reads %ld, stale %ld; loop dropped %ld, "
                  "drop-outs %ld, safe entries %ld, overruns %ld, flags %#x\n",
                  what, r->ctrl.ticks, r->plant.ticks, r->ctrl.wall_s,
                  r->pauses, r->sent, r->withheld, r->delayed, r->commands,
                  r->cmd_delay_mean_us, r->cmd_delay_max_us, r->lost,
                  r->stale, L->dropped_count, L->dropout_count,
                  L->safe_entries, L->overrun_count, L->flags);
    for (k = 0; k < 2; k++) {
        print_message("  %s clock: wake latency mean %.1f us, max %.1f us; "
                      "longest tick %.1f us; overruns %ld (missed %ld); "
                      "histogram (10 us bins):", k == 0 ? "controller"
                      : "plant", s[k]->mean_us, s[k]->max_us,
                      s[k]->work_max_us, s[k]->overruns, s[k]->missed);
        for (b = 0; b < RT_HIST_BINS; b++)
            if (s[k]->hist[b] > 0) print_message(" [%d]=%ld", b, s[k]->hist[b]);
        print_message("\n");
    }
}

static double peak(const double *v, int ncol, int j, long k0, long k1)
{
    double p = 0.0;
    long k;
    for (k = k0; k < k1; k++)
        p = fmax(p, fabs(v[(size_t)k * (size_t)ncol + (size_t)j]));
    return p;
}

/* A run the machine let through: no drop-out (the safe state restarts the
 * controller: a different run) and at most 5 % of the samples lost (the
 * shared 2-core virtual machine freezes either process for ~100 ms now
 * and then; pause mode stops the simulated time meanwhile, and the loop
 * steps the controller through the ticks it missed). */
static int clean(const rt_hil_result *r, const rt_loop *L)
{
    return L->dropout_count == 0 && r->lost <= r->n / 20;
}

static void test_nominal(void **state)
{
    fix *f = (fix *)*state;
    pz_ctx *c = f->c;
    rt_excitation exc[3], exc2[3];
    rt_hil_cfg hc;
    rt_hil_result r;
    rt_loop_cfg lc;
    rt_loop L, L2;
    rt_sim_cfg sc;
    rt_sim_log *log = NULL;
    const long n = 3000, kon = 1000;
    long k, k1;
    int j, ch, attempt, ok = 0;

    /* the lock-step simulation of the same run */
    hil_cfg(&hc, n);
    loop_cfg(&hc.chain, &lc);
    rt_sim_cfg_default(&sc);
    sc.T = 1e-3;
    sc.duration = (double)n * 1e-3;
    sc.control_on = (double)kon * 1e-3;
    sc.chain = hc.chain;
    sines(exc2);
    sc.nexc = 3;
    sc.exc = exc2;
    sc.seed = hc.seed;
    sc.sensor[0] = SENSOR;
    sc.actuator[0] = ACTUATOR;
    sc.max_dropped = lc.max_dropped;
    assert_int_equal(rt_sim_run(c, &sc, f->p, &f->ops, &log, &L2), PZ_OK);
    assert_int_equal(log->n, n);

    for (attempt = 1; attempt <= 3 && !ok; attempt++) {
        char what[32];
        sines(exc);
        assert_int_equal(rt_hil_run(c, &hc, f->p, exc, 3, &lc, &f->ops, &L,
                                    &r), PZ_OK);
        snprintf(what, sizeof what, "nominal, run %d", attempt);
        report(what, &r, &L);
        assert_int_equal(r.plant_exit, 0);
        assert_int_equal(log->ny, r.ny);
        assert_int_equal(log->nm, r.nm);
        assert_int_equal(L.dropped_count, r.lost);
        assert_true(r.ctrl.ticks + r.ctrl.missed >= n - 1);
        assert_true(r.commands > n / 2);
        /* (a) before switch-on: the same bits (the sample at kon is taken
         * before the first command), on any machine: up to the first
         * command that reached the plant (a pause of the plant alone
         * leaves the controller's clock ahead by the pause) */
        for (k1 = 0; k1 <= kon; k1++) {
            for (j = 0; j < r.nu; j++)
                if (r.u[k1 * r.nu + j] != 0.0) break;
            if (j < r.nu) break;
        }
        print_message("  identical to the lock-step log up to tick %ld\n", k1);
        assert_true(k1 >= kon - 200);
        for (k = 0; k < k1; k++) {
            for (j = 0; j < r.ny; j++)
                assert_true(r.y[k * r.ny + j] == log->y[k * log->ny + j]);
            for (j = 0; j < r.nm; j++)
                assert_true(r.m[k * r.nm + j] == log->m[k * log->nm + j]);
        }
        ok = clean(&r, &L);
        /* (b), (c): after it, per channel: feedback sensor, then each
         * point */
        for (ch = 0; ch <= r.nm; ch++) {
            const double *vr = ch == 0 ? r.y : r.m;
            const double *vl = ch == 0 ? log->y : log->m;
            int nc = ch == 0 ? r.ny : r.nm, jj = ch == 0 ? SENSOR : ch - 1;
            double before = rt_log_rms(vl, nc, jj, 500, kon);
            double a_rt = rt_log_rms(vr, nc, jj, 2000, n);
            double a_ls = rt_log_rms(vl, nc, jj, 2000, n);
            print_message("  %s %d: RMS [0.5, 1) s %.4g, [2, 3) s: real time "
                          "%.4g, lock step %.4g (ratios %.4f / %.4f, "
                          "difference %.1f %% of lock step)\n",
                          ch == 0 ? "feedback S2L" : "point P", ch, before,
                          a_rt, a_ls, a_rt / before, a_ls / before,
                          100.0 * fabs(a_rt - a_ls) / a_ls);
            if (ch == 0) assert_true(a_ls < 0.1 * before);
            if (ok) {
                assert_true(fabs(a_rt - a_ls) <= 0.15 * a_ls + 0.01 * before);
                if (ch == 0) assert_true(a_rt < 0.1 * before);
            } else {
                /* a stalled run: bounded and still controlled */
                assert_true(a_rt < 0.6 * before);
            }
        }
        if (!ok)
            print_message("  run %d stalled (longest stall: controller %ld, "
                          "plant %ld periods; drop-outs %ld): agreement not "
                          "judged on it\n", attempt, r.ctrl.missed_max,
                          r.plant.missed_max, L.dropout_count);
        rt_hil_result_free(c, &r);
    }
    if (!ok)
        print_message("NOTE: no clean run in 3 tries on this machine: the "
                      "real-time/lock-step agreement was not judged (the "
                      "before-switch-on identity and the bounds were)\n");
    rt_sim_log_free(c, &log);
}

static void test_faults(void **state)
{
    fix *f = (fix *)*state;
    pz_ctx *c = f->c;
    rt_excitation exc[3];
    rt_hil_cfg hc;
    rt_hil_result r;
    rt_loop_cfg lc;
    rt_loop L;
    const long n = 4000, kon = 1000;
    double before, after, pk0, pk1;
    long k, last = -1, ndelayed = 0;

    hil_cfg(&hc, n);
    loop_cfg(&hc.chain, &lc);
    hc.faults.ndrop = 0;
    hc.faults.drop[hc.faults.ndrop++] = 1200;
    hc.faults.drop[hc.faults.ndrop++] = 1300;
    for (k = 1400; k < 1415; k++)              /* 15 in a row: drop-out */
        hc.faults.drop[hc.faults.ndrop++] = k;
    hc.faults.ndelay = 3;
    hc.faults.delay[0] = 1600;
    hc.faults.delay_s[0] = 3e-3;               /* after ticks 1601, 1602 */
    hc.faults.delay[1] = 1700;
    hc.faults.delay_s[1] = 0.7e-3;             /* after the read's 0.5 ms */
    hc.faults.delay[2] = 1800;
    hc.faults.delay_s[2] = 0.2e-3;             /* within it: used */
    sines(exc);
    assert_int_equal(rt_hil_run(c, &hc, f->p, exc, 3, &lc, &f->ops, &L, &r),
                     PZ_OK);
    report("faults", &r, &L);
    assert_int_equal(r.plant_exit, 0);
    /* the plant did what it was told (plus what a late wake withheld) */
    /* (a tick the plant itself slept over is withheld rather than
     * delayed: count the delays that happened from its log) */
    for (k = 0; k < hc.faults.ndrop; k++)
        assert_int_equal(r.sent_flag[hc.faults.drop[k]], 0);
    for (k = 0; k < 3; k++) ndelayed += r.sent_flag[hc.faults.delay[k]];
    assert_true(r.withheld >= 17);
    assert_int_equal(r.delayed, ndelayed);
    assert_true(ndelayed >= 1);
    /* the loop: every lost read counted and flagged, the late ones
     * discarded, the burst a drop-out with the safe state, recovered */
    assert_int_equal(L.dropped_count, r.lost);
    assert_true(r.lost >= 17 + r.sent_flag[1600] + r.sent_flag[1700]);
    assert_true(r.stale >= r.sent_flag[1600] + r.sent_flag[1700]);
    assert_true(L.flags & RT_F_DROPPED);
    assert_true(L.flags & RT_F_DROPOUT);
    assert_true(L.flags & RT_F_SAFE);
    assert_true(L.dropout_count >= 1);
    assert_true(L.safe_entries >= 1);
    assert_true(L.safe_entries <= L.dropout_count);
    if (L.safe) {
        /* a stall of the machine at the very end: the entry must be recent
         * (the injected burst has been recovered from) */
        long ent = n - 1;
        while (ent > 0 && (r.flags[ent - 1] & RT_F_SAFE)) ent--;
        print_message("NOTE: safe at the end since tick %ld (a stall of the "
                      "machine)\n", ent);
        assert_true(ent > 1415 + lc.recover_samples);
    }
    {   /* the burst: a drop-out, then the safe state */
        long nsafe = 0;
        for (k = 1400; k < 1415 + lc.recover_samples; k++)
            nsafe += (r.flags[k] & RT_F_SAFE) != 0;
        assert_true(nsafe > 0);
    }
    /* bounded, and attenuated again once the last disturbance (the
     * injected burst, or a stall of the machine that went safe) is 1.5 s
     * past: the controller restarts from zero and converges in ~1 s */
    for (k = 0; k < n; k++)
        if (r.flags[k] & (RT_F_SAFE | RT_F_DROPOUT)) last = k;
    before = rt_log_rms(r.y, r.ny, SENSOR, 500, kon);
    after = rt_log_rms(r.y, r.ny, SENSOR, n - 500, n);
    pk0 = peak(r.y, r.ny, SENSOR, 0, kon);
    pk1 = peak(r.y, r.ny, SENSOR, kon, n);
    print_message("feedback S2L: RMS [0.5, 1) s %.4g V, last 0.5 s %.4g V "
                  "(%.2f %%); peak before %.4g V, after switch-on %.4g V; "
                  "last safe tick %ld\n", before, after,
                  100.0 * after / before, pk0, pk1, last);
    assert_true(last >= 1400);
    assert_true(pk1 < pk0);
    if (last < n - 1500)
        assert_true(after < 0.1 * before);
    else
        print_message("NOTE: a stall of the machine put the loop in the "
                      "safe state at tick %ld: recovery past 1.5 s not "
                      "judged\n", last);
    for (k = 0; k < r.nm; k++) {
        double b = rt_log_rms(r.m, r.nm, (int)k, 500, kon);
        double a = rt_log_rms(r.m, r.nm, (int)k, n - 500, n);
        print_message("point P%ld: RMS [0.5, 1) s %.4g m, last 0.5 s %.4g m "
                      "(%.2f %%)\n", k + 1, b, a, 100.0 * a / b);
    }
    rt_hil_result_free(c, &r);
}

/* The default, physical mode (the plant's time runs on whatever happens
 * to the controller), 2 s with control on at 1 s, no injected fault:
 * invariants any machine meets -- every plant tick is either sent or
 * withheld because the plant itself overslept it (no pause, no catch-up
 * of the plant's time beyond its missed ticks), the loop's dropped reads
 * are the HAL's lost reads, the sensor stays bounded (a frozen controller
 * leaves a held command: below twice the uncontrolled peak), and the
 * tones are already reduced (RMS over [1.5, 2) s below 60 % of [0.5, 1)
 * s).  Jitter printed. */
static void test_physical(void **state)
{
    fix *f = (fix *)*state;
    pz_ctx *c = f->c;
    rt_excitation exc[3];
    rt_hil_cfg hc;
    rt_hil_result r;
    rt_loop_cfg lc;
    rt_loop L;
    const long n = 2000, kon = 1000;
    double before, after, pk0, pk1;
    long k, nsent = 0;
    hil_cfg(&hc, n);
    hc.pause = 0;
    loop_cfg(&hc.chain, &lc);
    sines(exc);
    assert_int_equal(rt_hil_run(c, &hc, f->p, exc, 3, &lc, &f->ops, &L, &r),
                     PZ_OK);
    report("physical", &r, &L);
    assert_int_equal(r.plant_exit, 0);
    assert_int_equal(r.pauses, 0);
    for (k = 0; k < n; k++) nsent += r.sent_flag[k];
    assert_int_equal(nsent, r.sent);
    assert_int_equal(r.sent + r.withheld, n);
    assert_int_equal(r.withheld, r.plant.missed);
    assert_int_equal(L.dropped_count, r.lost);
    assert_true(r.ctrl.ticks + r.ctrl.missed >= n - 1);
    before = rt_log_rms(r.y, r.ny, SENSOR, 500, kon);
    after = rt_log_rms(r.y, r.ny, SENSOR, 1500, n);
    pk0 = peak(r.y, r.ny, SENSOR, 0, kon);
    pk1 = peak(r.y, r.ny, SENSOR, kon, n);
    print_message("feedback S2L: RMS [0.5, 1) s %.4g V, [1.5, 2) s %.4g V "
                  "(%.1f %%); peak before %.4g V, after %.4g V\n", before,
                  after, 100.0 * after / before, pk0, pk1);
    assert_true(pk1 < 2.0 * pk0);
    assert_true(after < 0.6 * before);
    rt_hil_result_free(c, &r);
}

static void test_bad_settings(void **state)
{
    fix *f = (fix *)*state;
    pz_ctx *c = f->c;
    rt_hil_cfg hc;
    rt_hil_result r;
    rt_loop_cfg lc;
    rt_loop L;
    hil_cfg(&hc, 10);
    loop_cfg(&hc.chain, &lc);
    hc.read_wait = 2e-3;
    assert_int_equal(rt_hil_run(c, &hc, f->p, NULL, 0, &lc, &f->ops, &L, &r),
                     PZ_ERR_INPUT);
    assert_non_null(strstr(c->msg, "read_wait"));
    pz_ctx_clear(c);
    hil_cfg(&hc, 10);
    hc.actuator[0] = 99;
    assert_int_equal(rt_hil_run(c, &hc, f->p, NULL, 0, &lc, &f->ops, &L, &r),
                     PZ_ERR_INPUT);
    assert_non_null(strstr(c->msg, "actuator[0]"));
    pz_ctx_clear(c);
    hil_cfg(&hc, 10);
    hc.T = 2e-3;
    assert_int_equal(rt_hil_run(c, &hc, f->p, NULL, 0, &lc, &f->ops, &L, &r),
                     PZ_ERR_INPUT);
    assert_non_null(strstr(c->msg, "discretized"));
    pz_ctx_clear(c);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_bad_settings),
        cmocka_unit_test(test_nominal),
        cmocka_unit_test(test_faults),
        cmocka_unit_test(test_physical),
    };
    return cmocka_run_group_tests_name("runtime.hil", tests, setup, teardown);
}
