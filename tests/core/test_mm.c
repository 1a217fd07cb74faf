/* test_mm.c: the strict Matrix Market reader and writer, and pz_sparse.
 *
 * Oracles: bit-exact round trips (memcmp of the doubles: %.17g is enough to
 * identify a double, IEEE 754-2008 5.12.2), hand-written golden bytes for
 * the writer's order (column-major, rows increasing), from_triplets and
 * gaxpy against dense loops, and the NIST Matrix Market format description
 * (R. F. Boisvert, R. Pozo, K. Remington, NISTIR 5935, 1996) for what a
 * valid file is.  Every malformed input has its own test asserting
 * PZ_ERR_INPUT and that the message names the file, the line and the item.
 */
#include "pz_test.h"

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "core/mm.h"

/* ---- helpers --------------------------------------------------------- */

static char *read_all(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    char *b;
    long n;
    if (f == NULL) fail_msg("cannot open %s", path);
    fseek(f, 0, SEEK_END);
    n = ftell(f);
    fseek(f, 0, SEEK_SET);
    b = (char *)malloc((size_t)n + 1);
    if (b == NULL) fail_msg("no memory");
    if (fread(b, 1, (size_t)n, f) != (size_t)n) fail_msg("short read");
    b[n] = '\0';
    fclose(f);
    *len = (size_t)n;
    return b;
}

static void assert_file_text(const char *path, const char *want)
{
    size_t len;
    char *got = read_all(path, &len);
    if (len != strlen(want) || memcmp(got, want, len) != 0) {
        print_error("file %s:\n%s\nwanted:\n%s\n", path, got, want);
        free(got);
        fail();
    }
    free(got);
}

static void assert_same_files(const char *a, const char *b)
{
    size_t la, lb;
    char *ta = read_all(a, &la), *tb = read_all(b, &lb);
    int same = la == lb && memcmp(ta, tb, la) == 0;
    free(ta);
    free(tb);
    if (!same) fail_msg("%s and %s differ", a, b);
}

static void assert_sparse_identical(const pz_sparse *A, const pz_sparse *B)
{
    assert_int_equal(A->m, B->m);
    assert_int_equal(A->n, B->n);
    assert_int_equal(A->symmetric, B->symmetric);
    assert_memory_equal(A->p, B->p, sizeof(int64_t) * ((size_t)A->n + 1));
    if (A->p[A->n] > 0) {
        assert_memory_equal(A->i, B->i, sizeof(int64_t) * (size_t)A->p[A->n]);
        assert_memory_equal(A->x, B->x, sizeof(double) * (size_t)A->p[A->n]);
    }
}

static void tmp_path(char *out, size_t n, const char *dir, const char *file)
{
    snprintf(out, n, "%s/%s", dir, file);
}

/* Parse text as a dense file named bad.mtx: must fail with PZ_ERR_INPUT
 * and every word of words in the message. */
static void bad_dense(void **state, const char *text, const char *words)
{
    pz_ctx *c = (pz_ctx *)*state;
    pz_mat *A = NULL;
    int st;
    pz_ctx_clear(c);
    st = pz_mm_parse_dense(c, "bad.mtx", text, strlen(text), &A);
    assert_status_msg(c, st, PZ_ERR_INPUT, words);
    assert_null(A);
}

static void bad_sparse(void **state, const char *text, const char *words)
{
    pz_ctx *c = (pz_ctx *)*state;
    pz_sparse *A = NULL;
    int st;
    pz_ctx_clear(c);
    st = pz_mm_parse_sparse(c, "bad.mtx", text, strlen(text), &A);
    assert_status_msg(c, st, PZ_ERR_INPUT, words);
    assert_null(A);
}

#define HDR_A "%%MatrixMarket matrix array real general\n"
#define HDR_C "%%MatrixMarket matrix coordinate real general\n"
#define HDR_S "%%MatrixMarket matrix coordinate real symmetric\n"

/* values that stress the printing and the parsing of doubles */
static const double extreme[] = {
    DBL_MAX, -DBL_MAX, DBL_MIN, -DBL_MIN, DBL_TRUE_MIN, -DBL_TRUE_MIN,
    -0.0, 0.0, 1.0 / 3.0, -2.0 / 3.0, 1e-300, -1e300, 0.1, 1.0 + DBL_EPSILON,
    123456789012345678.0, 3.0 * DBL_TRUE_MIN, 2.2250738585072009e-308,
    9007199254740993.0, 6.02214076e23, -1.6e-19};
enum { NEXTREME = sizeof(extreme) / sizeof(extreme[0]) };

/* ---- dense round trips ---------------------------------------------- */

static void test_dense_golden_bytes(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    const char *dir = pz_test_tmpdir("dense_golden");
    char path[4200];
    pz_mat *A = NULL, *B = NULL;
    tmp_path(path, sizeof(path), dir, "a.mtx");
    assert_int_equal(pz_mat_new(c, 2, 2, &A), PZ_OK);
    PZ_AT(A, 0, 0) = 1.0;
    PZ_AT(A, 1, 0) = -0.0;
    PZ_AT(A, 0, 1) = 0.5;
    PZ_AT(A, 1, 1) = 1.0 / 3.0;
    assert_int_equal(pz_mm_write_dense(c, path, A, "hello\n\nworld\n"), PZ_OK);
    /* column-major, %.17g: 1/3 = 0.33333333333333331 (17 digits) */
    assert_file_text(path, HDR_A "% hello\n%\n% world\n2 2\n1\n-0\n0.5\n"
                           "0.33333333333333331\n");
    assert_int_equal(pz_mm_read_dense(c, path, &B), PZ_OK);
    assert_int_equal(B->m, 2);
    assert_int_equal(B->n, 2);
    assert_memory_equal(A->x, B->x, 4 * sizeof(double));
    assert_true(signbit(PZ_AT(B, 1, 0)));
    pz_mat_free(c, &A);
    pz_mat_free(c, &B);
}

