/* fe_verif.h: the published verification cases, shared by the tests that
 * run the coarse meshes (make test) and the finest ones (label long).
 * Sources of the reference values are in fe_verif.c and VALIDATION.md. */
#ifndef FE_VERIF_H
#define FE_VERIF_H

#include "core/ctx.h"

/* drill <= 0: the default Hughes-Brezzi factor. */
/* Scordelis-Lo roof, quarter model with n x n quads (tri: triangles):
 * vertical displacement magnitude at the midpoint of the free edge. */
int fe_verif_scordelis(pz_ctx *c, int n, int tri, double drill, double *w);
/* Pinched cylinder with diaphragms, one-eighth model with n x n quads:
 * radial displacement under the load (P = 1). */
int fe_verif_pinched(pz_ctx *c, int n, double *w);
/* NAFEMS FV12 free square plate, n x n quads: the first nf flexible
 * frequencies [Hz] (after the six rigid-body modes). */
int fe_verif_fv12(pz_ctx *c, int n, int nf, double *f);
/* Clamped-clamped cylinder, one-eighth model (symmetric planes), nt x nl
 * quads: fundamental frequency [Hz]. */
int fe_verif_clamped_cyl(pz_ctx *c, int nt, int nl, double drill,
                         double *f);

/* Its torsion mode (antisymmetric planes): frequency [Hz]. */
int fe_verif_cyl_torsion(pz_ctx *c, int nt, int nl, double *f);

#define FE_REF_SCORDELIS 0.3024
#define FE_REF_PINCHED 1.8248e-5
#define FE_REF_CLAMPED_CYL 1701.0
#define FE_REF_CYL_TORSION 3926.0
extern const double fe_ref_fv12[6];

#endif
