/* shifted.c: sparse helpers of the reduce module.
 *
 * rd_shifted_new forms A = K - s M column by column by merging the sorted row
 * lists of K and M (both symmetric, lower triangle stored), so A has the
 * union pattern with sorted rows: the form CHOLMOD (stype = -1) and the
 * MUMPS triplet conversion take.  Cost O(nnz(K) + nnz(M)), no workspace
 * beyond the result.  rd_sparse_mv is y = A x for the symmetric storage
 * (each off-diagonal entry used twice).  rd_sparse_check refuses a matrix
 * whose layout breaks the pz_sparse contract (core/mm.h) before CHOLMOD or
 * MUMPS see it.
 */
#include <math.h>
#include <string.h>

#include "rd_internal.h"

void rd_sparse_free(pz_ctx *c, pz_sparse **A)
{
    if (A == NULL || *A == NULL) return;
    pz_free(c, (*A)->p);
    pz_free(c, (*A)->i);
    pz_free(c, (*A)->x);
    PZ_FREE(c, A);
}

int rd_sparse_check(pz_ctx *c, const pz_sparse *A, const char *what)
{
    if (A == NULL || A->p == NULL)
        return PZ_ERROR(c, PZ_ERR_INPUT, "%s is missing", what);
    if (A->m != A->n || A->n < 1)
        return PZ_ERROR(c, PZ_ERR_INPUT, "%s is %d x %d, not square", what,
                        A->m, A->n);
    if (!A->symmetric)
        return PZ_ERROR(c, PZ_ERR_INPUT,
                        "%s is not stored as symmetric (lower triangle)",
                        what);
    if (A->p[0] != 0)
        return PZ_ERROR(c, PZ_ERR_INPUT, "%s: column pointers do not start"
                        " at 0", what);
    for (int j = 0; j < A->n; j++) {
        if (A->p[j + 1] < A->p[j])
            return PZ_ERROR(c, PZ_ERR_INPUT, "%s: column pointer %d decreases",
                            what, j + 1);
        for (int64_t p = A->p[j]; p < A->p[j + 1]; p++) {
            int64_t i = A->i[p];
            if (i < j || i >= A->n)
                return PZ_ERROR(c, PZ_ERR_INPUT, "%s: entry (%lld, %d) outside"
                                " the lower triangle", what,
                                (long long)i + 1, j + 1);
            if (p > A->p[j] && A->i[p - 1] >= i)
                return PZ_ERROR(c, PZ_ERR_INPUT, "%s: rows of column %d not"
                                " sorted or duplicated", what, j + 1);
            if (!isfinite(A->x[p]))
                return PZ_ERROR(c, PZ_ERR_INPUT, "%s: entry (%lld, %d) is not"
                                " finite", what, (long long)i + 1, j + 1);
        }
    }
    return PZ_OK;
}

int rd_shifted_new(pz_ctx *c, const pz_sparse *K, const pz_sparse *M,
                   double s, pz_sparse **A)
{
    int st = PZ_OK, n = K->n;
    int64_t nzmax = K->p[n] + M->p[n], q = 0;
    pz_sparse *R = NULL;

    *A = NULL;
    R = (pz_sparse *)pz_calloc(c, 1, sizeof *R);
    if (R == NULL) { st = PZ_ERR_NOMEM; goto done; }
    R->m = n; R->n = n; R->symmetric = 1;
    R->p = (int64_t *)pz_malloc(c, (size_t)n + 1, sizeof(int64_t));
    R->i = (int64_t *)pz_malloc(c, (size_t)nzmax, sizeof(int64_t));
    R->x = (double *)pz_malloc(c, (size_t)nzmax, sizeof(double));
    if (R->p == NULL || R->i == NULL || R->x == NULL) {
        st = PZ_ERR_NOMEM;
        goto done;
    }
    for (int j = 0; j < n; j++) {
        int64_t a = K->p[j], ae = K->p[j + 1], b = M->p[j], be = M->p[j + 1];
        R->p[j] = q;
        while (a < ae || b < be) {             /* merge two sorted lists */
            if (b >= be || (a < ae && K->i[a] < M->i[b])) {
                R->i[q] = K->i[a]; R->x[q++] = K->x[a++];
            } else if (a >= ae || M->i[b] < K->i[a]) {
                R->i[q] = M->i[b]; R->x[q++] = -s * M->x[b++];
            } else {                           /* A(i,j) = K(i,j) - s M(i,j) */
                R->i[q] = K->i[a]; R->x[q++] = K->x[a++] - s * M->x[b++];
            }
        }
    }
    R->p[n] = q;
    *A = R;
    R = NULL;
done:
    rd_sparse_free(c, &R);
    return st;
}

void rd_sparse_mv(const pz_sparse *A, const double *x, double *y)
{
    memset(y, 0, (size_t)A->m * sizeof *y);
    for (int j = 0; j < A->n; j++) {
        double xj = x[j], yj = 0.0;
        for (int64_t p = A->p[j]; p < A->p[j + 1]; p++) {
            int64_t i = A->i[p];
            y[i] += A->x[p] * xj;              /* lower part: y_i += a_ij x_j */
            if (A->symmetric && i != j)
                yj += A->x[p] * x[i];          /* mirror:  y_j += a_ij x_i   */
        }
        y[j] += yj;
    }
}
