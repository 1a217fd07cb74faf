/* test_piezo.c: piezoelectric coupling against the analytic cases of
 * VALIDATION.md ("Piezoelectric layers"), each within 1%:
 *   - free actuation of a free PZT-5A plate (in-plane strain d31 V / h, no
 *     bending) and its capacitances (blocked eps33* A / h = 7.653 nF,
 *     stress-free eps33T A / h = 12.04 nF), kernel level;
 *   - the three-layer cantilever actuator (tip 1.8888e-4 m), through an
 *     actuator channel of two patches in parallel (Bu);
 *   - the short-circuit sensor charge of the same beam under a 1 N tip
 *     force (9.444e-7 C), through a charge sensor channel (Cy);
 *   - the PVDF series bimorph (Tzou & Tseng 1990; Hwang & Park 1993):
 *     w(x) = 3 d31 V x^2 / (2 t^2), tip 0.345 um;
 *   - an open-circuit voltage sensor: fe's condensed K and Cy equal the
 *     solution of the full coupled system [K k; k' -C] [u; V] = [f; 0].
 * Errors: overlapping patches, empty patch, patch outside a section, a
 * patch wired twice.
 */
#include "pz_test.h"

#include <lapacke.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/dense.h"
#include "fe/model.h"
#include "fe_testmesh.h"

static const double EPS0 = 8.8541878128e-12;

/* PZT-5A class data (VALIDATION.md) */
static void pzt5a(pz_ctx *c, double s12, fe_material *m)
{
    assert_int_equal(fe_material_piezo(c, "pzt5a", 16.4e-12, s12, -171e-12,
                                       1700 * EPS0, 7750, m), PZ_OK);
}

static void plate_x(double s, double t, const void *data, double x[3])
{
    const double *L = (const double *)data;
    x[0] = L[0] * s;
    x[1] = L[1] * t;
    x[2] = 0;
}

/* Free PZT plate, one element, kernel level: a 20 x 20 x 0.5 mm patch. */
static void test_free_actuation_and_capacitance(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    fe_material m;
    fe_layer lay;
    fe_shell_in in;
    fe_shell_out out;
    const double a = 0.02, h = 0.5e-3, V = 100;
    double K[24 * 24], f[24], Kr[18 * 18], fr[18], kK;
    int ipiv[18], i, j;
    pzt5a(c, -5.74e-12, &m);
    memset(&lay, 0, sizeof(lay));
    lay.mat = &m;
    lay.zb = -h / 2;
    lay.zt = h / 2;
    lay.electrode = 0;
    lay.vsign = 1;          /* outward poling: E_p = -V / h */
    memset(&in, 0, sizeof(in));
    in.type = FE_QUAD4;
    in.x[1][0] = a;
    in.x[2][0] = a; in.x[2][1] = a;
    in.x[3][1] = a;
    in.top[2] = 1;
    in.ref[0] = 1;
    in.nlayer = 1;
    in.layer = &lay;
    in.nelectrode = 1;
    in.drill = FE_DRILL_DEFAULT;
    assert_int_equal(fe_shell_element(c, &in, &out), PZ_OK);
    /* blocked capacitance eps33* A / h = 7.653 nF */
    assert_close(out.cap[0], 7.653e-9, 1e-3, 0);
    /* K u = -kuv V with node 0 fully fixed (removes the rigid modes) */
    memcpy(K, out.K, sizeof(K));
    for (i = 0; i < 18; i++) {
        fr[i] = -out.kuv[0][6 + i] * V;
        for (j = 0; j < 18; j++) Kr[i + 18 * j] = K[(6 + i) + 24 * (6 + j)];
    }
    memcpy(f, fr, sizeof(fr));
    assert_int_equal(LAPACKE_dgesv(LAPACK_COL_MAJOR, 18, 1, Kr, 18, ipiv, fr,
                                   18), 0);
    /* free in-plane strain d31 E_p, E_p = -V/h: +3.420e-5 here (the
     * magnitude of VALIDATION.md's -3.420e-5 for the field along poling) */
    assert_close(fr[0] / a, 171e-12 * V / h, 1e-3, 0);         /* node 1 ux */
    assert_close(fr[6 + 1] / a, 171e-12 * V / h, 1e-3, 0);     /* node 2 uy */
    assert_close(fr[6 + 0] / a, 171e-12 * V / h, 1e-3, 0);     /* node 2 ux */
    for (i = 0; i < 3; i++) {                                  /* no bending */
        assert_close(fr[6 * i + 2], 0, 0, 1e-12 * a);
        assert_close(fr[6 * i + 3], 0, 0, 1e-10);
        assert_close(fr[6 * i + 4], 0, 0, 1e-10);
    }
    /* stress-free capacitance: C + kuv' K^-1 kuv = eps33T A / h */
    kK = 0;
    for (i = 0; i < 18; i++) kK += out.kuv[0][6 + i] * fr[i] / (-V);
    assert_close(out.cap[0] + kK, 1700 * EPS0 * a * a / h, 1e-3, 0);
    assert_close(out.cap[0] + kK, 12.04e-9, 1e-3, 0);
    (void)f;
}

