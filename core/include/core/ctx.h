/* ctx.h: the piezoshell context -- status, messages, verbosity, allocation.
 *
 * Every host function takes a pz_ctx * as its first argument (CHOLMOD's
 * cholmod_common is the model).  The context carries
 *   - the status of the last failing call (0 ok, <0 error, >0 warning) and a
 *     one-line message "function: what, where" naming the file, line and item
 *     at fault when a user input is to blame;
 *   - the C source location where the error was raised (for developers);
 *   - an optional handler called on every error;
 *   - verbosity and an optional log sink (library code never prints);
 *   - allocation counters and a fault-injection hook: tests set fail_at = k to
 *     make the k-th allocation (0-based, counted from the last reset) fail.
 * All host allocation goes through pz_malloc and friends, and SuiteSparse is
 * routed through them as well (pz_suitesparse_install).
 */
#ifndef PZ_CTX_H
#define PZ_CTX_H

#include <stddef.h>
#include <stdarg.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Status codes.  Exit codes of the command: PZ_ERR_INPUT -> 2, other errors
 * -> 1, PZ_OK and warnings -> 0. */
enum {
    PZ_OK = 0,
    PZ_WARNING = 1,          /* completed, with a warning in ctx->warnings  */
    PZ_ERR_INTERNAL = -1,    /* a bug or an impossible state                 */
    PZ_ERR_INPUT = -2,       /* a user-supplied input is at fault, named     */
    PZ_ERR_NUMERIC = -3,     /* a numerical failure no single input explains */
    PZ_ERR_NOMEM = -4,       /* an allocation failed                         */
    PZ_ERR_IO = -5           /* the file system refused (not the content)    */
};

enum { PZ_MSG_LEN = 2048, PZ_WARN_LEN = 8192 };

typedef struct pz_ctx pz_ctx;

typedef void (*pz_error_handler)(const pz_ctx *c, void *data);
typedef void (*pz_log_sink)(int level, const char *line, void *data);

struct pz_ctx {
    int status;                 /* last error (<0), or warning (>0), or 0  */
    char msg[PZ_MSG_LEN];       /* "function: message" of the last error   */
    const char *src_func;       /* C function, file and line that raised it */
    const char *src_file;
    int src_line;
    char warnings[PZ_WARN_LEN]; /* warnings, one per line, oldest first     */
    pz_error_handler handler;   /* called after each error is recorded      */
    void *handler_data;
    int verbosity;              /* 0 quiet (-q), 1 normal, 2 verbose (-v)   */
    pz_log_sink log;            /* where pz_log lines go (NULL: dropped)    */
    void *log_data;
    /* allocation accounting */
    long alloc_count;           /* successful allocations since reset       */
    long fail_at;               /* fail the allocation with this index; -1 */
    long live_blocks;           /* blocks allocated and not yet freed       */
    size_t live_bytes;          /* bytes in live blocks                     */
    size_t peak_bytes;          /* maximum of live_bytes                    */
    /* memory budget (core/mem.h) */
    size_t mem_limit;           /* bytes this run may hold; 0: the machine's */
    size_t mem_approved;        /* sum of the estimates pz_mem_require passed */
};

/* Set every field to its default (status 0, verbosity 1, fail_at -1). */
void pz_ctx_init(pz_ctx *c);

/* Clear the status, message and warnings (the counters stay). */
void pz_ctx_clear(pz_ctx *c);

/* Record an error: status st (<0) and the message "func: <fmt...>".
 * Keeps the first error if one is already recorded (the root cause), unless
 * the new one is PZ_ERR_NOMEM.  Returns st, so that
 *     return PZ_ERROR(c, PZ_ERR_INPUT, "%s:%d: ...", file, line);
 * reads naturally. */
int pz_error_at(pz_ctx *c, int st, const char *func, const char *file,
                int line, const char *fmt, ...)
#ifdef __GNUC__
    __attribute__((format(printf, 6, 7)))
#endif
    ;
#define PZ_ERROR(c, st, ...) \
    pz_error_at((c), (st), __func__, __FILE__, __LINE__, __VA_ARGS__)

/* Append a warning line "func: <fmt...>" and set status to PZ_WARNING when it
 * was PZ_OK.  Returns PZ_WARNING. */
int pz_warn_at(pz_ctx *c, const char *func, const char *fmt, ...)
#ifdef __GNUC__
    __attribute__((format(printf, 3, 4)))
#endif
    ;
#define PZ_WARN(c, ...) pz_warn_at((c), __func__, __VA_ARGS__)

/* Log a line at level (1 normal, 2 verbose) through c->log when
 * c->verbosity >= level. */
void pz_log(pz_ctx *c, int level, const char *fmt, ...)
#ifdef __GNUC__
    __attribute__((format(printf, 3, 4)))
#endif
    ;

/* Exit code of the command for a status: 0, 1 or 2. */
int pz_exit_code(int status);

/* ---- allocation ------------------------------------------------------ */

/* Allocate n*size bytes (overflow-checked).  On failure records
 * PZ_ERR_NOMEM in c and returns NULL.  n == 0 allocates a minimal block.
 * Every block is counted in c (live_blocks, live_bytes). */
void *pz_malloc(pz_ctx *c, size_t n, size_t size);
void *pz_calloc(pz_ctx *c, size_t n, size_t size);
/* Resize p (NULL: allocate).  On failure p is untouched and NULL returned. */
void *pz_realloc(pz_ctx *c, void *p, size_t n, size_t size);
/* Free p (NULL is fine). */
void pz_free(pz_ctx *c, void *p);
/* Free *pp and set it to NULL. */
#define PZ_FREE(c, pp) do { pz_free((c), *(pp)); *(pp) = NULL; } while (0)
/* Copy of a NUL-terminated string, or NULL on failure (or s == NULL). */
char *pz_strdup(pz_ctx *c, const char *s);
/* printf into a new string. */
char *pz_asprintf(pz_ctx *c, const char *fmt, ...)
#ifdef __GNUC__
    __attribute__((format(printf, 2, 3)))
#endif
    ;

/* Route SuiteSparse's allocator (SuiteSparse_config) through c: every
 * CHOLMOD allocation is then counted in c and can be made to fail.  Call with
 * the context that will own the CHOLMOD objects; NULL routes to an internal
 * default context.  Thread-local. */
void pz_suitesparse_install(pz_ctx *c);

#ifdef __cplusplus
}
#endif
#endif /* PZ_CTX_H */
