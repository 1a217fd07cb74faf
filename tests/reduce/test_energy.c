/* test_energy.c: the strain-energy overlap of modes with patch regions
 * (reduce/energy.h), on a cantilever plate whose answer is known by hand
 * and by symmetry.
 *
 * An aluminium plate 0.3 m x 0.2 m x 2 mm (8 x 4 MITC4 quads,
 * tests/fe/fe_testmesh.c) clamped at x = 0, with three piezo patches: pL
 * over the half y < 0.1 and pR over y > 0.1 on the top face, pAll over the
 * whole bottom face; no channel (all short-circuited), no springs, so K is
 * exactly the sum of the element matrices.  Oracles:
 *   - pAll holds every element: energy 1 for every mode (hand: phi' K phi
 *     = lambda for a mass-normalized mode);
 *   - pL and pR split the plate: energy(pL) + energy(pR) = 1;
 *   - the plate, its supports and patches are symmetric about y = 0.1, and
 *     each mode is symmetric or antisymmetric, so its strain-energy density
 *     is symmetric: energy(pL) = energy(pR);
 *   - the torsion mode (mode 2) has drive |phi' b| ~ 0 on pL + pR together
 *     by antisymmetry, yet half its energy in each: what the overlap adds.
 * Faults: a dofmap that does not fit, a patch group the mesh lacks.
 * The stage on the plate case (meshes/plate, gmsh; skipped without it)
 * writes the energies into participation.yaml and the mode pictures
 * (modes.vtu, modes.pvd, modes/, mode_<k>.png) listed in its manifest.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "pz_test.h"
#include "core/case.h"
#include "core/mm.h"
#include "core/pipeline.h"
#include "core/stage.h"
#include "core/yaml.h"
#include "fe/stage.h"
#include "reduce/stage.h"
#include "fe/model.h"
#include "fe/shell.h"
#include "../fe/fe_testmesh.h"
#include "reduce/energy.h"
#include "reduce/modes.h"

static const double Lxy[2] = {0.3, 0.2};

static void plate_x(double s, double t, const void *data, double x[3])
{
    const double *L = (const double *)data;
    x[0] = L[0] * s;
    x[1] = L[1] * t;
    x[2] = 0;
}

static int left(const double *x, const void *d) { (void)d; return x[1] < 0.1; }
static int right(const double *x, const void *d) { (void)d; return x[1] > 0.1; }
static int all(const double *x, const void *d) { (void)d; (void)x; return 1; }

typedef struct plate {
    fe_mesh *m;
    fe_material al, pz;
    fe_ply ply;
    fe_section_def sec;
    fe_patch_def pat[3];
    fe_support_def sup;
    fe_model md;
    fe_system *S;
    rd_modes *modes;
    pz_mat *dm;
} plate;

static void plate_make(pz_ctx *c, plate *p)
{
    rd_modes_opts o;
    memset(p, 0, sizeof *p);
    assert_int_equal(fe_test_grid(c, 8, 4, 0, plate_x, Lxy, &p->m), PZ_OK);
    assert_int_equal(fe_test_group_where(c, p->m, "pL", left, NULL), PZ_OK);
    assert_int_equal(fe_test_group_where(c, p->m, "pR", right, NULL), PZ_OK);
    assert_int_equal(fe_test_group_where(c, p->m, "pAll", all, NULL), PZ_OK);
    assert_int_equal(fe_material_isotropic(c, "al", 70e9, 0.33, 2700, &p->al),
                     PZ_OK);
    /* PZT-5A class data (VALIDATION.md) */
    assert_int_equal(fe_material_piezo(c, "pzt", 16.4e-12, -5.74e-12,
                                       -171e-12, 1.5052e-8, 7750, &p->pz),
                     PZ_OK);
    p->ply.mat = &p->al;
    p->ply.thickness = 2e-3;
    p->sec.name = "sections.plate";
    p->sec.group = "shell";
    p->sec.nply = 1;
    p->sec.ply = &p->ply;
    p->sec.top_kind = FE_TOP_DIRECTION;
    p->sec.top_dir[2] = 1;
    {
        const char *names[3] = {"pL", "pR", "pAll"};
        for (int k = 0; k < 3; k++) {
            p->pat[k].name = names[k];
            p->pat[k].group = names[k];
            p->pat[k].mat = &p->pz;
            p->pat[k].thickness = 0.2e-3;
            p->pat[k].side = k < 2 ? FE_SIDE_TOP : FE_SIDE_BOTTOM;
            p->pat[k].poling = FE_POLING_OUTWARD;
        }
    }
    p->sup.name = "supports.clamp";
    p->sup.group = "s0";
    p->sup.fix = 63;
    p->md.nsection = 1;
    p->md.section = &p->sec;
    p->md.npatch = 3;
    p->md.patch = p->pat;
    p->md.nsupport = 1;
    p->md.support = &p->sup;
    assert_int_equal(fe_assemble(c, p->m, &p->md, &p->S), PZ_OK);
    rd_modes_opts_init(&o);
    o.count = 4;
    assert_true(rd_modes_compute(c, p->S->K, p->S->M, &o, &p->modes) >= 0);
    assert_int_equal(pz_mat_new(c, p->S->n, 2, &p->dm), PZ_OK);
    for (int d = 0; d < p->S->n; d++) {
        PZ_AT(p->dm, d, 0) = (double)p->S->dof_tag[d];
        PZ_AT(p->dm, d, 1) = p->S->dof_comp[d];
    }
}

