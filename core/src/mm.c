/* mm.c: strict Matrix Market reader and writer, and the pz_sparse CSC type.
 *
 * Format: NIST Matrix Market exchange format (R. F. Boisvert, R. Pozo,
 * K. Remington, "The Matrix Market Exchange Formats: Initial Design",
 * NISTIR 5935, 1996), restricted to "matrix array real general|symmetric"
 * and "matrix coordinate real general|symmetric" (see mm.h).
 *
 * Reading.  The whole file is read into one buffer (one allocation, plus a
 * terminating NUL so that strtod stops at the end), then scanned line by
 * line with a hand-written tokenizer: tokens are separated by spaces, tabs
 * and carriage returns, lines by '\n'; no allocation per line.  Integers
 * (sizes, indices) are parsed by hand with overflow checks; values with
 * strtod, whose end pointer must reach the end of the token (so a ',' in a
 * locale-dependent decimal, trailing letters, hex floats are refused), and
 * whose result must be finite.
 *
 * Coordinate files are read in two passes over the buffer:
 *   pass 1  checks the structure of every entry line (three tokens, integer
 *           indices in range, the lower triangle when symmetric, the count)
 *           and counts the entries of each column in the column pointers;
 *   pass 2  converts the values and places each entry at its column's next
 *           slot (counting sort), so that only the final CSC arrays
 *           (16 bytes per entry, 8 per column) are allocated.  They are
 *           allocated before pass 1 only when the declared count can fit in
 *           the bytes left (each entry needs at least six), so a forged size
 *           line cannot make the reader allocate more than the file
 *           justifies; otherwise pass 1 runs without storage and ends in an
 *           error.
 * Rows within each column are then sorted (already sorted for files sorted
 * by column or by row, which are checked in O(nnz)), and duplicates are
 * found as equal neighbours; the error path re-scans the text to name the
 * lines of both occurrences.  Consequence: an entry whose value is bad is
 * reported after structural faults of later lines (pass 1 comes first).
 *
 * Dense files are read in one pass into the matrix; when the declared size
 * cannot fit in the bytes left (each value needs at least two), nothing is
 * allocated and the scan only looks for the first fault (ending with
 * "truncated" at the latest), so a forged size line cannot make the reader
 * allocate more than the file justifies.
 *
 * Writing.  Values with "%.17g" (17 significant digits identify every
 * double: IEEE 754-2008, 5.12.2), integers by hand, through a 64 KiB buffer;
 * sparse entries column by column with rows increasing, so the same matrix
 * always gives the same bytes.  Non-finite values are refused before the
 * file is opened; a failed write removes the partial file.
 *
 * Failure modes: PZ_ERR_INPUT (the file's content or a path that cannot be
 * opened for reading, message "path:line: ..."), PZ_ERR_IO (a read or write
 * that the system refused), PZ_ERR_NOMEM, PZ_ERR_NUMERIC (a non-finite value
 * given to a writer), PZ_ERR_INTERNAL (an invalid argument from the
 * program: negative sizes, indices out of range in triplets, a malformed
 * CSC given to the writer).
 */
#include "core/mm.h"
#include "core/mem.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

/* ====================================================================== */
/* pz_sparse                                                              */
/* ====================================================================== */

int pz_sparse_new(pz_ctx *c, int m, int n, int64_t nzmax, int symmetric,
                  pz_sparse **A)
{
    pz_sparse *S = NULL;
    int st = PZ_OK;
    *A = NULL;
    if (m < 0 || n < 0 || nzmax < 0)
        return PZ_ERROR(c, PZ_ERR_INTERNAL,
                        "negative size %d x %d or nzmax %lld", m, n,
                        (long long)nzmax);
    if (symmetric && m != n)
        return PZ_ERROR(c, PZ_ERR_INTERNAL,
                        "symmetric sparse matrix must be square, not %d x %d",
                        m, n);
    S = (pz_sparse *)pz_calloc(c, 1, sizeof(pz_sparse));
    if (S == NULL) return PZ_ERR_NOMEM;
    S->m = m;
    S->n = n;
    S->symmetric = symmetric ? 1 : 0;
    S->p = (int64_t *)pz_calloc(c, (size_t)n + 1, sizeof(int64_t));
    S->i = (int64_t *)pz_malloc(c, (size_t)nzmax, sizeof(int64_t));
    S->x = (double *)pz_malloc(c, (size_t)nzmax, sizeof(double));
    if (S->p == NULL || S->i == NULL || S->x == NULL) {
        st = PZ_ERR_NOMEM;
        goto done;
    }
done:
    if (st == PZ_OK)
        *A = S;
    else
        pz_sparse_free(c, &S);
    return st;
}

void pz_sparse_free(pz_ctx *c, pz_sparse **A)
{
    if (A == NULL || *A == NULL) return;
    pz_free(c, (*A)->p);
    pz_free(c, (*A)->i);
    pz_free(c, (*A)->x);
    pz_free(c, *A);
    *A = NULL;
}

/* Sort key[0..n) increasing, moving val along: insertion sort for short
 * runs, heap sort otherwise (O(n log n), no recursion, no workspace). */
static void mm_sift(int64_t *key, double *val, int64_t root, int64_t n)
{
    for (;;) {
        int64_t child = 2 * root + 1, tk;
        double tv;
        if (child >= n) break;
        if (child + 1 < n && key[child + 1] > key[child]) child++;
        if (key[root] >= key[child]) break;
        tk = key[root]; key[root] = key[child]; key[child] = tk;
        tv = val[root]; val[root] = val[child]; val[child] = tv;
        root = child;
    }
}

static void mm_sort_pairs(int64_t *key, double *val, int64_t n)
{
    int64_t a, b;
    if (n < 2) return;
    if (n <= 32) {
        for (a = 1; a < n; a++) {
            int64_t k = key[a];
            double v = val[a];
            for (b = a; b > 0 && key[b - 1] > k; b--) {
                key[b] = key[b - 1];
                val[b] = val[b - 1];
            }
            key[b] = k;
            val[b] = v;
        }
        return;
    }
    for (a = n / 2 - 1; a >= 0; a--) mm_sift(key, val, a, n);
    for (b = n - 1; b > 0; b--) {
        int64_t tk = key[0];
        double tv = val[0];
        key[0] = key[b]; key[b] = tk;
        val[0] = val[b]; val[b] = tv;
        mm_sift(key, val, 0, b);
    }
}

