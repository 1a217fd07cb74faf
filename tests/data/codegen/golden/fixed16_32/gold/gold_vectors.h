/* gold_vectors.h: test vectors of "gold" (host-made, from a closed
 * loop of the generator's reference arithmetic with the plant).  Step k:
 * y = vec_y[k], u must equal vec_u[k] (bit-exact in fixed point, within
 * GOLD_VEC_TOL relative to the RMS of u otherwise), then the update is
 * told u_app = vec_uapp[k]. */
#ifndef GOLD_VECTORS_H
#define GOLD_VECTORS_H

#include "gold.h"

#define GOLD_NVEC 40
#define GOLD_VEC_TOL 0.0

extern const gold_sig gold_vec_y[GOLD_NVEC][GOLD_NY];
extern const gold_sig gold_vec_uapp[GOLD_NVEC][GOLD_NU];
extern const gold_sig gold_vec_u[GOLD_NVEC][GOLD_NU];

#endif /* GOLD_VECTORS_H */
