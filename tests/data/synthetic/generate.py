#!/usr/bin/env python3
"""Generate the synthetic reduced model, its scipy design and the oracle sets.

    python3 tests/data/synthetic/generate.py [all|model|oracle]

  model   writes reduce/ (with reduce/truth/) and design/ next to this script
  oracle  writes oracle/ (independent DARE / expm reference sets)
  all     both (default)

Everything is deterministic: fixed coefficients (README.md documents each one
and its reason), a fixed seed for the random oracle systems, one BLAS thread.
Every check fails the script with exit status 1.  Matrices are written by the
writer below (Matrix Market "array real general", column-major, '%.17g'),
not by scipy.io.mmwrite, whose number format does not round-trip.

Equation numbers refer to the paper (/work/shared/seed/000_27099004c9c8edec.txt);
the controller form is the one of the team brief ("THE CONTROLLER FORM").
"""
import os
import sys

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import scipy  # noqa: E402
import scipy.io  # noqa: E402
import scipy.linalg as sla  # noqa: E402
import xxhash  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
SCRIPT = os.path.abspath(__file__)
BUILD_ID = "synthetic-generate-py"   # fixed string: no piezoshell binary made these
VERSION = "0.1.0"

FAILED = []


def check(ok, what):
    """Record a check; the script exits 1 at the end if any failed."""
    status = "ok  " if ok else "FAIL"
    print("  [%s] %s" % (status, what))
    if not ok:
        FAILED.append(what)


# --------------------------------------------------------------------------
# writers
# --------------------------------------------------------------------------

def fmt17(x):
    x = float(x) + 0.0          # -0.0 -> 0.0
    if not np.isfinite(x):
        raise ValueError("non-finite value")
    return "%.17g" % x


def write_mtx(path, a, comment):
    """Dense Matrix Market 'array real general', column-major, %.17g."""
    a = np.asarray(a, dtype=float)
    if a.ndim == 1:
        a = a.reshape(-1, 1)
    m, n = a.shape
    lines = ["%%MatrixMarket matrix array real general",
             "% " + comment,
             "%d %d" % (m, n)]
    for j in range(n):
        for i in range(m):
            lines.append(fmt17(a[i, j]))
    data = ("\n".join(lines) + "\n").encode("ascii")
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "wb") as f:
        f.write(data)
    back = np.asarray(scipy.io.mmread(path), dtype=float).reshape(m, n)
    if not np.array_equal(back, a + 0.0):
        check(False, "read back %s exactly" % path)


def yfloat(x):
    """Shortest round-trip float, valid as a YAML 1.1 and 1.2 float."""
    x = float(x) + 0.0
    s = repr(x)
    if "e" in s and "." not in s.split("e")[0]:
        m, e = s.split("e")
        s = m + ".0e" + e
    if "e" not in s and "." not in s and "inf" not in s and "nan" not in s:
        s += ".0"
    return s


def yscalar(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, np.integer)):
        return "%d" % v
    if isinstance(v, (float, np.floating)):
        return yfloat(v)
    if isinstance(v, str):
        return v
    raise TypeError(type(v))


def yflow(v):
    """Flow-style YAML of nested lists/dicts of scalars (dict order kept)."""
    if isinstance(v, dict):
        return "{" + ", ".join("%s: %s" % (k, yflow(x)) for k, x in v.items()) + "}"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(yflow(x) for x in v) + "]"
    return yscalar(v)


def q(s):
    return '"' + s + '"'


def yblock(d, indent=0):
    """Block mapping at the top, flow style for leaves (lists, small maps)."""
    out = []
    pad = " " * indent
    for k, v in d.items():
        if isinstance(v, dict) and v and getattr(v, "block", False):
            out.append("%s%s:" % (pad, k))
            out.extend(yblock(v, indent + 2))
        else:
            out.append("%s%s: %s" % (pad, k, yflow(v)))
    return out


class B(dict):
    """A mapping written in block style."""
    block = True


def xxh3_bytes(b):
    return xxhash.xxh3_64_hexdigest(b)


def xxh3_file(path):
    with open(path, "rb") as f:
        return xxh3_bytes(f.read())


def write_manifest(folder, stage, upstream, data):
    """manifest.yaml in the brief's format, listing every other file."""
    files = B()
    for root, _dirs, names in os.walk(folder):
        for name in names:
            p = os.path.join(root, name)
            rel = os.path.relpath(p, folder)
            if rel == "manifest.yaml":
                continue
            files[rel] = None
    for rel in sorted(files):
        p = os.path.join(folder, rel)
        with open(p, "rb") as f:
            b = f.read()
        files[rel] = {"xxh3": q(xxh3_bytes(b)), "bytes": len(b)}
    ordered = B()
    for rel in sorted(files):
        ordered[rel] = files[rel]
    man = B()
    man["piezoshell_manifest"] = 1
    man["stage"] = stage
    man["case"] = "synthetic"
    man["tool"] = {"version": VERSION, "build_id": BUILD_ID}
    man["inputs"] = B(build_id=BUILD_ID, sections={}, overrides=[],
                      files={"generate.py": q(xxh3_file(SCRIPT))},
                      upstream=upstream)
    man["files"] = ordered
    man["data"] = data
    text = "\n".join(yblock(man)) + "\n"
    with open(os.path.join(folder, "manifest.yaml"), "wb") as f:
        f.write(text.encode("ascii"))


def write_yaml(path, d, header):
    text = "".join("# " + h + "\n" for h in header) + "\n".join(yblock(d)) + "\n"
    with open(path, "wb") as f:
        f.write(text.encode("ascii"))


# --------------------------------------------------------------------------
# the synthetic model (coefficients documented in README.md)
# --------------------------------------------------------------------------

ACT = ["A1L", "A2L", "A3L", "A1R", "A2R", "A3R"]
SEN = ["S1L", "S2L", "S3L", "S1R", "S2R", "S3R"]
MEAS = ["P1", "P2", "P3"]

