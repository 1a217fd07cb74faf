/* test_stage.c: the reduce stage end to end on a hand-made fe/ folder.
 *
 * fe/ is written with core's stage writer (so its manifest and hashes are
 * real) for a 30-DOF spring-mass chain (rd_testmat.c): K, M, Dd (Rayleigh),
 * Bu (two forces, "A1 [N]", "A2 [N]"), Ew (one), Cy (two displacements),
 * Cm (one), Bu_patch/Cy_patch (three "patches").  The stage must write the
 * artifacts of DESIGN.md with the frequencies of the dense solve (dsygvd),
 * the signal names copied, the truth model with more modes and the static
 * correction; bad case values and inconsistent fe artifacts are refused
 * with messages naming them.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "pz_test.h"
#include "rd_testmat.h"
#include "core/case.h"
#include "core/mm.h"
#include "core/pipeline.h"
#include "core/stage.h"
#include "core/yaml.h"
#include "reduce/stage.h"

enum { N = 30 };

/* A toy fe stage (reading fe's case section "damping"): the reduce stage
 * refuses an fe/ folder whose input record no longer matches it
 * (reduce/src/stage.c uses fe_stage when the program links one). */
static const char *const toy_fe_sections[] = {"damping", NULL};
const pz_stage_def fe_stage = {"fe", "toy fe", NULL, 1, toy_fe_sections,
                               NULL, NULL, 0, NULL, NULL};
static double w_ref[N];
static pz_registry *reg;   /* built in its own context: lives across tests */
static pz_ctx regc;

static void write_dense(pz_ctx *c, pz_stage_writer *w, const char *name,
                        int m, int n, const int *rows, const int *cols)
{
    pz_mat *A = NULL;
    char *p = pz_stage_path(c, w, name);
    assert_int_equal(pz_mat_new(c, m, n, &A), PZ_OK);
    for (int k = 0; rows[k] >= 0; k++) PZ_AT(A, rows[k], cols[k]) = 1.0;
    assert_int_equal(pz_mm_write_dense(c, p, A, NULL), PZ_OK);
    pz_mat_free(c, &A);
    pz_free(c, p);
}

static void write_sparse(pz_ctx *c, pz_stage_writer *w, const char *name,
                         const double *D)
{
    pz_sparse *A = rdt_sparse(c, N, D);
    char *p = pz_stage_path(c, w, name);
    assert_int_equal(pz_mm_write_sparse(c, p, A, NULL), PZ_OK);
    rdt_sparse_free(c, &A);
    pz_free(c, p);
}