static void plate_free(pz_ctx *c, plate *p)
{
    pz_mat_free(c, &p->dm);
    rd_modes_free(c, &p->modes);
    fe_system_free(c, &p->S);
    fe_mesh_free(c, &p->m);
}

static void test_energy_by_symmetry(void **state)
{
    pz_ctx *c = *state;
    plate p;
    pz_mat *E = NULL;
    double *area = NULL;

    plate_make(c, &p);
    assert_int_equal(rd_patch_energy(c, p.m, &p.md, p.dm, "dofmap", p.modes, 4,
                                     &E, &area), PZ_OK);
    assert_int_equal(E->m, 3);
    assert_int_equal(E->n, 4);
    assert_close(area[0], 0.03, 1e-12, 0);
    assert_close(area[1], 0.03, 1e-12, 0);
    assert_close(area[2], 0.06, 1e-12, 0);
    for (int i = 0; i < 4; i++) {
        print_message("mode %d (%.3f Hz): energy pL %.6f pR %.6f pAll %.12f\n",
                      i + 1, p.modes->freq_hz[i], PZ_AT(E, 0, i),
                      PZ_AT(E, 1, i), PZ_AT(E, 2, i));
        assert_close(PZ_AT(E, 2, i), 1.0, 1e-9, 0);
        assert_close(PZ_AT(E, 0, i) + PZ_AT(E, 1, i), 1.0, 1e-9, 0);
        assert_close(PZ_AT(E, 0, i), PZ_AT(E, 1, i), 1e-6, 0);
    }
    /* the torsion mode: pL and pR together do not drive it (their drives
     * cancel, antisymmetry), though each holds half its strain energy */
    {
        double bl, br, scale;
        {
            pz_mat *Bp = NULL, *T = NULL;           /* T = Bu_patch' Phi */
            assert_int_equal(pz_sparse_to_dense(c, p.S->Bu_patch, &Bp), PZ_OK);
            assert_int_equal(pz_mat_mul(c, 1, 0, Bp, p.modes->Phi, &T), PZ_OK);
            bl = PZ_AT(T, 0, 1);
            br = PZ_AT(T, 1, 1);
            scale = fabs(PZ_AT(T, 0, 0)) + fabs(PZ_AT(T, 1, 0));
            pz_mat_free(c, &Bp);
            pz_mat_free(c, &T);
        }
        print_message("mode 2: drive pL %.3g pR %.3g (mode 1: %.3g)\n", bl,
                      br, scale);
        assert_true(fabs(bl + br) < 1e-6 * scale);
        assert_true(PZ_AT(E, 0, 1) > 0.4);
    }
    pz_mat_free(c, &E);
    pz_free(c, area);
    plate_free(c, &p);
}

