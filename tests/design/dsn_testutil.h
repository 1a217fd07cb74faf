/* dsn_testutil.h: helpers of the design tests -- reading oracle matrices
 * from the source tree, relative differences, and the synthetic plant of
 * tests/data/synthetic/reduce (A2R -> S2L by default). */
#ifndef DSN_TESTUTIL_H
#define DSN_TESTUTIL_H

#include "core/ctx.h"
#include "core/dense.h"

#define PI 3.14159265358979323846

/* Read tests/data/<rel> (dense Matrix Market); fails the test on error. */
pz_mat *dt_load(pz_ctx *c, const char *rel);
/* ||A - B||_F / ||B||_F */
double dt_reldiff(const pz_mat *A, const pz_mat *B);

/* The synthetic continuous plant restricted to actuator column iu and
 * sensor row iy (0-based; A2R = 4, S2L = 1), with the shaker column. */
typedef struct dt_plant {
    pz_mat *A, *B, *E, *C;
} dt_plant;
void dt_plant_load(pz_ctx *c, int iu, int iy, dt_plant *p);
void dt_plant_free(pz_ctx *c, dt_plant *p);

#endif