static void test_dense_extreme_bitexact(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    const char *dir = pz_test_tmpdir("dense_extreme");
    char p1[4200], p2[4200];
    pz_mat *A = NULL, *B = NULL;
    int k;
    tmp_path(p1, sizeof(p1), dir, "a.mtx");
    tmp_path(p2, sizeof(p2), dir, "b.mtx");
    assert_int_equal(pz_mat_new(c, 4, NEXTREME / 4, &A), PZ_OK);
    for (k = 0; k < NEXTREME; k++) A->x[k] = extreme[k];
    assert_int_equal(pz_mm_write_dense(c, p1, A, NULL), PZ_OK);
    assert_int_equal(pz_mm_read_dense(c, p1, &B), PZ_OK);
    assert_int_equal(B->m, 4);
    assert_int_equal(B->n, NEXTREME / 4);
    assert_memory_equal(A->x, B->x, sizeof(double) * NEXTREME);
    /* and the bytes are a fixed point: write(read(write(A))) = write(A) */
    assert_int_equal(pz_mm_write_dense(c, p2, B, NULL), PZ_OK);
    assert_same_files(p1, p2);
    pz_mat_free(c, &A);
    pz_mat_free(c, &B);
}

static void test_dense_roundtrip_random(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    const char *dir = pz_test_tmpdir("dense_random");
    char path[4200];
    pz_mat *A = NULL, *B = NULL;
    uint64_t r = 88172645463325252u;
    size_t k;
    tmp_path(path, sizeof(path), dir, "a.mtx");
    assert_int_equal(pz_mat_new(c, 17, 9, &A), PZ_OK);
    for (k = 0; k < 17 * 9; k++) {
        double v;
        r ^= r << 13; r ^= r >> 7; r ^= r << 17;   /* xorshift64 */
        memcpy(&v, &r, sizeof(v));                 /* any bit pattern */
        if (!isfinite(v)) v = (double)(r >> 11) * 0x1p-53;
        A->x[k] = v;
    }
    assert_int_equal(pz_mm_write_dense(c, path, A, "random bits"), PZ_OK);
    assert_int_equal(pz_mm_read_dense(c, path, &B), PZ_OK);
    assert_memory_equal(A->x, B->x, sizeof(double) * 17 * 9);
    pz_mat_free(c, &A);
    pz_mat_free(c, &B);
}

static void test_dense_empty(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    const char *dir = pz_test_tmpdir("dense_empty");
    static const int sz[3][2] = {{0, 0}, {3, 0}, {0, 3}};
    char path[4200], want[128];
    int k;
    tmp_path(path, sizeof(path), dir, "e.mtx");
    for (k = 0; k < 3; k++) {
        pz_mat *A = NULL, *B = NULL;
        assert_int_equal(pz_mat_new(c, sz[k][0], sz[k][1], &A), PZ_OK);
        assert_int_equal(pz_mm_write_dense(c, path, A, NULL), PZ_OK);
        snprintf(want, sizeof(want), "%s%d %d\n", HDR_A, sz[k][0], sz[k][1]);
        assert_file_text(path, want);
        assert_int_equal(pz_mm_read_dense(c, path, &B), PZ_OK);
        assert_int_equal(B->m, sz[k][0]);
        assert_int_equal(B->n, sz[k][1]);
        pz_mat_free(c, &A);
        pz_mat_free(c, &B);
    }
}

static void test_dense_array_symmetric(void **state)
{
    /* "array real symmetric": lower triangle column by column (NISTIR
     * 5935, sec. 3), as scipy.io.mmwrite writes a symmetric ndarray */
    pz_ctx *c = (pz_ctx *)*state;
    const char *t = "%%MatrixMarket matrix array real symmetric\n3 3\n"
                    "1\n2\n3\n4\n5\n6\n";
    static const double want[9] = {1, 2, 3, 2, 4, 5, 3, 5, 6};
    pz_mat *A = NULL;
    assert_int_equal(pz_mm_parse_dense(c, "s.mtx", t, strlen(t), &A), PZ_OK);
    assert_int_equal(A->m, 3);
    assert_int_equal(A->n, 3);
    assert_memory_equal(A->x, want, sizeof(want));
    pz_mat_free(c, &A);
}

/* ---- sparse round trips --------------------------------------------- */

/* A deterministic m x n pattern with duplicates and every column kind
 * (empty, one entry, many). */
static pz_sparse *make_sparse(pz_ctx *c, int m, int n, int sym)
{
    int64_t ti[400], tj[400];
    double tx[400];
    uint64_t r = 2463534242u;
    int64_t k, nnz = 0;
    pz_sparse *A = NULL;
    for (k = 0; k < 300; k++) {
        r ^= r << 13; r ^= r >> 7; r ^= r << 17;
        ti[nnz] = (int64_t)(r % (uint64_t)m);
        tj[nnz] = (int64_t)((r >> 20) % (uint64_t)n);
        if (tj[nnz] == 2) continue;                 /* an empty column */
        tx[nnz] = (double)(int64_t)(r >> 40) / 7.0 - 1000.0;
        nnz++;
    }
    assert_int_equal(pz_sparse_from_triplets(c, m, n, sym, nnz, ti, tj, tx,
                                             &A), PZ_OK);
    return A;
}

static void test_sparse_roundtrip_general(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    const char *dir = pz_test_tmpdir("sparse_general");
    char p1[4200], p2[4200];
    pz_sparse *A = make_sparse(c, 23, 19, 0), *B = NULL;
    tmp_path(p1, sizeof(p1), dir, "a.mtx");
    tmp_path(p2, sizeof(p2), dir, "b.mtx");
    assert_int_equal(pz_mm_write_sparse(c, p1, A, "general test"), PZ_OK);
    assert_int_equal(pz_mm_read_sparse(c, p1, &B), PZ_OK);
    assert_sparse_identical(A, B);
    assert_int_equal(pz_mm_write_sparse(c, p2, B, "general test"), PZ_OK);
    assert_same_files(p1, p2);
    pz_sparse_free(c, &A);
    pz_sparse_free(c, &B);
}

static void test_sparse_roundtrip_symmetric(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    const char *dir = pz_test_tmpdir("sparse_symmetric");
    char p1[4200];
    pz_sparse *A = make_sparse(c, 21, 21, 1), *B = NULL;
    size_t len;
    char *text;
    int j;
    int64_t k;
    tmp_path(p1, sizeof(p1), dir, "s.mtx");
    for (j = 0; j < A->n; j++)               /* stored: lower triangle */
        for (k = A->p[j]; k < A->p[j + 1]; k++) assert_true(A->i[k] >= j);
    assert_int_equal(pz_mm_write_sparse(c, p1, A, NULL), PZ_OK);
    text = read_all(p1, &len);
    assert_true(strncmp(text, HDR_S, strlen(HDR_S)) == 0);
    free(text);
    assert_int_equal(pz_mm_read_sparse(c, p1, &B), PZ_OK);
    assert_int_equal(B->symmetric, 1);
    assert_sparse_identical(A, B);
    pz_sparse_free(c, &A);
    pz_sparse_free(c, &B);
}

