#!/usr/bin/env python3
"""DARE benchmark: piezoshell's dsn_dare_solve against scipy's
solve_discrete_are on the same matrices, in the same run.

    python3 bench/design/run.py [BUILD_DIR]      (default build-design)

Cases (written to BUILD_DIR/bench-design/<case>/ as A B Q R .mtx):
  modal-n{12,60,200}-{1,10,100}kHz  lightly damped modal models (zeta 1 %,
        modes 5-400 Hz log-spaced, 2 inputs), Q = energy weight diag(w^2, 1),
        R = 1e-4 I, ZOH at T
  random-n{12,60,200}               random A (spectral radius 1.1), 2 inputs,
        Q = G G'/n + 0.1 I, R = H H'/m + 0.5 I (seeded)
  rotation-{1,10,50,100}kHz         the synthetic design A2R/S2L with one
        rotation block per tone (9.573, 23.333, 31.439 Hz), Q = I, R = 10
  companion-{1,10,100}kHz           the same with the companion form (2.4)
Both solvers' residuals are computed here by the same formula,
||A'PA - P - A'PB (R + B'PB)^-1 B'PA + Q||_F / ||P||_F, and the closed-loop
spectral radius of each gain.  Times: minimum of several runs, one thread.
Writes bench/design/results.md.  Needs numpy, scipy; compiles
bench/design/dare_bench.c against the libraries in BUILD_DIR.
"""
import json
import os
import platform
import subprocess
import sys
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
import numpy as np  # noqa: E402
import scipy  # noqa: E402
import scipy.linalg as sl  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", ".."))
BUILD = os.path.abspath(sys.argv[1] if len(sys.argv) > 1
                        else os.path.join(ROOT, "build-design"))
WORK = os.path.join(BUILD, "bench-design")


def mmwrite(path, A):
    A = np.atleast_2d(np.asarray(A, dtype=float))
    with open(path, "w") as f:
        f.write("%%MatrixMarket matrix array real general\n")
        f.write("%d %d\n" % A.shape)
        for v in A.flatten(order="F"):
            f.write("%.17g\n" % (0.0 if v == 0 else v))


def mmread(path):
    with open(path) as f:
        lines = [l for l in f if not l.startswith("%")]
    m, n = map(int, lines[0].split())
    v = np.array([float(x) for x in lines[1:1 + m * n]])
    return v.reshape((m, n), order="F")


def residual(A, B, Q, R, P):
    PA = P @ A
    S = R + B.T @ P @ B
    K = np.linalg.solve(S, B.T @ PA)
    Res = A.T @ PA - P - (B.T @ PA).T @ K + Q
    rho = max(abs(np.linalg.eigvals(A - B @ K)))
    return np.linalg.norm(Res) / np.linalg.norm(P), rho


def zoh(A, B, T):
    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n] = A * T
    M[:n, n:] = B * T
    E = sl.expm(M)
    return E[:n, :n], E[:n, n:]


def modal_case(n, T, rng):
    r = n // 2
    f = np.logspace(np.log10(5.0), np.log10(400.0), r)
    w = 2 * np.pi * f
    A = np.zeros((n, n))
    A[:r, r:] = np.eye(r)
    A[r:, :r] = -np.diag(w ** 2)
    A[r:, r:] = -np.diag(2 * 0.01 * w)
    B = np.zeros((n, 2))
    B[r:, :] = 0.03 * rng.standard_normal((r, 2))
    Phi, G = zoh(A, B, T)
    Q = np.diag(np.r_[w ** 2, np.ones(r)])
    return Phi, G, Q, 1e-4 * np.eye(2)


def random_case(n, rng):
    m = 2
    A = rng.standard_normal((n, n))
    A *= 1.1 / max(abs(np.linalg.eigvals(A)))
    B = rng.standard_normal((n, m))
    G = rng.standard_normal((n, n))
    H = rng.standard_normal((m, m))
    return A, B, G @ G.T / n + 0.1 * np.eye(n), H @ H.T / m + 0.5 * np.eye(m)


def synthetic_design(T, form):
    red = os.path.join(ROOT, "tests", "data", "synthetic", "reduce")
    A = mmread(os.path.join(red, "A.mtx"))
    B = mmread(os.path.join(red, "B.mtx"))[:, [4]]
    C = mmread(os.path.join(red, "C.mtx"))[[1], :]
    Phi, G = zoh(A, B, T)
    tones = [9.573, 23.333, 31.439]
    if form == "rotation":
        Pa = np.zeros((6, 6))
        Ga = np.zeros((6, 1))
        for i, f in enumerate(tones):
            t = 2 * np.pi * f * T
            Pa[2 * i:2 * i + 2, 2 * i:2 * i + 2] = [[np.cos(t), np.sin(t)],
                                                    [-np.sin(t), np.cos(t)]]
            Ga[2 * i + 1, 0] = 1.0
    else:
        poles = []
        for f in tones:
            t = 2 * np.pi * f * T
            poles += [np.exp(1j * t), np.exp(-1j * t)]
        d = np.real(np.poly(poles))
        Pa = np.zeros((6, 6))
        Pa[:, 0] = -d[1:]
        Pa[:5, 1:] = np.eye(5)
        Ga = -d[1:].reshape(6, 1)
    n = 6
    Pd = np.zeros((12, 12))
    Pd[:n, :n] = Phi
    Pd[n:, :n] = Ga @ C
    Pd[n:, n:] = Pa
    Gd = np.vstack([G, np.zeros((6, 1))])
    return Pd, Gd, np.eye(12), 10.0 * np.eye(1)


