/* test_replay.c: every fuzz input kept in the repository runs through its
 * harness as a regression test (issue 9: "every crash found becomes a
 * regression test").
 *
 * For each target of fuzz/fz_targets.c: the seed and merged corpus
 * fuzz/corpus/<target>/ and the reproducers fuzz/regressions/<target>/
 * (a crash-*, timeout-* or oom-* file that scripts/fuzz.sh found).  A
 * reproducer of an open bug is listed in fuzz/regressions/known.txt with
 * the words of its breach: it must still show them (expected failure),
 * and the test fails once it does not, until the line is removed.  Words
 * "sanitizer: ..." mark a bug only ASan/UBSan see (undefined behaviour
 * that breaks no contract): in the sanitizer build the file must still
 * kill a forked child; in the plain build it just runs.  A harness aborts when its reader breaks
 * its contract (fuzz/fz_common.h), so a test passes when every file ran.
 * Under the sanitizer build the same files run under ASan and UBSan.
 * Then the k-th allocation loop over six corpus files of each target
 * (spread over the sizes up to 8 KiB): no leak and a valid status on
 * every allocation failure.  Also checks that each target has seeds and that the corpus stays small
 * (under 4 MB in all: the repo carries it).  To find which file fails:
 *   build/bin/pz_fuzz_replay <target> fuzz/corpus/<target>  (prints each)
 */
#include "pz_test.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "fz_common.h"

/* Built with ASan (PIEZOSHELL_SANITIZE adds it together with UBSan)? */
#if defined(__SANITIZE_ADDRESS__)
#define PZ_REPLAY_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define PZ_REPLAY_SANITIZED 1
#endif
#endif
#ifndef PZ_REPLAY_SANITIZED
#define PZ_REPLAY_SANITIZED 0
#endif
#include "fz_targets.h"

enum { FZ_MAX_TARGETS = 16 };

static size_t total_bytes;

/* The words of fuzz/regressions/known.txt for "<target>/<file>", or
 * NULL. */
static const char *known_words(const char *target, const char *file)
{
    static char line[2048], want[1024];
    char path[4096];
    FILE *f;
    snprintf(path, sizeof(path), "%s/fuzz/regressions/known.txt",
             getenv("PZ_SOURCE_DIR"));
    snprintf(want, sizeof(want), "%s/%s", target, file);
    f = fopen(path, "r");
    if (f == NULL) return NULL;
    while (fgets(line, sizeof(line), f) != NULL) {
        char *bar = strchr(line, '|'), *e;
        size_t n;
        if (line[0] == '#' || bar == NULL) continue;
        for (e = bar; e > line && (e[-1] == ' ' || e[-1] == '\t'); e--) { }
        n = (size_t)(e - line);
        if (n == strlen(want) && memcmp(line, want, n) == 0) {
            char *w = bar + 1;
            fclose(f);
            while (*w == ' ') w++;
            w[strcspn(w, "\r\n")] = '\0';
            return w;
        }
    }
    fclose(f);
    return NULL;
}

/* Every known word of a target ("w1|w2|..."), for the corpus replay: a
 * corpus input may show an open bug too. */
static const char *target_known(const char *target)
{
    static char all[4096], line[2048];
    char path[4096];
    size_t tl = strlen(target);
    FILE *f;
    snprintf(path, sizeof(path), "%s/fuzz/regressions/known.txt",
             getenv("PZ_SOURCE_DIR"));
    all[0] = '\0';
    f = fopen(path, "r");
    if (f == NULL) return all;
    while (fgets(line, sizeof(line), f) != NULL) {
        char *bar = strchr(line, '|'), *w;
        if (line[0] == '#' || bar == NULL || strncmp(line, target, tl) != 0 ||
            line[tl] != '/')
            continue;
        w = bar + 1;
        while (*w == ' ') w++;
        w[strcspn(w, "\r\n")] = '\0';
        if (strlen(all) + strlen(w) + 2 < sizeof(all)) {
            if (all[0] != '\0') strcat(all, "|");
            strcat(all, w);
        }
    }
    fclose(f);
    return all;
}

