/* fz_common.c: the checks and scratch files the fuzz harnesses share
 * (see fz_common.h). */
#include "fz_common.h"

#include <errno.h>
#include <ftw.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* FZ_KNOWN="words|other words": breaches whose report contains one of
 * these are known bugs, reported once on stderr and not aborted on, so
 * that a fuzzing session can get past a bug already filed (its
 * reproducer is in fuzz/regressions/, where the test still fails). */
static int fz_known(const char *report)
{
    const char *k = getenv("FZ_KNOWN"), *bar;
    if (k == NULL) return 0;
    while (*k != '\0') {
        char word[256];
        size_t n;
        bar = strchr(k, '|');
        n = bar ? (size_t)(bar - k) : strlen(k);
        if (n > 0 && n < sizeof(word)) {
            memcpy(word, k, n);
            word[n] = '\0';
            if (strstr(report, word) != NULL) return 1;
        }
        if (bar == NULL) break;
        k = bar + 1;
    }
    return 0;
}

long fz_known_hits;

void fz_fail(const char *fmt, ...)
{
    static int said;
    char report[4096];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(report, sizeof(report), fmt, ap);
    va_end(ap);
    if (fz_known(report)) {
        fz_known_hits++;
        if (!said++ && getenv("FZ_QUIET") == NULL) fprintf(stderr, "fuzz: known bug (FZ_KNOWN): %s\n",
                             report);
        return;
    }
    fprintf(stderr, "fuzz: contract broken: %s\n", report);
    abort();
}

long fz_fail_at = -1;
int fz_injected;

void fz_ctx_begin(pz_ctx *c)
{
    pz_ctx_init(c);
    c->verbosity = 0;
    c->log = NULL;
    c->fail_at = fz_fail_at;
    /* the memory budget (core/mem.h): what a reader may ask for after
     * checking it; below libFuzzer's -malloc_limit_mb */
    c->mem_limit = FZ_MEM_LIMIT;
}

/* FZ_VERBOSE=1 in the environment: print each checked status (to see
 * what a seed reaches; the replay driver is the usual way to run it). */
static int fz_verbose(void)
{
    static int v = -1;
    if (v < 0) v = getenv("FZ_VERBOSE") != NULL;
    return v;
}

void fz_check_status(const pz_ctx *c, int st, const char *what)
{
    if (fz_verbose())
        fprintf(stderr, "  %s: status %d%s%s\n", what, st,
                st < 0 ? ": " : "", st < 0 ? c->msg : "");
    if (st == PZ_ERR_NOMEM && c->fail_at < 0) {
        fz_fail("%s: out of memory on a small input (does the reader "
                "allocate what a count in the file asks for before reading "
                "the data?): %s", what, c->msg);
        return;                       /* tolerated (FZ_KNOWN) */
    }
    if (st != PZ_OK && st != PZ_WARNING && st != PZ_ERR_INPUT &&
        !(st == PZ_ERR_NOMEM && c->fail_at >= 0))
        fz_fail("%s: status %d (message: %s)", what, st, c->msg);
    if (st < 0) {
        if (c->msg[0] == '\0')
            fz_fail("%s: status %d without a message", what, st);
        if (strchr(c->msg, '\n') != NULL)
            fz_fail("%s: the message is not one line: %s", what, c->msg);
        if (c->status != st && c->status >= 0)
            fz_fail("%s: returned %d but the context holds %d (%s)", what,
                    st, c->status, c->msg);
    }
}

int fz_check_peak(const pz_ctx *c, size_t size, double factor,
                  const char *what)
{
    /* what the input's bytes justify, plus what the reader checked
     * against the memory budget first (core/mem.h: an estimate from the
     * file's declared sizes that passed pz_mem_require, at most
     * FZ_MEM_LIMIT: a valid 0 x 8000000 sparse matrix needs its 64 MB of
     * column pointers) */
    double limit = factor * (double)size + 1048576.0 +
                   (double)c->mem_approved;
    if (fz_verbose())
        fprintf(stderr, "  %s: peak %zu bytes for %zu input bytes\n", what,
                c->peak_bytes, size);
    if ((double)c->peak_bytes <= limit) return 0;
    fz_fail("%s: a %zu-byte input took %zu bytes at the peak (limit %.0f): "
            "the reader allocates what the file claims, not what it holds",
            what, size, c->peak_bytes, limit);
    return 1;                                /* a known bug: tolerated */
}

void fz_ctx_end(pz_ctx *c, int st, const char *what)
{
    if (c->fail_at >= 0 && c->alloc_count > c->fail_at) fz_injected = 1;
    fz_check_status(c, st, what);
    if (c->live_blocks != 0 || c->live_bytes != 0)
        fz_fail("%s: %ld blocks (%zu bytes) left allocated (status %d: %s)",
                what, c->live_blocks, c->live_bytes, st, c->msg);
}

static char fz_dir[4096];

static int fz_rm_one(const char *path, const struct stat *sb, int flag,
                     struct FTW *ftw)
{
    (void)sb;
    (void)flag;
    (void)ftw;
    remove(path);
    return 0;
}

void fz_rmtree(const char *dir)
{
    nftw(dir, fz_rm_one, 16, FTW_DEPTH | FTW_PHYS);
}

static void fz_cleanup(void)
{
    if (fz_dir[0] != '\0') fz_rmtree(fz_dir);
}

const char *fz_scratch(void)
{
    const char *base;
    char *p;
    if (fz_dir[0] != '\0') return fz_dir;
    base = getenv("PZ_TEST_TMP");
    if (base == NULL || base[0] == '\0') base = getenv("TMPDIR");
    if (base == NULL || base[0] == '\0') base = "/tmp";
    snprintf(fz_dir, sizeof(fz_dir), "%s", base);
    for (p = fz_dir + 1; ; p++) {            /* mkdir -p base */
        if (*p == '/' || *p == '\0') {
            char keep = *p;
            *p = '\0';
            if (mkdir(fz_dir, 0777) != 0 && errno != EEXIST)
                fz_fail("cannot create %s: %s", fz_dir, strerror(errno));
            *p = keep;
            if (keep == '\0') break;
        }
    }
    snprintf(fz_dir, sizeof(fz_dir), "%s/pzfuzz.XXXXXX", base);
    if (mkdtemp(fz_dir) == NULL)
        fz_fail("mkdtemp %s: %s", fz_dir, strerror(errno));
    atexit(fz_cleanup);
    return fz_dir;
}

int fz_write_try(const char *path, const void *buf, size_t len)
{
    FILE *f = fopen(path, "wb");
    int bad;
    if (f == NULL) return -1;
    bad = len > 0 && fwrite(buf, 1, len, f) != len;
    if (fclose(f) != 0) bad = 1;
    return bad ? -1 : 0;
}

void fz_write(const char *path, const void *buf, size_t len)
{
    FILE *f = fopen(path, "wb");
    if (f == NULL) fz_fail("cannot create %s: %s", path, strerror(errno));
    if (len > 0 && fwrite(buf, 1, len, f) != len)
        fz_fail("cannot write %s", path);
    if (fclose(f) != 0) fz_fail("cannot close %s", path);
}
