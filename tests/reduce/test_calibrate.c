/* test_calibrate.c: piezoshell calibrate on the plate case
 * (meshes/plate/plate.yaml, 1937 DOFs, meshed by gmsh).
 *
 * Oracle: targets made by the same model at known parameter values (the
 * plate's aluminium modulus E = 70 GPa and a rotational spring at the
 * root, k_ry = 100 N m/rad per node, in place of the clamp's ry), so that
 * the exact answer is known; the fit starts 24% and 30% away and must
 * recover both within 0.5% (issue 4: "Calibration recovers known parameters
 * (within 0.5%) from a deliberately detuned start on the plate case").  The
 * band edge between modes 3 and 4 is counted by inertia at the fit.  Every
 * bad input of the calibrate section is refused with its status and the
 * words of its message; the command writes fitted.yaml atomically.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "pz_test.h"
#include "core/case.h"
#include "core/pipeline.h"
#include "core/stage.h"
#include "core/yaml.h"
#include "fe/stage.h"
#include "reduce/calibrate.h"
#include "reduce/stage.h"

static pz_registry *reg;   /* built in its own context: lives across tests */
static pz_ctx regc;

static const pz_registry *registry(void)
{
    if (reg == NULL) {
        pz_ctx_init(&regc);
        assert_int_equal(pz_registry_new(&regc, &reg), PZ_OK);
        assert_int_equal(pz_registry_add(&regc, reg, "fe", fe_keys,
                                         fe_nkeys), PZ_OK);
        assert_int_equal(pz_registry_add(&regc, reg, "reduce", rd_stage.keys,
                                         rd_stage.nkeys), PZ_OK);
        assert_int_equal(pz_registry_add(&regc, reg, "calibrate",
                                         rd_calibrate_command.keys,
                                         rd_calibrate_command.nkeys),
                         PZ_OK);
    }
    return reg;
}

/* The plate with the root's ry on a spring (and the extra overrides). */
static const char *const spring_sets[] = {
    "supports.root.fix=[ux, uy, uz, rx, rz]",
    "supports.root.spring=[0, 0, 0, 0, 100, 0]"};

static int load(pz_ctx *c, const char *const *extra, int nextra,
                pz_case **cs)
{
    const char *ov[16];
    int n = 0, k, st;
    for (k = 0; k < 2; k++) ov[n++] = spring_sets[k];
    for (k = 0; k < nextra; k++) ov[n++] = extra[k];
    st = pz_case_load(c, pz_test_src("meshes/plate/plate.yaml"), ov, n, cs);
    if (st == PZ_OK) st = pz_case_check(c, *cs, registry());
    return st > 0 ? PZ_OK : st;
}

static int have_gmsh(void)
{
    return system("gmsh --version > /dev/null 2>&1") == 0;
}

/* The truth: the first 4 frequencies at E = 70 GPa, k_ry = 100. */
static void truth(pz_ctx *c, double f[4])
{
    pz_case *cs = NULL;
    const char *keys[] = {"materials.aluminium.E",
                          "supports.root.spring.4"};
    const double vals[] = {70.0e9, 100.0};
    assert_int_equal(load(c, NULL, 0, &cs), PZ_OK);
    assert_int_equal(rd_calibrate_frequencies(c, cs, 2, keys, vals, 4,
                                              pz_test_tmpdir("truth"), f),
                     PZ_OK);
    pz_case_free(c, &cs);
    /* distinct, ascending: the order-matching is unambiguous */
    assert_true(f[0] < f[1] && f[1] < f[2] && f[2] < f[3]);
}