static void test_sparse_extreme_bitexact(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    const char *dir = pz_test_tmpdir("sparse_extreme");
    char path[4200];
    int64_t ti[NEXTREME], tj[NEXTREME];
    pz_sparse *A = NULL, *B = NULL;
    int k;
    tmp_path(path, sizeof(path), dir, "x.mtx");
    for (k = 0; k < NEXTREME; k++) {          /* distinct lower positions */
        ti[k] = k;
        tj[k] = k / 2;
    }
    assert_int_equal(pz_sparse_from_triplets(c, NEXTREME, NEXTREME, 1,
                                             NEXTREME, ti, tj, extreme, &A),
                     PZ_OK);
    assert_int_equal(pz_mm_write_sparse(c, path, A, NULL), PZ_OK);
    assert_int_equal(pz_mm_read_sparse(c, path, &B), PZ_OK);
    assert_sparse_identical(A, B);
    assert_memory_equal(B->x, extreme, sizeof(extreme)); /* order kept */
    pz_sparse_free(c, &A);
    pz_sparse_free(c, &B);
}

static void test_sparse_golden_order(void **state)
{
    /* the writer's bytes: columns in order, rows increasing, 1-based */
    pz_ctx *c = (pz_ctx *)*state;
    const char *dir = pz_test_tmpdir("sparse_golden");
    char path[4200];
    static const int64_t ti[5] = {0, 2, 1, 0, 2};
    static const int64_t tj[5] = {2, 0, 1, 0, 0};
    static const double tx[5] = {1.0 / 3.0, -0.5, 2.0, 1.0, 0.25};
    pz_sparse *A = NULL;
    tmp_path(path, sizeof(path), dir, "g.mtx");
    assert_int_equal(pz_sparse_from_triplets(c, 3, 3, 0, 5, ti, tj, tx, &A),
                     PZ_OK);
    assert_int_equal(pz_mm_write_sparse(c, path, A, "K"), PZ_OK);
    /* (3,1) given twice: -0.5 + 0.25 = -0.25 */
    assert_file_text(path, HDR_C "% K\n3 3 4\n1 1 1\n3 1 -0.25\n2 2 2\n"
                           "1 3 0.33333333333333331\n");
    pz_sparse_free(c, &A);
}

static void test_sparse_empty(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    const char *dir = pz_test_tmpdir("sparse_empty");
    static const int sz[5][3] = {{0, 0, 0}, {4, 0, 0}, {0, 4, 0},
                                 {0, 0, 1}, {3, 3, 1}};
    char path[4200], want[128];
    int k;
    tmp_path(path, sizeof(path), dir, "e.mtx");
    for (k = 0; k < 5; k++) {
        pz_sparse *A = NULL, *B = NULL;
        assert_int_equal(pz_sparse_new(c, sz[k][0], sz[k][1], 0, sz[k][2],
                                       &A), PZ_OK);
        assert_int_equal(pz_mm_write_sparse(c, path, A, NULL), PZ_OK);
        snprintf(want, sizeof(want), "%s%d %d 0\n", sz[k][2] ? HDR_S : HDR_C,
                 sz[k][0], sz[k][1]);
        assert_file_text(path, want);
        assert_int_equal(pz_mm_read_sparse(c, path, &B), PZ_OK);
        assert_sparse_identical(A, B);
        pz_sparse_free(c, &A);
        pz_sparse_free(c, &B);
    }
}

static void test_sparse_unsorted_input(void **state)
{
    /* entries in any order give the sorted CSC that from_triplets makes;
     * columns of 40 (longer than 32) take the heap-sort path */
    pz_ctx *c = (pz_ctx *)*state;
    enum { N = 80 };
    char *text = (char *)malloc(64 * N * N / 2 + 256);
    int64_t ti[N * N], tj[N * N];
    double tx[N * N];
    pz_sparse *A = NULL, *B = NULL;
    size_t pos;
    int64_t k = 0;
    int i, j;
    pos = (size_t)sprintf(text, "%s%d %d %d\n", HDR_C, N, N, N * N / 2);
    for (i = N - 1; i >= 0; i--)          /* rows decreasing */
        for (j = (i % 2); j < N; j += 2) {
            ti[k] = i;
            tj[k] = (j * 7) % N;          /* columns shuffled */
            tx[k] = (double)(i * N + j) / 3.0;
            pos += (size_t)sprintf(text + pos, "%d %d %.17g\n",
                                   (int)ti[k] + 1, (int)tj[k] + 1, tx[k]);
            k++;
        }
    assert_int_equal(k, N * N / 2);
    assert_int_equal(pz_mm_parse_sparse(c, "u.mtx", text, pos, &A), PZ_OK);
    assert_int_equal(pz_sparse_from_triplets(c, N, N, 0, k, ti, tj, tx, &B),
                     PZ_OK);
    assert_sparse_identical(A, B);
    free(text);
    pz_sparse_free(c, &A);
    pz_sparse_free(c, &B);
}

static void test_read_any_dense(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    const char *dir = pz_test_tmpdir("any_dense");
    char ps[4200], pa[4200];
    static const double want[9] = {4, -1, 0, -1, 4, -1, 0, -1, 4};
    pz_mat *A = NULL, *B = NULL;
    tmp_path(ps, sizeof(ps), dir, "s.mtx");
    tmp_path(pa, sizeof(pa), dir, "a.mtx");
    pz_test_write(ps, HDR_S "3 3 5\n1 1 4\n2 1 -1\n2 2 4\n3 2 -1\n3 3 4\n");
    assert_int_equal(pz_mm_read_any_dense(c, ps, &A), PZ_OK);
    assert_memory_equal(A->x, want, sizeof(want));   /* expanded */
    assert_int_equal(pz_mm_write_dense(c, pa, A, NULL), PZ_OK);
    assert_int_equal(pz_mm_read_any_dense(c, pa, &B), PZ_OK);
    assert_memory_equal(B->x, want, sizeof(want));
    pz_mat_free(c, &A);
    pz_mat_free(c, &B);
}

