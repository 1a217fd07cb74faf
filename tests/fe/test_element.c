/* test_element.c: invariants of the shell kernel (fe/src/shell.c).
 *
 * Oracles (no reference values needed, VALIDATION.md "Element invariants"):
 *   - K and M symmetric, M positive definite;
 *   - a free element, and a free curved (warped) patch, have exactly six
 *     zero stiffness eigenvalues: rigid-body modes give zero strain energy
 *     and there is no spurious zero-energy mode (MFEM/deal.II style
 *     physics invariants), for drilling penalties 1e-4 .. 1;
 *   - membrane and bending patch tests on the distorted MacNeal-Harder
 *     patch (MacNeal & Harder 1985, fig. 2: 0.24 x 0.12 rectangle with four
 *     interior nodes): the interior nodes reproduce the exact linear
 *     (membrane) or quadratic Kirchhoff (bending, zero shear) field;
 *   - transverse-shear patch test: a constant shear state (with the body
 *     couple that balances it) on the distorted patch for MITC3, on a
 *     skewed parallelogram patch for MITC4, and MITC4's exact constant
 *     shear energy and transverse force equation on the distorted patch
 *     (see test_shear_patch for the sources and for what MITC4 does not
 *     pass on general quadrilaterals);
 *   - reversing an element's node order changes nothing;
 *   - material and section checks refuse nu >= 0.5, E <= 0, ...
 */
#include "pz_test.h"

#include <lapacke.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fe/mesh.h"
#include "fe/shell.h"

static fe_material steel;
static fe_layer one_layer;

static void setup_steel(double t)
{
    pz_ctx c;
    pz_ctx_init(&c);
    assert_int_equal(fe_material_isotropic(&c, "steel", 2.0e11, 0.3, 7800,
                                           &steel), PZ_OK);
    memset(&one_layer, 0, sizeof(one_layer));
    one_layer.mat = &steel;
    one_layer.zb = -t / 2;
    one_layer.zt = t / 2;
    one_layer.electrode = -1;
}

static void elem_in(fe_shell_in *in, int type, const double (*x)[3])
{
    int i;
    memset(in, 0, sizeof(*in));
    in->type = type;
    for (i = 0; i < (type == FE_QUAD4 ? 4 : 3); i++)
        memcpy(in->x[i], x[i], 3 * sizeof(double));
    in->top[2] = 1;
    in->ref[0] = 1;
    in->nlayer = 1;
    in->layer = &one_layer;
    in->drill = 1e-3;
}

/* Eigenvalues of symmetric n x n A (copied) ascending into w. */
static void sym_eig(int n, const double *A, double *w)
{
    double *B = (double *)malloc((size_t)n * (size_t)n * sizeof(double));
    assert_non_null(B);
    memcpy(B, A, (size_t)n * (size_t)n * sizeof(double));
    assert_int_equal(LAPACKE_dsyev(LAPACK_COL_MAJOR, 'N', 'L', n, B, n, w),
                     0);
    free(B);
}

static double asym(int n, const double *A)
{
    double mx = 0, d = 0;
    int i, j;
    for (i = 0; i < n * n; i++) mx = fmax(mx, fabs(A[i]));
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++)
            d = fmax(d, fabs(A[i + n * j] - A[j + n * i]));
    return d / mx;
}

/* Count eigenvalues below tol * max of K; also check the gap. */
static int zero_modes(int n, const double *K, double *gap)
{
    double *w = (double *)malloc((size_t)n * sizeof(double));
    int k, nz = 0;
    assert_non_null(w);
    sym_eig(n, K, w);
    for (k = 0; k < n; k++)
        if (fabs(w[k]) < 1e-9 * w[n - 1]) nz++;
    *gap = nz < n ? w[nz] / w[n - 1] : 0;
    free(w);
    return nz;
}

static const double quad_x[4][3] = {
    {0.0, 0.0, 0.0}, {1.1, 0.1, 0.02}, {1.3, 0.9, 0.0}, {-0.1, 1.2, 0.02}};
