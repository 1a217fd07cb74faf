/* gold_internal.h: the tables of "gold" (private to the
 * controller; the values are in gold_data.c).
 *
 * Row i of the state update, in block order (blocks: 0 real pole,
 * 1 normal pair, 2 internal-model resonator whose row 2 uses the new x1,
 * 3 cluster of close eigenvalues; a[i][j] multiplies the block's j-th
 * state):
 *   d = (ka (a[i][0] x0 + a[i][1] x1) + kb (b[i] . y) + kg (g[i] . du)
 *        + 2^(F-1)) >> F
 *   x[i] = sat(x[i] + d)
 * The row exponent F and the group alignments ka, kb, kg = 2^(F - f) are
 * constants in the unrolled step (gold.c).
 * Resonator rows hold e split: a[i][0] = e_hi, a[i][1] = e_lo, e =
 * e_hi 2^15 + e_lo (both multiply the other state of the block).
 * Output m: u = (kc (c[m] . x) + kd (d[m] . y) + 2^(Fu-1)) >> Fu.
 */
#ifndef GOLD_INTERNAL_H
#define GOLD_INTERNAL_H

#include <stdint.h>

#include "gold.h"

#define GOLD_NBLK 3

struct gold_tables {
    uint8_t bkind[GOLD_NBLK];        /* block kind                    */
    uint8_t bstart[GOLD_NBLK];       /* first state of each block     */
    int16_t a[GOLD_NX][2];     /* delta-form state coefficients */
    int16_t b[GOLD_NX][GOLD_NY];  /* y coefficients             */
    int16_t bs[GOLD_NX][GOLD_NY]; /* y coefficients, model held */
    int16_t g[GOLD_NX][GOLD_NU];  /* anti-windup coefficients   */
    int16_t c[GOLD_NU][GOLD_NX];  /* output coefficients        */
    int16_t d[GOLD_NU][GOLD_NY];  /* direct feedthrough         */
    int64_t ulim;                        /* output clamp (signal units)   */
};

extern const struct gold_tables gold_tables;

#endif /* GOLD_INTERNAL_H */
