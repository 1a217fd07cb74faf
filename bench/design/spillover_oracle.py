#!/usr/bin/env python3
"""spillover_oracle.py: independent (scipy) truth-loop spectral radii for
the design tests (tests/design/test_truth.c, test_stage.c) and the
roll-off study of docs/design.md ("Spillover").

The design of the brief's CONTROLLER FORM (rotation internal model, Q = I,
R = 10, current Kalman estimator) with scipy.linalg.solve_discrete_are,
the truth plant discretized by ZOH (scipy.linalg.expm), the loop closed
with the truth D through the held input (y[k] = C x[k] + D u[k-1]):
    [Phi + G Dc C, G Dc D, G Cc; Dc C, Dc D, Cc; Bc C, Bc D, Ac].
usage: spillover_oracle.py [synthetic | rolloff REDUCE_DIR]
  synthetic: the values the tests use (tests/data/synthetic)
  rolloff:   A2R with S2L and S1R on a funnel reduce/ folder, with a first-
             or second-order low-pass in the design model's input
             (the actuator filter, option (c)), several corner frequencies
Values printed with scipy 1.17.1, numpy 2.4.6 (see the test comments).
"""
import os
import sys

import numpy as np
import scipy.io as sio
import scipy.linalg as sl


def rd(p):
    return np.atleast_2d(sio.mmread(p))


def zoh(A, B, T):
    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n] = A
    M[:n, n:] = B
    E = sl.expm(M * T)
    return E[:n, :n], E[:n, n:]


def design(mats, iu, iy, tones, T=1e-3, R=10.0, Qw=1.0, Rv=1e-6, filt=None,
           companion=False):
    A, B, E, C = mats
    B = B[:, [iu]]
    C = C[[iy], :]
    n = A.shape[0]
    Phi, G = zoh(A, B, T)
    _, Eps = zoh(A, E, T)
    if filt is not None:      # discrete filter (Af, Bf, Cf): plant input Cf xf
        Af, Bf, Cf = filt
        nf = Af.shape[0]
        Phi = np.block([[Phi, G @ Cf], [np.zeros((nf, n)), Af]])
        G = np.vstack([np.zeros((n, 1)), Bf])
        Eps = np.vstack([Eps, np.zeros((nf, Eps.shape[1]))])
        C = np.hstack([C, np.zeros((1, nf))])
    nn = Phi.shape[0]
    s = 2 * len(tones)
    Pa = np.zeros((s, s))
    Ga = np.zeros((s, 1))
    if companion:
        roots = []
        for f in tones:
            z = np.exp(2j * np.pi * f * T)
            roots += [z, np.conj(z)]
        dl = np.real(np.poly(roots))
        Pa[:, 0] = -dl[1:]
        Pa[np.arange(s - 1), np.arange(1, s)] = 1.0
        Ga[:, 0] = -dl[1:]
    else:
        for i, f in enumerate(tones):
            t = 2 * np.pi * f * T
            Pa[2 * i:2 * i + 2, 2 * i:2 * i + 2] = [[np.cos(t), np.sin(t)],
                                                    [-np.sin(t), np.cos(t)]]
            Ga[2 * i + 1, 0] = 1.0
    Pd = np.block([[Phi, np.zeros((nn, s))], [Ga @ C, Pa]])
    Gd = np.vstack([G, np.zeros((s, 1))])
    Rm = np.array([[R]])
    P = sl.solve_discrete_are(Pd, Gd, np.eye(nn + s), Rm)
    L = np.linalg.solve(Rm + Gd.T @ P @ Gd, Gd.T @ P @ Pd)
    M = sl.solve_discrete_are(Phi.T, C.T, Qw * Eps @ Eps.T, np.array([[Rv]]))
    Le = M @ C.T @ np.linalg.inv(C @ M @ C.T + Rv)
    L1, L2 = L[:, :nn], L[:, nn:]
    I = np.eye(nn)
    Cc = np.hstack([-L1 @ (I - Le @ C), -L2])
    Dc = -L1 @ Le
    A0 = np.block([[Phi @ (I - Le @ C), np.zeros((nn, s))],
                   [np.zeros((s, nn)), Pa]])
    B0 = np.vstack([Phi @ Le, Ga])
    Bcu = np.vstack([G, np.zeros((s, 1))])
    Ac, Bc = A0 + Bcu @ Cc, B0 + Bcu @ Dc
    if filt is not None:      # the actuator sees the filter output Cf xf
        Cf = filt[2]
        Lef = Le[n:, :]
        Cv = np.zeros((1, nn + s))
        Cv[:, n:nn] = Cf
        Cv[:, :n] -= Cf @ Lef @ C[:, :n]
        Cc, Dc = Cv, Cf @ Lef
    return Ac, Bc, Cc, Dc


