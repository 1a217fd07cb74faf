/* test_stage.c: stage folders written atomically, verified on reading, and
 * re-run only when their input record changes (DESIGN.md "Artifacts").
 *
 * A toy stage "design" writes one file whose content is the case's design.R,
 * so that the driver's decisions can be checked: fresh -> skipped, section
 * changed -> re-run, unrelated section changed -> skipped, override ->
 * re-run.  Interruption: a child process is killed (SIGKILL) at each commit
 * point; the previous folder must be intact and readable afterwards. */
#include "pz_test.h"

#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "core/case.h"
#include "core/pipeline.h"
#include "core/stage.h"
#include "core/yaml.h"

static const pz_keydef toy_keys[] = {
    {"design.R", PZ_KEY_REAL, "V^-2", "10", 0, 1e300, 1, 0, "weight"},
    {"reduce.modes", PZ_KEY_INT, "", "3", 1, 1e6, 0, 0, "modes"},
};

static int toy_run(pz_ctx *c, const pz_case *cs, const char *outdir,
                   pz_stage_writer *w)
{
    double R = 0;
    char text[64], *p;
    int st = pz_case_real(c, cs, "design.R", &R);
    (void)outdir;
    if (st != PZ_OK) return st;
    snprintf(text, sizeof(text), "R = %.17g\n", R);
    p = pz_stage_path(c, w, "R.txt");
    if (p == NULL) return PZ_ERR_NOMEM;
    st = pz_write_file(c, p, text, strlen(text));
    pz_free(c, p);
    if (st == PZ_OK) st = pz_ymap_set_real(c, pz_stage_manifest(w), "data.R", R);
    return st;
}

static const char *const toy_sections[] = {"design", NULL};
static const pz_stage_def toy_stage = {
    "design", "toy", NULL, 1, toy_sections, NULL, toy_keys, 2, NULL, toy_run};

static pz_registry *reg;   /* the case getters keep a pointer to it */

static pz_case *load_case(pz_ctx *c, const char *path, const char *set)
{
    pz_case *cs = NULL;
    const char *sets[1];
    sets[0] = set;
    assert_int_equal(pz_case_load(c, path, sets, set ? 1 : 0, &cs), PZ_OK);
    if (reg == NULL) {
        assert_int_equal(pz_registry_new(c, &reg), PZ_OK);
        assert_int_equal(pz_registry_add(c, reg, "design", toy_keys, 1),
                         PZ_OK);
        assert_int_equal(pz_registry_add(c, reg, "reduce", toy_keys + 1, 1),
                         PZ_OK);
    }
    assert_true(pz_case_check(c, cs, reg) >= 0);
    pz_ctx_clear(c);
    return cs;
}

static void test_execute_and_freshness(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    const char *dir = pz_test_tmpdir("exec");
    char casep[4096], out[4096];
    pz_case *cs;
    pz_stage_in *in = NULL;
    int ran = -1;
    snprintf(casep, sizeof(casep), "%s/toy.yaml", dir);
    snprintf(out, sizeof(out), "%s/out", dir);
    pz_test_write(casep, "design: {R: 10}\nreduce: {modes: 3}\n");

    cs = load_case(c, casep, NULL);
    assert_status_msg(c, pz_stage_execute(c, &toy_stage, cs, out, 0, &ran), PZ_OK, "");
    assert_int_equal(ran, 1);
    assert_status_msg(c, pz_stage_execute(c, &toy_stage, cs, out, 0, &ran), PZ_OK, "");
    assert_int_equal(ran, 0);                 /* fresh: skipped */
    assert_status_msg(c, pz_stage_execute(c, &toy_stage, cs, out, 1, &ran), PZ_OK, "");
    assert_int_equal(ran, 1);                 /* forced */
    pz_case_free(c, &cs);

    /* an unrelated section and a comment change nothing */
    pz_test_write(casep, "# a comment\ndesign: {R: 10}\nreduce: {modes: 4}\n");
    cs = load_case(c, casep, NULL);
    assert_status_msg(c, pz_stage_execute(c, &toy_stage, cs, out, 0, &ran), PZ_OK, "");
    assert_int_equal(ran, 0);
    pz_case_free(c, &cs);

    /* the section the stage reads changed */
    pz_test_write(casep, "design: {R: 5}\nreduce: {modes: 4}\n");
    cs = load_case(c, casep, NULL);
    assert_status_msg(c, pz_stage_execute(c, &toy_stage, cs, out, 0, &ran), PZ_OK, "");
    assert_int_equal(ran, 1);
    pz_case_free(c, &cs);

    /* an override of that section */
    cs = load_case(c, casep, "design.R=7");
    assert_status_msg(c, pz_stage_execute(c, &toy_stage, cs, out, 0, &ran), PZ_OK, "");
    assert_int_equal(ran, 1);
    pz_case_free(c, &cs);

    assert_int_equal(pz_stage_open(c, out, "design", &in), PZ_OK);
    {
        double R = 0;
        assert_int_equal(pz_ynode_real(c, in->manifest,
                                       pz_stage_in_data(in, "R"), "R", &R),
                         PZ_OK);
        assert_close(R, 7.0, 0, 0);
    }
    pz_stage_in_free(c, &in);
    pz_registry_free(c, &reg);
}