static void test_scipy_style_file(void **state)
{
    /* files that scipy.io.mmread (scipy 1.17.1, fast_matrix_market) reads,
     * checked by hand: case-insensitive keywords, comment lines (also a
     * bare '%', as scipy writes) and blank or white lines before the size
     * line, CRLF line ends, tabs and runs of spaces, exponents in either
     * case, leading zeros, ".5" and "5.", blank lines among and after the
     * entries, no final newline */
    pz_ctx *c = (pz_ctx *)*state;
    const char *tc = "%%MatrixMarket Matrix Coordinate Real General\r\n"
                     "%\r\n% written by hand\r\n\r\n   \r\n"
                     "%another comment\r\n"
                     "  3\t3   4 \r\n"
                     "1 1 1.5E+00\r\n"
                     "03\t1\t-.5\r\n"
                     "\r\n"
                     "2  2  2.\r\n"
                     "1 3 3e-1";
    const char *ta = "%%MatrixMarket matrix array real general\n"
                     "% dense\n\n2 1\n  1e0\n\n-2.5e-3\n\n\n";
    pz_sparse *A = NULL;
    pz_mat *D = NULL;
    assert_int_equal(pz_mm_parse_sparse(c, "s.mtx", tc, strlen(tc), &A),
                     PZ_OK);
    assert_int_equal(A->m, 3);
    assert_int_equal(A->p[3], 4);
    assert_int_equal(A->i[0], 0);
    assert_true(A->x[0] == 1.5);
    assert_int_equal(A->i[1], 2);
    assert_true(A->x[1] == -0.5);
    assert_true(A->x[2] == 2.0);
    assert_true(A->x[3] == 0.3);
    assert_int_equal(pz_mm_parse_dense(c, "a.mtx", ta, strlen(ta), &D),
                     PZ_OK);
    assert_int_equal(D->m, 2);
    assert_true(D->x[0] == 1.0 && D->x[1] == -2.5e-3);
    pz_sparse_free(c, &A);
    pz_mat_free(c, &D);
}

static void test_lenient_forms(void **state)
{
    /* accepted beyond scipy (which refuses both): the banner word in any
     * case, a '+' sign on a value (strtod and MATLAB's sscanf take it) */
    pz_ctx *c = (pz_ctx *)*state;
    const char *t = "%%matrixmarket MATRIX ARRAY REAL GENERAL\n2 1\n+1\n"
                    "-2\n";
    pz_mat *D = NULL;
    assert_int_equal(pz_mm_parse_dense(c, "l.mtx", t, strlen(t), &D), PZ_OK);
    assert_true(D->x[0] == 1.0 && D->x[1] == -2.0);
    pz_mat_free(c, &D);
}

static void test_banner_case_variants(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    static const char *const banners[] = {
        "%%MatrixMarket matrix coordinate real symmetric",
        "%%MatrixMarket MATRIX COORDINATE REAL SYMMETRIC",
        "%%MATRIXMARKET MATRIX COORDINATE REAL SYMMETRIC",
        "%%matrixmarket matrix coordinate real symmetric",
        "%%MatrixMarket Matrix Coordinate Real Symmetric",
        "%%MatrixMarket\tmatrix  coordinate\treal   sYmMeTrIc  "};
    size_t k;
    for (k = 0; k < sizeof(banners) / sizeof(banners[0]); k++) {
        char t[256];
        pz_sparse *A = NULL;
        snprintf(t, sizeof(t), "%s\n2 2 2\n1 1 1\n2 1 5\n", banners[k]);
        assert_int_equal(pz_mm_parse_sparse(c, "b.mtx", t, strlen(t), &A),
                         PZ_OK);
        assert_int_equal(A->symmetric, 1);
        assert_int_equal(A->p[1], 2);
        pz_sparse_free(c, &A);
    }
}

static void test_synthetic_rewrite_identical(void **state)
{
    /* the committed synthetic model (tests/data/synthetic, written by
     * generate.py with its own %.17g writer) reads, and writing it again
     * with its comment gives the same bytes */
    static const char *const files[] = {
        "tests/data/synthetic/reduce/A.mtx",
        "tests/data/synthetic/reduce/freq_hz.mtx",
        "tests/data/synthetic/reduce/truth/A.mtx",
        "tests/data/synthetic/design/Ac.mtx",
        "tests/data/synthetic/design/L.mtx"};
    pz_ctx *c = (pz_ctx *)*state;
    const char *dir = pz_test_tmpdir("synthetic");
    char out[4200], src[4200];
    size_t k;
    tmp_path(out, sizeof(out), dir, "re.mtx");
    for (k = 0; k < sizeof(files) / sizeof(files[0]); k++) {
        pz_mat *A = NULL;
        size_t len;
        char *text, *c0, *c1;
        snprintf(src, sizeof(src), "%s", pz_test_src(files[k]));
        assert_int_equal(pz_mm_read_dense(c, src, &A), PZ_OK);
        text = read_all(src, &len);
        c0 = strstr(text, "\n% ");             /* the one comment line */
        assert_non_null(c0);
        c0 += 3;
        c1 = strchr(c0, '\n');
        assert_non_null(c1);
        *c1 = '\0';
        assert_int_equal(pz_mm_write_dense(c, out, A, c0), PZ_OK);
        free(text);
        assert_same_files(src, out);
        pz_mat_free(c, &A);
    }
}

/* ---- pz_sparse operations ------------------------------------------- */

static void test_from_triplets(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    /* (1,0) given as (0,1) too: mirrored and summed in the symmetric one */
    static const int64_t ti[6] = {2, 0, 1, 2, 0, 1};
    static const int64_t tj[6] = {2, 1, 0, 2, 0, 1};
    static const double tx[6] = {1, 2, 3, 4, 5, 6};
    pz_sparse *G = NULL, *S = NULL;
    assert_int_equal(pz_sparse_from_triplets(c, 3, 3, 0, 6, ti, tj, tx, &G),
                     PZ_OK);
    /* general: (0,0)=5 (1,0)=3 (0,1)=2 (1,1)=6 (2,2)=1+4 */
    {
        static const int64_t p[4] = {0, 2, 4, 5}, i[5] = {0, 1, 0, 1, 2};
        static const double x[5] = {5, 3, 2, 6, 5};
        assert_memory_equal(G->p, p, sizeof(p));
        assert_memory_equal(G->i, i, sizeof(i));
        assert_memory_equal(G->x, x, sizeof(x));
    }
    assert_int_equal(pz_sparse_from_triplets(c, 3, 3, 1, 6, ti, tj, tx, &S),
                     PZ_OK);
    {
        static const int64_t p[4] = {0, 2, 3, 4}, i[4] = {0, 1, 1, 2};
        static const double x[4] = {5, 5, 6, 5};
        assert_memory_equal(S->p, p, sizeof(p));
        assert_memory_equal(S->i, i, sizeof(i));
        assert_memory_equal(S->x, x, sizeof(x));
    }
    pz_sparse_free(c, &G);
    pz_sparse_free(c, &S);
    pz_sparse_free(c, &G);                      /* NULL is fine */
}

