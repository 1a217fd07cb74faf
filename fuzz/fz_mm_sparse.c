/* fz_mm_sparse.c: fuzz target for the sparse Matrix Market reader
 * (pz_mm_parse_sparse, core/mm.h).
 *
 * Contract checked beyond the sanitizers: a refused input leaves *A NULL
 * and a one-line message; an accepted matrix is a valid CSC as mm.h
 * promises (p[0] = 0, p nondecreasing, rows strictly increasing within a
 * column and inside 0..m-1, only the lower triangle when symmetric, which
 * needs m == n, finite values), and writing it (pz_mm_write_sparse) and
 * reading it back (pz_mm_read_sparse) gives the same structure and bits.
 * Nothing is left allocated. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "core/mm.h"
#include "fz_common.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static void fz_csc_check(const pz_sparse *A)
{
    int j;
    int64_t k;
    if (A->m < 0 || A->n < 0) fz_fail("csc: size %dx%d", A->m, A->n);
    if (A->symmetric && A->m != A->n)
        fz_fail("csc: symmetric %dx%d", A->m, A->n);
    if (A->p[0] != 0) fz_fail("csc: p[0] = %lld", (long long)A->p[0]);
    for (j = 0; j < A->n; j++) {
        if (A->p[j + 1] < A->p[j])
            fz_fail("csc: p decreases at column %d", j);
        for (k = A->p[j]; k < A->p[j + 1]; k++) {
            if (A->i[k] < 0 || A->i[k] >= A->m)
                fz_fail("csc: row %lld out of range in column %d",
                        (long long)A->i[k], j);
            if (k > A->p[j] && A->i[k] <= A->i[k - 1])
                fz_fail("csc: rows not increasing in column %d", j);
            if (A->symmetric && A->i[k] < j)
                fz_fail("csc: upper entry (%lld,%d) in a symmetric matrix",
                        (long long)A->i[k], j);
            if (!isfinite(A->x[k]))
                fz_fail("csc: non-finite value in column %d", j);
        }
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    pz_ctx c;
    pz_sparse *A = NULL, *B = NULL;
    char path[4200];
    int64_t nz;
    int st;
    fz_ctx_begin(&c);
    st = pz_mm_parse_sparse(&c, "fuzz.mtx", (const char *)data, size, &A);
    fz_check_status(&c, st, "pz_mm_parse_sparse");
    if (st < 0) {
        if (A != NULL) fz_fail("pz_mm_parse_sparse: error %d but a matrix",
                               st);
        fz_check_peak(&c, size, 64, "pz_mm_parse_sparse");
        fz_ctx_end(&c, st, "pz_mm_parse_sparse");
        return 0;
    }
    if (A == NULL) fz_fail("pz_mm_parse_sparse: ok without a matrix");
    if (fz_check_peak(&c, size, 64, "pz_mm_parse_sparse")) {   /* known */
        pz_sparse_free(&c, &A);
        fz_ctx_end(&c, PZ_OK, "pz_mm_parse_sparse");
        return 0;
    }
    fz_csc_check(A);
    snprintf(path, sizeof(path), "%s/sparse.mtx", fz_scratch());
    st = pz_mm_write_sparse(&c, path, A, "fuzz");
    /* the copy read back gets the same memory budget as the first read
     * (core/mem.h subtracts what is live, A included) */
    c.mem_limit += c.live_bytes;
    if (st == PZ_OK) st = pz_mm_read_sparse(&c, path, &B);
    if (st != PZ_OK && st != PZ_ERR_NOMEM)
        fz_fail("round trip of a %dx%d sparse matrix: status %d: %s", A->m,
                A->n, st, c.msg);
    if (st == PZ_OK) {
        nz = A->p[A->n];
        if (B->m != A->m || B->n != A->n || B->symmetric != A->symmetric ||
            B->p[B->n] != nz)
            fz_fail("round trip: structure differs");
        if (memcmp(A->p, B->p, (size_t)(A->n + 1) * sizeof(int64_t)) != 0 ||
            (nz > 0 &&
             (memcmp(A->i, B->i, (size_t)nz * sizeof(int64_t)) != 0 ||
              memcmp(A->x, B->x, (size_t)nz * sizeof(double)) != 0)))
            fz_fail("round trip: entries differ");
    }
    fz_check_peak(&c, size, 64, "pz_mm sparse");
    pz_sparse_free(&c, &A);
    pz_sparse_free(&c, &B);
    fz_ctx_end(&c, st == PZ_ERR_NOMEM ? PZ_OK : st, "pz_mm sparse");
    return 0;
}
