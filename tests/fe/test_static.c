/* test_static.c: `piezoshell static` end to end on
 * meshes/verification/scordelis.yaml (gmsh meshes the .geo, the case gives
 * supports and the area load): the vertical displacement at point A equals
 * the builder mesh of fe_verif.c (same 16 x 16 grid) and the Scordelis-Lo
 * reference 0.3024 within 2% (MacNeal & Harder 1985). */
#include "pz_test.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/case.h"
#include "core/pipeline.h"
#include "core/yaml.h"
#include "fe/stage.h"
#include "fe_verif.h"

static char logbuf[8192];

static void sink(int level, const char *line, void *data)
{
    (void)level;
    (void)data;
    strncat(logbuf, line, sizeof(logbuf) - strlen(logbuf) - 2);
    strcat(logbuf, "\n");
}

static void test_scordelis_static(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    pz_registry *reg = NULL;
    pz_case *cs = NULL;
    const char *dir, *p;
    double ux, uy, uz, wref;
    if (system("gmsh --version >/dev/null 2>&1") != 0) skip();
    dir = pz_test_tmpdir("static");
    logbuf[0] = '\0';
    c->log = sink;
    assert_int_equal(pz_registry_new(c, &reg), PZ_OK);
    assert_int_equal(pz_registry_add(c, reg, "fe", fe_keys, fe_nkeys), PZ_OK);
    assert_int_equal(pz_case_load(c, pz_test_src(
                     "meshes/verification/scordelis.yaml"), NULL, 0, &cs),
                     PZ_OK);
    assert_true(pz_case_check(c, cs, reg) >= 0);
    assert_int_equal(pz_stage_execute(c, &fe_static_command, cs, dir, 1,
                                      NULL), PZ_OK);
    p = strstr(logbuf, "u = [");
    assert_non_null(p);
    assert_int_equal(sscanf(p, "u = [%lf, %lf, %lf]", &ux, &uy, &uz), 3);
    assert_int_equal(fe_verif_scordelis(c, 16, 0, 0, &wref), PZ_OK);
    print_message("static Scordelis-Lo (gmsh 16x16): w_A = %.5f, builder "
                  "%.5f, ref 0.3024\n", -uz, wref);
    assert_close(-uz, wref, 1e-6, 0);
    assert_close(-uz, FE_REF_SCORDELIS, 0.02, 0);
    {   /* the same number in OUTDIR/static/report.yaml */
        char path[4200];
        pz_ydoc *doc = NULL;
        const pz_ynode *n;
        double v;
        snprintf(path, sizeof(path), "%s/static/report.yaml", dir);
        assert_int_equal(pz_yaml_load_file(c, path, &doc), PZ_OK);
        n = pz_ynode_at(doc->root, "points.A.node_4.u");
        assert_non_null(n);
        assert_int_equal(n->kind, PZ_Y_SEQ);
        assert_int_equal(pz_ynode_real(c, doc, n->vals[2], "uz", &v), PZ_OK);
        assert_close(v, uz, 1e-6, 0);
        pz_ydoc_free(c, &doc);
    }
    c->log = NULL;
    pz_case_free(c, &cs);
    pz_registry_free(c, &reg);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_scordelis_static,
                                        pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
