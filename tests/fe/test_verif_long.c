/* test_verif_long.c: the finest meshes of the convergence sequences of
 * test_verif.c (label long).  Each within the tolerance of VALIDATION.md:
 * Scordelis-Lo 32x32 quads and triangles within 2%, pinched cylinder 64x64
 * within 2%, FV12 24x24 modes 7-12 within 1%, clamped cylinder 24x24
 * within 1%.  Sources: fe_verif.c. */
#include "pz_test.h"

#include <math.h>
#include <stdio.h>

#include "fe_verif.h"

static void test_finest(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    double w, f[6];
    int j;
    assert_int_equal(fe_verif_scordelis(c, 32, 0, 0, &w), PZ_OK);
    print_message("Scordelis-Lo 32x32 quads: %.5f (%+.2f%%)\n", w,
                  100 * (w / FE_REF_SCORDELIS - 1));
    assert_close(w, FE_REF_SCORDELIS, 0.02, 0);
    assert_int_equal(fe_verif_scordelis(c, 32, 1, 0, &w), PZ_OK);
    print_message("Scordelis-Lo 32x32 triangles: %.5f (%+.2f%%)\n", w,
                  100 * (w / FE_REF_SCORDELIS - 1));
    assert_close(w, FE_REF_SCORDELIS, 0.02, 0);
    assert_int_equal(fe_verif_pinched(c, 64, &w), PZ_OK);
    print_message("pinched cylinder 64x64: %.5e (%+.2f%%)\n", w,
                  100 * (w / FE_REF_PINCHED - 1));
    assert_close(w, FE_REF_PINCHED, 0.02, 0);
    assert_int_equal(fe_verif_clamped_cyl(c, 24, 24, 0, &w), PZ_OK);
    print_message("clamped cylinder 24x24: %.2f Hz (%+.2f%%)\n", w,
                  100 * (w / FE_REF_CLAMPED_CYL - 1));
    assert_close(w, FE_REF_CLAMPED_CYL, 0.01, 0);
    assert_int_equal(fe_verif_fv12(c, 24, 6, f), PZ_OK);
    for (j = 0; j < 6; j++) {
        print_message("FV12 24x24 mode %2d: %.4f Hz (%+.2f%%)\n", j + 7, f[j],
                      100 * (f[j] / fe_ref_fv12[j] - 1));
        assert_close(f[j], fe_ref_fv12[j], 0.01, 0);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_finest, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