static const double tri_x[3][3] = {
    {0.0, 0.0, 0.0}, {1.0, 0.2, 0.1}, {0.3, 0.9, -0.05}};

static void check_free_element(pz_ctx *c, int type, const double (*x)[3],
                               double drill, double t)
{
    fe_shell_in in;
    fe_shell_out out;
    double gap, w[24];
    int nd;
    setup_steel(t);
    elem_in(&in, type, x);
    in.drill = drill;
    assert_int_equal(fe_shell_element(c, &in, &out), PZ_OK);
    nd = out.ndof;
    assert_true(asym(nd, out.K) < 1e-13);
    assert_true(asym(nd, out.M) < 1e-13);
    assert_int_equal(zero_modes(nd, out.K, &gap), 6);
    assert_true(gap > 1e-12);
    sym_eig(nd, out.M, w);
    assert_true(w[0] > 0);                    /* M positive definite */
}

static void test_free_quad(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    double drill[] = {1e-4, 1e-3, 1e-2, 1.0};
    int k;
    for (k = 0; k < 4; k++) {
        check_free_element(c, FE_QUAD4, quad_x, drill[k], 0.01);
        check_free_element(c, FE_TRI3, tri_x, drill[k], 0.01);
    }
    check_free_element(c, FE_QUAD4, quad_x, 1e-3, 0.1);
}

/* A free patch of n x n quads on a sphere of radius Rs (every quad warped),
 * assembled densely; triangles when tri. */
static void check_curved_patch(pz_ctx *c, int tri, double drill)
{
    enum { NE = 3, NN = (NE + 1) * (NE + 1) };
    double X[NN][3], *K, *M, gap, *w;
    const double Rs = 2.0, span = 1.2;
    int i, j, e, nd = 6 * NN, zero;
    setup_steel(0.02);
    K = (double *)calloc((size_t)nd * nd, sizeof(double));
    M = (double *)calloc((size_t)nd * nd, sizeof(double));
    w = (double *)malloc((size_t)nd * sizeof(double));
    assert_true(K && M && w);
    for (i = 0; i <= NE; i++)
        for (j = 0; j <= NE; j++) {
            double a = span * ((double)i / NE - 0.5) / Rs;
            double b = span * ((double)j / NE - 0.5) / Rs + 0.05 * a;
            double *p = X[i * (NE + 1) + j];
            p[0] = Rs * sin(a) * cos(b);
            p[1] = Rs * sin(b);
            p[2] = Rs * cos(a) * cos(b);
        }
    for (i = 0; i < NE; i++)
        for (j = 0; j < NE; j++)
            for (e = 0; e < (tri ? 2 : 1); e++) {
                int q[4] = {i * (NE + 1) + j, (i + 1) * (NE + 1) + j,
                            (i + 1) * (NE + 1) + j + 1, i * (NE + 1) + j + 1};
                int nodes[4], nv = tri ? 3 : 4, a, b, r, s;
                double xe[4][3];
                fe_shell_in in;
                fe_shell_out out;
                if (!tri) memcpy(nodes, q, sizeof(q));
                else if (e == 0) { nodes[0] = q[0]; nodes[1] = q[1]; nodes[2] = q[2]; }
                else { nodes[0] = q[0]; nodes[1] = q[2]; nodes[2] = q[3]; }
                for (a = 0; a < nv; a++) memcpy(xe[a], X[nodes[a]], sizeof(xe[a]));
                elem_in(&in, tri ? FE_TRI3 : FE_QUAD4, (const double (*)[3])xe);
                in.drill = drill;
                assert_int_equal(fe_shell_element(c, &in, &out), PZ_OK);
                if (!tri) assert_true(out.warp > 1e-4);  /* really warped */
                for (a = 0; a < nv; a++)
                    for (b = 0; b < nv; b++)
                        for (r = 0; r < 6; r++)
                            for (s = 0; s < 6; s++) {
                                size_t gi = (size_t)(6 * nodes[a] + r);
                                size_t gj = (size_t)(6 * nodes[b] + s);
                                size_t li = (size_t)(6 * a + r);
                                size_t lj = (size_t)(6 * b + s);
                                K[gi + nd * gj] += out.K[li + (size_t)out.ndof * lj];
                                M[gi + nd * gj] += out.M[li + (size_t)out.ndof * lj];
                            }
            }
    zero = zero_modes(nd, K, &gap);
    assert_int_equal(zero, 6);
    assert_true(gap > 1e-12);
    sym_eig(nd, M, w);
    assert_true(w[0] > 0);
    free(K);
    free(M);
    free(w);
}