# the three controlled modes (design model and first three truth modes)
F3 = [9.573, 23.333, 31.439]                  # Hz (the funnel tones)
ZETA3 = [0.01, 0.01, 0.01]
# actuator modal force per volt, phi_i' b_c [N/V]: rows modes 1..3,
# columns A1L A2L A3L A1R A2R A3R
BZ3 = [[0.022, 0.031, 0.012, 0.019, 0.040, 0.009],
       [-0.028, 0.006, 0.024, 0.026, -0.035, -0.014],
       [0.011, -0.027, 0.033, -0.017, 0.030, 0.021]]
# sensor volts per modal displacement, c_s phi_i [V per unit z]:
# rows S1L S2L S3L S1R S2R S3R, columns modes 1..3
CZ3 = [[120.0, -85.0, 45.0],
       [150.0, 110.0, -130.0],
       [60.0, 95.0, 140.0],
       [110.0, 4.0, 70.0],
       [140.0, -100.0, -120.0],
       [50.0, -90.0, 135.0]]
# shaker modal participation phi_i' e [N per N]
EZ3 = [0.30, -0.22, 0.16]
# measurement points: displacement per modal coordinate [m per unit z]
CM3 = [[0.28, 0.19, -0.12],
       [0.21, -0.25, 0.17],
       [0.15, 0.22, 0.26]]

# truth modes 4..20 (Hz)
F_EXTRA = [37.8, 42.6, 48.9, 55.1, 61.7, 69.4, 76.2, 84.8, 93.5, 103.1,
           113.6, 124.9, 136.2, 149.5, 163.0, 177.4, 192.8]
N_NOTIONAL = 20       # modes 21..40 of the static correction


def zeta_extra(f):
    """Damping of truth modes 4..20: 0.01 at 35 Hz rising to 0.02 at 200 Hz."""
    return round(0.01 + 0.01 * (f - 35.0) / 165.0, 5)


def coef_mode(k):
    """Coefficients of mode k >= 4 (truth and notional modes), rounded so
    that the documented table is exact.  Returns bz (6,), cz (6,), ez, cm (3,)."""
    c = np.arange(1, 7)
    p = np.arange(1, 4)
    bz = np.round(0.03 * np.sin(1.7 * k + 0.9 * c), 4)
    cz = np.round(120.0 * np.cos(1.3 * k + 0.8 * c), 1)
    ez = round(0.2 * float(np.sin(2.1 * k + 0.5)), 3)
    cm = np.round(0.2 * np.cos(0.9 * k + 1.1 * p), 3)
    return bz, cz, ez, cm


def f_notional(j):
    """Frequency of notional mode j = 21..40 (Hz): 200 (j/20)^1.5."""
    return round(200.0 * (j / 20.0) ** 1.5, 1)


def modal_ss(freq, zeta, bz, cz, ez, cm):
    """State space (1.6)-(1.8) with x = [z; dz/dt] (1.5)."""
    r = len(freq)
    w = 2.0 * np.pi * np.asarray(freq)
    om = np.diag(w ** 2)
    de = np.diag(2.0 * np.asarray(zeta) * w)
    A = np.block([[np.zeros((r, r)), np.eye(r)], [-om, -de]])
    Bm = np.vstack([np.zeros((r, 6)), np.asarray(bz)])
    Em = np.vstack([np.zeros((r, 1)), np.asarray(ez).reshape(r, 1)])
    C = np.hstack([np.asarray(cz), np.zeros((6, r))])
    Cm = np.hstack([np.asarray(cm), np.zeros((3, r))])
    return A, Bm, Em, C, Cm


def build_models():
    design = dict(freq=list(F3), zeta=list(ZETA3), bz=np.array(BZ3),
                  cz=np.array(CZ3), ez=np.array(EZ3), cm=np.array(CM3))
    fr, ze = list(F3), list(ZETA3)
    bz, cz, ez, cm = [np.array(BZ3)], [np.array(CZ3)], [np.array(EZ3)], [np.array(CM3)]
    for i, f in enumerate(F_EXTRA):
        k = 4 + i
        b, c, e, m = coef_mode(k)
        fr.append(f)
        ze.append(zeta_extra(f))
        bz.append(b.reshape(1, 6))
        cz.append(c.reshape(6, 1))
        ez.append(np.array([e]))
        cm.append(m.reshape(3, 1))
    truth = dict(freq=fr, zeta=ze, bz=np.vstack(bz), cz=np.hstack(cz),
                 ez=np.concatenate(ez), cm=np.hstack(cm))
    # static correction of the truncated modes 21..40 (modal truncation
    # with static correction: y_static = sum_j c_j (b_j' u + e_j w) / w_j^2)
    D = np.zeros((6, 6))
    F = np.zeros((6, 1))
    for j in range(21, 21 + N_NOTIONAL):
        b, c, e, _m = coef_mode(j)
        wj = 2.0 * np.pi * f_notional(j)
        D += np.outer(c, b) / wj ** 2
        F += c.reshape(6, 1) * e / wj ** 2
    truth["D"] = D
    truth["F"] = F
    return design, truth


def write_reduce(folder, mdl, D, F, label):
    A, Bm, Em, C, Cm = modal_ss(mdl["freq"], mdl["zeta"], mdl["bz"], mdl["cz"],
                                mdl["ez"], mdl["cm"])
    r = len(mdl["freq"])
    write_mtx(os.path.join(folder, "freq_hz.mtx"), np.array(mdl["freq"]).reshape(r, 1),
              "%s: natural frequencies [Hz], %d modes" % (label, r))
    write_mtx(os.path.join(folder, "A.mtx"), A,
              "%s: A (1.7), x = [z; dz/dt], [[0, I], [-Omega, -Delta]]" % label)
    write_mtx(os.path.join(folder, "B.mtx"), Bm,
              "%s: B (1.7), columns u1..u6 = A1L A2L A3L A1R A2R A3R [V]" % label)
    write_mtx(os.path.join(folder, "E.mtx"), Em,
              "%s: E (1.7), column w1 = shaker [N]" % label)
    write_mtx(os.path.join(folder, "C.mtx"), C,
              "%s: C (1.8), rows y1..y6 = S1L S2L S3L S1R S2R S3R [V]" % label)
    write_mtx(os.path.join(folder, "D.mtx"), D,
              "%s: D (1.8), feedthrough u -> y [V/V]" % label)
    write_mtx(os.path.join(folder, "F.mtx"), F,
              "%s: F (1.8), feedthrough w -> y [V/N]" % label)
    write_mtx(os.path.join(folder, "Cm.mtx"), Cm,
              "%s: Cm, rows m1..m3 = P1 P2 P3 [m] displacement" % label)
    return A, Bm, Em, C, Cm