/* fe/ under outdir; nnames: how many output names to declare (2 is right) */
static void make_fe_x(pz_ctx *c, const char *outdir, int nnames,
                      const pz_case *cs, int free_chain, int declare_free)
{
    double *K, *M, *Dd = malloc(sizeof(double) * N * N);
    pz_stage_writer *w = NULL;
    pz_record *rec = NULL;
    pz_ynode *man;
    const int bu_r[] = {4, 20, -1}, bu_c[] = {0, 1, -1};
    const int ew_r[] = {29, -1}, ew_c[] = {0, -1};
    const int cy_r[] = {0, 1, -1}, cy_c[] = {9, 25, -1};
    const int cm_r[] = {0, -1}, cm_c[] = {15, -1};
    const int bp_r[] = {4, 20, 12, -1}, bp_c[] = {0, 1, 2, -1};
    const int cp_r[] = {0, 1, 2, -1}, cp_c[] = {4, 20, 12, -1};

    rdt_chain(N, !free_chain, &K, &M);
    for (int k = 0; k < N * N; k++) Dd[k] = 0.1 * M[k] + 1e-4 * K[k];
    rdt_dense_eig(N, K, M, w_ref, NULL);
    assert_int_equal(pz_stage_begin(c, outdir, "fe", &w), PZ_OK);
    write_sparse(c, w, "K.mtx", K);
    write_sparse(c, w, "M.mtx", M);
    write_sparse(c, w, "Dd.mtx", Dd);
    write_dense(c, w, "Bu.mtx", N, 2, bu_r, bu_c);
    write_dense(c, w, "Ew.mtx", N, 1, ew_r, ew_c);
    write_dense(c, w, "Cy.mtx", 2, N, cy_r, cy_c);
    write_dense(c, w, "Cm.mtx", 1, N, cm_r, cm_c);
    write_dense(c, w, "Bu_patch.mtx", N, 3, bp_r, bp_c);
    write_dense(c, w, "Cy_patch.mtx", 3, N, cp_r, cp_c);
    man = pz_stage_manifest(w);
    assert_int_equal(pz_ymap_set_str(c, man, "data.inputs.u1", "A1 [N]"), PZ_OK);
    assert_int_equal(pz_ymap_set_str(c, man, "data.inputs.u2", "A2 [N]"), PZ_OK);
    assert_int_equal(pz_ymap_set_str(c, man, "data.disturbances.w1", "shaker [N]"), PZ_OK);
    for (int k = 0; k < nnames; k++) {
        char key[64], val[64];
        snprintf(key, sizeof key, "data.outputs.y%d", k + 1);
        snprintf(val, sizeof val, "S%d [m]", k + 1);
        assert_int_equal(pz_ymap_set_str(c, man, key, val), PZ_OK);
    }
    assert_int_equal(pz_ymap_set_str(c, man, "data.measurements.m1", "P1 [m]"), PZ_OK);
    if (declare_free)
        assert_int_equal(pz_ymap_set_at(c, man, "data.free",
                                        pz_ynode_new_plain(c, "true")), PZ_OK);
    {                                     /* patch names as a list */
        pz_ynode *seq = pz_ynode_new_seq(c);
        assert_non_null(seq);
        assert_int_equal(pz_yseq_push(c, seq, pz_ynode_new_str(c, "A1_1")), PZ_OK);
        assert_int_equal(pz_yseq_push(c, seq, pz_ynode_new_str(c, "A2_1")), PZ_OK);
        assert_int_equal(pz_yseq_push(c, seq, pz_ynode_new_str(c, "S1_1")), PZ_OK);
        assert_int_equal(pz_ymap_set_at(c, man, "data.patches", seq), PZ_OK);
    }
    assert_int_equal(pz_stage_record(c, &fe_stage, cs, outdir, &rec), PZ_OK);
    assert_int_equal(pz_stage_commit(c, &w, "chain", rec), PZ_OK);
    pz_record_free(c, &rec);
    free(K);
    free(M);
    free(Dd);
}

static void make_fe(pz_ctx *c, const char *outdir, int nnames,
                    const pz_case *cs)
{
    make_fe_x(c, outdir, nnames, cs, 0, 0);
}

static pz_case *load_case(pz_ctx *c, const char *dir, const char *text,
                          const char *set)
{
    char path[4096];
    pz_case *cs = NULL;
    const char *sets[1] = {set};
    snprintf(path, sizeof path, "%s/chain.yaml", dir);
    pz_test_write(path, text);
    if (reg == NULL) {
        pz_ctx_init(&regc);
        assert_int_equal(pz_registry_new(&regc, &reg), PZ_OK);
        assert_int_equal(pz_registry_add(&regc, reg, "reduce", rd_stage.keys,
                                         rd_stage.nkeys), PZ_OK);
    }
    assert_int_equal(pz_case_load(c, path, sets, set ? 1 : 0, &cs), PZ_OK);
    assert_true(pz_case_check(c, cs, reg) >= 0);
    pz_ctx_clear(c);
    return cs;
}

