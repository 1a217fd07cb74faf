#!/usr/bin/env python3
"""shellmodel.py: a 6-DOF-per-node, shell-like sparse K and M for the
reduce benchmark (until fe exports the refined funnel).

The model is a cantilevered square panel discretised as a grillage of 3D
Euler-Bernoulli beams (12 x 12 element stiffness and consistent mass with
torsional rotary inertia, Przemieniecki, "Theory of Matrix Structural
Analysis", 1968, ch. 5 and 11) along the x and y grid lines and both
diagonals of every cell, so that each node couples with its 8 neighbours as
in a quadrilateral shell mesh, with 6 DOF per node (ux uy uz rx ry rz).
The edge x = 0 is clamped.  Units SI: a 1 m x 1 m GFRP-like panel 3 mm
thick, E = 20 GPa, rho = 1900 kg/m^3 (beam sections chosen as strips of the
plate).  Writes K.mtx and M.mtx (coordinate real symmetric, lower triangle,
%.17g) with scipy.io.mmwrite.

usage: shellmodel.py --dof 100000 --out DIR [--free]
"""
import argparse
import math
import os

import numpy as np
import scipy.io
import scipy.sparse as sp


def beam_kl_ml(E, G, A, Iy, Iz, J, rho, L):
    """Local 12x12 stiffness and consistent mass of a 3D beam along x."""
    k = np.zeros((12, 12))
    m = np.zeros((12, 12))
    # axial u: dofs 0, 6
    a = E * A / L
    k[np.ix_([0, 6], [0, 6])] += a * np.array([[1, -1], [-1, 1]])
    # torsion rx: dofs 3, 9
    t = G * J / L
    k[np.ix_([3, 9], [3, 9])] += t * np.array([[1, -1], [-1, 1]])
    # bending in xy (v, rz): dofs 1, 5, 7, 11, with Iz
    def bend(I, sgn):
        c = E * I / L**3
        return c * np.array([[12, sgn * 6 * L, -12, sgn * 6 * L],
                             [sgn * 6 * L, 4 * L * L, -sgn * 6 * L, 2 * L * L],
                             [-12, -sgn * 6 * L, 12, -sgn * 6 * L],
                             [sgn * 6 * L, 2 * L * L, -sgn * 6 * L, 4 * L * L]])
    k[np.ix_([1, 5, 7, 11], [1, 5, 7, 11])] += bend(Iz, 1)
    # bending in xz (w, ry): dofs 2, 4, 8, 10, with Iy (ry = -dw/dx)
    k[np.ix_([2, 4, 8, 10], [2, 4, 8, 10])] += bend(Iy, -1)
    # consistent mass
    mu = rho * A * L
    m[np.ix_([0, 6], [0, 6])] += mu / 6 * np.array([[2, 1], [1, 2]])
    ip = rho * (Iy + Iz) * L
    m[np.ix_([3, 9], [3, 9])] += ip / 6 * np.array([[2, 1], [1, 2]])
    def bmass(sgn):
        return mu / 420 * np.array(
            [[156, sgn * 22 * L, 54, -sgn * 13 * L],
             [sgn * 22 * L, 4 * L * L, sgn * 13 * L, -3 * L * L],
             [54, sgn * 13 * L, 156, -sgn * 22 * L],
             [-sgn * 13 * L, -3 * L * L, -sgn * 22 * L, 4 * L * L]])
    m[np.ix_([1, 5, 7, 11], [1, 5, 7, 11])] += bmass(1)
    m[np.ix_([2, 4, 8, 10], [2, 4, 8, 10])] += bmass(-1)
    return k, m


def build(nside, E=20e9, nu=0.3, rho=1900.0, h=3e-3, size=1.0, clamp=True):
    G = E / (2 * (1 + nu))
    dx = size / (nside - 1)
    nn = nside * nside
    idx = np.arange(nn).reshape(nside, nside)      # idx[i, j]: x = i dx, y = j dx
    elems = []
    for (di, dj, wfac) in [(1, 0, 1.0), (0, 1, 1.0), (1, 1, 0.25), (1, -1, 0.25)]:
        i0 = np.arange(max(0, -di), nside - max(0, di))
        j0 = np.arange(max(0, -dj), nside - max(0, dj))
        I, Jg = np.meshgrid(i0, j0, indexing="ij")
        a = idx[I, Jg].ravel()
        b = idx[I + di, Jg + dj].ravel()
        elems.append((a, b, di, dj, wfac))
    rows, cols, kv, mv = [], [], [], []
    for (a, b, di, dj, wfac) in elems:
        L = dx * math.hypot(di, dj)
        w = dx * wfac                                # strip width
        A = w * h
        Iy = w * h**3 / 12                           # out-of-plane bending
        Iz = h * w**3 / 12                           # in-plane bending
        J = w * h**3 / 3
        kl, ml = beam_kl_ml(E, G, A, Iy, Iz, J, rho * 0.5, L)
        c, s = di / math.hypot(di, dj), dj / math.hypot(di, dj)
        R = np.array([[c, s, 0], [-s, c, 0], [0, 0, 1.0]])
        T = np.kron(np.eye(4), R)
        kg = T.T @ kl @ T
        mg = T.T @ ml @ T
        dofs = np.concatenate([6 * a[:, None] + np.arange(6), 6 * b[:, None] + np.arange(6)], axis=1)
        r = np.repeat(dofs, 12, axis=1).ravel()
        cc = np.tile(dofs, (1, 12)).ravel()
        rows.append(r)
        cols.append(cc)
        kv.append(np.tile(kg.ravel(), len(a)))
        mv.append(np.tile(mg.ravel(), len(a)))
    n = 6 * nn
    rows = np.concatenate(rows)
    cols = np.concatenate(cols)
    K = sp.csc_matrix((np.concatenate(kv), (rows, cols)), shape=(n, n))
    M = sp.csc_matrix((np.concatenate(mv), (rows, cols)), shape=(n, n))
    # drilling (rz) stiffness is tiny in a shell; the in-plane beams give it
    # clamp x = 0
    fixed = np.concatenate([6 * idx[0, :, None] + np.arange(6)]).ravel()
    if not clamp:
        fixed = np.zeros(0, dtype=int)
    free = np.setdiff1d(np.arange(n), fixed)
    K = K[free][:, free]
    M = M[free][:, free]
    K = 0.5 * (K + K.T)
    M = 0.5 * (M + M.T)
    return K.tocsc(), M.tocsc()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--dof", type=int, default=100000)
    ap.add_argument("--out", required=True)
    ap.add_argument("--free", action="store_true", help="no clamp (6 rigid-body modes)")
    a = ap.parse_args()
    nside = max(3, int(round(math.sqrt(a.dof / 6.0 + 0.25))) + 0)
    K, M = build(nside, clamp=not a.free)
    os.makedirs(a.out, exist_ok=True)
    scipy.io.mmwrite(os.path.join(a.out, "K.mtx"), sp.tril(K).tocoo(), symmetry="symmetric", precision=17)
    scipy.io.mmwrite(os.path.join(a.out, "M.mtx"), sp.tril(M).tocoo(), symmetry="symmetric", precision=17)
    print(K.shape[0])


if __name__ == "__main__":
    main()
