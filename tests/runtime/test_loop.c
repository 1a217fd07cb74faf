/* test_loop.c: the target-side loop (runtime/rt_loop.h) with a scripted
 * HAL and a probe controller: the order of a tick, saturation seen by the
 * update, and every fault: NaN, out of range, stuck, dropped samples and a
 * drop-out, overrun, a non-finite controller output -- each one bounded
 * (u = 0 or clipped), flagged, and recovered from.
 *
 * The probe controller: u = K y + s, s <- s + 1 per update (so a frozen
 * state shows as s not moving), counts resets and records the u_applied it
 * is given.
 */
#include "pz_test.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "runtime/rt_loop.h"

typedef struct probe {
    double K, s;
    long resets, updates;
    double y_seen, u_app_seen;
} probe;

static void probe_reset(void *v)
{
    probe *p = (probe *)v;
    p->s = 0.0;
    p->resets++;
}
static void probe_output(void *v, const double *y, double *u)
{
    probe *p = (probe *)v;
    u[0] = p->K * y[0] + p->s;
}
static void probe_update(void *v, const double *y, const double *ua)
{
    probe *p = (probe *)v;
    p->y_seen = y[0];
    p->u_app_seen = ua[0];
    p->s += 1.0;
    p->updates++;
}

typedef struct script {
    double y;          /* next sample */
    int drop;          /* next read fails */
    long missed;       /* next wait reports this many missed ticks */
    double written;    /* last u written */
    double applied_scale;
} script;

static int sc_read(void *v, double *y)
{
    script *s = (script *)v;
    if (s->drop) return 1;
    y[0] = s->y;
    return 0;
}
static int sc_write(void *v, const double *u, double *ua)
{
    script *s = (script *)v;
    s->written = u[0];
    ua[0] = s->applied_scale * u[0];
    return 0;
}
static long sc_wait(void *v)
{
    script *s = (script *)v;
    long m = s->missed;
    s->missed = 0;
    return m;
}

typedef struct fixture {
    rt_loop L;
    probe pr;
    script sc;
    long k;            /* tick counter for a varying sample */
} fixture;

static void fx_init(fixture *f, double K)
{
    rt_loop_cfg cfg;
    rt_hal hal;
    rt_ctrl ctrl;
    memset(f, 0, sizeof *f);
    f->pr.K = K;
    f->sc.applied_scale = 1.0;
    rt_loop_cfg_default(&cfg, 1, 1);
    cfg.stuck_samples = 20;
    cfg.max_dropped = 2;
    cfg.recover_samples = 5;
    hal.user = &f->sc;
    hal.read = sc_read;
    hal.write = sc_write;
    hal.wait = sc_wait;
    ctrl.s = &f->pr;
    ctrl.ny = 1;
    ctrl.nu = 1;
    ctrl.reset = probe_reset;
    ctrl.output = probe_output;
    ctrl.update = probe_update;
    ctrl.status = NULL;
    ctrl.reset_mask = 0;
    assert_int_equal(rt_loop_init(&f->L, &cfg, &hal, &ctrl), 0);
}

/* a tick with a fresh, varying, valid sample */
static uint32_t fx_tick(fixture *f)
{
    uint32_t a;
    f->sc.y = 0.01 * sin(0.1 * (double)f->k++);
    a = rt_loop_tick(&f->L);
    rt_loop_waited(&f->L, f->L.hal.wait(f->L.hal.user));
    return a | (f->L.active & RT_F_OVERRUN);
}

static void assert_bounded(const fixture *f)
{
    assert_true(f->sc.written >= f->L.cfg.u_min[0]);
    assert_true(f->sc.written <= f->L.cfg.u_max[0]);
}

static void test_off_then_on(void **state)
{
    fixture f;
    (void)state;
    fx_init(&f, 100.0);
    assert_int_equal(fx_tick(&f), 0);
    assert_true(f.sc.written == 0.0);          /* control off: u = 0 */
    assert_int_equal(f.pr.updates, 0);
    rt_loop_enable(&f.L, 1);
    assert_int_equal(f.pr.resets, 2);          /* init and switch-on */
    f.sc.applied_scale = 0.5;                  /* the DAC applies half */
    assert_int_equal(fx_tick(&f), 0);
    /* u = K y + s (s = 0), and the update is told the applied value */
    assert_close(f.sc.written, 100.0 * f.L.y[0], 1e-15, 0);
    assert_close(f.pr.u_app_seen, 0.5 * f.sc.written, 1e-15, 0);
    assert_int_equal(f.pr.updates, 1);
}

static void test_saturation(void **state)
{
    fixture f;
    int k;
    (void)state;
    fx_init(&f, 1e6);                      /* u = 1e6 y: saturates */
    rt_loop_enable(&f.L, 1);
    for (k = 0; k < 3000; k++) {           /* 3 s at 1 kHz */
        fx_tick(&f);
        assert_bounded(&f);
        if (fabs(1e6 * f.L.y[0] + f.pr.s - 1.0) > 200.0)
            assert_true(f.L.active & RT_F_SAT);
        assert_true(f.pr.u_app_seen == f.sc.written);   /* clipped value */
    }
    assert_true(f.L.flags & RT_F_SAT);
    assert_true(f.L.sat_count > 1000);
    assert_false(f.L.flags & RT_F_SAFE);   /* saturation is not a fault */
    f.pr.K = 1.0;
    f.pr.s = 0.0;                          /* back inside the limits */
    assert_false(fx_tick(&f) & RT_F_SAT);
}