static int replay_dir(const fz_target *t, const char *kind, size_t *bytes)
{
    char dir[4096], **paths = NULL;
    int k, n = 0;
    snprintf(dir, sizeof(dir), "%s/fuzz/%s/%s", getenv("PZ_SOURCE_DIR"),
             kind, t->name);
    assert_int_equal(fz_list_dir(dir, &paths, &n), 0);
    for (k = 0; k < n; k++) {
        uint8_t *buf = NULL;
        size_t len = 0;
        if (fz_read_file(paths[k], &buf, &len) != 0)
            fail_msg("cannot read %s", paths[k]);
        {
            const char *base = strrchr(paths[k], '/') + 1;
            const char *kw = strcmp(kind, "regressions") == 0
                                 ? known_words(t->name, base)
                                 : NULL;
            if (kw != NULL && strncmp(kw, "sanitizer:", 10) == 0) {
                /* an open bug only a sanitizer sees: in a sanitizer build
                 * it must still kill a child running it; in a plain build
                 * it runs like any input */
#if PZ_REPLAY_SANITIZED
                pid_t pid;
                int ws = 0;
                fflush(NULL);
                pid = fork();
                if (pid == 0) {
                    t->run(buf, len);
                    _exit(0);
                }
                assert_true(pid > 0);
                waitpid(pid, &ws, 0);
                if (WIFEXITED(ws) && WEXITSTATUS(ws) == 0)
                    fail_msg("%s runs clean under the sanitizers now: the "
                             "bug '%s' is fixed; remove its line from "
                             "fuzz/regressions/known.txt", paths[k], kw);
                print_message("fuzz.replay: %s: open bug, still shown "
                              "under the sanitizers (%s)\n", paths[k], kw);
#else
                t->run(buf, len);
#endif
            } else if (kw != NULL) {         /* an open bug: must show */
                long before = fz_known_hits;
                setenv("FZ_KNOWN", kw, 1);
                setenv("FZ_QUIET", "1", 1);
                t->run(buf, len);
                unsetenv("FZ_KNOWN");
                if (fz_known_hits == before)
                    fail_msg("%s no longer breaks '%s': the bug is fixed; "
                             "remove its line from fuzz/regressions/"
                             "known.txt", paths[k], kw);
                print_message("fuzz.replay: %s: open bug, still shown "
                              "(%s)\n", paths[k], kw);
            } else if (strcmp(kind, "corpus") == 0 &&
                       target_known(t->name)[0] != '\0') {
                setenv("FZ_KNOWN", target_known(t->name), 1);
                setenv("FZ_QUIET", "1", 1);
                t->run(buf, len);
                unsetenv("FZ_KNOWN");
            } else {
                t->run(buf, len);
            }
        }
        *bytes += len;
        free(buf);
        free(paths[k]);
    }
    free(paths);
    return n;
}

static void test_target(void **state)
{
    const fz_target *t = (const fz_target *)*state;
    size_t bytes = 0;
    int seeds = replay_dir(t, "corpus", &bytes);
    int regressions = replay_dir(t, "regressions", &bytes);
    print_message("fuzz.replay: %s: %d corpus files, %d regressions, "
                  "%zu bytes\n", t->name, seeds, regressions, bytes);
    if (seeds == 0)
        fail_msg("fuzz/corpus/%s/ has no seeds (fuzz/make_seeds.sh)",
                 t->name);
    total_bytes += bytes;
}

/* The k-th allocation loop (CHOLMOD's test habit) over corpus files of
 * each target, spread over the sizes: the k-th allocation through the
 * context fails, for k = 0, 1, ... until the input runs without reaching
 * it; every run must end with a valid status and nothing left allocated
 * (the harness checks both). */
typedef struct sized { size_t size; char *path; } sized;

static int sized_cmp(const void *a, const void *b)
{
    const sized *x = (const sized *)a, *y = (const sized *)b;
    return x->size < y->size ? -1 : x->size > y->size;
}

