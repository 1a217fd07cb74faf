/* test_stage.c: the 'design' stage end to end on the synthetic model: a
 * case file with a design section, OUTDIR/reduce/ copied from
 * tests/data/synthetic/reduce, pz_stage_execute, then the artifacts
 * against the scipy design in tests/data/synthetic/design/ (1e-8), the
 * manifest data (T, frequencies, partition, exact tones), re-run skipping,
 * and case-file errors with their key and line. */
#include "pz_test.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/case.h"
#include "core/mm.h"
#include "core/pipeline.h"
#include "core/stage.h"
#include "core/yaml.h"
#include "design/stage.h"
#include "dsn_testutil.h"

static const char *const reduce_files[] = {
    "manifest.yaml", "A.mtx", "B.mtx", "C.mtx", "Cm.mtx", "D.mtx", "E.mtx",
    "F.mtx", "freq_hz.mtx", "truth/A.mtx", "truth/B.mtx", "truth/C.mtx",
    "truth/Cm.mtx", "truth/D.mtx", "truth/E.mtx", "truth/F.mtx",
    "truth/freq_hz.mtx", NULL};

static void copy_reduce(pz_ctx *c, const char *outdir)
{
    char src[1024], dst[1024];
    int i;
    snprintf(dst, sizeof(dst), "%s/reduce/truth", outdir);
    assert_int_equal(pz_mkdirs(c, dst), PZ_OK);
    for (i = 0; reduce_files[i] != NULL; i++) {
        char *buf = NULL;
        size_t len = 0;
        snprintf(src, sizeof(src), "%s",
                 pz_test_src("tests/data/synthetic/reduce"));
        strncat(src, "/", sizeof(src) - strlen(src) - 1);
        strncat(src, reduce_files[i], sizeof(src) - strlen(src) - 1);
        snprintf(dst, sizeof(dst), "%s/reduce/%s", outdir, reduce_files[i]);
        assert_int_equal(pz_read_file(c, src, &buf, &len), PZ_OK);
        assert_int_equal(pz_write_file(c, dst, buf, len), PZ_OK);
        pz_free(c, buf);
    }
}

static int run_case(pz_ctx *c, const char *dir, const char *text,
                    const char *const *ov, int nov, int *ran)
{
    char path[1024];
    pz_case *cs = NULL;
    pz_registry *reg = NULL;
    int st;
    snprintf(path, sizeof(path), "%s/synthetic.yaml", dir);
    pz_test_write(path, text);
    st = pz_case_load(c, path, ov, nov, &cs);
    if (st == PZ_OK) st = pz_registry_new(c, &reg);
    if (st == PZ_OK)
        st = pz_registry_add(c, reg, "design", dsn_stage.keys,
                             dsn_stage.nkeys);
    if (st == PZ_OK) st = pz_case_check(c, cs, reg);
    if (st >= 0) {
        char out[1024];
        snprintf(out, sizeof(out), "%s/out", dir);
        st = pz_stage_execute(c, &dsn_stage, cs, out, 0, ran);
    }
    pz_case_free(c, &cs);
    pz_registry_free(c, &reg);
    return st;
}

static const char *const case_paper =
    "design:\n"
    "  T: 1.0e-3\n"
    "  actuators: [A2R]\n"
    "  sensors: [S2L]\n"
    "  frequencies: [9.573, 23.333, 31.439]\n"
    "  Q: identity\n"
    "  R: 10\n"
    "  Qw: 1.0\n"
    "  Rv: 1.0e-6\n";

static void check_mat(pz_ctx *c, const char *dir, const char *name,
                      double tol)
{
    char p[1024], r[256];
    pz_mat *A = NULL, *B = NULL;
    snprintf(p, sizeof(p), "%s/out/design/%s", dir, name);
    snprintf(r, sizeof(r), "synthetic/design/%s", name);
    assert_int_equal(pz_mm_read_dense(c, p, &A), PZ_OK);
    B = dt_load(c, r);
    if (!(dt_reldiff(A, B) <= tol))
        print_error("%s: %.3g\n", name, dt_reldiff(A, B));
    assert_true(dt_reldiff(A, B) <= tol);
    pz_mat_free(c, &A);
    pz_mat_free(c, &B);
}