/* Sort the rows of every column of A (entries p[j]..p[j+1]) unless they are
 * already increasing. */
static void mm_sort_columns(pz_sparse *A)
{
    int j;
    for (j = 0; j < A->n; j++) {
        int64_t a = A->p[j], b = A->p[j + 1], k;
        for (k = a + 1; k < b; k++)
            if (A->i[k - 1] > A->i[k]) break;
        if (k < b) mm_sort_pairs(A->i + a, A->x + a, b - a);
    }
}

int pz_sparse_from_triplets(pz_ctx *c, int m, int n, int symmetric,
                            int64_t nnz, const int64_t *ti, const int64_t *tj,
                            const double *tx, pz_sparse **A)
{
    pz_sparse *S = NULL;
    int64_t *w = NULL, k, q, start;
    int st, j;
    *A = NULL;
    if (nnz < 0 || (nnz > 0 && (ti == NULL || tj == NULL || tx == NULL)))
        return PZ_ERROR(c, PZ_ERR_INTERNAL, "bad triplet arrays (nnz %lld)",
                        (long long)nnz);
    for (k = 0; k < nnz; k++)
        if (ti[k] < 0 || ti[k] >= m || tj[k] < 0 || tj[k] >= n)
            return PZ_ERROR(c, PZ_ERR_INTERNAL,
                            "triplet %lld: (%lld, %lld) outside %d x %d",
                            (long long)k, (long long)ti[k], (long long)tj[k],
                            m, n);
    st = pz_sparse_new(c, m, n, nnz, symmetric, &S);
    if (st != PZ_OK) goto done;
    w = (int64_t *)pz_malloc(c, (size_t)n + 1, sizeof(int64_t));
    if (w == NULL) {
        st = PZ_ERR_NOMEM;
        goto done;
    }
    /* column counts; symmetric: (i, j) with i < j goes to (j, i) */
    for (k = 0; k < nnz; k++) {
        int64_t col = (symmetric && ti[k] < tj[k]) ? ti[k] : tj[k];
        S->p[col + 1]++;
    }
    for (j = 0; j < n; j++) S->p[j + 1] += S->p[j];
    for (j = 0; j <= n; j++) w[j] = S->p[j];
    for (k = 0; k < nnz; k++) {
        int64_t row = ti[k], col = tj[k], slot;
        if (symmetric && row < col) { row = tj[k]; col = ti[k]; }
        slot = w[col]++;
        S->i[slot] = row;
        S->x[slot] = tx[k];
    }
    mm_sort_columns(S);
    /* sum duplicates, now neighbours, compacting in place */
    q = 0;
    start = 0;
    for (j = 0; j < n; j++) {
        int64_t end = S->p[j + 1], first = q;
        for (k = start; k < end; k++) {
            if (q > first && S->i[q - 1] == S->i[k]) {
                S->x[q - 1] += S->x[k];         /* A(i,j) += t_k */
            } else {
                S->i[q] = S->i[k];
                S->x[q] = S->x[k];
                q++;
            }
        }
        S->p[j] = first;
        start = end;
    }
    S->p[n] = q;
done:
    pz_free(c, w);
    if (st == PZ_OK)
        *A = S;
    else
        pz_sparse_free(c, &S);
    return st;
}

void pz_sparse_gaxpy(const pz_sparse *A, const double *x, double *y)
{
    int j;
    for (j = 0; j < A->n; j++) {
        int64_t k;
        for (k = A->p[j]; k < A->p[j + 1]; k++) {
            int64_t i = A->i[k];
            y[i] += A->x[k] * x[j];                 /* y += A(:,j) x(j) */
            if (A->symmetric && i != j) y[j] += A->x[k] * x[i]; /* A(j,i) */
        }
    }
}

int pz_sparse_to_dense(pz_ctx *c, const pz_sparse *A, pz_mat **D)
{
    int st, j;
    *D = NULL;
    st = pz_mat_new(c, A->m, A->n, D);
    if (st != PZ_OK) return st;
    for (j = 0; j < A->n; j++) {
        int64_t k;
        for (k = A->p[j]; k < A->p[j + 1]; k++) {
            int i = (int)A->i[k];
            PZ_AT(*D, i, j) += A->x[k];
            if (A->symmetric && i != j) PZ_AT(*D, j, i) += A->x[k];
        }
    }
    return PZ_OK;
}

/* ====================================================================== */
/* Scanner                                                                */
/* ====================================================================== */

typedef struct mm_scan {
    pz_ctx *c;
    const char *func;     /* public function named in messages            */
    const char *name;     /* file name in messages                         */
    const char *buf;      /* the text, buf[len] == '\0'                    */
    size_t len;
    size_t pos;           /* offset of the next line                       */
    long long line;       /* number of the current line (1-based)          */
    const char *ls, *le;  /* current line [ls, le), without the '\n'       */
} mm_scan;

typedef struct mm_hdr {
    int coord;            /* 1: coordinate, 0: array                       */
    int symmetric;        /* 1: symmetric, 0: general                      */
} mm_hdr;

enum { MM_WANT_DENSE, MM_WANT_SPARSE, MM_WANT_ANY };

static int mm_err(mm_scan *s, long long line, const char *fmt, ...)
#ifdef __GNUC__
    __attribute__((format(printf, 3, 4)))
#endif
    ;

/* Record PZ_ERR_INPUT "func: name:line: <message>". */
static int mm_err(mm_scan *s, long long line, const char *fmt, ...)
{
    char msg[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof(msg), fmt, ap);
    va_end(ap);
    return pz_error_at(s->c, PZ_ERR_INPUT, s->func, __FILE__, __LINE__,
                       "%s:%lld: %s", s->name, line, msg);
}

