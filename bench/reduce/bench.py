#!/usr/bin/env python3
"""bench.py: the reduce benchmark -- our shift-invert Lanczos
(rd_modes_compute: block Lanczos on a CHOLMOD LL', the default) against two
peers on the same K and M in the same run: the single-vector path
(rd_modes_compute with block = 0: Spectra's SymEigsSolver on the same
factor) and scipy's eigsh(K, k, M, sigma) (ARPACK on a SuperLU
factorization).

Models: K.mtx/M.mtx given with --K/--M (fe's exports of the refined
funnel, when they exist), or the 6-DOF-per-node shell-like panel of
shellmodel.py built at each --dof.  For each model and k, each solver runs
in its own process (peak RSS from wait4), with the same sigma and a
Lanczos/ARPACK tolerance of 1e-10; the residual of every pair is computed
here, the same way for both, as
    max_i ||K phi_i - lambda_i M phi_i|| / (||K phi_i|| + |lambda_i| ||M phi_i||)
Writes bench/reduce/results.md (DOF, k, time, memory, residual, ratio) and
the raw rows in results.json (--out-append adds to them).

rd_bench is compiled from rd_bench.c against a configured build tree
(--build, default build-reduce): its libpz_reduce.a and libpz_core.a.

usage: bench.py [--dof 100000 ...] [--k 20 ...] [--K K.mtx --M M.mtx]
                [--build DIR] [--no-scipy] [--no-single] [--out results.md]
                [--name NAME] [--repeat N]
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))


def compile_driver(build):
    exe = os.path.join(build, "rd_bench")
    libs = [os.path.join(build, "reduce", "libpz_reduce.a"),
            os.path.join(build, "core", "libpz_core.a")]
    for l in libs:
        if not os.path.exists(l):
            sys.exit(f"bench.py: {l} missing: build pz_reduce in {build} first")
    cmd = ["cc", "-O2", "-std=c11", "-D_GNU_SOURCE",
           "-I", os.path.join(ROOT, "core", "include"),
           "-I", os.path.join(ROOT, "reduce", "include"),
           os.path.join(HERE, "rd_bench.c"), "-o", exe] + libs + [
           "-lcholmod", "-lsuitesparseconfig", "-llapacke", "-lopenblas",
           "-ldmumps_seq", "-lmumps_common_seq", "-lpord_seq", "-lmpiseq_seq",
           "-lyaml", "-lxxhash", "-lstdc++", "-lm"]
    subprocess.run(cmd, check=True)
    return exe


def run_measured(cmd, env=None):
    """Run cmd, return (stdout, wall seconds)."""
    t0 = time.perf_counter()
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         env=env)
    out, err = p.communicate()
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        raise RuntimeError(f"{cmd[0]} failed: {err.decode()[-2000:]}")
    return out.decode(), wall


def wrap_rss(cmd):
    """Command that runs cmd and prints its peak RSS (kB) on stderr last."""
    return [sys.executable, os.path.abspath(__file__), "--rss-of", "--"] + cmd


def rss_of(cmd):
    """Run cmd as this helper's only child; print its output, then its peak
    RSS (RUSAGE_CHILDREN of a process with one child is that child's)."""
    import resource
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE)
    out, _ = p.communicate()
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    sys.stdout.write(out.decode())
    sys.stdout.write(json.dumps({"child_maxrss_kb": ru.ru_maxrss}) + "\n")
    sys.exit(p.returncode)


def scipy_worker(kpath, mpath, k, sigma, tol):
    import numpy as np
    import scipy.io
    import scipy.sparse as sp
    from scipy.sparse.linalg import eigsh
    K = scipy.io.mmread(kpath).tocsc()
    M = scipy.io.mmread(mpath).tocsc()
    t0 = time.perf_counter()
    w, V = eigsh(K, k=k, M=M, sigma=sigma, which="LM", tol=tol)
    t = time.perf_counter() - t0
    order = np.argsort(w)
    w, V = w[order], V[:, order]
    print(json.dumps({"t_total": t, "lambda": w.tolist(),
                      "resid": residuals(K, M, w, V)}))