static void test_free_curved_patch(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    check_curved_patch(c, 0, 1e-3);
    check_curved_patch(c, 1, 1e-3);
    check_curved_patch(c, 0, 1e-1);
}

/* Node-order reversal: same matrices after renumbering. */
static void test_reversal(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    int type, k;
    for (type = 0; type < 2; type++) {
        int nv = type ? 3 : 4, perm[4], i, j, r, s;
        fe_shell_in a, b;
        fe_shell_out oa, ob;
        double xr[4][3];
        const double (*x)[3] = type ? tri_x : quad_x;
        setup_steel(0.01);
        for (i = 0; i < nv; i++) perm[i] = (nv - i) % nv;  /* 0, n-1, ... */
        for (i = 0; i < nv; i++) memcpy(xr[i], x[perm[i]], sizeof(xr[i]));
        elem_in(&a, type ? FE_TRI3 : FE_QUAD4, x);
        elem_in(&b, type ? FE_TRI3 : FE_QUAD4, (const double (*)[3])xr);
        assert_int_equal(fe_shell_element(c, &a, &oa), PZ_OK);
        assert_int_equal(fe_shell_element(c, &b, &ob), PZ_OK);
        for (k = 0; k < 3; k++) assert_close(oa.normal[k], ob.normal[k], 0, 1e-15);
        for (i = 0; i < nv; i++)
            for (j = 0; j < nv; j++)
                for (r = 0; r < 6; r++)
                    for (s = 0; s < 6; s++) {
                        size_t ia = (size_t)(6 * perm[i] + r), ja = (size_t)(6 * perm[j] + s);
                        size_t ib = (size_t)(6 * i + r), jb = (size_t)(6 * j + s);
                        assert_close(ob.K[ib + (size_t)ob.ndof * jb],
                                     oa.K[ia + (size_t)oa.ndof * ja], 1e-12,
                                     1e-12 * fabs(oa.K[0]));
                        assert_close(ob.M[ib + (size_t)ob.ndof * jb],
                                     oa.M[ia + (size_t)oa.ndof * ja], 1e-12,
                                     1e-12 * fabs(oa.M[0]));
                    }
    }
}

/* ---- patch tests ----------------------------------------------------- */

/* MacNeal & Harder (1985) distorted patch: outer corners and 4 interior
 * nodes, 5 quads. */
static const double ph_x[8][2] = {
    {0, 0}, {0.24, 0}, {0.24, 0.12}, {0, 0.12},
    {0.04, 0.02}, {0.18, 0.03}, {0.16, 0.08}, {0.08, 0.08}};
static const int ph_e[5][4] = {
    {0, 1, 5, 4}, {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}, {4, 5, 6, 7}};

typedef void (*field_fn)(const double *x, double *d6);

static void membrane_field(const double *x, double *d)
{
    memset(d, 0, 6 * sizeof(double));
    d[0] = 1e-3 * (x[0] + x[1] / 2);
    d[1] = 1e-3 * (x[1] + x[0] / 2);
    /* drilling rotation of the linear field: (v,x - u,y)/2 = 0 */
}

static void bending_field(const double *x, double *d)
{
    /* w = 1e-3 (x^2 + x y + y^2) / 2, Kirchhoff rotations:
     * theta_x = w,y, theta_y = -w,x */
    memset(d, 0, 6 * sizeof(double));
    d[2] = 1e-3 * (x[0] * x[0] + x[0] * x[1] + x[1] * x[1]) / 2;
    d[3] = 1e-3 * (x[0] / 2 + x[1]);
    d[4] = -1e-3 * (x[0] + x[1] / 2);
}

