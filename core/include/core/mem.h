/* mem.h: the memory budget of a run, checked before the big allocations.
 *
 * A case that needs more memory than the machine offers should be refused
 * with the estimate and the limit in the message (exit 2), before it
 * allocates, instead of thrashing or being killed by the OOM killer after
 * minutes (issue 9).  Each stage estimates what its big allocations need
 * from counts it knows before it makes them (the matrix sizes in a file's
 * header, the element counts of the mesh, CHOLMOD's symbolic analysis)
 * and calls pz_mem_require.
 *
 * The budget is the smallest of:
 *   - ctx->mem_limit when nonzero (set by a program embedding the library,
 *     and by the fuzz harnesses), minus the bytes live in the context;
 *   - the environment variable PIEZOSHELL_MEM_LIMIT (bytes, or with a
 *     suffix k, M, G, T: powers of 1024), minus the bytes live in the
 *     context: the way to run as if on a smaller machine;
 *   - MemAvailable of /proc/meminfo (what the kernel can give without
 *     swapping, Linux >= 3.14);
 *   - the cgroup's limit (v2 memory.max, else v1 memory.limit_in_bytes)
 *     minus its current usage, for a container or a systemd slice;
 *   - RLIMIT_AS (ulimit -v) minus the process's address space in use.
 * Sources that are absent or unlimited are skipped.
 */
#ifndef PZ_MEM_H
#define PZ_MEM_H

#include <stddef.h>
#include <stdint.h>

#include "core/ctx.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The budget: bytes available, and which source set it ("MemAvailable
 * (/proc/meminfo)", "PIEZOSHELL_MEM_LIMIT=2G", ...). */
typedef struct {
    uint64_t avail;
    char source[96];
} pz_mem_budget;

/* Fill *b from the sources above.  PZ_ERR_INPUT when PIEZOSHELL_MEM_LIMIT
 * is set but not a size; PZ_OK otherwise (with avail = UINT64_MAX and
 * source "no limit found" when no source answers).  Allocates nothing. */
int pz_mem_budget_get(pz_ctx *c, pz_mem_budget *b);

/* Parse a size: digits with an optional suffix k, M, G or T (case
 * insensitive, an optional trailing "B" or "iB"), powers of 1024.
 * Returns 0 and *bytes, or -1 when s is not such a size or overflows. */
int pz_mem_parse_size(const char *s, uint64_t *bytes);

/* Format bytes as "1.23 GB" (powers of 1024, three significant digits)
 * into buf (at least 16 bytes). */
const char *pz_mem_format(uint64_t bytes, char *buf, size_t size);

/* Check that need bytes fit in the budget.  what names the allocation and
 * what it is made of ("fe: K and M of plate.msh (12034 nodes, up to
 * 3.1e6 nonzeros)"), hint says what to change ("a coarser mesh:
 * geometry.lc").  On success adds need to ctx->mem_approved and returns
 * PZ_OK; otherwise PZ_ERR_INPUT with a message "<what> needs about X, more
 * than the Y available (<source>); <hint>".  Allocates nothing. */
int pz_mem_require_at(pz_ctx *c, const char *func, const char *file,
                      int line, uint64_t need, const char *what,
                      const char *hint);
/* The message is raised in the caller's name, as PZ_ERROR does. */
#define pz_mem_require(c, need, what, hint) \
    pz_mem_require_at((c), __func__, __FILE__, __LINE__, (need), (what), \
                      (hint))

#ifdef __cplusplus
}
#endif

#endif
