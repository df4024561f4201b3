#!/usr/bin/env python3
"""The Python call overhead of the control step: `ivf.Controller.step` from Python against the
same steps timed inside Rust (`Controller.time_steps`, no Python call between them), per
back-end, on exp2's controller (its fixture, arm and settings) at states around its start.

Per state: the median over `--repeat` rounds of `--number` calls, per call; the table gives the
median over states of each and of their difference (the overhead). One CSV row per back-end
(`--out`, default results/python_step.csv, written whole), with commit, machine and date.
Needs the package installed (bash scripts/test.sh, or scripts/test-python.sh --build-only).

    scripts/.venv/bin/python scripts/bench_python_step.py [--states 20] [--repeat 7] [--number 500]
"""

import argparse
import csv
import datetime
import io
import os
import statistics
import sys
import timeit

import numpy as np

import ivf

from ivfscripts import ROOT, commit, machine, write_atomic  # noqa: E402

BACKENDS = ["qp-goldfarb-idnani", "classical"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--experiment", default="exp2")
    ap.add_argument("--states", type=int, default=20)
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--number", type=int, default=500)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", default=os.path.join(ROOT, "results", "python_step.csv"))
    a = ap.parse_args()
    for name in ("states", "repeat", "number"):
        if getattr(a, name) < 1:
            print(f"error: --{name} {getattr(a, name)}: expected a positive count", file=sys.stderr)
            return 2
    rows = []
    for backend in BACKENDS:
        try:
            c = ivf.Controller.from_experiment(a.experiment, backend=backend)
        except ValueError as e:
            print(f"error: --experiment {a.experiment}: {e}", file=sys.stderr)
            return 2
        rng = np.random.default_rng(a.seed)
        py, rust = [], []
        for _ in range(a.states):
            q = np.array(c.q0) + rng.uniform(-0.05, 0.05, 7)
            f, t = rng.uniform(-5.0, 5.0, 3), rng.uniform(-0.3, 0.3, 3)
            c.step(q, f, t)  # warm
            py.append(statistics.median(
                timeit.repeat(lambda: c.step(q, f, t), number=a.number, repeat=a.repeat)) / a.number)
            rust.append(statistics.median(
                c.time_steps(q, f, t, a.number) for _ in range(a.repeat)) / a.number)
        overhead = [p - r for p, r in zip(py, rust)]
        rows.append({
            "backend": backend, "experiment": a.experiment, "states": a.states,
            "python_step_us": statistics.median(py) * 1e6, "rust_step_us": statistics.median(rust) * 1e6,
            "overhead_us": statistics.median(overhead) * 1e6,
            "ratio": statistics.median(p / r for p, r in zip(py, rust)),
            "repeat": a.repeat, "number": a.number, "seed": a.seed, "commit": commit(),
            "machine": machine(), "date": datetime.date.today().isoformat(),
            "command": " ".join(["scripts/bench_python_step.py", *sys.argv[1:]]),
        })
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(rows[0]))
    w.writeheader()
    w.writerows(rows)
    write_atomic(a.out, buf.getvalue())
    print(f"{'backend':<20} {'python (us)':>12} {'rust (us)':>10} {'overhead (us)':>14} {'ratio':>6}")
    for r in rows:
        print(f"{r['backend']:<20} {r['python_step_us']:>12.2f} {r['rust_step_us']:>10.2f} "
              f"{r['overhead_us']:>14.2f} {r['ratio']:>6.2f}")
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
