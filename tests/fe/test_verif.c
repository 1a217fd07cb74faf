/* test_verif.c: the published shell cases of VALIDATION.md on the coarser
 * meshes of each convergence sequence (the finest are in test_verif_long.c,
 * label long).  Cases, meshes and sources: fe_verif.c.
 * Asserted: the error falls along each sequence; the last mesh of each
 * sequence here is within the stated tolerance where it already is
 * (Scordelis-Lo 16x16 within 2%, pinched cylinder 32x32 within 2%, clamped
 * cylinder 16x16 within 1%, FV12 12x12 modes 7-11 within 1.5%); the
 * drilling factor alpha in [1e-2, 1] changes results by < 0.5%. */
#include "pz_test.h"

#include <math.h>
#include <stdio.h>

#include <stdlib.h>
#include <string.h>

#include "fe/model.h"
#include "fe_testmesh.h"
#include "fe_verif.h"

static double err(double v, double ref) { return fabs(v / ref - 1); }

static void test_scordelis(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    int n[] = {4, 8, 16}, k;
    double w[3];
    for (k = 0; k < 3; k++) {
        assert_int_equal(fe_verif_scordelis(c, n[k], 0, 0, &w[k]), PZ_OK);
        print_message("Scordelis-Lo %2dx%-2d quads: w = %.5f (ref %.4f, "
                      "%+.2f%%)\n", n[k], n[k], w[k], FE_REF_SCORDELIS,
                      100 * (w[k] / FE_REF_SCORDELIS - 1));
        if (k > 0)
            assert_true(err(w[k], FE_REF_SCORDELIS) <
                        err(w[k - 1], FE_REF_SCORDELIS));
    }
    assert_true(err(w[2], FE_REF_SCORDELIS) < 0.02);
    /* triangles (MITC3) converge too, more slowly */
    assert_int_equal(fe_verif_scordelis(c, 8, 1, 0, &w[0]), PZ_OK);
    assert_int_equal(fe_verif_scordelis(c, 16, 1, 0, &w[1]), PZ_OK);
    print_message("Scordelis-Lo 8x8, 16x16 triangles: %.5f %.5f\n", w[0],
                  w[1]);
    assert_true(err(w[1], FE_REF_SCORDELIS) < err(w[0], FE_REF_SCORDELIS));
    assert_true(err(w[1], FE_REF_SCORDELIS) < 0.05);
}

static void test_pinched(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    int n[] = {8, 16, 32}, k;
    double w[3];
    for (k = 0; k < 3; k++) {
        assert_int_equal(fe_verif_pinched(c, n[k], &w[k]), PZ_OK);
        print_message("pinched cylinder %2dx%-2d: w = %.5e (ref %.4e, "
                      "%+.2f%%)\n", n[k], n[k], w[k], FE_REF_PINCHED,
                      100 * (w[k] / FE_REF_PINCHED - 1));
        if (k > 0)
            assert_true(err(w[k], FE_REF_PINCHED) <
                        err(w[k - 1], FE_REF_PINCHED));
    }
    assert_true(err(w[2], FE_REF_PINCHED) < 0.02);
}

static void test_fv12(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    int n[] = {8, 12}, k, j;
    double f[2][6];
    for (k = 0; k < 2; k++) {
        assert_int_equal(fe_verif_fv12(c, n[k], 6, f[k]), PZ_OK);
        for (j = 0; j < 6; j++)
            print_message("FV12 %2dx%-2d mode %2d: %.4f Hz (ref %.3f, "
                          "%+.2f%%)\n", n[k], n[k], j + 7, f[k][j],
                          fe_ref_fv12[j], 100 * (f[k][j] / fe_ref_fv12[j] - 1));
    }
    for (j = 0; j < 6; j++) {
        assert_true(err(f[1][j], fe_ref_fv12[j]) <=
                    err(f[0][j], fe_ref_fv12[j]));
        if (j < 5) assert_true(err(f[1][j], fe_ref_fv12[j]) < 0.015);
    }
    /* the degenerate pair (modes 10, 11) stays degenerate */
    assert_close(f[1][3], f[1][4], 1e-8, 0);
}

static void test_clamped_cyl(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    int n[] = {4, 8, 16}, k;
    double f[3];
    for (k = 0; k < 3; k++) {
        assert_int_equal(fe_verif_clamped_cyl(c, n[k], n[k], 0, &f[k]),
                         PZ_OK);
        print_message("clamped cylinder %2dx%-2d: f1 = %.1f Hz (ref %.0f, "
                      "%+.2f%%)\n", n[k], n[k], f[k], FE_REF_CLAMPED_CYL,
                      100 * (f[k] / FE_REF_CLAMPED_CYL - 1));
        if (k > 0)
            assert_true(err(f[k], FE_REF_CLAMPED_CYL) <
                        err(f[k - 1], FE_REF_CLAMPED_CYL));
    }
    assert_true(err(f[2], FE_REF_CLAMPED_CYL) < 0.01);
}

/* Torsion of the clamped-clamped cylinder: about 3926 Hz (VALIDATION.md). */
static void test_cyl_torsion(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    int n[] = {4, 8, 12}, k;
    double f[3];
    for (k = 0; k < 3; k++) {
        assert_int_equal(fe_verif_cyl_torsion(c, n[k], n[k], &f[k]), PZ_OK);
        print_message("clamped cylinder torsion %2dx%-2d: %.1f Hz (ref %.0f, "
                      "%+.2f%%)\n", n[k], n[k], f[k], FE_REF_CYL_TORSION,
                      100 * (f[k] / FE_REF_CYL_TORSION - 1));
        if (k > 0)
            assert_true(err(f[k], FE_REF_CYL_TORSION) <
                        err(f[k - 1], FE_REF_CYL_TORSION));
    }
    assert_true(err(f[2], FE_REF_CYL_TORSION) < 0.01);
}