/* rd_patch_energy_raw on complementary element sets (as the ranks of
 * piezoshell-mpi own them) sums to rd_patch_energy's terms times lambda,
 * and the areas to the regions' areas: K_p is a sum of element matrices.
 * An empty set gives zeros. */
static void test_energy_raw_parts(void **state)
{
    pz_ctx *c = *state;
    plate p;
    pz_mat *E = NULL, *R[3] = {NULL, NULL, NULL};
    double *area = NULL, ar[3][3];
    unsigned char *mask[3];

    plate_make(c, &p);
    assert_int_equal(rd_patch_energy(c, p.m, &p.md, p.dm, "dofmap", p.modes, 4,
                                     &E, &area), PZ_OK);
    for (int t = 0; t < 3; t++) {
        mask[t] = (unsigned char *)pz_calloc(c, (size_t)p.m->nelem, 1);
        assert_non_null(mask[t]);
        assert_int_equal(pz_mat_new(c, 3, 4, &R[t]), PZ_OK);
    }
    for (int e = 0; e < p.m->nelem; e++) {     /* a ragged split; t = 2 empty */
        mask[0][e] = (unsigned char)(e % 3 == 0);
        mask[1][e] = (unsigned char)(e % 3 != 0);
    }
    for (int t = 0; t < 3; t++)
        assert_int_equal(rd_patch_energy_raw(c, p.m, &p.md, mask[t],
                                             p.S->node_dof, p.modes->Phi, 4,
                                             R[t], ar[t]), PZ_OK);
    for (int q = 0; q < 3; q++) {
        assert_close(ar[0][q] + ar[1][q], area[q], 1e-12, 0);
        assert_true(ar[2][q] == 0.0);
        for (int i = 0; i < 4; i++) {
            double whole = PZ_AT(E, q, i) * p.modes->lambda[i];
            /* x' K_p x sums large terms of both signs (membrane and
             * drilling stiffness against small strains): parts and whole
             * round differently, 1.4e-11 measured */
            assert_close(PZ_AT(R[0], q, i) + PZ_AT(R[1], q, i), whole,
                         1e-9, 0);
            assert_true(PZ_AT(R[0], q, i) > 0 && PZ_AT(R[1], q, i) > 0);
            assert_true(PZ_AT(R[2], q, i) == 0.0);
        }
    }
    for (int t = 0; t < 3; t++) {
        pz_free(c, mask[t]);
        pz_mat_free(c, &R[t]);
    }
    pz_mat_free(c, &E);
    pz_free(c, area);
    plate_free(c, &p);
}

static void test_energy_faults(void **state)
{
    pz_ctx *c = *state;
    plate p;
    pz_mat *E = NULL, *bad = NULL;
    double *area = NULL;
    fe_patch_def keep;

    plate_make(c, &p);
    assert_int_equal(pz_mat_dup(c, p.dm, &bad), PZ_OK);
    PZ_AT(bad, 7, 0) = 9999;
    assert_status_msg(c, rd_patch_energy(c, p.m, &p.md, bad, "fe/dofmap.mtx",
                                         p.modes, 2, &E, &area),
                      PZ_ERR_INPUT, "fe/dofmap.mtx: row 8:|node tag 9999");
    pz_ctx_clear(c);
    PZ_AT(bad, 7, 0) = PZ_AT(p.dm, 7, 0);
    PZ_AT(bad, 7, 1) = 0;
    assert_status_msg(c, rd_patch_energy(c, p.m, &p.md, bad, "fe/dofmap.mtx",
                                         p.modes, 2, &E, &area),
                      PZ_ERR_INPUT, "row 8:|component 1-6");
    pz_ctx_clear(c);
    pz_mat_free(c, &bad);
    assert_int_equal(pz_mat_new(c, 5, 2, &bad), PZ_OK);
    assert_status_msg(c, rd_patch_energy(c, p.m, &p.md, bad, "fe/dofmap.mtx",
                                         p.modes, 2, &E, &area),
                      PZ_ERR_INPUT, "fe/dofmap.mtx is 5 x 2");
    pz_ctx_clear(c);
    pz_mat_free(c, &bad);
    keep = p.pat[1];
    p.pat[1].group = "nowhere";
    assert_status_msg(c, rd_patch_energy(c, p.m, &p.md, p.dm, "dofmap",
                                         p.modes, 2, &E, &area),
                      PZ_ERR_INPUT, "patch pR|no elements in group nowhere");
    pz_ctx_clear(c);
    assert_null(E);
    assert_null(area);
    p.pat[1] = keep;
    plate_free(c, &p);
}