typedef struct beam {
    fe_mesh *m;
    fe_system *S;
    fe_material core, pzt;
    fe_ply ply;
    fe_section_def sec;
    fe_patch_def patch[2];
    fe_channel_def ch[2];
    int chp[2][2];
    fe_support_def clamp;
    fe_model md;
} beam;

/* The three-layer cantilever: L = 100 mm, b = 10 mm, aluminium core 1 mm
 * (E = 70 GPa, nu = 0), PZT-5A layers 0.5 mm on both faces (nu = 0:
 * s12E = 0).  Actuator channel A = {top (outward), bottom (inward)};
 * sensor channel S = {top}, output as given. */
static void beam_build(pz_ctx *c, beam *B, int nx, int sensor_output,
                       double core_E, double core_t, const fe_material *pm,
                       double tp)
{
    double L[2] = {0.1, 0.01};
    memset(B, 0, sizeof(*B));
    assert_int_equal(fe_test_grid(c, nx, 2, 0, plate_x, L, &B->m), PZ_OK);
    assert_int_equal(fe_material_isotropic(c, "core", core_E, 0.0, 2700,
                                           &B->core), PZ_OK);
    B->pzt = *pm;
    B->ply.mat = &B->core;
    B->ply.thickness = core_t;
    B->sec.name = "sections.beam";
    B->sec.group = "shell";
    B->sec.nply = 1;
    B->sec.ply = &B->ply;
    B->sec.top_kind = FE_TOP_DIRECTION;
    B->sec.top_dir[2] = 1;
    B->patch[0].name = "top";
    B->patch[0].group = "shell";
    B->patch[0].mat = &B->pzt;
    B->patch[0].thickness = tp;
    B->patch[0].side = FE_SIDE_TOP;
    B->patch[0].poling = FE_POLING_OUTWARD;
    B->patch[1] = B->patch[0];
    B->patch[1].name = "bottom";
    B->patch[1].side = FE_SIDE_BOTTOM;
    B->patch[1].poling = FE_POLING_INWARD;
    B->chp[0][0] = 0;
    B->chp[0][1] = 1;
    B->chp[1][0] = 0;
    B->ch[0].name = "A";
    B->ch[0].role = FE_ACTUATOR;
    B->ch[0].npatch = 2;
    B->ch[0].patch = B->chp[0];
    B->ch[1].name = "S";
    B->ch[1].role = FE_SENSOR;
    B->ch[1].output = sensor_output;
    B->ch[1].npatch = 1;
    B->ch[1].patch = B->chp[1];
    B->clamp.name = "clamp";
    B->clamp.group = "s0";
    B->clamp.fix = 63;
    B->md.nsection = 1;
    B->md.section = &B->sec;
    B->md.npatch = 2;
    B->md.patch = B->patch;
    B->md.nsupport = 1;
    B->md.support = &B->clamp;
}

/* Assemble with channels first .. first + nch - 1 of B->ch. */
static void beam_assemble(pz_ctx *c, beam *B, int first, int nch)
{
    B->md.nchannel = nch;
    B->md.channel = B->ch + first;
    if (fe_assemble(c, B->m, &B->md, &B->S) != PZ_OK)
        fail_msg("fe_assemble: %s", c->msg);
}