/* Advance to the next line; 0 at the end of the text. */
static int mm_line(mm_scan *s)
{
    const char *b, *e, *nl;
    if (s->pos >= s->len) return 0;
    b = s->buf + s->pos;
    e = s->buf + s->len;
    nl = (const char *)memchr(b, '\n', (size_t)(e - b));
    s->ls = b;
    s->le = nl ? nl : e;
    s->pos = (size_t)(s->le - s->buf) + (nl ? 1u : 0u);
    s->line++;
    return 1;
}

static int mm_ws(char ch) { return ch == ' ' || ch == '\t' || ch == '\r'; }

/* Split the current line into tokens, t[k][0..1] = [begin, end), storing
 * at most max + 1 of them (t has max + 1 rows); returns the number stored,
 * so max + 1 means "more than max" and t[max] is the first one too many. */
static int mm_split(const mm_scan *s, const char *t[][2], int max)
{
    const char *q = s->ls, *e = s->le;
    int k = 0;
    for (;;) {
        while (q < e && mm_ws(*q)) q++;
        if (q == e || k > max) return k;
        t[k][0] = q;
        while (q < e && !mm_ws(*q)) q++;
        t[k][1] = q;
        k++;
    }
}

/* Blank line or comment line (first non-blank character '%'). */
static int mm_skip(int ntok, const char *t[][2])
{
    return ntok == 0 || t[0][0][0] == '%';
}

/* A '%' line after the size line: the standard (and scipy) allow comments
 * only between the header and the size line. */
static int mm_comment_err(mm_scan *s)
{
    return pz_error_at(s->c, PZ_ERR_INPUT, s->func, __FILE__, __LINE__,
                       "%s:%lld: comment line among the entries (comments "
                       "belong between the header and the size line)",
                       s->name, s->line);
}

/* Printable copy of a token for messages (at most 40 characters). */
static const char *mm_show(const char *ts, const char *te, char out[48])
{
    size_t n = (size_t)(te - ts), k;
    int cut = n > 40;
    if (cut) n = 37;
    for (k = 0; k < n; k++) {
        unsigned char ch = (unsigned char)ts[k];
        out[k] = (ch >= 0x20 && ch < 0x7f) ? (char)ch : '?';
    }
    if (cut) { out[n++] = '.'; out[n++] = '.'; out[n++] = '.'; }
    out[n] = '\0';
    return out;
}

static int mm_ieq(const char *ts, const char *te, const char *word)
{
    size_t n = strlen(word), k;
    if ((size_t)(te - ts) != n) return 0;
    for (k = 0; k < n; k++) {
        char a = ts[k], b = word[k];
        if (a >= 'A' && a <= 'Z') a = (char)(a - 'A' + 'a');
        if (b >= 'A' && b <= 'Z') b = (char)(b - 'A' + 'a');
        if (a != b) return 0;
    }
    return 1;
}

enum { MM_NUM_OK, MM_NUM_BAD, MM_NUM_BIG, MM_NUM_NONFINITE };

/* Decimal integer [+-]digits, |v| <= INT64_MAX. */
static int mm_int(const char *ts, const char *te, int64_t *v)
{
    const char *q = ts;
    uint64_t u = 0;
    int neg = 0, big = 0;
    if (q < te && (*q == '-' || *q == '+')) neg = *q++ == '-';
    if (q == te) return MM_NUM_BAD;
    for (; q < te; q++) {
        unsigned d = (unsigned)((unsigned char)*q) - (unsigned)'0';
        if (d > 9) return MM_NUM_BAD;
        if (u > ((uint64_t)INT64_MAX - d) / 10)
            big = 1;
        else
            u = 10 * u + d;
    }
    if (big) return MM_NUM_BIG;
    *v = neg ? -(int64_t)u : (int64_t)u;
    return MM_NUM_OK;
}

/* Finite decimal double.  strtod must consume exactly the token (the
 * character after it is whitespace or the final NUL, where strtod stops).
 * Refused: no digits, trailing characters, hexadecimal, NaN, Inf, values
 * beyond the double range.  Underflow to a subnormal or zero is kept (it is
 * what the literal means and what %.17g of a subnormal reads back as). */
static int mm_dbl(const char *ts, const char *te, double *v)
{
    char *end;
    const char *q;
    char c0 = *ts;
    if (!((c0 >= '0' && c0 <= '9') || c0 == '+' || c0 == '-' || c0 == '.' ||
          c0 == 'i' || c0 == 'I' || c0 == 'n' || c0 == 'N'))
        return MM_NUM_BAD;           /* also stops strtod skipping \v \f */
    errno = 0;
    *v = strtod(ts, &end);
    if (end != te) return MM_NUM_BAD;
    if (!isfinite(*v)) return errno == ERANGE ? MM_NUM_BIG : MM_NUM_NONFINITE;
    for (q = ts; q < te; q++)
        if (*q == 'x' || *q == 'X') return MM_NUM_BAD;   /* hex float */
    return MM_NUM_OK;
}

/* Message for a value token that mm_dbl refused (item: "value 3" ...). */
static int mm_val_err(mm_scan *s, int code, const char *item,
                      const char *ts, const char *te)
{
    char tok[48];
    mm_show(ts, te, tok);
    if (code == MM_NUM_NONFINITE)
        return mm_err(s, s->line,
                      "%s '%s' is not finite (NaN and Inf are refused)",
                      item, tok);
    if (code == MM_NUM_BIG)
        return mm_err(s, s->line,
                      "%s '%s' is outside the double range (Inf is refused)",
                      item, tok);
    return mm_err(s, s->line, "%s '%s' is not a decimal number", item, tok);
}

/* ---- header and size line ------------------------------------------- */

/* Line 1: "%%MatrixMarket matrix <format> <field> <symmetry>", every word
 * case-insensitive (the standard says so for the keywords; the banner is
 * accepted in any case as well). */
