/* fz_common.h: what the fuzz harnesses share (fuzz/fz_<target>.c).
 *
 * Each harness is one LLVMFuzzerTestOneInput(data, size) over one reader of
 * outside input.  Besides "no crash, no sanitizer report", every harness
 * checks the contract of the reader it drives, and calls fz_fail (abort)
 * when it is broken, so that libFuzzer keeps the input:
 *   - the status is PZ_OK, PZ_WARNING, PZ_ERR_INPUT or PZ_ERR_NOMEM (an
 *     input can be wrong; it cannot make a reader report an internal
 *     error or a numerical failure);
 *   - an error leaves a message (one line, "function: ...") and no output;
 *   - no PZ_ERR_NOMEM: the inputs are small, so running out of memory
 *     means the reader believed a count in the file (fz_check_peak
 *     catches the allocations that did succeed);
 *   - every block allocated through the context is freed (live_blocks 0);
 *   - per reader: round trips (write what was read, read it back: the same
 *     bits), the invariants of the result (CSC sorted, finite values).
 *
 * The same harness files build two ways (fuzz/CMakeLists.txt): as libFuzzer
 * programs (clang, -fsanitize=fuzzer,address,undefined), and, with the
 * entry point renamed to fz_entry_<target>, into the library that the
 * replay driver (fuzz/fz_replay.c) and the regression test
 * (tests/fuzz/test_replay.c) call with the normal compiler.
 */
#ifndef FZ_COMMON_H
#define FZ_COMMON_H

#include <stddef.h>
#include <stdint.h>

#include "core/ctx.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Fault injection for the replay test's allocation loop: when
 * fz_fail_at >= 0, the contexts of fz_ctx_begin fail their fz_fail_at-th
 * allocation (PZ_ERR_NOMEM is then allowed, leaks still are not), and
 * fz_injected tells afterwards whether that allocation was reached.
 * libFuzzer runs leave them alone (-1). */
extern long fz_fail_at;
extern int fz_injected;

/* The memory budget of the harnesses' contexts (ctx.mem_limit), well
 * below scripts/fuzz.sh's -malloc_limit_mb=1024 and -rss_limit_mb=2048,
 * and small enough that a valid input declaring the largest arrays the
 * budget allows (a 0 x 4e6 sparse matrix: 32 MB of column pointers,
 * written and read back) runs in well under the 10 s timeout under
 * ASan (with 256 MB, 0 x 20000020 timed out:
 * fuzz/regressions/mm_sparse/timeout-20000020-columns). */
#define FZ_MEM_LIMIT ((size_t)32 << 20)

/* A fresh context for one input (quiet; no log, memory budget
 * FZ_MEM_LIMIT). */
void fz_ctx_begin(pz_ctx *c);
/* Check the status contract (see above) and that nothing is left
 * allocated; 'what' names the call for the report.  Aborts on a breach. */
void fz_ctx_end(pz_ctx *c, int st, const char *what);
/* The memory contract: the peak of the blocks allocated through c stays
 * below factor * size + 1 MiB + c->mem_approved (the estimates that
 * passed the memory budget, core/mem.h) for an input of size bytes.  A reader that
 * allocates what a count in the file asks for, before it has seen the
 * data, breaks it (a 100-byte file must not take 8 GB). */
int fz_check_peak(const pz_ctx *c, size_t size, double factor,
                  const char *what);
/* Check only the status and message of st (no leak check). */
void fz_check_status(const pz_ctx *c, int st, const char *what);
/* Report a broken contract on stderr and abort(); returns only when the
 * report matches FZ_KNOWN (a known bug, see fz_common.c). */
void fz_fail(const char *fmt, ...)
#ifdef __GNUC__
    __attribute__((format(printf, 1, 2)))
#endif
    ;

/* Breaches matched by FZ_KNOWN so far (the replay test uses it to check
 * that a reproducer of an open bug still shows it). */
extern long fz_known_hits;

/* A private scratch folder for this process (created on first use under
 * $PZ_TEST_TMP, else $TMPDIR, else /tmp; removed at exit).  The returned
 * string is static. */
const char *fz_scratch(void);
/* Write len bytes to path (created or truncated).  Aborts on failure (the
 * scratch folder is ours: a failure there is the harness's, not the
 * reader's). */
void fz_write(const char *path, const void *buf, size_t len);
/* The same, returning -1 instead of aborting when path cannot be created
 * (a name the input uses both as a file and as a folder). */
int fz_write_try(const char *path, const void *buf, size_t len);
/* Remove everything below dir and dir itself (no symlinks followed). */
void fz_rmtree(const char *dir);

#ifdef __cplusplus
}
#endif
#endif /* FZ_COMMON_H */
