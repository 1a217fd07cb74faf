/* test_fixed.c: the fixed-point arithmetic, bit for bit.
 *  - the emitted code, compiled with UBSan (-fsanitize=undefined, no
 *    recovery: any signed overflow, bad shift or conversion aborts), runs
 *    its test vectors bit-exact;
 *  - intmodel.py, an independent integer model in Python integers sharing
 *    no code with the emitter, reproduces the same vectors bit for bit and
 *    asserts that every partial sum of the C evaluation order fits int64,
 *    also over 2000 steps of extreme inputs (y, u_app at +-full scale);
 *  - the host emulation, which checks every multiply-add with overflow
 *    builtins, runs the same extreme inputs.
 * Variants: 32/32 and 16/32 at 1 and 10 kHz, and 16/16 (refused by the
 * generator, forced here: overflow safety does not depend on it). */
#include <math.h>

#include "cg_close.h"
#include "cg_test.h"

/* The independent integer model is Python (standard library only);
 * python3 is in the core dependency set, so its absence is a failure,
 * never a silently skipped check. */
static int have_python(void)
{
    if (system("python3 -c 'import sys' >/dev/null 2>&1") != 0)
        fail_msg("python3 missing: the independent integer model cannot "
                 "run (scripts/install-deps.sh installs it)");
    return 1;
}

static void fixed_variant(pz_ctx *c, int tenk, int cb, int sb, int force)
{
    cg_inputs *in = cg_test_load(c, tenk);   /* tenk: design index */
    cg_real *r = NULL;
    cg_scale *s = NULL;
    cg_impl *im = NULL;
    cg_emu *e = NULL;
    cg_hw hw = cg_test_hw();
    cg_emit_info info;
    char name[64], dir[1024], cmd[4096];
    int64_t y[8], u[8], ua[8];
    uint64_t rs = 12345u;
    int k, j;

    snprintf(name, sizeof name, "fx%d_%d_%d", tenk, cb, sb);
    snprintf(dir, sizeof dir, "%s", pz_test_tmpdir(name));
    assert_int_equal(cg_realize(c, &in->d, &r), PZ_OK);
    assert_int_equal(cg_scale_compute(c, r, &in->p, &hw, &s), PZ_OK);
    assert_int_equal(cg_impl_build_ex(c, r, s, &in->p, &hw, CG_NUM_FIXED, cb,
                                      sb, force, &im), PZ_OK);
    memset(&info, 0, sizeof info);
    info.prefix = "ctrl";
    info.T = in->d.T;
    info.nvec = 2000;
    assert_int_equal(cg_emit(c, im, r, s, &in->p, &hw, &info, dir), PZ_OK);

    /* UBSan build of the emitted code */
    snprintf(cmd, sizeof cmd,
             "cd %s/ctrl && cc -std=c99 -O1 -g -Wall -Wextra -Wpedantic "
             "-Wconversion -Werror -fsanitize=undefined "
             "-fno-sanitize-recover=all -o ubsan main.c ctrl_vectors.c ctrl.c "
             "ctrl_data.c && ./ubsan", dir);
    assert_int_equal(system(cmd), 0);

    /* independent integer model */
    if (have_python()) {
        snprintf(cmd, sizeof cmd, "python3 %s %s/ctrl/ctrl_model.txt --stress 2000",
                 pz_test_src("tests/codegen/intmodel.py"), dir);
        assert_int_equal(system(cmd), 0);
    }

    /* emulation with overflow builtins on extreme inputs */
    assert_int_equal(cg_emu_new(c, im, &e), PZ_OK);
    cg_emu_reset(e);
    for (k = 0; k < 5000; k++) {
        rs = rs * 6364136223846793005ULL + 1442695040888963407ULL;
        for (j = 0; j < im->ny; j++)
            y[j] = ((rs >> (33 + j)) & 1) ? im->xmax : -im->xmax - 1;
        assert_int_equal(cg_emu_output_q(e, y, u), PZ_OK);
        for (j = 0; j < im->nu; j++)
            ua[j] = ((rs >> (40 + j)) & 1) ? im->xmax : -im->xmax - 1;
        assert_int_equal(cg_emu_update_q(e, y, ua), PZ_OK);
    }
    print_message("%s %d/%d: largest partial sum 2^%.2f (bound 2^%.2f), "
                  "status 0x%x after the stress\n", CG_TEST_NAMES[tenk], cb, sb,
                  log2(e->max_partial), log2(im->acc_bound), e->status);
    assert_true(e->max_partial <= im->acc_bound);
    cg_emu_free(c, &e);
    cg_impl_free(c, &im);
    cg_scale_free(c, &s);
    cg_real_free(c, &r);
    cg_inputs_free(c, &in);
}