static int mm_header(mm_scan *s, int want, mm_hdr *h)
{
    const char *t[6][2];
    char tok[48];
    int k;
    if (!mm_line(s))
        return mm_err(s, 1, "empty file: missing header '%%%%MatrixMarket "
                      "matrix array|coordinate real general|symmetric'");
    k = mm_split(s, t, 5);
    if (k == 0 || !mm_ieq(t[0][0], t[0][1], "%%MatrixMarket"))
        return mm_err(s, 1, "missing header: the first line must start with "
                      "'%%%%MatrixMarket', found '%s'",
                      k == 0 ? "" : mm_show(t[0][0], t[0][1], tok));
    if (k < 5)
        return mm_err(s, 1, "incomplete header: expected '%%%%MatrixMarket "
                      "matrix <format> <field> <symmetry>', found %d words",
                      k);
    if (k > 5)
        return mm_err(s, 1, "trailing garbage '%s' after the header",
                      mm_show(t[5][0], t[5][1], tok));
    if (!mm_ieq(t[1][0], t[1][1], "matrix"))
        return mm_err(s, 1, "unsupported object '%s' in the header (only "
                      "'matrix')", mm_show(t[1][0], t[1][1], tok));
    if (mm_ieq(t[2][0], t[2][1], "coordinate"))
        h->coord = 1;
    else if (mm_ieq(t[2][0], t[2][1], "array"))
        h->coord = 0;
    else
        return mm_err(s, 1, "unknown format '%s' in the header (expected "
                      "'array' or 'coordinate')",
                      mm_show(t[2][0], t[2][1], tok));
    if (!mm_ieq(t[3][0], t[3][1], "real"))
        return mm_err(s, 1, "unsupported field '%s' in the header (only "
                      "'real'; complex, integer and pattern are not read)",
                      mm_show(t[3][0], t[3][1], tok));
    if (mm_ieq(t[4][0], t[4][1], "general"))
        h->symmetric = 0;
    else if (mm_ieq(t[4][0], t[4][1], "symmetric"))
        h->symmetric = 1;
    else
        return mm_err(s, 1, "unsupported symmetry '%s' in the header (only "
                      "'general' or 'symmetric'; skew-symmetric and "
                      "hermitian are not read)",
                      mm_show(t[4][0], t[4][1], tok));
    if (want == MM_WANT_DENSE && h->coord)
        return mm_err(s, 1, "format 'coordinate' where a dense 'array' file "
                      "was expected");
    if (want == MM_WANT_SPARSE && !h->coord)
        return mm_err(s, 1, "format 'array' where a sparse 'coordinate' file "
                      "was expected");
    return PZ_OK;
}

/* The size line "rows columns" (array) or "rows columns entries"
 * (coordinate), after any blank and comment lines. */
static int mm_size(mm_scan *s, const mm_hdr *h, int64_t *m, int64_t *n,
                   int64_t *nnz)
{
    static const char *const what[3] = {"rows", "columns", "entries"};
    const char *t[4][2];
    char tok[48];
    int64_t v[3] = {0, 0, 0};
    int want = h->coord ? 3 : 2, k, ntok;
    const char *form = h->coord ? "'rows columns entries'"
                                : "'rows columns'";
    for (;;) {
        if (!mm_line(s))
            return mm_err(s, s->line, "missing size line %s after the header",
                          form);
        ntok = mm_split(s, t, 3);
        if (!mm_skip(ntok, t)) break;
    }
    for (k = 0; k < want && k < ntok; k++) {
        int r = mm_int(t[k][0], t[k][1], &v[k]);
        mm_show(t[k][0], t[k][1], tok);
        if (r == MM_NUM_BAD)
            return mm_err(s, s->line, "bad size line: %s '%s' is not an "
                          "integer", what[k], tok);
        if (r == MM_NUM_BIG)
            return mm_err(s, s->line, "bad size line: %s %s overflows "
                          "int64", what[k], tok);
        if (v[k] < 0)
            return mm_err(s, s->line, "bad size line: negative %s %s",
                          what[k], tok);
        if (k < 2 && v[k] > INT_MAX)
            return mm_err(s, s->line, "bad size line: %s %s exceeds the int "
                          "range (at most %d)", what[k], tok, INT_MAX);
    }
    if (ntok < want)
        return mm_err(s, s->line, "bad size line: expected %s, found %d "
                      "numbers", form, ntok);
    if (ntok > want)
        return mm_err(s, s->line, "bad size line: trailing garbage '%s' after "
                      "%s", mm_show(t[want][0], t[want][1], tok), form);
    if (h->symmetric && v[0] != v[1])
        return mm_err(s, s->line, "symmetric matrix must be square, the size "
                      "line says %lld x %lld", (long long)v[0],
                      (long long)v[1]);
    if (h->coord) {
        /* v[0], v[1] <= INT_MAX: the products fit in int64 */
        int64_t cap = h->symmetric ? v[0] * (v[0] + 1) / 2 : v[0] * v[1];
        if (v[2] > cap)
            return mm_err(s, s->line, "bad size line: %lld entries exceed "
                          "the %lld positions of a %s%lld x %lld matrix",
                          (long long)v[2], (long long)cap,
                          h->symmetric ? "symmetric (lower triangle) " : "",
                          (long long)v[0], (long long)v[1]);
    }
    *m = v[0];
    *n = v[1];
    *nnz = v[2];
    return PZ_OK;
}

/* ---- array body ----------------------------------------------------- */

/* "value k (row i, column j)", 1-based, for messages. */
static const char *mm_item(char out[96], int64_t k, int64_t i, int64_t j)
{
    snprintf(out, 96, "value %lld (row %lld, column %lld)",
             (long long)(k + 1), (long long)(i + 1), (long long)(j + 1));
    return out;
}

/* Values in column-major order, one per line; symmetric: the lower
 * triangle column by column, mirrored into D. */
