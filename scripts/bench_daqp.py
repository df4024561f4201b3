#!/usr/bin/env python3
"""DAQP on an exported problem folder by the protocol of `ivf bench-problems`.

Each problem (``DIR/*.json``, schema ivf-qp/1) is solved ``--repeat`` times with DAQP (PyPI
``daqp``, the C solver); the row keeps the best and the median of DAQP's own timers, setup +
solve (``info["setup_time"] + info["solve_time"]``), which exclude the Python call. Rows are
written in the columns of ``ivf bench-problems`` (qpbenchmark's results columns first), so the
two files concatenate. Variable bounds are DAQP simple bounds; rows with ``l == u`` are equality
constraints (sense 5). Exit 2 on a malformed problem file.
"""

import argparse
import csv
import glob
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

DAQP_INF = 1e30  # DAQP's "no bound"


def load(path):
    try:
        with open(path) as f:
            d = json.load(f)
        P = np.array(d["P"], dtype=float)
        q = np.array(d["q"], dtype=float)
        A = np.array(d["A"], dtype=float)
        inf = lambda v, s: np.array([s * np.inf if x is None else x for x in v], dtype=float)
        l, u = inf(d["l"], -1), inf(d["u"], 1)
        n = len(q)
        lb = inf(d["lb"], -1) if d["lb"] is not None else np.full(n, -np.inf)
        ub = inf(d["ub"], 1) if d["ub"] is not None else np.full(n, np.inf)
        ref = None
        for s in ("clarabel", "goldfarb-idnani"):
            sol = d.get("solutions", {}).get(s)
            if sol and sol.get("status") == "solved" and sol.get("x") and None not in sol["x"]:
                x = np.array(sol["x"], dtype=float)
                ref = 0.5 * x @ P @ x + q @ x
                break
        return P, q, A, l, u, lb, ub, ref
    except (OSError, ValueError, KeyError, TypeError) as e:
        raise SystemExit(f"error: {path}: not a readable ivf-qp/1 problem ({e})")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("dirs", nargs="+", help="problem folders")
    ap.add_argument("--repeat", type=int, default=30)
    ap.add_argument("--out", default=None)
    a = ap.parse_args()
    import daqp

    jobs = []
    for d in a.dirs:
        files = sorted(f for f in glob.glob(os.path.join(d, "*.json")) if not f.endswith("manifest.json"))
        if not files:
            print(f"error: {d}: no .json problem files", file=sys.stderr)
            return 2
        family = os.path.basename(os.path.normpath(os.path.abspath(d)))
        jobs += [(family, f) for f in files]
    rows, best_found = [], []
    for family, f in jobs:
        P, q, A, l, u, lb, ub, ref = load(f)
        n = len(q)
        cl = lambda v: np.clip(v, -DAQP_INF, DAQP_INF)
        bupper = np.concatenate([cl(ub), cl(u)])
        blower = np.concatenate([cl(lb), cl(l)])
        sense = np.zeros(len(bupper), dtype=np.int32)
        sense[n:][l == u] = 5
        times, walls = [], []
        for _ in range(a.repeat):
            w0 = time.perf_counter()
            x, fval, flag, info = daqp.solve(P, q, A, bupper, blower, sense)
            walls.append(time.perf_counter() - w0)
            times.append(info["setup_time"] + info["solve_time"])
        times.sort()
        walls.sort()
        found = flag == 1
        lam = np.asarray(info["lam"])
        if found:
            z, y = lam[:n], lam[n:]
            Ax = A @ x
            primal = max(0.0, np.max(np.r_[l - Ax, Ax - u, lb - x, x - ub]))
            dual = np.abs(P @ x + q + A.T @ y + z).max()
            term = lambda m, lo, hi: np.sum(np.where(m > 0, m * np.where(np.isinf(hi), 0, hi), np.where(m < 0, m * np.where(np.isinf(lo), 0, lo), 0.0)))
            gap = abs(x @ P @ x + q @ x + term(y, l, u) + term(z, lb, ub))
            cost_error = abs(fval - ref) if ref is not None else ""
            best_found.append(times[0])
        else:
            primal = dual = gap = float("inf")
            cost_error = ""
        name = os.path.splitext(os.path.basename(f))[0]
        rows.append({
            "problem": f"{family}/{name}", "solver": "daqp", "settings": "default",
            "runtime": times[0], "found": found, "primal_residual": primal, "dual_residual": dual,
            "duality_gap": gap, "cost_error": cost_error, "iterations": info["iterations"],
            "runtime_median": times[len(times) // 2], "repeat": a.repeat, "family": family,
            "start": "cold", "runtime_source": "DAQP's own timers, setup + solve, best of repeat",
            "wall_time_python": walls[0],
        })
    best_found.sort()
    med = best_found[len(best_found) // 2] * 1e6 if best_found else float("nan")
    p90 = best_found[max(0, int(np.ceil(0.9 * len(best_found))) - 1)] * 1e6 if best_found else float("nan")
    print(f"daqp {daqp.__version__ if hasattr(daqp, '__version__') else ''}: {len(best_found)}/{len(rows)} found, "
          f"setup + solve best of {a.repeat}: median {med:.3f} us, p90 {p90:.3f} us over found problems")
    if a.out:
        d = os.path.dirname(os.path.abspath(a.out))
        os.makedirs(d, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=d, prefix=".daqp.")
        with os.fdopen(fd, "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
        os.replace(tmp, a.out)
        print(f"rows: {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
