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
    double mnn[4][4];      /* integral of N_i N_j dA         */
    double zf[FE_SHELL_MAXEL][2]; /* per electrode: sum of vsign e31 and
                                     of vsign e31 z_c over its layers */
} kern;

/* One integration point: shapes N, derivatives dx dy, and the transverse
 * shear rows s[r][i][c] (r = 0: gamma_xz, 1: gamma_yz) on the DOFs
 * c = 0 w, 1 theta_x, 2 theta_y of node i. */
typedef struct gpt {
    double N[4], dx[4], dy[4];
    double s[2][4][3];
} gpt;

/* Add w * (Bg' Cg Bg + gd * bd bd') and the mass and coupling integrals
 * at one point, node block by node block (upper blocks only; the caller
 * mirrors).  Generalized strains of the DOFs of node j, with
 * e_u = (dx, 0, dy) and e_v = (0, dy, dx) (Voigt xx yy xy):
 *   u: eps = e_u;  v: eps = e_v;  theta_y: kappa = e_u (beta_x);
 *   theta_x: kappa = -e_v (beta_y = -theta_x);  w, theta_x, theta_y:
 *   gamma = s[.][j][c];  drilling row bd = (dy/2, -dx/2, N) on
 *   (u, v, theta_z). */
static void add_point(kern *k, const gpt *g, double w, double gd)
{
    int i, j, r, q, nv = k->nv;
    /* per node j: X e_u and X e_v for X = A, B (eps-kappa), B' (kappa-
     * eps), D, and S s_c, all times w */
    double XU[4][4][3], XV[4][4][3], SS[4][3][2];
    for (j = 0; j < nv; j++) {
        double dx = w * g->dx[j], dy = w * g->dy[j];
        int blk;
        for (blk = 0; blk < 4; blk++) {
            int r0 = blk == 0 || blk == 1 ? 0 : 3;   /* row block   */
            int c0 = blk == 0 || blk == 2 ? 0 : 3;   /* column block */
            for (r = 0; r < 3; r++) {
                const double *C = k->Cg[r0 + r] + c0;
                XU[j][blk][r] = C[0] * dx + C[2] * dy;
                XV[j][blk][r] = C[1] * dy + C[2] * dx;
            }
        }
        for (q = 0; q < 3; q++)
            for (r = 0; r < 2; r++)
                SS[j][q][r] = w * (k->Cg[6 + r][6] * g->s[0][j][q] +
                                   k->Cg[6 + r][7] * g->s[1][j][q]);
    }
    for (i = 0; i < nv; i++) {
        double dxi = g->dx[i], dyi = g->dy[i];
        double bdi[3] = {0.5 * dyi, -0.5 * dxi, g->N[i]};
        for (j = i; j < nv; j++) {
            double (*Kb)[NDMAX] = (double (*)[NDMAX])&k->K[6 * i][6 * j];
            double bdj[3] = {0.5 * g->dy[j], -0.5 * g->dx[j], g->N[j]};
            const double *AU = XU[j][0], *AV = XV[j][0];
            const double *BU = XU[j][1], *BV = XV[j][1];
            const double *TU = XU[j][2], *TV = XV[j][2];
            const double *DU = XU[j][3], *DV = XV[j][3];
            double wg = w * gd;
            int a, b;
            static const int dr[3] = {0, 1, 5};
            /* e_u(i) . X = dx X0 + dy X2, e_v(i) . X = dy X1 + dx X2 */
#define EU(X) (dxi * (X)[0] + dyi * (X)[2])
#define EV(X) (dyi * (X)[1] + dxi * (X)[2])
            Kb[0][0] += EU(AU);
            Kb[0][1] += EU(AV);
            Kb[1][0] += EV(AU);
            Kb[1][1] += EV(AV);
            Kb[0][4] += EU(BU);                 /* u_i, theta_y_j */
            Kb[0][3] -= EU(BV);                 /* u_i, theta_x_j */
            Kb[1][4] += EV(BU);
            Kb[1][3] -= EV(BV);
            Kb[4][0] += EU(TU);                 /* theta_y_i, u_j */
            Kb[4][1] += EU(TV);
            Kb[3][0] -= EV(TU);                 /* theta_x_i, u_j */
            Kb[3][1] -= EV(TV);
            Kb[4][4] += EU(DU);
            Kb[4][3] -= EU(DV);
            Kb[3][4] -= EV(DU);
            Kb[3][3] += EV(DV);
#undef EU
#undef EV
            for (a = 0; a < 3; a++)             /* transverse shear */
                for (b = 0; b < 3; b++)
                    Kb[2 + a][2 + b] += g->s[0][i][a] * SS[j][b][0] +
                                        g->s[1][i][a] * SS[j][b][1];
            for (a = 0; a < 3; a++)             /* drilling */
                for (b = 0; b < 3; b++)
                    Kb[dr[a]][dr[b]] += wg * bdi[a] * bdj[b];
            k->mnn[i][j] += w * g->N[i] * g->N[j];
        }
        k->wnode[i] += w * g->N[i];
    }
    /* piezo coupling: vsign e31 (eps_x + eps_y + z_c (kappa_x + kappa_y)):
     * u: dx, v: dy, theta_y: z_c dx, theta_x: -z_c dy */
    for (q = 0; q < FE_SHELL_MAXEL; q++) {
        double f0 = w * k->zf[q][0], f1 = w * k->zf[q][1];
        if (f0 == 0 && f1 == 0) continue;
        for (i = 0; i < nv; i++) {
            k->kuv[q][6 * i + 0] += f0 * g->dx[i];
            k->kuv[q][6 * i + 1] += f0 * g->dy[i];
            k->kuv[q][6 * i + 4] += f1 * g->dx[i];
            k->kuv[q][6 * i + 3] -= f1 * g->dy[i];
        }
    }
}