static void test_alloc_failures(void **state)
{
    enum { FILES = 6, MAX_SIZE = 8192, MAX_K = 100000 };
    const fz_target *t = (const fz_target *)*state;
    char dir[4096], **paths = NULL;
    sized *v;
    int k, n = 0, m = 0, f, done = 0;
    long runs = 0;
    snprintf(dir, sizeof(dir), "%s/fuzz/corpus/%s", getenv("PZ_SOURCE_DIR"),
             t->name);
    assert_int_equal(fz_list_dir(dir, &paths, &n), 0);
    v = (sized *)calloc((size_t)n + 1, sizeof(*v));
    assert_non_null(v);
    for (k = 0; k < n; k++) {           /* files up to MAX_SIZE, by size */
        struct stat sb;
        if (stat(paths[k], &sb) == 0 && sb.st_size <= MAX_SIZE) {
            v[m].size = (size_t)sb.st_size;
            v[m++].path = paths[k];
        }
    }
    qsort(v, (size_t)m, sizeof(*v), sized_cmp);
    if (target_known(t->name)[0] != '\0') {
        setenv("FZ_KNOWN", target_known(t->name), 1);
        setenv("FZ_QUIET", "1", 1);
    }
    for (f = 0; f < FILES && m > 0; f++) {   /* spread over the sizes */
        const char *path = v[(int)(((double)f + 0.5) * m / FILES)].path;
        uint8_t *buf = NULL;
        size_t len = 0;
        long kk;
        if (fz_read_file(path, &buf, &len) != 0)
            fail_msg("cannot read %s", path);
        for (kk = 0; kk < MAX_K; kk++) {
            fz_fail_at = kk;
            fz_injected = 0;
            t->run(buf, len);
            runs++;
            if (!fz_injected) break;
        }
        fz_fail_at = -1;
        free(buf);
        if (kk == MAX_K)
            fail_msg("%s: more than %d allocations", path, (int)MAX_K);
        done++;
    }
    unsetenv("FZ_KNOWN");
    for (k = 0; k < n; k++) free(paths[k]);
    free(paths);
    free(v);
    print_message("fuzz.replay: %s: allocation-failure loop over %d files, "
                  "%ld runs\n", t->name, done, runs);
}

static void test_corpus_size(void **state)
{
    (void)state;
    /* runs last: the sum over all targets */
    if (total_bytes > (size_t)4 << 20)
        fail_msg("the fuzz corpus holds %zu bytes: minimize it "
                 "(scripts/fuzz.sh merges with -merge=1)", total_bytes);
}

int main(void)
{
    struct CMUnitTest tests[2 * FZ_MAX_TARGETS + 1];
    static char names[FZ_MAX_TARGETS][64];
    const fz_target *t;
    size_t n = 0;
    if (getenv("PZ_SOURCE_DIR") == NULL) {
        fprintf(stderr, "test_replay: PZ_SOURCE_DIR is not set (run it "
                        "through ctest)\n");
        return 1;
    }
    for (t = fz_targets; t->name != NULL && n < 2 * FZ_MAX_TARGETS; t++) {
        memset(&tests[n], 0, sizeof(tests[n]));
        tests[n].name = t->name;
        tests[n].test_func = test_target;
        tests[n].initial_state = (void *)(uintptr_t)t;
        n++;
        snprintf(names[n / 2], sizeof(names[0]), "%s_alloc_failures",
                 t->name);
        memset(&tests[n], 0, sizeof(tests[n]));
        tests[n].name = names[n / 2];
        tests[n].test_func = test_alloc_failures;
        tests[n].initial_state = (void *)(uintptr_t)t;
        n++;
    }
    memset(&tests[n], 0, sizeof(tests[n]));
    tests[n].name = "corpus_size";
    tests[n].test_func = test_corpus_size;
    n++;
    return _cmocka_run_group_tests("fuzz.replay", tests, n, NULL, NULL);
}
