#!/usr/bin/env python3
"""Closed-loop LQ cost of scipy's gain for oracle/companion in 45 digits.

J = trace(X), X = Acl' X Acl + Q + L' R L, Acl = Phi_d - Gamma_d L, summed by
Stein doubling in mpmath from the stored double matrices.  The value is the
reference of tests/design/test_dare.c (test_companion_cost): the closed loop
of this design is so badly conditioned that a double-precision Lyapunov
solve (oracle/index.yaml cost_of_L = 1.287145919592744e18) is 1.1e-4 off.

Run: python3 tests/data/design/companion_cost_mp.py   (mpmath, numpy, scipy)
Result (mpmath 1.3.0): 1287291434143804182.1194222507806157858951585165
"""
import os
import mpmath as mp
import scipy.io as sio

mp.mp.dps = 45
here = os.path.join(os.path.dirname(os.path.abspath(__file__)),
                    "..", "synthetic", "oracle", "companion")
rd = lambda n: mp.matrix(sio.mmread(os.path.join(here, n + ".mtx")).tolist())
A, B, Q, R, L = rd("Phi_d"), rd("Gamma_d"), rd("Q"), rd("R"), rd("L")
Acl = A - B * L
S = Q + L.T * R * L
F = Acl.T
for j in range(60):
    T = F * S * F.T
    S = S + T
    F = F * F
    if mp.mnorm(T, "f") < mp.mpf(10) ** -40 * mp.mnorm(S, "f"):
        break
print(sum(S[i, i] for i in range(S.rows)))