/* Mirror the upper blocks of K. */
static void finish_kern(kern *k)
{
    int i, j, nd = k->nd;
    for (i = 0; i < nd; i++)
        for (j = 0; j < i; j++) k->K[i][j] = k->K[j][i];
}

/* The consistent mass in global axes, directly: kinetic energy density
 * m0 (u^2+v^2+w^2) + 2 m1 (u beta_x + v beta_y) + m2 (beta_x^2 + beta_y^2
 * + theta_z^2) gives, per node pair with nn = integral N_i N_j dA and
 * N = [n]x (n the unit top normal, global), the blocks
 *   [m0 I, m1 N'; m1 N, m2 I] nn
 * (the local u th_y = m1, v th_x = -m1 pattern is -[e3]x = [e3]x'), and
 * the rigid links to the warped nodes, u_flat = u + h_i N theta, turn it
 * into (N' = -N, N N = n n' - I)
 *   tt = m0 I,  tr = (m0 h_j - m1) N,  rt = (m1 - m0 h_i) N,
 *   rr = m2 I + (m0 h_i h_j - m1 (h_i + h_j)) (I - n n'),
 * times nn; written in the caller's order (perm), column-major. */
static void mass_global(const kern *k, const double *h, const double n[3],
                        const int *perm, double *out)
{
    int i, j, a, b, nd = k->nd, nv = k->nv;
    double Nx[3][3] = {{0, -n[2], n[1]}, {n[2], 0, -n[0]},
                       {-n[1], n[0], 0}};
    memset(out, 0, (size_t)nd * (size_t)nd * sizeof(double));
    for (i = 0; i < nv; i++)
        for (j = 0; j < nv; j++) {
            double nn = i <= j ? k->mnn[i][j] : k->mnn[j][i];
            double tt = k->m0 * nn, tr = (k->m0 * h[j] - k->m1) * nn;
            double rt = (k->m1 - k->m0 * h[i]) * nn, rr = k->m2 * nn;
            double rq = (k->m0 * h[i] * h[j] - k->m1 * (h[i] + h[j])) * nn;
            int I0 = 6 * perm[i], J0 = 6 * perm[j];
            for (a = 0; a < 3; a++)
                for (b = 0; b < 3; b++) {
                    double id = a == b ? 1.0 : 0.0;
                    out[(I0 + a) + (size_t)nd * (J0 + b)] = tt * id;
                    out[(I0 + a) + (size_t)nd * (J0 + 3 + b)] = tr * Nx[a][b];
                    out[(I0 + 3 + a) + (size_t)nd * (J0 + b)] = rt * Nx[a][b];
                    out[(I0 + 3 + a) + (size_t)nd * (J0 + 3 + b)] =
                        rr * id + (rq == 0 ? 0.0 : rq * (id - n[a] * n[b]));
                }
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

/* Covariant transverse shear e_a = w,a + beta . x,a along a natural
 * direction at a point (shapes N, natural derivatives dN): its
 * coefficients on w, theta_x, theta_y of each node (beta_x = theta_y,
 * beta_y = -theta_x). */
static void cov_row(const kern *k, const double *N, const double *dN,
                    double row[4][3])
{
    double xa[2];
    int i;
    geo_der(k, dN, xa);
    for (i = 0; i < k->nv; i++) {
        row[i][0] = dN[i];
        row[i][1] = -N[i] * xa[1];
        row[i][2] = N[i] * xa[0];
    }
}

static void quad_cov(const kern *k, double xi, double eta, int dir,
                     double row[4][3])
{
    double N[4], dxi[4], deta[4];
    quad_shape(xi, eta, N, dxi, deta);
    cov_row(k, N, dir == 0 ? dxi : deta, row);
}

static void quad_integrate(kern *k, double gd)
{
    const double g = 1.0 / sqrt(3.0);
    double rA[4][3], rC[4][3], rB[4][3], rD[4][3];
    int p, i, c;
    /* Dvorkin-Bathe tying points: e_xi at A (0,-1), C (0,1); e_eta at
     * D (-1,0), B (1,0) */
    quad_cov(k, 0, -1, 0, rA);
    quad_cov(k, 0, 1, 0, rC);
    quad_cov(k, -1, 0, 1, rD);
    quad_cov(k, 1, 0, 1, rB);
    for (p = 0; p < 4; p++) {
        double xi = QXI[p] * g, eta = QETA[p] * g;
        double dxi[4], deta[4], xx[2], xe[2], det, ij[2][2];
        gpt G;
        quad_shape(xi, eta, G.N, dxi, deta);
        geo_der(k, dxi, xx);
        geo_der(k, deta, xe);
        det = xx[0] * xe[1] - xx[1] * xe[0];
        /* J = [x,xi y,xi; x,eta y,eta], [N,x; N,y] = J^-1 [N,xi; N,eta] */
        ij[0][0] = xe[1] / det;
        ij[0][1] = -xx[1] / det;
        ij[1][0] = -xe[0] / det;
        ij[1][1] = xx[0] / det;
        for (i = 0; i < 4; i++) {
            G.dx[i] = ij[0][0] * dxi[i] + ij[0][1] * deta[i];
            G.dy[i] = ij[1][0] * dxi[i] + ij[1][1] * deta[i];
            for (c = 0; c < 3; c++) {
                double exi = 0.5 * (1 - eta) * rA[i][c] +
                             0.5 * (1 + eta) * rC[i][c];
                double eet = 0.5 * (1 - xi) * rD[i][c] +
                             0.5 * (1 + xi) * rB[i][c];
                G.s[0][i][c] = ij[0][0] * exi + ij[0][1] * eet;
                G.s[1][i][c] = ij[1][0] * exi + ij[1][1] * eet;
            }
        }
        add_point(k, &G, det, gd);
    }
}

static void tri_cov(const kern *k, double r, double s, int dir,
                    double row[4][3])
{
    double N[3] = {1 - r - s, r, s};
    double dr[3] = {-1, 1, 0}, ds[3] = {-1, 0, 1};
    cov_row(k, N, dir == 0 ? dr : ds, row);
}

static void tri_integrate(kern *k, double gd)
{
    static const double pr[3] = {1.0 / 6, 2.0 / 3, 1.0 / 6};
    static const double ps[3] = {1.0 / 6, 1.0 / 6, 2.0 / 3};
    double r1[4][3], s2[4][3], r3[4][3], s3[4][3], cc[4][3];
    double dr[3] = {-1, 1, 0}, ds[3] = {-1, 0, 1}, xr[2], xs[2], det;
    double ij[2][2], dx[3], dy[3];
    int p, i, c;
    /* MITC3 tying: e_rt at (1/2, 0), e_st at (0, 1/2), both at (1/2, 1/2);
     * c = e_rt(3) - e_rt(1) - e_st(3) + e_st(2) */
    tri_cov(k, 0.5, 0, 0, r1);
    tri_cov(k, 0, 0.5, 1, s2);
    tri_cov(k, 0.5, 0.5, 0, r3);
    tri_cov(k, 0.5, 0.5, 1, s3);
    for (i = 0; i < 3; i++)
        for (c = 0; c < 3; c++)
            cc[i][c] = r3[i][c] - r1[i][c] - s3[i][c] + s2[i][c];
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
        gpt G;
        G.N[0] = 1 - pr[p] - ps[p];
        G.N[1] = pr[p];
        G.N[2] = ps[p];
        for (i = 0; i < 3; i++) {
            G.dx[i] = dx[i];
            G.dy[i] = dy[i];
            for (c = 0; c < 3; c++) {
                double ert = r1[i][c] + cc[i][c] * ps[p]; /* e_rt(1) + c s */
                double est = s2[i][c] - cc[i][c] * pr[p]; /* e_st(2) - c r */
                G.s[0][i][c] = ij[0][0] * ert + ij[0][1] * est;
                G.s[1][i][c] = ij[1][0] * ert + ij[1][1] * est;
            }
        }
        add_point(k, &G, det / 6.0, gd);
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

/* Global block (i,j) of T' A T: R' A_ij R for each 3x3 block of the
 * upper block triangle (A symmetric), mirrored; stored in the caller's
 * order (perm) as column-major out. */
static void to_global(int nv, int nd, double A[NDMAX][NDMAX],
                      double R[3][3], const int *perm, double *out)
{
    int bi, bj, a, b, q;
    for (bi = 0; bi < 2 * nv; bi++)
        for (bj = bi; bj < 2 * nv; bj++) {
            double t[3][3], g[3][3];
            int I0 = 3 * bi, J0 = 3 * bj;
            int gi0 = 6 * perm[bi / 2] + 3 * (bi % 2);
            int gj0 = 6 * perm[bj / 2] + 3 * (bj % 2);
            double d0 = A[I0][J0];
            if (A[I0][J0 + 1] == 0 && A[I0][J0 + 2] == 0 &&
                A[I0 + 1][J0] == 0 && A[I0 + 1][J0 + 2] == 0 &&
                A[I0 + 2][J0] == 0 && A[I0 + 2][J0 + 1] == 0 &&
                A[I0 + 1][J0 + 1] == d0 && A[I0 + 2][J0 + 2] == d0) {
                /* a multiple of the identity (most mass blocks, zero
                 * blocks): R' (d I) R = d I */
                for (a = 0; a < 3; a++)
                    for (b = 0; b < 3; b++) g[a][b] = a == b ? d0 : 0.0;
            } else {
                for (a = 0; a < 3; a++)          /* t = A_ij R */
                    for (b = 0; b < 3; b++)
                        t[a][b] = A[I0 + a][J0] * R[0][b] +
                                  A[I0 + a][J0 + 1] * R[1][b] +
                                  A[I0 + a][J0 + 2] * R[2][b];
                for (a = 0; a < 3; a++)          /* g = R' t */
                    for (b = 0; b < 3; b++) {
                        double s = 0;
                        for (q = 0; q < 3; q++) s += R[q][a] * t[q][b];
                        g[a][b] = s;
                    }
            }
            for (a = 0; a < 3; a++)
                for (b = 0; b < 3; b++) {
                    out[(gi0 + a) + (size_t)nd * (gj0 + b)] = g[a][b];
                    out[(gj0 + b) + (size_t)nd * (gi0 + a)] = g[a][b];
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
    for (a = 0; a < in->nlayer; a++) {      /* piezo coupling factors */
        const fe_layer *L = &in->layer[a];
        double f;
        if (L->electrode < 0 || L->mat->type != FE_MAT_PIEZO) continue;
        f = L->vsign * L->mat->e31;
        kp->zf[L->electrode][0] += f;
        kp->zf[L->electrode][1] += f * 0.5 * (L->zb + L->zt);
    }
    if (nv == 4) quad_integrate(kp, gd);
    else tri_integrate(kp, gd);
    finish_kern(kp);
    /* electrode capacitances (blocked): eps33* A / h */
    memset(out->cap, 0, sizeof(out->cap));
    for (a = 0; a < in->nlayer; a++) {
        const fe_layer *L = &in->layer[a];
        if (L->electrode < 0 || L->mat->type != FE_MAT_PIEZO) continue;
        out->cap[L->electrode] += L->mat->eps33 * area / (L->zt - L->zb);
    }
    /* rigid links to the warped nodes, then to global axes */
    warp_apply(nv, nd, h, kp->K);
    out->ndof = nd;
    to_global(nv, nd, kp->K, R, perm, out->K);
    mass_global(kp, h, e3, perm, out->M);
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