static void test_recovers_known_parameters(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    pz_case *cs = NULL;
    rd_cal_problem *pb = NULL;
    rd_cal_result *res = NULL;
    double f[4];
    char cal[1024];
    const char *extra[3];
    int st;
    if (!have_gmsh()) skip();
    truth(c, f);
    snprintf(cal, sizeof cal,
             "calibrate={parameters: ["
             "{key: materials.aluminium.E, min: 3.0e10, max: 1.5e11, "
             "scale: log}, "
             "{key: supports.root.spring.4, min: 1, max: 1.0e4, scale: log}"
             "], targets: [%.17g, %.17g, %.17g], exclude_below: %.17g, "
             "tol: 1e-9}",
             f[0], f[1], f[2], 0.5 * (f[2] + f[3]));
    extra[0] = cal;
    extra[1] = "materials.aluminium.E=5.3e10";     /* -24% */
    extra[2] = "supports.root.spring.4=130";        /* +30% */
    assert_int_equal(load(c, extra, 3, &cs), PZ_OK);
    assert_int_equal(rd_cal_problem_read(c, cs, &pb), PZ_OK);
    assert_int_equal(pb->np, 2);
    assert_int_equal(pb->nt, 3);
    st = rd_calibrate(c, cs, pb, pz_test_tmpdir("fit"), &res);
    assert_int_equal(st, PZ_OK);
    assert_true(res->converged);
    printf("# plate recovery: E %.9g (err %.2e), k_ry %.9g (err %.2e), "
           "%d iterations, %d evaluations, %ld modes below %.4g Hz\n",
           res->value[0], res->value[0] / 70.0e9 - 1, res->value[1],
           res->value[1] / 100.0 - 1, res->iterations, res->evaluations,
           res->below, pb->exclude_below);
    assert_close(res->value[0], 70.0e9, 5e-3, 0);
    assert_close(res->value[1], 100.0, 5e-3, 0);
    assert_close(res->start[0], 5.3e10, 1e-15, 0);
    assert_true(fabs(res->freq0[0] / f[0] - 1) > 0.05);   /* detuned */
    for (int i = 0; i < 3; i++) assert_close(res->freq[i], f[i], 1e-8, 0);
    assert_int_equal(res->below0, 3);
    assert_int_equal(res->below, 3);
    assert_close(res->next, f[3], 1e-6, 0);
    assert_int_equal(res->nf, 4);
    for (int i = 0; i < 4; i++) assert_close(res->spectrum[i], f[i], 1e-6, 0);
    rd_cal_result_free(c, &res);
    rd_cal_problem_free(c, &pb);
    pz_case_free(c, &cs);
}

/* The command: a stage folder calibrate/ with fitted.yaml, whose values
 * carried back as --set lines reproduce the targets. */
static void test_command_writes_fitted(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    pz_case *cs = NULL;
    pz_stage_in *in = NULL;
    pz_ydoc *doc = NULL;
    const pz_ynode *n;
    char *path = NULL;
    double f[4], E;
    char cal[512];
    const char *extra[2];
    const char *out = pz_test_tmpdir("cmd");
    if (!have_gmsh()) skip();
    truth(c, f);
    snprintf(cal, sizeof cal,
             "calibrate={parameters: [{key: materials.aluminium.E, "
             "min: 3.0e10, max: 1.5e11, scale: log}], targets: [%.17g], "
             "tol: 1e-9}", f[0]);
    extra[0] = cal;
    extra[1] = "materials.aluminium.E=9.0e10";
    assert_int_equal(load(c, extra, 2, &cs), PZ_OK);
    assert_int_equal(pz_stage_execute(c, &rd_calibrate_command, cs, out, 1,
                                      NULL), PZ_OK);
    assert_int_equal(pz_stage_open(c, out, "calibrate", &in), PZ_OK);
    assert_int_equal(pz_stage_in_path(c, in, "fitted.yaml", &path), PZ_OK);
    assert_int_equal(pz_yaml_load_file(c, path, &doc), PZ_OK);
    n = pz_ynode_at(doc->root, "parameters.0.value");
    assert_non_null(n);
    assert_int_equal(pz_ynode_real(c, doc, n, "value", &E), PZ_OK);
    assert_close(E, 70.0e9, 1e-6, 0);
    n = pz_ynode_at(doc->root, "set.0");
    assert_non_null(n);
    assert_true(strncmp(n->str, "materials.aluminium.E=", 22) == 0);
    assert_close(strtod(n->str + 22, NULL), E, 0, 0);      /* exact */
    assert_non_null(pz_ynode_at(doc->root, "case_edits.0"));
    assert_non_null(pz_ynode_at(doc->root, "run.case_file"));
    n = pz_ynode_at(doc->root, "converged");
    assert_string_equal(n->str, "true");
    /* no gmsh scratch in the artifact folder */
    {
        char *work = pz_asprintf(c, "%s/calibrate/work", out);
        assert_int_not_equal(access(work, F_OK), 0);
        pz_free(c, work);
    }
    pz_ydoc_free(c, &doc);
    pz_free(c, path);
    pz_stage_in_free(c, &in);
    pz_case_free(c, &cs);
}

