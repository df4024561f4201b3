#!/usr/bin/env python3
"""Validate the Rust QP solutions of an exported I-VF problem set against solvers we did not write.

Every problem (``problems/<set>/*.json``, schema in ``problems/README.md``) is solved with
piqp (dense interface) and proxsuite (proxqp dense) directly at tight tolerances and compared
with the Rust solutions stored in the JSON file; the problem's ``.npz`` file (qpsolvers'
``Problem.load``) is checked to hold the same problem. ``--via-qpsolvers`` also runs every solver
qpsolvers finds (most at their default accuracy: the solver comparison, ``compare_solvers.py``,
is the place for them).

Writes ``results/qp_validation.csv`` with qpbenchmark's columns (problem, solver, settings,
runtime, found, primal_residual, dual_residual, duality_gap) plus ``max_abs_diff_vs_rust``,
``status`` and ``runtime_source``; prints a summary. Exit code 1 when a solver disagrees with
the Rust solutions by more than the tolerance, or fails a problem that the Rust solvers solved;
2, with a message naming the file and no traceback, on a malformed problem file (not JSON, not
UTF-8, a "solved" solution whose x is null or non-finite, a corrupt .npz) or an unwritable --out.

Runtimes: piqp's and proxsuite's own timers (``info.run_time``, setup included, microseconds
converted to seconds); wall time around ``solve_problem`` for solvers called through qpsolvers.
"""

import argparse
import csv
import glob
import json
import math
import os
import sys
import tempfile
import time

import numpy as np

from ivfscripts import shifted_geometric_mean

TOL = 1e-6
# Tolerances for the reference solvers: tight enough that their own error stays far below TOL
# on the ill-conditioned problems (Hessian on, near singular configurations).
TIGHT = {
    "piqp": dict(eps_abs=1e-12, eps_rel=1e-12, eps_duality_gap_abs=1e-12, eps_duality_gap_rel=1e-12),
    "proxqp": dict(eps_abs=1e-10, eps_rel=0.0, max_iter=100_000),
}
N, M = 7, 6


class ProblemFileError(Exception):
    """A problem file is malformed; the message names the file and the field."""


def read_problem(path):
    try:
        with open(path, encoding="utf-8") as f:
            doc = json.load(f)
    except (OSError, UnicodeDecodeError, ValueError) as e:
        raise ProblemFileError(f"{path}: not a readable JSON file ({type(e).__name__}: {e})")
    if not isinstance(doc, dict):
        raise ProblemFileError(f"{path}: expected a JSON object, found {type(doc).__name__}")

    def field(name, shape, unbounded=None):
        if name not in doc:
            raise ProblemFileError(f"{path}: field {name} is missing")
        v = doc[name]
        if v is None:
            if unbounded is None:
                raise ProblemFileError(f"{path}: field {name} is null, expected shape {shape}")
            return np.full(shape, unbounded)
        try:
            a = np.array([[unbounded if x is None else x for x in r] for r in v] if len(shape) == 2
                         else [unbounded if x is None else x for x in v], dtype=float)
        except (TypeError, ValueError) as e:
            raise ProblemFileError(f"{path}: field {name} is not numeric ({e})")
        if a.shape != shape:
            raise ProblemFileError(f"{path}: field {name} has shape {a.shape}, expected {shape}")
        if np.isnan(a).any():
            raise ProblemFileError(f"{path}: field {name} contains NaN")
        return a

    p = dict(P=field("P", (N, N)), q=field("q", (N,)), A=field("A", (M, N)),
             l=field("l", (M,), -math.inf), u=field("u", (M,), math.inf),
             lb=field("lb", (N,), -math.inf), ub=field("ub", (N,), math.inf))
    sols = doc.get("solutions")
    if not isinstance(sols, dict) or not sols:
        raise ProblemFileError(f"{path}: field solutions is missing or empty")
    rust = {}
    for name, s in sols.items():
        if not isinstance(s, dict) or "status" not in s:
            raise ProblemFileError(f"{path}: field solutions.{name}.status is missing")
        x = s.get("x")
        if s["status"] == "solved":
            # A "solved" status with a null or non-finite x is a broken file, never a pass
            # (max() over NaN differences would skip it).
            if (not isinstance(x, list) or len(x) != N
                    or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in x)):
                raise ProblemFileError(f"{path}: field solutions.{name}.x: status is solved, expected {N} finite numbers, found {x!r:.120}")
            rust[name] = np.array(x, dtype=float)
        else:
            rust[name] = None
    return doc.get("name", os.path.basename(path)), p, rust


def residuals(p, x, y_rows, z_box):
    """Primal residual (max violation), dual residual |Px + q + A'y + z| in OSQP's sign convention."""
    ax = p["A"] @ x
    primal = max(0.0, np.max(p["l"] - ax), np.max(ax - p["u"]),
                 np.max(p["lb"] - x), np.max(x - p["ub"]))
    dual = None
    if y_rows is not None:
        dual = float(np.max(np.abs(p["P"] @ x + p["q"] + p["A"].T @ y_rows + z_box)))
    return float(primal), dual


