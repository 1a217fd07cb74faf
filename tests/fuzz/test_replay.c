/* test_replay.c: every fuzz input kept in the repository runs through its
 * harness as a regression test (issue 9: "every crash found becomes a
 * regression test").
 *
 * For each target of fuzz/fz_targets.c: the seed and merged corpus
 * fuzz/corpus/<target>/ and the reproducers fuzz/regressions/<target>/
 * (a crash-*, timeout-* or oom-* file that scripts/fuzz.sh found, moved
 * there when the bug was fixed).  A harness aborts when its reader breaks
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

#include "fz_targets.h"

enum { FZ_MAX_TARGETS = 16 };

static size_t total_bytes;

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
        t->run(buf, len);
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
