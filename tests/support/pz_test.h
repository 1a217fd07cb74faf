/* pz_test.h: shared helpers for the cmocka tests.
 *
 * Include after <stdarg.h>, <stddef.h>, <setjmp.h>, <stdint.h> and
 * <cmocka.h> (cmocka's required order); this header includes them itself.
 *
 *   assert_close(a, b, rtol, atol)  |a - b| <= atol + rtol * |b|, in double
 *                                    (cmocka 1.1.5 has only a float version)
 *   pz_test_ctx_setup / _teardown   a fresh pz_ctx per test in *state; the
 *                                    teardown fails the test on a leak
 *   pz_test_src(rel)                 path in the source tree (static buffer)
 *   pz_test_tmpdir(name)             a fresh empty folder for this test
 *   pz_test_write(path, text)        write a small file
 *   assert_status_msg(c, st, st_want, words)  status and words in c->msg
 */
#ifndef PZ_TEST_H
#define PZ_TEST_H

#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "core/ctx.h"

void pz_assert_close(double a, double b, double rtol, double atol,
                     const char *ea, const char *eb, const char *file,
                     int line);
#define assert_close(a, b, rtol, atol) \
    pz_assert_close((a), (b), (rtol), (atol), #a, #b, __FILE__, __LINE__)

void pz_assert_status_msg(const pz_ctx *c, int st, int want,
                          const char *words, const char *file, int line);
/* st must equal want, and every '|'-separated word of words must occur in
 * c->msg. */
#define assert_status_msg(c, st, want, words) \
    pz_assert_status_msg((c), (st), (want), (words), __FILE__, __LINE__)

int pz_test_ctx_setup(void **state);
int pz_test_ctx_teardown(void **state);

const char *pz_test_src(const char *rel);
const char *pz_test_tmpdir(const char *name);
void pz_test_write(const char *path, const char *text);

/* Run "env $PZ_BINARY_DIR/bin/piezoshell args" through the shell (env: ""
 * or assignments such as "PIEZOSHELL_MEM_LIMIT=2M"), stdout and stderr
 * into out (NUL-terminated, truncated at size - 1); the exit code, or -1
 * when the program did not exit normally. */
int pz_test_run_cli(const char *env, const char *args, char *out,
                    size_t size);

/* Run fn(c, data) with the k-th allocation failing for k = 0, 1, ... until
 * it succeeds; each failing run must return PZ_ERR_NOMEM (or another error)
 * and leak nothing; the final run must return PZ_OK.  Returns the number of
 * allocations the successful run made. */
long pz_test_alloc_loop(int (*fn)(pz_ctx *c, void *data), void *data);

#endif /* PZ_TEST_H */