/* Assemble the patch, impose the field on the 4 outer nodes, solve for the
 * interior ones, compare with the field. */
static void patch_test(pz_ctx *c, field_fn f, int tri)
{
    enum { NN = 8, ND = 6 * NN };
    double K[ND * ND], rhs[ND], u[ND], Kii[24 * 24];
    int e, i, j, ipiv[24];
    fe_shell_in in;
    fe_shell_out out;
    memset(K, 0, sizeof(K));
    setup_steel(0.001);
    for (e = 0; e < 5; e++) {
        int ne = tri ? 2 : 1, s;
        for (s = 0; s < ne; s++) {
            int nodes[4], nv = tri ? 3 : 4, a, b, r, q;
            double xe[4][3];
            if (!tri) memcpy(nodes, ph_e[e], sizeof(nodes));
            else if (s == 0) { nodes[0] = ph_e[e][0]; nodes[1] = ph_e[e][1]; nodes[2] = ph_e[e][2]; }
            else { nodes[0] = ph_e[e][0]; nodes[1] = ph_e[e][2]; nodes[2] = ph_e[e][3]; }
            for (a = 0; a < nv; a++) {
                xe[a][0] = ph_x[nodes[a]][0];
                xe[a][1] = ph_x[nodes[a]][1];
                xe[a][2] = 0;
            }
            elem_in(&in, tri ? FE_TRI3 : FE_QUAD4, (const double (*)[3])xe);
            assert_int_equal(fe_shell_element(c, &in, &out), PZ_OK);
            for (a = 0; a < nv; a++)
                for (b = 0; b < nv; b++)
                    for (r = 0; r < 6; r++)
                        for (q = 0; q < 6; q++)
                            K[(6 * nodes[a] + r) + ND * (6 * nodes[b] + q)] +=
                                out.K[(6 * a + r) + out.ndof * (6 * b + q)];
        }
    }
    for (i = 0; i < NN; i++) {
        double x[3] = {ph_x[i][0], ph_x[i][1], 0};
        f(x, u + 6 * i);
    }
    /* interior DOFs 24..47: K_ii u_i = -K_ib u_b */
    for (i = 0; i < 24; i++) {
        rhs[i] = 0;
        for (j = 0; j < 24; j++) rhs[i] -= K[(24 + i) + ND * j] * u[j];
        for (j = 0; j < 24; j++) Kii[i + 24 * j] = K[(24 + i) + ND * (24 + j)];
    }
    assert_int_equal(LAPACKE_dgesv(LAPACK_COL_MAJOR, 24, 1, Kii, 24, ipiv,
                                   rhs, 24), 0);
    for (i = 0; i < 24; i++) {
        if (i % 6 == 5) continue;   /* drilling: not part of the field */
        assert_close(rhs[i], u[24 + i], 1e-7, 1e-12);
    }
}

static void test_patch(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    patch_test(c, membrane_field, 0);
    patch_test(c, bending_field, 0);
    patch_test(c, membrane_field, 1);
}

