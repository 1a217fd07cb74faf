/* test_interrupt.c: interruption safety (issue 9).  The whole pipeline on
 * the tiny plate case is killed with SIGKILL at 50 random moments; after
 * each kill every stage folder that exists must verify against its
 * manifest (no stage can ever see a half-written or mixed folder), and a
 * re-run must produce artifacts byte-identical to an uninterrupted run,
 * with no stray <stage>.tmp folder left.  Even iterations start from an
 * empty artifact folder, odd ones re-run over a complete one with --force
 * (so the kill hits the folder swap of existing outputs too).  The kill
 * goes to the pipeline's process group: a helper program left running by a
 * kill of the parent alone could still write into a later run's folder.
 * Label long: about 50 pipeline runs. */
#include "pz_test.h"

#include <dirent.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "core/hash.h"
#include "core/stage.h"

static const char *const stages[] = {"fe", "reduce", "design", "codegen",
                                     "sim"};

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* Start the pipeline; returns the child's pid. */
static pid_t start(const char *out, int force)
{
    char bin[4096], cs[4096];
    pid_t pid;
    snprintf(bin, sizeof(bin), "%s/bin/piezoshell", getenv("PZ_BINARY_DIR"));
    snprintf(cs, sizeof(cs), "%s", pz_test_src("meshes/plate/plate.yaml"));
    pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        /* its own process group, so that a kill takes the helpers it
         * started (gmsh, cc, gnuplot) too, as Ctrl-C or a job kill does */
        setpgid(0, 0);
        freopen("/dev/null", "w", stdout);
        freopen("/dev/null", "w", stderr);
        if (force)
            execl(bin, bin, "-q", "run", cs, "-o", out, "--force",
                  (char *)NULL);
        else
            execl(bin, bin, "-q", "run", cs, "-o", out, (char *)NULL);
        _exit(127);
    }
    setpgid(pid, pid);   /* also here, so a kill right away finds it */
    return pid;
}

static int finish(pid_t pid)
{
    int ws = 0;
    assert_int_equal(waitpid(pid, &ws, 0), pid);
    return WIFEXITED(ws) ? WEXITSTATUS(ws) : -1;
}

/* Append "relpath hash\n" for every file below root/rel, sorted. */
static void listing(const char *root, const char *rel, char *buf,
                    size_t size)
{
    char dir[4096];
    struct dirent **ents = NULL;
    int n, k;
    snprintf(dir, sizeof(dir), "%s%s%s", root, rel[0] ? "/" : "", rel);
    n = scandir(dir, &ents, NULL, alphasort);
    assert_true(n >= 0);
    for (k = 0; k < n; k++) {
        char sub[4096], full[8300];
        struct stat sb;
        if (strcmp(ents[k]->d_name, ".") == 0 ||
            strcmp(ents[k]->d_name, "..") == 0) {
            free(ents[k]);
            continue;
        }
        snprintf(sub, sizeof(sub), "%s%s%s", rel, rel[0] ? "/" : "",
                 ents[k]->d_name);
        snprintf(full, sizeof(full), "%s/%s", root, sub);
        assert_int_equal(lstat(full, &sb), 0);
        if (S_ISDIR(sb.st_mode)) {
            listing(root, sub, buf, size);
        } else {
            pz_ctx c;
            uint64_t h = 0;
            char hex[PZ_HASH_HEX];
            size_t len = strlen(buf);
            pz_ctx_init(&c);
            assert_int_equal(pz_hash_file(&c, full, &h, NULL), PZ_OK);
            pz_hash_hex(h, hex);
            snprintf(buf + len, size - len, "%s %s\n", sub, hex);
        }
        free(ents[k]);
    }
    free(ents);
}

/* Every stage folder present verifies; no folder is half there. */
static void check_consistent(const char *out)
{
    size_t k;
    for (k = 0; k < sizeof(stages) / sizeof(stages[0]); k++) {
        char dir[4400];
        struct stat sb;
        snprintf(dir, sizeof(dir), "%s/%s", out, stages[k]);
        if (stat(dir, &sb) == 0) {
            pz_ctx c;
            pz_stage_in *in = NULL;
            pz_ctx_init(&c);
            if (pz_stage_open(&c, out, stages[k], &in) != PZ_OK)
                fail_msg("after a kill, %s does not verify: %s", dir, c.msg);
            pz_stage_in_free(&c, &in);
        }
    }
}

static void test_kill_points(void **state)
{
    static char ref[1 << 16], got[1 << 16];
    const char *root = pz_test_tmpdir("interrupt");
    char refdir[4200], out[4200];
    double t0, tref;
    int it, kills = 0;
    (void)state;
    snprintf(refdir, sizeof(refdir), "%s/ref", root);
    snprintf(out, sizeof(out), "%s/out", root);
    t0 = now();
    assert_int_equal(finish(start(refdir, 0)), 0);
    tref = now() - t0;
    ref[0] = '\0';
    listing(refdir, "", ref, sizeof(ref));
    assert_non_null(strstr(ref, "sim/metrics.yaml"));
    srand(20261213);
    for (it = 0; it < 50; it++) {
        double delay = tref * (double)rand() / (double)RAND_MAX;
        struct timespec ts;
        pid_t pid;
        int ws = 0;
        char cmd[4400];
        if (it % 2 == 0) {
            snprintf(cmd, sizeof(cmd), "rm -rf '%s'", out);
            assert_int_equal(system(cmd), 0);
        }
        pid = start(out, it % 2);
        ts.tv_sec = (time_t)delay;
        ts.tv_nsec = (long)((delay - (double)ts.tv_sec) * 1e9);
        nanosleep(&ts, NULL);
        kill(-pid, SIGKILL);
        assert_int_equal(waitpid(pid, &ws, 0), pid);
        if (WIFSIGNALED(ws)) kills++;
        check_consistent(out);
        /* re-run to completion: identical to the uninterrupted run */
        assert_int_equal(finish(start(out, 0)), 0);
        got[0] = '\0';
        listing(out, "", got, sizeof(got));
        if (strcmp(ref, got) != 0) {
            /* name the first file that differs */
            const char *a = ref, *b = got;
            while (*a && *a == *b) {
                a++;
                b++;
            }
            while (a > ref && a[-1] != '\n') a--;
            while (b > got && b[-1] != '\n') b--;
            fail_msg("iteration %d (kill after %.3f s): artifacts differ "
                     "from the uninterrupted run: ref '%.60s', got '%.60s'",
                     it, delay, a, b);
        }
    }
    /* most kills must have hit a running pipeline, or the test says
     * nothing */
    if (kills < 40) fail_msg("only %d of 50 kills hit a running pipeline",
                             kills);
    print_message("interrupt: 50 kill points (%d while running), reference "
                  "run %.2f s\n", kills, tref);
}

int main(void)
{
    const struct CMUnitTest tests[] = {cmocka_unit_test(test_kill_points)};
    return cmocka_run_group_tests(tests, NULL, NULL);
}
