/* fe_verif.c: the published verification cases of VALIDATION.md, built on
 * structured meshes (fe_testmesh.c) and solved with fe_assemble and
 * fe_static_solve or a dense generalized eigen-solve (LAPACKE_dsygvd).
 *
 * Sources:
 *   Scordelis-Lo roof, pinched cylinder: MacNeal & Harder, "A proposed
 *   standard set of problems to test finite element accuracy", Finite
 *   Elem. Anal. Des. 1 (1985) 3-20; pinched cylinder reference 164.24 P /
 *   (E t) (Lindberg, Olson & Cowper 1969).
 *   FV12: NAFEMS, "The standard NAFEMS benchmarks", test FV12 (free thin
 *   square plate).
 *   Clamped cylinder: VALIDATION.md (ADINA reference, thin-shell theory
 *   1701-1704 Hz).
 */
#include "fe_verif.h"

#include <lapacke.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/dense.h"
#include "core/mm.h"
#include "fe/model.h"
#include "fe_testmesh.h"

static const double PI = 3.14159265358979323846;

/* NAFEMS FV12 reference frequencies [Hz], modes 7-12. */
const double fe_ref_fv12[6] = {1.622, 2.360, 2.922, 4.233, 4.233, 7.416};

enum { UX = 1, UY = 2, UZ = 4, RX = 8, RY = 16, RZ = 32 };

typedef struct cyl {
    double R, L, a0, a1;  /* radius, length, angle range [rad] */
    int axis;             /* 0: axis x (x = L s); 1: axis y */
} cyl;

static void cyl_x(double s, double t, const void *data, double x[3])
{
    const cyl *g = (const cyl *)data;
    double a = g->a0 + (g->a1 - g->a0) * t;
    if (g->axis == 0) {        /* Scordelis-Lo: y = R sin a, z = R cos a */
        x[0] = g->L * s;
        x[1] = g->R * sin(a);
        x[2] = g->R * cos(a);
    } else {                   /* x = R cos a, z = R sin a */
        x[0] = g->R * cos(a);
        x[1] = g->L * s;
        x[2] = g->R * sin(a);
    }
}

static void plate_x(double s, double t, const void *data, double x[3])
{
    const double *L = (const double *)data;
    x[0] = L[0] * s;
    x[1] = L[1] * t;
    x[2] = 0;
}

static void sec_axis(fe_section_def *s, const fe_ply *ply, int axis)
{
    memset(s, 0, sizeof(*s));
    s->name = "sections.shell";
    s->group = "shell";
    s->nply = 1;
    s->ply = ply;
    s->top_kind = FE_TOP_AWAY_FROM_AXIS;
    s->top_dir[axis] = 1;
}

int fe_verif_scordelis(pz_ctx *c, int n, int tri, double drill, double *w)
{
    cyl g = {25.0, 25.0, 0.0, 40.0 * PI / 180.0, 0};
    fe_mesh *m = NULL;
    fe_system *S = NULL;
    fe_material mat;
    fe_ply ply;
    fe_section_def sec;
    fe_support_def sup[4];
    fe_model md;
    double *f = NULL, *u = NULL, down[3] = {0, 0, -1};
    int st;
    st = fe_test_grid(c, n, n, tri, cyl_x, &g, &m);
    if (!st) st = fe_material_isotropic(c, "roof", 4.32e8, 0.0, 1.0, &mat);
    if (st) goto done;
    ply.mat = &mat;
    ply.thickness = 0.25;
    ply.angle = 0;
    sec_axis(&sec, &ply, 0);
    memset(sup, 0, sizeof(sup));
    sup[0].name = "diaphragm"; sup[0].group = "s0"; sup[0].fix = UY | UZ;
    sup[1].name = "sym_x"; sup[1].group = "s1"; sup[1].fix = UX | RY | RZ;
    sup[2].name = "sym_crown"; sup[2].group = "t0"; sup[2].fix = UY | RX | RZ;
    memset(&md, 0, sizeof(md));
    md.drill = drill;
    md.nsection = 1;
    md.section = &sec;
    md.nsupport = 3;
    md.support = sup;
    st = fe_assemble(c, m, &md, &S);
    if (st) goto done;
    f = (double *)calloc((size_t)S->n, sizeof(double));
    u = (double *)calloc((size_t)S->n, sizeof(double));
    if (!f || !u) { st = PZ_ERR_NOMEM; goto done; }
    st = fe_load_area(c, m, &md, S, "shell", 90.0, down, f);
    if (!st) st = fe_static_solve(c, S, f, u);
    if (!st)
        *w = -fe_system_value(S, u, fe_mesh_group(m, "c11")->node[0], 2);
done:
    free(f);
    free(u);
    fe_system_free(c, &S);
    fe_mesh_free(c, &m);
    return st;
}