/* The Hughes-Brezzi factor: results do not depend on it in [1e-2, 1]. */
static void test_drilling_independence(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    const double alpha[3] = {1e-2, 1e-1, 1.0};
    double w[3], f[3];
    int k;
    for (k = 0; k < 3; k++) {
        assert_int_equal(fe_verif_scordelis(c, 16, 0, alpha[k], &w[k]),
                         PZ_OK);
        assert_int_equal(fe_verif_clamped_cyl(c, 12, 12, alpha[k], &f[k]),
                         PZ_OK);
        print_message("alpha %.0e: Scordelis-Lo 16x16 %.5f, clamped "
                      "cylinder 12x12 %.2f Hz\n", alpha[k], w[k], f[k]);
    }
    for (k = 1; k < 3; k++) {
        assert_close(w[k], w[0], 5e-3, 0);
        assert_close(f[k], f[0], 5e-3, 0);
    }
}

static void strip_x(double s, double t, const void *data, double x[3])
{
    (void)data;
    x[0] = 1.0 * s;
    x[1] = 0.1 * t;
    x[2] = 0;
}

/* Orthotropic cantilever strip (L = 1, b = 0.1, t = 0.01, nu12 = 0): the
 * tip deflection is Euler-Bernoulli F L^3 / (3 E I) plus Timoshenko shear
 * F L / (5/6 G A), with E = E1 for plies at 0 deg from the reference
 * direction x and E = E2 at 90 deg (ply rotation and reference direction
 * through the element). */
static double strip_tip(pz_ctx *c, double angle, const double ref[3],
                        int line)
{
    fe_mesh *m = NULL;
    fe_system *S = NULL;
    fe_material mat;
    fe_ply ply;
    fe_section_def sec;
    fe_support_def sup;
    fe_model md;
    double *f, *u, F[3] = {0, 0, 0.5}, w;
    assert_int_equal(fe_test_grid(c, 20, 2, 0, strip_x, NULL, &m), PZ_OK);
    assert_int_equal(fe_material_orthotropic(c, "ply", 100e9, 10e9, 0.0, 5e9,
                                             5e9, 5e9, 1600, &mat), PZ_OK);
    ply.mat = &mat;
    ply.thickness = 0.01;
    ply.angle = angle;
    memset(&sec, 0, sizeof(sec));
    sec.name = "strip";
    sec.group = "shell";
    sec.nply = 1;
    sec.ply = &ply;
    sec.top_kind = FE_TOP_DIRECTION;
    sec.top_dir[2] = 1;
    sec.has_ref = 1;
    memcpy(sec.ref, ref, sizeof(sec.ref));
    memset(&sup, 0, sizeof(sup));
    sup.name = "clamp";
    sup.group = "s0";
    sup.fix = 63;
    memset(&md, 0, sizeof(md));
    md.nsection = 1;
    md.section = &sec;
    md.nsupport = 1;
    md.support = &sup;
    assert_int_equal(fe_assemble(c, m, &md, &S), PZ_OK);
    f = (double *)calloc((size_t)S->n, sizeof(double));
    u = (double *)calloc((size_t)S->n, sizeof(double));
    assert_true(f && u);
    if (line) {                 /* 10 N/m along the tip edge: 1 N */
        double dz[3] = {0, 0, 1};
        assert_int_equal(fe_load_line(c, m, S, "s1", 10.0, dz, f), PZ_OK);
    } else {
        assert_int_equal(fe_load_point(c, S, fe_mesh_group(m, "c10")->node[0],
                                       F, f), PZ_OK);
        assert_int_equal(fe_load_point(c, S, fe_mesh_group(m, "c11")->node[0],
                                       F, f), PZ_OK);
    }
    assert_int_equal(fe_static_solve(c, S, f, u), PZ_OK);
    w = fe_system_value(S, u, fe_mesh_group(m, "c10")->node[0], 2);
    free(f);
    free(u);
    fe_system_free(c, &S);
    fe_mesh_free(c, &m);
    return w;
}

static void test_orthotropic_strip(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    const double I = 0.1 * 1e-6 / 12, A = 0.1 * 0.01, G = 5e9;
    const double x[3] = {1, 0, 0}, y[3] = {0, 1, 0};
    const double half_pi = 2 * atan(1.0);
    double w1 = 1.0 / (3 * 100e9 * I) + 1.0 / (5.0 / 6 * G * A);
    double w2 = 1.0 / (3 * 10e9 * I) + 1.0 / (5.0 / 6 * G * A);
    double a = strip_tip(c, 0, x, 0), b = strip_tip(c, half_pi, x, 0);
    double d = strip_tip(c, -half_pi, y, 0);  /* ref y, ply at -90: along x */
    double l = strip_tip(c, 0, x, 1);         /* the same 1 N as a line load */
    print_message("orthotropic strip: E1 %.5e (ref %.5e), E2 %.5e (ref "
                  "%.5e), ref y at -90 deg %.5e\n", a, w1, b, w2, d);
    assert_close(a, w1, 5e-3, 0);
    assert_close(b, w2, 5e-3, 0);
    assert_close(d, a, 1e-9, 0);
    assert_close(l, w1, 5e-3, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_scordelis, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_pinched, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_fv12, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_clamped_cyl, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_cyl_torsion, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_orthotropic_strip,
                                        pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_drilling_independence,
                                        pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