static void test_from_triplets_bad_index(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    static const int64_t ti[2] = {0, 3}, tj[2] = {0, 0};
    static const double tx[2] = {1, 1};
    pz_sparse *A = NULL;
    int st = pz_sparse_from_triplets(c, 3, 3, 0, 2, ti, tj, tx, &A);
    assert_status_msg(c, st, PZ_ERR_INTERNAL, "triplet 1|(3, 0)");
    assert_null(A);
    pz_ctx_clear(c);
    st = pz_sparse_new(c, 2, 3, 0, 1, &A);
    assert_status_msg(c, st, PZ_ERR_INTERNAL, "square");
    assert_null(A);
}

static void test_gaxpy_and_to_dense(void **state)
{
    /* oracle: y0 + D x with D the dense expansion, in plain loops */
    pz_ctx *c = (pz_ctx *)*state;
    int sym;
    for (sym = 0; sym < 2; sym++) {
        pz_sparse *A = make_sparse(c, 13, sym ? 13 : 11, sym);
        pz_mat *D = NULL;
        double x[13], y[13], z[13];
        int i, j;
        int64_t k;
        assert_int_equal(pz_sparse_to_dense(c, A, &D), PZ_OK);
        /* the expansion: every stored (i,j), mirrored when symmetric */
        for (j = 0; j < A->n; j++)
            for (k = A->p[j]; k < A->p[j + 1]; k++) {
                assert_true(PZ_AT(D, A->i[k], j) == A->x[k]);
                if (sym) assert_true(PZ_AT(D, j, A->i[k]) == A->x[k]);
            }
        if (sym) assert_true(pz_mat_asymmetry(D) == 0.0);
        for (j = 0; j < A->n; j++) x[j] = 1.0 + 0.25 * j;
        for (i = 0; i < A->m; i++) y[i] = z[i] = (double)i - 3.0;
        pz_sparse_gaxpy(A, x, y);
        for (i = 0; i < A->m; i++) {
            for (j = 0; j < A->n; j++) z[i] += PZ_AT(D, i, j) * x[j];
            assert_close(y[i], z[i], 1e-14, 1e-12);
        }
        pz_sparse_free(c, &A);
        pz_mat_free(c, &D);
    }
}

/* ---- files: errors outside the content ------------------------------ */

static void test_read_missing_file(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    const char *dir = pz_test_tmpdir("missing");
    char path[4200];
    pz_sparse *A = NULL;
    pz_mat *D = NULL;
    int st;
    tmp_path(path, sizeof(path), dir, "nope.mtx");
    st = pz_mm_read_sparse(c, path, &A);
    assert_status_msg(c, st, PZ_ERR_INPUT, "nope.mtx|cannot open");
    assert_null(A);
    pz_ctx_clear(c);
    st = pz_mm_read_dense(c, dir, &D);
    assert_status_msg(c, st, PZ_ERR_INPUT, "missing|directory");
    assert_null(D);
}

static void test_file_error_names_path(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    const char *dir = pz_test_tmpdir("path_in_msg");
    char path[4200];
    pz_sparse *A = NULL;
    int st;
    tmp_path(path, sizeof(path), dir, "K.mtx");
    pz_test_write(path, HDR_C "2 2 2\n1 1 1\n2 3 1\n");
    st = pz_mm_read_sparse(c, path, &A);
    assert_status_msg(c, st, PZ_ERR_INPUT,
                      "pz_mm_read_sparse|K.mtx:4:|column index 3|1..2");
    assert_null(A);
}

static void test_write_nonfinite(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    const char *dir = pz_test_tmpdir("write_nan");
    char path[4200];
    struct stat sb;
    pz_mat *A = NULL;
    pz_sparse *S = NULL;
    static const int64_t ti[1] = {1}, tj[1] = {0};
    const double tx[1] = {INFINITY};
    int st;
    tmp_path(path, sizeof(path), dir, "nan.mtx");
    assert_int_equal(pz_mat_new(c, 2, 3, &A), PZ_OK);
    PZ_AT(A, 1, 2) = NAN;
    st = pz_mm_write_dense(c, path, A, NULL);
    assert_status_msg(c, st, PZ_ERR_NUMERIC, "nan.mtx|(2, 3)|not finite");
    assert_true(stat(path, &sb) != 0);               /* nothing written */
    pz_ctx_clear(c);
    assert_int_equal(pz_sparse_from_triplets(c, 2, 2, 0, 1, ti, tj, tx, &S),
                     PZ_OK);
    st = pz_mm_write_sparse(c, path, S, NULL);
    assert_status_msg(c, st, PZ_ERR_NUMERIC, "nan.mtx|(2, 1)|not finite");
    assert_true(stat(path, &sb) != 0);
    pz_mat_free(c, &A);
    pz_sparse_free(c, &S);
}

static void test_write_bad_path(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    const char *dir = pz_test_tmpdir("write_bad");
    char path[4200];
    pz_mat *A = NULL;
    int st;
    tmp_path(path, sizeof(path), dir, "no/such/dir/a.mtx");
    assert_int_equal(pz_mat_new(c, 1, 1, &A), PZ_OK);
    st = pz_mm_write_dense(c, path, A, NULL);
    assert_status_msg(c, st, PZ_ERR_IO, "a.mtx|cannot open for writing");
    pz_mat_free(c, &A);
}

static void test_write_invalid_csc(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    const char *dir = pz_test_tmpdir("write_csc");
    char path[4200];
    pz_sparse *A = NULL;
    int st;
    tmp_path(path, sizeof(path), dir, "a.mtx");
    assert_int_equal(pz_sparse_new(c, 3, 3, 2, 1, &A), PZ_OK);
    A->p[1] = A->p[2] = A->p[3] = 2;   /* column 0: rows 2, 1 (unsorted) */
    A->i[0] = 2;
    A->i[1] = 1;
    A->x[0] = A->x[1] = 1.0;
    st = pz_mm_write_sparse(c, path, A, NULL);
    assert_status_msg(c, st, PZ_ERR_INTERNAL, "a.mtx|unsorted");
    pz_sparse_free(c, &A);
}

/* ---- allocation failures -------------------------------------------- */