static int mm_array_body(mm_scan *s, const mm_hdr *h, int64_t m, int64_t n,
                         pz_mat **D)
{
    const char *t[2][2];
    char tok[48], item[96];
    int64_t count = h->symmetric ? n * (n + 1) / 2 : m * n, k = 0, i, j;
    size_t left = s->len - s->pos;
    int st = PZ_OK, ntok;
    *D = NULL;
    /* each value takes at least 2 bytes ("1\n", the last one may lack the
     * newline): allocate only when the declared count can be there */
    if ((uint64_t)count <= ((uint64_t)left + 1) / 2) {
        char what[160];
        snprintf(what, sizeof what, "%s: the %lldx%lld dense matrix",
                 s->name, (long long)m, (long long)n);
        st = pz_mem_require(s->c, 8u * (uint64_t)m * (uint64_t)n + 64u, what,
                            NULL);
        if (st == PZ_OK) st = pz_mat_new(s->c, (int)m, (int)n, D);
        if (st != PZ_OK) goto done;
    }
    i = 0;
    j = 0;
    while (mm_line(s)) {
        double v;
        int r;
        ntok = mm_split(s, t, 1);
        if (ntok == 0) continue;                  /* blank line */
        if (t[0][0][0] == '%') {
            st = mm_comment_err(s);
            goto done;
        }
        if (k == count) {
            st = mm_err(s, s->line, "extra value '%s' beyond the %lld "
                        "declared (%lld x %lld%s)",
                        mm_show(t[0][0], t[0][1], tok), (long long)count,
                        (long long)m, (long long)n,
                        h->symmetric ? ", lower triangle" : "");
            goto done;
        }
        if (ntok > 1) {
            st = mm_err(s, s->line, "trailing garbage '%s' after %s (one "
                        "value per line)", mm_show(t[1][0], t[1][1], tok),
                        mm_item(item, k, i, j));
            goto done;
        }
        r = mm_dbl(t[0][0], t[0][1], &v);
        if (r != MM_NUM_OK) {
            st = mm_val_err(s, r, mm_item(item, k, i, j), t[0][0], t[0][1]);
            goto done;
        }
        if (*D != NULL) {
            PZ_AT(*D, i, j) = v;                  /* A(i,j) */
            if (h->symmetric) PZ_AT(*D, j, i) = v; /* A(j,i) = A(i,j) */
        }
        k++;
        if (++i == m) {
            j++;
            i = h->symmetric ? j : 0;
        }
    }
    if (k < count) {
        st = mm_err(s, s->line, "file ends after %lld of the %lld values "
                    "declared (%lld x %lld%s): truncated", (long long)k,
                    (long long)count, (long long)m, (long long)n,
                    h->symmetric ? ", lower triangle" : "");
        goto done;
    }
    if (*D == NULL) /* impossible: the count did not fit but was there */
        st = PZ_ERROR(s->c, PZ_ERR_INTERNAL, "%s: size check", s->name);
done:
    if (st != PZ_OK) pz_mat_free(s->c, D);
    return st;
}

/* ---- coordinate body ------------------------------------------------ */

/* Parse the indices of an entry line (3 tokens in t); 1-based (i, j). */
static int mm_entry_ij(mm_scan *s, const mm_hdr *h, int ntok,
                       const char *t[][2], int64_t k, int64_t m, int64_t n,
                       int64_t *i, int64_t *j)
{
    static const char *const what[2] = {"row index", "column index"};
    char tok[48];
    int64_t v[2] = {0, 0}, lim[2];
    int a;
    lim[0] = m;
    lim[1] = n;
    if (ntok < 3)
        return mm_err(s, s->line, "entry %lld: expected 'row column value', "
                      "found %d token%s (missing %s)", (long long)k, ntok,
                      ntok == 1 ? "" : "s",
                      ntok == 1 ? "column index and value" : "value");
    if (ntok > 3)
        return mm_err(s, s->line, "entry %lld: trailing garbage '%s' after "
                      "'row column value'", (long long)k,
                      mm_show(t[3][0], t[3][1], tok));
    for (a = 0; a < 2; a++) {
        int r = mm_int(t[a][0], t[a][1], &v[a]);
        if (r == MM_NUM_BAD)
            return mm_err(s, s->line, "entry %lld: %s '%s' is not an "
                          "integer", (long long)k, what[a],
                          mm_show(t[a][0], t[a][1], tok));
        if (r == MM_NUM_BIG || v[a] < 1 || v[a] > lim[a])
            return mm_err(s, s->line, "entry %lld: %s %s out of range "
                          "1..%lld%s", (long long)k, what[a],
                          mm_show(t[a][0], t[a][1], tok),
                          (long long)lim[a],
                          (r == MM_NUM_OK && v[a] == 0)
                              ? " (indices are 1-based)" : "");
    }
    if (h->symmetric && v[0] < v[1])
        return mm_err(s, s->line, "entry %lld: (%lld, %lld) is above the "
                      "diagonal; a symmetric file stores the lower triangle "
                      "only (row >= column)", (long long)k, (long long)v[0],
                      (long long)v[1]);
    *i = v[0];
    *j = v[1];
    return PZ_OK;
}

/* A duplicate (row, col) (1-based) was found: name the lines of its first
 * two occurrences. */
static int mm_dup_err(mm_scan *s, size_t body_pos, long long body_line,
                      int64_t row, int64_t col)
{
    const char *t[4][2];
    long long first_line = 0;
    int64_t k = 0, first_k = 0;
    s->pos = body_pos;
    s->line = body_line;
    while (mm_line(s)) {
        int64_t i = 0, j = 0;
        int ntok = mm_split(s, t, 3);
        if (mm_skip(ntok, t)) continue;
        k++;
        mm_int(t[0][0], t[0][1], &i);
        mm_int(t[1][0], t[1][1], &j);
        if (i != row || j != col) continue;
        if (first_line == 0) {
            first_line = s->line;
            first_k = k;
            continue;
        }
        return mm_err(s, s->line, "entry %lld: duplicate entry (%lld, %lld), "
                      "first given as entry %lld on line %lld", (long long)k,
                      (long long)row, (long long)col, (long long)first_k,
                      first_line);
    }
    return PZ_ERROR(s->c, PZ_ERR_INTERNAL, "%s: duplicate (%lld, %lld) not "
                    "found again", s->name, (long long)row, (long long)col);
}

