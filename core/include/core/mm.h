/* mm.h: strict Matrix Market reader and writer (dense and sparse).
 *
 * Formats (NIST Matrix Market, as scipy.io.mmread, MATLAB/Octave mmread and
 * Julia read them):
 *   dense:  "%%MatrixMarket matrix array real general", then "m n", then the
 *           m*n values in column-major order, one per line;
 *   sparse: "%%MatrixMarket matrix coordinate real general|symmetric", then
 *           "m n nnz", then nnz lines "i j value" (1-based).  A symmetric file
 *           stores only the lower triangle (i >= j), as the standard says.
 * Comment lines start with '%' (after the header line) and blank lines are
 * allowed only before the size line.  Doubles are written with %.17g so that
 * they read back bit for bit.  The writer writes entries sorted by column,
 * then row, so the same matrix always gives the same bytes.
 *
 * The reader refuses, with PZ_ERR_INPUT and a message "path:line: ..." naming
 * the line: a missing or wrong header, an unsupported field or symmetry
 * (complex, pattern, integer, skew-symmetric, hermitian), a bad size line,
 * negative sizes, too few or too many entries, non-numeric tokens, trailing
 * garbage on a line, NaN and Inf, indices out of range, upper-triangle
 * entries in a symmetric file, duplicate entries, a non-square symmetric
 * matrix.  Sizes are limited to what int (rows, columns) and int64_t (entries)
 * hold.
 */
#ifndef PZ_MM_H
#define PZ_MM_H

#include <stdint.h>

#include "core/ctx.h"
#include "core/dense.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Compressed sparse column matrix (CHOLMOD's layout with int64 indices, so
 * it maps onto cholmod_l sparse without copying).  When symmetric is 1 only
 * the lower triangle (i >= j) is stored and the matrix stands for
 * L + L' - diag.  Row indices are sorted within each column, no duplicates. */
typedef struct pz_sparse {
    int m, n;          /* rows, columns                                   */
    int symmetric;     /* 1: lower triangle of a symmetric matrix          */
    int64_t *p;        /* column pointers, size n+1                        */
    int64_t *i;        /* row indices, size p[n]                           */
    double *x;         /* values, size p[n]                                */
} pz_sparse;

/* New sparse with room for nzmax entries, all columns empty. */
int pz_sparse_new(pz_ctx *c, int m, int n, int64_t nzmax, int symmetric,
                  pz_sparse **A);
void pz_sparse_free(pz_ctx *c, pz_sparse **A);
/* Build a CSC from triplets (0-based), summing duplicates, sorting rows.  For
 * symmetric, entries above the diagonal are mirrored into the lower
 * triangle. */
int pz_sparse_from_triplets(pz_ctx *c, int m, int n, int symmetric,
                            int64_t nnz, const int64_t *ti, const int64_t *tj,
                            const double *tx, pz_sparse **A);
/* y = A x (+ the mirrored upper part when symmetric).  x: n, y: m. */
void pz_sparse_gaxpy(const pz_sparse *A, const double *x, double *y);
/* Dense copy (symmetric expanded). */
int pz_sparse_to_dense(pz_ctx *c, const pz_sparse *A, pz_mat **D);

/* Read a dense "array real general" file into a new matrix. */
int pz_mm_read_dense(pz_ctx *c, const char *path, pz_mat **A);
/* Read a sparse "coordinate real general|symmetric" file. */
int pz_mm_read_sparse(pz_ctx *c, const char *path, pz_sparse **A);
/* Read either format; a coordinate file is returned expanded to dense.
 * For small matrices (state-space artifacts) whatever the writer chose. */
int pz_mm_read_any_dense(pz_ctx *c, const char *path, pz_mat **A);

/* Write A as "array real general".  comment (may be NULL) goes on '%' lines
 * after the header (newlines start new comment lines). */
int pz_mm_write_dense(pz_ctx *c, const char *path, const pz_mat *A,
                      const char *comment);
/* Write A as coordinate general or symmetric (A->symmetric). */
int pz_mm_write_sparse(pz_ctx *c, const char *path, const pz_sparse *A,
                       const char *comment);

/* Parse from memory (for fuzzing and tests); name is used in messages. */
int pz_mm_parse_dense(pz_ctx *c, const char *name, const char *buf,
                      size_t len, pz_mat **A);
int pz_mm_parse_sparse(pz_ctx *c, const char *name, const char *buf,
                       size_t len, pz_sparse **A);

#ifdef __cplusplus
}
#endif
#endif /* PZ_MM_H */