static void test_stage_paper(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    const char *dir = pz_test_tmpdir("stage_paper");
    char out[1024];
    pz_stage_in *in = NULL;
    const pz_ynode *n;
    int st, ran = 0;
    static const char *const names[] = {
        "Phi.mtx", "Gamma.mtx", "Eps.mtx", "Phi_a.mtx", "Gamma_a.mtx",
        "Phi_d.mtx", "Gamma_d.mtx", "L.mtx", "Lest.mtx", "Ac.mtx", "Bc.mtx",
        "Cc.mtx", "Dc.mtx", "Bcu.mtx", "P.mtx", "M.mtx", NULL};
    int i;
    snprintf(out, sizeof(out), "%s/out", dir);
    copy_reduce(c, out);
    st = run_case(c, dir, case_paper, NULL, 0, &ran);
    if (st != PZ_OK) print_error("%d: %s\n", st, c->msg);
    assert_int_equal(st, PZ_OK);
    assert_int_equal(ran, 1);
    for (i = 0; names[i] != NULL; i++) check_mat(c, dir, names[i], 1e-8);
    /* the manifest: verified by core, then the data codegen relies on */
    assert_int_equal(pz_stage_open(c, out, "design", &in), PZ_OK);
    n = pz_stage_in_data(in, "T");
    assert_non_null(n);
    assert_close(strtod(n->str, NULL), 1e-3, 0, 0);
    n = pz_stage_in_data(in, "frequencies");
    assert_non_null(n);
    assert_int_equal(n->n, 3);
    assert_close(strtod(n->vals[1]->str, NULL), 23.333, 0, 0);
    n = pz_stage_in_data(in, "partition.internal_model");
    assert_non_null(n);
    assert_string_equal(n->vals[0]->str, "6");
    assert_string_equal(n->vals[1]->str, "12");
    n = pz_stage_in_data(in, "tones");
    assert_non_null(n);
    assert_int_equal(n->n, 3);
    assert_string_equal(pz_ymap_get(n->vals[2], "states")->vals[0]->str,
                        "10");
    assert_close(strtod(pz_ymap_get(n->vals[0], "theta")->str, NULL),
                 2.0 * PI * 9.573e-3, 1e-15, 0);
    n = pz_stage_in_data(in, "inputs.y1");
    assert_non_null(n);
    assert_string_equal(n->str, "S2L [V]");
    n = pz_stage_in_data(in, "outputs.u1");
    assert_string_equal(n->str, "A2R [V]");
    assert_non_null(pz_stage_in_data(in, "lq.residual"));
    {
        char *p = NULL;
        assert_int_equal(pz_stage_in_path(c, in, "analysis.yaml", &p), PZ_OK);
        pz_free(c, p);
    }
    pz_stage_in_free(c, &in);
    /* unchanged inputs: skipped */
    st = run_case(c, dir, case_paper, NULL, 0, &ran);
    assert_int_equal(st, PZ_OK);
    assert_int_equal(ran, 0);
    /* an override re-runs it: the companion form, ill-conditioned */
    {
        static const char *const ov[1] = {"design.internal_model=companion"};
        st = run_case(c, dir, case_paper, ov, 1, &ran);
        if (st < 0) print_error("%s\n", c->msg);
        assert_int_equal(st, PZ_WARNING);
        assert_int_equal(ran, 1);
        assert_non_null(strstr(c->warnings, "significant digits"));
        pz_ctx_clear(c);
    }
}

static void test_stage_bad_case(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    const char *dir = pz_test_tmpdir("stage_bad");
    char out[1024];
    int ran = 0;
    snprintf(out, sizeof(out), "%s/out", dir);
    copy_reduce(c, out);
    /* T <= 0: refused by the key's range, with its line */
    assert_status_msg(c, run_case(c, dir,
                                  "design:\n  T: -1.0e-3\n  actuators: [A2R]\n"
                                  "  sensors: [S2L]\n  frequencies: [9.573]\n",
                                  NULL, 0, &ran),
                      PZ_ERR_INPUT, "design.T|:2:");
    pz_ctx_clear(c);
    /* an unknown channel */
    assert_status_msg(c, run_case(c, dir,
                                  "design:\n  actuators: [A2X]\n"
                                  "  sensors: [S2L]\n  frequencies: [9.573]\n",
                                  NULL, 0, &ran),
                      PZ_ERR_INPUT, "design.actuators|A2X");
    pz_ctx_clear(c);
    /* a tone above Nyquist (T = 10 ms: 50 Hz) */
    assert_status_msg(c, run_case(c, dir,
                                  "design:\n  T: 0.01\n  actuators: [A2R]\n"
                                  "  sensors: [S2L]\n  frequencies: [60]\n",
                                  NULL, 0, &ran),
                      PZ_ERR_INPUT, "Nyquist|design.frequencies[0]");
    pz_ctx_clear(c);
    /* a bad internal_model word, with its line */
    assert_status_msg(c, run_case(c, dir,
                                  "design:\n  actuators: [A2R]\n"
                                  "  sensors: [S2L]\n  frequencies: [9.573]\n"
                                  "  internal_model: modal\n",
                                  NULL, 0, &ran),
                      PZ_ERR_INPUT, "design.internal_model|:5:|rotation");
    pz_ctx_clear(c);
    /* R not positive definite as a list */
    assert_status_msg(c, run_case(c, dir,
                                  "design:\n  actuators: [A2R]\n"
                                  "  sensors: [S2L]\n  frequencies: [9.573]\n"
                                  "  R: [-1]\n",
                                  NULL, 0, &ran),
                      PZ_ERR_INPUT, "design.R|positive definite");
    pz_ctx_clear(c);
    /* a weight that is a word */
    assert_status_msg(c, run_case(c, dir,
                                  "design:\n  actuators: [A2R]\n"
                                  "  sensors: [S2L]\n  frequencies: [9.573]\n"
                                  "  R: heavy\n",
                                  NULL, 0, &ran),
                      PZ_ERR_INPUT, "design.R|heavy|identity, a number");
    pz_ctx_clear(c);
    /* no reduce folder */
    assert_int_equal(pz_rmtree(c, out), PZ_OK);
    assert_status_msg(c, run_case(c, dir, case_paper, NULL, 0, &ran),
                      PZ_ERR_INPUT, "reduce");
    pz_ctx_clear(c);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_stage_paper, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_stage_bad_case,
                                        pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
