#!/usr/bin/env python3
"""Independent margins of the synthetic design (tests/data/synthetic/design,
A2R -> S2L, T = 1 ms), the reference of tests/design/test_design.c
(test_margins).

Loop at the plant input, negative-feedback convention: Lo(z) = -K(z) P(z),
P = C (zI - Phi)^-1 Gamma, K = Cc (zI - Ac)^-1 Bc + Dc, z = e^{j 2 pi f T}.
On a dense logarithmic grid (2e5 points, 0.01 Hz .. 0.999 Nyquist) with
local refinement (scipy.optimize): the balanced disk margin
alpha = 1 / max |1/(1 + Lo) - 1/2| (Seiler et al. 2020), the phase margin
at |Lo| = 1 (smallest |PM|), the gain margins at the -180 degree crossings.

Run: python3 tests/data/design/margins.py   (numpy, scipy)
"""
import os
import numpy as np
from scipy.optimize import brentq, minimize_scalar

here = os.path.dirname(os.path.abspath(__file__))
syn = os.path.join(here, "..", "synthetic")


def rd(p):
    with open(os.path.join(syn, p)) as f:
        lines = [l for l in f if not l.startswith("%")]
    m, n = map(int, lines[0].split())
    return np.array([float(x) for x in lines[1:1 + m * n]]).reshape(
        (m, n), order="F")


Phi, G = rd("design/Phi.mtx"), rd("design/Gamma.mtx")
C = rd("reduce/C.mtx")[[1], :]
Ac, Bc, Cc, Dc = (rd("design/%s.mtx" % k) for k in ("Ac", "Bc", "Cc", "Dc"))
T = 1e-3


def lo(f):
    z = np.exp(2j * np.pi * f * T)
    P = C @ np.linalg.solve(z * np.eye(6) - Phi, G)
    K = Cc @ np.linalg.solve(z * np.eye(12) - Ac, Bc) + Dc
    return -(K @ P)[0, 0]


def dm(f):
    return abs(1.0 / (1.0 + lo(f)) - 0.5)


f = np.logspace(-2, np.log10(0.999 * 500), 200000)
L = np.array([lo(x) for x in f])
s = np.abs(1.0 / (1.0 + L) - 0.5)
k = int(np.argmax(s))
r = minimize_scalar(lambda x: -dm(x), bounds=(f[k - 1], f[k + 1]),
                    method="bounded", options={"xatol": 1e-12})
alpha = 1.0 / dm(r.x)
print("disk_alpha %.12g at %.9g Hz" % (alpha, r.x))
pms = []
for i in range(len(f) - 1):
    if (abs(L[i]) - 1) * (abs(L[i + 1]) - 1) < 0:
        fz = brentq(lambda x: abs(lo(x)) - 1, f[i], f[i + 1], xtol=1e-14)
        pms.append((np.degrees(np.angle(-lo(fz))), fz))
pm = min(pms, key=lambda p: abs(p[0]))
print("phase_margin %.9g deg at %.9g Hz (%d crossings)" % (pm[0], pm[1],
                                                          len(pms)))
tones = [9.573, 23.333, 31.439]
gms = []
for i in range(len(f) - 1):
    if any(f[i] <= t <= f[i + 1] for t in tones):
        continue        # Im Lo changes sign through the internal-model pole
    if L[i].imag * L[i + 1].imag < 0 and (L[i].real < 0 or L[i + 1].real < 0):
        fz = brentq(lambda x: lo(x).imag, f[i], f[i + 1], xtol=1e-14)
        v = lo(fz)
        if v.real < 0 and abs(v) < 1e6:
            gms.append((-20 * np.log10(abs(v)), fz))
up = [g for g in gms if g[0] > 0]
dn = [g for g in gms if g[0] <= 0]
if up:
    print("gain_margin_up %.9g dB at %.9g Hz" % min(up))
if dn:
    print("gain_margin_down %.9g dB at %.9g Hz" % max(dn))
