/* test_fe_cases.c: fe's verification cases through the reduce solver.
 *
 * NAFEMS FV12 (free thin square plate, 10 m x 10 m x 0.05 m steel,
 * E = 200 GPa, nu = 0.3, rho = 8000 kg/m^3; NAFEMS, "The standard NAFEMS
 * benchmarks", 1990; VALIDATION.md), assembled by fe (MITC4, 12 x 12
 * quads, tests/fe/fe_testmesh.c), solved by rd_modes_compute as a free
 * structure: six rigid-body modes, then the flexible ones, against
 *   - LAPACK's dsygvd on the same K and M, the independent solve (to 2e-7
 *     relative: dsygvd's own error, eps lambda_max / lambda, is 8e-8 here;
 *     the 1e-10 comparisons are on the well-conditioned chains of
 *     test_modes.c);
 *   - the NAFEMS reference (1.5%, the criterion of fe's own test at this
 *     mesh, modes 7-11), the degenerate pairs (4.233 Hz; 7.654 Hz on this
 *     mesh, cut by the count and so kept whole) found in full.
 * Not declared free, the same model is refused.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <lapacke.h>

#include "pz_test.h"
#include "core/mm.h"
#include "fe/model.h"
#include "fe/shell.h"
#include "../fe/fe_testmesh.h"   /* fe's structured test meshes */
#include "reduce/modes.h"

#define TWO_PI 6.283185307179586476925286766559

/* NAFEMS FV12 reference frequencies [Hz], modes 7-12 */
static const double fv12_ref[6] = {1.622, 2.360, 2.922, 4.233, 4.233, 7.416};

static void plate_x(double s, double t, const void *data, double x[3])
{
    const double *L = (const double *)data;
    x[0] = L[0] * s;
    x[1] = L[1] * t;
    x[2] = 0;
}

static void test_fv12(void **state)
{
    pz_ctx *c = *state;
    double L[2] = {10.0, 10.0}, *w = NULL;
    fe_mesh *m = NULL;
    fe_system *S = NULL;
    fe_material mat;
    fe_ply ply;
    fe_section_def sec;
    fe_model md;
    rd_modes_opts o;
    rd_modes *modes = NULL;
    pz_mat *Kd = NULL, *Md = NULL;

    assert_int_equal(fe_test_grid(c, 12, 12, 0, plate_x, L, &m), PZ_OK);
    assert_int_equal(fe_material_isotropic(c, "steel", 200e9, 0.3, 8000, &mat),
                     PZ_OK);
    ply.mat = &mat;
    ply.thickness = 0.05;
    ply.angle = 0;
    memset(&sec, 0, sizeof(sec));
    sec.name = "sections.plate";
    sec.group = "shell";
    sec.nply = 1;
    sec.ply = &ply;
    sec.top_kind = FE_TOP_DIRECTION;
    sec.top_dir[2] = 1;
    memset(&md, 0, sizeof(md));
    md.nsection = 1;
    md.section = &sec;
    assert_int_equal(fe_assemble(c, m, &md, &S), PZ_OK);

    /* the independent solve */
    w = malloc((size_t)S->n * sizeof *w);
    assert_non_null(w);
    assert_int_equal(pz_sparse_to_dense(c, S->K, &Kd), PZ_OK);
    assert_int_equal(pz_sparse_to_dense(c, S->M, &Md), PZ_OK);
    assert_int_equal(LAPACKE_dsygvd(LAPACK_COL_MAJOR, 1, 'N', 'L', S->n, Kd->x,
                                    S->n, Md->x, S->n, w), 0);
    pz_mat_free(c, &Kd);
    pz_mat_free(c, &Md);

    /* not declared free: refused */
    rd_modes_opts_init(&o);
    o.count = 12;
    assert_status_msg(c, rd_modes_compute(c, S->K, S->M, &o, &modes),
                      PZ_ERR_INPUT, "6 rigid-body|not declared free");
    pz_ctx_clear(c);

    /* mode 12 (7.654 Hz on this mesh) has an exact partner, mode 13: both
     * are kept, with a warning */
    o.free = 1;
    assert_int_equal(rd_modes_compute(c, S->K, S->M, &o, &modes), PZ_WARNING);
    assert_non_null(strstr(c->warnings, "degenerate"));
    assert_int_equal(modes->r, 13);
    assert_int_equal(modes->nrigid, 6);
    for (int k = 0; k < 6; k++)
        assert_true(modes->freq_hz[k] < 1e-3);          /* rigid */
    /* dsygvd's own error is about eps lambda_max / lambda relative, 8e-8
     * here (lambda_max / lambda_7 = 3.7e8); our residuals are ~1e-11 */
    print_message("lambda_max / lambda_7 = %.3g, max residual %.3g\n",
                  w[S->n - 1] / w[6], modes->max_resid);
    assert_close(modes->lambda[12], modes->lambda[11], 1e-8, 0);
    for (int k = 6; k < 13; k++) {
        assert_close(modes->lambda[k], w[k], 2e-7, 0);
        if (k < 12)
            print_message("FV12 mode %2d: %.5f Hz (NAFEMS %.3f)\n", k + 1,
                          modes->freq_hz[k], fv12_ref[k - 6]);
        if (k < 11) assert_close(modes->freq_hz[k], fv12_ref[k - 6], 0.015, 0);
    }
    /* the degenerate pair (modes 10, 11) in full */
    assert_close(modes->lambda[9], modes->lambda[10], 1e-8, 0);
    assert_true(modes->max_resid <= 1e-6);
    assert_true(modes->orth <= 1e-10);
    assert_int_equal(modes->count_below, 13);

    rd_modes_free(c, &modes);
    free(w);
    fe_system_free(c, &S);
    fe_mesh_free(c, &m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_fv12, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
