/* test_paper.c: the comparisons of the paper's experiments (issue 7), on
 * the synthetic stand-in (tests/data/synthetic/reduce), through the real
 * stages design -> codegen -> sim (pz_stage_execute, as the command runs
 * them), with the metric fixed in issue 7 (RMS over [t_on - 2, t_on)
 * against [t_on + 1, t_on + 3) at all measurement points together):
 *  - three sines: the f1-f3 design beats the f1 design (the same on the
 *    funnel case: test_funnel.c, through the same rt_paper_run.c);
 *  - pairs under three sines with the f1-f3 design: A2R-S2L against
 *    A2R-S1R is reported (the paper: about 7 % against 60 %).  On the
 *    synthetic model S1R sits near a nodal line of mode 2 (4 V per unit
 *    modal displacement against 110 V at S2L; tests/data/synthetic/README),
 *    so the paper's ordering is expected and asserted here; on the funnel
 *    the report explains it from the participation table instead. */
#include "pz_test.h"

#include <stdio.h>

#include "core/case.h"

#include "rt_paper_run.h"

static pz_registry *reg;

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
    char model[4096];
    double r2, r3, r4;
    snprintf(casep, sizeof casep, "%s",
             pz_test_src("runtime/paper/synthetic.yaml"));
    snprintf(model, sizeof model, "%s", pz_test_src("tests/data/synthetic"));
    rt_paper_registry(c, &reg);
    r2 = rt_paper_run(c, reg, casep, model, dir, "e2", e2, 3)
             .measurement_ratio;
    r3 = rt_paper_run(c, reg, casep, model, dir, "e3", e3, 3)
             .measurement_ratio;
    r4 = rt_paper_run(c, reg, casep, model, dir, "e4", e4, 3)
             .measurement_ratio;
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
