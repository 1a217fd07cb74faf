/* test_paper.c: the comparisons of the paper's experiments (issue 7), on
 * the synthetic stand-in (tests/data/synthetic/reduce), through the real
 * stages design -> codegen -> sim (pz_stage_execute, as the command runs
 * them), with the metric fixed in issue 7 (RMS over [t_on - 2, t_on)
 * against [t_on + 1, t_on + 3) at all measurement points together):
 *  - three sines: the f1-f3 design beats the f1 design;
 *  - pairs under three sines with the f1-f3 design: A2R-S2L against
 *    A2R-S1R is reported (the paper: about 7 % against 60 %).  On the
 *    synthetic model S1R sits near a nodal line of mode 2 (4 V per unit
 *    modal displacement against 110 V at S2L; tests/data/synthetic/README),
 *    so the paper's ordering is expected and asserted here; on the funnel
 *    the report explains it from the participation table instead. */
#include "pz_test.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "codegen/stage.h"
#include "core/case.h"
#include "core/pipeline.h"
#include "core/stage.h"
#include "core/yaml.h"
#include "design/stage.h"
#include "runtime/rt_stage.h"

static pz_registry *reg;

static double run(pz_ctx *c, const char *casep, const char *dir,
                  const char *name, const char *const *sets)
{
    char out[4096], cmd[8400];
    const pz_stage_def *defs[3] = {&dsn_stage, &cg_stage, &rt_sim_stage};
    pz_case *cs = NULL;
    pz_stage_in *in = NULL;
    double ratio = -1.0;
    int k, st, ran;
    snprintf(out, sizeof out, "%s/%s", dir, name);
    snprintf(cmd, sizeof cmd, "mkdir -p '%s' && cp -r '%s' '%s/reduce'", out,
             pz_test_src("tests/data/synthetic/reduce"), out);
    assert_int_equal(system(cmd), 0);
    assert_int_equal(pz_case_load(c, casep, sets, 3, &cs), PZ_OK);
    assert_true(pz_case_check(c, cs, reg) >= 0);
    pz_ctx_clear(c);
    for (k = 0; k < 3; k++) {
        st = pz_stage_execute(c, defs[k], cs, out, 0, &ran);
        if (st < 0) print_error("%s: %s\n", defs[k]->name, c->msg);
        assert_true(st >= 0);
        pz_ctx_clear(c);
    }
    assert_int_equal(pz_stage_open(c, out, "sim", &in), PZ_OK);
    assert_int_equal(pz_ynode_real(c, in->manifest,
                                   pz_stage_in_data(in, "metrics.measurement_ratio"),
                                   "measurement_ratio", &ratio), PZ_OK);
    pz_stage_in_free(c, &in);
    pz_case_free(c, &cs);
    return ratio;
}

static void test_paper_comparisons(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    const char *dir = pz_test_tmpdir("paper");
    char casep[4096];
    static const char *const three =
        "sim.excitation=[{sine: 9.573}, {sine: 23.333}, {sine: 31.439}]";
    const char *e2[3] = {"design.frequencies=[9.573]", "design.sensors=[S2L]",
                         three};
    const char *e3[3] = {"design.frequencies=[9.573, 23.333, 31.439]",
                         "design.sensors=[S2L]", three};
    const char *e4[3] = {"design.frequencies=[9.573, 23.333, 31.439]",
                         "design.sensors=[S1R]", three};
    double r2, r3, r4;
    snprintf(casep, sizeof casep, "%s",
             pz_test_src("runtime/paper/synthetic.yaml"));
    assert_int_equal(pz_registry_new(c, &reg), PZ_OK);
    assert_int_equal(pz_registry_add(c, reg, "design", dsn_stage.keys,
                                     dsn_stage.nkeys), PZ_OK);
    assert_int_equal(pz_registry_add(c, reg, "codegen", cg_stage.keys,
                                     cg_stage.nkeys), PZ_OK);
    assert_int_equal(pz_registry_add(c, reg, "sim", rt_sim_stage.keys,
                                     rt_sim_stage.nkeys), PZ_OK);
    r2 = run(c, casep, dir, "e2", e2);
    r3 = run(c, casep, dir, "e3", e3);
    r4 = run(c, casep, dir, "e4", e4);
    print_message("measurement points, three sines: f1 design %.4g, f1-f3 "
                  "design %.4g (A2R-S2L); A2R-S1R %.4g\n", r2, r3, r4);
    assert_true(r3 < r2);          /* the f1-f3 design beats the f1 design */
    assert_true(r3 < r4);          /* A2R-S2L beats A2R-S1R (synthetic)   */
    pz_registry_free(c, &reg);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_paper_comparisons,
                                        pz_test_ctx_setup, pz_test_ctx_teardown),
    };
    return cmocka_run_group_tests_name("runtime.paper", tests, NULL, NULL);
}