/* One bad calibrate section: the status and the words of the message. */
static void bad(pz_ctx *c, const char *cal, int run, int want,
                const char *words)
{
    pz_case *cs = NULL;
    rd_cal_problem *pb = NULL;
    rd_cal_result *res = NULL;
    const char *extra[1];
    int st;
    extra[0] = cal;
    st = load(c, cal ? extra : NULL, cal ? 1 : 0, &cs);
    if (st == PZ_OK) st = rd_cal_problem_read(c, cs, &pb);
    if (st == PZ_OK && run)
        st = rd_calibrate(c, cs, pb, pz_test_tmpdir("bad"), &res);
    assert_status_msg(c, st, want, words);
    assert_null(res);
    rd_cal_problem_free(c, &pb);
    pz_case_free(c, &cs);
    pz_ctx_clear(c);
}

static void test_bad_inputs(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    bad(c, NULL, 0, PZ_ERR_INPUT, "no calibrate section");
    bad(c, "calibrate={parameters: [{key: materials.aluminium.EE, min: 1, "
           "max: 2}], targets: [10]}", 0, PZ_ERR_INPUT,
        "calibrate.parameters.0.key|materials.aluminium.EE|unknown parameter "
        "key");
    bad(c, "calibrate={parameters: [{key: materials.aluminium.source, "
           "min: 1, max: 2}], targets: [10]}", 0, PZ_ERR_INPUT,
        "unknown parameter key|not a number");
    bad(c, "calibrate={parameters: [{key: materials.aluminium.E, min: 8e10, "
           "max: 6e10}], targets: [10]}", 0, PZ_ERR_INPUT,
        "calibrate.parameters.0|min|>= max");
    bad(c, "calibrate={parameters: [{key: materials.aluminium.E, min: 0, "
           "max: 1e11, scale: log}], targets: [10]}", 0, PZ_ERR_INPUT,
        "scale log needs min > 0");
    bad(c, "calibrate={parameters: [{key: materials.aluminium.E, min: 1e9, "
           "max: 1e11, scale: cubic}], targets: [10]}", 0, PZ_ERR_INPUT,
        "calibrate.parameters.0.scale|linear or log");
    bad(c, "calibrate={parameters: [{key: materials.aluminium.E, min: 8e10, "
           "max: 9e10}], targets: [10]}", 0, PZ_ERR_INPUT,
        "start value|outside");
    bad(c, "calibrate={parameters: [{key: materials.aluminium.E, min: 1e9, "
           "max: 1e11}, {key: materials.aluminium.E, min: 1e9, max: 1e11}], "
           "targets: [10]}", 0, PZ_ERR_INPUT, "already number 0");
    bad(c, "calibrate={parameters: [{key: materials.aluminium.E, min: 1e9, "
           "max: 1e11}], targets: [10, 60, 110], modes: [1, 2]}", 0,
        PZ_ERR_INPUT, "calibrate.modes|count mismatch|2 entries|3");
    bad(c, "calibrate={parameters: [{key: materials.aluminium.E, min: 1e9, "
           "max: 1e11}], targets: [10, 60], modes: [2, 1]}", 0,
        PZ_ERR_INPUT, "calibrate.modes|ascending");
    bad(c, "calibrate={parameters: [{key: materials.aluminium.E, min: 1e9, "
           "max: 1e11}], targets: [10, 60], exclude_below: 40}", 0,
        PZ_ERR_INPUT, "calibrate.exclude_below|no target in band");
    bad(c, "calibrate={parameters: [{key: materials.aluminium.E, min: 1e9, "
           "max: 1e11}], targets: [10, 60], modes: [1, 3], "
           "exclude_below: 80}", 0, PZ_ERR_INPUT,
        "calibrate.exclude_below|modes must be 1..2");
    bad(c, "calibrate={parameters: [{key: materials.aluminium.E, min: 1e9, "
           "max: 1e11}]}", 0, PZ_ERR_INPUT, "calibrate.targets|missing");
    bad(c, "calibrate={parameters: [{key: materials.aluminium.E, min: 1e9, "
           "max: 1e11}], targets: [-3]}", 0, PZ_ERR_INPUT,
        "calibrate.targets|range");
    if (have_gmsh()) {
        /* the plate's lowest mode is ~18 Hz: nothing below 5 Hz */
        bad(c, "calibrate={parameters: [{key: materials.aluminium.E, "
               "min: 1e9, max: 1e11}], targets: [4], exclude_below: 5}", 1,
            PZ_ERR_INPUT, "calibrate.exclude_below|no mode in band|lowest "
            "mode");
    }
}