static void test_stage_writes_artifacts(void **state)
{
    pz_ctx *c = *state;
    const char *dir = pz_test_tmpdir("stage_ok");
    char text[512];
    pz_case *cs;
    pz_stage_in *in = NULL;
    const pz_ynode *n;
    pz_mat *A = NULL, *fq = NULL;
    char *p = NULL;
    int ran = 0;
    double fmax;

    {
        double *K, *M;                 /* the reference frequencies first */
        rdt_chain(N, 1, &K, &M);
        rdt_dense_eig(N, K, M, w_ref, NULL);
        free(K);
        free(M);
    }
    fmax = sqrt(0.5 * (w_ref[2] + w_ref[3])) / RDT_2PI;        /* 3 modes */
    snprintf(text, sizeof text, "damping: {alpha: 1}\nreduce:\n  fmax: %.10g\n"
             "  damping: rayleigh\n  truth_fmax: %.10g\n"
             "  participation_modes: 2\n", fmax,
             sqrt(0.5 * (w_ref[9] + w_ref[10])) / RDT_2PI);       /* 10 modes */
    cs = load_case(c, dir, text, NULL);
    make_fe(c, dir, 2, cs);
    assert_int_equal(pz_stage_execute(c, &rd_stage, cs, dir, 1, &ran), PZ_OK);
    assert_int_equal(ran, 1);
    assert_int_equal(pz_stage_open(c, dir, "reduce", &in), PZ_OK);
    n = pz_stage_in_data(in, "modes");
    assert_non_null(n);
    assert_string_equal(n->str, "3");
    assert_string_equal(pz_stage_in_data(in, "nx")->str, "6");
    assert_string_equal(pz_stage_in_data(in, "outputs.y2")->str, "S2 [m]");
    assert_string_equal(pz_stage_in_data(in, "inputs.u1")->str, "A1 [N]");
    assert_string_equal(pz_stage_in_data(in, "truth.modes")->str, "10");
    assert_string_equal(pz_stage_in_data(in, "truth.static_correction")->str, "true");
    assert_int_equal(pz_stage_in_data(in, "zeta")->n, 3);
    /* no mesh in this fe/: the pictures and the energy overlap are skipped,
     * with a note */
    assert_non_null(strstr(pz_stage_in_data(in, "mode_view.skipped")->str,
                           "no mesh.vtu"));
    assert_non_null(pz_stage_in_data(in, "participation.energy_skipped"));
    assert_null(pz_stage_in_data(in, "mode_view.vtu"));
    assert_int_equal(pz_stage_in_path(c, in, "freq_hz.mtx", &p), PZ_OK);
    assert_int_equal(pz_mm_read_dense(c, p, &fq), PZ_OK);
    PZ_FREE(c, &p);
    for (int k = 0; k < 3; k++)
        assert_close(fq->x[k], sqrt(w_ref[k]) / RDT_2PI, 1e-10, 0);
    assert_int_equal(pz_stage_in_path(c, in, "truth/A.mtx", &p), PZ_OK);
    assert_int_equal(pz_mm_read_dense(c, p, &A), PZ_OK);
    PZ_FREE(c, &p);
    assert_int_equal(A->m, 20);
    /* A(r+i, i) = -omega_i^2 (1.6) */
    assert_close(PZ_AT(A, 10, 0), -w_ref[0], 1e-10, 0);
    pz_mat_free(c, &A);
    assert_int_equal(pz_stage_in_path(c, in, "participation.yaml", &p), PZ_OK);
    {
        pz_ydoc *doc = NULL;
        assert_int_equal(pz_yaml_load_file(c, p, &doc), PZ_OK);
        assert_non_null(pz_ynode_at(doc->root, "patches.S1_1.score_drive"));
        assert_non_null(pz_ynode_at(doc->root, "sensors.S1.sense"));
        assert_int_equal(pz_ynode_at(doc->root, "modes")->n, 2);
        pz_ydoc_free(c, &doc);
    }
    PZ_FREE(c, &p);
    pz_mat_free(c, &fq);
    pz_stage_in_free(c, &in);

    /* more design modes than the truth band holds: the design model gets
     * its own solve, and the truth model is at least the design model */
    pz_case_free(c, &cs);
    snprintf(text, sizeof text, "damping: {alpha: 1}\nreduce:\n  modes: 5\n"
             "  truth_fmax: %.10g\n", sqrt(0.5 * (w_ref[1] + w_ref[2])) / RDT_2PI);
    cs = load_case(c, dir, text, NULL);
    assert_int_equal(pz_stage_execute(c, &rd_stage, cs, dir, 1, NULL), PZ_OK);
    assert_int_equal(pz_stage_open(c, dir, "reduce", &in), PZ_OK);
    assert_string_equal(pz_stage_in_data(in, "modes")->str, "5");
    assert_string_equal(pz_stage_in_data(in, "truth.modes")->str, "5");
    assert_int_equal(pz_stage_in_path(c, in, "truth/freq_hz.mtx", &p), PZ_OK);
    assert_int_equal(pz_mm_read_dense(c, p, &fq), PZ_OK);
    PZ_FREE(c, &p);
    for (int k = 0; k < 5; k++)
        assert_close(fq->x[k], sqrt(w_ref[k]) / RDT_2PI, 1e-10, 0);
    pz_mat_free(c, &fq);
    pz_stage_in_free(c, &in);
    pz_case_free(c, &cs);

    /* the case's damping section (fe's) changed after fe ran: fe/ is stale */
    cs = load_case(c, dir, "damping: {alpha: 2}\nreduce: {modes: 2}\n", NULL);
    assert_status_msg(c, pz_stage_execute(c, &rd_stage, cs, dir, 1, NULL),
                      PZ_ERR_INPUT, "fe/ is stale|piezoshell fe");
    pz_ctx_clear(c);
    pz_case_free(c, &cs);
}

