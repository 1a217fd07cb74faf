/* test_verif.c: the published shell cases of VALIDATION.md on the coarser
 * meshes of each convergence sequence (the finest are in test_verif_long.c,
 * label long).  Cases, meshes and sources: fe_verif.c.
 * Asserted: the error falls along each sequence; the last mesh of each
 * sequence here is within the stated tolerance where it already is
 * (Scordelis-Lo 16x16 within 2%, pinched cylinder 32x32 within 2%, clamped
 * cylinder 16x16 within 1%, FV12 12x12 modes 7-11 within 1.5%); the
 * drilling factor alpha in [1e-2, 1] changes results by < 0.5%. */
#include "pz_test.h"

#include <math.h>
#include <stdio.h>

#include "fe_verif.h"

static double err(double v, double ref) { return fabs(v / ref - 1); }

static void test_scordelis(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    int n[] = {4, 8, 16}, k;
    double w[3];
    for (k = 0; k < 3; k++) {
        assert_int_equal(fe_verif_scordelis(c, n[k], 0, 0, &w[k]), PZ_OK);
        print_message("Scordelis-Lo %2dx%-2d quads: w = %.5f (ref %.4f, "
                      "%+.2f%%)\n", n[k], n[k], w[k], FE_REF_SCORDELIS,
                      100 * (w[k] / FE_REF_SCORDELIS - 1));
        if (k > 0)
            assert_true(err(w[k], FE_REF_SCORDELIS) <
                        err(w[k - 1], FE_REF_SCORDELIS));
    }
    assert_true(err(w[2], FE_REF_SCORDELIS) < 0.02);
    /* triangles (MITC3) converge too, more slowly */
    assert_int_equal(fe_verif_scordelis(c, 8, 1, 0, &w[0]), PZ_OK);
    assert_int_equal(fe_verif_scordelis(c, 16, 1, 0, &w[1]), PZ_OK);
    print_message("Scordelis-Lo 8x8, 16x16 triangles: %.5f %.5f\n", w[0],
                  w[1]);
    assert_true(err(w[1], FE_REF_SCORDELIS) < err(w[0], FE_REF_SCORDELIS));
    assert_true(err(w[1], FE_REF_SCORDELIS) < 0.05);
}

static void test_pinched(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    int n[] = {8, 16, 32}, k;
    double w[3];
    for (k = 0; k < 3; k++) {
        assert_int_equal(fe_verif_pinched(c, n[k], &w[k]), PZ_OK);
        print_message("pinched cylinder %2dx%-2d: w = %.5e (ref %.4e, "
                      "%+.2f%%)\n", n[k], n[k], w[k], FE_REF_PINCHED,
                      100 * (w[k] / FE_REF_PINCHED - 1));
        if (k > 0)
            assert_true(err(w[k], FE_REF_PINCHED) <
                        err(w[k - 1], FE_REF_PINCHED));
    }
    assert_true(err(w[2], FE_REF_PINCHED) < 0.02);
}

static void test_fv12(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    int n[] = {8, 12}, k, j;
    double f[2][6];
    for (k = 0; k < 2; k++) {
        assert_int_equal(fe_verif_fv12(c, n[k], 6, f[k]), PZ_OK);
        for (j = 0; j < 6; j++)
            print_message("FV12 %2dx%-2d mode %2d: %.4f Hz (ref %.3f, "
                          "%+.2f%%)\n", n[k], n[k], j + 7, f[k][j],
                          fe_ref_fv12[j], 100 * (f[k][j] / fe_ref_fv12[j] - 1));
    }
    for (j = 0; j < 6; j++) {
        assert_true(err(f[1][j], fe_ref_fv12[j]) <=
                    err(f[0][j], fe_ref_fv12[j]));
        if (j < 5) assert_true(err(f[1][j], fe_ref_fv12[j]) < 0.015);
    }
    /* the degenerate pair (modes 10, 11) stays degenerate */
    assert_close(f[1][3], f[1][4], 1e-8, 0);
}

static void test_clamped_cyl(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    int n[] = {4, 8, 16}, k;
    double f[3];
    for (k = 0; k < 3; k++) {
        assert_int_equal(fe_verif_clamped_cyl(c, n[k], n[k], 0, &f[k]),
                         PZ_OK);
        print_message("clamped cylinder %2dx%-2d: f1 = %.1f Hz (ref %.0f, "
                      "%+.2f%%)\n", n[k], n[k], f[k], FE_REF_CLAMPED_CYL,
                      100 * (f[k] / FE_REF_CLAMPED_CYL - 1));
        if (k > 0)
            assert_true(err(f[k], FE_REF_CLAMPED_CYL) <
                        err(f[k - 1], FE_REF_CLAMPED_CYL));
    }
    assert_true(err(f[2], FE_REF_CLAMPED_CYL) < 0.01);
}

/* The Hughes-Brezzi factor: results do not depend on it in [1e-2, 1]. */
static void test_drilling_independence(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    const double alpha[3] = {1e-2, 1e-1, 1.0};
    double w[3], f[3];
    int k;
    for (k = 0; k < 3; k++) {
        assert_int_equal(fe_verif_scordelis(c, 16, 0, alpha[k], &w[k]),
                         PZ_OK);
        assert_int_equal(fe_verif_clamped_cyl(c, 12, 12, alpha[k], &f[k]),
                         PZ_OK);
        print_message("alpha %.0e: Scordelis-Lo 16x16 %.5f, clamped "
                      "cylinder 12x12 %.2f Hz\n", alpha[k], w[k], f[k]);
    }
    for (k = 1; k < 3; k++) {
        assert_close(w[k], w[0], 5e-3, 0);
        assert_close(f[k], f[0], 5e-3, 0);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_scordelis, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_pinched, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_fv12, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_clamped_cyl, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_drilling_independence,
                                        pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
