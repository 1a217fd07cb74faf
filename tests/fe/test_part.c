/* test_part.c: the model assembled in parts (fe/part.h, the distributed
 * assembly of piezoshell-mpi) against fe_assemble on the whole mesh.
 * Oracle: fe_assemble itself (tests/fe's other units verify it).  A
 * cantilever plate, quads and triangles, with an actuator patch (top), an
 * open-circuit voltage sensor (top: the condensed k k'/C stiffening couples
 * its nodes), a charge sensor (bottom), a support, springs to ground, a
 * shaker and a measurement point; the elements split into 1, 2 and 3 parts
 * (interleaved, so that the parts share many nodes and patches): the same
 * numbering, and the sum of the parts' K and M plus finish's K equal
 * fe_assemble's K and M, and finish's Bu Cy Ew Cm Bu_patch Cy_patch equal
 * fe_assemble's, to 1e-13 of each matrix's largest entry.  Element errors
 * of a part name the mesh file's element as fe_assemble does; layout
 * errors are fe_assemble's. */
#include "pz_test.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/dense.h"
#include "core/mm.h"
#include "fe/model.h"
#include "fe/part.h"
#include "fe_testmesh.h"

static const double EPS0 = 8.8541878128e-12;

static void plate_x(double s, double t, const void *data, double x[3])
{
    (void)data;
    x[0] = 0.3 * s;
    x[1] = 0.2 * t;
    x[2] = 0.002 * s * t;               /* slightly curved */
}

static int in_box(const double *x, const void *data)
{
    const double *b = (const double *)data;
    return x[0] > b[0] && x[0] < b[1] && x[1] > b[2] && x[1] < b[3];
}

typedef struct fixture {
    fe_mesh *mesh;
    fe_material al, pzt;
    fe_ply ply;
    fe_section_def sec;
    fe_patch_def pat[3];
    int ca[1], cs[1], cq[1];
    fe_channel_def ch[3];
    fe_support_def sup[2];
    fe_point_def shk, meas;
    fe_model md;
} fixture;

static void setup(pz_ctx *c, fixture *f, int tri)
{
    static const double ba[4] = {0.0, 0.1, 0.0, 0.1};
    static const double bs[4] = {0.15, 0.3, 0.1, 0.2};
    static const double bq[4] = {0.15, 0.3, 0.0, 0.1};
    memset(f, 0, sizeof *f);
    assert_int_equal(fe_test_grid(c, 8, 6, tri, plate_x, NULL, &f->mesh),
                     PZ_OK);
    assert_int_equal(fe_test_group_where(c, f->mesh, "A", in_box, ba), PZ_OK);
    assert_int_equal(fe_test_group_where(c, f->mesh, "S", in_box, bs), PZ_OK);
    assert_int_equal(fe_test_group_where(c, f->mesh, "Q", in_box, bq), PZ_OK);
    assert_int_equal(fe_material_isotropic(c, "al", 70e9, 0.33, 2700, &f->al),
                     PZ_OK);
    assert_int_equal(fe_material_piezo(c, "pzt", 16.4e-12, -5.74e-12,
                                       -171e-12, 1700 * EPS0, 7750, &f->pzt),
                     PZ_OK);
    f->ply.mat = &f->al;
    f->ply.thickness = 2e-3;
    f->sec.name = "sections.plate";
    f->sec.group = "shell";
    f->sec.nply = 1;
    f->sec.ply = &f->ply;
    f->sec.top_kind = FE_TOP_DIRECTION;
    f->sec.top_dir[2] = 1;
    for (int k = 0; k < 3; k++) {
        f->pat[k].name = k == 0 ? "A" : k == 1 ? "S" : "Q";
        f->pat[k].group = f->pat[k].name;
        f->pat[k].mat = &f->pzt;
        f->pat[k].thickness = 0.2e-3;
        f->pat[k].side = k == 2 ? FE_SIDE_BOTTOM : FE_SIDE_TOP;
        f->pat[k].poling = FE_POLING_OUTWARD;
    }
    f->ca[0] = 0;
    f->cs[0] = 1;
    f->cq[0] = 2;
    f->ch[0] = (fe_channel_def){"A1", FE_ACTUATOR, FE_OUT_VOLTAGE, 1, f->ca};
    f->ch[1] = (fe_channel_def){"S1", FE_SENSOR, FE_OUT_VOLTAGE, 1, f->cs};
    f->ch[2] = (fe_channel_def){"Q1", FE_SENSOR, FE_OUT_CHARGE, 1, f->cq};
    f->sup[0].name = "supports.root";
    f->sup[0].group = "s0";
    f->sup[0].fix = 0x3f;
    f->sup[1].name = "supports.tip";
    f->sup[1].group = "s1";
    f->sup[1].spring[2] = 1e3;
    f->sup[1].spring[4] = 5.0;
    f->shk = (fe_point_def){"shaker", "c11", {0, 0.3, 1}};
    f->meas = (fe_point_def){"P1", "c10", {0, 0, 1}};
    f->md.nsection = 1;
    f->md.section = &f->sec;
    f->md.npatch = 3;
    f->md.patch = f->pat;
    f->md.nchannel = 3;
    f->md.channel = f->ch;
    f->md.nsupport = 2;
    f->md.support = f->sup;
    f->md.nshaker = 1;
    f->md.shaker = &f->shk;
    f->md.nmeas = 1;
    f->md.meas = &f->meas;
}