static void test_1k_32_32(void **state) { fixed_variant((pz_ctx *)*state, 0, 32, 32, 0); }
static void test_1k_16_32(void **state) { fixed_variant((pz_ctx *)*state, 0, 16, 32, 0); }
static void test_10k_32_32(void **state) { fixed_variant((pz_ctx *)*state, 1, 32, 32, 0); }
static void test_10k_16_32(void **state) { fixed_variant((pz_ctx *)*state, 1, 16, 32, 0); }
static void test_10k_16_16(void **state) { fixed_variant((pz_ctx *)*state, 1, 16, 16, 1); }
static void test_mimo_32_32(void **state) { fixed_variant((pz_ctx *)*state, 4, 32, 32, 0); }
static void test_mimo_16_32(void **state) { fixed_variant((pz_ctx *)*state, 4, 16, 32, 0); }

/* A cluster block (close pair kept in Schur form, 4 states) through the
 * whole chain without a plant (hand scales 1): emitted, compiled with
 * UBSan, its vectors bit-exact, the independent model bit-exact. */
static void cluster_variant(pz_ctx *c, int numeric, int cb, int sb)
{
    cg_close cl;
    cg_real *r = NULL;
    cg_impl *im = NULL;
    cg_scale s;
    cg_hw hw = cg_test_hw();
    cg_emit_info info;
    double S[6] = {1, 1, 1, 1, 8, 8}, bound[6] = {0.2, 0.2, 0.2, 0.2, 3, 3};
    double yb[1] = {0.1}, ub[1] = {1.0};
    char name[64], dir[1024], cmd[4096];
    int k, ncl = 0;
    cg_close_make(c, &cl, 3e-5, 20.0);
    assert_int_equal(cg_realize(c, &cl.d, &r), PZ_OK);
    for (k = 0; k < r->nblk; k++)
        ncl += r->bkind[k] == CG_BLK_CLUSTER;
    assert_int_equal(ncl, 1);
    memset(&s, 0, sizeof s);
    s.nz = 6;
    s.ny = 1;
    s.nu = 1;
    s.S = S;
    s.bound = bound;
    s.ybound = yb;
    s.ubound = ub;
    assert_int_equal(cg_impl_build(c, r, &s, NULL, &hw, numeric, cb, sb, &im),
                     PZ_OK);
    assert_int_equal(im->amax, 4);
    snprintf(name, sizeof name, "cluster_%d_%d_%d", numeric, cb, sb);
    snprintf(dir, sizeof dir, "%s", pz_test_tmpdir(name));
    memset(&info, 0, sizeof info);
    info.prefix = "ctrl";
    info.T = 1e-3;
    info.nvec = 500;
    assert_int_equal(cg_emit(c, im, r, &s, NULL, &hw, &info, dir), PZ_OK);
    snprintf(cmd, sizeof cmd,
             "cd %s/ctrl && cc -std=c99 -O1 -g -Wall -Wextra -Wpedantic "
             "-Wconversion -Werror -fsanitize=undefined "
             "-fno-sanitize-recover=all -o ubsan main.c ctrl_vectors.c ctrl.c "
             "ctrl_data.c && ./ubsan", dir);
    assert_int_equal(system(cmd), 0);
    if (numeric == CG_NUM_FIXED && have_python()) {
        snprintf(cmd, sizeof cmd, "python3 %s %s/ctrl/ctrl_model.txt --stress 500",
                 pz_test_src("tests/codegen/intmodel.py"), dir);
        assert_int_equal(system(cmd), 0);
    }
    cg_impl_free(c, &im);
    cg_real_free(c, &r);
    cg_close_free(c, &cl);
}

static void test_cluster(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    cluster_variant(c, CG_NUM_FIXED, 32, 32);
    cluster_variant(c, CG_NUM_FIXED, 16, 32);
    cluster_variant(c, CG_NUM_FLOAT, 0, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_1k_32_32, pz_test_ctx_setup, pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_1k_16_32, pz_test_ctx_setup, pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_10k_32_32, pz_test_ctx_setup, pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_10k_16_32, pz_test_ctx_setup, pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_10k_16_16, pz_test_ctx_setup, pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_mimo_32_32, pz_test_ctx_setup, pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_cluster, pz_test_ctx_setup, pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_mimo_16_32, pz_test_ctx_setup, pz_test_ctx_teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
