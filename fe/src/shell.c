/* shell.c: materials, layered sections and the MITC4 / MITC3 shell kernel.
 *
 * See fe/shell.h for the formulation and references.  Work arrays live on
 * the stack (24 x 24 doubles); nothing is allocated.
 *
 * Local frame: e3 the unit top normal of the mean plane (for a quad, the
 * normal of g_xi x g_eta at the centre; for a triangle, of its plane),
 * e1 along g_xi (quad) or edge 1-2 (triangle) projected, e2 = e3 x e1.  Node
 * i has plane coordinates (x_i, y_i) and height h_i above the mean plane.
 * Generalized strains (8): membrane eps_x eps_y gamma_xy, curvatures
 * kappa_x = d beta_x/dx, kappa_y = d beta_y/dy, kappa_xy = d beta_x/dy +
 * d beta_y/dx, transverse shear gamma_xz = w,x + beta_x, gamma_yz = w,y +
 * beta_y, with beta_x = theta_y, beta_y = -theta_x; stress resultants
 * [N; M] = [A B; B D] [eps; kappa], Q = S gamma.
 */
#include "fe/shell.h"

#include <math.h>
#include <string.h>

#include "fe/mesh.h"

enum { NDMAX = FE_SHELL_MAXDOF };

/* ---- materials ------------------------------------------------------- */

int fe_material_isotropic(pz_ctx *c, const char *what, double E, double nu,
                          double rho, fe_material *m)
{
    if (!(E > 0) || !isfinite(E))
        return PZ_ERROR(c, PZ_ERR_INPUT, "%s: E = %g must be > 0", what, E);
    if (!(nu > -1.0 && nu < 0.5))
        return PZ_ERROR(c, PZ_ERR_INPUT, "%s: nu = %g must be in (-1, 0.5)",
                        what, nu);
    if (!(rho > 0) || !isfinite(rho))
        return PZ_ERROR(c, PZ_ERR_INPUT, "%s: rho = %g must be > 0", what,
                        rho);
    memset(m, 0, sizeof(*m));
    m->type = FE_MAT_ISOTROPIC;
    m->E1 = m->E2 = E;
    m->nu12 = nu;
    m->G12 = m->G13 = m->G23 = E / (2.0 * (1.0 + nu));
    m->rho = rho;
    return PZ_OK;
}

int fe_material_orthotropic(pz_ctx *c, const char *what, double E1,
                            double E2, double nu12, double G12, double G13,
                            double G23, double rho, fe_material *m)
{
    if (!(E1 > 0) || !(E2 > 0) || !isfinite(E1) || !isfinite(E2))
        return PZ_ERROR(c, PZ_ERR_INPUT, "%s: E1 = %g and E2 = %g must be "
                        "> 0", what, E1, E2);
    if (!(G12 > 0) || !(G13 > 0) || !(G23 > 0))
        return PZ_ERROR(c, PZ_ERR_INPUT, "%s: G12, G13, G23 must be > 0",
                        what);
    if (!(nu12 * nu12 < E1 / E2))
        return PZ_ERROR(c, PZ_ERR_INPUT, "%s: nu12 = %g gives a compliance "
                        "that is not positive definite (nu12^2 < E1/E2 "
                        "needed)", what, nu12);
    if (!(rho > 0) || !isfinite(rho))
        return PZ_ERROR(c, PZ_ERR_INPUT, "%s: rho = %g must be > 0", what,
                        rho);
    memset(m, 0, sizeof(*m));
    m->type = FE_MAT_ORTHOTROPIC;
    m->E1 = E1;
    m->E2 = E2;
    m->nu12 = nu12;
    m->G12 = G12;
    m->G13 = G13;
    m->G23 = G23;
    m->rho = rho;
    return PZ_OK;
}

