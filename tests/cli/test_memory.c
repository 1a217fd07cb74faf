/* test_memory.c: a case that needs more memory than the machine offers is
 * refused with the estimate and the limit, exit 2, before the big
 * allocations, and leaves no stage folder behind (issue 9 "Resource
 * limits").  The machine is made small with PIEZOSHELL_MEM_LIMIT (core/
 * mem.h); the budget's other sources are tested in core.mem. */
#include "pz_test.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>

static int run(const char *env, const char *args, char *out, size_t size)
{
    return pz_test_run_cli(env, args, out, size);
}

static int exists(const char *dir, const char *name)
{
    char p[4200];
    struct stat sb;
    snprintf(p, sizeof p, "%s/%s", dir, name);
    return stat(p, &sb) == 0;
}

static void words(const char *out, const char *const *w)
{
    for (; *w != NULL; w++)
        if (strstr(out, *w) == NULL)
            fail_msg("'%s' missing from: %s", *w, out);
}

static void test_fe_refused(void **state)
{
    static const char *const w[] = {
        "error:", "fe: K and M of the mesh", "DOFs", "nonzeros",
        "needs about", "more than the", "available (PIEZOSHELL_MEM_LIMIT=2M)",
        "coarser mesh", NULL};
    char out[65536], args[8192];
    const char *dir = pz_test_tmpdir("memory_fe");
    (void)state;
    snprintf(args, sizeof args, "fe %s -o %s",
             pz_test_src("meshes/plate/plate.yaml"), dir);
    assert_int_equal(run("PIEZOSHELL_MEM_LIMIT=2M", args, out, sizeof out),
                     2);
    words(out, w);
    {   /* one line, the last */
        const char *nl = strchr(strstr(out, "error:"), '\n');
        assert_true(nl == NULL || nl[1] == '\0');
    }
    assert_false(exists(dir, "fe"));
    assert_false(exists(dir, "fe.tmp"));
    /* the same case with the machine's own budget runs */
    assert_int_equal(run("", args, out, sizeof out), 0);
    assert_true(exists(dir, "fe/manifest.yaml"));
}

/* reduce reads fe's matrices, then estimates the factor from CHOLMOD's
 * symbolic analysis and the Lanczos basis: refused, no reduce folder. */
static void test_reduce_refused(void **state)
{
    static const char *const w1[] = {
        "fe/K.mtx: the CSC arrays of the 1926x1926 sparse matrix",
        "needs about", "available (PIEZOSHELL_MEM_LIMIT=1M)", NULL};
    static const char *const w2[] = {
        "reduce: the Cholesky factor (n = 1926", "CHOLMOD's analysis",
        "needs about", "available (PIEZOSHELL_MEM_LIMIT=2M)",
        "a coarser mesh", NULL};
    char out[65536], args[8192];
    const char *dir = pz_test_tmpdir("memory_reduce");
    (void)state;
    snprintf(args, sizeof args, "fe %s -o %s",
             pz_test_src("meshes/plate/plate.yaml"), dir);
    assert_int_equal(run("", args, out, sizeof out), 0);
    snprintf(args, sizeof args, "reduce %s -o %s",
             pz_test_src("meshes/plate/plate.yaml"), dir);
    /* 1 MB: already reading K does not fit (the file is named) */
    assert_int_equal(run("PIEZOSHELL_MEM_LIMIT=1M", args, out, sizeof out),
                     2);
    words(out, w1);
    assert_false(exists(dir, "reduce"));
    assert_false(exists(dir, "reduce.tmp"));
    /* 2 MB: K and M are read, the factor does not fit (measured: live
     * 1.6 MB when the analysis asks for 1.06 MB) */
    assert_int_equal(run("PIEZOSHELL_MEM_LIMIT=2M", args, out, sizeof out),
                     2);
    words(out, w2);
    assert_false(exists(dir, "reduce"));
    assert_false(exists(dir, "reduce.tmp"));
    /* a limit that is not a size is an input error too */
    assert_int_equal(run("PIEZOSHELL_MEM_LIMIT=lots", args, out, sizeof out),
                     2);
    assert_non_null(strstr(out, "PIEZOSHELL_MEM_LIMIT='lots'"));
    assert_false(exists(dir, "reduce"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fe_refused),
        cmocka_unit_test(test_reduce_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
