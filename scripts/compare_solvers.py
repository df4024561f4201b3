#!/usr/bin/env python3
"""One solver comparison table, qpbenchmark's way, for Rust and Python solvers.

Reads results rows in qpbenchmark's columns (problem, solver, settings, runtime, found,
primal_residual, dual_residual, duality_gap) from:
  * qpbenchmark's results CSV of ``problems/ivf_testset.py`` (Python solvers through qpsolvers:
    wall time of ``qpsolvers.solve_problem``),
  * ``ivf bench-problems`` CSVs (Rust solvers: wall time of ``QpSolver::solve``, best of N),
  * ``scripts/bench_daqp.py`` CSVs (DAQP: its own timers, setup + solve, best of N),
keeps the problems every solver has a row for, and computes per settings level and solver, as
qpbenchmark's report does: the success rate (found, and primal residual, dual residual and
duality gap within the level's tolerances, and runtime within the time limit) and the shifted
geometric means (shift 10) of runtime, primal and dual residual and duality gap (failures at the
tolerance or time limit, residuals floored at the tolerance), normalised to the best solver.

qpbenchmark's shift of 10 is in seconds: on problems solved in microseconds it makes every
runtime mean equal to 1.0000 to five digits, so the table adds ``runtime_shgeom_us``, the shifted
geometric mean of the runtime in microseconds with a shift of 10 us (ours), not normalised.

Writes ``--out`` (CSV) and a markdown table beside it (``.md``), with the machine, the commit and
the version of every solver. Exit 2 on a missing or malformed input file.
"""

import argparse
import csv
import importlib.metadata
import importlib.util
import json
import os
import re
import sys
import time

import numpy as np

from ivfscripts import ROOT, commit, machine, shifted_geometric_mean, write_atomic  # noqa: E402
COLUMNS = ["problem", "solver", "settings", "runtime", "found", "primal_residual", "dual_residual", "duality_gap"]
PYTHON_SOLVERS = {
    "clarabel": "clarabel", "daqp": "daqp", "highs": "highspy", "osqp": "osqp", "piqp": "piqp",
    "proxqp": "proxsuite", "qpalm": "qpalm", "quadprog": "quadprog", "cvxopt": "cvxopt", "ecos": "ecos",
    "scs": "scs", "qpoases": "qpoases", "hpipm": "hpipm_python", "qpswift": "qpswift",
    # Our solver through its Python package (crates/python), registered with qpsolvers.
    "ivf_goldfarb_idnani": "ivf",
}


class InputError(Exception):
    """A results file is missing or malformed; the message names it."""


def read_rows(path, timer, rename=None):
    try:
        with open(path, newline="") as f:
            r = csv.DictReader(f)
            missing = [c for c in COLUMNS if c not in (r.fieldnames or [])]
            if missing:
                raise InputError(f"{path}: missing columns {missing} (expected qpbenchmark's results columns)")
            rows = []
            for i, row in enumerate(r, start=2):
                try:
                    found = {"true": True, "false": False}[row["found"].strip().lower()]
                    num = {c: float(row[c]) if row[c] not in ("", None) else np.inf for c in COLUMNS[3:] if c != "found"}
                except (KeyError, ValueError) as e:
                    raise InputError(f"{path}: line {i} is malformed ({e})")
                solver = rename(row["solver"]) if rename else row["solver"]
                rows.append(dict(problem=row["problem"], solver=solver, settings=row["settings"], found=found,
                                 timer=timer, **num))
            return rows
    except OSError as e:
        raise InputError(f"{path}: cannot read it ({e})")
    except UnicodeDecodeError as e:
        raise InputError(f"{path}: not a text CSV file ({e})")


