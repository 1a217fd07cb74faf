/* ctx.c: status, messages and the counting allocator of pz_ctx.
 *
 * Each block carries a 16-byte header holding its size, so that live bytes
 * and peaks are exact and pz_realloc/pz_free need no size argument (which
 * SuiteSparse's free and realloc hooks do not pass).  Failure injection:
 * when c->fail_at == c->alloc_count the allocation fails as malloc would.
 */
#include "core/ctx.h"

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <SuiteSparse_config.h>

typedef union pz_blk_hdr {
    size_t size;
    max_align_t align;   /* keep the payload maximally aligned */
} pz_blk_hdr;

void pz_ctx_init(pz_ctx *c)
{
    memset(c, 0, sizeof(*c));
    c->verbosity = 1;
    c->fail_at = -1;
}

void pz_ctx_clear(pz_ctx *c)
{
    c->status = PZ_OK;
    c->msg[0] = '\0';
    c->warnings[0] = '\0';
    c->src_func = NULL;
    c->src_file = NULL;
    c->src_line = 0;
}

/* Messages are one line: control characters that came from an input (a
 * key with a line break in it, say) are written as escapes, \n or \xNN. */
static void pz_msg_one_line(char *msg, size_t size)
{
    char tmp[PZ_MSG_LEN];
    size_t i, o = 0;
    int any = 0;
    for (i = 0; msg[i] != '\0'; i++)
        if ((unsigned char)msg[i] < 0x20 || msg[i] == 0x7f) any = 1;
    if (!any) return;
    for (i = 0; msg[i] != '\0' && o + 5 < sizeof(tmp); i++) {
        unsigned char ch = (unsigned char)msg[i];
        if (ch == '\n') {
            tmp[o++] = '\\';
            tmp[o++] = 'n';
        } else if (ch == '\t') {
            tmp[o++] = '\\';
            tmp[o++] = 't';
        } else if (ch < 0x20 || ch == 0x7f) {
            snprintf(tmp + o, 5, "\\x%02x", ch);
            o += 4;
        } else {
            tmp[o++] = (char)ch;
        }
    }
    tmp[o] = '\0';
    snprintf(msg, size, "%s", tmp);
}

int pz_error_at(pz_ctx *c, int st, const char *func, const char *file,
                int line, const char *fmt, ...)
{
    va_list ap;
    size_t k;
    if (c == NULL) return st;
    if (c->status < 0 && st != PZ_ERR_NOMEM) return st; /* keep root cause */
    c->status = st;
    c->src_func = func;
    c->src_file = file;
    c->src_line = line;
    snprintf(c->msg, sizeof(c->msg), "%s: ", func);
    k = strlen(c->msg);
    va_start(ap, fmt);
    vsnprintf(c->msg + k, sizeof(c->msg) - k, fmt, ap);
    va_end(ap);
    pz_msg_one_line(c->msg, sizeof(c->msg));
    if (c->handler != NULL) c->handler(c, c->handler_data);
    return st;
}

int pz_warn_at(pz_ctx *c, const char *func, const char *fmt, ...)
{
    va_list ap;
    size_t k;
    if (c == NULL) return PZ_WARNING;
    k = strlen(c->warnings);
    if (k + 2 < sizeof(c->warnings)) {
        char line[PZ_MSG_LEN];
        size_t n;
        snprintf(line, sizeof(line), "%s: ", func);
        n = strlen(line);
        va_start(ap, fmt);
        vsnprintf(line + n, sizeof(line) - n, fmt, ap);
        va_end(ap);
        pz_msg_one_line(line, sizeof(line));
        snprintf(c->warnings + k, sizeof(c->warnings) - k, "%s", line);
        k = strlen(c->warnings);
        if (k + 1 < sizeof(c->warnings)) {
            c->warnings[k] = '\n';
            c->warnings[k + 1] = '\0';
        }
    }
    if (c->status == PZ_OK) c->status = PZ_WARNING;
    return PZ_WARNING;
}

void pz_log(pz_ctx *c, int level, const char *fmt, ...)
{
    char line[1024];
    va_list ap;
    if (c == NULL || c->log == NULL || c->verbosity < level) return;
    va_start(ap, fmt);
    vsnprintf(line, sizeof(line), fmt, ap);
    va_end(ap);
    c->log(level, line, c->log_data);
}

int pz_exit_code(int status)
{
    if (status >= 0) return 0;
    return status == PZ_ERR_INPUT ? 2 : 1;
}

/* ---- allocation ------------------------------------------------------ */

static int pz_size_ok(size_t n, size_t size, size_t *bytes)
{
    if (size != 0 && n > (SIZE_MAX - sizeof(pz_blk_hdr)) / size) return 0;
    *bytes = n * size;
    return 1;
}

