/* test_golden.c: golden files of the emitter on a tiny controller whose
 * realization needs no LAPACK (already block-diagonal: a real pole, a
 * normal pair, one resonator; hand-set scales; no plant, so the vectors
 * are open-loop and no closed-loop check runs).  Every emitted file must
 * equal tests/data/codegen/golden/<variant>/gold/ byte for byte; the
 * emitted folder must compile and pass its vectors.
 * To accept a deliberate change: PZ_UPDATE_GOLDEN=1 ctest -R codegen.golden
 * (rewrites the golden folders; review the diff before committing). */
#include <math.h>

#include "cg_test.h"
#include "core/dense.h"

static void golden(pz_ctx *c, int numeric, int cb, int sb, const char *vname)
{
    int kind[3] = {CG_BLK_REAL, CG_BLK_PAIR, CG_BLK_RESONATOR};
    double blkA[12] = {0.9, 0, 0, 0, 0.95 * 0.99500416527802582,
                       0, 0.95 * 0.099833416646828155, 0, 0, 0, 0, 0};
    double theta[3] = {0, 0, 0.05};
    double bound[5] = {0.3, 0.7, 0.6, 1.5, 1.2}, S[5] = {1, 2, 2, 4, 4};
    double yb[1] = {0.5}, ub[1] = {3.0};
    pz_mat *B = NULL, *G = NULL, *C = NULL, *D = NULL;
    cg_real *r = NULL;
    cg_impl *im = NULL;
    cg_scale s;
    cg_hw hw = cg_test_hw();
    cg_emit_info info;
    char dir[1024], cmd[4096];
    const char *up = getenv("PZ_UPDATE_GOLDEN");
    int i;

    assert_int_equal(pz_mat_new(c, 5, 1, &B), PZ_OK);
    assert_int_equal(pz_mat_new(c, 5, 1, &G), PZ_OK);
    assert_int_equal(pz_mat_new(c, 1, 5, &C), PZ_OK);
    assert_int_equal(pz_mat_new(c, 1, 1, &D), PZ_OK);
    for (i = 0; i < 5; i++) {
        PZ_AT(B, i, 0) = 0.125 * (i + 1);
        PZ_AT(G, i, 0) = i < 3 ? -0.0625 * (i + 1) : 0.0;
        PZ_AT(C, 0, i) = 2.5 - (double)i;
    }
    PZ_AT(D, 0, 0) = -1.25;
    assert_int_equal(cg_real_from_blocks(c, 3, kind, blkA, theta, B, G, C, D, &r),
                     PZ_OK);
    memset(&s, 0, sizeof s);
    s.nz = 5;
    s.ny = 1;
    s.nu = 1;
    s.bound = bound;
    s.S = S;
    s.ybound = yb;
    s.ubound = ub;
    assert_int_equal(cg_impl_build(c, r, &s, NULL, &hw, numeric, cb, sb, &im),
                     PZ_OK);
    memset(&info, 0, sizeof info);
    info.prefix = "gold";
    info.casename = "golden";
    info.input_hash = "00000000deadbeef";
    info.T = 1e-3;
    info.nvec = 40;
    snprintf(dir, sizeof dir, "%s", pz_test_tmpdir(vname));
    assert_int_equal(cg_emit(c, im, r, &s, NULL, &hw, &info, dir), PZ_OK);
    if (up && *up) {
        /* one folder per variant */
        snprintf(cmd, sizeof cmd, "d=%s/%s && rm -rf $d && mkdir -p $d && cp -r %s/gold $d/",
                 pz_test_src("tests/data/codegen/golden"), vname, dir);
        assert_int_equal(system(cmd), 0);
    }
    snprintf(cmd, sizeof cmd, "diff -r %s/%s/gold %s/gold",
             pz_test_src("tests/data/codegen/golden"), vname, dir);
    if (system(cmd) != 0) {
        print_error("emitted files differ from the golden ones (%s)\n", cmd);
        fail();
    }
    snprintf(cmd, sizeof cmd, "cd %s/gold && make -s check CFLAGS='-std=c99 -O2 "
             "-Wall -Wextra -Wpedantic -Wconversion -Werror'", dir);
    assert_int_equal(system(cmd), 0);
    cg_impl_free(c, &im);
    cg_real_free(c, &r);
    pz_mat_free(c, &B);
    pz_mat_free(c, &G);
    pz_mat_free(c, &C);
    pz_mat_free(c, &D);
}

static void test_golden_fixed(void **state)
{
    golden((pz_ctx *)*state, CG_NUM_FIXED, 16, 32, "fixed16_32");
}

static void test_golden_float(void **state)
{
    golden((pz_ctx *)*state, CG_NUM_FLOAT, 0, 0, "float");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_golden_fixed, pz_test_ctx_setup, pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_golden_float, pz_test_ctx_setup, pz_test_ctx_teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