static void beam_free(pz_ctx *c, beam *B)
{
    fe_system_free(c, &B->S);
    fe_mesh_free(c, &B->m);
}

/* tip deflection (mean of the tip nodes) */
static double tip_w(const beam *B, const double *u)
{
    const fe_group *g = fe_mesh_group(B->m, "s1");
    double w = 0;
    int k;
    for (k = 0; k < g->nnode; k++)
        w += fe_system_value(B->S, u, g->node[k], 2) / g->nnode;
    return w;
}

static void test_three_layer_actuator(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    beam B;
    fe_material p;
    double *f, *u;
    int k;
    pzt5a(c, 0.0, &p);
    beam_build(c, &B, 10, FE_OUT_CHARGE, 70e9, 1e-3, &p, 0.5e-3);
    beam_assemble(c, &B, 0, 1);
    assert_int_equal(B.S->nact, 1);
    assert_int_equal(B.S->nsens, 0);
    f = (double *)calloc((size_t)B.S->n, sizeof(double));
    u = (double *)calloc((size_t)B.S->n, sizeof(double));
    assert_true(f && u);
    /* f = Bu * 100 V: top against its poling (outward, V > 0 outer
     * electrode), bottom along it (inward) */
    for (k = 0; k < B.S->Bu->p[1]; k++) f[B.S->Bu->i[k]] = 100 * B.S->Bu->x[k];
    assert_int_equal(fe_static_solve(c, B.S, f, u), PZ_OK);
    print_message("three-layer actuator: tip %.5e m (ref 1.8888e-4)\n",
                  tip_w(&B, u));
    assert_close(fabs(tip_w(&B, u)), 1.8888e-4, 0.01, 0);
    free(f);
    free(u);
    beam_free(c, &B);
}

static void test_sensor_charge(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    beam B;
    fe_material p;
    double *f, *u, q = 0, F[3] = {0, 0, 0.5};
    const fe_group *g;
    pzt5a(c, 0.0, &p);
    beam_build(c, &B, 20, FE_OUT_CHARGE, 70e9, 1e-3, &p, 0.5e-3);
    beam_assemble(c, &B, 1, 1);
    assert_int_equal(B.S->nsens, 1);
    f = (double *)calloc((size_t)B.S->n, sizeof(double));
    u = (double *)calloc((size_t)B.S->n, sizeof(double));
    assert_true(f && u);
    g = fe_mesh_group(B.m, "c10");           /* tip corners: 1 N in total */
    assert_int_equal(fe_load_point(c, B.S, g->node[0], F, f), PZ_OK);
    g = fe_mesh_group(B.m, "c11");
    assert_int_equal(fe_load_point(c, B.S, g->node[0], F, f), PZ_OK);
    assert_int_equal(fe_static_solve(c, B.S, f, u), PZ_OK);
    pz_sparse_gaxpy(B.S->Cy, u, &q);          /* Q = Cy u */
    print_message("short-circuit sensor charge: %.5e C (ref 9.444e-7)\n", q);
    assert_close(fabs(q), 9.444e-7, 0.01, 0);
    free(f);
    free(u);
    beam_free(c, &B);
}