/* ---- transverse-shear patch test ----------------------------------------
 *
 * A state of constant transverse shear gamma = grad w + beta = (gx, gy):
 * w = a x + b y, beta = (c, d) constant, no membrane strain, no curvature.
 * It is an exact Reissner-Mindlin solution with Q = S gamma constant and
 * M = 0 when the plate carries the uniform body couple m = Q (moment
 * equilibrium M_ab,b - Q_a + m_a = 0; the couple of surface shear
 * tractions), whose work-equivalent nodal loads are m_a * integral N_i dA
 * on the rotation DOFs (beta_x = theta_y, beta_y = -theta_x).
 *
 * - MITC3 (Lee & Bathe 2004, Comput. Struct. 82, 945-962, report that
 *   it passes the patch tests): the boundary nodes of the distorted
 *   MacNeal-Harder patch, triangulated both ways, carry the field, the
 *   interior nodes carry the couple's loads and reproduce the field to
 *   round-off.
 * - MITC4: its assumed shear (Dvorkin & Bathe 1984; Bathe & Dvorkin 1985,
 *   IJNME 21, 367-383) is the rotated Raviart-Thomas interpolation of
 *   grad w + beta, so a constant gamma is reproduced exactly in every
 *   element, distorted or not (asserted here as every element's exact
 *   energy gamma' S gamma A), and the transverse
 *   force equation is consistent on the distorted patch: with the
 *   rotations given everywhere and w on the boundary, the interior w is
 *   exact without any load.  The full body-couple test, however, holds
 *   exactly only on parallelogram elements (asserted on a skewed,
 *   unequally spaced parallelogram patch): on a general quadrilateral the
 *   rotated Raviart-Thomas space is not affine-equivalent and the
 *   work-equivalent couple loads differ from the assumed-shear forces
 *   (Arnold, Boffi & Falk 2005, SIAM J. Numer. Anal. 42, 2429-2451; the
 *   MITC4 analysis of Bathe & Brezzi assumes asymptotically parallelogram
 *   meshes).  On the MacNeal-Harder patch the interior rotations then
 *   miss the field by 50 (t = 0.01) and 5e3 (t = 0.001) times its size
 *   (measured while writing this test: the unbalanced couple loads act on
 *   the bending stiffness), so that form is not asserted for MITC4: it is
 *   the known limit of the element on non-parallelogram meshes.
 * Errors measured: MITC3 2e-14 .. 5e-14, MITC4 parallelograms 2e-15,
 * MITC4 transverse force equation 2e-16, relative to the field. */

typedef struct patch {
    int nn, ne, nv, nbound;        /* the first nbound nodes are boundary */
    const double (*x)[2];
    const int (*e)[4];
} patch;

static const double sh_a = 1e-3, sh_b = -0.5e-3, sh_c = 0.3e-3,
                    sh_d = 0.2e-3;

static void shear_field(const double *x, double *d)
{
    memset(d, 0, 6 * sizeof(double));
    d[2] = sh_a * x[0] + sh_b * x[1];
    d[3] = -sh_d;                     /* theta_x = -beta_y */
    d[4] = sh_c;                      /* theta_y = beta_x  */
}

/* Assemble patch p densely (K: nd x nd), the couple loads f of Q, and the
 * field u.  Returns nd. */
static int shear_assemble(pz_ctx *c, const patch *p, double t, double *K,
                          double *f, double *u)
{
    int nd = 6 * p->nn, e, i;
    double S, Qx, Qy;
    setup_steel(t);
    S = 5.0 / 6.0 * steel.G12 * t;          /* shear factor 5/6 */
    Qx = S * (sh_a + sh_c);
    Qy = S * (sh_b + sh_d);
    memset(K, 0, (size_t)nd * (size_t)nd * sizeof(double));
    memset(f, 0, (size_t)nd * sizeof(double));
    for (e = 0; e < p->ne; e++) {
        fe_shell_in in;
        fe_shell_out out;
        double xe[4][3], ue[24], E;
        int a, b, r, q;
        for (a = 0; a < p->nv; a++) {
            xe[a][0] = p->x[p->e[e][a]][0];
            xe[a][1] = p->x[p->e[e][a]][1];
            xe[a][2] = 0;
            shear_field(xe[a], ue + 6 * a);
        }
        elem_in(&in, p->nv == 4 ? FE_QUAD4 : FE_TRI3,
                (const double (*)[3])xe);
        if (fe_shell_element(c, &in, &out) != PZ_OK)
            fail_msg("element %d of %d: %s", e, p->ne, c->msg);
        /* the element's energy of the constant shear is exact */
        E = 0;
        for (a = 0; a < out.ndof; a++)
            for (b = 0; b < out.ndof; b++)
                E += ue[a] * out.K[a + out.ndof * b] * ue[b];
        assert_close(E, (Qx * (sh_a + sh_c) + Qy * (sh_b + sh_d)) *
                            out.area, 1e-12, 0);
        for (a = 0; a < p->nv; a++) {
            int n0 = 6 * p->e[e][a];
            for (b = 0; b < p->nv; b++)
                for (r = 0; r < 6; r++)
                    for (q = 0; q < 6; q++)
                        K[(n0 + r) + nd * (6 * p->e[e][b] + q)] +=
                            out.K[(6 * a + r) + out.ndof * (6 * b + q)];
            f[n0 + 4] += Qx * out.wnode[a];    /* m_x on beta_x = theta_y */
            f[n0 + 3] -= Qy * out.wnode[a];    /* m_y on beta_y = -theta_x */
        }
    }
    for (i = 0; i < p->nn; i++) {
        double xi[3] = {p->x[i][0], p->x[i][1], 0};
        shear_field(xi, u + 6 * i);
    }
    return nd;
}

