/* test_deploy.c: the emitted controller on emulated microcontrollers.
 * Cross-compiles the folder with arm-none-eabi-gcc through the deploy
 * harness (runtime/targets/cortexm: vector table, FPU enable, newlib
 * rdimon semihosting) and runs its test vectors under qemu-system-arm:
 * Cortex-M4F (mps2-an386) for fixed 32/32, fixed 16/32 and float, and
 * Cortex-M3 (mps2-an385) for fixed 32/32 and 16/32; and the 2x2 design.  Fixed point must be
 * bit-exact with the host-made vectors (the same vectors the host build and
 * the independent Python model match, test_fixed.c), float within 1e-5 of
 * the RMS of u.  Skipped (77) when the cross tools or qemu are missing. */
#include <unistd.h>

#include "cg_test.h"

static int have_tools(void)
{
    return system("arm-none-eabi-gcc --version > /dev/null 2>&1") == 0
           && system("qemu-system-arm --version > /dev/null 2>&1") == 0;
}

static void deploy(pz_ctx *c, int tenk /* design index */, int numeric, int cb, int sb,
                   const char *targets)
{
    cg_inputs *in = cg_test_load(c, tenk);
    cg_real *r = NULL;
    cg_scale *s = NULL;
    cg_impl *im = NULL;
    cg_hw hw = cg_test_hw();
    cg_emit_info info;
    char name[64], dir[1024], mk[1024], cmd[4096], t[16];
    const char *p;
    snprintf(name, sizeof name, "dep%d_%d_%d_%d", tenk, numeric, cb, sb);
    snprintf(dir, sizeof dir, "%s", pz_test_tmpdir(name));
    snprintf(mk, sizeof mk, "%s", pz_test_src("runtime/targets/cortexm/Makefile"));
    assert_int_equal(cg_realize(c, &in->d, &r), PZ_OK);
    assert_int_equal(cg_scale_compute(c, r, &in->p, &hw, &s), PZ_OK);
    assert_int_equal(cg_impl_build(c, r, s, &in->p, &hw, numeric, cb, sb, &im),
                     PZ_OK);
    memset(&info, 0, sizeof info);
    info.prefix = "ctrl";
    info.T = in->d.T;
    info.nvec = 1000;
    assert_int_equal(cg_emit(c, im, r, s, &in->p, &hw, &info, dir), PZ_OK);
    for (p = targets; *p;) {
        size_t n = strcspn(p, " ");
        snprintf(t, sizeof t, "%.*s", (int)n, p);
        snprintf(cmd, sizeof cmd, "make -s -f %s CTRL=%s/ctrl TARGET=%s "
                 "BUILD=%s/build-%s run", mk, dir, t, dir, t);
        if (system(cmd) != 0) {
            print_error("deploy failed: %s\n", cmd);
            fail();
        }
        p += n;
        while (*p == ' ')
            p++;
    }
    cg_impl_free(c, &im);
    cg_scale_free(c, &s);
    cg_real_free(c, &r);
    cg_inputs_free(c, &in);
}

static void test_fixed_32_32(void **state)
{
    deploy((pz_ctx *)*state, 0, CG_NUM_FIXED, 32, 32, "m4f m3");
}

static void test_fixed_16_32(void **state)
{
    deploy((pz_ctx *)*state, 0, CG_NUM_FIXED, 16, 32, "m4f m3");
}

static void test_fixed_16_32_10k(void **state)
{
    deploy((pz_ctx *)*state, 1, CG_NUM_FIXED, 16, 32, "m4f m3");
}

static void test_mimo_fixed(void **state)
{
    deploy((pz_ctx *)*state, 4, CG_NUM_FIXED, 32, 32, "m4f m3");
}

static void test_float(void **state)
{
    deploy((pz_ctx *)*state, 0, CG_NUM_FLOAT, 0, 0, "m4f");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_fixed_32_32, pz_test_ctx_setup, pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_fixed_16_32, pz_test_ctx_setup, pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_fixed_16_32_10k, pz_test_ctx_setup, pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_mimo_fixed, pz_test_ctx_setup, pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_float, pz_test_ctx_setup, pz_test_ctx_teardown),
    };
    if (!have_tools()) {
        fprintf(stderr, "arm-none-eabi-gcc or qemu-system-arm missing: skipped\n");
        return 77;
    }
    return cmocka_run_group_tests(tests, NULL, NULL);
}