int fe_material_piezo(pz_ctx *c, const char *what, double s11E, double s12E,
                      double d31, double eps33T, double rho, fe_material *m)
{
    double E, nu, e31, eps;
    if (!(s11E > 0) || !isfinite(s11E))
        return PZ_ERROR(c, PZ_ERR_INPUT, "%s: s11E = %g must be > 0", what,
                        s11E);
    if (!(s12E < 0.5 * s11E && s12E > -s11E))
        return PZ_ERROR(c, PZ_ERR_INPUT, "%s: s12E = %g must lie in (-s11E, "
                        "s11E/2) (0 <= nu < 0.5 ... -1 < nu)", what, s12E);
    if (!isfinite(d31))
        return PZ_ERROR(c, PZ_ERR_INPUT, "%s: d31 must be finite", what);
    if (!(eps33T > 0) || !isfinite(eps33T))
        return PZ_ERROR(c, PZ_ERR_INPUT, "%s: eps33T = %g must be > 0", what,
                        eps33T);
    if (!(rho > 0) || !isfinite(rho))
        return PZ_ERROR(c, PZ_ERR_INPUT, "%s: rho = %g must be > 0", what,
                        rho);
    E = 1.0 / s11E;                         /* plane-stress E            */
    nu = -s12E / s11E;
    e31 = d31 / (s11E + s12E);              /* e31* = d31 / (s11 + s12)  */
    eps = eps33T - 2.0 * d31 * d31 / (s11E + s12E);
    if (!(eps > 0))
        return PZ_ERROR(c, PZ_ERR_INPUT, "%s: eps33* = eps33T - 2 d31^2 / "
                        "(s11E + s12E) = %g is not positive: the constants "
                        "are inconsistent", what, eps);
    memset(m, 0, sizeof(*m));
    m->type = FE_MAT_PIEZO;
    m->E1 = m->E2 = E;
    m->nu12 = nu;
    m->G12 = m->G13 = m->G23 = E / (2.0 * (1.0 + nu));
    m->rho = rho;
    m->e31 = e31;
    m->eps33 = eps;
    m->d31 = d31;
    return PZ_OK;
}

/* Plane-stress stiffness of a ply at angle th from the local x axis
 * (Voigt xx yy xy, row-major), and its transverse shear moduli (xz yz). */
static void ply_qbar(const fe_material *m, double th, double Q[9],
                     double G[4])
{
    double nu21 = m->nu12 * m->E2 / m->E1;
    double den = 1.0 - m->nu12 * nu21;
    double q11 = m->E1 / den, q22 = m->E2 / den, q12 = m->nu12 * m->E2 / den;
    double q66 = m->G12;
    double cs = cos(th), sn = sin(th);
    double c2 = cs * cs, s2 = sn * sn, c4 = c2 * c2, s4 = s2 * s2;
    double sc = sn * cs;
    Q[0] = q11 * c4 + 2.0 * (q12 + 2.0 * q66) * s2 * c2 + q22 * s4;
    Q[4] = q11 * s4 + 2.0 * (q12 + 2.0 * q66) * s2 * c2 + q22 * c4;
    Q[1] = Q[3] = (q11 + q22 - 4.0 * q66) * s2 * c2 + q12 * (s4 + c4);
    Q[2] = Q[6] = (q11 - q12 - 2.0 * q66) * sc * c2
                  + (q12 - q22 + 2.0 * q66) * sc * s2;
    Q[5] = Q[7] = (q11 - q12 - 2.0 * q66) * sc * s2
                  + (q12 - q22 + 2.0 * q66) * sc * c2;
    Q[8] = (q11 + q22 - 2.0 * q12 - 2.0 * q66) * s2 * c2 + q66 * (s4 + c4);
    G[0] = m->G13 * c2 + m->G23 * s2;            /* xz xz */
    G[3] = m->G13 * s2 + m->G23 * c2;            /* yz yz */
    G[1] = G[2] = (m->G13 - m->G23) * sc;        /* xz yz */
}

