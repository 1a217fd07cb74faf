#!/usr/bin/env python3
"""Independent scipy results for the paper's order-8 design on the synthetic
model (tests/data/synthetic/reduce, actuator A2R = u5, sensor S2L = y2):
additional dynamics at f1 = 9.573 Hz only, T = 1 ms, Q = I(8), R = 10, in
the rotation-block and the companion (2.4) forms.  Reference of
tests/design/test_design.c (test_paper_designs).

Writes tests/data/design/order8_<form>/{Phi_d,Gamma_d,P,L}.mtx (%.17g) and
prints residuals and cond(P).  Deterministic; needs numpy and scipy.
    python3 tests/data/design/make_oracle.py
Built from the same formulas as docs/design.md: ZOH by scipy.linalg.expm of
the Van Loan block, Phi_d = [Phi 0; Gamma_a C Phi_a], Gamma_d = [Gamma; 0],
P = scipy.linalg.solve_discrete_are(Phi_d, Gamma_d, Q, R),
L = (R + Gd' P Gd)^-1 Gd' P Phi_d.
"""
import os
import numpy as np
import scipy
import scipy.linalg as sl

here = os.path.dirname(os.path.abspath(__file__))
red = os.path.join(here, "..", "synthetic", "reduce")


def rd(p):
    with open(os.path.join(red, p)) as f:
        lines = [l for l in f if not l.startswith("%")]
    m, n = map(int, lines[0].split())
    return np.array([float(x) for x in lines[1:1 + m * n]]).reshape(
        (m, n), order="F")


def wr(path, A, what):
    A = np.atleast_2d(A)
    with open(path, "w") as f:
        f.write("%%MatrixMarket matrix array real general\n")
        f.write("%% %s (scipy %s, make_oracle.py)\n" % (what, scipy.__version__))
        f.write("%d %d\n" % A.shape)
        for v in A.flatten(order="F"):
            f.write("%.17g\n" % (0.0 if v == 0 else v))


A, B, C = rd("A.mtx"), rd("B.mtx")[:, [4]], rd("C.mtx")[[1], :]
T, f1 = 1e-3, 9.573
M = np.zeros((7, 7))
M[:6, :6] = A * T
M[:6, 6:] = B * T
E = sl.expm(M)
Phi, G = E[:6, :6], E[:6, 6:]
t = 2 * np.pi * f1 * T
for form in ("rotation", "companion"):
    if form == "rotation":
        Pa = np.array([[np.cos(t), np.sin(t)], [-np.sin(t), np.cos(t)]])
        Ga = np.array([[0.0], [1.0]])
    else:
        d1, d2 = -2 * np.cos(t), 1.0          # z^2 + d1 z + d2
        Pa = np.array([[-d1, 1.0], [-d2, 0.0]])
        Ga = np.array([[-d1], [-d2]])
    Pd = np.zeros((8, 8))
    Pd[:6, :6] = Phi
    Pd[6:, :6] = Ga @ C
    Pd[6:, 6:] = Pa
    Gd = np.vstack([G, np.zeros((2, 1))])
    Q, R = np.eye(8), 10.0 * np.eye(1)
    P = sl.solve_discrete_are(Pd, Gd, Q, R)
    L = np.linalg.solve(R + Gd.T @ P @ Gd, Gd.T @ P @ Pd)
    res = np.linalg.norm(Pd.T @ P @ Pd - P - Pd.T @ P @ Gd @ L + Q) \
        / np.linalg.norm(P)
    rho = max(abs(np.linalg.eigvals(Pd - Gd @ L)))
    out = os.path.join(here, "order8_" + form)
    os.makedirs(out, exist_ok=True)
    wr(os.path.join(out, "Phi_d.mtx"), Pd, "design model (2.7), order 8")
    wr(os.path.join(out, "Gamma_d.mtx"), Gd, "design model (2.7)")
    wr(os.path.join(out, "P.mtx"), P, "LQ Riccati solution")
    wr(os.path.join(out, "L.mtx"), L, "LQ gain (2.9)")
    print("%s: residual %.3g cond(P) %.3g rho %.15g" % (form, res,
                                                       np.linalg.cond(P), rho))