# --------------------------------------------------------------------------
# design helpers (scipy; independent of the C design stage)
# --------------------------------------------------------------------------

def zoh(A, Bs, T):
    """Van Loan: expm([[A, [B E]], [0, 0]] T) = [[Phi, [Gamma Eps]], [0, I]] (2.2)."""
    n = A.shape[0]
    m = Bs.shape[1]
    M = np.zeros((n + m, n + m))
    M[:n, :n] = A
    M[:n, n:] = Bs
    X = sla.expm(M * T)
    return X[:n, :n], X[:n, n:]


def rotation_im(freqs, T):
    """One 2x2 rotation block per tone, input [0; 1] (SISO: one output)."""
    s = len(freqs)
    Pa = np.zeros((2 * s, 2 * s))
    Ga = np.zeros((2 * s, 1))
    for i, f in enumerate(freqs):
        t = 2.0 * np.pi * f * T
        Pa[2 * i:2 * i + 2, 2 * i:2 * i + 2] = [[np.cos(t), np.sin(t)],
                                                [-np.sin(t), np.cos(t)]]
        Ga[2 * i + 1, 0] = 1.0
    return Pa, Ga


def companion_im(freqs, T):
    """(2.4): delta(z) = prod (z - e^{+-j w T}) = z^s + d1 z^{s-1} + ... + ds."""
    poles = []
    for f in freqs:
        w = 2.0 * np.pi * f
        poles += [np.exp(1j * w * T), np.exp(-1j * w * T)]
    d = np.real(np.poly(poles))[1:]
    s = len(d)
    Pa = np.zeros((s, s))
    Pa[:, 0] = -d
    Pa[:s - 1, 1:] = np.eye(s - 1)
    Ga = (-d).reshape(s, 1)
    return Pa, Ga, d


def design_model(Phi, Gam, C, Pa, Ga):
    n = Phi.shape[0]
    na = Pa.shape[0]
    Phid = np.block([[Phi, np.zeros((n, na))], [Ga @ C, Pa]])
    Gamd = np.vstack([Gam, np.zeros((na, Gam.shape[1]))])
    return Phid, Gamd


def dare_rhs(A, B, Q, R, P):
    """A' P A - A' P B (R + B' P B)^-1 B' P A + Q."""
    G = R + B.T @ P @ B
    return A.T @ P @ A - A.T @ P @ B @ np.linalg.solve(G, B.T @ P @ A) + Q


def dare_relres(A, B, Q, R, P):
    return np.linalg.norm(P - dare_rhs(A, B, Q, R, P), "fro") / np.linalg.norm(P, "fro")


def sda(A, B, Q, R, maxit=60):
    """Structure-preserving doubling (Chu et al. 2004) for the same DARE:
    an independent algorithm, used only as a cross-check of scipy's QZ."""
    n = A.shape[0]
    G = B @ np.linalg.solve(R, B.T)
    H = Q.copy()
    Ak = A.copy()
    for k in range(maxit):
        W = np.eye(n) + G @ H
        WiA = np.linalg.solve(W, Ak)
        WiG = np.linalg.solve(W, G)
        Hn = H + Ak.T @ H @ WiA
        G = G + Ak @ WiG @ Ak.T
        Ak = Ak @ WiA
        done = np.linalg.norm(Hn - H) <= 1e-16 * np.linalg.norm(Hn)
        H = Hn
        if done:
            break
    return 0.5 * (H + H.T), k + 1


def lq_gain(A, B, R, P):
    return np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A)


def radius(M):
    return float(np.max(np.abs(np.linalg.eigvals(M))))


def lq_cost(A, B, Q, R, K):
    """Closed-loop LQ cost trace(X), X = Acl' X Acl + Q + K' R K (for x0 x0'
    = I); the Lyapunov solution of the gain itself, not the Riccati P."""
    Acl = A - B @ K
    X = sla.solve_discrete_lyapunov(Acl.T, Q + K.T @ R @ K)
    return float(np.trace(X)), X


def freq_resp(A, B, C, D, z):
    n = A.shape[0]
    return C @ np.linalg.solve(z * np.eye(n) - A, B) + D


# --------------------------------------------------------------------------
# model: reduce/ and design/
# --------------------------------------------------------------------------

T = 1.0e-3
Q_LQ = "identity"
R_LQ = 10.0
QW = 1.0
RV = 1.0e-6
ACT_USED = "A2R"
SEN_USED = "S2L"


