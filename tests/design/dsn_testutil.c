/* dsn_testutil.c: see dsn_testutil.h. */
#include "pz_test.h"

#include <math.h>
#include <stdio.h>

#include "core/mm.h"
#include "dsn_testutil.h"

pz_mat *dt_load(pz_ctx *c, const char *rel)
{
    char path[1024];
    pz_mat *A = NULL;
    int st;
    snprintf(path, sizeof(path), "tests/data/%s", rel);
    st = pz_mm_read_dense(c, pz_test_src(path), &A);
    if (st != PZ_OK) print_error("reading %s: %s\n", path, c->msg);
    assert_int_equal(st, PZ_OK);
    return A;
}

double dt_reldiff(const pz_mat *A, const pz_mat *B)
{
    double d = 0.0, b = 0.0;
    size_t i, len = (size_t)A->m * (size_t)A->n;
    assert_int_equal(A->m, B->m);
    assert_int_equal(A->n, B->n);
    for (i = 0; i < len; i++) {
        d += (A->x[i] - B->x[i]) * (A->x[i] - B->x[i]);
        b += B->x[i] * B->x[i];
    }
    return b > 0.0 ? sqrt(d / b) : sqrt(d);
}

void dt_plant_load(pz_ctx *c, int iu, int iy, dt_plant *p)
{
    pz_mat *B = dt_load(c, "synthetic/reduce/B.mtx");
    pz_mat *C = dt_load(c, "synthetic/reduce/C.mtx");
    p->A = dt_load(c, "synthetic/reduce/A.mtx");
    p->E = dt_load(c, "synthetic/reduce/E.mtx");
    assert_int_equal(pz_mat_sub(c, B, 0, iu, B->m, 1, &p->B), PZ_OK);
    assert_int_equal(pz_mat_sub(c, C, iy, 0, 1, C->n, &p->C), PZ_OK);
    pz_mat_free(c, &B);
    pz_mat_free(c, &C);
}

void dt_plant_free(pz_ctx *c, dt_plant *p)
{
    pz_mat_free(c, &p->A);
    pz_mat_free(c, &p->B);
    pz_mat_free(c, &p->E);
    pz_mat_free(c, &p->C);
}