static int alloc_sparse_run(pz_ctx *c, void *data)
{
    const char *dir = (const char *)data;
    const char *t = HDR_S "% c\n4 4 5\n4 1 1e-3\n1 1 2\n3 3 3\n4 4 -4\n"
                    "4 2 0.5\n";
    char path[4200];
    pz_sparse *A = NULL, *B = NULL;
    pz_mat *D = NULL;
    int st;
    tmp_path(path, sizeof(path), dir, "s.mtx");
    st = pz_mm_parse_sparse(c, "s.mtx", t, strlen(t), &A);
    if (st != PZ_OK) goto done;
    st = pz_mm_write_sparse(c, path, A, "round trip");
    if (st != PZ_OK) goto done;
    st = pz_mm_read_sparse(c, path, &B);
    if (st != PZ_OK) goto done;
    st = pz_mm_read_any_dense(c, path, &D);
done:
    pz_sparse_free(c, &A);
    pz_sparse_free(c, &B);
    pz_mat_free(c, &D);
    return st;
}

static int alloc_dense_run(pz_ctx *c, void *data)
{
    const char *dir = (const char *)data;
    const char *t = HDR_A "2 2\n1\n2\n3\n4\n";
    static const int64_t ti[3] = {0, 1, 0}, tj[3] = {0, 1, 0};
    static const double tx[3] = {1, 2, 3};
    char path[4200];
    pz_mat *A = NULL, *B = NULL, *D = NULL;
    pz_sparse *S = NULL;
    int st;
    tmp_path(path, sizeof(path), dir, "a.mtx");
    st = pz_mm_parse_dense(c, "a.mtx", t, strlen(t), &A);
    if (st != PZ_OK) goto done;
    st = pz_mm_write_dense(c, path, A, NULL);
    if (st != PZ_OK) goto done;
    st = pz_mm_read_dense(c, path, &B);
    if (st != PZ_OK) goto done;
    st = pz_sparse_from_triplets(c, 2, 2, 0, 3, ti, tj, tx, &S);
    if (st != PZ_OK) goto done;
    st = pz_sparse_to_dense(c, S, &D);
done:
    pz_mat_free(c, &A);
    pz_mat_free(c, &B);
    pz_mat_free(c, &D);
    pz_sparse_free(c, &S);
    return st;
}

static void test_alloc_failures(void **state)
{
    char dir[4200];
    long n;
    (void)state;
    snprintf(dir, sizeof(dir), "%s", pz_test_tmpdir("alloc"));
    n = pz_test_alloc_loop(alloc_sparse_run, dir);
    assert_true(n > 10);
    n = pz_test_alloc_loop(alloc_dense_run, dir);
    assert_true(n > 8);
}

/* ---- malformed input: header ---------------------------------------- */

static void test_bad_empty_file(void **state)
{
    bad_dense(state, "", "bad.mtx:1:|missing header");
}

static void test_bad_no_header(void **state)
{
    bad_dense(state, "2 1\n1\n2\n", "bad.mtx:1:|missing header|'2'");
}

static void test_bad_header_after_blank_line(void **state)
{
    bad_sparse(state, "\n" HDR_C "1 1 0\n", "bad.mtx:1:|missing header");
}

static void test_bad_banner_word(void **state)
{
    bad_dense(state, "%%MatrixMarkets matrix array real general\n1 1\n1\n",
              "bad.mtx:1:|missing header|%%MatrixMarkets");
}

static void test_bad_header_incomplete(void **state)
{
    bad_dense(state, "%%MatrixMarket matrix array real\n1 1\n1\n",
              "bad.mtx:1:|incomplete header|4 words");
}

static void test_bad_header_trailing(void **state)
{
    bad_dense(state, "%%MatrixMarket matrix array real general extra\n1 1\n1\n",
              "bad.mtx:1:|trailing garbage|'extra'");
}

static void test_bad_object(void **state)
{
    bad_dense(state, "%%MatrixMarket vector array real general\n1 1\n1\n",
              "bad.mtx:1:|object|'vector'");
}

static void test_bad_format(void **state)
{
    bad_dense(state, "%%MatrixMarket matrix dense real general\n1 1\n1\n",
              "bad.mtx:1:|format|'dense'");
}

static void test_bad_field_complex(void **state)
{
    bad_sparse(state, "%%MatrixMarket matrix coordinate complex general\n"
                      "1 1 1\n1 1 1 0\n", "bad.mtx:1:|field|'complex'");
}

static void test_bad_field_pattern(void **state)
{
    bad_sparse(state, "%%MatrixMarket matrix coordinate pattern general\n"
                      "1 1 1\n1 1\n", "bad.mtx:1:|field|'pattern'");
}

static void test_bad_field_integer(void **state)
{
    bad_dense(state, "%%MatrixMarket matrix array integer general\n1 1\n1\n",
              "bad.mtx:1:|field|'integer'");
}

static void test_bad_symmetry_hermitian(void **state)
{
    bad_sparse(state, "%%MatrixMarket matrix coordinate real hermitian\n"
                      "1 1 1\n1 1 1\n", "bad.mtx:1:|symmetry|'hermitian'");
}

static void test_bad_symmetry_skew(void **state)
{
    bad_sparse(state, "%%MatrixMarket matrix coordinate real skew-symmetric\n"
                      "2 2 1\n2 1 1\n",
               "bad.mtx:1:|symmetry|'skew-symmetric'");
}

static void test_bad_dense_given_coordinate(void **state)
{
    bad_dense(state, HDR_C "1 1 1\n1 1 1\n", "bad.mtx:1:|'coordinate'|dense");
}

static void test_bad_sparse_given_array(void **state)
{
    bad_sparse(state, HDR_A "1 1\n1\n", "bad.mtx:1:|'array'|sparse");
}

/* ---- malformed input: size line ------------------------------------- */

static void test_bad_size_missing(void **state)
{
    bad_sparse(state, HDR_C "% only comments\n\n", "bad.mtx:3:|missing size line");
}

static void test_bad_size_not_integer(void **state)
{
    bad_dense(state, HDR_A "% c\n2 x\n1\n2\n",
              "bad.mtx:3:|bad size line|columns 'x'|not an integer");
}

static void test_bad_size_float(void **state)
{
    bad_sparse(state, HDR_C "2.0 2 1\n1 1 1\n",
               "bad.mtx:2:|bad size line|rows '2.0'|not an integer");
}

static void test_bad_size_too_few(void **state)
{
    bad_sparse(state, HDR_C "2 2\n1 1 1\n",
               "bad.mtx:2:|bad size line|'rows columns entries'|found 2");
}

static void test_bad_size_trailing(void **state)
{
    bad_dense(state, HDR_A "2 1 2\n1\n2\n",
              "bad.mtx:2:|bad size line|trailing garbage '2'");
}