int fe_verif_pinched(pz_ctx *c, int n, double *w)
{
    cyl g = {300.0, 300.0, 0.0, PI / 2, 1};
    fe_mesh *m = NULL;
    fe_system *S = NULL;
    fe_material mat;
    fe_ply ply;
    fe_section_def sec;
    fe_support_def sup[4];
    fe_model md;
    double *f = NULL, *u = NULL, F[3] = {0, 0, -0.25};
    int st, node;
    st = fe_test_grid(c, n, n, 0, cyl_x, &g, &m);
    if (!st) st = fe_material_isotropic(c, "cyl", 3e6, 0.3, 1.0, &mat);
    if (st) goto done;
    ply.mat = &mat;
    ply.thickness = 3.0;
    ply.angle = 0;
    sec_axis(&sec, &ply, 1);
    memset(sup, 0, sizeof(sup));
    sup[0].name = "diaphragm"; sup[0].group = "s0"; sup[0].fix = UX | UZ;
    sup[1].name = "sym_mid"; sup[1].group = "s1"; sup[1].fix = UY | RX | RZ;
    sup[2].name = "sym_z"; sup[2].group = "t0"; sup[2].fix = UZ | RX | RY;
    sup[3].name = "sym_x"; sup[3].group = "t1"; sup[3].fix = UX | RY | RZ;
    memset(&md, 0, sizeof(md));
    md.nsection = 1;
    md.section = &sec;
    md.nsupport = 4;
    md.support = sup;
    st = fe_assemble(c, m, &md, &S);
    if (st) goto done;
    f = (double *)calloc((size_t)S->n, sizeof(double));
    u = (double *)calloc((size_t)S->n, sizeof(double));
    if (!f || !u) { st = PZ_ERR_NOMEM; goto done; }
    node = fe_mesh_group(m, "c11")->node[0];     /* y = L/2, top */
    st = fe_load_point(c, S, node, F, f);
    if (!st) st = fe_static_solve(c, S, f, u);
    if (!st) *w = -fe_system_value(S, u, node, 2);
done:
    free(f);
    free(u);
    fe_system_free(c, &S);
    fe_mesh_free(c, &m);
    return st;
}

/* Generalized eigenvalues of (K, M) ascending into lam (n of them). */
static int dense_eigs(pz_ctx *c, const fe_system *S, double *lam)
{
    pz_mat *K = NULL, *M = NULL;
    int st = pz_sparse_to_dense(c, S->K, &K), info;
    if (!st) st = pz_sparse_to_dense(c, S->M, &M);
    if (!st) {
        info = LAPACKE_dsygvd(LAPACK_COL_MAJOR, 1, 'N', 'L', S->n, K->x,
                              S->n, M->x, S->n, lam);
        if (info != 0)
            st = PZ_ERROR(c, PZ_ERR_NUMERIC, "dsygvd info %d", info);
    }
    pz_mat_free(c, &K);
    pz_mat_free(c, &M);
    return st;
}

int fe_verif_fv12(pz_ctx *c, int n, int nf, double *f)
{
    double L[2] = {10.0, 10.0}, *lam = NULL;
    fe_mesh *m = NULL;
    fe_system *S = NULL;
    fe_material mat;
    fe_ply ply;
    fe_section_def sec;
    fe_model md;
    int st, k;
    st = fe_test_grid(c, n, n, 0, plate_x, L, &m);
    if (!st) st = fe_material_isotropic(c, "steel", 200e9, 0.3, 8000, &mat);
    if (st) goto done;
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
    st = fe_assemble(c, m, &md, &S);
    if (st) goto done;
    lam = (double *)malloc((size_t)S->n * sizeof(double));
    if (lam == NULL) { st = PZ_ERR_NOMEM; goto done; }
    st = dense_eigs(c, S, lam);
    if (st) goto done;
    for (k = 0; k < 6; k++)                  /* the rigid-body modes */
        if (fabs(lam[k]) > 1e-6 * lam[6]) {
            st = PZ_ERROR(c, PZ_ERR_NUMERIC, "FV12: mode %d not rigid "
                          "(%g vs %g)", k + 1, lam[k], lam[6]);
            goto done;
        }
    for (k = 0; k < nf; k++) f[k] = sqrt(lam[6 + k]) / (2 * PI);
done:
    free(lam);
    fe_system_free(c, &S);
    fe_mesh_free(c, &m);
    return st;
}