static void test_stage_refusals(void **state)
{
    pz_ctx *c = *state;
    const char *dir = pz_test_tmpdir("stage_bad");
    char text[256];
    pz_case *cs;
    struct stat sb;

    cs = load_case(c, dir, "reduce: {modes: 2}\n", NULL);
    make_fe(c, dir, 2, cs);
    pz_case_free(c, &cs);
    /* a band with no mode: the message names the case line */
    snprintf(text, sizeof text, "reduce:\n  fmax: %.10g\n",
             0.5 * sqrt(w_ref[0]) / RDT_2PI);
    cs = load_case(c, dir, text, NULL);
    assert_status_msg(c, pz_stage_execute(c, &rd_stage, cs, dir, 1, NULL),
                      PZ_ERR_INPUT, "chain.yaml:2:|reduce.fmax|holds no mode");
    {
        char path[4096];
        snprintf(path, sizeof path, "%s/reduce", dir);
        assert_true(stat(path, &sb) != 0);       /* nothing written */
    }
    pz_ctx_clear(c);
    pz_case_free(c, &cs);
    /* two selections at once */
    cs = load_case(c, dir, "reduce:\n  modes: 2\n  fmax: 10\n", NULL);
    assert_status_msg(c, pz_stage_execute(c, &rd_stage, cs, dir, 1, NULL),
                      PZ_ERR_INPUT, "one of reduce.modes");
    pz_ctx_clear(c);
    pz_case_free(c, &cs);
    /* more modes than the model gives */
    cs = load_case(c, dir, "reduce:\n  modes: 30\n", NULL);
    assert_status_msg(c, pz_stage_execute(c, &rd_stage, cs, dir, 1, NULL),
                      PZ_ERR_INPUT, "reduce.modes|30 DOFs");
    pz_ctx_clear(c);
    pz_case_free(c, &cs);
    /* Rayleigh damping asked, fe wrote Dd: fine; a bad ratio list: refused */
    cs = load_case(c, dir, "reduce:\n  modes: 2\n  damping: [0.01, -1]\n", NULL);
    assert_status_msg(c, pz_stage_execute(c, &rd_stage, cs, dir, 1, NULL),
                      PZ_ERR_INPUT, "reduce.damping[1]");
    pz_ctx_clear(c);
    pz_case_free(c, &cs);

    /* fe names 3 outputs for a 2-row Cy: inconsistent artifacts */
    cs = load_case(c, dir, "reduce:\n  modes: 2\n", NULL);
    make_fe(c, dir, 3, cs);
    assert_status_msg(c, pz_stage_execute(c, &rd_stage, cs, dir, 1, NULL),
                      PZ_ERR_INPUT, "data.outputs names 3|inconsistent");
    pz_ctx_clear(c);
    pz_case_free(c, &cs);

    /* fe/ tampered after it was written: pz_stage_open refuses it */
    cs = load_case(c, dir, "reduce:\n  modes: 2\n", NULL);
    make_fe(c, dir, 2, cs);
    pz_case_free(c, &cs);
    {
        char path[4096];
        snprintf(path, sizeof path, "%s/fe/Bu.mtx", dir);
        FILE *f = fopen(path, "a");
        assert_non_null(f);
        fputs("% edited\n", f);
        fclose(f);
    }
    cs = load_case(c, dir, "reduce:\n  modes: 2\n", NULL);
    assert_status_msg(c, pz_stage_execute(c, &rd_stage, cs, dir, 1, NULL),
                      PZ_ERR_INPUT, "Bu.mtx");
    pz_ctx_clear(c);
    pz_case_free(c, &cs);
}