/* Solve for the free DOFs (free[k] != 0) with the others at the field,
 * loads f (or none), and compare with the field; returns the largest
 * error relative to the field's largest value. */
static double shear_solve(int nd, const double *K, const double *f,
                          const double *u, const int *free)
{
    int idx[54], nf = 0, i, j, ipiv[54];
    double A[54 * 54], rhs[54], err = 0, umax = 0;
    for (i = 0; i < nd; i++)
        if (free[i]) idx[nf++] = i;
    assert_true(nd <= 54);
    for (i = 0; i < nf; i++) {
        rhs[i] = f ? f[idx[i]] : 0;
        for (j = 0; j < nd; j++)
            if (!free[j]) rhs[i] -= K[idx[i] + nd * j] * u[j];
        for (j = 0; j < nf; j++) A[i + nf * j] = K[idx[i] + nd * idx[j]];
    }
    assert_int_equal(LAPACKE_dgesv(LAPACK_COL_MAJOR, nf, 1, A, nf, ipiv,
                                   rhs, nf), 0);
    for (i = 0; i < nd; i++) umax = fmax(umax, fabs(u[i]));
    for (i = 0; i < nf; i++) {
        if (idx[i] % 6 == 5) continue;          /* drilling: not in the field */
        err = fmax(err, fabs(rhs[i] - u[idx[i]]));
    }
    return err / umax;
}

/* MacNeal-Harder patch (boundary nodes first) as quads and both
 * triangulations; a skewed patch of unequal parallelograms. */
static const int mh_q[5][4] = {
    {0, 1, 5, 4}, {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}, {4, 5, 6, 7}};
static const int mh_t1[10][4] = {
    {0, 1, 5, 0}, {0, 5, 4, 0}, {1, 2, 6, 0}, {1, 6, 5, 0}, {2, 3, 7, 0},
    {2, 7, 6, 0}, {3, 0, 4, 0}, {3, 4, 7, 0}, {4, 5, 6, 0}, {4, 6, 7, 0}};
static const int mh_t2[10][4] = {
    {0, 1, 4, 0}, {1, 5, 4, 0}, {1, 2, 5, 0}, {2, 6, 5, 0}, {2, 3, 6, 0},
    {3, 7, 6, 0}, {3, 0, 7, 0}, {0, 4, 7, 0}, {4, 5, 7, 0}, {5, 6, 7, 0}};
/* 3 x 3 grid, x lines 0, 0.09, 0.24 and y lines 0, 0.05, 0.12 sheared by
 * x += 0.6 y: four different parallelograms, node 8 interior */
static double pg_x[9][2];
static const int pg_q[4][4] = {
    {0, 1, 8, 7}, {1, 2, 3, 8}, {8, 3, 4, 5}, {7, 8, 5, 6}};