/* Write a folder with one file through the writer. */
static void write_folder(pz_ctx *c, const char *out, const char *text)
{
    pz_stage_writer *w = NULL;
    char *p;
    assert_int_equal(pz_stage_begin(c, out, "fe", &w), PZ_OK);
    p = pz_stage_path(c, w, "K.mtx");
    assert_int_equal(pz_write_file(c, p, text, strlen(text)), PZ_OK);
    pz_free(c, p);
    p = pz_stage_path(c, w, "sub");
    mkdir(p, 0777);
    pz_free(c, p);
    p = pz_stage_path(c, w, "sub/A.mtx");
    assert_int_equal(pz_write_file(c, p, "a\n", 2), PZ_OK);
    pz_free(c, p);
    assert_int_equal(pz_stage_commit(c, &w, "toy", NULL), PZ_OK);
    assert_null(w);
}

static void test_tampered_refused(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    const char *dir = pz_test_tmpdir("tamper");
    char out[4096], f[4200];
    pz_stage_in *in = NULL;
    snprintf(out, sizeof(out), "%s", dir);
    write_folder(c, out, "first\n");
    assert_int_equal(pz_stage_open(c, out, "fe", &in), PZ_OK);
    pz_stage_in_free(c, &in);

    /* changed content */
    snprintf(f, sizeof(f), "%s/fe/sub/A.mtx", out);
    pz_test_write(f, "b\n");
    assert_status_msg(c, pz_stage_open(c, out, "fe", &in), PZ_ERR_INPUT,
                      "sub/A.mtx|does not match its manifest");
    assert_null(in);
    pz_ctx_clear(c);

    /* a file added by hand */
    write_folder(c, out, "first\n");
    snprintf(f, sizeof(f), "%s/fe/extra.mtx", out);
    pz_test_write(f, "x\n");
    assert_status_msg(c, pz_stage_open(c, out, "fe", &in), PZ_ERR_INPUT,
                      "extra.mtx|not listed");
    pz_ctx_clear(c);

    /* a listed file removed */
    write_folder(c, out, "first\n");
    snprintf(f, sizeof(f), "%s/fe/K.mtx", out);
    unlink(f);
    assert_status_msg(c, pz_stage_open(c, out, "fe", &in), PZ_ERR_INPUT,
                      "K.mtx|missing");
    pz_ctx_clear(c);

    /* no manifest at all, and the wrong stage's manifest */
    write_folder(c, out, "first\n");
    assert_status_msg(c, pz_stage_open(c, out, "reduce", &in), PZ_ERR_INPUT,
                      "no reduce stage output");
    pz_ctx_clear(c);
    snprintf(f, sizeof(f), "%s/fe", out);
    assert_status_msg(c, pz_stage_open_dir(c, f, "reduce", &in), PZ_ERR_INPUT,
                      "manifest of stage 'fe'|expected 'reduce'");
    pz_ctx_clear(c);
    snprintf(f, sizeof(f), "%s/fe/manifest.yaml", out);
    unlink(f);
    assert_status_msg(c, pz_stage_open(c, out, "fe", &in), PZ_ERR_INPUT,
                      "no manifest.yaml");
    pz_ctx_clear(c);
}