def split_rows(p):
    eq = p["l"] == p["u"]
    return eq, ~eq


def solve_piqp(p):
    import piqp
    eq, ineq = split_rows(p)
    s = piqp.DenseSolver()
    s.settings.eps_abs = 1e-12
    s.settings.eps_rel = 1e-12
    s.settings.eps_duality_gap_abs = 1e-12
    s.settings.eps_duality_gap_rel = 1e-12
    s.settings.compute_timings = True
    f = lambda a: np.asfortranarray(a)
    s.setup(f(p["P"]), p["q"], f(p["A"][eq]), p["l"][eq], f(p["A"][ineq]), p["l"][ineq], p["u"][ineq],
            p["lb"], p["ub"])
    status = s.solve()
    r = s.result
    found = status == piqp.PIQP_SOLVED
    y = np.zeros(M)
    y[eq] = r.y
    y[ineq] = r.z_u - r.z_l
    zb = r.z_bu - r.z_bl
    return dict(found=found, status=str(status).split(".")[-1], x=np.array(r.x) if found else None,
                y=y, z=zb, runtime=r.info.run_time, gap=r.info.duality_gap, source="piqp info.run_time")


def solve_proxsuite(p):
    import proxsuite
    eq, ineq = split_rows(p)
    box = np.isfinite(p["lb"]) | np.isfinite(p["ub"])
    C = np.vstack([p["A"][ineq], np.eye(N)[box]])
    lo = np.concatenate([p["l"][ineq], p["lb"][box]])
    hi = np.concatenate([p["u"][ineq], p["ub"][box]])
    qp = proxsuite.proxqp.dense.QP(N, int(eq.sum()), C.shape[0])
    qp.settings.eps_abs = 1e-10
    qp.settings.eps_rel = 0.0
    qp.settings.verbose = False
    qp.settings.compute_timings = True
    qp.init(p["P"], p["q"], p["A"][eq], p["l"][eq], C, lo, hi)
    qp.solve()
    r = qp.results
    found = r.info.status == proxsuite.proxqp.PROXQP_SOLVED
    y = np.zeros(M)
    y[eq] = r.y
    n_in = int(ineq.sum())
    y[ineq] = r.z[:n_in]
    zb = np.zeros(N)
    zb[box] = r.z[n_in:]
    # proxsuite reports times in microseconds.
    return dict(found=found, status=str(r.info.status).split(".")[-1], x=np.array(r.x) if found else None,
                y=y, z=zb, runtime=r.info.run_time * 1e-6, gap=r.info.duality_gap,
                source="proxsuite info.run_time")


def solve_qpsolvers(npz_path, solver):
    import qpsolvers
    problem = qpsolvers.Problem.load(npz_path)
    t0 = time.perf_counter()
    sol = qpsolvers.solve_problem(problem, solver=solver, **TIGHT.get(solver, {}))
    runtime = time.perf_counter() - t0
    found = bool(sol.found)
    out = dict(found=found, status="solved" if found else "not_found", x=sol.x if found else None,
               runtime=runtime, source="wall time (qpsolvers.solve_problem)", qpsolvers_solution=sol)
    return out


