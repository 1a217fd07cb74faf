/* mm.h: strict Matrix Market reader and writer (dense and sparse).
 *
 * Formats (NIST Matrix Market, as scipy.io.mmread, MATLAB/Octave mmread and
 * Julia read them):
 *   dense:  "%%MatrixMarket matrix array real general", then "m n", then the
 *           m*n values in column-major order, one per line.  The reader also
 *           takes "array real symmetric" (n(n+1)/2 values: the lower
 *           triangle column by column, as scipy writes a symmetric matrix)
 *           and returns it expanded; the writer writes general only;
 *   sparse: "%%MatrixMarket matrix coordinate real general|symmetric", then
 *           "m n nnz", then nnz lines "i j value" (1-based).  A symmetric file
 *           stores only the lower triangle (i >= j), as the standard says.
 * The header words are case-insensitive (the standard's rule; the banner
 * "%%MatrixMarket" is taken in any case too).  Comment lines (first
 * non-blank character '%') are allowed between the header and the size line
 * only, as the standard and scipy say; blank lines anywhere after the
 * header.  Tokens are separated by spaces, tabs and '\r' (so CRLF files
 * read); one entry per line.  Doubles are written with %.17g so that they
 * read back bit for bit (-0.0, subnormals and DBL_MAX included); values are
 * read with strtod, which must consume the whole token.  The
 * writer writes entries sorted by column, then row, so the same matrix
 * always gives the same bytes; comments go on lines "% <text>".
 *
 * The reader refuses, with PZ_ERR_INPUT and a message
 * "<function>: path:line: <item>: ..." naming the line and the item: a
 * missing or wrong header, an unsupported object, format, field or symmetry
 * (vector, complex, pattern, integer, skew-symmetric, hermitian), a missing
 * or bad size line (not integers, too few or too many numbers, negative,
 * rows or columns beyond INT_MAX, entries beyond INT64_MAX or beyond the
 * m*n (symmetric: n(n+1)/2) positions), too few values or entries (the file
 * is truncated) or too many, non-numeric tokens (a ',' decimal, hexadecimal
 * floats, trailing letters), trailing garbage on a line, NaN and Inf in any
 * spelling strtod takes, literals beyond the double range, comment lines
 * among the entries, indices zero, negative, not integers or out of range,
 * upper-triangle entries in a symmetric file, duplicate entries (naming the
 * lines of both), a non-square symmetric matrix.  A path that cannot be opened is PZ_ERR_INPUT
 * ("path: cannot open: <reason>"); a failing read PZ_ERR_IO.
 *
 * Cost: the file is read into one buffer; a coordinate file is scanned
 * twice (structure, then values) and the CSC built by a counting sort, so
 * the reader's peak memory is the file plus 16 bytes per entry and
 * 8 per column.  Nothing is allocated per line.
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

/* New m x n sparse with room for nzmax entries, all columns empty (p = 0).
 * Returns PZ_OK, PZ_ERR_NOMEM, or PZ_ERR_INTERNAL for negative sizes or a
 * non-square symmetric one.  *A is NULL on failure; free with
 * pz_sparse_free. */
int pz_sparse_new(pz_ctx *c, int m, int n, int64_t nzmax, int symmetric,
                  pz_sparse **A);
/* Free *A (NULL fine) and set it to NULL. */
void pz_sparse_free(pz_ctx *c, pz_sparse **A);
/* New CSC from nnz triplets (ti[k], tj[k], tx[k]), 0-based: duplicates
 * summed (kept even when the sum is 0), rows sorted within columns.  For
 * symmetric (m == n), an entry above the diagonal is mirrored into the
 * lower triangle, so (i,j) and (j,i) given both are summed.  The arrays of
 * *A have room for nnz entries (p[n] may be smaller).  Returns PZ_OK,
 * PZ_ERR_NOMEM, or PZ_ERR_INTERNAL (an index outside m x n, nnz < 0). */
int pz_sparse_from_triplets(pz_ctx *c, int m, int n, int symmetric,
                            int64_t nnz, const int64_t *ti, const int64_t *tj,
                            const double *tx, pz_sparse **A);
/* y += A x (CSparse's cs_gaxpy: set y to 0 first for y = A x); when
 * symmetric the mirrored upper triangle is included, so A stands for
 * L + L' - diag(L).  x: n entries, y: m entries.  No allocation. */
void pz_sparse_gaxpy(const pz_sparse *A, const double *x, double *y);
/* New dense copy of A (symmetric expanded to both triangles).  PZ_OK or
 * PZ_ERR_NOMEM. */
int pz_sparse_to_dense(pz_ctx *c, const pz_sparse *A, pz_mat **D);

/* Read a dense "array real general|symmetric" file into a new matrix
 * (*A NULL on failure).  PZ_OK, PZ_ERR_INPUT (content, or cannot open),
 * PZ_ERR_IO, PZ_ERR_NOMEM.  A coordinate file is refused. */
int pz_mm_read_dense(pz_ctx *c, const char *path, pz_mat **A);
/* Read a sparse "coordinate real general|symmetric" file into a new CSC
 * (symmetric files stay symmetric: lower triangle, A->symmetric = 1).
 * Status codes as pz_mm_read_dense; an array file is refused. */
int pz_mm_read_sparse(pz_ctx *c, const char *path, pz_sparse **A);
/* Read either format; a coordinate file is returned expanded to dense.
 * For small matrices (state-space artifacts) whatever the writer chose.
 * Status codes as pz_mm_read_dense. */
int pz_mm_read_any_dense(pz_ctx *c, const char *path, pz_mat **A);

/* Write A as "array real general", values column-major with %.17g.
 * comment (may be NULL) goes on '%' lines after the header (newlines start
 * new comment lines).  Returns PZ_OK, PZ_ERR_NUMERIC (a NaN or Inf entry,
 * named; nothing is written), PZ_ERR_IO (cannot create or write the file;
 * a partial file is removed), PZ_ERR_NOMEM (64 KiB output buffer). */
int pz_mm_write_dense(pz_ctx *c, const char *path, const pz_mat *A,
                      const char *comment);
/* Write A as "coordinate real general" or, when A->symmetric, "coordinate
 * real symmetric" (its lower triangle), column by column, rows increasing,
 * 1-based, values %.17g.  Status codes as pz_mm_write_dense, plus
 * PZ_ERR_INTERNAL when A is not a valid CSC (rows unsorted, duplicate, out
 * of range, above the diagonal when symmetric). */
int pz_mm_write_sparse(pz_ctx *c, const char *path, const pz_sparse *A,
                       const char *comment);

/* Parse buf[0..len) (need not be NUL-terminated; it is copied once) as the
 * readers do; name (NULL: "<memory>") stands for the path in messages.
 * For fuzzing and tests.  Status codes as the readers, without PZ_ERR_IO. */
int pz_mm_parse_dense(pz_ctx *c, const char *name, const char *buf,
                      size_t len, pz_mat **A);
int pz_mm_parse_sparse(pz_ctx *c, const char *name, const char *buf,
                       size_t len, pz_sparse **A);

#ifdef __cplusplus
}
#endif
#endif /* PZ_MM_H */
