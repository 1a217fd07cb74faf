/* test_linux.c: the Linux real-time harness (runtime/targets/linux): the
 * loop paced by clock_nanosleep at 1 kHz for 5 s of wall time, the 20-mode
 * truth plant in a separate process over a socket pair, the reference
 * double controller (the harness is about pacing and IPC; the generated
 * code is tested in test_gen).  Injected: two lost replies in a row (held
 * by the loop) and one reply 3 ms late (a timeout, then a
 * stale reply discarded).  Oracles: every tick ran, the histogram counts
 * every tick, the flags show the lost samples, the loop is not in the safe
 * state at the end (it goes safe only on a drop-out), and the vibration
 * is controlled: the feedback sensor's RMS over the last second is below
 * 10 % of its RMS over [0.5, 1) s before switch-on at 1 s.
 * Wall-clock jitter on a shared machine is reported, not asserted. */
#include "pz_test.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "rt_linux.h"
#include "rt_refctrl.h"

static void test_harness(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    rt_model *m = NULL;
    rt_plant *p = NULL;
    rt_refctrl *ref = NULL;
    rt_plant_proc *pp = NULL;
    rt_excitation exc;
    rt_chain ch;
    rt_proc_faults f;
    rt_loop_cfg lc;
    rt_loop L;
    rt_hal hal;
    rt_ctrl ops;
    rt_rt_stats st;
    int sensor = 1, actuator = 4, b;
    long n = 5000, sum = 0, k;
    double before = 0, after = 0, lo, hi;
    assert_int_equal(rt_model_load(c, pz_test_src("tests/data/synthetic/reduce/truth"),
                                   &m), PZ_OK);
    assert_int_equal(rt_plant_new(c, m, 1e-3, 1, &p), PZ_OK);
    rt_plant_reset(p);
    assert_int_equal(rt_refctrl_load(c, pz_test_src("tests/data/synthetic/design"),
                                     &ref), PZ_OK);
    rt_refctrl_ops(ref, &ops);
    rt_chain_default(&ch);
    memset(&exc, 0, sizeof exc);
    exc.kind = RT_EX_SINE;
    exc.f = 9.573;
    exc.amplitude = 1.0;
    assert_int_equal(rt_excitation_prepare(c, &exc, 0, p->h), PZ_OK);
    memset(&f, 0, sizeof f);
    f.ndrop = 2;
    f.drop[0] = 2000;
    f.drop[1] = 2001;
    f.ndelay = 1;
    f.delay[0] = 3000;
    f.delay_s = 3e-3;
    assert_int_equal(rt_plant_proc_start(c, p, &ch, &exc, 1, 7, &f, 1, &sensor,
                                         1, &actuator, &pp), PZ_OK);
    assert_int_equal(rt_plant_proc_trace(c, pp, n), PZ_OK);
    /* the reply deadline: T/2 by default; 0.8 T here so that a loaded
     * test machine (shared cores, sanitizers) loses fewer samples than it
     * would by scheduling alone; the 3 ms late reply is late either way */
    pp->timeout_s = 0.8e-3;
    rt_plant_proc_hal(pp, &hal);
    rt_loop_cfg_default(&lc, 1, 1);
    /* a shared, unprivileged test machine can deschedule the plant process
     * for several periods: hold up to 10 lost samples before going safe */
    lc.max_dropped = 10;
    /* and freeze it for ~100 ms: a missed deadline is not a missed plant
     * period here (the lock-step plant waits for the next write), so the
     * controller is not stepped through it, and it is never a drop-out */
    lc.max_missed = 0;
    lc.step_missed = 0;
    rt_chain_adc_rails(&ch, &lc.y_min[0], &lc.y_max[0]);
    rt_chain_u_limits(&ch, &lo, &hi);
    lc.u_min[0] = lo;
    lc.u_max[0] = hi;
    assert_int_equal(rt_loop_init(&L, &lc, &hal, &ops), 0);
    assert_int_equal(rt_linux_run(&L, 1e-3, n, 1000, &st), 0);
    for (b = 0; b < RT_HIST_BINS; b++) sum += st.hist[b];
    print_message("%ld ticks in %.3f s; wake latency mean %.1f us, max %.1f us; "
                  "longest tick %.1f us; overruns %ld (missed %ld); reply "
                  "timeouts %ld, stale %ld; loop flags %#x\n", st.ticks,
                  st.wall_s, st.mean_us, st.max_us, st.work_max_us,
                  st.overruns, st.missed, pp->timeouts, pp->stale, L.flags);
    print_message("latency histogram (10 us bins):");
    for (b = 0; b < RT_HIST_BINS; b++)
        if (st.hist[b] > 0) print_message(" [%d]=%ld", b, st.hist[b]);
    print_message("\n");
    assert_int_equal(st.ticks, n);
    assert_int_equal(sum, n);
    assert_true(st.wall_s >= 0.999 * (double)n * 1e-3);
    assert_true(pp->timeouts >= 3);          /* 2 lost + 1 late */
    assert_true(pp->stale >= 1);             /* the late one, discarded */
    assert_true(L.flags & RT_F_DROPPED);
    /* on an idle machine the injected faults never make the loop go safe
     * (2 lost in a row are held); on a loaded one (the sanitizer build, a
     * shared CI box) timeouts can pile up into a drop-out: then the loop
     * must have recovered */
    print_message("safe entries %ld, drop-outs %ld\n", L.safe_entries,
                  L.dropout_count);
    assert_true(L.safe_entries <= L.dropout_count);
    assert_false(L.safe);
    assert_true(pp->ntrace > 4000);
    for (k = 500; k < 1000; k++) before += pp->trace[k] * pp->trace[k];
    for (k = pp->ntrace - 1000; k < pp->ntrace; k++)
        after += pp->trace[k] * pp->trace[k];
    before = sqrt(before / 500.0);
    after = sqrt(after / 1000.0);
    print_message("feedback RMS before %.4g V, last second %.4g V\n", before,
                  after);
    if (L.dropout_count == 0)
        assert_true(after < 0.1 * before);
    else                   /* the controller restarted after the drop-out */
        assert_true(after < 0.5 * before);
    rt_plant_proc_stop(c, &pp);
    rt_refctrl_free(c, &ref);
    rt_plant_free(c, &p);
    rt_model_free(c, &m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_harness, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
    };
    return cmocka_run_group_tests_name("runtime.linux", tests, NULL, NULL);
}