def tolerances():
    """The test set's tolerances per settings level (problems/ivf_testset.py, built as qpbenchmark builds it)."""
    spec = importlib.util.spec_from_file_location("ivf_testset", os.path.join(ROOT, "problems", "ivf_testset.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.IvfTestset().tolerances


def summarise(rows, tols):
    by_solver = {}
    for r in rows:
        by_solver.setdefault(r["solver"], set()).add(r["problem"])
    common = set.intersection(*by_solver.values()) if by_solver else set()
    rows = [r for r in rows if r["problem"] in common]
    out = []
    for settings in sorted({r["settings"] for r in rows}):
        if settings not in tols:
            continue
        t = tols[settings]
        level = [r for r in rows if r["settings"] == settings]
        solvers = sorted({r["solver"] for r in level})
        stats = {}
        for s in solvers:
            mine = [r for r in level if r["solver"] == s]
            ok = [r["found"] and r["primal_residual"] <= t.primal and r["dual_residual"] <= t.dual
                  and r["duality_gap"] <= t.gap and r["runtime"] <= t.runtime for r in mine]
            val = lambda k, fail, floor=None: [
                max(r[k], floor) if floor is not None and r["found"] else (r[k] if r["found"] else fail) for r in mine]
            stats[s] = dict(
                n=len(mine), success=100.0 * sum(ok) / len(mine), timer=mine[0]["timer"],
                runtime=shifted_geometric_mean(val("runtime", t.runtime), 10.0),
                runtime_us=shifted_geometric_mean(np.array(val("runtime", t.runtime)) * 1e6, 10.0),
                primal=shifted_geometric_mean(val("primal_residual", t.primal, t.primal), 10.0),
                dual=shifted_geometric_mean(val("dual_residual", t.dual, t.dual), 10.0),
                gap=shifted_geometric_mean(val("duality_gap", t.gap, t.gap), 10.0),
            )
        best = {k: min(v[k] for v in stats.values()) for k in ("runtime", "primal", "dual", "gap")}
        for s in solvers:
            v = stats[s]
            out.append(dict(settings=settings, solver=s, timer=v["timer"], problems=v["n"],
                            success_rate_pct=round(v["success"], 2),
                            runtime_shgeom=v["runtime"] / best["runtime"],
                            runtime_shgeom_us=v["runtime_us"],
                            primal_residual_shgeom=v["primal"] / best["primal"],
                            dual_residual_shgeom=v["dual"] / best["dual"],
                            duality_gap_shgeom=v["gap"] / best["gap"]))
    return out, len(common)


def versions(solvers):
    v = {}
    for s in solvers:
        if s.startswith("goldfarb-idnani") or "-rust" in s:  # timed by ivf bench-problems
            continue
        pkg = PYTHON_SOLVERS.get(s.split("_own")[0], s)
        try:
            v[s] = importlib.metadata.version(pkg)
        except importlib.metadata.PackageNotFoundError:
            v[s] = "?"
    for pkg in ("qpsolvers", "qpbenchmark"):
        try:
            v[pkg] = importlib.metadata.version(pkg)
        except importlib.metadata.PackageNotFoundError:
            pass
    lock = os.path.join(ROOT, "Cargo.lock")
    if os.path.exists(lock):
        text = open(lock).read()
        for crate in ("clarabel", "osqp", "osqp-sys", "nalgebra"):
            m = re.search(r'name = "%s"\nversion = "([^"]+)"' % re.escape(crate), text)
            if m:
                v[f"rust {crate}"] = m.group(1)
    return v


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--qpbenchmark", default=os.path.join(ROOT, "results", "qpbenchmark", "ivf_testset.csv"))
    ap.add_argument("--rust", action="append", default=None, help="ivf bench-problems results.csv (repeatable)")
    ap.add_argument("--daqp", action="append", default=None, help="scripts/bench_daqp.py CSV (repeatable)")
    ap.add_argument("--out", default=os.path.join(ROOT, "results", "solver_comparison.csv"))
    a = ap.parse_args()
    rust = a.rust or [os.path.join(ROOT, "results", "bench_problems", "results.csv")]
    # With no file named, the default files of results/ (the DAQP one when it exists).
    default_daqp = os.path.join(ROOT, "results", "daqp_own_timers.csv")
    daqp = a.daqp if a.daqp is not None else ([default_daqp] if a.rust is None and os.path.exists(default_daqp) else [])
    try:
        rows = read_rows(a.qpbenchmark, "wall time through qpsolvers (qpbenchmark)")
        for p in rust:
            rows += read_rows(p, "wall time of Rust QpSolver::solve, best of N")
        for p in daqp:
            rows += read_rows(p, "DAQP's own timers (setup + solve), best of N", rename=lambda s: f"{s}_own_timers")
        tols = tolerances()
    except InputError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    table, n_common = summarise(rows, tols)
    if not table:
        print("error: no problem has a row from every solver", file=sys.stderr)
        return 2
    buf = []
    w = csv.DictWriter(_Lines(buf), fieldnames=list(table[0]))
    w.writeheader()
    w.writerows(table)
    write_atomic(a.out, "".join(buf))
    solvers = sorted({r["solver"] for r in table})
    ver = versions(solvers)
    md = [f"# Solver comparison ({n_common} problems, every solver)", "",
          f"Machine: {machine()}. Commit: {commit()}. Inputs: {a.qpbenchmark}, {', '.join(rust + daqp)}.", "",
          "Success: found, residuals and gap within the level's tolerances (default 1, high_accuracy 1e-9, "
          "low_accuracy 1e-3, qpbenchmark's), runtime within 1 s. Shifted geometric means (shift 10) normalised "
          "to the best solver (1 = best); `runtime (us)` is ours: shift 10 us, absolute.", "",
          "| settings | solver | timer | success (%) | runtime | runtime (us) | primal res. | dual res. | gap |",
          "| --- | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: |"]
    for r in table:
        md.append(f"| {r['settings']} | {r['solver']} | {r['timer']} | {r['success_rate_pct']:.1f} | "
                  f"{r['runtime_shgeom']:.5f} | {r['runtime_shgeom_us']:.2f} | {r['primal_residual_shgeom']:.2f} | "
                  f"{r['dual_residual_shgeom']:.2f} | {r['duality_gap_shgeom']:.2f} |")
    md += ["", "Versions: " + ", ".join(f"{k} {v}" for k, v in sorted(ver.items())), ""]
    md_path = os.path.splitext(a.out)[0] + ".md"
    write_atomic(md_path, "\n".join(md))
    write_atomic(os.path.splitext(a.out)[0] + ".manifest.json", json.dumps(dict(
        command=sys.argv, commit=commit(), machine=machine(), unix_time_s=int(time.time()), problems=n_common, versions=ver,
        inputs=[a.qpbenchmark] + rust + daqp), indent=1) + "\n")
    print("\n".join(md))
    print(f"wrote {a.out} and {md_path}")
    return 0


class _Lines:
    def __init__(self, buf):
        self.buf = buf

    def write(self, s):
        self.buf.append(s)


if __name__ == "__main__":
    sys.exit(main())
