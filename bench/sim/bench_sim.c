/* bench_sim.c: how fast is a long closed-loop simulation?
 *
 * A simulated minute at 1 kHz (60000 control periods) of the order-12
 * synthetic controller (tests/data/synthetic/design: estimator 6 +
 * internal model 6), emitted by the codegen module in each arithmetic and
 * run as generated code (compiled with cc, loaded: runtime/rt_gen.h), in
 * the target-side loop against the 20-mode truth model with static
 * correction (40 states, 6 actuators, 6 sensors, 3 measurement points),
 * with the default signal chain (16-bit DAC and ADC, 1 mV noise) and a
 * sine at f1.  Wall time is the best of 5 runs (CLOCK_MONOTONIC), with the
 * per-tick log on (as the sim stage runs it).
 *
 * usage: bench_sim [SOURCE_DIR]   (default: the source tree it was built in)
 * Prints one line per arithmetic; exit 1 on a failure.
 *
 *        bench_sim --rt SECONDS [SOURCE_DIR]
 * runs the Linux real-time harness instead (runtime/targets/linux: the
 * fixed 32/32 build paced by clock_nanosleep at 1 kHz, the plant in a
 * separate process) and prints the wake-latency histogram, overruns and
 * lost samples.  With PZ_RT_PRIO=N in the environment the process first
 * asks for SCHED_FIFO priority N and locked memory (rt_linux_realtime).
 *
 *        bench_sim --hil SECONDS [SOURCE_DIR]
 * runs hardware in the loop (rt_hil.h: the plant process on its own clock
 * over UDP on 127.0.0.1, three sines f1-f3 at 1 N, the fixed 32/32 build
 * with 20 sub-steps per period, control on at 1 s) and prints both
 * clocks' histograms, the sample and command counts and the feedback RMS
 * before and over the last second.  PZ_HIL_PAUSE=1: pause mode.
 */
#define _GNU_SOURCE
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "codegen/cg.h"
#include "core/ctx.h"
#include "core/stage.h"
#include "runtime/rt_gen.h"
#include "runtime/rt_plant.h"
#include "runtime/rt_sim.h"
#include "rt_hil.h"
#include "rt_linux.h"

#ifndef PZ_SOURCE_DIR_DEFAULT
#define PZ_SOURCE_DIR_DEFAULT "."
#endif

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int emit(pz_ctx *c, const char *src, int numeric, int cb, int sb,
                const char *dir)
{
    char dd[4096], rd[4096];
    cg_inputs *in = NULL;
    cg_real *r = NULL;
    cg_scale *s = NULL;
    cg_impl *im = NULL;
    cg_emit_info info;
    cg_hw hw = {10.0, 10.0, 20.0, 200.0, 1e-3, 1.0, 16, 16};
    int st;
    snprintf(dd, sizeof dd, "%s/tests/data/synthetic/design", src);
    snprintf(rd, sizeof rd, "%s/tests/data/synthetic/reduce", src);
    st = cg_inputs_load(c, dd, rd, &in);
    if (st == PZ_OK) st = cg_realize(c, &in->d, &r);
    if (st == PZ_OK) st = cg_scale_compute(c, r, &in->p, &hw, &s);
    if (st == PZ_OK)
        st = cg_impl_build(c, r, s, &in->p, &hw, numeric, cb, sb, &im);
    if (st == PZ_OK) {
        memset(&info, 0, sizeof info);
        info.prefix = "ctrl";
        info.casename = "synthetic";
        info.input_hash = "0000000000000000";
        info.ynames = (const char *const *)in->ynames;
        info.unames = (const char *const *)in->unames;
        info.T = in->d.T;
        info.nvec = 100;
        st = cg_emit(c, im, r, s, &in->p, &hw, &info, dir);
    }
    cg_impl_free(c, &im);
    cg_scale_free(c, &s);
    cg_real_free(c, &r);
    cg_inputs_free(c, &in);
    return st;
}