/* Reading the calibrate section under allocation failure: every failing
 * run returns an error and leaks nothing (pz_test_alloc_loop). */
static int read_once(pz_ctx *c, void *data)
{
    pz_case *cs = NULL;
    rd_cal_problem *pb = NULL;
    const char *extra[1];
    int st;
    extra[0] = (const char *)data;
    st = load(c, extra, 1, &cs);
    if (st == PZ_OK) st = rd_cal_problem_read(c, cs, &pb);
    rd_cal_problem_free(c, &pb);
    pz_case_free(c, &cs);
    return st;
}

static void test_read_alloc_failures(void **state)
{
    char cal[] = "calibrate={parameters: [{key: materials.aluminium.E, "
                 "min: 3.0e10, max: 1.5e11, scale: log}, {key: "
                 "supports.root.spring.4, min: 1, max: 1.0e4, scale: log}], "
                 "targets: [10, 60, 110], modes: [1, 2, 3], "
                 "exclude_below: 150}";
    (void)state;
    (void)registry();
    assert_true(pz_test_alloc_loop(read_once, cal) > 0);
}

/* ---- long: a geometry number, and the funnel ----------------------- */

/* The plate's length Lx (a .geo number: every evaluation with a new Lx
 * re-meshes) from 0.36 m back to 0.30 m, the target the first frequency
 * of the default mesh.  Re-meshing makes f(Lx) slightly rough, so the
 * fit ends at a least-squares minimum near the exact value: within 0.5%. */
static void test_recovers_geometry(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    pz_case *cs = NULL;
    rd_cal_problem *pb = NULL;
    rd_cal_result *res = NULL;
    double f[4];
    char cal[512];
    const char *extra[2];
    int st;
    if (!have_gmsh()) skip();
    truth(c, f);
    snprintf(cal, sizeof cal,
             "calibrate={parameters: [{key: geometry.Lx, min: 0.2, "
             "max: 0.4}], targets: [%.17g], tol: 1e-7}", f[0]);
    extra[0] = cal;
    extra[1] = "geometry.Lx=0.36";                  /* +20% */
    assert_int_equal(load(c, extra, 2, &cs), PZ_OK);
    assert_int_equal(rd_cal_problem_read(c, cs, &pb), PZ_OK);
    assert_true(pb->p[0].geometry);
    st = rd_calibrate(c, cs, pb, pz_test_tmpdir("geo"), &res);
    assert_true(st == PZ_OK || st == PZ_WARNING);
    pz_ctx_clear(c);
    printf("# plate Lx: %.9g (err %.2e), %d iterations, %d evaluations, "
           "%d meshes\n", res->value[0], res->value[0] / 0.30 - 1,
           res->iterations, res->evaluations, res->remeshes);
    assert_close(res->value[0], 0.30, 5e-3, 0);
    assert_close(res->freq[0], f[0], 1e-4, 0);
    assert_true(res->remeshes > 2);
    rd_cal_result_free(c, &res);
    rd_cal_problem_free(c, &pb);
    pz_case_free(c, &cs);
}