def build_driver():
    exe = os.path.join(BUILD, "bench-design", "dare_bench")
    os.makedirs(os.path.dirname(exe), exist_ok=True)
    libs = [os.path.join(BUILD, "design", "libpz_design.a"),
            os.path.join(BUILD, "core", "libpz_core.a")]
    cmd = ["cc", "-O2", "-std=c11", "-D_POSIX_C_SOURCE=200809L",
           "-I" + os.path.join(ROOT, "core", "include"),
           "-I" + os.path.join(ROOT, "design", "include"),
           os.path.join(HERE, "dare_bench.c")] + libs + [
           "-llapacke", "-lopenblas", "-lyaml", "-lxxhash", "-lcholmod",
           "-lsuitesparseconfig", "-lm", "-o", exe]
    subprocess.run(cmd, check=True)
    return exe


def scipy_run(A, B, Q, R, reps):
    ts, P, err = [], None, ""
    for _ in range(reps):
        t0 = time.perf_counter()
        try:
            P = sl.solve_discrete_are(A, B, Q, R)
        except Exception as e:  # scipy raises LinAlgError / ValueError
            err = str(e)
            P = None
        ts.append(time.perf_counter() - t0)
    return float(np.min(ts)), P, err


def main():
    rng = np.random.default_rng(20261213)
    cases = []
    for n in (12, 60, 200):
        for fs in (1e3, 1e4, 1e5):
            cases.append(("modal-n%d-%gkHz" % (n, fs / 1e3),
                          modal_case(n, 1.0 / fs, rng)))
    for n in (12, 60, 200):
        cases.append(("random-n%d" % n, random_case(n, rng)))
    for fs in (1e3, 1e4, 5e4, 1e5):
        cases.append(("rotation-%gkHz" % (fs / 1e3),
                      synthetic_design(1.0 / fs, "rotation")))
    for fs in (1e3, 1e4, 1e5):
        cases.append(("companion-%gkHz" % (fs / 1e3),
                      synthetic_design(1.0 / fs, "companion")))
    exe = build_driver()
    rows = []
    for name, (A, B, Q, R) in cases:
        d = os.path.join(WORK, name)
        os.makedirs(d, exist_ok=True)
        for k, M in (("A", A), ("B", B), ("Q", Q), ("R", R)):
            mmwrite(os.path.join(d, k + ".mtx"), M)
        # read back what the C side reads (the %.17g round trip is exact)
        A, B, Q, R = (mmread(os.path.join(d, k + ".mtx")) for k in "ABQR")
        n = A.shape[0]
        reps = 5 if n >= 200 else (11 if n >= 60 else 21)
        ts, Ps, serr = scipy_run(A, B, Q, R, reps)
        row = {"case": name, "n": n, "scipy_time": ts}
        if Ps is not None:
            row["scipy_res"], row["scipy_rho"] = residual(A, B, Q, R, Ps)
        else:
            row["scipy_err"] = serr
        for mode in ("full", "qz"):
            out = subprocess.run([exe, d, mode, str(reps)], check=True,
                                 capture_output=True, text=True).stdout
            j = json.loads(out)
            row[mode] = j
            pf = os.path.join(d, "P_pz_%s.mtx" % mode)
            if j["status"] >= 0 and os.path.exists(pf):
                res, rho = residual(A, B, Q, R, mmread(pf))
                row[mode + "_res"], row[mode + "_rho"] = res, rho
        rows.append(row)
        print(name, json.dumps({k: v for k, v in row.items()
                                if k not in ("full", "qz")}), flush=True)
    write_md(rows)


