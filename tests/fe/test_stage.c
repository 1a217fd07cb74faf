/* test_stage.c: the fe stage on meshes/plate/plate.yaml (gmsh meshes the
 * .geo), the artifacts of DESIGN.md and their consistency, and the bad
 * case inputs of issue 3: each refused with PZ_ERR_INPUT (exit 2), a
 * message naming the item, and no fe/ folder written.
 * Oracles: the total mass equals the plate's plus the patches' (rho t A);
 * the patch capacitance eps33* A / h; K read back from K.mtx has the DOF
 * count of dofmap.mtx; a free plate without supports.free is refused. */
#include "pz_test.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "core/case.h"
#include "core/mm.h"
#include "core/pipeline.h"
#include "core/stage.h"
#include "fe/stage.h"

static int have_gmsh(void)
{
    return system("gmsh --version >/dev/null 2>&1") == 0;
}

static int dir_exists(const char *p)
{
    struct stat sb;
    return stat(p, &sb) == 0 && S_ISDIR(sb.st_mode);
}

/* Run the fe stage on the plate case with overrides; returns the status. */
static int run_plate(pz_ctx *c, const char *out, const char *const *ov,
                     int nov)
{
    pz_registry *reg = NULL;
    pz_case *cs = NULL;
    int st, ran = 0;
    st = pz_registry_new(c, &reg);
    if (!st) st = pz_registry_add(c, reg, "fe", fe_keys, fe_nkeys);
    if (!st) st = pz_case_load(c, pz_test_src("meshes/plate/plate.yaml"), ov,
                               nov, &cs);
    if (!st) st = pz_case_check(c, cs, reg);
    if (st >= 0) st = pz_stage_execute(c, &fe_stage, cs, out, 1, &ran);
    pz_case_free(c, &cs);
    pz_registry_free(c, &reg);
    return st;
}

static void test_plate(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    const char *dir;
    char out[4096], path[4200];
    pz_sparse *K = NULL;
    pz_mat *dm = NULL;
    pz_stage_in *in = NULL;
    const char *names[] = {"M.mtx", "K.mtx", "Bu.mtx", "Ew.mtx", "Cy.mtx",
                           "Bu_patch.mtx", "Cy_patch.mtx", "Cm.mtx",
                           "dofmap.mtx", "mesh.vtu"};
    const pz_ynode *d;
    double mass;
    int k;
    if (!have_gmsh()) skip();
    dir = pz_test_tmpdir("plate");
    snprintf(out, sizeof(out), "%s", dir);
    assert_int_equal(run_plate(c, out, NULL, 0) >= 0, 1);
    pz_ctx_clear(c);
    assert_int_equal(pz_stage_open(c, out, "fe", &in), PZ_OK);
    for (k = 0; k < (int)(sizeof(names) / sizeof(names[0])); k++) {
        char *p = NULL;
        assert_int_equal(pz_stage_in_path(c, in, names[k], &p), PZ_OK);
        pz_free(c, p);
    }
    d = pz_stage_in_data(in, "mass_kg");
    assert_non_null(d);
    mass = atof(d->str);
    /* 0.3 x 0.2 x 2 mm aluminium + two 50 x 25 x 0.2 mm PZT patches */
    assert_close(mass, 0.3 * 0.2 * 2e-3 * 2700 + 2 * 0.05 * 0.025 * 0.2e-3
                 * 7750, 1e-9, 0);
    d = pz_stage_in_data(in, "inputs.u1");
    assert_non_null(d);
    assert_string_equal(d->str, "A1 [V]");
    d = pz_stage_in_data(in, "outputs.y1");
    assert_string_equal(d->str, "S1 [V]");
    d = pz_stage_in_data(in, "disturbances.w1");
    assert_string_equal(d->str, "shaker [N]");
    d = pz_stage_in_data(in, "channels.A1.capacitance_F");
    assert_non_null(d);
    /* eps33* A / h, eps33* = 9.566e-9 F/m (VALIDATION.md) */
    assert_close(atof(d->str), 9.566e-9 * 0.05 * 0.025 / 0.2e-3, 2e-3, 0);
    snprintf(path, sizeof(path), "%s/fe/K.mtx", out);
    assert_int_equal(pz_mm_read_sparse(c, path, &K), PZ_OK);
    snprintf(path, sizeof(path), "%s/fe/dofmap.mtx", out);
    assert_int_equal(pz_mm_read_dense(c, path, &dm), PZ_OK);
    assert_int_equal(K->n, dm->m);
    assert_int_equal(dm->n, 2);
    assert_true(K->symmetric);
    for (k = 0; k < dm->m; k++) {
        assert_true(PZ_AT(dm, k, 1) >= 1 && PZ_AT(dm, k, 1) <= 6);
    }
    pz_sparse_free(c, &K);
    pz_mat_free(c, &dm);
    pz_stage_in_free(c, &in);
}

