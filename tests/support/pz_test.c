/* pz_test.c: shared test helpers (see pz_test.h). */
#include "pz_test.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <sys/stat.h>
#include <unistd.h>

void pz_assert_close(double a, double b, double rtol, double atol,
                     const char *ea, const char *eb, const char *file,
                     int line)
{
    double tol = atol + rtol * fabs(b);
    if (!(fabs(a - b) <= tol)) {
        print_error("%s = %.17g, %s = %.17g: |diff| = %.3g > tol %.3g\n", ea,
                    a, eb, b, fabs(a - b), tol);
        _fail(file, line);
    }
}

void pz_assert_status_msg(const pz_ctx *c, int st, int want,
                          const char *words, const char *file, int line)
{
    char buf[512];
    const char *p = words, *q;
    if (st != want) {
        print_error("status %d, wanted %d; message: %s\n", st, want, c->msg);
        _fail(file, line);
    }
    while (p != NULL && *p != '\0') {
        size_t n;
        q = strchr(p, '|');
        n = q ? (size_t)(q - p) : strlen(p);
        if (n >= sizeof(buf)) n = sizeof(buf) - 1;
        memcpy(buf, p, n);
        buf[n] = '\0';
        if (strstr(c->msg, buf) == NULL) {
            print_error("message lacks '%s': %s\n", buf, c->msg);
            _fail(file, line);
        }
        p = q ? q + 1 : NULL;
    }
}

int pz_test_ctx_setup(void **state)
{
    pz_ctx *c = (pz_ctx *)malloc(sizeof(pz_ctx));
    if (c == NULL) return -1;
    pz_ctx_init(c);
    pz_suitesparse_install(c);
    *state = c;
    return 0;
}

int pz_test_ctx_teardown(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    long live = c->live_blocks;
    size_t bytes = c->live_bytes;
    pz_suitesparse_install(NULL);
    free(c);
    if (live != 0) {
        print_error("leak: %ld blocks, %zu bytes still allocated\n", live,
                    bytes);
        return -1;
    }
    return 0;
}

const char *pz_test_src(const char *rel)
{
    static char buf[4096];
    const char *root = getenv("PZ_SOURCE_DIR");
    snprintf(buf, sizeof(buf), "%s/%s", root ? root : ".", rel);
    return buf;
}

static void pz_test_mkdirs(const char *path)
{
    char tmp[4096];
    size_t k;
    snprintf(tmp, sizeof(tmp), "%s", path);
    for (k = 1; tmp[k] != '\0'; k++) {
        if (tmp[k] == '/') {
            tmp[k] = '\0';
            mkdir(tmp, 0755);
            tmp[k] = '/';
        }
    }
    mkdir(tmp, 0755);
}

const char *pz_test_tmpdir(const char *name)
{
    static char buf[4096];
    char cmd[4200];
    const char *root = getenv("PZ_TEST_TMP");
    snprintf(buf, sizeof(buf), "%s/%s", root ? root : "/tmp/pz_test", name);
    snprintf(cmd, sizeof(cmd), "rm -rf '%s'", buf);
    if (system(cmd) != 0) fail_msg("cannot clear %s", buf);
    pz_test_mkdirs(buf);
    return buf;
}

void pz_test_write(const char *path, const char *text)
{
    FILE *f = fopen(path, "wb");
    if (f == NULL) fail_msg("cannot write %s: %s", path, strerror(errno));
    fputs(text, f);
    fclose(f);
}

int pz_test_run_cli(const char *env, const char *args, char *out,
                    size_t size)
{
    char cmd[8192];
    FILE *p;
    size_t n;
    int ws;
    const char *bin = getenv("PZ_BINARY_DIR");
    snprintf(cmd, sizeof cmd, "%s %s/bin/piezoshell %s 2>&1",
             env != NULL ? env : "", bin ? bin : ".", args);
    p = popen(cmd, "r");
    if (p == NULL) fail_msg("popen %s: %s", cmd, strerror(errno));
    n = fread(out, 1, size - 1, p);
    out[n] = '\0';
    ws = pclose(p);
    return WIFEXITED(ws) ? WEXITSTATUS(ws) : -1;
}

long pz_test_alloc_loop(int (*fn)(pz_ctx *c, void *data), void *data)
{
    long k;
    for (k = 0; k < 1000000; k++) {
        pz_ctx c;
        int st;
        pz_ctx_init(&c);
        pz_suitesparse_install(&c);
        c.fail_at = k;
        st = fn(&c, data);
        pz_suitesparse_install(NULL);
        if (c.live_blocks != 0)
            fail_msg("allocation %ld failing: %ld blocks leaked (status %d)",
                     k, c.live_blocks, st);
        if (st == PZ_OK) {
            if (c.alloc_count <= k)
                return c.alloc_count;   /* ran without reaching k */
            fail_msg("allocation %ld failed but the call returned PZ_OK", k);
        }
    }
    fail_msg("allocation loop did not terminate");
    return -1;
}