static int run_rt(const char *src, double seconds)
{
    char truth[4096], tmpl[] = "/tmp/bench-rt-XXXXXX", dir[4200];
    pz_ctx c;
    rt_model *m = NULL;
    rt_plant *p = NULL;
    rt_gen *g = NULL;
    rt_plant_proc *pp = NULL;
    rt_excitation exc;
    rt_chain ch;
    rt_loop_cfg lc;
    rt_loop L;
    rt_hal hal;
    rt_ctrl ops;
    rt_rt_stats st;
    int sensor = 1, actuator = 4, b;
    double lo, hi;
    long n = (long)(seconds * 1000.0);
    pz_ctx_init(&c);
    snprintf(truth, sizeof truth, "%s/tests/data/synthetic/reduce/truth", src);
    if (rt_model_load(&c, truth, &m) != PZ_OK
        || rt_plant_new(&c, m, 1e-3, 1, &p) != PZ_OK || mkdtemp(tmpl) == NULL
        || emit(&c, src, CG_NUM_FIXED, 32, 32, tmpl) != PZ_OK) {
        fprintf(stderr, "bench_sim: %s\n", c.msg);
        return 1;
    }
    snprintf(dir, sizeof dir, "%s/ctrl", tmpl);
    if (rt_gen_load(&c, dir, "ctrl", 20.0, &g) != PZ_OK) {
        fprintf(stderr, "bench_sim: %s\n", c.msg);
        return 1;
    }
    rt_gen_ops(g, &ops);
    rt_plant_reset(p);
    rt_chain_default(&ch);
    memset(&exc, 0, sizeof exc);
    exc.kind = RT_EX_SINE;
    exc.f = 9.573;
    exc.amplitude = 1.0;
    rt_excitation_prepare(&c, &exc, 0, p->h);
    if (rt_plant_proc_start(&c, p, &ch, &exc, 1, 1, NULL, 1, &sensor, 1,
                            &actuator, &pp) != PZ_OK) {
        fprintf(stderr, "bench_sim: %s\n", c.msg);
        return 1;
    }
    rt_plant_proc_hal(pp, &hal);
    if (getenv("PZ_RT_PRIO") != NULL) {     /* opt-in: SCHED_FIFO */
        char why[256];
        int rc = rt_linux_realtime(atoi(getenv("PZ_RT_PRIO")), why, sizeof why);
        printf("real-time scheduling: %s%s\n", rc == 0 ? "" : "not set: ", why);
    }
    rt_loop_cfg_default(&lc, 1, 1);
    lc.step_missed = 0;                     /* the lock-step plant waits */
    rt_chain_adc_rails(&ch, &lc.y_min[0], &lc.y_max[0]);
    rt_chain_u_limits(&ch, &lo, &hi);
    lc.u_min[0] = lo;
    lc.u_max[0] = hi;
    if (rt_loop_init(&L, &lc, &hal, &ops) != 0
        || rt_linux_run(&L, 1e-3, n, n / 5, &st) != 0) {
        fprintf(stderr, "bench_sim: the harness failed\n");
        return 1;
    }
    printf("bench_sim --rt: %ld ticks at 1 kHz in %.3f s (fixed 32/32 "
           "generated code, plant in a separate process)\n", st.ticks,
           st.wall_s);
    printf("  wake latency: mean %.1f us, max %.1f us; longest tick %.1f us\n",
           st.mean_us, st.max_us, st.work_max_us);
    printf("  overruns %ld (deadlines missed %ld); lost replies %ld, late "
           "replies discarded %ld; safe entries %ld; flags %#x\n",
           st.overruns, st.missed, pp->timeouts, pp->stale, L.safe_entries,
           L.flags);
    printf("  latency histogram (bin: count), %g us bins:\n", st.bin_us);
    for (b = 0; b < RT_HIST_BINS; b++)
        if (st.hist[b] > 0)
            printf("    %s%4.0f us: %ld\n", b == RT_HIST_BINS - 1 ? ">=" : "  ",
                   b * st.bin_us, st.hist[b]);
    rt_plant_proc_stop(&c, &pp);
    rt_gen_free(&c, &g);
    pz_rmtree(&c, tmpl);
    rt_plant_free(&c, &p);
    rt_model_free(&c, &m);
    return 0;
}

static void print_hist(const char *who, const rt_rt_stats *st)
{
    int b;
    printf("  %s clock: %ld ticks, wake latency mean %.1f us, max %.1f us; "
           "longest tick %.1f us; overruns %ld (deadlines missed %ld, at "
           "most %ld in one)\n", who, st->ticks, st->mean_us, st->max_us,
           st->work_max_us, st->overruns, st->missed, st->missed_max);
    for (b = 0; b < RT_HIST_BINS; b++)
        if (st->hist[b] > 0)
            printf("    %s%4.0f us: %ld\n", b == RT_HIST_BINS - 1 ? ">=" : "  ",
                   b * st->bin_us, st->hist[b]);
}