def truth_rho(d, iu, iy, K, T=1e-3):
    Ac, Bc, Cc, Dc = K
    A, B, C = rd(d + '/A.mtx'), rd(d + '/B.mtx')[:, [iu]], rd(d + '/C.mtx')[[iy], :]
    D = rd(d + '/D.mtx')[[iy]][:, [iu]]
    Phi, G = zoh(A, B, T)
    Acl = np.block([[Phi + G @ Dc @ C, G @ Dc @ D, G @ Cc],
                    [Dc @ C, Dc @ D, Cc], [Bc @ C, Bc @ D, Ac]])
    ev = np.linalg.eigvals(Acl)
    k = np.argmax(abs(ev))
    return abs(ev[k]), abs(np.angle(ev[k])) / (2 * np.pi * T)


def load(d):
    return rd(d + '/A.mtx'), rd(d + '/B.mtx'), rd(d + '/E.mtx'), rd(d + '/C.mtx')


def first_modes(mats, k):
    A, B, E, C = mats
    N = A.shape[0] // 2
    idx = list(range(k)) + list(range(N, N + k))
    return A[np.ix_(idx, idx)], B[idx], E[idx], C[:, idx]


TONES = [9.573, 23.333, 31.439]


def synthetic():
    root = os.path.join(os.path.dirname(__file__), '..', '..', 'tests', 'data',
                        'synthetic', 'reduce')
    t = root + '/truth'
    red, tru = load(root), load(t)
    for Rv in (1e-6, 1e-8):
        print('A2R/S2L 3 modes Rv %g: %.10f at %.6f Hz' %
              ((Rv,) + truth_rho(t, 4, 1, design(red, 4, 1, TONES, Rv=Rv))))
    print('A2R/S2L companion Rv 1e-6: %.10f at %.6f Hz' %
          truth_rho(t, 4, 1, design(red, 4, 1, TONES, companion=True)))
    for k in (5, 8):
        print('A2R/S2L first %d truth modes Rv 1e-8: %.10f at %.6f Hz' %
              ((k,) + truth_rho(t, 4, 1, design(first_modes(tru, k), 4, 1,
                                                TONES, Rv=1e-8))))


def rolloff(d):
    t = d + '/truth'
    red = load(d)
    T = 1e-3
    names = {}
    for line in open(d + '/manifest.yaml'):
        line = line.strip()
        if line[:1] in 'uy' and ': "' in line:
            k, v = line.split(': "')
            names[v.split()[0]] = int(k[1:]) - 1
    iu = names['A2R']
    for sname in ('S2L', 'S1R'):
        iy = names[sname]
        for fc in (40, 60, 100, 200):
            a = np.exp(-2 * np.pi * fc * T)
            lp1 = (np.array([[a]]), np.array([[1 - a]]), np.array([[1.0]]))
            w = 2 * np.pi * fc
            Pf, Gf = zoh(np.array([[0, 1], [-w * w, -np.sqrt(2) * w]]),
                         np.array([[0], [w * w]]), T)
            lp2 = (Pf, Gf, np.array([[1.0, 0.0]]))
            for kind, f in (('first-order', lp1), ('second-order', lp2)):
                for Rv in (1e-6, 1e-4, 1e-2):
                    K = design(red, iu, iy, TONES, Rv=Rv, filt=f)
                    rho, fw = truth_rho(t, iu, iy, K)
                    rn, _ = truth_rho(d, iu, iy, K)
                    print('A2R/%s %s %g Hz Rv %g: truth %.6f at %.1f Hz, '
                          'design model %.6f' % (sname, kind, fc, Rv, rho, fw,
                                                 rn))


if __name__ == '__main__':
    if len(sys.argv) > 2 and sys.argv[1] == 'rolloff':
        rolloff(sys.argv[2])
    else:
        synthetic()