def make_model():
    red = os.path.join(HERE, "reduce")
    des = os.path.join(HERE, "design")
    design, truth = build_models()
    print("reduce/")
    A, Bm, Em, C, Cm = write_reduce(red, design, np.zeros((6, 6)), np.zeros((6, 1)),
                                    "synthetic design model")
    At, Bt, Et, Ct, Cmt = write_reduce(os.path.join(red, "truth"), truth, truth["D"],
                                       truth["F"], "synthetic truth model")
    check(np.allclose(At[:3, :3], 0) and np.array_equal(At[np.ix_([20, 21, 22], [0, 1, 2])],
                                                        A[np.ix_([3, 4, 5], [0, 1, 2])]),
          "truth modes 1..3 equal the design model's")
    check(np.all(np.diff(truth["freq"]) > 0), "truth frequencies increasing")
    dn = float(np.max(np.abs(truth["D"])))
    fn = float(np.max(np.abs(truth["F"])))
    print("    static correction max|D| = %.3g V/V, max|F| = %.3g V/N" % (dn, fn))
    check(0 < dn < 1e-3 and 0 < fn < 1e-3, "static correction small and nonzero")
    red_data = B()
    red_data["nx"] = 6
    red_data["modes"] = 3
    red_data["freq_hz"] = list(F3)
    red_data["zeta"] = list(ZETA3)
    red_data["inputs"] = {"u%d" % (i + 1): q("%s [V]" % a) for i, a in enumerate(ACT)}
    red_data["disturbances"] = {"w1": q("shaker [N]")}
    red_data["outputs"] = {"y%d" % (i + 1): q("%s [V]" % s) for i, s in enumerate(SEN)}
    red_data["measurements"] = {"m%d" % (i + 1): q("%s [m]" % p) for i, p in enumerate(MEAS)}
    red_data["truth"] = {"nx": 40, "modes": 20, "freq_hz": list(truth["freq"]),
                         "static_correction": True}
    write_manifest(red, "reduce", {}, red_data)

    # ---------------- design -------------------------------------------
    print("design/")
    ia = ACT.index(ACT_USED)
    isn = SEN.index(SEN_USED)
    Bu = Bm[:, [ia]]
    Cy = C[[isn], :]
    n = A.shape[0]
    Phi, GE = zoh(A, np.hstack([Bu, Em]), T)
    Gam, Eps = GE[:, [0]], GE[:, [1]]
    # cross-check ZOH: Gamma = A^-1 (Phi - I) B (A invertible here)
    check(np.allclose(Gam, np.linalg.solve(A, (Phi - np.eye(n)) @ Bu), rtol=1e-10, atol=1e-18)
          and np.allclose(Eps, np.linalg.solve(A, (Phi - np.eye(n)) @ Em), rtol=1e-10,
                          atol=1e-18),
          "ZOH Gamma, Eps = A^-1 (Phi - I) [B E]")
    Pa, Ga = rotation_im(F3, T)
    Phid, Gamd = design_model(Phi, Gam, Cy, Pa, Ga)
    nd = Phid.shape[0]
    ea = np.linalg.eigvals(Pa)
    thetas = [2.0 * np.pi * f * T for f in F3]
    want = np.array([np.exp(s * 1j * t) for t in thetas for s in (1, -1)])
    err_circle = float(np.max(np.abs(np.abs(ea) - 1.0)))
    err_tone = max(float(np.min(np.abs(ea - wv))) for wv in want)
    print("    internal model: max ||eig| - 1| = %.3g, max eig distance to tones = %.3g"
          % (err_circle, err_tone))
    check(err_circle < 1e-14 and err_tone < 1e-14, "eig(Phi_a) on the unit circle at the tones")

    Q = np.eye(nd)
    R = np.array([[R_LQ]])
    P = sla.solve_discrete_are(Phid, Gamd, Q, R)
    L = lq_gain(Phid, Gamd, R, P)
    res_lq = dare_relres(Phid, Gamd, Q, R, P)
    cond_p = float(np.linalg.cond(P))
    sym_p = float(np.linalg.norm(P - P.T, "fro") / np.linalg.norm(P, "fro"))
    mineig_p = float(np.min(np.linalg.eigvalsh(0.5 * (P + P.T))))
    rho_d = radius(Phid - Gamd @ L)
    print("    LQ DARE: relres %.3g, cond(P) %.4g, ||P||_F %.4g, asym %.2g, min eig %.4g"
          % (res_lq, cond_p, np.linalg.norm(P, "fro"), sym_p, mineig_p))
    print("    design-model closed loop radius %.15f" % rho_d)
    check(res_lq < 1e-10, "LQ DARE relative residual < 1e-10")
    Ps, sda_it = sda(Phid, Gamd, Q, R)
    Ls = lq_gain(Phid, Gamd, R, Ps)
    res_sda = dare_relres(Phid, Gamd, Q, R, Ps)
    agree_p = float(np.linalg.norm(Ps - P) / np.linalg.norm(P))
    agree_l = float(np.linalg.norm(Ls - L) / np.linalg.norm(L))
    print("    SDA cross-check: %d iterations, relres %.3g, |P_sda - P|/|P| %.3g, "
          "|L_sda - L|/|L| %.3g" % (sda_it, res_sda, agree_p, agree_l))
    check(agree_l < 1e-7, "SDA and scipy gains agree to 1e-7")
    check(mineig_p > 0, "P positive definite")
    check(rho_d < 1.0, "design model closed loop (Phi_d - Gamma_d L) stable")

    Qw = np.array([[QW]])
    Rv = np.array([[RV]])
    Wq = Eps @ Qw @ Eps.T
    M = sla.solve_discrete_are(Phi.T, Cy.T, Wq, Rv)
    res_kf = dare_relres(Phi.T, Cy.T, Wq, Rv, M)
    Lest = M @ Cy.T @ np.linalg.inv(Cy @ M @ Cy.T + Rv)
    cond_m = float(np.linalg.cond(M))
    rho_est = radius(Phi @ (np.eye(n) - Lest @ Cy))
    print("    Kalman DARE: relres %.3g, cond(M) %.4g, estimator radius %.15f"
          % (res_kf, cond_m, rho_est))
    check(res_kf < 1e-10, "Kalman DARE relative residual < 1e-10")
    check(rho_est < 1.0, "estimator error dynamics Phi (I - Lest C) stable")
    # the steady state of (2.12) in Joseph form: P+ = (I-KC) M (I-KC)' + K Rv K'
    Ik = np.eye(n) - Lest @ Cy
    Ppost = Ik @ M @ Ik.T + Lest @ Rv @ Lest.T
    Mnext = Phi @ Ppost @ Phi.T + Wq
    check(np.linalg.norm(Mnext - M) / np.linalg.norm(M) < 1e-10,
          "M is a fixed point of the recursion (2.12)")

    L1, L2 = L[:, :n], L[:, n:]
    Cc = np.hstack([-L1 @ (np.eye(n) - Lest @ Cy), -L2])
    Dc = -L1 @ Lest
    A0 = np.block([[Phi @ (np.eye(n) - Lest @ Cy), np.zeros((n, nd - n))],
                   [np.zeros((nd - n, n)), Pa]])
    B0 = np.vstack([Phi @ Lest, Ga])
    Bcu = np.vstack([Gam, np.zeros((nd - n, 1))])
    Ac = A0 + Bcu @ Cc
    Bc = B0 + Bcu @ Dc
    rho_c = radius(Ac)

    # plant + controller: u = Cc s + Dc y, y = C x
    Acl = np.block([[Phi + Gam @ Dc @ Cy, Gam @ Cc], [Bc @ Cy, Ac]])
    Bcl = np.vstack([Eps, np.zeros((nd, 1))])
    Ccl = np.hstack([Cy, np.zeros((1, nd))])
    rho_cl = radius(Acl)
    print("    plant + controller radius %.15f, controller radius %.6f" % (rho_cl, rho_c))
    check(rho_cl < 1.0, "plant + controller closed loop stable")
    # separation principle: eig(Acl) = eig(Phi_d - Gamma_d L) U eig(Phi (I - Lest C))
    ecl = np.sort_complex(np.linalg.eigvals(Acl))
    esep = np.sort_complex(np.concatenate([np.linalg.eigvals(Phid - Gamd @ L),
                                           np.linalg.eigvals(Phi @ (np.eye(n) - Lest @ Cy))]))
    sep_err = float(np.max(np.abs(ecl - esep)))
    check(sep_err < 1e-9, "closed-loop poles = LQ poles U estimator poles (%.2g)" % sep_err)

    tones = []
    atten = []
    for i, f in enumerate(F3):
        z = np.exp(1j * 2.0 * np.pi * f * T)
        g_ol = abs(freq_resp(Phi, Eps, Cy, 0.0, z)[0, 0])
        g_cl = abs(freq_resp(Acl, Bcl, Ccl, 0.0, z)[0, 0])
        ratio = g_cl / g_ol
        print("    tone %.3f Hz: |G_wy| open %.6g V/N, closed %.3g V/N, ratio %.3g (%.1f dB)"
              % (f, g_ol, g_cl, ratio, 20 * np.log10(ratio) if ratio > 0 else -999))
        check(ratio < 1e-6, "tone %.3f Hz rejected (ratio < 1e-6)" % f)
        atten.append({"freq_hz": f, "open_loop": g_ol, "closed_loop": g_cl, "ratio": ratio})
        tones.append({"freq_hz": f, "theta": thetas[i], "output": 1,
                      "states": [n + 2 * i, n + 2 * i + 1]})

    def w(name, a, what):
        write_mtx(os.path.join(des, name + ".mtx"), a, what)

    w("Phi", Phi, "Phi = e^{A T} (2.2), T = 1 ms, synthetic model")
    w("Gamma", Gam, "Gamma (2.2), ZOH of B column u5 = A2R [V]")
    w("Eps", Eps, "Eps (2.2), ZOH of E column w1 = shaker [N]")
    w("Phi_a", Pa, "Phi_a: rotation blocks [c s; -s c], t = 2 pi f T, f = 9.573 23.333 31.439 Hz")
    w("Gamma_a", Ga, "Gamma_a: input [0; 1] per rotation block")
    w("Phi_d", Phid, "Phi_d = [Phi 0; Gamma_a C Phi_a] (2.7), C = row y2 = S2L [V]")
    w("Gamma_d", Gamd, "Gamma_d = [Gamma; 0] (2.7)")
    w("L", L, "L = (R + Gd' P Gd)^-1 Gd' P Phid (2.9), Q = I(12), R = 10, u = -L xd")
    w("Lest", Lest, "Lest = M C' (C M C' + Rv)^-1, current estimator (2.10), Qw = 1, Rv = 1e-6")
    w("P", P, "P: LQ Riccati solution (scipy.linalg.solve_discrete_are), oracle")
    w("M", M, "M: a priori error covariance, filter DARE (scipy), oracle")
    w("Ac", Ac, "Ac = A0 + Bcu Cc, controller state s = [xbar; xa]")
    w("Bc", Bc, "Bc = B0 + Bcu Dc, input y1 = S2L [V]")
    w("Cc", Cc, "Cc = [-L1 (I - Lest C), -L2], output u1 = A2R [V]")
    w("Dc", Dc, "Dc = -L1 Lest")
    w("Bcu", Bcu, "Bcu = [Gamma; 0]: applied u into the controller state")

    an = B()
    an["source"] = q("tests/data/synthetic/generate.py, scipy %s, numpy %s"
                     % (scipy.__version__, np.__version__))
    an["lq"] = {"residual": res_lq, "cond": cond_p, "norm_fro": float(np.linalg.norm(P, "fro")),
                "asymmetry": sym_p, "min_eig": mineig_p, "spectral_radius": rho_d,
                "sda": {"iterations": sda_it, "residual": res_sda, "P_agreement": agree_p,
                        "L_agreement": agree_l}}
    an["kalman"] = {"residual": res_kf, "cond": cond_m, "spectral_radius": rho_est}
    an["closed_loop"] = {"spectral_radius": rho_cl, "controller_spectral_radius": rho_c,
                         "separation_error": sep_err}
    an["internal_model"] = {"max_radius_error": err_circle, "max_tone_error": err_tone}
    an["attenuation"] = atten
    write_yaml(os.path.join(des, "analysis.yaml"), an,
               ["synthetic design: closed-loop analysis (scipy oracle)",
                "residual: ||P - rhs(P)||_F / ||P||_F of the DARE; cond: 2-norm condition",
                "attenuation: |T_wy(e^{j w T})| (plant + controller) vs open-loop |G_wy|, V/N"])

    des_data = B()
    des_data["T"] = T
    des_data["frequencies"] = list(F3)
    des_data["internal_model"] = "rotation"
    des_data["actuators"] = [ACT_USED]
    des_data["sensors"] = [SEN_USED]
    des_data["inputs"] = {"y1": q("%s [V]" % SEN_USED)}
    des_data["outputs"] = {"u1": q("%s [V]" % ACT_USED)}
    des_data["nx_plant"] = n
    des_data["nx_ctrl"] = nd
    des_data["partition"] = {"estimator": [0, n], "internal_model": [n, nd]}
    des_data["tones"] = tones
    des_data["lq"] = {"Q": Q_LQ, "R": R_LQ, "residual": res_lq, "cond": cond_p,
                      "spectral_radius": rho_d}
    des_data["kalman"] = {"Qw": QW, "Rv": RV, "residual": res_kf}
    write_manifest(des, "design", {"reduce": q(xxh3_file(os.path.join(red, "manifest.yaml")))},
                   des_data)
    return dict(Phi=Phi, Gam=Gam, Cy=Cy)


