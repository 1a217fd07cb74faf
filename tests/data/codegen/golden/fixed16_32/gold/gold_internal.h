/* gold_internal.h: the tables of "gold" (private to the
 * controller; the values are in gold_data.c).
 *
 * Row i of the state update, in block order (blocks: 0 real pole,
 * 1 normal pair, 2 internal-model resonator whose row 2 uses the new x1):
 *   d = (ka[i] (a[i][0] x0 + a[i][1] x1) + kb[i] (b[i] . y)
 *        + kg[i] (g[i] . du) + 2^(F[i]-1)) >> F[i]
 *   x[i] = sat(x[i] + d)
 * ka, kb, kg are the powers of two 2^(F - f) that align the groups.
 * Resonator rows hold e split: a[i][0] = e_hi, a[i][1] = e_lo, e =
 * e_hi 2^15 + e_lo (both multiply the other state of the block).
 * Output m: u = (kc[m] (c[m] . x) + kd[m] (d[m] . y) + 2^(Fu[m]-1)) >> Fu[m].
 */
#ifndef GOLD_INTERNAL_H
#define GOLD_INTERNAL_H

#include <stdint.h>

#include "gold.h"

#define GOLD_NBLK 3

struct gold_tables {
    uint8_t bkind[GOLD_NBLK];        /* block kind                    */
    uint8_t bstart[GOLD_NBLK];       /* first state of each block     */
    int16_t a[GOLD_NX][2];          /* delta-form state coefficients */
    int16_t b[GOLD_NX][GOLD_NY];  /* y coefficients             */
    int16_t g[GOLD_NX][GOLD_NU];  /* anti-windup coefficients   */
    int16_t c[GOLD_NU][GOLD_NX];  /* output coefficients        */
    int16_t d[GOLD_NU][GOLD_NY];  /* direct feedthrough         */
    int64_t ka[GOLD_NX];             /* group alignment 2^(F - fa)    */
    int64_t kb[GOLD_NX];
    int64_t kg[GOLD_NX];
    uint8_t F[GOLD_NX];              /* row exponent (>= 1)           */
    int64_t kc[GOLD_NU];
    int64_t kd[GOLD_NU];
    uint8_t Fu[GOLD_NU];
    int64_t ulim;                        /* output clamp (signal units)   */
};

extern const struct gold_tables gold_tables;

#endif /* GOLD_INTERNAL_H */
