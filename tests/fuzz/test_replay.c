/* test_replay.c: every fuzz input kept in the repository runs through its
 * harness as a regression test (issue 9: "every crash found becomes a
 * regression test").
 *
 * For each target of fuzz/fz_targets.c: the seed and merged corpus
 * fuzz/corpus/<target>/ and the reproducers fuzz/regressions/<target>/
 * (a crash-*, timeout-* or oom-* file that scripts/fuzz.sh found).  A
 * reproducer of an open bug is listed in fuzz/regressions/known.txt with
 * the words of its breach: it must still show them (expected failure),
 * and the test fails once it does not, until the line is removed.  A harness aborts when its reader breaks
 * its contract (fuzz/fz_common.h), so a test passes when every file ran.
 * Under the sanitizer build the same files run under ASan and UBSan.
 * Also checks that each target has seeds and that the corpus stays small
 * (under 4 MB in all: the repo carries it).  To find which file fails:
 *   build/bin/pz_fuzz_replay <target> fuzz/corpus/<target>  (prints each)
 */
#include "pz_test.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "fz_common.h"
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
            if (kw != NULL) {                /* an open bug: must show */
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
    struct CMUnitTest tests[FZ_MAX_TARGETS + 1];
    const fz_target *t;
    size_t n = 0;
    if (getenv("PZ_SOURCE_DIR") == NULL) {
        fprintf(stderr, "test_replay: PZ_SOURCE_DIR is not set (run it "
                        "through ctest)\n");
        return 1;
    }
    for (t = fz_targets; t->name != NULL && n < FZ_MAX_TARGETS; t++) {
        memset(&tests[n], 0, sizeof(tests[n]));
        tests[n].name = t->name;
        tests[n].test_func = test_target;
        tests[n].initial_state = (void *)(uintptr_t)t;
        n++;
    }
    memset(&tests[n], 0, sizeof(tests[n]));
    tests[n].name = "corpus_size";
    tests[n].test_func = test_corpus_size;
    n++;
    return _cmocka_run_group_tests("fuzz.replay", tests, n, NULL, NULL);
}