/* PVDF series bimorph: w(x) = 3 d31 V x^2 / (2 t^2), t = 1 mm, V = 1. */
static void test_pvdf_bimorph(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    beam B;
    fe_material pvdf;
    double *f, *u, L[2] = {0.1, 0.005};
    const double d31 = 2.3e-11, t = 1e-3;
    const fe_group *g;
    int k;
    /* PVDF: E = 2 GPa, nu = 0 (s11E = 1/E, s12E = 0), eps33T = 12 eps0 */
    assert_int_equal(fe_material_piezo(c, "pvdf", 1.0 / 2e9, 0.0, d31,
                                       12 * EPS0, 1780, &pvdf), PZ_OK);
    /* a negligible core carries the two PVDF layers */
    beam_build(c, &B, 10, FE_OUT_CHARGE, 1e3, 1e-9, &pvdf, 0.5e-3);
    fe_mesh_free(c, &B.m);
    assert_int_equal(fe_test_grid(c, 10, 1, 0, plate_x, L, &B.m), PZ_OK);
    B.patch[1].poling = FE_POLING_OUTWARD;   /* opposite poling directions */
    beam_assemble(c, &B, 0, 0);
    f = (double *)calloc((size_t)B.S->n, sizeof(double));
    u = (double *)calloc((size_t)B.S->n, sizeof(double));
    assert_true(f && u);
    /* 1 V across the outer electrodes, the middle one floating at 0.5 V:
     * outer minus inner is +0.5 V (top) and -0.5 V (bottom) */
    assert_int_equal(fe_load_patch_voltage(c, B.S, 0, 0.5, f), PZ_OK);
    assert_int_equal(fe_load_patch_voltage(c, B.S, 1, -0.5, f), PZ_OK);
    assert_int_equal(fe_static_solve(c, B.S, f, u), PZ_OK);
    g = fe_mesh_group(B.m, "t0");            /* the edge y = 0 */
    for (k = 0; k < g->nnode; k++) {
        int nd = g->node[k];
        double x = B.m->xyz[3 * nd], w = fe_system_value(B.S, u, nd, 2);
        double ref = 3 * d31 * 1.0 * x * x / (2 * t * t);
        if (x < 0.019) continue;
        if (fabs(x - 0.1) < 1e-9)
            print_message("PVDF bimorph: tip %.5e m (ref %.4e)\n", w, ref);
        assert_close(fabs(w), ref, 0.01, 0);
    }
    free(f);
    free(u);
    beam_free(c, &B);
}

/* Open-circuit voltage sensor: compare with the full coupled system. */
static void test_voltage_sensor_condensation(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    beam Bq, Bv;
    fe_material p;
    pz_mat *K = NULL;
    double *f, *u, *kk, V = 0, Vref, C, *A, *rhs;
    double F[3] = {0, 0, 1};
    int n, i, j, *ipiv;
    int64_t q;
    pzt5a(c, -5.74e-12, &p);
    beam_build(c, &Bq, 6, FE_OUT_CHARGE, 70e9, 1e-3, &p, 0.5e-3);
    beam_build(c, &Bv, 6, FE_OUT_VOLTAGE, 70e9, 1e-3, &p, 0.5e-3);
    Bq.ch[0].npatch = 0;     /* only the sensor channel */
    Bv.ch[0].npatch = 0;
    Bq.md.nchannel = 1; Bq.md.channel = &Bq.ch[1];
    Bv.md.nchannel = 1; Bv.md.channel = &Bv.ch[1];
    assert_int_equal(fe_assemble(c, Bq.m, &Bq.md, &Bq.S), PZ_OK);
    assert_int_equal(fe_assemble(c, Bv.m, &Bv.md, &Bv.S), PZ_OK);
    n = Bv.S->n;
    f = (double *)calloc((size_t)n, sizeof(double));
    u = (double *)calloc((size_t)n, sizeof(double));
    kk = (double *)calloc((size_t)n, sizeof(double));
    A = (double *)calloc((size_t)(n + 1) * (n + 1), sizeof(double));
    rhs = (double *)calloc((size_t)n + 1, sizeof(double));
    ipiv = (int *)calloc((size_t)n + 1, sizeof(int));
    assert_true(f && u && kk && A && rhs && ipiv);
    assert_int_equal(fe_load_point(c, Bv.S, fe_mesh_group(Bv.m, "c10")->node[0],
                                   F, f), PZ_OK);
    assert_int_equal(fe_static_solve(c, Bv.S, f, u), PZ_OK);
    pz_sparse_gaxpy(Bv.S->Cy, u, &V);
    /* full system from the short-circuit model's K and the patch's k */
    assert_int_equal(pz_sparse_to_dense(c, Bq.S->K, &K), PZ_OK);
    for (q = Bq.S->Kuv->p[0]; q < Bq.S->Kuv->p[1]; q++)
        kk[Bq.S->Kuv->i[q]] = Bq.S->Kuv->x[q];
    C = Bq.S->cap[0];
    for (j = 0; j < n; j++) {
        for (i = 0; i < n; i++) A[i + (n + 1) * j] = PZ_AT(K, i, j);
        A[n + (n + 1) * j] = kk[j];
        A[j + (n + 1) * n] = kk[j];
        rhs[j] = f[j];
    }
    A[n + (n + 1) * n] = -C;
    assert_int_equal(LAPACKE_dgesv(LAPACK_COL_MAJOR, n + 1, 1, A, n + 1, ipiv,
                                   rhs, n + 1), 0);
    Vref = rhs[n];
    print_message("open-circuit sensor: V = %.6e V, coupled system %.6e V\n",
                  V, Vref);
    assert_close(V, Vref, 1e-8, 0);
    pz_mat_free(c, &K);
    free(f); free(u); free(kk); free(A); free(rhs); free(ipiv);
    beam_free(c, &Bq);
    beam_free(c, &Bv);
}

