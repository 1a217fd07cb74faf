#!/usr/bin/env python3
"""make_design.py: the synthetic model's controller at other sample times,
for the codegen tests (10 kHz: FIXEDPOINT.md's hard case).

Reads tests/data/synthetic/reduce/ (A B E C), takes the same channels and
weights as tests/data/synthetic/generate.py (A2R, S2L, Q = I, R = 10,
Qw = 1, Rv = 1e-6, rotation-block internal model of the three tones) and
writes, per sample time (and for one tone only: order 8), a design folder in the brief's CONTROLLER FORM:
Phi Gamma Eps Ac Bc Cc Dc Bcu .mtx and a manifest.yaml whose 'data' has
T, frequencies, sensors, actuators, partition and tones (no 'files'
hashes: the codegen tests read the folder directly).

    python3 tests/codegen/make_design.py            # writes synthetic_10k/
    python3 tests/codegen/make_design.py --check    # T = 1 ms: compare with
                                                    # the synthetic design/
Needs numpy and scipy.  Deterministic.
"""
import os
import sys

import numpy as np
import scipy.io
import scipy.linalg as sla

HERE = os.path.dirname(os.path.abspath(__file__))
SYN = os.path.join(HERE, "..", "data", "synthetic")
OUT = os.path.join(HERE, "..", "data", "codegen")
F3 = [9.573, 23.333, 31.439]
IA, IS = [4], [1]      # A2R (u5), S2L (y2)
ACT = ["A1L", "A2L", "A3L", "A1R", "A2R", "A3R"]
SEN = ["S1L", "S2L", "S3L", "S1R", "S2R", "S3R"]


def mtx(path, a, comment):
    a = np.atleast_2d(np.asarray(a, dtype=float))
    with open(path, "w") as f:
        f.write("%%MatrixMarket matrix array real general\n")
        f.write("%% %s\n%d %d\n" % (comment, a.shape[0], a.shape[1]))
        for v in a.T.reshape(-1):
            v = float(v)
            f.write("%s\n" % ("0" if v == 0 else "%.17g" % v))


def design(T, F3=F3, IA=IA, IS=IS):
    rd = lambda n: np.asarray(scipy.io.mmread(os.path.join(SYN, "reduce", n + ".mtx")), float)
    A, B, E, C = rd("A"), rd("B"), rd("E"), rd("C")
    Bu, Cy = B[:, IA], C[IS, :]
    n, nu, ny = A.shape[0], len(IA), len(IS)
    M = np.zeros((n + nu + 1, n + nu + 1))
    M[:n, :n] = A
    M[:n, n:] = np.hstack([Bu, E])
    X = sla.expm(M * T)
    Phi, Gam, Eps = X[:n, :n], X[:n, n:n + nu], X[:n, [n + nu]]
    s = len(F3) * ny           # blocks output-major, as (2.5)
    Pa = np.zeros((2 * s, 2 * s))
    Ga = np.zeros((2 * s, ny))
    th = []
    for o in range(ny):
        for i, f in enumerate(F3):
            k = o * len(F3) + i
            t = 2 * np.pi * f * T
            th.append(t)
            Pa[2 * k:2 * k + 2, 2 * k:2 * k + 2] = [[np.cos(t), np.sin(t)], [-np.sin(t), np.cos(t)]]
            Ga[2 * k + 1, o] = 1.0
    nd = n + 2 * s
    Phid = np.block([[Phi, np.zeros((n, 2 * s))], [Ga @ Cy, Pa]])
    Gamd = np.vstack([Gam, np.zeros((2 * s, nu))])
    R = 10.0 * np.eye(nu)
    P = sla.solve_discrete_are(Phid, Gamd, np.eye(nd), R)
    L = np.linalg.solve(R + Gamd.T @ P @ Gamd, Gamd.T @ P @ Phid)
    Rv = 1e-6 * np.eye(ny)
    Mk = sla.solve_discrete_are(Phi.T, Cy.T, Eps @ Eps.T, Rv)
    Lest = Mk @ Cy.T @ np.linalg.inv(Cy @ Mk @ Cy.T + Rv)
    L1, L2 = L[:, :n], L[:, n:]
    Ik = np.eye(n) - Lest @ Cy
    Cc = np.hstack([-L1 @ Ik, -L2])
    Dc = -L1 @ Lest
    A0 = np.block([[Phi @ Ik, np.zeros((n, 2 * s))], [np.zeros((2 * s, n)), Pa]])
    B0 = np.vstack([Phi @ Lest, Ga])
    Bcu = np.vstack([Gam, np.zeros((2 * s, nu))])
    Ac = A0 + Bcu @ Cc
    Bc = B0 + Bcu @ Dc
    Acl = np.block([[Phi + Gam @ Dc @ Cy, Gam @ Cc], [Bc @ Cy, Ac]])
    rho = max(abs(np.linalg.eigvals(Acl)))
    assert rho < 1.0, rho
    return dict(Phi=Phi, Gamma=Gam, Eps=Eps, Ac=Ac, Bc=Bc, Cc=Cc, Dc=Dc, Bcu=Bcu), th, rho