/* a free chain (rigid translation): fe declares it free; the static
 * correction then comes from K - sigma M */
static void test_stage_free(void **state)
{
    pz_ctx *c = *state;
    const char *dir = pz_test_tmpdir("stage_free");
    pz_case *cs;
    pz_stage_in *in = NULL;
    pz_mat *D = NULL;
    char *p = NULL;

    cs = load_case(c, dir, "reduce: {modes: 3, static_correction: true,"
                   " sigma: -0.01}\n", NULL);
    make_fe_x(c, dir, 2, cs, 1, 1);
    assert_int_equal(pz_stage_execute(c, &rd_stage, cs, dir, 1, NULL), PZ_OK);
    assert_int_equal(pz_stage_open(c, dir, "reduce", &in), PZ_OK);
    assert_string_equal(pz_stage_in_data(in, "checks.rigid_body_modes")->str, "1");
    assert_string_equal(pz_stage_in_data(in, "static_correction.from")->str,
                        "K - sigma M");
    assert_string_equal(pz_stage_in_data(in, "zeta.0")->str, "0");
    assert_int_equal(pz_stage_in_path(c, in, "D.mtx", &p), PZ_OK);
    assert_int_equal(pz_mm_read_dense(c, p, &D), PZ_OK);
    assert_true(fabs(PZ_AT(D, 0, 0)) > 0.0);      /* residual flexibility */
    pz_mat_free(c, &D);
    PZ_FREE(c, &p);
    pz_stage_in_free(c, &in);
    pz_case_free(c, &cs);

    /* the same chain, fe not saying free: refused */
    cs = load_case(c, dir, "reduce: {modes: 3, sigma: -0.01}\n", NULL);
    make_fe_x(c, dir, 2, cs, 1, 0);
    assert_status_msg(c, pz_stage_execute(c, &rd_stage, cs, dir, 1, NULL),
                      PZ_ERR_INPUT, "rigid-body|not declared free");
    pz_ctx_clear(c);
    pz_case_free(c, &cs);
}

static int teardown_all(void **state)
{
    (void)state;
    pz_registry_free(&regc, &reg);
    return 0;
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_stage_writes_artifacts,
                                        pz_test_ctx_setup, pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_stage_refusals,
                                        pz_test_ctx_setup, pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_stage_free,
                                        pz_test_ctx_setup, pz_test_ctx_teardown),
    };
    return cmocka_run_group_tests(tests, NULL, teardown_all);
}
