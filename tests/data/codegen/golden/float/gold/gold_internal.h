/* gold_internal.h: the tables of "gold" (private to the
 * controller; the values are in gold_data.c).
 *
 * Row i of the state update, in block order (blocks: 0 real pole,
 * 1 normal pair, 2 internal-model resonator whose row 2 uses the new x1,
 * 3 cluster of close eigenvalues; a[i][j] multiplies the block's j-th
 * state):
 *   x[i] = sat(x[i] + a[i][0] x0 + a[i][1] x1 + b[i] . y + g[i] . du)
 * Output m: u = c[m] . x + d[m] . y, clamped to +-ulim.
 */
#ifndef GOLD_INTERNAL_H
#define GOLD_INTERNAL_H

#include <stdint.h>

#include "gold.h"

#define GOLD_NBLK 3

struct gold_tables {
    uint8_t bkind[GOLD_NBLK];        /* block kind                    */
    uint8_t bstart[GOLD_NBLK];       /* first state of each block     */
    float a[GOLD_NX][2];     /* delta-form state coefficients */
    float b[GOLD_NX][GOLD_NY];  /* y coefficients             */
    float bs[GOLD_NX][GOLD_NY]; /* y coefficients, model held */
    float g[GOLD_NX][GOLD_NU];  /* anti-windup coefficients   */
    float c[GOLD_NU][GOLD_NX];  /* output coefficients        */
    float d[GOLD_NU][GOLD_NY];  /* direct feedthrough         */
    float ulim;                       /* output clamp (fraction of FS) */
};

extern const struct gold_tables gold_tables;

#endif /* GOLD_INTERNAL_H */