static void test_bad_size_negative(void **state)
{
    bad_dense(state, HDR_A "-2 1\n", "bad.mtx:2:|negative rows -2");
}

static void test_bad_size_negative_entries(void **state)
{
    bad_sparse(state, HDR_C "2 2 -1\n", "bad.mtx:2:|negative entries -1");
}

static void test_bad_size_int_overflow(void **state)
{
    bad_dense(state, HDR_A "1 2147483648\n",
              "bad.mtx:2:|columns 2147483648|int range");
}

static void test_bad_size_int64_overflow(void **state)
{
    bad_sparse(state, HDR_C "2 2 99999999999999999999\n",
               "bad.mtx:2:|entries 99999999999999999999|overflows");
}

static void test_bad_size_too_many_entries(void **state)
{
    bad_sparse(state, HDR_C "2 2 5\n1 1 1\n", "bad.mtx:2:|5 entries|4 positions");
}

static void test_bad_symmetric_not_square(void **state)
{
    bad_sparse(state, HDR_S "3 2 1\n1 1 1\n", "bad.mtx:2:|square|3 x 2");
}

static void test_bad_symmetric_array_not_square(void **state)
{
    bad_dense(state, "%%MatrixMarket matrix array real symmetric\n2 3\n",
              "bad.mtx:2:|square|2 x 3");
}

/* ---- malformed input: counts ---------------------------------------- */

static void test_bad_dense_truncated(void **state)
{
    bad_dense(state, HDR_A "2 2\n1\n2\n3\n",
              "bad.mtx:5:|3 of the 4 values|truncated");
}

static void test_bad_dense_truncated_forged_size(void **state)
{
    /* a size line far beyond the file: refused without allocating it */
    bad_dense(state, HDR_A "2000000000 2000000000\n1\n",
              "bad.mtx:3:|1 of the 4000000000000000000 values|truncated");
}

static void test_bad_sparse_truncated(void **state)
{
    bad_sparse(state, HDR_C "3 3 3\n1 1 1\n2 2 2\n\n",
               "bad.mtx:5:|2 of the 3 entries|truncated");
}

static void test_bad_sparse_truncated_forged_size(void **state)
{
    bad_sparse(state, HDR_C "2000000000 2000000000 4000000000000000000\n"
                      "1 1 1\n",
               "bad.mtx:3:|1 of the 4000000000000000000 entries|truncated");
}

static void test_bad_dense_extra(void **state)
{
    bad_dense(state, HDR_A "2 1\n1\n2\n3\n", "bad.mtx:5:|extra value '3'");
}

static void test_bad_sparse_extra(void **state)
{
    bad_sparse(state, HDR_C "2 2 1\n1 1 1\n2 2 2\n",
               "bad.mtx:4:|extra entry|1 entries declared");
}

/* ---- malformed input: values ---------------------------------------- */

static void test_bad_comment_in_entries(void **state)
{
    /* NISTIR 5935 and scipy: comments only before the size line */
    bad_sparse(state, HDR_C "2 2 2\n1 1 1\n% a comment\n2 2 2\n",
               "bad.mtx:4:|comment line among the entries");
    bad_dense(state, HDR_A "2 1\n1\n2\n%end\n",
              "bad.mtx:5:|comment line among the entries");
}

static void test_bad_dense_non_numeric(void **state)
{
    bad_dense(state, HDR_A "2 1\n1\nabc\n",
              "bad.mtx:4:|value 2 (row 2, column 1)|'abc'|not a decimal");
}

static void test_bad_sparse_non_numeric(void **state)
{
    bad_sparse(state, HDR_C "2 2 2\n1 1 1\n2 2 1.5x\n",
               "bad.mtx:4:|entry 2: value '1.5x'|not a decimal");
}

static void test_bad_decimal_comma(void **state)
{
    bad_dense(state, HDR_A "1 1\n1,5\n", "bad.mtx:3:|value 1|'1,5'");
}

static void test_bad_hex_float(void **state)
{
    bad_dense(state, HDR_A "1 1\n0x1p-3\n", "bad.mtx:3:|value 1|'0x1p-3'");
}

static void test_bad_lone_sign(void **state)
{
    bad_sparse(state, HDR_C "1 1 1\n1 1 -\n", "bad.mtx:3:|entry 1: value '-'");
}

static void test_bad_embedded_nul(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    static const char t[] = HDR_A "1 1\n1\0" "5\n";
    pz_mat *A = NULL;
    int st = pz_mm_parse_dense(c, "bad.mtx", t, sizeof(t) - 1, &A);
    assert_status_msg(c, st, PZ_ERR_INPUT, "bad.mtx:3:|value 1|'1?5'");
    assert_null(A);
}

static void test_bad_dense_trailing_garbage(void **state)
{
    bad_dense(state, HDR_A "2 1\n1 2\n3\n",
              "bad.mtx:3:|trailing garbage '2'|value 1");
}

static void test_bad_sparse_trailing_garbage(void **state)
{
    bad_sparse(state, HDR_C "2 2 1\n1 1 1 7\n",
               "bad.mtx:3:|entry 1|trailing garbage '7'");
}

static void test_bad_sparse_missing_value(void **state)
{
    bad_sparse(state, HDR_C "2 2 1\n1 1\n",
               "bad.mtx:3:|entry 1|found 2 tokens|missing value");
}

static void test_bad_nan(void **state)
{
    static const char *const spell[] = {"nan", "NaN", "-nan", "+NAN",
                                        "nan(0x7ff)", "NaN(123)"};
    size_t k;
    for (k = 0; k < sizeof(spell) / sizeof(spell[0]); k++) {
        char t[256], w[128];
        snprintf(t, sizeof(t), "%s2 1\n1\n%s\n", HDR_A, spell[k]);
        snprintf(w, sizeof(w), "bad.mtx:4:|value 2|'%s'|not finite",
                 spell[k]);
        bad_dense(state, t, w);
        snprintf(t, sizeof(t), "%s2 1 1\n2 1 %s\n", HDR_C, spell[k]);
        snprintf(w, sizeof(w), "bad.mtx:3:|entry 1: value '%s'|not finite",
                 spell[k]);
        bad_sparse(state, t, w);
    }
}