void fe_section_abd(const fe_layer *layer, int nlayer, double phi,
                    double A[9], double B[9], double D[9], double S[4],
                    double m[3])
{
    int l, k;
    const double kappa = 5.0 / 6.0;      /* shear correction factor */
    memset(A, 0, 9 * sizeof(double));
    memset(B, 0, 9 * sizeof(double));
    memset(D, 0, 9 * sizeof(double));
    memset(S, 0, 4 * sizeof(double));
    memset(m, 0, 3 * sizeof(double));
    for (l = 0; l < nlayer; l++) {
        double Q[9], G[4];
        double zb = layer[l].zb, zt = layer[l].zt;
        double d1 = zt - zb, d2 = (zt * zt - zb * zb) / 2.0;
        double d3 = (zt * zt * zt - zb * zb * zb) / 3.0;
        double rho = layer[l].mat->rho;
        ply_qbar(layer[l].mat, phi + layer[l].angle, Q, G);
        for (k = 0; k < 9; k++) {
            A[k] += Q[k] * d1;                   /* A = sum Q (zt - zb)   */
            B[k] += Q[k] * d2;                   /* B = sum Q (zt^2-zb^2)/2 */
            D[k] += Q[k] * d3;                   /* D = sum Q (zt^3-zb^3)/3 */
        }
        for (k = 0; k < 4; k++) S[k] += kappa * G[k] * d1;
        m[0] += rho * d1;                        /* m0 = int rho dz       */
        m[1] += rho * d2;                        /* m1 = int rho z dz     */
        m[2] += rho * d3;                        /* m2 = int rho z^2 dz   */
    }
}

/* ---- small vector helpers -------------------------------------------- */