static void make_parallelograms(void)
{
    static const double gx[3] = {0, 0.09, 0.24}, gy[3] = {0, 0.05, 0.12};
    /* boundary ring counter-clockwise, then the centre */
    static const int ring[9][2] = {{0, 0}, {1, 0}, {2, 0}, {2, 1}, {2, 2},
                                   {1, 2}, {0, 2}, {0, 1}, {1, 1}};
    int i;
    for (i = 0; i < 9; i++) {
        pg_x[i][1] = gy[ring[i][1]];
        pg_x[i][0] = gx[ring[i][0]] + 0.6 * pg_x[i][1];
    }
}

static void test_shear_patch(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    static double K[54 * 54];
    double f[54], u[54];
    int free_all[54], free_w[54], nd, i, k;
    double ts[2] = {0.01, 0.001};
    patch mhq = {8, 5, 4, 4, ph_x, mh_q};
    patch mht1 = {8, 10, 3, 4, ph_x, mh_t1};
    patch mht2 = {8, 10, 3, 4, ph_x, mh_t2};
    patch pgq = {9, 4, 4, 8, NULL, pg_q};
    make_parallelograms();
    pgq.x = (const double (*)[2])pg_x;
    for (k = 0; k < 2; k++) {
        /* MITC3: full body-couple patch test, both triangulations */
        nd = shear_assemble(c, &mht1, ts[k], K, f, u);
        for (i = 0; i < nd; i++) free_all[i] = i >= 6 * mht1.nbound;
        assert_true(shear_solve(nd, K, f, u, free_all) < 1e-11);
        nd = shear_assemble(c, &mht2, ts[k], K, f, u);
        assert_true(shear_solve(nd, K, f, u, free_all) < 1e-11);
        /* MITC4 on parallelograms: full body-couple test */
        nd = shear_assemble(c, &pgq, ts[k], K, f, u);
        for (i = 0; i < nd; i++) free_all[i] = i >= 6 * pgq.nbound;
        assert_true(shear_solve(nd, K, f, u, free_all) < 1e-11);
        /* MITC4 on the distorted patch: exact element energies (asserted
         * in shear_assemble), transverse force equation with the
         * rotations given */
        nd = shear_assemble(c, &mhq, ts[k], K, f, u);
        for (i = 0; i < nd; i++)
            free_w[i] = i >= 6 * mhq.nbound && i % 6 == 2;
        assert_true(shear_solve(nd, K, NULL, u, free_w) < 1e-11);
    }
}

static void test_bad_element(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    fe_shell_in in;
    fe_shell_out out;
    fe_material m;
    double x[4][3];
    setup_steel(0.01);
    /* zero area: collinear triangle */
    memcpy(x, tri_x, sizeof(tri_x));
    x[2][0] = 2; x[2][1] = 0.4; x[2][2] = 0.2;
    elem_in(&in, FE_TRI3, (const double (*)[3])x);
    assert_status_msg(c, fe_shell_element(c, &in, &out), PZ_ERR_INPUT,
                      "zero-area");
    pz_ctx_clear(c);
    /* bow-tie quad */
    memcpy(x, quad_x, sizeof(quad_x));
    x[2][0] = -0.1; x[2][1] = 1.2; x[3][0] = 1.3; x[3][1] = 0.9;
    elem_in(&in, FE_QUAD4, (const double (*)[3])x);
    assert_status_msg(c, fe_shell_element(c, &in, &out), PZ_ERR_INPUT,
                      "inverted or non-convex");
    pz_ctx_clear(c);
    /* warped */
    memcpy(x, quad_x, sizeof(quad_x));
    x[1][2] = 0.5;
    elem_in(&in, FE_QUAD4, (const double (*)[3])x);
    assert_status_msg(c, fe_shell_element(c, &in, &out), PZ_ERR_INPUT,
                      "badly warped");
    pz_ctx_clear(c);
    /* top vector in the plane */
    elem_in(&in, FE_QUAD4, quad_x);
    in.top[0] = 1; in.top[2] = 0;
    in.x[1][2] = in.x[3][2] = 0;
    assert_status_msg(c, fe_shell_element(c, &in, &out), PZ_ERR_INPUT,
                      "top reference");
    pz_ctx_clear(c);
    /* materials */
    assert_status_msg(c, fe_material_isotropic(c, "materials.a", 1e9, 0.5,
                                               1e3, &m), PZ_ERR_INPUT,
                      "materials.a|nu = 0.5");
    pz_ctx_clear(c);
    assert_status_msg(c, fe_material_isotropic(c, "materials.b", 0, 0.3,
                                               1e3, &m), PZ_ERR_INPUT,
                      "materials.b|E = 0");
    pz_ctx_clear(c);
    assert_status_msg(c, fe_material_isotropic(c, "materials.b", 1e9, 0.3,
                                               -1, &m), PZ_ERR_INPUT,
                      "materials.b|rho");
    pz_ctx_clear(c);
    assert_status_msg(c, fe_material_orthotropic(c, "materials.o", 1e9, 1e8,
                                                 4, 1e8, 1e8, 1e8, 1e3, &m),
                      PZ_ERR_INPUT, "materials.o|nu12");
    pz_ctx_clear(c);
    assert_status_msg(c, fe_material_piezo(c, "materials.p", -1, 0, 1e-10,
                                           1e-8, 7000, &m), PZ_ERR_INPUT,
                      "materials.p|s11E");
    pz_ctx_clear(c);
}