/* D += A (dense, symmetric expanded when A is), rows/cols through map */
static void add_dense(pz_mat *D, const pz_sparse *A, const int *map)
{
    for (int j = 0; j < A->n; j++)
        for (int64_t q = A->p[j]; q < A->p[j + 1]; q++) {
            int r = map ? map[A->i[q]] : (int)A->i[q];
            int cc = map ? map[j] : j;
            if (r < 0 || cc < 0) continue;
            PZ_AT(D, r, cc) += A->x[q];
            if (A->symmetric && A->i[q] != j) PZ_AT(D, cc, r) += A->x[q];
        }
}

static void same(pz_ctx *c, const pz_mat *A, const pz_sparse *B,
                 const char *what)
{
    pz_mat *D = NULL;
    double mx = 0, d = 0;
    assert_int_equal(pz_sparse_to_dense(c, B, &D), PZ_OK);
    assert_int_equal(A->m, D->m);
    assert_int_equal(A->n, D->n);
    for (size_t k = 0; k < (size_t)A->m * (size_t)A->n; k++) {
        mx = fmax(mx, fabs(D->x[k]));
        d = fmax(d, fabs(A->x[k] - D->x[k]));
    }
    if (!(d <= 1e-13 * mx)) fail_msg("%s: difference %.3g of %.3g", what, d, mx);
    pz_mat_free(c, &D);
}

static void check_parts(pz_ctx *c, int tri, int nparts)
{
    fixture f;
    fe_system *S = NULL, *fin = NULL;
    fe_layout *L = NULL;
    pz_mat *K = NULL, *M = NULL, *cap = NULL;
    pz_sparse *Kuv = NULL;
    int64_t *ti = NULL, *tj = NULL, nt = 0;
    double *tx = NULL, *capv;
    setup(c, &f, tri);
    assert_int_equal(fe_assemble(c, f.mesh, &f.md, &S), PZ_OK);
    assert_int_equal(fe_layout_build(c, f.mesh, &f.md, &L), PZ_OK);
    assert_int_equal(L->n, S->n);
    assert_memory_equal(L->node_dof, S->node_dof,
                        6 * (size_t)f.mesh->nnode * sizeof(int));
    assert_int_equal(pz_mat_new(c, S->n, S->n, &K), PZ_OK);
    assert_int_equal(pz_mat_new(c, S->n, S->n, &M), PZ_OK);
    assert_int_equal(pz_mat_new(c, 3, 1, &cap), PZ_OK);
    ti = (int64_t *)pz_malloc(c, (size_t)S->n * 3 + 1, sizeof(int64_t));
    tj = (int64_t *)pz_malloc(c, (size_t)S->n * 3 + 1, sizeof(int64_t));
    tx = (double *)pz_malloc(c, (size_t)S->n * 3 + 1, sizeof(double));
    assert_non_null(ti);
    assert_non_null(tj);
    assert_non_null(tx);
    for (int p = 0; p < nparts; p++) {
        int *el = (int *)pz_malloc(c, (size_t)f.mesh->nelem + 1, sizeof(int));
        int ne = 0;
        fe_part *P = NULL;
        assert_non_null(el);
        for (int e = 0; e < f.mesh->nelem; e++)
            if (e % nparts == p) el[ne++] = e;   /* lines and points too */
        assert_int_equal(fe_part_assemble(c, f.mesh, &f.md, L, ne, el, &P),
                         PZ_OK);
        assert_non_null(P->sys);
        add_dense(K, P->sys->K, P->gdof);
        add_dense(M, P->sys->M, P->gdof);
        for (int j = 0; j < P->sys->npatch; j++) {
            cap->x[P->gpatch[j]] += P->sys->cap[j];
            for (int64_t q = P->sys->Kuv->p[j]; q < P->sys->Kuv->p[j + 1]; q++) {
                int d = P->gdof[P->sys->Kuv->i[q]];
                if (d < 0) continue;
                assert_true(nt < (int64_t)S->n * 3);
                ti[nt] = d;
                tj[nt] = P->gpatch[j];
                tx[nt++] = P->sys->Kuv->x[q];
            }
        }
        fe_part_free(c, &P);
        pz_free(c, el);
    }
    assert_int_equal(pz_sparse_from_triplets(c, S->n, 3, 0, nt, ti, tj, tx,
                                             &Kuv), PZ_OK);
    capv = cap->x;
    for (int k = 0; k < 3; k++) assert_close(capv[k], S->cap[k], 1e-13, 0);
    assert_int_equal(fe_part_finish(c, f.mesh, &f.md, L, Kuv, capv, &fin),
                     PZ_OK);
    add_dense(K, fin->K, NULL);
    same(c, K, S->K, "K");
    same(c, M, S->M, "M");
    {
        const pz_sparse *a[] = {fin->Bu, fin->Cy, fin->Ew, fin->Cm,
                                fin->Bu_patch, fin->Cy_patch, fin->Kuv};
        const pz_sparse *b[] = {S->Bu, S->Cy, S->Ew, S->Cm, S->Bu_patch,
                                S->Cy_patch, S->Kuv};
        const char *nm[] = {"Bu", "Cy", "Ew", "Cm", "Bu_patch", "Cy_patch",
                            "Kuv"};
        for (int k = 0; k < 7; k++) {
            pz_mat *D = NULL;
            assert_int_equal(pz_sparse_to_dense(c, b[k], &D), PZ_OK);
            same(c, D, a[k], nm[k]);
            pz_mat_free(c, &D);
        }
    }
    assert_int_equal(fin->nact, 1);
    assert_int_equal(fin->nsens, 2);
    for (int d = 0; d < S->n; d++) {
        assert_int_equal(fin->dof_tag[d], S->dof_tag[d]);
        assert_int_equal(fin->dof_comp[d], S->dof_comp[d]);
    }
    pz_sparse_free(c, &Kuv);
    pz_free(c, ti);
    pz_free(c, tj);
    pz_free(c, tx);
    pz_mat_free(c, &K);
    pz_mat_free(c, &M);
    pz_mat_free(c, &cap);
    fe_system_free(c, &S);
    fe_system_free(c, &fin);
    fe_layout_free(c, &L);
    fe_mesh_free(c, &f.mesh);
}

