/* test_mem.c: the memory budget (core/mem.h, issue 9 "Resource limits"):
 * sizes, the sources of the budget, the refusal message, and that a reader
 * refuses before it allocates. */
#include "pz_test.h"

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/mem.h"
#include "core/mm.h"

static void test_parse_size(void **state)
{
    static const struct { const char *s; uint64_t v; } ok[] = {
        {"0", 0}, {"1024", 1024}, {"2k", 2048}, {"2K", 2048},
        {"3M", 3ull << 20}, {"1G", 1ull << 30}, {"1GiB", 1ull << 30},
        {"5MB", 5ull << 20}, {"2T", 2ull << 40}, {"10b", 10},
        {"18446744073709551615", UINT64_MAX}};
    static const char *bad[] = {"", "x", "12Q", "-1", " 1", "1 ", "1.5G",
                                "18446744073709551616", "16777216T", "G",
                                "1KK", "1iB"};
    size_t k;
    uint64_t v;
    (void)state;
    for (k = 0; k < sizeof ok / sizeof ok[0]; k++) {
        v = 12345;
        assert_int_equal(pz_mem_parse_size(ok[k].s, &v), 0);
        assert_true(v == ok[k].v);
    }
    for (k = 0; k < sizeof bad / sizeof bad[0]; k++)
        assert_int_equal(pz_mem_parse_size(bad[k], &v), -1);
    assert_int_equal(pz_mem_parse_size(NULL, &v), -1);
}

static void test_format(void **state)
{
    char b[32];
    (void)state;
    assert_string_equal(pz_mem_format(512, b, sizeof b), "512 B");
    assert_string_equal(pz_mem_format(1536, b, sizeof b), "1.5 kB");
    assert_string_equal(pz_mem_format(3ull << 30, b, sizeof b), "3 GB");
    assert_string_equal(pz_mem_format(64000024, b, sizeof b), "61 MB");
}

/* MemAvailable read here independently of mem.c (proc(5)). */
static uint64_t meminfo_available(void)
{
    char line[256];
    unsigned long long kb = 0;
    FILE *f = fopen("/proc/meminfo", "r");
    if (f == NULL) return UINT64_MAX;
    while (fgets(line, sizeof line, f) != NULL)
        if (sscanf(line, "MemAvailable: %llu kB", &kb) == 1) break;
    fclose(f);
    return kb ? (uint64_t)kb * 1024u : UINT64_MAX;
}

/* Without a limit set, the budget is at most what the kernel says is
 * available (it may be lower: a cgroup or ulimit -v). */
static void test_budget_machine(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    pz_mem_budget b;
    uint64_t before, after;
    unsetenv("PIEZOSHELL_MEM_LIMIT");
    before = meminfo_available();
    assert_int_equal(pz_mem_budget_get(c, &b), PZ_OK);
    after = meminfo_available();
    assert_true(before != UINT64_MAX);   /* Linux >= 3.14 has it */
    /* MemAvailable moves with the machine's load: 10% slack */
    assert_true((double)b.avail <=
                1.1 * (double)(before > after ? before : after));
    assert_true(b.avail > 0);
    assert_non_null(strstr(b.source, "MemAvailable") != NULL ||
                            strstr(b.source, "cgroup") != NULL ||
                            strstr(b.source, "RLIMIT_AS") != NULL
                        ? b.source : NULL);
}

/* The caller's limit and the environment variable, less what is live. */
static void test_budget_limits(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    pz_mem_budget b;
    void *p;
    c->mem_limit = (size_t)8 << 20;
    p = pz_malloc(c, 1 << 20, 1);
    assert_non_null(p);
    unsetenv("PIEZOSHELL_MEM_LIMIT");
    assert_int_equal(pz_mem_budget_get(c, &b), PZ_OK);
    assert_true(b.avail == ((uint64_t)8 << 20) - c->live_bytes);
    assert_non_null(strstr(b.source, "ctx.mem_limit"));
    assert_int_equal(setenv("PIEZOSHELL_MEM_LIMIT", "4M", 1), 0);
    assert_int_equal(pz_mem_budget_get(c, &b), PZ_OK);
    assert_true(b.avail == ((uint64_t)4 << 20) - c->live_bytes);
    assert_string_equal(b.source, "PIEZOSHELL_MEM_LIMIT=4M");
    /* a limit below what is live leaves nothing */
    assert_int_equal(setenv("PIEZOSHELL_MEM_LIMIT", "1k", 1), 0);
    assert_int_equal(pz_mem_budget_get(c, &b), PZ_OK);
    assert_true(b.avail == 0);
    assert_int_equal(setenv("PIEZOSHELL_MEM_LIMIT", "lots", 1), 0);
    assert_int_equal(pz_mem_budget_get(c, &b), PZ_ERR_INPUT);
    assert_status_msg(c, c->status, PZ_ERR_INPUT,
                      "PIEZOSHELL_MEM_LIMIT='lots'|is not a size");
    unsetenv("PIEZOSHELL_MEM_LIMIT");
    pz_free(c, p);
}

static void test_require(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    unsetenv("PIEZOSHELL_MEM_LIMIT");
    c->mem_limit = (size_t)1 << 20;
    assert_int_equal(pz_mem_require(c, 1000, "small", NULL), PZ_OK);
    assert_true(c->mem_approved == 1000);
    assert_int_equal(pz_mem_require(c, 3u << 20, "fe: K and M (n DOFs)",
                                    "use a coarser mesh"), PZ_ERR_INPUT);
    assert_status_msg(c, c->status, PZ_ERR_INPUT,
                      "test_require: fe: K and M (n DOFs) needs about 3 MB|"
                      "more than the 1 MB available|ctx.mem_limit|"
                      "; use a coarser mesh");
    assert_true(c->mem_approved == 1000);        /* the refusal adds none */
}

/* A valid sparse matrix whose column pointers alone need 61 MB (the fuzz
 * reproducer fuzz/regressions/mm_sparse/columns-declared-not-held-64MB):
 * refused with the estimate before anything of that size is allocated
 * when the budget is smaller, read when it is not. */
static void test_reader_refuses_first(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    static const char txt[] = "%%MatrixMarket matrix coordinate real "
                              "general\n0 8000002 0\n";
    pz_sparse *A = NULL;
    unsetenv("PIEZOSHELL_MEM_LIMIT");
    c->mem_limit = (size_t)32 << 20;
    c->peak_bytes = c->live_bytes;
    assert_int_equal(pz_mm_parse_sparse(c, "wide.mtx", txt, sizeof txt - 1,
                                        &A), PZ_ERR_INPUT);
    assert_null(A);
    assert_status_msg(c, c->status, PZ_ERR_INPUT,
                      "wide.mtx: the CSC arrays of the 0x8000002 sparse "
                      "matrix with 0 entries needs about 61 MB|32 MB");
    assert_true(c->peak_bytes < ((size_t)1 << 20));
    pz_ctx_clear(c);
    c->mem_limit = (size_t)128 << 20;
    assert_int_equal(pz_mm_parse_sparse(c, "wide.mtx", txt, sizeof txt - 1,
                                        &A), PZ_OK);
    assert_non_null(A);
    assert_int_equal(A->n, 8000002);
    assert_true(c->peak_bytes >= (size_t)8 * 8000003);
    pz_sparse_free(c, &A);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_parse_size),
        cmocka_unit_test(test_format),
        cmocka_unit_test_setup_teardown(test_budget_machine,
                                        pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_budget_limits,
                                        pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_require, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_reader_refuses_first,
                                        pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