typedef struct bad_case {
    const char *set[3];
    const char *words;
} bad_case;

static void test_bad_cases(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    static const bad_case cases[] = {
        {{"materials.aluminium.nu=0.5"}, "materials.aluminium|nu = 0.5"},
        {{"materials.aluminium.E=0"}, "materials.aluminium.E = 0"},
        {{"materials.aluminium.E=-1e9"}, "materials.aluminium.E"},
        {{"sections.plate.layers=[{material: aluminium, thickness: 0}]"},
         "thickness"},
        {{"patches.A1_1.thickness=-1e-3"}, "patches.A1_1.thickness"},
        {{"sections.plate.group=wall"}, "fe_assemble|group 'wall'|not a physical group"},
        {{"patches.A1_1.group=nothere"}, "patch A1_1|group 'nothere'"},
        {{"patches.S1_1.group=A1_1"}, "patches A1_1 and S1_1 overlap"},
        {{"patches.A1_1.material=aluminium"}, "piezo material"},
        {{"sections.plate.layers=[{material: steel, thickness: 1e-3}]"},
         "names no material"},
        {{"channels.A1.patches=[A9]"}, "channels.A1.patches|names no patch"},
        {{"channels.S1.output=current"}, "channels.S1.output"},
        {{"supports.root={group: P1, fix: [uz]}"},
         "rigid-body or mechanism mode"},
        {{"shaker.point=clamp"}, "shaker|group 'clamp' must be one node"},
        {{"sections.plate.top={}"}, "exactly one of point"},
        {{"materials.pzt5a.s11E=-1e-12"}, "materials.pzt5a.s11E"},
        {{"mesh=nothere.msh"}, "mesh|cannot read"},
        {{"materials.aluminium.nuu=0.3"}, "nuu"},
        {{"geometry.px=0"}, "gmsh failed|zero width"},
    };
    int k;
    if (!have_gmsh()) skip();
    for (k = 0; k < (int)(sizeof(cases) / sizeof(cases[0])); k++) {
        const char *dir;
        char out[4096], fe[4200];
        int nov = 0, st;
        while (nov < 3 && cases[k].set[nov]) nov++;
        dir = pz_test_tmpdir("bad");
        snprintf(out, sizeof(out), "%s", dir);
        st = run_plate(c, out, cases[k].set, nov);
        print_message("bad case %d (%s): %s\n", k, cases[k].set[0], c->msg);
        assert_status_msg(c, st, PZ_ERR_INPUT, cases[k].words);
        assert_int_equal(pz_exit_code(st), 2);
        snprintf(fe, sizeof(fe), "%s/fe", out);
        assert_false(dir_exists(fe));
        snprintf(fe, sizeof(fe), "%s/fe.tmp", out);
        assert_false(dir_exists(fe));
        pz_ctx_clear(c);
    }
}

/* A free plate (no supports) is accepted when declared free. */
static void test_free_declared(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    const char *ov[] = {"supports={free: true}"};
    const char *dir;
    char out[4096];
    if (!have_gmsh()) skip();
    dir = pz_test_tmpdir("free");
    snprintf(out, sizeof(out), "%s", dir);
    assert_true(run_plate(c, out, ov, 1) >= 0);
    pz_ctx_clear(c);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_plate, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_bad_cases, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_free_declared, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