static void test_parts_quads(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    for (int np = 1; np <= 3; np++) check_parts(c, 0, np);
}

static void test_parts_triangles(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    check_parts(c, 1, 2);
}

/* A degenerate element in a part: the message of fe_assemble */
static void test_part_element_error(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    fixture f;
    fe_layout *L = NULL;
    fe_part *P = NULL;
    int *el, e, st;
    char want[PZ_MSG_LEN], got[PZ_MSG_LEN];
    fe_system *S = NULL;
    setup(c, &f, 0);
    /* collapse one quad of the shell: its four nodes on one line */
    e = f.mesh->group[0].elem[5];
    for (int a = f.mesh->eptr[e] + 1; a < f.mesh->eptr[e + 1]; a++)
        memcpy(&f.mesh->xyz[3 * f.mesh->enode[a]],
               &f.mesh->xyz[3 * f.mesh->enode[f.mesh->eptr[e]]],
               3 * sizeof(double));
    assert_int_equal(fe_layout_build(c, f.mesh, &f.md, &L), PZ_OK);
    st = fe_assemble(c, f.mesh, &f.md, &S);
    assert_int_equal(st, PZ_ERR_INPUT);
    snprintf(want, sizeof want, "%s", strstr(c->msg, "element"));
    c->status = PZ_OK;
    c->msg[0] = '\0';
    /* the whole mesh as one part (the collapse distorts the neighbours
     * too: the first bad element in the file's order is reported) */
    el = (int *)pz_malloc(c, (size_t)f.mesh->nelem, sizeof(int));
    assert_non_null(el);
    for (int k = 0; k < f.mesh->nelem; k++) el[k] = k;
    st = fe_part_assemble(c, f.mesh, &f.md, L, f.mesh->nelem, el, &P);
    pz_free(c, el);
    assert_int_equal(st, PZ_ERR_INPUT);
    snprintf(got, sizeof got, "%s", strstr(c->msg, "element"));
    assert_string_equal(got, want);
    c->status = PZ_OK;
    c->msg[0] = '\0';
    fe_part_free(c, &P);
    fe_layout_free(c, &L);
    fe_mesh_free(c, &f.mesh);
}

/* A group the layout needs and the mesh lacks: fe_assemble's words */
static void test_layout_errors(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    fixture f;
    fe_layout *L = NULL;
    setup(c, &f, 0);
    f.pat[1].group = "nothere";
    assert_status_msg(c, fe_layout_build(c, f.mesh, &f.md, &L), PZ_ERR_INPUT,
                      "patch S|nothere|not a physical group");
    c->status = PZ_OK;
    f.pat[1].group = "A";                      /* overlaps A on the top */
    assert_status_msg(c, fe_layout_build(c, f.mesh, &f.md, &L), PZ_ERR_INPUT,
                      "patches A and S overlap on the top face");
    c->status = PZ_OK;
    assert_null(L);
    fe_mesh_free(c, &f.mesh);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_parts_quads, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_parts_triangles,
                                        pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_part_element_error,
                                        pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_layout_errors, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