static double dot3(const double a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static void cross3(const double a[3], const double b[3], double r[3])
{
    r[0] = a[1] * b[2] - a[2] * b[1];
    r[1] = a[2] * b[0] - a[0] * b[2];
    r[2] = a[0] * b[1] - a[1] * b[0];
}

static double norm3(const double a[3]) { return sqrt(dot3(a, a)); }

/* Element normal (not normalized) and in-plane direction g1 for nodes X. */
static void elem_normal(int nv, double X[4][3], double n[3], double g1[3])
{
    int k;
    double g2[3];
    if (nv == 4) {
        for (k = 0; k < 3; k++) {
            g1[k] = X[1][k] + X[2][k] - X[0][k] - X[3][k];
            g2[k] = X[2][k] + X[3][k] - X[0][k] - X[1][k];
        }
    } else {
        for (k = 0; k < 3; k++) {
            g1[k] = X[1][k] - X[0][k];
            g2[k] = X[2][k] - X[0][k];
        }
    }
    cross3(g1, g2, n);
}

/* ---- the kernel ------------------------------------------------------ */

typedef struct kern {
    int nv, nd;
    double xl[4][2];       /* plane coordinates [m]          */
    double Cg[8][8];       /* generalized constitutive matrix */
    double a66;
    double m0, m1, m2;
    double K[NDMAX][NDMAX];
    double M[NDMAX][NDMAX];
    double kuv[FE_SHELL_MAXEL][NDMAX];
    double wnode[4];
} kern;

/* Add w * (Bg' Cg Bg + gd * bd bd') and mass at one integration point.
 * Bg: 8 x nd generalized strain rows, bd: drilling row, N: shapes. */
static void add_point(kern *k, double Bg[8][NDMAX], const double bd[NDMAX],
                      const double *N, double w, double gd,
                      const fe_shell_in *in)
{
    int i, j, a, b, nd = k->nd;
    double CB[8][NDMAX];
    int nzr[NDMAX][8], nnz[NDMAX];
    /* Bg is sparse (each DOF enters at most four of the eight strains):
     * list the nonzero rows of each column, then
     * CB = Cg Bg and K += w (Bg' CB + gd bd bd'), upper triangle mirrored */
    for (j = 0; j < nd; j++) {
        nnz[j] = 0;
        for (a = 0; a < 8; a++)
            if (Bg[a][j] != 0.0) nzr[j][nnz[j]++] = a;
        for (a = 0; a < 8; a++) {
            double s = 0;
            for (b = 0; b < nnz[j]; b++)
                s += k->Cg[a][nzr[j][b]] * Bg[nzr[j][b]][j];
            CB[a][j] = s;
        }
    }
    for (i = 0; i < nd; i++)
        for (j = i; j < nd; j++) {
            double s = 0;
            for (a = 0; a < nnz[i]; a++) s += Bg[nzr[i][a]][i] * CB[nzr[i][a]][j];
            s = w * (s + gd * bd[i] * bd[j]);
            k->K[i][j] += s;
            if (j != i) k->K[j][i] += s;
        }
    /* consistent mass with rotary inertia */
    for (i = 0; i < k->nv; i++)
        for (j = 0; j < k->nv; j++) {
            double nn = w * N[i] * N[j];
            int I = 6 * i, J = 6 * j;
            k->M[I + 0][J + 0] += k->m0 * nn;
            k->M[I + 1][J + 1] += k->m0 * nn;
            k->M[I + 2][J + 2] += k->m0 * nn;
            k->M[I + 0][J + 4] += k->m1 * nn;      /* u * beta_x = u th_y  */
            k->M[I + 4][J + 0] += k->m1 * nn;
            k->M[I + 1][J + 3] -= k->m1 * nn;      /* v * beta_y = -v th_x */
            k->M[I + 3][J + 1] -= k->m1 * nn;
            k->M[I + 3][J + 3] += k->m2 * nn;
            k->M[I + 4][J + 4] += k->m2 * nn;
            k->M[I + 5][J + 5] += k->m2 * nn;      /* drilling inertia    */
        }
    for (i = 0; i < k->nv; i++) k->wnode[i] += w * N[i];
    /* piezo coupling of electroded layers: the enthalpy term
     * vsign V e31 (eps_x + eps_y + z_c (kappa_x + kappa_y)) per area */
    for (a = 0; a < in->nlayer; a++) {
        const fe_layer *L = &in->layer[a];
        double zc, f;
        if (L->electrode < 0 || L->mat->type != FE_MAT_PIEZO) continue;
        zc = 0.5 * (L->zb + L->zt);
        f = w * L->vsign * L->mat->e31;
        for (j = 0; j < nd; j++)
            k->kuv[L->electrode][j] +=
                f * (Bg[0][j] + Bg[1][j] + zc * (Bg[3][j] + Bg[4][j]));
    }
}

/* Membrane, bending and drilling rows from shape derivatives dx, dy and
 * shapes N; the shear rows (6, 7) are set by the caller. */
static void fill_rows(int nv, const double *N, const double *dx,
                      const double *dy, double Bg[8][NDMAX],
                      double bd[NDMAX])
{
    int i;
    memset(Bg, 0, 8 * NDMAX * sizeof(double));
    memset(bd, 0, NDMAX * sizeof(double));
    for (i = 0; i < nv; i++) {
        int u = 6 * i, v = u + 1, tx = u + 3, ty = u + 4, tz = u + 5;
        Bg[0][u] = dx[i];                 /* eps_x = du/dx                */
        Bg[1][v] = dy[i];                 /* eps_y = dv/dy                */
        Bg[2][u] = dy[i];                 /* gamma_xy = du/dy + dv/dx     */
        Bg[2][v] = dx[i];
        Bg[3][ty] = dx[i];                /* kappa_x = d th_y / dx        */
        Bg[4][tx] = -dy[i];               /* kappa_y = -d th_x / dy       */
        Bg[5][ty] = dy[i];                /* kappa_xy = th_y,y - th_x,x   */
        Bg[5][tx] = -dx[i];
        bd[tz] = N[i];                    /* theta_z - (v,x - u,y)/2      */
        bd[u] = 0.5 * dy[i];
        bd[v] = -0.5 * dx[i];
    }
}

/* Covariant transverse shear rows along the natural directions at a point:
 * e_a = w,a + beta . x,a for a = xi (or r) with shape values N and
 * natural derivatives dN, and geometric derivatives xa = (x,a, y,a). */
static void cov_row(int nv, const double *N, const double *dN,
                    const double xa[2], double row[NDMAX])
{
    int i;
    memset(row, 0, NDMAX * sizeof(double));
    for (i = 0; i < nv; i++) {
        row[6 * i + 2] = dN[i];                  /* w,a                   */
        row[6 * i + 4] = N[i] * xa[0];           /* beta_x x,a = th_y x,a */
        row[6 * i + 3] = -N[i] * xa[1];          /* beta_y y,a = -th_x y,a */
    }
}

static const double QXI[4] = {-1, 1, 1, -1}, QETA[4] = {-1, -1, 1, 1};

static void quad_shape(double xi, double eta, double N[4], double dxi[4],
                       double deta[4])
{
    int i;
    for (i = 0; i < 4; i++) {
        N[i] = 0.25 * (1 + xi * QXI[i]) * (1 + eta * QETA[i]);
        dxi[i] = 0.25 * QXI[i] * (1 + eta * QETA[i]);
        deta[i] = 0.25 * QETA[i] * (1 + xi * QXI[i]);
    }
}

/* x,a and y,a of the plane geometry for natural derivatives dN. */
static void geo_der(const kern *k, const double *dN, double xa[2])
{
    int i;
    xa[0] = xa[1] = 0;
    for (i = 0; i < k->nv; i++) {
        xa[0] += dN[i] * k->xl[i][0];
        xa[1] += dN[i] * k->xl[i][1];
    }
}

static void quad_cov(const kern *k, double xi, double eta, int dir,
                     double row[NDMAX])
{
    double N[4], dxi[4], deta[4], xa[2];
    quad_shape(xi, eta, N, dxi, deta);
    geo_der(k, dir == 0 ? dxi : deta, xa);
    cov_row(4, N, dir == 0 ? dxi : deta, xa, row);
}

static void quad_integrate(kern *k, const fe_shell_in *in, double gd)
{
    const double g = 1.0 / sqrt(3.0);
    double rA[NDMAX], rC[NDMAX], rB[NDMAX], rD[NDMAX];
    int p, j;
    /* Dvorkin-Bathe tying points: e_xi at A (0,-1), C (0,1); e_eta at
     * D (-1,0), B (1,0) */
    quad_cov(k, 0, -1, 0, rA);
    quad_cov(k, 0, 1, 0, rC);
    quad_cov(k, -1, 0, 1, rD);
    quad_cov(k, 1, 0, 1, rB);
    for (p = 0; p < 4; p++) {
        double xi = QXI[p] * g, eta = QETA[p] * g;
        double N[4], dxi[4], deta[4], xx[2], xe[2], det, ij[2][2];
        double dx[4], dy[4], Bg[8][NDMAX], bd[NDMAX];
        int i;
        quad_shape(xi, eta, N, dxi, deta);
        geo_der(k, dxi, xx);
        geo_der(k, deta, xe);
        det = xx[0] * xe[1] - xx[1] * xe[0];
        /* J = [x,xi y,xi; x,eta y,eta], [N,x; N,y] = J^-1 [N,xi; N,eta] */
        ij[0][0] = xe[1] / det;
        ij[0][1] = -xx[1] / det;
        ij[1][0] = -xe[0] / det;
        ij[1][1] = xx[0] / det;
        for (i = 0; i < 4; i++) {
            dx[i] = ij[0][0] * dxi[i] + ij[0][1] * deta[i];
            dy[i] = ij[1][0] * dxi[i] + ij[1][1] * deta[i];
        }
        fill_rows(4, N, dx, dy, Bg, bd);
        for (j = 0; j < k->nd; j++) {
            double exi = 0.5 * (1 - eta) * rA[j] + 0.5 * (1 + eta) * rC[j];
            double eet = 0.5 * (1 - xi) * rD[j] + 0.5 * (1 + xi) * rB[j];
            Bg[6][j] = ij[0][0] * exi + ij[0][1] * eet;   /* gamma_xz */
            Bg[7][j] = ij[1][0] * exi + ij[1][1] * eet;   /* gamma_yz */
        }
        add_point(k, Bg, bd, N, det, gd, in);
    }
}

static void tri_cov(const kern *k, double r, double s, int dir,
                    double row[NDMAX])
{
    double N[3] = {1 - r - s, r, s};
    double dr[3] = {-1, 1, 0}, ds[3] = {-1, 0, 1}, xa[2];
    geo_der(k, dir == 0 ? dr : ds, xa);
    cov_row(3, N, dir == 0 ? dr : ds, xa, row);
}

static void tri_integrate(kern *k, const fe_shell_in *in, double gd)
{
    static const double pr[3] = {1.0 / 6, 2.0 / 3, 1.0 / 6};
    static const double ps[3] = {1.0 / 6, 1.0 / 6, 2.0 / 3};
    double r1[NDMAX], s2[NDMAX], r3[NDMAX], s3[NDMAX], cc[NDMAX];
    double dr[3] = {-1, 1, 0}, ds[3] = {-1, 0, 1}, xr[2], xs[2], det;
    double ij[2][2], dx[3], dy[3];
    int p, i, j;
    /* MITC3 tying: e_rt at (1/2, 0), e_st at (0, 1/2), both at (1/2, 1/2);
     * c = e_rt(3) - e_rt(1) - e_st(3) + e_st(2) */
    tri_cov(k, 0.5, 0, 0, r1);
    tri_cov(k, 0, 0.5, 1, s2);
    tri_cov(k, 0.5, 0.5, 0, r3);
    tri_cov(k, 0.5, 0.5, 1, s3);
    for (j = 0; j < k->nd; j++) cc[j] = r3[j] - r1[j] - s3[j] + s2[j];
    geo_der(k, dr, xr);
    geo_der(k, ds, xs);
    det = xr[0] * xs[1] - xr[1] * xs[0];
    ij[0][0] = xs[1] / det;
    ij[0][1] = -xr[1] / det;
    ij[1][0] = -xs[0] / det;
    ij[1][1] = xr[0] / det;
    for (i = 0; i < 3; i++) {
        dx[i] = ij[0][0] * dr[i] + ij[0][1] * ds[i];
        dy[i] = ij[1][0] * dr[i] + ij[1][1] * ds[i];
    }
    for (p = 0; p < 3; p++) {
        double N[3] = {1 - pr[p] - ps[p], pr[p], ps[p]};
        double Bg[8][NDMAX], bd[NDMAX];
        fill_rows(3, N, dx, dy, Bg, bd);
        for (j = 0; j < k->nd; j++) {
            double ert = r1[j] + cc[j] * ps[p];   /* e_rt(1) + c s */
            double est = s2[j] - cc[j] * pr[p];   /* e_st(2) - c r */
            Bg[6][j] = ij[0][0] * ert + ij[0][1] * est;
            Bg[7][j] = ij[1][0] * ert + ij[1][1] * est;
        }
        add_point(k, Bg, bd, N, det / 6.0, gd, in);
    }
}

/* d_flat = W d_node with u_p = u - h th_y, v_p = v + h th_x: A <- W' A W */
static void warp_apply(int nv, int nd, const double *h,
                       double A[NDMAX][NDMAX])
{
    int i, r;
    for (i = 0; i < nv; i++) {
        int u = 6 * i;
        if (h[i] == 0) continue;
        for (r = 0; r < nd; r++) {
            A[r][u + 4] -= h[i] * A[r][u];
            A[r][u + 3] += h[i] * A[r][u + 1];
        }
    }
    for (i = 0; i < nv; i++) {
        int u = 6 * i;
        if (h[i] == 0) continue;
        for (r = 0; r < nd; r++) {
            A[u + 4][r] -= h[i] * A[u][r];
            A[u + 3][r] += h[i] * A[u + 1][r];
        }
    }
}

/* Global block (i,j) of T' A T: R' A_ij R for each 3x3 block; store in the
 * caller's order (perm) as column-major out. */
static void to_global(int nv, int nd, double A[NDMAX][NDMAX],
                      double R[3][3], const int *perm, double *out)
{
    int bi, bj, a, b, q;
    for (bi = 0; bi < 2 * nv; bi++)
        for (bj = 0; bj < 2 * nv; bj++) {
            double t[3][3], g[3][3];
            int I = 3 * bi, J = 3 * bj;
            double d0 = A[I][J];
            if (A[I][J + 1] == 0 && A[I][J + 2] == 0 && A[I + 1][J] == 0 &&
                A[I + 1][J + 2] == 0 && A[I + 2][J] == 0 &&
                A[I + 2][J + 1] == 0 && A[I + 1][J + 1] == d0 &&
                A[I + 2][J + 2] == d0) {
                /* a multiple of the identity (most mass blocks, zero
                 * blocks): R' (d I) R = d I */
                for (a = 0; a < 3; a++)
                    for (b = 0; b < 3; b++) {
                        int gi = 6 * perm[bi / 2] + 3 * (bi % 2) + a;
                        int gj = 6 * perm[bj / 2] + 3 * (bj % 2) + b;
                        out[gi + (size_t)nd * gj] = a == b ? d0 : 0.0;
                    }
                continue;
            }
            for (a = 0; a < 3; a++)          /* t = A_ij R */
                for (b = 0; b < 3; b++) {
                    double s = 0;
                    for (q = 0; q < 3; q++) s += A[I + a][J + q] * R[q][b];
                    t[a][b] = s;
                }
            for (a = 0; a < 3; a++)          /* g = R' t */
                for (b = 0; b < 3; b++) {
                    double s = 0;
                    for (q = 0; q < 3; q++) s += R[q][a] * t[q][b];
                    g[a][b] = s;
                }
            for (a = 0; a < 3; a++)
                for (b = 0; b < 3; b++) {
                    int gi = 6 * perm[bi / 2] + 3 * (bi % 2) + a;
                    int gj = 6 * perm[bj / 2] + 3 * (bj % 2) + b;
                    out[gi + (size_t)nd * gj] = g[a][b];
                }
        }
}

int fe_shell_element(pz_ctx *c, const fe_shell_in *in, fe_shell_out *out)
{
    kern local, *kp = &local;         /* about 10 kB of stack */
    double X[4][3], n[3], g1[3], e1[3], e2[3], e3[3], x0[3], R[3][3];
    double h[4], nn, tn, area = 0, maxedge = 0, rp[3], psi, A[9], B[9],
           D[9], S[4], mm[3], hmax = 0, gd;
    int perm[4] = {0, 1, 2, 3}, nv, nd, i, j, a;
    if (in->type == FE_QUAD4) nv = 4;
    else if (in->type == FE_TRI3) nv = 3;
    else return PZ_ERROR(c, PZ_ERR_INTERNAL, "element type %d", in->type);
    if (in->nelectrode < 0 || in->nelectrode > FE_SHELL_MAXEL)
        return PZ_ERROR(c, PZ_ERR_INTERNAL, "%d electrodes", in->nelectrode);
    nd = 6 * nv;
    memset(kp, 0, sizeof(*kp));
    kp->nv = nv;
    kp->nd = nd;
    for (i = 0; i < nv; i++) memcpy(X[i], in->x[i], sizeof(X[i]));
    elem_normal(nv, X, n, g1);
    nn = norm3(n);
    for (i = 0; i < nv; i++)
        for (j = 0; j < nv; j++) {
            double d[3] = {X[i][0] - X[j][0], X[i][1] - X[j][1],
                           X[i][2] - X[j][2]};
            if (norm3(d) > maxedge) maxedge = norm3(d);
        }
    if (!(nn > 1e-12 * maxedge * maxedge) || !(maxedge > 0))
        return PZ_ERROR(c, PZ_ERR_INPUT, "zero-area element (collinear or "
                        "coincident nodes)");
    tn = dot3(n, in->top);
    if (fabs(tn) <= 1e-6 * nn * norm3(in->top))
        return PZ_ERROR(c, PZ_ERR_INPUT, "the top reference lies in the "
                        "element's plane: top/bottom undefined");
    if (tn < 0) {                      /* clockwise seen from the top */
        if (nv == 4) { perm[1] = 3; perm[3] = 1; }
        else { perm[1] = 2; perm[2] = 1; }
        for (i = 0; i < nv; i++) memcpy(X[i], in->x[perm[i]], sizeof(X[i]));
        elem_normal(nv, X, n, g1);
        nn = norm3(n);
    }
    for (a = 0; a < 3; a++) e3[a] = n[a] / nn;
    tn = dot3(g1, e3);
    for (a = 0; a < 3; a++) e1[a] = g1[a] - tn * e3[a];
    tn = norm3(e1);
    for (a = 0; a < 3; a++) e1[a] /= tn;
    cross3(e3, e1, e2);
    for (a = 0; a < 3; a++) {
        x0[a] = 0;
        for (i = 0; i < nv; i++) x0[a] += X[i][a] / nv;
        R[0][a] = e1[a];
        R[1][a] = e2[a];
        R[2][a] = e3[a];
    }
    for (i = 0; i < nv; i++) {
        double d[3] = {X[i][0] - x0[0], X[i][1] - x0[1], X[i][2] - x0[2]};
        kp->xl[i][0] = dot3(d, e1);
        kp->xl[i][1] = dot3(d, e2);
        h[i] = dot3(d, e3);
        if (fabs(h[i]) > hmax) hmax = fabs(h[i]);
    }
    /* signed area and convexity in the plane (counter-clockwise from top) */
    for (i = 0; i < nv; i++) {
        const double *p0 = kp->xl[i], *p1 = kp->xl[(i + 1) % nv],
                     *p2 = kp->xl[(i + 2) % nv];
        double cr = (p1[0] - p0[0]) * (p2[1] - p1[1])
                    - (p1[1] - p0[1]) * (p2[0] - p1[0]);
        area += 0.5 * (p0[0] * p1[1] - p1[0] * p0[1]);
        if (!(cr > 1e-10 * maxedge * maxedge))
            return PZ_ERROR(c, PZ_ERR_INPUT, "inverted or non-convex element"
                            " (its edges cross or an interior angle is >= "
                            "180 degrees)");
    }
    if (!(area > 1e-10 * maxedge * maxedge))
        return PZ_ERROR(c, PZ_ERR_INPUT, "zero-area element");
    out->warp = hmax / sqrt(area);
    if (out->warp > 0.1)
        return PZ_ERROR(c, PZ_ERR_INPUT, "badly warped element: corner "
                        "height %.3g m above the mean plane, %.3g of its "
                        "size (limit 0.1)", hmax, out->warp);
    /* material reference direction in the plane */
    tn = dot3(in->ref, e3);
    for (a = 0; a < 3; a++) rp[a] = in->ref[a] - tn * e3[a];
    if (norm3(rp) > 1e-3 * norm3(in->ref))
        psi = atan2(dot3(rp, e2), dot3(rp, e1));
    else if (in->ref_any)
        psi = 0;
    else
        return PZ_ERROR(c, PZ_ERR_INPUT, "the material reference direction "
                        "is normal to the element");
    fe_section_abd(in->layer, in->nlayer, psi, A, B, D, S, mm);
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) {
            kp->Cg[i][j] = A[3 * i + j];
            kp->Cg[i][j + 3] = B[3 * i + j];
            kp->Cg[i + 3][j] = B[3 * j + i];
            kp->Cg[i + 3][j + 3] = D[3 * i + j];
        }
    for (i = 0; i < 2; i++)
        for (j = 0; j < 2; j++) kp->Cg[6 + i][6 + j] = S[2 * i + j];
    kp->a66 = A[8];
    kp->m0 = mm[0];
    kp->m1 = mm[1];
    kp->m2 = mm[2];
    gd = in->drill * A[8];             /* Hughes-Brezzi gamma = alpha A66 */
    if (nv == 4) quad_integrate(kp, in, gd);
    else tri_integrate(kp, in, gd);
    /* electrode capacitances (blocked): eps33* A / h */
    memset(out->cap, 0, sizeof(out->cap));
    for (a = 0; a < in->nlayer; a++) {
        const fe_layer *L = &in->layer[a];
        if (L->electrode < 0 || L->mat->type != FE_MAT_PIEZO) continue;
        out->cap[L->electrode] += L->mat->eps33 * area / (L->zt - L->zb);
    }
    /* rigid links to the warped nodes, then to global axes */
    warp_apply(nv, nd, h, kp->K);
    warp_apply(nv, nd, h, kp->M);
    out->ndof = nd;
    to_global(nv, nd, kp->K, R, perm, out->K);
    to_global(nv, nd, kp->M, R, perm, out->M);
    for (a = 0; a < FE_SHELL_MAXEL; a++) {
        double v[NDMAX];
        memset(out->kuv[a], 0, sizeof(out->kuv[a]));
        if (a >= in->nelectrode) continue;
        memcpy(v, kp->kuv[a], sizeof(v));
        for (i = 0; i < nv; i++) {             /* W' kuv */
            v[6 * i + 4] -= h[i] * v[6 * i];
            v[6 * i + 3] += h[i] * v[6 * i + 1];
        }
        for (i = 0; i < 2 * nv; i++) {         /* T' kuv, caller order */
            int b;
            for (b = 0; b < 3; b++) {
                double s = 0;
                int q;
                for (q = 0; q < 3; q++) s += R[q][b] * v[3 * i + q];
                out->kuv[a][6 * perm[i / 2] + 3 * (i % 2) + b] = s;
            }
        }
    }
    for (i = 0; i < 4; i++) out->wnode[i] = 0;
    for (i = 0; i < nv; i++) out->wnode[perm[i]] = kp->wnode[i];
    out->area = area;
    for (a = 0; a < 3; a++) out->normal[a] = e3[a];
    return PZ_OK;
}