/* The funnel toward the paper's 9.573, 23.333, 31.439 Hz (issue 4: each
 * within 2%).  The bolts hold the rim laterally and in rotation and are
 * compliant axially (supports.bolts.spring.2): the axial mode of the
 * funnel on its mounts is the 31 Hz mode; wall modulus and thickness set
 * the 9.6 Hz mode and the pair near 23 Hz.  The four bolts keep the pair
 * degenerate (a square pattern), so the model holds FOUR modes below
 * 35 Hz: 1, the pair 2-3, and 4 -- the targets are matched to modes 1, 2
 * and 4 (calibrate.modes), and the count is asserted, not hidden. */
static void test_funnel(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    pz_case *cs = NULL;
    rd_cal_problem *pb = NULL;
    rd_cal_result *res = NULL;
    const double t[3] = {9.573, 23.333, 31.439};    /* the paper */
    const char *ov[] = {
        "supports.bolts.fix=[ux, uy, rx, ry, rz]",
        "supports.bolts.spring=[0, 0, 1.0e6, 0, 0, 0]",
        "calibrate={parameters: ["
        "{key: materials.gfrp.E, min: 1.0e10, max: 4.0e10, scale: log}, "
        "{key: sections.wall.layers.0.thickness, min: 2.0e-3, max: 8.0e-3, "
        "scale: log}, "
        "{key: supports.bolts.spring.2, min: 1.0e4, max: 1.0e9, scale: log}"
        "], targets: [9.573, 23.333, 31.439], modes: [1, 2, 4], "
        "max_iter: 20, tol: 1e-5}"};
    long below = 0;
    int st, i;
    if (!have_gmsh()) skip();
    st = pz_case_load(c, pz_test_src("meshes/funnel/funnel.yaml"), ov, 3,
                      &cs);
    if (st == PZ_OK) st = pz_case_check(c, cs, registry());
    assert_true(st >= 0);
    pz_ctx_clear(c);
    assert_int_equal(rd_cal_problem_read(c, cs, &pb), PZ_OK);
    st = rd_calibrate(c, cs, pb, pz_test_tmpdir("funnel"), &res);
    assert_int_equal(st, PZ_OK);
    printf("# funnel: E %.6g Pa, h %.6g m, kz %.6g N/m; f = %.4f %.4f "
           "%.4f %.4f %.4f Hz; %d iterations, %d evaluations\n",
           res->value[0], res->value[1], res->value[2], res->spectrum[0],
           res->spectrum[1], res->spectrum[2], res->spectrum[3],
           res->spectrum[4], res->iterations, res->evaluations);
    for (i = 0; i < 3; i++) assert_close(res->freq[i], t[i], 0.02, 0);
    assert_close(res->spectrum[2], res->spectrum[1], 0.01, 0); /* the pair */
    assert_true(res->spectrum[4] > 35.0);
    /* exactly four below 35 Hz, by inertia at the fitted values */
    {
        const char *keys[3];
        for (i = 0; i < 3; i++) keys[i] = pb->p[i].key;
        assert_int_equal(rd_calibrate_frequencies(c, cs, 3, keys,
                                                  res->value, 5,
                                                  pz_test_tmpdir("f5"),
                                                  res->spectrum), PZ_OK);
    }
    for (i = 0; i < 5; i++) below += res->spectrum[i] < 35.0;
    assert_int_equal(below, 4);
    rd_cal_result_free(c, &res);
    rd_cal_problem_free(c, &pb);
    pz_case_free(c, &cs);
}

static int teardown_all(void **state)
{
    (void)state;
    pz_registry_free(&regc, &reg);
    return 0;
}

/* No argument: the plate tests (fast).  "long": the geometry number and
 * the funnel (tests/reduce/tests.cmake registers reduce.calibrate_long). */
int main(int argc, char **argv)
{
    const struct CMUnitTest long_tests[] = {
        cmocka_unit_test_setup_teardown(test_recovers_geometry,
                                        pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_funnel, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
    };
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_recovers_known_parameters,
                                        pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_command_writes_fitted,
                                        pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_bad_inputs, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test(test_read_alloc_failures),
    };
    if (argc > 1 && strcmp(argv[1], "long") == 0)
        return cmocka_run_group_tests(long_tests, NULL, teardown_all);
    return cmocka_run_group_tests(tests, NULL, teardown_all);
}
