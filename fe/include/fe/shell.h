/* shell.h: materials, layered sections and the shell element kernel.
 *
 * The element (the kernel of the MFEM-like seam: it knows one element, the
 * assembly loop in assembly.c knows the mesh) is a flat, 6-DOF-per-node
 * Reissner-Mindlin shell:
 *   - FE_QUAD4: MITC4, bilinear membrane and bending, transverse shear
 *     assumed by Dvorkin & Bathe (1984, Eng. Comput. 1, 77-88): covariant
 *     shear strains tied at the edge midpoints;
 *   - FE_TRI3:  MITC3 (Lee & Bathe 2004, Comput. Struct. 82, 945-962),
 *     constant-strain membrane;
 *   - drilling rotation: the Hughes-Brezzi (1989, CMAME 72, 105-121)
 *     penalty alpha * A66 * integral (theta_z - omega)^2 dA, omega =
 *     (dv/dx - du/dy) / 2, fully integrated, alpha small (default 0.1,
 *     FE_DRILL_DEFAULT): a rigid in-plane rotation has no energy, no
 *     spurious zero modes.  Results change by < 0.3% for alpha in
 *     [1e-2, 1] (tests/fe/test_verif.c); below 1e-3 the nearly free
 *     drilling rotations of faceted curved shells soften them spuriously;
 *   - warped quadrilaterals: the element is formed on the mean plane and
 *     joined to the nodes by rigid links (u_p = u + theta x (p - x)), so
 *     rigid-body motions of warped elements stay strain free;
 *   - layered section: A, B, D, transverse shear (shear factor 5/6) from
 *     isotropic, orthotropic and piezoelectric plies at an angle from a
 *     reference direction, z measured from the reference surface along the
 *     top normal; offset layers (patches) give B != 0;
 *   - consistent mass with rotary inertia: kinetic energy density
 *     m0 (u^2+v^2+w^2) + 2 m1 (u beta_x + v beta_y) + m2 (beta_x^2 +
 *     beta_y^2) + m2 theta_z^2 (m_k = integral rho z^k dz), so M is positive
 *     definite.
 * Orientation: the top normal is the side of the element on which the
 * caller's 'top' vector points; node order only decides nothing physical
 * (a clockwise element is renumbered internally).
 * Units: SI (m, N, kg, V, C).  Local DOFs per node u v w theta_x theta_y
 * theta_z; beta_x = theta_y, beta_y = -theta_x (rotations of the normal).
 */
#ifndef FE_SHELL_H
#define FE_SHELL_H

#include "core/ctx.h"