/* Drive fault bits for n ticks with sample v, then good samples until the
 * loop recovers; check u = 0 and the state frozen while safe. */
static void run_fault(fixture *f, double v, int n, uint32_t bit)
{
    long upd, k;
    double s_frozen;
    rt_loop_enable(&f->L, 1);
    for (k = 0; k < 10; k++) fx_tick(f);
    upd = f->pr.updates;
    s_frozen = f->pr.s;
    for (k = 0; k < n; k++) {
        uint32_t a;
        f->sc.y = v;
        a = rt_loop_tick(&f->L);
        if (bit == RT_F_STUCK && k < f->L.cfg.stuck_samples - 2) continue;
        if (bit == RT_F_STUCK && !(a & RT_F_STUCK)) continue;
        assert_true(a & bit);
        assert_true(a & RT_F_SAFE);
        assert_true(f->sc.written == 0.0);       /* safe state: u = 0 */
    }
    assert_true(f->L.safe);
    assert_true(f->pr.updates - upd < f->L.cfg.stuck_samples);
    if (bit != RT_F_STUCK) {
        assert_int_equal(f->pr.updates, upd);    /* frozen */
        assert_true(f->pr.s == s_frozen);
    }
    /* recovery: recover_samples good ticks, then a reset and control again */
    for (k = 0; k < f->L.cfg.recover_samples; k++) {
        assert_true(f->L.safe);
        fx_tick(f);
    }
    assert_false(f->L.safe);
    assert_true(f->pr.resets >= 3);              /* init, on, recovery */
    fx_tick(f);
    assert_false(f->L.active & (RT_F_SAFE | bit));
    assert_true(f->L.flags & bit);               /* sticky */
    assert_true(f->L.flags & RT_F_SAFE);
    assert_int_equal(f->L.safe_entries, 1);
    /* u = K y + s, with s before this tick's update */
    assert_close(f->sc.written, f->pr.K * f->L.y[0] + f->pr.s - 1.0, 1e-15,
                 1e-15);
}

static void test_nan(void **state)
{
    fixture f;
    (void)state;
    fx_init(&f, 10.0);
    run_fault(&f, NAN, 50, RT_F_NAN);
    assert_int_equal(f.L.nan_count, 50);
}

static void test_out_of_range(void **state)
{
    fixture f;
    (void)state;
    fx_init(&f, 10.0);
    run_fault(&f, 10.0, 30, RT_F_RANGE);         /* at the +10 V rail */
    fx_init(&f, 10.0);
    run_fault(&f, -25.0, 30, RT_F_RANGE);
    assert_int_equal(f.L.range_count, 30);
}

static void test_stuck(void **state)
{
    fixture f;
    (void)state;
    fx_init(&f, 10.0);
    run_fault(&f, 0.123, 100, RT_F_STUCK);
    /* 20 identical samples make it stuck: 100 - 19 stuck ticks */
    assert_int_equal(f.L.stuck_count, 100 - 19);
}

static void test_dropped(void **state)
{
    fixture f;
    double held;
    int k;
    (void)state;
    fx_init(&f, 10.0);
    rt_loop_enable(&f.L, 1);
    for (k = 0; k < 10; k++) fx_tick(&f);
    held = f.L.y[0];
    f.sc.drop = 1;
    for (k = 0; k < 2; k++) {                 /* max_dropped = 2: held */
        uint32_t a = rt_loop_tick(&f.L);
        assert_true(a & RT_F_DROPPED);
        assert_false(a & RT_F_SAFE);
        assert_true(f.L.y[0] == held);
        assert_true(f.pr.y_seen == held);
    }
    assert_true(rt_loop_tick(&f.L) & RT_F_DROPOUT);   /* the third: fault */
    assert_true(f.L.safe);
    assert_true(f.sc.written == 0.0);
    f.sc.drop = 0;
    for (k = 0; k < 5; k++) fx_tick(&f);
    assert_false(f.L.safe);
    assert_int_equal(f.L.dropped_count, 3);
    assert_int_equal(f.L.dropout_count, 1);
    assert_true(f.L.flags & RT_F_DROPPED);
}

static void test_overrun(void **state)
{
    fixture f;
    int k;
    (void)state;
    fx_init(&f, 10.0);
    rt_loop_enable(&f.L, 1);
    fx_tick(&f);
    f.sc.missed = 2;                       /* the next wait was late */
    assert_true(fx_tick(&f) & RT_F_OVERRUN);
    assert_int_equal(f.L.overrun_count, 2);
    for (k = 0; k < 5; k++) assert_false(fx_tick(&f) & RT_F_OVERRUN);
    assert_true(f.L.flags & RT_F_OVERRUN);
    assert_false(f.L.flags & RT_F_SAFE);   /* the loop goes on */
    rt_loop_clear_flags(&f.L);
    assert_int_equal(f.L.flags, 0);
    /* rt_loop_run: n ticks with waits */
    f.sc.missed = 1;
    assert_true(rt_loop_run(&f.L, 3) & RT_F_OVERRUN);
    assert_int_equal(f.L.overrun_count, 3);
}