int fe_verif_clamped_cyl(pz_ctx *c, int nt, int nl, double drill,
                         double *f)
{
    cyl g = {0.1, 0.2, 0.0, PI / 2, 1};
    double *lam = NULL;
    fe_mesh *m = NULL;
    fe_system *S = NULL;
    fe_material mat;
    fe_ply ply;
    fe_section_def sec;
    fe_support_def sup[4];
    fe_model md;
    int st;
    st = fe_test_grid(c, nl, nt, 0, cyl_x, &g, &m);
    if (!st) st = fe_material_isotropic(c, "steel", 200e9, 0.3, 7800, &mat);
    if (st) goto done;
    ply.mat = &mat;
    ply.thickness = 0.01;
    ply.angle = 0;
    sec_axis(&sec, &ply, 1);
    memset(sup, 0, sizeof(sup));
    sup[0].name = "clamp"; sup[0].group = "s0"; sup[0].fix = 63;
    sup[1].name = "sym_mid"; sup[1].group = "s1"; sup[1].fix = UY | RX | RZ;
    sup[2].name = "sym_z"; sup[2].group = "t0"; sup[2].fix = UZ | RX | RY;
    sup[3].name = "sym_x"; sup[3].group = "t1"; sup[3].fix = UX | RY | RZ;
    memset(&md, 0, sizeof(md));
    md.drill = drill;
    md.nsection = 1;
    md.section = &sec;
    md.nsupport = 4;
    md.support = sup;
    st = fe_assemble(c, m, &md, &S);
    if (st) goto done;
    lam = (double *)malloc((size_t)S->n * sizeof(double));
    if (lam == NULL) { st = PZ_ERR_NOMEM; goto done; }
    st = dense_eigs(c, S, lam);
    if (!st) *f = sqrt(lam[0]) / (2 * PI);
done:
    free(lam);
    fe_system_free(c, &S);
    fe_mesh_free(c, &m);
    return st;
}

/* Torsion of the clamped-clamped cylinder: the one-eighth model with
 * antisymmetric planes (in-plane displacements and the rotation about the
 * normal fixed), so that a uniform tangential displacement is admitted; the
 * torsion mode is the first whose translations are > 90% tangential. */
int fe_verif_cyl_torsion(pz_ctx *c, int nt, int nl, double *f)
{
    cyl g = {0.1, 0.2, 0.0, PI / 2, 1};
    double *lam = NULL;
    fe_mesh *m = NULL;
    fe_system *S = NULL;
    pz_mat *K = NULL, *M = NULL;
    fe_material mat;
    fe_ply ply;
    fe_section_def sec;
    fe_support_def sup[4];
    fe_model md;
    int st, k, info;
    *f = 0;
    st = fe_test_grid(c, nl, nt, 0, cyl_x, &g, &m);
    if (!st) st = fe_material_isotropic(c, "steel", 200e9, 0.3, 7800, &mat);
    if (st) goto done;
    ply.mat = &mat;
    ply.thickness = 0.01;
    ply.angle = 0;
    sec_axis(&sec, &ply, 1);
    memset(sup, 0, sizeof(sup));
    sup[0].name = "clamp"; sup[0].group = "s0"; sup[0].fix = 63;
    sup[1].name = "sym_mid"; sup[1].group = "s1"; sup[1].fix = UY | RX | RZ;
    sup[2].name = "anti_z"; sup[2].group = "t0"; sup[2].fix = UX | UY | RZ;
    sup[3].name = "anti_x"; sup[3].group = "t1"; sup[3].fix = UY | UZ | RX;
    memset(&md, 0, sizeof(md));
    md.nsection = 1;
    md.section = &sec;
    md.nsupport = 4;
    md.support = sup;
    st = fe_assemble(c, m, &md, &S);
    if (!st) st = pz_sparse_to_dense(c, S->K, &K);
    if (!st) st = pz_sparse_to_dense(c, S->M, &M);
    if (st) goto done;
    lam = (double *)malloc((size_t)S->n * sizeof(double));
    if (lam == NULL) { st = PZ_ERR_NOMEM; goto done; }
    info = LAPACKE_dsygvd(LAPACK_COL_MAJOR, 1, 'V', 'L', S->n, K->x, S->n,
                          M->x, S->n, lam);
    if (info != 0) {
        st = PZ_ERROR(c, PZ_ERR_NUMERIC, "dsygvd info %d", info);
        goto done;
    }
    for (k = 0; k < S->n && k < 40; k++) {
        double tang = 0, tot = 0;
        int nd;
        for (nd = 0; nd < m->nnode; nd++) {
            const double *x = m->xyz + 3 * nd;
            double a = atan2(x[2], x[0]), et[3] = {-sin(a), 0, cos(a)}, u[3],
                   ut = 0;
            int q;
            for (q = 0; q < 3; q++) {
                int d = S->node_dof[6 * nd + q];
                u[q] = d >= 0 ? PZ_AT(K, d, k) : 0;
                ut += u[q] * et[q];
                tot += u[q] * u[q];
            }
            tang += ut * ut;
        }
        if (tot > 0 && tang / tot > 0.9) {
            *f = sqrt(lam[k]) / (2 * PI);
            break;
        }
    }
    if (*f == 0) st = PZ_ERROR(c, PZ_ERR_NUMERIC, "no torsion mode found");
done:
    free(lam);
    pz_mat_free(c, &K);
    pz_mat_free(c, &M);
    fe_system_free(c, &S);
    fe_mesh_free(c, &m);
    return st;
}