def residuals(K, M, w, V):
    """The residual rd_modes_compute reports (reduce/modes.h): relative
    ||K phi - lambda M phi|| / (||K phi|| + |lambda| ||M phi||), and for a
    rigid-body mode (|lambda| <= 1e-12 max K_jj/M_jj, whose K phi is
    rounding noise) the backward error
    ||K phi - lambda M phi|| / ((||K||_1 + |lambda| ||M||_1) ||phi||)."""
    import numpy as np
    import scipy.sparse.linalg as sla
    KV = K @ V
    MV = M @ V
    rmax = float(np.max(K.diagonal() / M.diagonal()))
    kn = sla.norm(K, 1)
    mn = sla.norm(M, 1)
    r = []
    for i in range(len(w)):
        d = np.linalg.norm(KV[:, i] - w[i] * MV[:, i])
        if abs(w[i]) <= 1e-12 * rmax:
            r.append(float(d / ((kn + abs(w[i]) * mn) * np.linalg.norm(V[:, i]))))
        else:
            r.append(float(d / (np.linalg.norm(KV[:, i]) +
                                abs(w[i]) * np.linalg.norm(MV[:, i]))))
    return r


def last_json(text):
    objs = [json.loads(l) for l in text.splitlines() if l.startswith("{")]
    merged = {}
    for o in objs:
        merged.update(o)
    return merged