static int run_hil(const char *src, double seconds)
{
    static const double F[3] = {9.573, 23.333, 31.439};
    char truth[4096], tmpl[] = "/tmp/bench-hil-XXXXXX", dir[4200];
    pz_ctx c;
    rt_model *m = NULL;
    rt_plant *p = NULL;
    rt_gen *g = NULL;
    rt_excitation exc[3];
    rt_hil_cfg hc;
    rt_hil_result r;
    rt_loop_cfg lc;
    rt_loop L;
    rt_ctrl ops;
    double lo, hi;
    long n = (long)(seconds * 1000.0);
    int i;
    pz_ctx_init(&c);
    if (n < 2000) n = 2000;
    snprintf(truth, sizeof truth, "%s/tests/data/synthetic/reduce/truth", src);
    if (rt_model_load(&c, truth, &m) != PZ_OK
        || rt_plant_new(&c, m, 1e-3, 20, &p) != PZ_OK || mkdtemp(tmpl) == NULL
        || emit(&c, src, CG_NUM_FIXED, 32, 32, tmpl) != PZ_OK) {
        fprintf(stderr, "bench_sim: %s\n", c.msg);
        return 1;
    }
    snprintf(dir, sizeof dir, "%s/ctrl", tmpl);
    if (rt_gen_load(&c, dir, "ctrl", 20.0, &g) != PZ_OK) {
        fprintf(stderr, "bench_sim: %s\n", c.msg);
        return 1;
    }
    rt_gen_ops(g, &ops);
    memset(exc, 0, sizeof exc);
    for (i = 0; i < 3; i++) {
        exc[i].kind = RT_EX_SINE;
        exc[i].f = F[i];
        exc[i].amplitude = 1.0;
    }
    rt_hil_cfg_default(&hc);
    hc.n = n;
    hc.on_tick = 1000;
    hc.sensor[0] = 1;                       /* S2L */
    hc.actuator[0] = 4;                     /* A2R */
    hc.pause = getenv("PZ_HIL_PAUSE") != NULL && atoi(getenv("PZ_HIL_PAUSE"));
    rt_loop_cfg_default(&lc, 1, 1);
    rt_chain_adc_rails(&hc.chain, &lc.y_min[0], &lc.y_max[0]);
    rt_chain_u_limits(&hc.chain, &lo, &hi);
    lc.u_min[0] = lo;
    lc.u_max[0] = hi;
    lc.max_dropped = 10;
    lc.max_missed = 0;
    if (rt_hil_run(&c, &hc, p, exc, 3, &lc, &ops, &L, &r) != PZ_OK) {
        fprintf(stderr, "bench_sim: %s\n", c.msg);
        return 1;
    }
    printf("bench_sim --hil: %ld plant ticks at 1 kHz in %.3f s (%s mode; "
           "fixed 32/32 generated code; plant process on its own clock, UDP "
           "127.0.0.1)\n", n, r.ctrl.wall_s, hc.pause ? "pause" : "physical");
    print_hist("controller", &r.ctrl);
    print_hist("plant", &r.plant);
    printf("  samples sent %ld, withheld %ld (plant overslept); commands %ld, "
           "arrival after the sample's tick mean %.0f us, max %.0f us; "
           "pauses %ld\n", r.sent, r.withheld, r.commands,
           r.cmd_delay_mean_us, r.cmd_delay_max_us, r.pauses);
    printf("  loop: lost reads %ld, stale samples %ld, drop-outs %ld, safe "
           "entries %ld, overruns %ld, flags %#x\n", r.lost, r.stale,
           L.dropout_count, L.safe_entries, L.overrun_count, L.flags);
    printf("  feedback S2L RMS: [0.5, 1) s %.4g V, last second %.4g V "
           "(%.2f %%)\n", rt_log_rms(r.y, r.ny, 1, 500, 1000),
           rt_log_rms(r.y, r.ny, 1, n - 1000, n),
           100.0 * rt_log_rms(r.y, r.ny, 1, n - 1000, n)
           / rt_log_rms(r.y, r.ny, 1, 500, 1000));
    rt_hil_result_free(&c, &r);
    rt_gen_free(&c, &g);
    pz_rmtree(&c, tmpl);
    rt_plant_free(&c, &p);
    rt_model_free(&c, &m);
    return 0;
}