/* Kill a child at each commit point; the previous folder must survive. */
static void test_killed_mid_write(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    static const char *const points[] = {
        "commit:before-manifest", "commit:before-swap", "commit:after-swap"};
    const char *dir = pz_test_tmpdir("kill");
    char out[4096], f[4200];
    int k;
    snprintf(out, sizeof(out), "%s", dir);
    write_folder(c, out, "old\n");
    for (k = 0; k < 3; k++) {
        pid_t pid = fork();
        int ws = 0;
        pz_stage_in *in = NULL;
        char *text = NULL;
        size_t len = 0;
        assert_true(pid >= 0);
        if (pid == 0) {
            pz_ctx cc;
            pz_ctx_init(&cc);
            setenv("PIEZOSHELL_KILL_AT", points[k], 1);
            write_folder(&cc, out, "new\n");
            _exit(0);
        }
        assert_int_equal(waitpid(pid, &ws, 0), pid);
        assert_true(WIFSIGNALED(ws) && WTERMSIG(ws) == SIGKILL);
        /* the folder is complete: old before the swap, new after it */
        assert_int_equal(pz_stage_open(c, out, "fe", &in), PZ_OK);
        snprintf(f, sizeof(f), "%s/fe/K.mtx", out);
        assert_int_equal(pz_read_file(c, f, &text, &len), PZ_OK);
        assert_string_equal(text, k < 2 ? "old\n" : "new\n");
        pz_free(c, text);
        pz_stage_in_free(c, &in);
        /* the next run cleans up and succeeds */
        write_folder(c, out, "old\n");
        snprintf(f, sizeof(f), "%s/fe.tmp", out);
        assert_int_not_equal(access(f, F_OK), 0);
    }
}

static void test_manifest_deterministic(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    const char *dir = pz_test_tmpdir("determ");
    char out[4096], f[4200];
    char *a = NULL, *b = NULL;
    size_t la = 0, lb = 0;
    snprintf(out, sizeof(out), "%s", dir);
    write_folder(c, out, "same\n");
    snprintf(f, sizeof(f), "%s/fe/manifest.yaml", out);
    assert_int_equal(pz_read_file(c, f, &a, &la), PZ_OK);
    write_folder(c, out, "same\n");
    assert_int_equal(pz_read_file(c, f, &b, &lb), PZ_OK);
    assert_int_equal(la, lb);
    assert_memory_equal(a, b, la);
    assert_non_null(strstr(a, "K.mtx"));
    assert_non_null(strstr(a, "sub/A.mtx"));
    pz_free(c, a);
    pz_free(c, b);
}

typedef struct commit_data {
    char out[4096];
} commit_data;

static int commit_once(pz_ctx *c, void *data)
{
    commit_data *d = (commit_data *)data;
    pz_stage_writer *w = NULL;
    char *p = NULL;
    int st = pz_stage_begin(c, d->out, "fe", &w);
    if (st == PZ_OK) {
        p = pz_stage_path(c, w, "K.mtx");
        st = p ? pz_write_file(c, p, "k\n", 2) : PZ_ERR_NOMEM;
    }
    pz_free(c, p);
    if (st == PZ_OK) st = pz_stage_commit(c, &w, "toy", NULL);
    else pz_stage_abort(c, &w);
    if (st == PZ_OK) {
        pz_stage_in *in = NULL;
        st = pz_stage_open(c, d->out, "fe", &in);
        pz_stage_in_free(c, &in);
    }
    return st;
}

static void test_alloc_failures(void **state)
{
    commit_data d;
    (void)state;
    snprintf(d.out, sizeof(d.out), "%s", pz_test_tmpdir("alloc"));
    assert_true(pz_test_alloc_loop(commit_once, &d) > 10);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_execute_and_freshness,
                                        pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_tampered_refused,
                                        pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_killed_mid_write,
                                        pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_manifest_deterministic,
                                        pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test(test_alloc_failures),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