static void test_bad_inf(void **state)
{
    static const char *const spell[] = {"inf", "-inf", "+Inf", "INF",
                                        "infinity", "-Infinity"};
    size_t k;
    for (k = 0; k < sizeof(spell) / sizeof(spell[0]); k++) {
        char t[256], w[128];
        snprintf(t, sizeof(t), "%s1 2\n%s\n0\n", HDR_A, spell[k]);
        snprintf(w, sizeof(w), "bad.mtx:3:|value 1|'%s'|not finite",
                 spell[k]);
        bad_dense(state, t, w);
        snprintf(t, sizeof(t), "%s2 2 1\n2 2 %s\n", HDR_S, spell[k]);
        snprintf(w, sizeof(w), "bad.mtx:3:|entry 1: value '%s'|not finite",
                 spell[k]);
        bad_sparse(state, t, w);
    }
}

static void test_bad_value_overflow(void **state)
{
    bad_dense(state, HDR_A "1 1\n1e309\n",
              "bad.mtx:3:|value 1|'1e309'|double range");
}

/* ---- malformed input: indices --------------------------------------- */

static void test_bad_index_zero(void **state)
{
    bad_sparse(state, HDR_C "3 3 1\n0 1 1\n",
               "bad.mtx:3:|entry 1: row index 0|1..3|1-based");
}

static void test_bad_index_row_range(void **state)
{
    bad_sparse(state, HDR_C "3 4 2\n1 1 1\n4 1 1\n",
               "bad.mtx:4:|entry 2: row index 4|out of range 1..3");
}

static void test_bad_index_column_range(void **state)
{
    bad_sparse(state, HDR_C "% c\n3 4 1\n1 5 1\n",
               "bad.mtx:4:|entry 1: column index 5|out of range 1..4");
}

static void test_bad_index_negative(void **state)
{
    bad_sparse(state, HDR_C "3 3 1\n1 -2 1\n",
               "bad.mtx:3:|column index -2|out of range");
}

static void test_bad_index_huge(void **state)
{
    bad_sparse(state, HDR_C "3 3 1\n123456789012345678901 1 1\n",
               "bad.mtx:3:|row index 123456789012345678901|out of range");
}

static void test_bad_index_not_integer(void **state)
{
    bad_sparse(state, HDR_C "3 3 1\n1.0 1 1\n",
               "bad.mtx:3:|row index '1.0'|not an integer");
}

static void test_bad_index_word(void **state)
{
    bad_sparse(state, HDR_C "3 3 1\n1 two 1\n",
               "bad.mtx:3:|column index 'two'|not an integer");
}

static void test_bad_symmetric_upper(void **state)
{
    bad_sparse(state, HDR_S "3 3 2\n1 1 1\n1 3 2\n",
               "bad.mtx:4:|entry 2: (1, 3)|above the diagonal|lower triangle");
}

static void test_bad_duplicate(void **state)
{
    bad_sparse(state, HDR_C "3 3 3\n1 1 1\n2 3 1\n2 3 5\n",
               "bad.mtx:5:|entry 3|duplicate entry (2, 3)|entry 2 on line 4");
}

static void test_bad_duplicate_unsorted(void **state)
{
    /* the duplicate is found after sorting: still both lines named */
    bad_sparse(state, HDR_S "3 3 4\n3 3 1\n2 1 1\n\n3 3 5\n1 1 2\n",
               "bad.mtx:6:|entry 3|duplicate entry (3, 3)|entry 1 on line 3");
}

int main(void)
{
#define T(f) cmocka_unit_test_setup_teardown(f, pz_test_ctx_setup, \
                                             pz_test_ctx_teardown)
    const struct CMUnitTest tests[] = {
        T(test_dense_golden_bytes),
        T(test_dense_extreme_bitexact),
        T(test_dense_roundtrip_random),
        T(test_dense_empty),
        T(test_dense_array_symmetric),
        T(test_sparse_roundtrip_general),
        T(test_sparse_roundtrip_symmetric),
        T(test_sparse_extreme_bitexact),
        T(test_sparse_golden_order),
        T(test_sparse_empty),
        T(test_sparse_unsorted_input),
        T(test_read_any_dense),
        T(test_scipy_style_file),
        T(test_banner_case_variants),
        T(test_lenient_forms),
        T(test_synthetic_rewrite_identical),
        T(test_from_triplets),
        T(test_from_triplets_bad_index),
        T(test_gaxpy_and_to_dense),
        T(test_read_missing_file),
        T(test_file_error_names_path),
        T(test_write_nonfinite),
        T(test_write_bad_path),
        T(test_write_invalid_csc),
        T(test_alloc_failures),
        T(test_bad_empty_file),
        T(test_bad_no_header),
        T(test_bad_header_after_blank_line),
        T(test_bad_banner_word),
        T(test_bad_header_incomplete),
        T(test_bad_header_trailing),
        T(test_bad_object),
        T(test_bad_format),
        T(test_bad_field_complex),
        T(test_bad_field_pattern),
        T(test_bad_field_integer),
        T(test_bad_symmetry_hermitian),
        T(test_bad_symmetry_skew),
        T(test_bad_dense_given_coordinate),
        T(test_bad_sparse_given_array),
        T(test_bad_size_missing),
        T(test_bad_size_not_integer),
        T(test_bad_size_float),
        T(test_bad_size_too_few),
        T(test_bad_size_trailing),
        T(test_bad_size_negative),
        T(test_bad_size_negative_entries),
        T(test_bad_size_int_overflow),
        T(test_bad_size_int64_overflow),
        T(test_bad_size_too_many_entries),
        T(test_bad_symmetric_not_square),
        T(test_bad_symmetric_array_not_square),
        T(test_bad_dense_truncated),
        T(test_bad_dense_truncated_forged_size),
        T(test_bad_sparse_truncated),
        T(test_bad_sparse_truncated_forged_size),
        T(test_bad_dense_extra),
        T(test_bad_sparse_extra),
        T(test_bad_comment_in_entries),
        T(test_bad_dense_non_numeric),
        T(test_bad_sparse_non_numeric),
        T(test_bad_decimal_comma),
        T(test_bad_hex_float),
        T(test_bad_lone_sign),
        T(test_bad_embedded_nul),
        T(test_bad_dense_trailing_garbage),
        T(test_bad_sparse_trailing_garbage),
        T(test_bad_sparse_missing_value),
        T(test_bad_nan),
        T(test_bad_inf),
        T(test_bad_value_overflow),
        T(test_bad_index_zero),
        T(test_bad_index_row_range),
        T(test_bad_index_column_range),
        T(test_bad_index_negative),
        T(test_bad_index_huge),
        T(test_bad_index_not_integer),
        T(test_bad_index_word),
        T(test_bad_symmetric_upper),
        T(test_bad_duplicate),
        T(test_bad_duplicate_unsorted),
    };
#undef T
    return cmocka_run_group_tests(tests, NULL, NULL);
}
