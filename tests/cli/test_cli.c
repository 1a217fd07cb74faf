/* test_cli.c: the piezoshell command -- help, version, exit codes, one-line
 * messages naming what is wrong (issue 2: "a wrong subcommand or a missing
 * file exits 2 with a one-line message naming it"). */
#include "pz_test.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>

/* Run the program with args; capture stdout+stderr into out; return the
 * exit code. */
static int run(const char *args, char *out, size_t size)
{
    return pz_test_run_cli("", args, out, size);
}

static int count_lines(const char *s)
{
    int n = 0;
    for (; *s; s++)
        if (*s == '\n') n++;
    return n;
}

static void test_help_and_version(void **state)
{
    char out[65536];
    (void)state;
    assert_int_equal(run("--help", out, sizeof(out)), 0);
    assert_non_null(strstr(out, "usage: piezoshell"));
    assert_non_null(strstr(out, "exit codes"));
    assert_int_equal(run("--version", out, sizeof(out)), 0);
    assert_non_null(strstr(out, "piezoshell 0."));
    assert_int_equal(run("run --help", out, sizeof(out)), 0);
    assert_non_null(strstr(out, "usage: piezoshell run"));
    assert_int_equal(run("keys --help", out, sizeof(out)), 0);
    assert_int_equal(run("status --help", out, sizeof(out)), 0);
    assert_int_equal(run("check --help", out, sizeof(out)), 0);
}

static void test_wrong_subcommand(void **state)
{
    char out[65536];
    (void)state;
    assert_int_equal(run("frobnicate x.yaml", out, sizeof(out)), 2);
    assert_non_null(strstr(out, "unknown command 'frobnicate'"));
    assert_int_equal(count_lines(out), 1);
    assert_int_equal(run("--bogus", out, sizeof(out)), 2);
    assert_non_null(strstr(out, "unknown option '--bogus'"));
    assert_int_equal(run("check", out, sizeof(out)), 2);
    assert_non_null(strstr(out, "no case file given"));
    assert_int_equal(run("", out, sizeof(out)), 2);
}

static void test_missing_file(void **state)
{
    char out[65536];
    (void)state;
    assert_int_equal(run("check /nonexistent/case.yaml", out, sizeof(out)),
                     2);
    assert_non_null(strstr(out, "/nonexistent/case.yaml"));
    assert_int_equal(count_lines(out), 1);
    assert_int_equal(run("run /nonexistent/case.yaml", out, sizeof(out)), 2);
    assert_non_null(strstr(out, "/nonexistent/case.yaml"));
    assert_int_equal(count_lines(out), 1);
}

static void test_bad_case_named(void **state)
{
    char out[65536], path[4200], args[8400];
    const char *dir = pz_test_tmpdir("badcase");
    (void)state;
    snprintf(path, sizeof(path), "%s/bad.yaml", dir);
    pz_test_write(path, "design:\n  R: [1, 2\n");
    snprintf(args, sizeof(args), "check %s", path);
    assert_int_equal(run(args, out, sizeof(out)), 2);
    assert_non_null(strstr(out, "bad.yaml:"));
    snprintf(path, sizeof(path), "%s/unknown.yaml", dir);
    pz_test_write(path, "desgin:\n  R: 1\n");
    snprintf(args, sizeof(args), "check %s", path);
    assert_int_equal(run(args, out, sizeof(out)), 2);
    assert_non_null(strstr(out, "unknown.yaml:1:1"));
    assert_non_null(strstr(out, "design"));
}

/* docs/keys.md is generated from 'piezoshell keys' (scripts/gen-keys-doc.sh);
 * the two must agree, so that the documentation stays true to the code. */
static void test_keys_doc_current(void **state)
{
    static char out[1 << 20];
    char *doc = NULL, *start, *end;
    size_t len = 0;
    pz_ctx c;
    (void)state;
    pz_ctx_init(&c);
    assert_int_equal(run("keys", out, sizeof(out)), 0);
    {
        FILE *f = fopen(pz_test_src("docs/keys.md"), "rb");
        long n;
        assert_non_null(f);
        fseek(f, 0, SEEK_END);
        n = ftell(f);
        fseek(f, 0, SEEK_SET);
        doc = (char *)malloc((size_t)n + 1);
        assert_non_null(doc);
        len = fread(doc, 1, (size_t)n, f);
        doc[len] = '\0';
        fclose(f);
    }
    start = strstr(doc, "```\n");
    assert_non_null(start);
    start += 4;
    end = strstr(start, "```");
    assert_non_null(end);
    *end = '\0';
    if (strcmp(start, out) != 0) {
        free(doc);
        fail_msg("docs/keys.md is out of date: run scripts/gen-keys-doc.sh");
    }
    free(doc);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_help_and_version),
        cmocka_unit_test(test_wrong_subcommand),
        cmocka_unit_test(test_missing_file),
        cmocka_unit_test(test_bad_case_named),
        cmocka_unit_test(test_keys_doc_current),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