/* Plane-stress piezo constants of VALIDATION.md (PZT-5A class data):
 * e31* = -16.04 C/m^2, eps33* = 9.566e-9 F/m. */
static void test_piezo_constants(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    fe_material m;
    const double eps0 = 8.8541878128e-12;
    assert_int_equal(fe_material_piezo(c, "pzt5a", 16.4e-12, -5.74e-12,
                                       -171e-12, 1700 * eps0, 7750, &m),
                     PZ_OK);
    assert_close(m.e31, -16.04, 1e-3, 0);
    assert_close(m.eps33, 9.566e-9, 1e-3, 0);
    assert_close(m.E1, 1 / 16.4e-12, 1e-14, 0);
}

/* Orthotropic ply rotated by 90 degrees equals the ply with E1, E2
 * swapped; a [0/90] cross-ply is symmetric in x and y. */
static void test_laminate(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    fe_material a, b;
    fe_layer la, lb;
    double A1[9], B1[9], D1[9], S1[4], m1[3], A2[9], B2[9], D2[9], S2[4],
           m2[3];
    int k;
    assert_int_equal(fe_material_orthotropic(c, "a", 140e9, 10e9, 0.3, 5e9,
                                             5e9, 3e9, 1600, &a), PZ_OK);
    assert_int_equal(fe_material_orthotropic(c, "b", 10e9, 140e9,
                                             0.3 * 10 / 140, 5e9, 3e9, 5e9,
                                             1600, &b), PZ_OK);
    memset(&la, 0, sizeof(la));
    la.mat = &a; la.zb = -1e-3; la.zt = 2e-3; la.angle = 2 * atan(1.0);
    la.electrode = -1;
    lb = la;
    lb.mat = &b; lb.angle = 0;
    fe_section_abd(&la, 1, 0, A1, B1, D1, S1, m1);
    fe_section_abd(&lb, 1, 0, A2, B2, D2, S2, m2);
    for (k = 0; k < 9; k++) {
        assert_close(A1[k], A2[k], 1e-12, 1e-3);
        assert_close(B1[k], B2[k], 1e-12, 1e-9);
        assert_close(D1[k], D2[k], 1e-12, 1e-12);
    }
    for (k = 0; k < 4; k++) assert_close(S1[k], S2[k], 1e-12, 1e-3);
    assert_close(m1[0], 1600 * 3e-3, 1e-14, 0);
    assert_close(m1[1], 1600 * (4e-6 - 1e-6) / 2, 1e-12, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_free_quad, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_free_curved_patch,
                                        pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_reversal, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_patch, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_shear_patch, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_bad_element, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_piezo_constants,
                                        pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_laminate, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