def check_npz(npz_path, p, rust_solved):
    """The .npz holds the same problem as the JSON: same P and q, and every Rust solution
    satisfies its G x <= h, A x = b and bounds. Returns an error message or None."""
    import qpsolvers
    try:
        pr = qpsolvers.Problem.load(npz_path)
    except Exception as e:  # numpy raises several types for a corrupt archive
        raise ProblemFileError(f"{npz_path}: not a readable qpsolvers .npz file ({type(e).__name__}: {e})")
    if not (np.array_equal(pr.P, p["P"]) and np.array_equal(pr.q, p["q"])):
        return f"{npz_path}: P or q differ from the JSON"
    for x in rust_solved.values():
        viol = 0.0
        if pr.G is not None:
            viol = max(viol, float(np.max(pr.G @ x - pr.h)))
        if pr.A is not None:
            viol = max(viol, float(np.max(np.abs(pr.A @ x - pr.b))))
        if pr.lb is not None:
            viol = max(viol, float(np.max(pr.lb - x)))
        if pr.ub is not None:
            viol = max(viol, float(np.max(x - pr.ub)))
        if viol > 1e-8:
            return f"{npz_path}: a Rust solution violates the .npz constraints by {viol:.3e}"
    return None


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sets", nargs="*", help="problem folders (default: problems/*/)")
    ap.add_argument("--out", default="results/qp_validation.csv")
    ap.add_argument("--tol", type=float, default=TOL)
    ap.add_argument("--via-qpsolvers", action="store_true",
                    help="also run every solver qpsolvers finds on the .npz files, piqp and proxqp included "
                         "(one-sided G x <= h layout; proxqp then reports false infeasibility on some near-target "
                         "problems; solvers without tight settings here fail the 1e-6 agreement: the solver "
                         "comparison, scripts/compare_solvers.py, compares them at qpbenchmark's levels instead)")
    args = ap.parse_args()
    sets = args.sets or sorted(d for d in glob.glob("problems/*/") if glob.glob(os.path.join(d, "*.json")))
    # manifest.json (how the set was made) sits beside the problems.
    files = sorted(f for d in sets for f in glob.glob(os.path.join(d, "*.json"))
                   if os.path.basename(f) != "manifest.json")
    if not files:
        print("no problem files found", file=sys.stderr)
        return 2
    import qpsolvers
    direct = {"piqp", "proxqp"}
    extra = [s for s in qpsolvers.available_solvers if args.via_qpsolvers]
    del direct
    rows, failures = [], []
    for path in files:
        try:
            name, p, rust = read_problem(path)
        except ProblemFileError as e:
            print(f"error: {e}", file=sys.stderr)
            return 2
        rust_solved = {k: v for k, v in rust.items() if v is not None}
        npz = os.path.join(os.path.dirname(path), "npz", os.path.basename(path)[:-5] + ".npz")
        runs = [("piqp", "dense, eps 1e-12", lambda: solve_piqp(p)),
                ("proxsuite", "proxqp dense, eps_abs 1e-10", lambda: solve_proxsuite(p))]
        if not os.path.exists(npz):
            print(f"error: {npz}: missing (every problem has a qpsolvers .npz beside its JSON)", file=sys.stderr)
            return 2
        try:
            layout_error = check_npz(npz, p, rust_solved)
        except ProblemFileError as e:
            print(f"error: {e}", file=sys.stderr)
            return 2
        if layout_error:
            failures.append(f"{name}: {layout_error}")
        if extra:
            runs += [(f"qpsolvers:{s}", "qpsolvers " + (", ".join(f"{k}={v}" for k, v in TIGHT.get(s, {}).items()) or "defaults"),
                      (lambda s=s: solve_qpsolvers(npz, s))) for s in extra]
        for solver, settings, run in runs:
            try:
                r = run()
            except Exception as e:  # a solver crash is a failure to record, not to hide
                r = dict(found=False, status=f"error: {type(e).__name__}: {e}", x=None, runtime=math.nan, source="")
            diff = math.nan
            primal = dual = gap = math.nan
            if r["x"] is not None:
                x = np.asarray(r["x"], dtype=float)
                if "qpsolvers_solution" in r:
                    s = r["qpsolvers_solution"]
                    primal, dual, gap = s.primal_residual(), s.dual_residual(), s.duality_gap()
                else:
                    primal, dual = residuals(p, x, r["y"], r["z"])
                    gap = r["gap"]
                if rust_solved:
                    diff = max(float(np.max(np.abs(x - v))) for v in rust_solved.values())
            if rust_solved and not r["found"]:
                failures.append(f"{name}: {solver} failed ({r['status']}) where the Rust solvers solved it")
            elif rust_solved and not diff <= args.tol * max(1.0, max(np.max(np.abs(v)) for v in rust_solved.values())):
                failures.append(f"{name}: {solver} differs from Rust by {diff:.3e}")
            elif not rust_solved and r["found"]:
                print(f"note: {name}: {solver} solved a problem every Rust solver reported {set(rust.values()) and 'unsolved'}")
            rows.append(dict(problem=name, solver=solver, settings=settings, runtime=r["runtime"], found=r["found"],
                             primal_residual=primal, dual_residual=dual, duality_gap=gap,
                             max_abs_diff_vs_rust=diff, status=r["status"], runtime_source=r["source"]))
    try:
        out_dir = os.path.dirname(os.path.abspath(args.out))
        os.makedirs(out_dir, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=out_dir, prefix=".qp_validation.")
        with os.fdopen(fd, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
            w.writeheader()
            w.writerows(rows)
        os.replace(tmp, args.out)
    except OSError as e:
        print(f"error: --out {args.out}: cannot write it ({e})", file=sys.stderr)
        return 2
    print(f"{len(files)} problems, {len(rows)} solves -> {args.out}")
    print(f"{'solver':<22} {'success':>9} {'shgeom runtime [s]':>19} {'worst diff vs Rust':>19} {'worst primal res':>17}")
    for solver in dict.fromkeys(r["solver"] for r in rows):
        rs = [r for r in rows if r["solver"] == solver]
        ok = [r for r in rs if r["found"]]
        times = [r["runtime"] for r in rs if r["found"] and not math.isnan(r["runtime"])]
        diffs = [r["max_abs_diff_vs_rust"] for r in ok if not math.isnan(r["max_abs_diff_vs_rust"])]
        prim = [r["primal_residual"] for r in ok]
        print(f"{solver:<22} {100 * len(ok) / len(rs):8.1f}% {shifted_geometric_mean(times) if times else math.nan:19.3e} "
              f"{max(diffs) if diffs else math.nan:19.3e} {max(prim) if prim else math.nan:17.3e}")
    if failures:
        print(f"\n{len(failures)} disagreements or failures:", file=sys.stderr)
        for m in failures[:50]:
            print("  " + m, file=sys.stderr)
        return 1
    print("all solvers agree with the Rust solutions")
    return 0


if __name__ == "__main__":
    sys.exit(main())