def main():
    if len(sys.argv) > 1 and sys.argv[1] == "--rss-of":
        rss_of(sys.argv[3:])
    if len(sys.argv) > 1 and sys.argv[1] == "--scipy-worker":
        a = sys.argv[2:]
        scipy_worker(a[0], a[1], int(a[2]), float(a[3]), float(a[4]))
        return
    ap = argparse.ArgumentParser()
    ap.add_argument("--dof", type=int, nargs="*", default=[100000])
    ap.add_argument("--k", type=int, nargs="*", default=[20])
    ap.add_argument("--K")
    ap.add_argument("--M")
    ap.add_argument("--build", default=os.path.join(ROOT, "build-reduce"))  # needs pz_reduce built
    ap.add_argument("--no-scipy", action="store_true")
    ap.add_argument("--no-single", action="store_true",
                    help="skip the single-vector peer (block = 0)")
    ap.add_argument("--block", type=int, default=-1,
                    help="ours: rd_modes_opts.block (-1: automatic)")
    ap.add_argument("--name", default="fe export",
                    help="model name in the table (with --K/--M)")
    ap.add_argument("--out", default=os.path.join(HERE, "results.md"))
    ap.add_argument("--out-append", action="store_true",
                    help="add the rows to those of an earlier run (results.json)")
    ap.add_argument("--tol", type=float, default=1e-10)
    ap.add_argument("--repeat", type=int, default=1,
                    help="runs of each solver, interleaved; the fastest is kept")
    ap.add_argument("--free", action="store_true",
                    help="free panel (6 rigid-body modes, exact degenerate pairs)")
    a = ap.parse_args()

    exe = compile_driver(a.build)
    env = dict(os.environ)
    # one BLAS thread for both solvers: on the shared 2-core machine two
    # threads spin in sched_yield (measured: 7.2 s with 1, 10.3 s with 2 at
    # 4e4 DOF, k = 50); set OPENBLAS_NUM_THREADS to override
    env.setdefault("OMP_NUM_THREADS", "1")
    env.setdefault("OPENBLAS_NUM_THREADS", "1")
    os.environ.update({k: env[k] for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS")})
    models = []
    tmp = tempfile.mkdtemp(prefix="rdbench")
    if a.K:
        models.append((a.name, a.K, a.M))
    else:
        for d in a.dof:
            out = os.path.join(tmp, f"panel{d}")
            subprocess.run([sys.executable, os.path.join(HERE, "shellmodel.py"),
                            "--dof", str(d), "--out", out] +
                           (["--free"] if a.free else []), check=True,
                           stdout=subprocess.DEVNULL)
            models.append((f"{'free' if a.free else 'cantilever'} panel",
                           os.path.join(out, "K.mtx"), os.path.join(out, "M.mtx")))
    rows = []
    for name, kp, mp in models:
        size_km = os.path.getsize(kp) + os.path.getsize(mp)
        for k in a.k:
            load = os.getloadavg()[0]
            best = None
            best_sg = None
            best_sc = None
            drv = lambda blk: wrap_rss([exe, kp, mp, str(k), "0", "1e-6",
                                        "1" if a.free else "0", str(blk)])
            factors = []                         # every run's factorization
            for rep in range(a.repeat):         # interleaved, minimum kept
                out, wall = run_measured(drv(a.block), env)
                o1 = last_json(out)
                factors.append(o1["t_factor"])
                if best is None or o1["t_total"] < best["t_total"]:
                    best = o1
                if not a.no_single:
                    out, wall = run_measured(drv(0), env)
                    g1 = last_json(out)
                    factors.append(g1["t_factor"])
                    if best_sg is None or g1["t_total"] < best_sg["t_total"]:
                        best_sg = g1
                if not a.no_scipy:
                    out, wall = run_measured(wrap_rss([sys.executable, os.path.abspath(__file__),
                                                       "--scipy-worker", kp, mp, str(k),
                                                       repr(o1["sigma"]), repr(a.tol)]), env)
                    s1 = last_json(out)
                    if best_sc is None or s1["t_total"] < best_sc["t_total"]:
                        best_sc = s1
            ours = best
            sigma = ours["sigma"]
            # bytes of K, M (CSC: 12 bytes per stored entry, lower triangle)
            # and of the supernodal factor (8 per value plus the indices)
            mem_kmf = (12 * (ours["nnz_K"] + ours["nnz_M"]) +
                       8.5 * ours["factor_nnz"]) / 2**20
            row = {"model": name, "n": ours["n"], "k": k, "kept": len(ours["freq_hz"]),
                   "load": load, "repeat": a.repeat,
                   "nruns": ours["nruns"],
                   "ours_t": ours["t_total"],
                   "ours_eig_t": ours["t_total"] - ours["t_inertia"],
                   "t_factor": ours["t_factor"],
                   "t_inertia": ours["t_inertia"],
                   "t_solve": ours.get("t_solve", 0.0),
                   "ours_rss": ours["child_maxrss_kb"] / 1024,
                   "ours_res": ours["max_resid"], "nops": ours["nops"],
                   "kmf_mb": mem_kmf, "sigma": sigma,
                   "f_ours": ours["freq_hz"]}
            row["block"] = ours.get("block", -1)
            row["factor_min"] = min(factors)
            row["ours_nops"] = ours["nops"]
            if best_sg is not None:
                g = best_sg
                row.update({"single_t": g["t_total"],
                            "single_eig_t": g["t_total"] - g["t_inertia"],
                            "single_factor": g["t_factor"],
                            "single_solve": g["t_solve"],
                            "single_nops": g["nops"],
                            "single_rss": g["child_maxrss_kb"] / 1024,
                            "single_res": g["max_resid"]})
                row["fdiff_single"] = max(abs(x - y) / y for x, y in
                                          zip(ours["freq_hz"], g["freq_hz"])
                                          if y > 1e-2)
            if best_sc is not None:
                import math
                sc = best_sc
                row.update({"scipy_t": sc["t_total"],
                            "scipy_rss": sc["child_maxrss_kb"] / 1024,
                            "scipy_res": max(sc["resid"]),
                            "f_scipy": [math.sqrt(max(l, 0)) / (2 * math.pi)
                                        for l in sc["lambda"]]})
                row["fdiff"] = max(abs(x - y) / y for x, y in
                                   zip(row["f_ours"], row["f_scipy"]) if y > 1e-2)
            rows.append(row)
            print(json.dumps(row), flush=True)
    jpath = os.path.splitext(a.out)[0] + ".json"
    if a.out_append and os.path.exists(jpath):
        rows = json.load(open(jpath)) + rows
    with open(jpath, "w") as f:
        json.dump(rows, f, indent=1)
    write_md(a.out, rows)


def write_md(path, rows):
    import platform
    lines = ["# reduce benchmark: block shift-invert Lanczos against single-vector Spectra and scipy eigsh", "",
             f"Machine: {platform.processor() or platform.machine()}, "
             f"{os.cpu_count()} cores; OPENBLAS/OMP threads: 1 where the "
             "model does not say '2 threads' (scripts/bench.sh sets them; "
             f"the last run here had {os.environ.get('OPENBLAS_NUM_THREADS', '2')}). "
             "Written by bench/reduce/bench.py (same K, M, sigma, run after "
             "run). Ours: `rd_modes_compute` with its default, block "
             "Lanczos (reduce/src/block.c) in blocks of p on the CHOLMOD "
             "supernodal LL' of K - sigma M (block solves by "
             "reduce/src/supersolve.c's kernels on that L, on two threads "
             "when OpenBLAS has two: the '2 threads' rows), then one inverse-iteration "
             "polish, Rayleigh-Ritz, the MUMPS inertia count and all checks. "
             "Single: the same with block = 0, Spectra's single-vector "
             "SymEigsSolver on the same factor and operator (the issue's "
             "'single-vector Spectra + CHOLMOD'). 'solve' = total less the "
             "MUMPS inertia count (which proves no mode is missed; the peers "
             "have none): factorization, Lanczos, polish, Rayleigh-Ritz and "
             "the checks. 'common factorization': the ratio with both "
             "factorizations (the same code on the same matrix) replaced by "
             "the fastest of the row's runs, since their spread is noise of "
             "the shared machine. scipy: `eigsh(K, k, M, sigma, tol=1e-10)` (ARPACK, "
             "SuperLU), time of the call only (matrices already read). "
             "Residual: max over pairs of "
             "||K phi - lambda M phi|| / (||K phi|| + |lambda| ||M phi||), "
             "computed the same way for all. Memory: peak RSS of the "
             "process; 'K+M+L' the bytes of K, M and the Cholesky factor. "
             "'load': the 1-minute load average when the row started (other "
             "engineers share the 2 cores; with 'runs' > 1 the solvers ran "
             "that many times, interleaved, and the fastest run is shown). "
             "'kept' > k: a degenerate partner of the k-th mode kept too.", "",
             "| model | DOF | load | runs | k (kept) | p | ours total s | ours solve s (factor) | vectors ours / single "
             "| single solve s (factor) | ratio ours/single (solve) | same, common factorization | scipy s | ratio scipy/ours (total) "
             "| ours RSS MB | K+M+L MB | RSS / (K+M+L) | single RSS MB | scipy RSS MB "
             "| residual ours / single / scipy | max rel. freq. diff single, scipy |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    f = lambda v, fmt: (fmt.format(v) if v is not None else "-")

    def common(r):
        """ours/single with both factorizations replaced by the fastest
        factorization of the row's runs (the same code on the same matrix:
        their spread is the machine's noise, up to 2x here)"""
        if r.get("single_factor") is None or r.get("factor_min") is None:
            return "-"
        fm = r["factor_min"]
        o = r["ours_eig_t"] - r["t_factor"] + fm
        s_ = r["single_eig_t"] - r["single_factor"] + fm
        return f"{o / s_:.2f}"
    for r in rows:
        g = r.get
        lines.append("| " + " | ".join([
            r["model"], str(r["n"]), f"{g('load', 0.0):.1f}", str(g("repeat", 1)),
            f"{r['k']} ({g('kept', r['k'])})", str(g("block", "-")),
            f"{r['ours_t']:.2f}",
            f"{r['ours_eig_t']:.2f} ({g('t_factor', 0.0):.2f})",
            f"{g('ours_nops', g('nops', 0))} / {g('single_nops', '-')}",
            f(g("single_eig_t"), "{:.2f}") + (f" ({g('single_factor'):.2f})" if g("single_factor") else ""),
            f(g("single_eig_t") and r["ours_eig_t"] / g("single_eig_t"), "{:.2f}"),
            common(r),
            f(g("scipy_t"), "{:.2f}"),
            f(g("scipy_t") and g("scipy_t") / r["ours_t"], "{:.1f}"),
            f"{r['ours_rss']:.0f}", f"{r['kmf_mb']:.0f}",
            f"{r['ours_rss'] / r['kmf_mb']:.2f}",
            f(g("single_rss"), "{:.0f}"), f(g("scipy_rss"), "{:.0f}"),
            f"{r['ours_res']:.1e} / " + f(g("single_res"), "{:.1e}") + " / " +
            f(g("scipy_res"), "{:.1e}"),
            f(g("fdiff_single"), "{:.1e}") + ", " + f(g("fdiff"), "{:.1e}")]) + " |")
    lines.append("")
    with open(path, "w") as fh:
        fh.write("\n".join(lines))


if __name__ == "__main__":
    main()