int main(int argc, char **argv)
{
    static const struct { int numeric, cb, sb; const char *name; } V[] = {
        {CG_NUM_DOUBLE, 0, 0, "double"},
        {CG_NUM_FLOAT, 0, 0, "float"},
        {CG_NUM_FIXED, 32, 32, "fixed 32/32"},
        {CG_NUM_FIXED, 16, 32, "fixed 16/32"}};
    const char *src = argc > 1 ? argv[1] : PZ_SOURCE_DIR_DEFAULT;
    char truth[4096], tmpl[] = "/tmp/bench-sim-XXXXXX", dir[4200];
    pz_ctx c;
    rt_model *m = NULL;
    rt_plant *p = NULL;
    int k, rep, fail = 0;
    if (argc > 2 && strcmp(argv[1], "--hil") == 0)
        return run_hil(argc > 3 ? argv[3] : PZ_SOURCE_DIR_DEFAULT,
                       atof(argv[2]));
    if (argc > 2 && strcmp(argv[1], "--rt") == 0)
        return run_rt(argc > 3 ? argv[3] : PZ_SOURCE_DIR_DEFAULT,
                      atof(argv[2]));
    pz_ctx_init(&c);
    snprintf(truth, sizeof truth, "%s/tests/data/synthetic/reduce/truth", src);
    if (rt_model_load(&c, truth, &m) != PZ_OK
        || rt_plant_new(&c, m, 1e-3, 1, &p) != PZ_OK || mkdtemp(tmpl) == NULL) {
        fprintf(stderr, "bench_sim: %s\n", c.msg);
        return 1;
    }
    printf("bench_sim: 60 s at 1 kHz, %d-state truth plant (%d modes), "
           "order-12 generated controller, log on; best of 5\n", m->nx,
           m->nx / 2);
    for (k = 0; k < 4; k++) {
        rt_gen *g = NULL;
        rt_ctrl ops;
        rt_sim_cfg cfg;
        rt_excitation exc;
        rt_sim_log *log = NULL;
        double best = 1e30;
        snprintf(dir, sizeof dir, "%s/v%d", tmpl, k);
        if (pz_mkdirs(&c, dir) != PZ_OK
            || emit(&c, src, V[k].numeric, V[k].cb, V[k].sb, dir) != PZ_OK) {
            fprintf(stderr, "bench_sim: %s: %s\n", V[k].name, c.msg);
            fail = 1;
            break;
        }
        strncat(dir, "/ctrl", sizeof dir - strlen(dir) - 1);
        if (rt_gen_load(&c, dir, "ctrl", 20.0, &g) != PZ_OK) {
            fprintf(stderr, "bench_sim: %s: %s\n", V[k].name, c.msg);
            fail = 1;
            break;
        }
        rt_gen_ops(g, &ops);
        rt_sim_cfg_default(&cfg);
        memset(&exc, 0, sizeof exc);
        exc.kind = RT_EX_SINE;
        exc.f = 9.573;
        exc.amplitude = 1.0;
        cfg.exc = &exc;
        cfg.nexc = 1;
        cfg.sensor[0] = 1;                      /* S2L */
        cfg.actuator[0] = 4;                    /* A2R */
        cfg.duration = 60.0;
        cfg.control_on = 5.0;
        for (rep = 0; rep < 5; rep++) {
            double t0 = now(), t;
            if (rt_sim_run(&c, &cfg, p, &ops, &log, NULL) != PZ_OK) {
                fprintf(stderr, "bench_sim: %s\n", c.msg);
                fail = 1;
                break;
            }
            t = now() - t0;
            if (t < best) best = t;
            rt_sim_log_free(&c, &log);
        }
        printf("  %-12s %.3f s per simulated minute (%.2f us per period)\n",
               V[k].name, best, best / 60000.0 * 1e6);
        rt_gen_free(&c, &g);
    }
    pz_rmtree(&c, tmpl);
    rt_plant_free(&c, &p);
    rt_model_free(&c, &m);
    return fail;
}