# --------------------------------------------------------------------------
# oracle/: independent reference sets for the design stage's tests
# --------------------------------------------------------------------------

ORACLE_SEED = 20261213


def scalar_dare_closed_form(a, b, qq, r):
    """Positive root of b^2 p^2 + (r (1 - a^2) - q b^2) p - q r = 0, the scalar
    DARE p = a^2 p - a^2 b^2 p^2 / (r + b^2 p) + q, in 50-digit arithmetic
    (mpmath), in the cancellation-free form."""
    import mpmath
    mpmath.mp.dps = 50
    a, b, qq, r = (mpmath.mpf(x) for x in (a, b, qq, r))
    beta = r * (1 - a * a) - qq * b * b
    disc = mpmath.sqrt(beta * beta + 4 * b * b * qq * r)
    if beta > 0:
        p = 2 * qq * r / (beta + disc)
    else:
        p = (disc - beta) / (2 * b * b)
    k = a * b * p / (r + b * b * p)
    return float(p), float(k), float(a - b * k)


def expm_modal_closed_form(w, zeta, t):
    """e^{A t}, A = [[0, 1], [-w^2, -2 zeta w]] (a modal block of (1.6)):
    e^{-s t} [[cos wd t + s/wd sin wd t, sin wd t / wd],
              [-w^2/wd sin wd t, cos wd t - s/wd sin wd t]],
    s = zeta w, wd = w sqrt(1 - zeta^2); 50-digit arithmetic (mpmath)."""
    import mpmath
    mpmath.mp.dps = 50
    w, zeta, t = mpmath.mpf(w), mpmath.mpf(zeta), mpmath.mpf(t)
    s = zeta * w
    wd = w * mpmath.sqrt(1 - zeta * zeta)
    e = mpmath.exp(-s * t)
    c, sn = mpmath.cos(wd * t), mpmath.sin(wd * t)
    return mpmath.matrix([[e * (c + s / wd * sn), e * sn / wd],
                          [-e * w * w / wd * sn, e * (c - s / wd * sn)]])


