/* rt_paper_run.c: one of the paper's experiments through the stages
 * (rt_paper_run.h). */
#include "pz_test.h"

#include <stdio.h>
#include <stdlib.h>
#include <sys/stat.h>

#include "codegen/stage.h"
#include "core/case.h"
#include "core/pipeline.h"
#include "core/stage.h"
#include "core/yaml.h"
#include "design/stage.h"
#include "runtime/rt_stage.h"

#include "rt_paper_run.h"

void rt_paper_registry(pz_ctx *c, pz_registry **reg)
{
    assert_int_equal(pz_registry_new(c, reg), PZ_OK);
    assert_int_equal(pz_registry_add(c, *reg, "design", dsn_stage.keys,
                                     dsn_stage.nkeys), PZ_OK);
    assert_int_equal(pz_registry_add(c, *reg, "codegen", cg_stage.keys,
                                     cg_stage.nkeys), PZ_OK);
    assert_int_equal(pz_registry_add(c, *reg, "sim", rt_sim_stage.keys,
                                     rt_sim_stage.nkeys), PZ_OK);
}

static double data_real(pz_ctx *c, pz_stage_in *in, const char *key)
{
    double v = -1.0;
    assert_int_equal(pz_ynode_real(c, in->manifest,
                                   pz_stage_in_data(in, key), key, &v),
                     PZ_OK);
    return v;
}

rt_paper_metrics rt_paper_run(pz_ctx *c, const pz_registry *reg,
                              const char *casep, const char *model,
                              const char *dir, const char *name,
                              const char *const *sets, int nsets)
{
    char out[4096], cmd[8400], fe[4200];
    const pz_stage_def *defs[3] = {&dsn_stage, &cg_stage, &rt_sim_stage};
    pz_case *cs = NULL;
    pz_stage_in *in = NULL;
    rt_paper_metrics m = {-1.0, -1.0, -1.0};
    struct stat sb;
    int k, st, ran;
    snprintf(out, sizeof out, "%s/%s", dir, name);
    snprintf(fe, sizeof fe, "%s/fe", model);
    snprintf(cmd, sizeof cmd, "mkdir -p '%s' && cp -r '%s/reduce' '%s/reduce'",
             out, model, out);
    assert_int_equal(system(cmd), 0);
    if (stat(fe, &sb) == 0) {
        snprintf(cmd, sizeof cmd, "cp -r '%s' '%s/fe'", fe, out);
        assert_int_equal(system(cmd), 0);
    }
    assert_int_equal(pz_case_load(c, casep, sets, nsets, &cs), PZ_OK);
    assert_true(pz_case_check(c, cs, reg) >= 0);
    pz_ctx_clear(c);
    for (k = 0; k < 3; k++) {
        st = pz_stage_execute(c, defs[k], cs, out, 0, &ran);
        if (st < 0) print_error("%s %s: %s\n", name, defs[k]->name, c->msg);
        assert_true(st >= 0);
        pz_ctx_clear(c);
    }
    assert_int_equal(pz_stage_open(c, out, "sim", &in), PZ_OK);
    m.measurement_ratio = data_real(c, in, "metrics.measurement_ratio");
    m.amplitude_ratio = data_real(c, in, "metrics.amplitude_ratio");
    m.spectral_radius = data_real(c, in, "metrics.spectral_radius");
    pz_stage_in_free(c, &in);
    pz_case_free(c, &cs);
    return m;
}