static int mm_coord_body(mm_scan *s, const mm_hdr *h, int64_t m, int64_t n,
                         int64_t nnz, pz_sparse **A)
{
    const char *t[4][2];
    char tok[48];
    size_t body_pos = s->pos;
    long long body_line = s->line;
    int64_t *p, k, i = 0, j = 0, col;
    int st = PZ_OK, ntok;
    *A = NULL;
    /* each entry takes at least 6 bytes ("1 1 1\n", the last one may lack
     * the newline): when the declared count cannot be there, pass 1 runs
     * without storage and ends in an error */
    if ((uint64_t)nnz <= ((uint64_t)(s->len - s->pos) + 1) / 6) {
        /* the CSC arrays: 8 bytes per column pointer whatever the file
         * holds (a 0 x 10^9 matrix is valid and needs 8 GB), 16 per entry */
        char what[160];
        snprintf(what, sizeof what, "%s: the CSC arrays of the %lldx%lld "
                 "sparse matrix with %lld entries", s->name, (long long)m,
                 (long long)n, (long long)nnz);
        st = pz_mem_require(s->c, 8u * ((uint64_t)n + 1) +
                                      16u * (uint64_t)nnz + 64u, what, NULL);
        if (st == PZ_OK)
            st = pz_sparse_new(s->c, (int)m, (int)n, nnz, h->symmetric, A);
        if (st != PZ_OK) return st;
    }
    p = *A ? (*A)->p : NULL;
    /* pass 1: structure, and the count of column j-1 in p[j] */
    k = 0;
    while (mm_line(s)) {
        ntok = mm_split(s, t, 3);
        if (ntok == 0) continue;                  /* blank line */
        if (t[0][0][0] == '%') {
            st = mm_comment_err(s);
            goto done;
        }
        if (k == nnz) {
            st = mm_err(s, s->line, "extra entry '%s ...' beyond the %lld "
                        "entries declared in the size line",
                        mm_show(t[0][0], t[0][1], tok), (long long)nnz);
            goto done;
        }
        k++;
        st = mm_entry_ij(s, h, ntok, t, k, m, n, &i, &j);
        if (st != PZ_OK) goto done;
        if (p != NULL) p[j]++;
    }
    if (k < nnz) {
        st = mm_err(s, s->line, "file ends after %lld of the %lld entries "
                    "declared in the size line: truncated", (long long)k,
                    (long long)nnz);
        goto done;
    }
    if (p == NULL) { /* impossible: the count did not fit but was there */
        st = PZ_ERROR(s->c, PZ_ERR_INTERNAL, "%s: size check", s->name);
        goto done;
    }
    /* p[j] = start of column j-1 = next free slot of column j-1 */
    for (col = 0; col < n; col++) p[col + 1] += p[col];
    for (col = n; col > 0; col--) p[col] = p[col - 1];
    /* pass 2: values, each entry into its column's next slot; afterwards
     * p[j+1] has moved from the start of column j to its end */
    s->pos = body_pos;
    s->line = body_line;
    k = 0;
    while (mm_line(s)) {
        double v;
        int r;
        int64_t slot;
        ntok = mm_split(s, t, 3);
        if (mm_skip(ntok, t)) continue;
        k++;
        mm_int(t[0][0], t[0][1], &i);
        mm_int(t[1][0], t[1][1], &j);
        r = mm_dbl(t[2][0], t[2][1], &v);
        if (r != MM_NUM_OK) {
            char item[48];
            snprintf(item, sizeof(item), "entry %lld: value", (long long)k);
            st = mm_val_err(s, r, item, t[2][0], t[2][1]);
            goto done;
        }
        slot = p[j]++;
        (*A)->i[slot] = i - 1;                   /* 0-based row */
        (*A)->x[slot] = v;
    }
    /* rows increasing within columns, then no equal neighbours */
    mm_sort_columns(*A);
    for (col = 0; col < n; col++) {
        int64_t q;
        for (q = p[col] + 1; q < p[col + 1]; q++)
            if ((*A)->i[q] == (*A)->i[q - 1]) {
                st = mm_dup_err(s, body_pos, body_line, (*A)->i[q] + 1,
                                col + 1);
                goto done;
            }
    }
done:
    if (st != PZ_OK) pz_sparse_free(s->c, A);
    return st;
}

/* ---- dispatch ------------------------------------------------------- */

/* Parse buf[0..len) (buf[len] == '\0') as want; fills *D (dense) or *S
 * (sparse). */
static int mm_parse(pz_ctx *c, const char *func, const char *name,
                    const char *buf, size_t len, int want, pz_mat **D,
                    pz_sparse **S)
{
    mm_scan s;
    mm_hdr h = {0, 0};
    int64_t m = 0, n = 0, nnz = 0;
    pz_sparse *T = NULL;
    int st;
    memset(&s, 0, sizeof(s));
    s.c = c;
    s.func = func;
    s.name = name;
    s.buf = buf;
    s.len = len;
    st = mm_header(&s, want, &h);
    if (st != PZ_OK) return st;
    st = mm_size(&s, &h, &m, &n, &nnz);
    if (st != PZ_OK) return st;
    if (!h.coord) return mm_array_body(&s, &h, m, n, D);
    if (want == MM_WANT_SPARSE) return mm_coord_body(&s, &h, m, n, nnz, S);
    st = mm_coord_body(&s, &h, m, n, nnz, &T);
    if (st == PZ_OK) st = pz_sparse_to_dense(c, T, D);
    pz_sparse_free(c, &T);
    return st;
}