static void test_plate_stage(void **state)
{
    pz_ctx *c = *state, rc;
    pz_registry *reg = NULL;
    pz_case *cs = NULL;
    pz_stage_in *in = NULL;
    pz_ydoc *doc = NULL;
    char out[600], *path = NULL;
    const pz_ynode *n;
    int st;

    if (system("gmsh --version > /dev/null 2>&1") != 0) {
        print_message("gmsh not found: plate stage skipped\n");
        skip();
    }
    pz_ctx_init(&rc);                  /* the registry outlives nothing here */
    assert_int_equal(pz_registry_new(&rc, &reg), PZ_OK);
    assert_int_equal(pz_registry_add(&rc, reg, "fe", fe_keys, fe_nkeys), PZ_OK);
    assert_int_equal(pz_registry_add(&rc, reg, "reduce", rd_stage.keys,
                                     rd_stage.nkeys), PZ_OK);
    st = pz_case_load(c, pz_test_src("meshes/plate/plate.yaml"), NULL, 0, &cs);
    if (st != PZ_OK) print_message("%s\n", c->msg);
    assert_int_equal(st, PZ_OK);
    st = pz_case_check(c, cs, reg);
    assert_true(st >= 0);
    pz_ctx_clear(c);
    snprintf(out, sizeof out, "%s", pz_test_tmpdir("energy_plate"));
    assert_true(pz_stage_execute(c, &fe_stage, cs, out, 1, NULL) >= 0);
    assert_true(pz_stage_execute(c, &rd_stage, cs, out, 1, NULL) >= 0);
    assert_int_equal(pz_stage_open(c, out, "reduce", &in), PZ_OK);
    assert_string_equal(pz_stage_in_data(in, "mode_view.vtu")->str, "modes.vtu");
    assert_string_equal(pz_stage_in_data(in, "mode_view.pvd")->str, "modes.pvd");
    assert_string_equal(pz_stage_in_data(in, "participation.energy")->str,
                        "true");
    n = pz_stage_in_data(in, "mode_view.pictures");
    if (system("command -v gnuplot > /dev/null 2>&1") == 0) {
        assert_int_equal(n->n, 3);
        assert_int_equal(pz_stage_in_path(c, in, "mode_1.png", &path), PZ_OK);
        PZ_FREE(c, &path);
    }
    assert_int_equal(pz_stage_in_path(c, in, "modes/mode_3.vtu", &path), PZ_OK);
    PZ_FREE(c, &path);
    assert_int_equal(pz_stage_in_path(c, in, "participation.yaml", &path),
                     PZ_OK);
    assert_int_equal(pz_yaml_load_file(c, path, &doc), PZ_OK);
    PZ_FREE(c, &path);
    /* the patches' fractions: each in (0, 1), their area 50 x 25 mm */
    n = pz_ynode_at(doc->root, "patches.A1_1.energy_abs");
    assert_non_null(n);
    assert_int_equal(n->n, 3);
    for (int i = 0; i < 3; i++) {
        double v = atof(n->vals[i]->str);
        assert_true(v > 0 && v < 1);
    }
    assert_close(atof(pz_ynode_at(doc->root, "patches.S1_1.area_m2")->str),
                 0.05 * 0.025, 1e-9, 0);
    assert_non_null(pz_ynode_at(doc->root, "patches.S1_1.score_energy"));
    pz_ydoc_free(c, &doc);
    pz_stage_in_free(c, &in);
    pz_case_free(c, &cs);
    pz_registry_free(&rc, &reg);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_energy_by_symmetry,
                                        pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_energy_raw_parts,
                                        pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_energy_faults, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_plate_stage, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