def mp_to_np(m):
    return np.array([[float(m[i, j]) for j in range(m.cols)] for i in range(m.rows)])


def make_oracle():
    import mpmath
    od = os.path.join(HERE, "oracle")
    print("oracle/")
    index = B()
    index["source"] = q("tests/data/synthetic/generate.py oracle; scipy %s, numpy %s, mpmath %s"
                        % (scipy.__version__, np.__version__, mpmath.__version__))
    index["dare"] = q("P = A' P A - A' P B (R + B' P B)^-1 B' P A + Q; K = (R + B' P B)^-1 B' P A")
    index["residual"] = q("||P - rhs(P)||_F / ||P||_F")
    cases = B()

    def wm(case, name, a, what):
        write_mtx(os.path.join(od, case, name + ".mtx"), a, "%s: %s" % (case, what))

    # (a) small random systems ------------------------------------------
    rng = np.random.default_rng(ORACLE_SEED)
    dims = [(4, 1), (5, 2), (6, 3), (7, 1), (8, 2)]
    for i, (n, m) in enumerate(dims):
        name = "random%d" % (i + 1)
        A = rng.standard_normal((n, n))
        A *= 1.1 / radius(A)                 # spectral radius 1.1: open-loop unstable
        Bm = rng.standard_normal((n, m))
        G = rng.standard_normal((n, n))
        Q = G @ G.T / n + 0.1 * np.eye(n)
        H = rng.standard_normal((m, m))
        R = H @ H.T / m + 0.5 * np.eye(m)
        P = sla.solve_discrete_are(A, Bm, Q, R)
        K = lq_gain(A, Bm, R, P)
        res = dare_relres(A, Bm, Q, R, P)
        rho = radius(A - Bm @ K)
        Ps, _it = sda(A, Bm, Q, R)
        agree = float(np.linalg.norm(lq_gain(A, Bm, R, Ps) - K) / np.linalg.norm(K))
        print("    %s n=%d m=%d: relres %.3g, cond(P) %.3g, radius %.6f, SDA gain agreement %.2g"
              % (name, n, m, res, np.linalg.cond(P), rho, agree))
        check(res < 1e-12 and rho < 1.0 and agree < 1e-11, "%s solved and stabilized" % name)
        for nm, a, wh in (("A", A, "A (n x n), spectral radius 1.1"), ("B", Bm, "B (n x m)"),
                          ("Q", Q, "Q (SPD)"), ("R", R, "R (SPD)"),
                          ("P", P, "P, scipy solve_discrete_are"),
                          ("K", K, "K = (R + B'PB)^-1 B'PA")):
            wm(name, nm, a, wh)
        cases[name] = {"kind": "random", "n": n, "m": m, "files": ["A", "B", "Q", "R", "P", "K"],
                       "residual": res, "cond": float(np.linalg.cond(P)), "spectral_radius": rho,
                       "sda_gain_agreement": agree}

    # (b) scalar DARE with its closed form ------------------------------
    for name, (a, b, qq, r) in (("scalar1", (1.05, 0.5, 2.0, 0.3)),
                                ("scalar2", (0.9995, 0.01, 1.0, 10.0))):
        p, k, acl = scalar_dare_closed_form(a, b, qq, r)
        ps = float(sla.solve_discrete_are(np.array([[a]]), np.array([[b]]),
                                          np.array([[qq]]), np.array([[r]]))[0, 0])
        rel = abs(ps - p) / p
        print("    %s: p = %.17g (closed form), scipy rel. diff %.2g" % (name, p, rel))
        check(rel < 1e-12, "%s: scipy agrees with the closed form" % name)
        for nm, v in (("A", a), ("B", b), ("Q", qq), ("R", r), ("P", p), ("K", k)):
            wm(name, nm, np.array([[v]]), nm + (" (closed form, 50 digits, rounded)"
                                                if nm in ("P", "K") else ""))
        cases[name] = {"kind": "scalar", "a": a, "b": b, "q": qq, "r": r, "p": p, "k": k,
                       "a_cl": acl, "scipy_rel_diff": rel,
                       "files": ["A", "B", "Q", "R", "P", "K"]}

    # (c) modal model, closed-loop radius above 0.999 -------------------
    fm, zm, Tm = [9.5, 60.0], [0.01, 0.01], 1.0e-4
    w = 2.0 * np.pi * np.array(fm)
    Am = np.block([[np.zeros((2, 2)), np.eye(2)],
                   [-np.diag(w ** 2), -np.diag(2.0 * np.array(zm) * w)]])
    Bc_ = np.array([[0.0], [0.0], [0.04], [-0.03]])
    Phi_m, Gam_m = zoh(Am, Bc_, Tm)
    Qm = np.diag(np.concatenate([w ** 2, [1.0, 1.0]]))   # potential + kinetic energy
    Rm = np.array([[1.0e-4]])
    P = sla.solve_discrete_are(Phi_m, Gam_m, Qm, Rm)
    K = lq_gain(Phi_m, Gam_m, Rm, P)
    res = dare_relres(Phi_m, Gam_m, Qm, Rm, P)
    rho = radius(Phi_m - Gam_m @ K)
    rho_ol = radius(Phi_m)
    Ps, _it = sda(Phi_m, Gam_m, Qm, Rm)
    agree = float(np.linalg.norm(lq_gain(Phi_m, Gam_m, Rm, Ps) - K) / np.linalg.norm(K))
    print("    modal: relres %.3g, cond(P) %.3g, radius open %.7f closed %.7f, SDA agreement %.2g"
          % (res, np.linalg.cond(P), rho_ol, rho, agree))
    check(res < 1e-12 and 0.999 < rho < rho_ol and agree < 1e-9,
          "modal: solved, closed-loop radius in (0.999, open-loop radius)")
    for nm, a, wh in (("A", Phi_m, "Phi = e^{A_c T}, modes 9.5 and 60 Hz, zeta 0.01, T = 0.1 ms"),
                      ("B", Gam_m, "Gamma (ZOH of [0; 0; 0.04; -0.03])"),
                      ("Q", Qm, "Q = diag(w1^2, w2^2, 1, 1) (energy)"), ("R", Rm, "R = 1e-4"),
                      ("P", P, "P, scipy solve_discrete_are"), ("K", K, "K")):
        wm("modal", nm, a, wh)
    cases["modal"] = {"kind": "modal", "freq_hz": fm, "zeta": zm, "T": Tm, "n": 4, "m": 1,
                      "files": ["A", "B", "Q", "R", "P", "K"], "residual": res,
                      "cond": float(np.linalg.cond(P)), "spectral_radius_open": rho_ol,
                      "spectral_radius": rho, "sda_gain_agreement": agree}

    # (d) three-tone design with the companion form (2.4) ---------------
    design, _truth = build_models()
    A, Bm, Em, C, _Cm = modal_ss(design["freq"], design["zeta"], design["bz"], design["cz"],
                                 design["ez"], design["cm"])
    Bu = Bm[:, [ACT.index(ACT_USED)]]
    Cy = C[[SEN.index(SEN_USED)], :]
    Phi, GE = zoh(A, np.hstack([Bu, Em]), T)    # the same call as design/: same bits
    Gam = GE[:, [0]]
    Pa, Ga, dco = companion_im(F3, T)
    Phid, Gamd = design_model(Phi, Gam, Cy, Pa, Ga)
    Q = np.eye(12)
    R = np.array([[R_LQ]])
    P = sla.solve_discrete_are(Phid, Gamd, Q, R)
    L = lq_gain(Phid, Gamd, R, P)
    res = dare_relres(Phid, Gamd, Q, R, P)
    condp = float(np.linalg.cond(P))
    rho = radius(Phid - Gamd @ L)
    cost_p = float(np.trace(P))
    cost_l, Xl = lq_cost(Phid, Gamd, Q, R, L)
    Acl_ = Phid - Gamd @ L
    lyap_res = float(np.linalg.norm(Acl_.T @ Xl @ Acl_ + Q + L.T @ R @ L - Xl, "fro")
                     / np.linalg.norm(Xl, "fro"))
    Ps, sit = sda(Phid, Gamd, Q, R)
    Ls = lq_gain(Phid, Gamd, R, Ps)
    res_s = dare_relres(Phid, Gamd, Q, R, Ps)
    cost_ls, _X = lq_cost(Phid, Gamd, Q, R, Ls)
    agree = float(np.linalg.norm(Ls - L) / np.linalg.norm(L))
    roots = np.roots(np.concatenate([[1.0], dco]))
    root_err = max(float(np.min(np.abs(roots - np.exp(s * 1j * 2 * np.pi * f * T))))
                   for f in F3 for s in (1, -1))
    print("      Lyapunov residual of the cost %.2g" % lyap_res)
    print("    companion: relres %.3g, cond(P) %.3g, ||P||_F %.3g, radius %.9f"
          % (res, condp, np.linalg.norm(P, "fro"), rho))
    print("      trace(P) %.10g, cost of L (Lyapunov) %.10g; SDA: relres %.3g, cost %.10g, "
          "gain rel. diff %.2g; roots of delta off the tones by %.2g"
          % (cost_p, cost_l, res_s, cost_ls, agree, root_err))
    check(rho < 1.0, "companion design stabilizes")
    check(res < 1e-3, "companion design: scipy residual small enough to be a reference")
    for nm, a, wh in (("Phi", Phi, "Phi (2.2), synthetic model, T = 1 ms"),
                      ("Gamma", Gam, "Gamma (2.2), A2R"), ("C", Cy, "C, row S2L"),
                      ("delta", dco.reshape(-1, 1), "delta_1..delta_6 of (2.3), numpy.poly"),
                      ("Phi_a", Pa, "Phi_a companion (2.4)"), ("Gamma_a", Ga, "Gamma_a (2.4)"),
                      ("Phi_d", Phid, "Phi_d (2.7)"), ("Gamma_d", Gamd, "Gamma_d (2.7)"),
                      ("Q", Q, "Q = I(12)"), ("R", R, "R = 10"),
                      ("P", P, "P, scipy solve_discrete_are (ill-conditioned)"),
                      ("L", L, "L (2.9) from scipy's P")):
        wm("companion", nm, a, wh)
    cases["companion"] = {
        "kind": "companion", "freq_hz": list(F3), "T": T, "n": 12, "m": 1,
        "files": ["Phi", "Gamma", "C", "delta", "Phi_a", "Gamma_a", "Phi_d", "Gamma_d",
                  "Q", "R", "P", "L"],
        "residual": res, "cond": condp, "norm_fro": float(np.linalg.norm(P, "fro")),
        "spectral_radius": rho, "trace_P": cost_p, "cost_of_L": cost_l,
        "cost_lyapunov_residual": lyap_res,
        "sda": {"iterations": sit, "residual": res_s, "cost_of_L": cost_ls,
                "gain_rel_diff": agree},
        "delta_root_error": root_err}

    # (e) matrix exponentials with closed forms -------------------------
    for name, (f, z, t) in (("expm_modal1", (9.573, 0.01, 1.0e-3)),
                            ("expm_modal2", (31.439, 0.01, 0.5))):
        wv = 2.0 * np.pi * f
        Ab = np.array([[0.0, 1.0], [-wv ** 2, -2.0 * z * wv]])
        # the closed form with the double-precision entries of Ab, so that the
        # reference is e^{Ab t} of exactly the matrix stored
        wq = mpmath.sqrt(-mpmath.mpf(Ab[1, 0]))
        zq = -mpmath.mpf(Ab[1, 1]) / (2 * wq)
        X = mp_to_np(expm_modal_closed_form(wq, zq, t))
        err = float(np.max(np.abs(sla.expm(Ab * t) - X)) / np.max(np.abs(X)))
        print("    %s: scipy expm rel. error %.2g" % (name, err))
        check(err < 1e-12, "%s: scipy expm agrees with the closed form" % name)
        wm(name, "A", Ab, "modal block [[0, 1], [-w^2, -2 zeta w]], f = %g Hz, zeta = %g" % (f, z))
        wm(name, "expm", X, "e^{A t}, t = %g s, closed form in 50 digits (mpmath)" % t)
        cases[name] = {"kind": "expm", "freq_hz": f, "zeta": z, "t": t, "files": ["A", "expm"],
                       "scipy_rel_error": err}
    # Van Loan 6x6: M = [[A, B], [0, 0]], e^{M T} = [[Phi, Gamma], [0, I]],
    # Phi = blockdiag(modal closed forms) (A block diagonal after a permutation),
    # Gamma = A^-1 (Phi - I) B, all in 50 digits.
    fv, zv, Tv = [9.573, 60.0], [0.01, 0.02], 1.0e-3
    wv = 2.0 * np.pi * np.array(fv)
    Av = np.block([[np.zeros((2, 2)), np.eye(2)],
                   [-np.diag(wv ** 2), -np.diag(2.0 * np.array(zv) * wv)]])
    Bv = np.array([[0.0, 0.0], [0.0, 0.0], [0.04, 0.30], [-0.03, -0.22]])
    Mv = np.zeros((6, 6))
    Mv[:4, :4] = Av
    Mv[:4, 4:] = Bv
    mpmath.mp.dps = 50
    Phq = mpmath.zeros(4, 4)
    for i in range(2):
        wq = mpmath.sqrt(-mpmath.mpf(Av[2 + i, i]))
        zq = -mpmath.mpf(Av[2 + i, 2 + i]) / (2 * wq)
        blk = expm_modal_closed_form(wq, zq, Tv)
        idx = [i, 2 + i]
        for a_ in range(2):
            for b_ in range(2):
                Phq[idx[a_], idx[b_]] = blk[a_, b_]
    Aq = mpmath.matrix(Av.tolist())
    Bq = mpmath.matrix(Bv.tolist())
    rhs = (Phq - mpmath.eye(4)) * Bq
    Gq = mpmath.zeros(4, 2)
    for j in range(2):
        col = mpmath.lu_solve(Aq, rhs[:, j])
        for i in range(4):
            Gq[i, j] = col[i]
    Xv = np.eye(6)
    Xv[:4, :4] = mp_to_np(Phq)
    Xv[:4, 4:] = mp_to_np(Gq)
    err = float(np.max(np.abs(sla.expm(Mv * Tv) - Xv)) / np.max(np.abs(Xv)))
    errg = float(np.max(np.abs(sla.expm(Mv * Tv)[:4, 4:] - Xv[:4, 4:])) /
                 np.max(np.abs(Xv[:4, 4:])))
    print("    expm_vanloan: scipy expm rel. error %.2g (Gamma block %.2g)" % (err, errg))
    check(err < 1e-12 and errg < 1e-10, "expm_vanloan: scipy expm agrees with the closed form")
    wm("expm_vanloan", "M", Mv, "Van Loan [[A, B], [0, 0]] (6x6), modes 9.573 / 60 Hz, "
       "zeta 0.01 / 0.02, x = [z; dz/dt]")
    wm("expm_vanloan", "expm", Xv, "e^{M T}, T = 1 ms: [[Phi, Gamma], [0, I]], closed form "
       "(Gamma = A^-1 (Phi - I) B), 50 digits (mpmath)")
    cases["expm_vanloan"] = {"kind": "expm", "freq_hz": fv, "zeta": zv, "t": Tv,
                             "files": ["M", "expm"], "scipy_rel_error": err,
                             "scipy_rel_error_gamma": errg}
    index["cases"] = cases
    write_yaml(os.path.join(od, "index.yaml"), index,
               ["oracle sets for the design stage (see oracle/README.md)",
                "each case folder holds the .mtx files listed under files"])


# --------------------------------------------------------------------------
# main
# --------------------------------------------------------------------------

def main(argv):
    what = argv[1] if len(argv) > 1 else "all"
    if what not in ("all", "model", "oracle"):
        print("usage: generate.py [all|model|oracle]", file=sys.stderr)
        return 2
    print("scipy %s, numpy %s" % (scipy.__version__, np.__version__))
    if what in ("all", "model"):
        make_model()
    if what in ("all", "oracle"):
        make_oracle()
    if FAILED:
        print("%d check(s) FAILED" % len(FAILED), file=sys.stderr)
        return 1
    print("all checks passed")
    return 0




if __name__ == "__main__":
    sys.exit(main(sys.argv))