/* Read the whole file into a new NUL-terminated buffer. */
static int mm_slurp(pz_ctx *c, const char *func, const char *path,
                    char **out, size_t *outlen)
{
    FILE *f = NULL;
    struct stat sb;
    char *b = NULL;
    size_t cap, len = 0;
    int st = PZ_OK;
    *out = NULL;
    *outlen = 0;
    f = fopen(path, "rb");
    if (f == NULL)
        return pz_error_at(c, PZ_ERR_INPUT, func, __FILE__, __LINE__,
                           "%s: cannot open: %s", path, strerror(errno));
    if (fstat(fileno(f), &sb) != 0) {
        st = pz_error_at(c, PZ_ERR_IO, func, __FILE__, __LINE__,
                         "%s: cannot stat: %s", path, strerror(errno));
        goto done;
    }
    if (S_ISDIR(sb.st_mode)) {
        st = pz_error_at(c, PZ_ERR_INPUT, func, __FILE__, __LINE__,
                         "%s: is a directory, not a Matrix Market file",
                         path);
        goto done;
    }
    cap = (S_ISREG(sb.st_mode) && sb.st_size > 0) ? (size_t)sb.st_size + 1
                                                   : 65536;
    {
        char what[160];
        snprintf(what, sizeof what, "%.120s: the file's text", path);
        st = pz_mem_require_at(c, func, __FILE__, __LINE__, cap, what,
                               NULL);
        if (st != PZ_OK) goto done;
    }
    b = (char *)pz_malloc(c, cap, 1);
    if (b == NULL) {
        st = PZ_ERR_NOMEM;
        goto done;
    }
    for (;;) {
        int ch;
        len += fread(b + len, 1, cap - 1 - len, f);
        if (ferror(f)) {
            st = pz_error_at(c, PZ_ERR_IO, func, __FILE__, __LINE__,
                             "%s: read error: %s", path, strerror(errno));
            goto done;
        }
        if (len < cap - 1) break;                 /* end of file */
        ch = fgetc(f);
        if (ch == EOF) {
            if (ferror(f)) {
                st = pz_error_at(c, PZ_ERR_IO, func, __FILE__, __LINE__,
                                 "%s: read error: %s", path,
                                 strerror(errno));
                goto done;
            }
            break;
        }
        {   /* the file grew or is not regular: double the buffer */
            char *nb = (char *)pz_realloc(c, b, 2 * cap, 1);
            if (nb == NULL) {
                st = PZ_ERR_NOMEM;
                goto done;
            }
            b = nb;
            cap *= 2;
            b[len++] = (char)ch;
        }
    }
    b[len] = '\0';
done:
    if (f != NULL) fclose(f);
    if (st == PZ_OK) {
        *out = b;
        *outlen = len;
    } else {
        pz_free(c, b);
    }
    return st;
}

static int mm_read(pz_ctx *c, const char *func, const char *path, int want,
                   pz_mat **D, pz_sparse **S)
{
    char *buf = NULL;
    size_t len = 0;
    int st;
    if (path == NULL)
        return pz_error_at(c, PZ_ERR_INTERNAL, func, __FILE__, __LINE__,
                           "no path");
    st = mm_slurp(c, func, path, &buf, &len);
    if (st == PZ_OK) st = mm_parse(c, func, path, buf, len, want, D, S);
    pz_free(c, buf);
    return st;
}

/* Copy the caller's bytes with a terminating NUL, then parse. */
static int mm_parse_mem(pz_ctx *c, const char *func, const char *name,
                        const char *buf, size_t len, int want, pz_mat **D,
                        pz_sparse **S)
{
    char *b;
    int st;
    if (name == NULL) name = "<memory>";
    if ((buf == NULL && len > 0) || len == SIZE_MAX)
        return pz_error_at(c, PZ_ERR_INTERNAL, func, __FILE__, __LINE__,
                           "%s: no buffer", name);
    b = (char *)pz_malloc(c, len + 1, 1);
    if (b == NULL) return PZ_ERR_NOMEM;
    if (len > 0) memcpy(b, buf, len);
    b[len] = '\0';
    st = mm_parse(c, func, name, b, len, want, D, S);
    pz_free(c, b);
    return st;
}

int pz_mm_read_dense(pz_ctx *c, const char *path, pz_mat **A)
{
    *A = NULL;
    return mm_read(c, __func__, path, MM_WANT_DENSE, A, NULL);
}

int pz_mm_read_sparse(pz_ctx *c, const char *path, pz_sparse **A)
{
    *A = NULL;
    return mm_read(c, __func__, path, MM_WANT_SPARSE, NULL, A);
}

int pz_mm_read_any_dense(pz_ctx *c, const char *path, pz_mat **A)
{
    *A = NULL;
    return mm_read(c, __func__, path, MM_WANT_ANY, A, NULL);
}

int pz_mm_parse_dense(pz_ctx *c, const char *name, const char *buf,
                      size_t len, pz_mat **A)
{
    *A = NULL;
    return mm_parse_mem(c, __func__, name, buf, len, MM_WANT_DENSE, A, NULL);
}

int pz_mm_parse_sparse(pz_ctx *c, const char *name, const char *buf,
                       size_t len, pz_sparse **A)
{
    *A = NULL;
    return mm_parse_mem(c, __func__, name, buf, len, MM_WANT_SPARSE, NULL,
                        A);
}

/* ====================================================================== */
/* Writer                                                                 */
/* ====================================================================== */

typedef struct mm_out {
    FILE *f;
    int err;              /* errno of the first failed write, or 0         */
    size_t n;             /* bytes in buf                                  */
    char buf[65536];
} mm_out;

static void mm_flush(mm_out *o)
{
    if (o->n > 0 && o->err == 0 && fwrite(o->buf, 1, o->n, o->f) != o->n)
        o->err = errno ? errno : EIO;
    o->n = 0;
}

static void mm_put(mm_out *o, const char *str, size_t n)
{
    while (n > 0) {
        size_t room = sizeof(o->buf) - o->n, k = n < room ? n : room;
        memcpy(o->buf + o->n, str, k);
        o->n += k;
        str += k;
        n -= k;
        if (o->n == sizeof(o->buf)) mm_flush(o);
    }
}

static void mm_puts(mm_out *o, const char *str) { mm_put(o, str, strlen(str)); }

/* Decimal of v >= 0 followed by the character sep. */
static void mm_put_int(mm_out *o, int64_t v, char sep)
{
    char t[24];
    int k = 23;
    t[k] = sep;
    do {
        t[--k] = (char)('0' + (int)(v % 10));
        v /= 10;
    } while (v > 0);
    mm_put(o, t + k, (size_t)(24 - k));
}

