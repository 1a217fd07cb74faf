/* test_ctx.c: the context -- error recording, warnings, exit codes, and the
 * counting allocator with fault injection (STYLE.md: CHOLMOD's k-th
 * allocation failure tests). */
#include "pz_test.h"

#include <stdlib.h>
#include <string.h>

#include <cholmod.h>

static void test_error_keeps_root_cause(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    int st = PZ_ERROR(c, PZ_ERR_INPUT, "%s:%d: bad value", "a.yaml", 7);
    assert_int_equal(st, PZ_ERR_INPUT);
    assert_status_msg(c, c->status, PZ_ERR_INPUT,
                      "test_error_keeps_root_cause|a.yaml:7|bad value");
    PZ_ERROR(c, PZ_ERR_NUMERIC, "later failure");
    assert_int_equal(c->status, PZ_ERR_INPUT);
    assert_non_null(strstr(c->msg, "a.yaml:7"));
    assert_non_null(c->src_file);
    pz_ctx_clear(c);
    assert_int_equal(c->status, PZ_OK);
    assert_string_equal(c->msg, "");
}

/* Messages stay on one line whatever the input put in them. */
static void test_message_one_line(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    PZ_ERROR(c, PZ_ERR_INPUT, "unknown section '%s'", "desi\ngn\x01");
    assert_null(strchr(c->msg, '\n'));
    assert_non_null(strstr(c->msg, "'desi\\ngn\\x01'"));
    PZ_WARN(c, "key '%s'", "a\tb");
    assert_non_null(strstr(c->warnings, "key 'a\\tb'\n"));
}

static void test_warning_sets_status(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    PZ_WARN(c, "first %d", 1);
    PZ_WARN(c, "second");
    assert_int_equal(c->status, PZ_WARNING);
    assert_non_null(strstr(c->warnings, "first 1\n"));
    assert_non_null(strstr(c->warnings, "second\n"));
}

static void test_exit_codes(void **state)
{
    (void)state;
    assert_int_equal(pz_exit_code(PZ_OK), 0);
    assert_int_equal(pz_exit_code(PZ_WARNING), 0);
    assert_int_equal(pz_exit_code(PZ_ERR_INPUT), 2);
    assert_int_equal(pz_exit_code(PZ_ERR_NUMERIC), 1);
    assert_int_equal(pz_exit_code(PZ_ERR_NOMEM), 1);
}

static void test_alloc_counting(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    double *a = (double *)pz_malloc(c, 10, sizeof(double));
    char *s;
    assert_non_null(a);
    assert_int_equal(c->live_blocks, 1);
    assert_int_equal(c->live_bytes, 80);
    a = (double *)pz_realloc(c, a, 20, sizeof(double));
    assert_non_null(a);
    assert_int_equal(c->live_blocks, 1);
    assert_int_equal(c->live_bytes, 160);
    assert_true(c->peak_bytes >= 160);
    s = pz_asprintf(c, "%s-%d", "x", 42);
    assert_string_equal(s, "x-42");
    pz_free(c, s);
    PZ_FREE(c, &a);
    assert_null(a);
    assert_int_equal(c->live_blocks, 0);
    assert_int_equal(c->live_bytes, 0);
}

static void test_overflow_refused(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    void *p = pz_malloc(c, (size_t)-1 / 2, 4);
    assert_null(p);
    assert_status_msg(c, c->status, PZ_ERR_NOMEM, "overflows");
}

static void test_fail_at(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    void *a, *b, *d;
    c->fail_at = c->alloc_count + 1;
    a = pz_malloc(c, 1, 8);
    b = pz_malloc(c, 1, 8);
    d = pz_malloc(c, 1, 8);
    assert_non_null(a);
    assert_null(b);
    assert_non_null(d);
    assert_int_equal(c->status, PZ_ERR_NOMEM);
    pz_free(c, a);
    pz_free(c, d);
    c->fail_at = -1;
}

/* CHOLMOD allocations are routed through the context (STYLE.md: install the
 * same hook in SuiteSparse) and fail on demand. */
static void test_suitesparse_routed(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    cholmod_common cm;
    cholmod_dense *X;
    long before;
    cholmod_l_start(&cm);
    before = c->live_blocks;
    X = cholmod_l_zeros(5, 3, CHOLMOD_REAL, &cm);
    assert_non_null(X);
    assert_true(c->live_blocks > before);
    cholmod_l_free_dense(&X, &cm);
    assert_int_equal(c->live_blocks, before);
    c->fail_at = c->alloc_count;
    cm.print = 0;
    cm.error_handler = NULL;
    X = cholmod_l_zeros(5, 3, CHOLMOD_REAL, &cm);
    assert_null(X);
    assert_int_equal(cm.status, CHOLMOD_OUT_OF_MEMORY);
    c->fail_at = -1;
    pz_ctx_clear(c);
    cholmod_l_finish(&cm);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_error_keeps_root_cause,
                                        pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_message_one_line,
                                        pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_warning_sets_status,
                                        pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test(test_exit_codes),
        cmocka_unit_test_setup_teardown(test_alloc_counting,
                                        pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_overflow_refused,
                                        pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_fail_at, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_suitesparse_routed,
                                        pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