static void test_patch_errors(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    beam B;
    fe_material p;
    fe_system *S = NULL;
    int one[1] = {0};
    pzt5a(c, 0.0, &p);
    beam_build(c, &B, 4, FE_OUT_CHARGE, 70e9, 1e-3, &p, 0.5e-3);
    /* two patches on the same face */
    B.patch[1].side = FE_SIDE_TOP;
    assert_status_msg(c, fe_assemble(c, B.m, &B.md, &S), PZ_ERR_INPUT,
                      "patches top and bottom overlap on the top face");
    assert_null(S);
    pz_ctx_clear(c);
    B.patch[1].side = FE_SIDE_BOTTOM;
    /* a patch wired to two channels */
    B.ch[1].patch = one;
    B.md.nchannel = 2;
    B.md.channel = B.ch;
    assert_status_msg(c, fe_assemble(c, B.m, &B.md, &S), PZ_ERR_INPUT,
                      "channels.S|patch top|already wired to channel A");
    pz_ctx_clear(c);
    B.md.nchannel = 0;
    /* a group the mesh lacks; an empty channel */
    B.patch[0].group = "nope";
    assert_status_msg(c, fe_assemble(c, B.m, &B.md, &S), PZ_ERR_INPUT,
                      "top|group 'nope'|not a physical group");
    pz_ctx_clear(c);
    B.patch[0].group = "s1";      /* lines: no surface elements */
    assert_status_msg(c, fe_assemble(c, B.m, &B.md, &S), PZ_ERR_INPUT,
                      "top|empty patch");
    pz_ctx_clear(c);
    B.patch[0].group = "shell";
    B.patch[0].thickness = 0;
    assert_status_msg(c, fe_assemble(c, B.m, &B.md, &S), PZ_ERR_INPUT,
                      "top|thickness");
    pz_ctx_clear(c);
    B.patch[0].thickness = 1e-3;
    B.ch[0].npatch = 0;
    B.md.nchannel = 1;
    assert_status_msg(c, fe_assemble(c, B.m, &B.md, &S), PZ_ERR_INPUT,
                      "channels.A|no patches");
    pz_ctx_clear(c);
    B.md.nchannel = 0;
    /* degenerate elements are named with their tag: move node (1, 1) of
     * the grid onto node (0, 0), then across it (a bow-tie) */
    {
        double *x = B.m->xyz + 3 * fe_test_node(2, 1, 1);
        double keep[3];
        memcpy(keep, x, sizeof(keep));
        x[0] = x[1] = 0;
        assert_status_msg(c, fe_assemble(c, B.m, &B.md, &S), PZ_ERR_INPUT,
                          "element 1 (sections.beam)|zero-area");
        pz_ctx_clear(c);
        x[0] = -0.05;
        x[1] = 0.012;
        assert_status_msg(c, fe_assemble(c, B.m, &B.md, &S), PZ_ERR_INPUT,
                          "element 1 (sections.beam)|inverted");
        pz_ctx_clear(c);
        memcpy(x, keep, sizeof(keep));
        x[2] = 0.02;                     /* lifted: a warped element */
        assert_status_msg(c, fe_assemble(c, B.m, &B.md, &S), PZ_ERR_INPUT,
                          "element 1 (sections.beam)|badly warped");
        pz_ctx_clear(c);
        memcpy(x, keep, sizeof(keep));
    }
    beam_free(c, &B);
}