/* v with %.17g (17 significant digits read back to the same double), then
 * a newline. */
static void mm_put_dbl(mm_out *o, double v)
{
    char t[40];
    int k = snprintf(t, sizeof(t) - 1, "%.17g", v);
    t[k++] = '\n';
    mm_put(o, t, (size_t)k);
}

/* Header line, comment lines ("% " + each line of comment), nothing else. */
static void mm_put_head(mm_out *o, const char *banner, const char *comment)
{
    mm_puts(o, banner);
    if (comment == NULL) return;
    while (*comment != '\0') {
        const char *nl = strchr(comment, '\n');
        size_t k = nl ? (size_t)(nl - comment) : strlen(comment);
        if (k == 0) {
            mm_puts(o, "%\n");
        } else {
            mm_puts(o, "% ");
            mm_put(o, comment, k);
            mm_puts(o, "\n");
        }
        comment += k + (nl ? 1 : 0);
    }
}

static int mm_open(pz_ctx *c, const char *func, const char *path,
                   mm_out *o)
{
    o->f = NULL;
    o->err = 0;
    o->n = 0;
    if (path == NULL)
        return pz_error_at(c, PZ_ERR_INTERNAL, func, __FILE__, __LINE__,
                           "no path");
    o->f = fopen(path, "wb");
    if (o->f == NULL)
        return pz_error_at(c, PZ_ERR_IO, func, __FILE__, __LINE__,
                           "%s: cannot open for writing: %s", path,
                           strerror(errno));
    return PZ_OK;
}

static int mm_close(pz_ctx *c, const char *func, const char *path,
                    mm_out *o)
{
    mm_flush(o);
    if (fclose(o->f) != 0 && o->err == 0) o->err = errno ? errno : EIO;
    o->f = NULL;
    if (o->err != 0) {
        remove(path);
        return pz_error_at(c, PZ_ERR_IO, func, __FILE__, __LINE__,
                           "%s: write failed: %s", path, strerror(o->err));
    }
    return PZ_OK;
}

int pz_mm_write_dense(pz_ctx *c, const char *path, const pz_mat *A,
                      const char *comment)
{
    mm_out *o = NULL;
    size_t k, total;
    int st;
    if (A == NULL || A->m < 0 || A->n < 0)
        return PZ_ERROR(c, PZ_ERR_INTERNAL, "%s: no matrix or bad size",
                        path ? path : "?");
    total = (size_t)A->m * (size_t)A->n;
    for (k = 0; k < total; k++)
        if (!isfinite(A->x[k]))
            return PZ_ERROR(c, PZ_ERR_NUMERIC, "%s: refusing to write entry "
                            "(%zu, %zu) = %g of a %d x %d matrix (not "
                            "finite)", path ? path : "?",
                            k % (size_t)A->m + 1, k / (size_t)A->m + 1,
                            A->x[k], A->m, A->n);
    o = (mm_out *)pz_malloc(c, 1, sizeof(mm_out));
    if (o == NULL) return PZ_ERR_NOMEM;
    st = mm_open(c, __func__, path, o);
    if (st != PZ_OK) goto done;
    mm_put_head(o, "%%MatrixMarket matrix array real general\n", comment);
    mm_put_int(o, A->m, ' ');
    mm_put_int(o, A->n, '\n');
    for (k = 0; k < total; k++) mm_put_dbl(o, A->x[k]);  /* column-major */
    st = mm_close(c, __func__, path, o);
done:
    pz_free(c, o);
    return st;
}

int pz_mm_write_sparse(pz_ctx *c, const char *path, const pz_sparse *A,
                       const char *comment)
{
    mm_out *o = NULL;
    int st, j;
    int64_t k;
    if (A == NULL || A->m < 0 || A->n < 0 || A->p == NULL ||
        A->p[0] != 0 || (A->symmetric && A->m != A->n))
        return PZ_ERROR(c, PZ_ERR_INTERNAL, "%s: not a valid CSC matrix",
                        path ? path : "?");
    for (j = 0; j < A->n; j++) {
        if (A->p[j + 1] < A->p[j])
            return PZ_ERROR(c, PZ_ERR_INTERNAL, "%s: column pointers "
                            "decrease at column %d", path ? path : "?", j);
        for (k = A->p[j]; k < A->p[j + 1]; k++) {
            int64_t i = A->i[k];
            if (i < 0 || i >= A->m || (k > A->p[j] && i <= A->i[k - 1]) ||
                (A->symmetric && i < j))
                return PZ_ERROR(c, PZ_ERR_INTERNAL, "%s: entry %lld (row "
                                "%lld, column %d) is out of range, unsorted, "
                                "duplicate or above the diagonal",
                                path ? path : "?", (long long)k,
                                (long long)i, j);
            if (!isfinite(A->x[k]))
                return PZ_ERROR(c, PZ_ERR_NUMERIC, "%s: refusing to write "
                                "entry (%lld, %d) = %g (not finite)",
                                path ? path : "?", (long long)i + 1, j + 1,
                                A->x[k]);
        }
    }
    o = (mm_out *)pz_malloc(c, 1, sizeof(mm_out));
    if (o == NULL) return PZ_ERR_NOMEM;
    st = mm_open(c, __func__, path, o);
    if (st != PZ_OK) goto done;
    mm_put_head(o, A->symmetric
                       ? "%%MatrixMarket matrix coordinate real symmetric\n"
                       : "%%MatrixMarket matrix coordinate real general\n",
                comment);
    mm_put_int(o, A->m, ' ');
    mm_put_int(o, A->n, ' ');
    mm_put_int(o, A->p[A->n], '\n');
    for (j = 0; j < A->n; j++)
        for (k = A->p[j]; k < A->p[j + 1]; k++) {
            mm_put_int(o, A->i[k] + 1, ' ');
            mm_put_int(o, (int64_t)j + 1, ' ');
            mm_put_dbl(o, A->x[k]);
        }
    st = mm_close(c, __func__, path, o);
done:
    pz_free(c, o);
    return st;
}
