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
#include "core/hash.h"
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
    /* the truth check ran and passed (synthetic truth: 20 modes) */
    n = pz_stage_in_data(in, "truth.stable");
    assert_non_null(n);
    assert_string_equal(n->str, "true");
    n = pz_stage_in_data(in, "truth.modes");
    assert_non_null(n);
    assert_string_equal(n->str, "20");
    n = pz_stage_in_data(in, "truth.spectral_radius");
    assert_non_null(n);
    assert_true(strtod(n->str, NULL) < 1.0);
    pz_stage_in_free(c, &in);
    /* unchanged inputs: skipped */
    st = run_case(c, dir, case_paper, NULL, 0, &ran);
    assert_int_equal(st, PZ_OK);
    assert_int_equal(ran, 0);
    /* an override re-runs it: the companion form, ill-conditioned; its
     * gain (Q = I in companion coordinates) spills over on the synthetic
     * truth (radius 1.50357 at 147.3 Hz with scipy's gain,
     * bench/design/spillover_oracle.py): refused, and kept with 'warn' */
    {
        static const char *const ov[2] = {"design.internal_model=companion",
                                          "design.truth_check=warn"};
        assert_status_msg(c, run_case(c, dir, case_paper, ov, 1, &ran),
                          PZ_ERR_INPUT, "truth model|spectral radius 1.5035|"
                          "147.3");
        pz_ctx_clear(c);
        st = run_case(c, dir, case_paper, ov, 2, &ran);
        if (st < 0) print_error("%s\n", c->msg);
        assert_int_equal(st, PZ_WARNING);
        assert_int_equal(ran, 1);
        assert_non_null(strstr(c->warnings, "significant digits"));
        assert_non_null(strstr(c->warnings, "destabilizes the truth model"));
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

/* The truth check (design.truth_check) at the stage: a design built to
 * spill over -- the paper's A2R/S2L design with a 100x too optimistic
 * sensor noise (Rv = 1e-8 V^2: an estimator bandwidth that reaches the
 * synthetic truth's modes at 37.8-48.9 Hz), radius 1.00144 at 49.4 Hz by an
 * independent scipy evaluation (bench/design/spillover_oracle.py) -- is
 * refused with exit 2 and a message naming the radius, the frequency and
 * the remedies; 'warn' keeps it with a warning and records it; 'off' does
 * not look; a larger Rv (option b of docs/design.md) makes it stable. */
static void test_stage_truth_check(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    const char *dir = pz_test_tmpdir("stage_truth");
    char out[1024];
    pz_stage_in *in = NULL;
    const pz_ynode *n;
    int st, ran = 0;
    static const char *const ov_rv[1] = {"design.Rv=1.0e-8"};
    static const char *const ov_warn[2] = {"design.Rv=1.0e-8",
                                           "design.truth_check=warn"};
    static const char *const ov_off[2] = {"design.Rv=1.0e-8",
                                          "design.truth_check=off"};
    static const char *const ov_bad[1] = {"design.truth_check=maybe"};
    snprintf(out, sizeof(out), "%s/out", dir);
    copy_reduce(c, out);
    assert_status_msg(c, run_case(c, dir, case_paper, ov_rv, 1, &ran),
                      PZ_ERR_INPUT,
                      "design.truth_check|destabilizes the truth model|"
                      "spectral radius 1.00144|pole pair at 49.38|20 modes|spillover|"
                      "reduce.modes|design.Rv|design.Qw|design.sensors [S2L]|"
                      "warn");
    pz_ctx_clear(c);
    st = run_case(c, dir, case_paper, ov_warn, 2, &ran);
    if (st < 0) print_error("%s\n", c->msg);
    assert_int_equal(st, PZ_WARNING);
    assert_int_equal(ran, 1);
    assert_non_null(strstr(c->warnings, "destabilizes the truth model"));
    pz_ctx_clear(c);
    assert_int_equal(pz_stage_open(c, out, "design", &in), PZ_OK);
    n = pz_stage_in_data(in, "truth.stable");
    assert_non_null(n);
    assert_string_equal(n->str, "false");
    n = pz_stage_in_data(in, "truth.spectral_radius");
    assert_non_null(n);
    assert_close(strtod(n->str, NULL), 1.001440, 0, 2e-6);
    n = pz_stage_in_data(in, "truth.worst_pole_freq_hz");
    assert_non_null(n);
    assert_close(strtod(n->str, NULL), 49.4, 0, 0.05);
    pz_stage_in_free(c, &in);
    st = run_case(c, dir, case_paper, ov_off, 2, &ran);
    assert_int_equal(st, PZ_OK);
    assert_int_equal(pz_stage_open(c, out, "design", &in), PZ_OK);
    n = pz_stage_in_data(in, "truth.checked");
    assert_non_null(n);
    assert_string_equal(n->str, "false");
    pz_stage_in_free(c, &in);
    /* the paper's Rv = 1e-6 (a lower estimator bandwidth) is stable */
    assert_int_equal(run_case(c, dir, case_paper, NULL, 0, &ran), PZ_OK);
    assert_status_msg(c, run_case(c, dir, case_paper, ov_bad, 1, &ran),
                      PZ_ERR_INPUT, "design.truth_check|maybe|error, warn");
    pz_ctx_clear(c);
}

/* a feedthrough D between the chosen channels (issue 5, item 2) through
 * the stage: reduce/D.mtx(S2L, A2R) = 5e-4 (the manifest's hash renewed,
 * so that core verifies the folder), then design/ has the held-input
 * augmentation recorded: nx_plant 7 = 6 + 1, partition.estimator [0, 7],
 * feedthrough {held_input: true, nx_model: 6, held_input_states: [6, 7]},
 * nx_ctrl 13, and Cy.mtx = [C D] of the channels (1 x 7, last entry D). */
static void test_stage_feedthrough(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    const char *dir = pz_test_tmpdir("stage_feedthrough");
    char out[1024], path[1200], hex[PZ_HASH_HEX], *text = NULL, *line,
         *rest, *nt = NULL;
    size_t len = 0;
    uint64_t h, bytes;
    pz_mat *D = NULL, *Cy = NULL;
    pz_stage_in *in = NULL;
    const pz_ynode *n;
    int st, ran = 0;
    static const char *const case_held =
        "design:\n"
        "  T: 1.0e-3\n"
        "  actuators: [A2R]\n"
        "  sensors: [S2L]\n"
        "  frequencies: [9.573, 23.333, 31.439]\n"
        "  truth_check: warn\n"
        "  plots: false\n";
    snprintf(out, sizeof(out), "%s/out", dir);
    copy_reduce(c, out);
    snprintf(path, sizeof(path), "%s/reduce/D.mtx", out);
    assert_int_equal(pz_mm_read_dense(c, path, &D), PZ_OK);
    PZ_AT(D, 1, 4) = 5e-4;             /* S2L (row 2), A2R (column 5) */
    assert_int_equal(pz_mm_write_dense(c, path, D, NULL), PZ_OK);
    assert_int_equal(pz_hash_file(c, path, &h, &bytes), PZ_OK);
    pz_hash_hex(h, hex);
    snprintf(path, sizeof(path), "%s/reduce/manifest.yaml", out);
    assert_int_equal(pz_read_file(c, path, &text, &len), PZ_OK);
    line = strstr(text, "\n  D.mtx: {");
    assert_non_null(line);
    rest = strchr(line + 1, '\n');
    assert_non_null(rest);
    nt = pz_asprintf(c, "%.*s\n  D.mtx: {xxh3: \"%s\", bytes: %llu}%s",
                     (int)(line - text), text, hex,
                     (unsigned long long)bytes, rest);
    assert_non_null(nt);
    assert_int_equal(pz_write_file(c, path, nt, strlen(nt)), PZ_OK);
    st = run_case(c, dir, case_held, NULL, 0, &ran);
    if (st < 0) print_error("%d: %s\n", st, c->msg);
    assert_true(st >= 0);
    assert_int_equal(ran, 1);
    assert_int_equal(pz_stage_open(c, out, "design", &in), PZ_OK);
    n = pz_stage_in_data(in, "nx_plant");
    assert_non_null(n);
    assert_string_equal(n->str, "7");
    n = pz_stage_in_data(in, "nx_ctrl");
    assert_string_equal(n->str, "13");
    n = pz_stage_in_data(in, "partition.estimator");
    assert_string_equal(n->vals[1]->str, "7");
    n = pz_stage_in_data(in, "feedthrough.held_input");
    assert_non_null(n);
    assert_string_equal(n->str, "true");
    n = pz_stage_in_data(in, "feedthrough.nx_model");
    assert_string_equal(n->str, "6");
    n = pz_stage_in_data(in, "feedthrough.held_input_states");
    assert_string_equal(n->vals[0]->str, "6");
    assert_string_equal(n->vals[1]->str, "7");
    n = pz_stage_in_data(in, "tones");
    assert_string_equal(pz_ymap_get(n->vals[0], "states")->vals[0]->str,
                        "7");
    snprintf(path, sizeof(path), "%s/design/Cy.mtx", out);
    assert_int_equal(pz_mm_read_dense(c, path, &Cy), PZ_OK);
    assert_int_equal(Cy->m, 1);
    assert_int_equal(Cy->n, 7);
    assert_true(PZ_AT(Cy, 0, 6) == 5e-4);
    pz_stage_in_free(c, &in);
    /* ... and codegen (fixed 32/32, its plant's C from design/Cy.mtx) and
     * sim (the truth model with its own D, sampled before the write) take
     * the augmented design: both run, and the loop with the truth model is
     * stable and rejects the tones at the feedback sensor */
    {
        static const char *const more =
            "codegen: {numeric: fixed, coef_bits: 32, state_bits: 32,\n"
            "          prefix: held}\n"
            "hardware:\n"
            "  adc: {range: [-10, 10], bits: 16, noise_rms: 1.0e-3}\n"
            "  disturbance: {amplitude_max: 1.0}\n"
            "sim: {duration: 14, control_on: 3, plots: false,\n"
            "      excitation: [{sine: 9.573, amplitude: 0.1}]}\n";
        char args[4096], res[65536], *cat = NULL, *mt = NULL;
        size_t mlen = 0;
        const char *r;
        double rho = 2.0, ratio = 2.0;
        cat = pz_asprintf(c, "mesh: plate.msh\n%s%s", case_held, more);
        assert_non_null(cat);
        snprintf(path, sizeof(path), "%s/synthetic.yaml", dir);
        pz_test_write(path, cat);
        snprintf(args, sizeof(args), "codegen %s -o %s", path, out);
        if (pz_test_run_cli("", args, res, sizeof res) != 0)
            fail_msg("codegen of the held-input design: %s", res);
        snprintf(args, sizeof(args), "sim %s -o %s", path, out);
        if (pz_test_run_cli("", args, res, sizeof res) != 0)
            fail_msg("sim of the held-input design: %s", res);
        snprintf(path, sizeof(path), "%s/sim/metrics.yaml", out);
        assert_int_equal(pz_read_file(c, path, &mt, &mlen), PZ_OK);
        r = strstr(mt, "spectral_radius: ");
        assert_non_null(r);
        rho = strtod(r + strlen("spectral_radius: "), NULL);
        r = strstr(mt, "amplitude_ratio: ");
        assert_non_null(r);
        ratio = strtod(r + strlen("amplitude_ratio: "), NULL);
        print_message("held-input design through codegen and sim: truth "
                      "radius %.6f, amplitude ratio %.3g\n", rho, ratio);
        assert_true(rho < 1.0);
        assert_true(ratio < 0.2);
        pz_free(c, cat);
        pz_free(c, mt);
    }
    pz_mat_free(c, &D);
    pz_mat_free(c, &Cy);
    pz_free(c, text);
    pz_free(c, nt);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_stage_paper, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_stage_feedthrough,
                                        pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_stage_truth_check,
                                        pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_stage_bad_case,
                                        pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
