/* fz_mm_dense.c: fuzz target for the dense Matrix Market reader
 * (pz_mm_parse_dense, core/mm.h).
 *
 * Contract checked beyond the sanitizers: a refused input leaves *A NULL
 * and a one-line message; an accepted matrix has m, n >= 0 and finite
 * values (the reader refuses NaN and Inf), and writing it
 * (pz_mm_write_dense) and reading the file back (pz_mm_read_dense) gives
 * the same size and the same bits, -0.0 included.  Nothing is left
 * allocated. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "core/dense.h"
#include "core/mm.h"
#include "fz_common.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    pz_ctx c;
    pz_mat *A = NULL, *B = NULL;
    char path[4200];
    size_t k, mn;
    int st;
    fz_ctx_begin(&c);
    st = pz_mm_parse_dense(&c, "fuzz.mtx", (const char *)data, size, &A);
    fz_check_status(&c, st, "pz_mm_parse_dense");
    if (st < 0) {
        if (A != NULL) fz_fail("pz_mm_parse_dense: error %d but a matrix", st);
        fz_check_peak(&c, size, 64, "pz_mm_parse_dense");
        fz_ctx_end(&c, st, "pz_mm_parse_dense");
        return 0;
    }
    if (A == NULL || A->m < 0 || A->n < 0)
        fz_fail("pz_mm_parse_dense: ok without a valid matrix");
    if (fz_check_peak(&c, size, 64, "pz_mm_parse_dense")) {   /* known */
        pz_mat_free(&c, &A);
        fz_ctx_end(&c, PZ_OK, "pz_mm_parse_dense");
        return 0;
    }
    mn = (size_t)A->m * (size_t)A->n;
    for (k = 0; k < mn; k++)
        if (!isfinite(A->x[k]))
            fz_fail("pz_mm_parse_dense: accepted a non-finite value at %zu",
                    k);
    /* round trip: the writer's bytes read back to the same bits */
    snprintf(path, sizeof(path), "%s/dense.mtx", fz_scratch());
    st = pz_mm_write_dense(&c, path, A, "fuzz\nround trip");
    c.mem_limit += c.live_bytes;         /* the same budget as the first read */
    if (st == PZ_OK) st = pz_mm_read_dense(&c, path, &B);
    if (st != PZ_OK && st != PZ_ERR_NOMEM)
        fz_fail("round trip of a %dx%d matrix: status %d: %s", A->m, A->n,
                st, c.msg);
    if (st == PZ_OK) {
        if (B->m != A->m || B->n != A->n)
            fz_fail("round trip: %dx%d read back as %dx%d", A->m, A->n,
                    B->m, B->n);
        if (mn > 0 && memcmp(A->x, B->x, mn * sizeof(double)) != 0)
            fz_fail("round trip: values differ");
    }
    fz_check_peak(&c, size, 64, "pz_mm dense");
    pz_mat_free(&c, &A);
    pz_mat_free(&c, &B);
    fz_ctx_end(&c, st == PZ_ERR_NOMEM ? PZ_OK : st, "pz_mm dense");
    return 0;
}
