/* test_dense.c: the dense matrix type -- layout, blocks, products against
 * hand-computed values, norms, and allocation failure without leaks. */
#include "pz_test.h"

#include <math.h>

#include "core/dense.h"

static void test_layout_and_gemm(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    pz_mat *A = NULL, *B = NULL, *C = NULL, *T = NULL;
    int i, j;
    assert_int_equal(pz_mat_new(c, 2, 3, &A), PZ_OK);
    assert_int_equal(pz_mat_new(c, 3, 2, &B), PZ_OK);
    for (j = 0; j < 3; j++)
        for (i = 0; i < 2; i++) PZ_AT(A, i, j) = 1.0 + i + 10.0 * j;
    /* column-major: (1,0) is the second stored entry */
    assert_true(A->x[1] == 2.0);
    for (j = 0; j < 2; j++)
        for (i = 0; i < 3; i++) PZ_AT(B, i, j) = (i == j) ? 1.0 : 0.5;
    assert_int_equal(pz_mat_mul(c, 0, 0, A, B, &C), PZ_OK);
    /* C(0,0) = 1*1 + 11*0.5 + 21*0.5 = 17 ; C(1,1) = 2*0.5 + 12*1 + 22*0.5 */
    assert_close(PZ_AT(C, 0, 0), 17.0, 0, 1e-14);
    assert_close(PZ_AT(C, 1, 1), 24.0, 0, 1e-14);
    pz_mat_free(c, &C);
    assert_int_equal(pz_mat_mul(c, 1, 1, B, A, &C), PZ_OK); /* (AB)' */
    assert_close(PZ_AT(C, 1, 1), 24.0, 0, 1e-14);
    assert_int_equal(pz_mat_transpose(c, A, &T), PZ_OK);
    assert_true(PZ_AT(T, 2, 1) == PZ_AT(A, 1, 2));
    assert_int_equal(pz_mat_gemm(c, 0, 0, 1.0, A, A, 0.0, C),
                     PZ_ERR_INTERNAL);
    pz_ctx_clear(c);
    pz_mat_free(c, &A);
    pz_mat_free(c, &B);
    pz_mat_free(c, &C);
    pz_mat_free(c, &T);
    pz_mat_free(c, &T); /* freeing NULL is fine */
}

static void test_norms(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    pz_mat *A = NULL;
    assert_int_equal(pz_mat_new(c, 2, 2, &A), PZ_OK);
    PZ_AT(A, 0, 0) = 3.0;
    PZ_AT(A, 1, 0) = -4.0;
    PZ_AT(A, 0, 1) = 1.0;
    PZ_AT(A, 1, 1) = 0.0;
    assert_close(pz_mat_norm_max(A), 4.0, 0, 0);
    assert_close(pz_mat_norm_fro(A), sqrt(26.0), 1e-15, 0);
    assert_close(pz_mat_norm_1(A), 7.0, 0, 0);
    assert_close(pz_mat_asymmetry(A), 5.0 / 4.0, 1e-15, 0);
    /* Frobenius norm does not overflow for huge entries */
    PZ_AT(A, 0, 0) = 1e300;
    PZ_AT(A, 1, 0) = 1e300;
    assert_close(pz_mat_norm_fro(A), sqrt(2.0) * 1e300, 1e-14, 0);
    assert_true(pz_mat_all_finite(A));
    PZ_AT(A, 1, 1) = NAN;
    assert_false(pz_mat_all_finite(A));
    pz_mat_free(c, &A);
}

static void test_blocks(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    pz_mat *I = NULL, *D = NULL, *S = NULL;
    assert_int_equal(pz_mat_eye(c, 2, &I), PZ_OK);
    assert_int_equal(pz_mat_new(c, 4, 4, &D), PZ_OK);
    assert_int_equal(pz_mat_set_block(c, D, 2, 1, I), PZ_OK);
    assert_true(PZ_AT(D, 2, 1) == 1.0 && PZ_AT(D, 3, 2) == 1.0);
    assert_int_equal(pz_mat_sub(c, D, 1, 1, 3, 2, &S), PZ_OK);
    assert_true(PZ_AT(S, 1, 0) == 1.0 && PZ_AT(S, 2, 1) == 1.0);
    assert_int_equal(pz_mat_set_block(c, D, 3, 3, I), PZ_ERR_INTERNAL);
    pz_ctx_clear(c);
    pz_mat_free(c, &I);
    pz_mat_free(c, &D);
    pz_mat_free(c, &S);
}

static int make_product(pz_ctx *c, void *data)
{
    pz_mat *A = NULL, *B = NULL;
    int st;
    (void)data;
    st = pz_mat_eye(c, 3, &A);
    if (st == PZ_OK) st = pz_mat_mul(c, 0, 1, A, A, &B);
    pz_mat_free(c, &A);
    pz_mat_free(c, &B);
    return st;
}

static void test_alloc_failures(void **state)
{
    (void)state;
    assert_true(pz_test_alloc_loop(make_product, NULL) == 4);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_layout_and_gemm,
                                        pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_norms, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_blocks, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test(test_alloc_failures),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