def write(folder, T, F3=F3, IA=IA, IS=IS):
    mats, th, rho = design(T, F3, IA, IS)
    ny = len(IS)
    os.makedirs(folder, exist_ok=True)
    for k, v in mats.items():
        mtx(os.path.join(folder, k + ".mtx"), v, "%s, synthetic A2R/S2L, T = %g s "
            "(tests/codegen/make_design.py)" % (k, T))
    with open(os.path.join(folder, "manifest.yaml"), "w") as f:
        f.write("piezoshell_manifest: 1\nstage: design\ncase: synthetic_%gHz\n" % (1 / T))
        f.write("tool: {version: 0.1.0, build_id: codegen-make-design-py}\n")
        f.write("data:\n  T: %.17g\n  frequencies: [%s]\n" % (T, ", ".join(map(str, F3))))
        f.write("  internal_model: rotation\n  actuators: [%s]\n  sensors: [%s]\n"
                % (", ".join(ACT[i] for i in IA), ", ".join(SEN[i] for i in IS)))
        f.write("  inputs: {%s}\n" % ", ".join('y%d: "%s [V]"' % (k + 1, SEN[i])
                                              for k, i in enumerate(IS)))
        f.write("  outputs: {%s}\n" % ", ".join('u%d: "%s [V]"' % (k + 1, ACT[i])
                                               for k, i in enumerate(IA)))
        nc = 6 + 2 * len(F3) * ny
        f.write("  nx_plant: 6\n  nx_ctrl: %d\n" % nc)
        f.write("  partition: {estimator: [0, 6], internal_model: [6, %d]}\n" % nc)
        f.write("  tones: [%s]\n" % ", ".join(
            "{freq_hz: %s, theta: %.17g, output: %d, states: [%d, %d]}"
            % (F3[k % len(F3)], th[k], k // len(F3) + 1, 6 + 2 * k, 7 + 2 * k)
            for k in range(len(th))))
        f.write("  closed_loop_radius: %.17g\n" % rho)
    print("%s: T = %g, closed-loop radius %.12f" % (folder, T, rho))


if __name__ == "__main__":
    if "--check" in sys.argv:
        mats, th, rho = design(1e-3)
        ref = np.asarray(scipy.io.mmread(os.path.join(SYN, "design", "Ac.mtx")), float)
        d = np.max(np.abs(mats["Ac"] - ref)) / np.max(np.abs(ref))
        print("T = 1 ms: max |Ac - synthetic Ac| / max |Ac| = %.3g" % d)
        sys.exit(0 if d < 1e-8 else 1)
    write(os.path.join(OUT, "synthetic_10k"), 1e-4)
    # order 8 (one tone), as the funnel's order-8 design
    write(os.path.join(OUT, "order8_1k"), 1e-3, [9.573])
    write(os.path.join(OUT, "order8_10k"), 1e-4, [9.573])
    # two channels (A2R, A1L; S2L, S1L): the MIMO code paths, order 18
    write(os.path.join(OUT, "mimo_1k"), 1e-3, F3, [4, 0], [1, 0])