#ifdef __cplusplus
extern "C" {
#endif

enum { FE_MAT_ISOTROPIC = 0, FE_MAT_ORTHOTROPIC = 1, FE_MAT_PIEZO = 2 };

typedef struct fe_material {
    int type;        /* FE_MAT_*                                           */
    double E1, E2;   /* Young's moduli along 1 and 2 [Pa]                   */
    double nu12;     /* major Poisson ratio                                 */
    double G12;      /* in-plane shear modulus [Pa]                         */
    double G13, G23; /* transverse shear moduli [Pa]                        */
    double rho;      /* density [kg/m^3]                                    */
    double e31;      /* piezo: plane-stress e31* = d31/(s11E+s12E) [C/m^2]  */
    double eps33;    /* piezo: eps33* = eps33T - 2 d31^2/(s11E+s12E) [F/m]  */
    double d31;      /* piezo: d31 [m/V] (kept for reports)                 */
} fe_material;

/* Isotropic material.  E > 0, -1 < nu < 0.5, rho > 0.  what names the
 * material in messages ("materials.steel").  PZ_ERR_INPUT otherwise. */
int fe_material_isotropic(pz_ctx *c, const char *what, double E, double nu,
                          double rho, fe_material *m);
/* Orthotropic ply (plane stress): E1, E2, G12, G13, G23 > 0, rho > 0,
 * nu12^2 < E1/E2 (positive definite). */
int fe_material_orthotropic(pz_ctx *c, const char *what, double E1,
                            double E2, double nu12, double G12, double G13,
                            double G23, double rho, fe_material *m);
/* Thickness-poled piezoceramic from data-sheet constants (d32 = d31):
 * E = 1/s11E, nu = -s12E/s11E, G = E/(2(1+nu)) for all shears,
 * e31* = d31/(s11E+s12E), eps33* = eps33T - 2 d31^2/(s11E+s12E)
 * (plane-stress reduction, VALIDATION.md).  s11E > 0, -s11E < s12E < 0...
 * checked so that the in-plane compliance is positive definite and
 * eps33* > 0. */
int fe_material_piezo(pz_ctx *c, const char *what, double s11E, double s12E,
                      double d31, double eps33T, double rho, fe_material *m);

/* One ply of an element's section. */
typedef struct fe_layer {
    const fe_material *mat;
    double zb, zt;    /* bottom and top coordinate along the top normal,
                         from the reference surface [m], zt > zb           */
    double angle;     /* ply 1-direction from the reference direction,
                         counter-clockwise seen from the top [rad]         */
    int electrode;    /* >= 0: index of this layer's electrode in the
                         kernel's coupling output; -1: none                */
    double vsign;     /* electroded layer: the field along the poling is
                         -vsign * V / (zt - zb) for an electrode voltage V
                         (outer minus inner electrode: +1 when poled
                         outward, -1 inward)                               */
} fe_layer;

typedef struct fe_shell_in {
    int type;            /* FE_QUAD4 or FE_TRI3                             */
    double x[4][3];      /* node coordinates [m], global                    */
    double top[3];       /* the top normal n satisfies n . top > 0          */
    double ref[3];       /* material reference direction, projected on the
                            element plane                                   */
    int ref_any;         /* 1: ref is only a hint (isotropic section): when
                            it is normal to the element, use the element's
                            own in-plane axis instead of failing            */
    int nlayer;
    const fe_layer *layer;
    int nelectrode;      /* electrodes referenced by layers (<= 4)         */
    double drill;        /* drilling penalty factor alpha (0.1 default)     */
} fe_shell_in;

enum { FE_SHELL_MAXDOF = 24, FE_SHELL_MAXEL = 4 };

#define FE_DRILL_DEFAULT 0.1

typedef struct fe_shell_out {
    int ndof;                       /* 6 * nodes                           */
    double K[FE_SHELL_MAXDOF * FE_SHELL_MAXDOF]; /* stiffness, global axes,
                                       column-major, DOFs node-major in the
                                       caller's node order [N/m, N, N m]    */
    double M[FE_SHELL_MAXDOF * FE_SHELL_MAXDOF]; /* consistent mass         */
    double kuv[FE_SHELL_MAXEL][FE_SHELL_MAXDOF];
                                    /* electrode e: d(enthalpy)/du dV, the
                                       mechanical force of -1 V is kuv[e]
                                       [N/V]; short-circuit charge on the
                                       outer electrode Q = -kuv . u  [C/m]  */
    double cap[FE_SHELL_MAXEL];     /* blocked capacitance eps33* A / h [F] */
    double wnode[4];                /* integral of N_i dA [m^2] (loads)     */
    double area;                    /* [m^2]                                */
    double normal[3];               /* unit top normal                      */
    double warp;                    /* |h| / sqrt(area) of the mean plane   */
} fe_shell_out;

/* Element matrices of one shell element (see the file comment).
 * Returns PZ_ERR_INPUT with a message naming the defect when the element
 * has (nearly) zero area, is inverted or non-convex in its plane, is warped
 * beyond |h|/sqrt(A) = 0.1, when top lies in the element plane, or when the
 * reference direction is normal to it; the caller prefixes the element.
 * Does not allocate. */
int fe_shell_element(pz_ctx *c, const fe_shell_in *in, fe_shell_out *out);

/* Membrane, bending and transverse shear stiffness of the layers for a
 * material frame at angle phi from the local x axis (A, B, D 3x3 row-major
 * in Voigt order xx yy xy; S 2x2 for xz yz), and the mass moments m0 m1
 * m2.  For reports and tests. */
void fe_section_abd(const fe_layer *layer, int nlayer, double phi,
                    double A[9], double B[9], double D[9], double S[4],
                    double m[3]);

#ifdef __cplusplus
}
#endif
#endif /* FE_SHELL_H */