static void test_bad_output(void **state)
{
    fixture f;
    (void)state;
    fx_init(&f, 10.0);
    rt_loop_enable(&f.L, 1);
    f.pr.s = INFINITY;                     /* a broken controller */
    assert_true(fx_tick(&f) & RT_F_CTRL);
    assert_true(f.sc.written == 0.0);
}

static void test_init_refuses(void **state)
{
    fixture f;
    rt_loop_cfg cfg;
    (void)state;
    fx_init(&f, 1.0);
    cfg = f.L.cfg;
    cfg.ny = RT_MAX_NY + 1;
    assert_int_equal(rt_loop_init(&f.L, &cfg, &f.L.hal, &f.L.ctrl), -1);
    cfg = f.L.cfg;
    cfg.y_min[0] = 5.0;
    cfg.y_max[0] = 5.0;
    assert_int_equal(rt_loop_init(&f.L, &cfg, &f.L.hal, &f.L.ctrl), -1);
    cfg = f.L.cfg;
    cfg.u_min[0] = 1.0;                    /* 0 must be a valid output */
    assert_int_equal(rt_loop_init(&f.L, &cfg, &f.L.hal, &f.L.ctrl), -1);
    cfg = f.L.cfg;
    cfg.nu = 2;                            /* controller has 1 output */
    assert_int_equal(rt_loop_init(&f.L, &cfg, &f.L.hal, &f.L.ctrl), -1);
}

/* The loop is target code: it compiles on its own as C99 with the strict
 * flags, in double and in float (RT_REAL), and references no external
 * symbol but memcpy, memmove and memset, which GCC may emit for struct
 * copies and which it requires of every freestanding environment (GCC
 * manual, "C Language Standards"): no heap, stdio or libm; with
 * arm-none-eabi-gcc
 * (when installed) also for a Cortex-M4F (float, hard FPU: nothing else)
 * and a Cortex-M3 (float in software: libgcc's __aeabi_f* helpers). */
static int sh(const char *cmd)
{
    int rc = system(cmd);
    if (rc != 0) print_error("command failed (%d): %s\n", rc, cmd);
    return rc;
}

static void compile_one(const char *cc, const char *flags, const char *tag,
                        const char *allowed)
{
    char cmd[20000], src[4096], out[4096];
    snprintf(src, sizeof src, "%s", pz_test_src("runtime/src/rt_loop.c"));
    snprintf(out, sizeof out, "%s/rt_loop_%s.o", pz_test_tmpdir(tag), tag);
    snprintf(cmd, sizeof cmd, "%s -std=c99 -O2 -Wall -Wextra -Wpedantic "
             "-Wconversion -Wshadow -Werror %s -I%s/runtime/include -c '%s' "
             "-o '%s' && test -z \"$(%s -u '%s' | grep -v -E "
             "' (memcpy|memmove|memset%s)$')\"", cc, flags,
             getenv("PZ_SOURCE_DIR") ? getenv("PZ_SOURCE_DIR") : ".", src, out,
             strncmp(cc, "arm", 3) == 0 ? "arm-none-eabi-nm" : "nm", out,
             allowed);
    assert_int_equal(sh(cmd), 0);
}

static void test_target_build(void **state)
{
    (void)state;
    compile_one("cc", "", "host_double", "");
    compile_one("cc", "-DRT_REAL=float -Wdouble-promotion", "host_float", "");
    if (system("command -v arm-none-eabi-gcc > /dev/null 2>&1") != 0) {
        print_message("arm-none-eabi-gcc not installed: Cortex-M builds "
                      "not checked\n");
        return;
    }
    compile_one("arm-none-eabi-gcc", "-mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 "
                "-mfloat-abi=hard -DRT_REAL=float -Wdouble-promotion", "m4f", "");
    /* no FPU: the sample checks use libgcc's soft-float compares */
    compile_one("arm-none-eabi-gcc", "-mcpu=cortex-m3 -mthumb -DRT_REAL=float "
                "-Wdouble-promotion", "m3", "|__aeabi_f[a-z0-9]+");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_off_then_on),
        cmocka_unit_test(test_saturation),
        cmocka_unit_test(test_nan),
        cmocka_unit_test(test_out_of_range),
        cmocka_unit_test(test_stuck),
        cmocka_unit_test(test_dropped),
        cmocka_unit_test(test_overrun),
        cmocka_unit_test(test_bad_output),
        cmocka_unit_test(test_init_refuses),
        cmocka_unit_test(test_target_build),
    };
    return cmocka_run_group_tests_name("runtime.loop", tests, NULL, NULL);
}