static void *pz_alloc_impl(pz_ctx *c, void *p, size_t n, size_t size,
                           int zero)
{
    size_t bytes, old = 0;
    pz_blk_hdr *h = NULL, *nh;
    if (!pz_size_ok(n, size, &bytes)) {
        PZ_ERROR(c, PZ_ERR_NOMEM, "allocation of %zu x %zu bytes overflows",
                 n, size);
        return NULL;
    }
    if (c != NULL && c->fail_at >= 0 && c->alloc_count == c->fail_at) {
        c->alloc_count++;     /* count the attempt, so k+1 can succeed */
        PZ_ERROR(c, PZ_ERR_NOMEM, "out of memory (%zu bytes, injected)",
                 bytes);
        return NULL;
    }
    if (p != NULL) {
        h = (pz_blk_hdr *)p - 1;
        old = h->size;
    }
    nh = (pz_blk_hdr *)realloc(h, sizeof(pz_blk_hdr) + bytes);
    if (nh == NULL) {
        PZ_ERROR(c, PZ_ERR_NOMEM, "out of memory (%zu bytes)", bytes);
        return NULL;
    }
    if (zero) memset(nh + 1, 0, bytes);
    nh->size = bytes;
    if (c != NULL) {
        c->alloc_count++;
        if (p == NULL) c->live_blocks++;
        c->live_bytes = c->live_bytes - old + bytes;
        if (c->live_bytes > c->peak_bytes) c->peak_bytes = c->live_bytes;
    }
    return nh + 1;
}

void *pz_malloc(pz_ctx *c, size_t n, size_t size)
{
    return pz_alloc_impl(c, NULL, n, size, 0);
}

void *pz_calloc(pz_ctx *c, size_t n, size_t size)
{
    return pz_alloc_impl(c, NULL, n, size, 1);
}

void *pz_realloc(pz_ctx *c, void *p, size_t n, size_t size)
{
    return pz_alloc_impl(c, p, n, size, 0);
}

void pz_free(pz_ctx *c, void *p)
{
    pz_blk_hdr *h;
    if (p == NULL) return;
    h = (pz_blk_hdr *)p - 1;
    if (c != NULL) {
        c->live_blocks--;
        c->live_bytes -= h->size;
    }
    free(h);
}

char *pz_strdup(pz_ctx *c, const char *s)
{
    size_t n;
    char *d;
    if (s == NULL) return NULL;
    n = strlen(s) + 1;
    d = (char *)pz_malloc(c, n, 1);
    if (d != NULL) memcpy(d, s, n);
    return d;
}

char *pz_asprintf(pz_ctx *c, const char *fmt, ...)
{
    va_list ap, aq;
    int n;
    char *s;
    va_start(ap, fmt);
    va_copy(aq, ap);
    n = vsnprintf(NULL, 0, fmt, aq);
    va_end(aq);
    if (n < 0) {
        va_end(ap);
        PZ_ERROR(c, PZ_ERR_INTERNAL, "bad format '%s'", fmt);
        return NULL;
    }
    s = (char *)pz_malloc(c, (size_t)n + 1, 1);
    if (s != NULL) vsnprintf(s, (size_t)n + 1, fmt, ap);
    va_end(ap);
    return s;
}

/* ---- SuiteSparse hooks ---------------------------------------------- */

static _Thread_local pz_ctx *pz_ss_ctx;
static pz_ctx pz_ss_default;          /* used before any install */
static int pz_ss_default_ready;

static pz_ctx *pz_ss_current(void)
{
    if (pz_ss_ctx != NULL) return pz_ss_ctx;
    if (!pz_ss_default_ready) {
        pz_ctx_init(&pz_ss_default);
        pz_ss_default_ready = 1;
    }
    return &pz_ss_default;
}

static void *pz_ss_malloc(size_t n) { return pz_malloc(pz_ss_current(), n, 1); }
static void *pz_ss_calloc(size_t n, size_t s)
{
    return pz_calloc(pz_ss_current(), n, s);
}
static void *pz_ss_realloc(void *p, size_t n)
{
    return pz_realloc(pz_ss_current(), p, n, 1);
}
static void pz_ss_free(void *p) { pz_free(pz_ss_current(), p); }

void pz_suitesparse_install(pz_ctx *c)
{
    pz_ss_ctx = c;
    SuiteSparse_config.malloc_func = pz_ss_malloc;
    SuiteSparse_config.calloc_func = pz_ss_calloc;
    SuiteSparse_config.realloc_func = pz_ss_realloc;
    SuiteSparse_config.free_func = pz_ss_free;
}