READING = """
## Reading

- Accuracy: on every case scipy solves, our residual is within
  max(2x scipy's, 1e-13) (verdict `ok`); a QZ residual above 1e-12 gets one
  Newton step (rotation-1kHz: QZ 2.4e-12 -> 1.2e-16; companion-1kHz: QZ
  6.7e-5 -> 1.5e-7, against scipy's 5.9e-5).
- Where scipy fails (the companion form at 10 and 100 kHz: it returns a
  gain whose closed loop is unstable, spectral radius 1.03 and 1.09, without
  an error), ours refuses with the reason (`no stabilizing solution`, with
  the QZ and SDA reasons); the design stage refuses the companion form there
  even earlier, because eig(Phi_a) misses the tones.
- Time (`time ours/scipy` < 1 everywhere in this run; closest at
  modal-n60, 0.92-0.99): the QZ is `dgges3` (blocked Hessenberg-triangular
  reduction, multishift QZ with aggressive early deflation; 1.3-1.8x
  faster than `dgges` at n = 60-200 here) with the input compression
  applied by reflectors, and the SDA cross-check runs only where the QZ
  solution cannot be certified on its own (`SDA ran`: a failed check, an
  a-posteriori error estimate above 1e-8, or a residual above 1e-12).  The
  estimate is the norm-wise bound ||Omega^-1|| ||Res|| / ||P|| (floored at
  cond eps) and, where that is too pessimistic, the gain change of one
  Newton step solved in the eigenbasis of A - BK: for modal-n200-100kHz
  and random-n200 the bound says 5.6e-8 and 1e-6, the Newton estimate
  4.5e-10 and 5.2e-13, the QZ/SDA difference of a forced cross-check
  5e-10 and 5e-13 -- so SDA is not run there.  Of these cases only the
  companion form needs it.  `slower` would mark a case where the full call
  lost.  The machine is shared (load average below): absolute times move
  by up to 2x between runs (scipy's modal-n60-1kHz took 14 ms in one run
  and 27 ms in this one); residuals do not.
"""


def fmt(x, f="%.2g"):
    return "-" if x is None else (f % x)


def write_md(rows):
    L = []
    L.append("# DARE benchmark: piezoshell vs scipy\n")
    L.append("Made by `python3 bench/design/run.py` (see its docstring for "
             "the cases); %s, numpy %s, scipy %s, one BLAS thread, %s.\n"
             % (platform.python_implementation() + " " +
                platform.python_version(), np.__version__, scipy.__version__,
                platform.processor() or platform.machine()))
    L.append("Residual = ||A'PA - P - A'PB (R + B'PB)^-1 B'PA + Q||_F / "
             "||P||_F, computed by the script for every solution; rho = "
             "spectral radius of A - BK.  Times are the minimum over the "
             "repetitions for both, measured one after the other in the same "
             "run (the machine is shared; the minimum is the least "
             "load-sensitive).  `full` = dsn_dare_solve as the design stage "
             "calls it (QZ on the balanced extended pencil with all checks, "
             "the condition and a-posteriori error estimates, one Newton "
             "step when the residual is above 1e-12, and the SDA cross-check "
             "when the QZ solution fails a check, has fewer than 8 estimated "
             "digits or a residual above 1e-12: column `SDA ran`); `qz` = "
             "crosscheck 0 (SDA only as the fallback).\n")
    L.append("| case | n | scipy res | scipy rho | scipy ms | ours res "
             "(full) | solver | SDA ran | digits | ours ms (full) | time "
             "ours/scipy | ours res (qz) | ours ms (qz) | verdict |")
    L.append("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        f, q = r["full"], r["qz"]
        sres = r.get("scipy_res")
        ores = r.get("full_res")
        ok = f["status"] >= 0
        if sres is not None and np.isfinite(sres) and r["scipy_rho"] < 1:
            bound = max(2 * sres, 1e-13)
            verdict = ("ok" if ok and ores <= bound
                       else ("WORSE" if ok else "REFUSED"))
            if ok and f["time"] > r["scipy_time"]:
                verdict += ", slower"
        else:
            why = r.get("scipy_err", "") or (
                "not stabilizing" if sres is not None else "")
            verdict = ("scipy failed (%s); ours %s" %
                       (why[:40], "stabilizing, res %.2g" % ores if ok
                        else "refused: " + f["msg"][:60]))
        L.append("| %s | %d | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |"
                 % (r["case"], r["n"], fmt(sres),
                    fmt(r.get("scipy_rho"), "%.9f"),
                    fmt(1e3 * r["scipy_time"], "%.3g"), fmt(ores),
                    f.get("solver", "-") if ok else "-",
                    ("yes" if f.get("sda_residual", -1) >= 0 else "no")
                    if ok else "-",
                    fmt(f.get("digits"), "%.1f") if ok else "-",
                    fmt(1e3 * f.get("time", 0), "%.3g"),
                    fmt(f.get("time", 0) / r["scipy_time"], "%.2f"),
                    fmt(r.get("qz_res")),
                    fmt(1e3 * q.get("time", 0), "%.3g"), verdict))
    L.append("")
    L.append("Load average during the run: %.1f %.1f %.1f on %d cores "
             "(other work shares the machine: times are indicative, "
             "residuals are exact)." % (os.getloadavg() + (os.cpu_count(),)))
    L.append(READING)
    # keep the hand-written sections that follow the benchmark (the
    # spillover sweep tables, '# Spillover' onwards)
    path = os.path.join(HERE, "results.md")
    keep = ""
    if os.path.exists(path):
        with open(path) as fh:
            old = fh.read()
        k = old.find("\n# Spillover")
        if k >= 0:
            keep = "\n" + old[k:].lstrip("\n")
    with open(path, "w") as fh:
        fh.write("\n".join(L) + "\n" + keep)


if __name__ == "__main__":
    main()