/* Orientation from the case, not the node order: reversing the node order
 * of every other element of a laminated, patched beam changes neither K,
 * M nor Bu (issue 3, "Orientation"). */
static void test_node_order_irrelevant(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    beam A, B;
    fe_material p;
    int e, k;
    pzt5a(c, -5.74e-12, &p);
    beam_build(c, &A, 6, FE_OUT_VOLTAGE, 70e9, 1e-3, &p, 0.5e-3);
    beam_build(c, &B, 6, FE_OUT_VOLTAGE, 70e9, 1e-3, &p, 0.5e-3);
    A.chp[0][0] = B.chp[0][0] = 1;   /* actuator: the bottom patch only */
    A.ch[0].npatch = B.ch[0].npatch = 1;
    for (e = 0; e < B.m->nelem; e += 2) {      /* flip every other quad */
        int *q = B.m->enode + B.m->eptr[e];
        int t;
        if (B.m->etype[e] != FE_QUAD4) continue;
        t = q[1]; q[1] = q[3]; q[3] = t;
    }
    beam_assemble(c, &A, 0, 2);
    beam_assemble(c, &B, 0, 2);
    assert_int_equal(A.S->K->p[A.S->n], B.S->K->p[B.S->n]);
    for (k = 0; k < A.S->K->p[A.S->n]; k++) {
        assert_int_equal(A.S->K->i[k], B.S->K->i[k]);
        assert_close(B.S->K->x[k], A.S->K->x[k], 1e-9, 1e-6);
    }
    assert_int_equal(A.S->M->p[A.S->n], B.S->M->p[B.S->n]);
    for (k = 0; k < A.S->M->p[A.S->n]; k++)
        assert_close(B.S->M->x[k], A.S->M->x[k], 1e-9, 1e-15);
    for (k = 0; k < A.S->Bu->p[1]; k++)
        assert_close(B.S->Bu->x[k], A.S->Bu->x[k], 1e-9, 1e-12);
    for (k = 0; k < A.S->Cy->p[A.S->n]; k++)
        assert_close(B.S->Cy->x[k], A.S->Cy->x[k], 1e-9, 1e-6);
    beam_free(c, &A);
    beam_free(c, &B);
}

/* Allocation failures in the assembly and the static solve (CHOLMOD
 * routed through the context): every failing run returns an error and
 * leaks nothing. */
typedef struct alloc_data {
    beam *B;
} alloc_data;

static int assemble_and_solve(pz_ctx *c, void *data)
{
    beam *B = ((alloc_data *)data)->B;
    fe_system *S = NULL;
    double *f = NULL, *u = NULL;
    int st = fe_assemble(c, B->m, &B->md, &S);
    if (st) return st;
    f = (double *)pz_calloc(c, (size_t)S->n, sizeof(double));
    u = (double *)pz_calloc(c, (size_t)S->n, sizeof(double));
    if (f == NULL || u == NULL) st = PZ_ERR_NOMEM;
    if (!st) st = fe_load_patch_voltage(c, S, 0, 10.0, f);
    if (!st) st = fe_static_solve(c, S, f, u);
    pz_free(c, f);
    pz_free(c, u);
    fe_system_free(c, &S);
    return st;
}

static void test_alloc_failures(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    beam B;
    fe_material p;
    alloc_data d;
    pzt5a(c, 0.0, &p);
    beam_build(c, &B, 3, FE_OUT_VOLTAGE, 70e9, 1e-3, &p, 0.5e-3);
    B.md.nchannel = 1;
    B.md.channel = &B.ch[1];            /* the voltage sensor */
    B.md.rayleigh = 1;
    B.md.alpha = 1.0;
    B.md.beta = 1e-5;
    d.B = &B;
    assert_true(pz_test_alloc_loop(assemble_and_solve, &d) > 20);
    pz_suitesparse_install(c);
    beam_free(c, &B);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_free_actuation_and_capacitance,
                                        pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_three_layer_actuator,
                                        pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_sensor_charge, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_pvdf_bimorph, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_voltage_sensor_condensation,
                                        pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_patch_errors, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_node_order_irrelevant,
                                        pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_alloc_failures,
                                        pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
