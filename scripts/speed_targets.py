#!/usr/bin/env python3
"""The workbench's speed targets by their protocols, in rounds, beside a DAQP probe.

The targets are absolute times set on one host; a machine's speed changes with the VM behind
it (an AMD EPYC ran this code about 1.5x slower than an Intel Xeon) and with its neighbours (slow spells of seconds to minutes). So every round also measures DAQP's
wheel on the reference set by the same protocol as our dense solver: the times as multiples of
DAQP's carry from host to host, the absolute times do not.

One round, every process pinned to ``--cpu`` (``taskset``):
1. DAQP (``scripts/bench_daqp.py problems/ivf_reference --repeat 30``): setup + solve by its own
   timers, best of 30 per problem, median over the solvable problems;
2. our dense solver, cold (``ivf bench-problems problems/ivf_reference --solver dense --repeat 30
   --cold-only``), the same protocol;
3. criterion medians (``results/bench.csv``, written by the benches), one invocation per bench so
   that the pairs compared run back to back: the step (qp-goldfarb-idnani, analytic gradient,
   Hessian off and on, the recorded trajectory), FK + Jacobian with and without beta + analytic
   gradient, the dense solver warm and cold along the trajectory (control-loop settings), the
   closed loop (simulated seconds per wall second, ivf / qp-goldfarb-idnani);
4. DAQP again.

A slow spell can fall on any part of a round, so each reading is taken at its best over the
rounds (the fastest time, the highest rate: the least disturbed one, as the protocol's best of 30
per problem), DAQP's over all its readings, and the targets' figures are computed from those.

Writes ``--out`` (default ``results/speed_targets``) whole or not at all: ``rounds.csv`` (every
reading of every round, and the round's own figures), ``summary.csv`` and ``summary.md`` (per
target: the figure, the range of the rounds' own figures, met or not, and ``over_daqp``: a time
as a multiple of DAQP's best probe, the closed loop as the wall time of a simulated millisecond)
and ``manifest.json`` (command, commit, machine, date). A rerun replaces the folder. The host the
targets were set on read DAQP at 1.00-1.09 us, so there 0.5 us is about 0.48 DAQP, 1 us about 0.96,
2 us about 1.9, 100 ns about 0.096 and 1000x (1 us a simulated millisecond) about 0.96.
"""

import argparse
import csv
import datetime as dt
import io
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile

try:
    from ivfscripts import ROOT, commit, machine  # noqa: E402
except ImportError as e:
    print(f"error: {e}: run this with the scripts' venv (scripts/.venv/bin/python; "
          "bash scripts/venv.sh creates it)", file=sys.stderr)
    sys.exit(2)

REFERENCE = "problems/ivf_reference"

# Per bench target, the benchmarks read from results/bench.csv as (key, benchmark id); those of one
# target run in one invocation, back to back, so that a pair compared (warm and cold, FK + J with
# and without beta) shares the machine's state.
CRITERION = {
    "step": [("step_off", "trajectory / qp-goldfarb-idnani / analytic / hessian off"),
             ("step_on", "trajectory / qp-goldfarb-idnani / analytic / hessian on")],
    "guidance": [("fk_j", "fk+jacobian"), ("fk_j_beta", "fk+jacobian+beta+analytic gradient")],
    "qp": [("qp_warm", "goldfarb-idnani warm, control loop / paper / trajectory"),
           ("qp_cold", "goldfarb-idnani cold, control loop / paper / trajectory")],
    "sim": [("sim", "ivf / qp-goldfarb-idnani")],
}
# Raw readings where more is better; every other raw reading is a time.
RATES = {"sim_x"}

# The speed targets: (name, reading, unit, comparison, bound). "le": at most, "ge": at least.
TARGETS = [
    ("dense cold solve, reference set (median of best of 30)", "dense_us", "us", "le", 0.5),
    ("DAQP setup + solve / dense cold", "daqp_over_dense", "x", "ge", 2.5),
    ("warm / cold along the trajectory (control loop)", "warm_over_cold", "x", "lt", 1.0),
    ("step, Hessian off, trajectory", "step_off_us", "us", "le", 1.0),
    ("step, Hessian on (analytic), trajectory", "step_on_us", "us", "le", 2.0),
    ("beta + analytic gradient beyond FK + J", "beta_ns", "ns", "le", 100.0),
    ("closed loop, ivf / qp-goldfarb-idnani", "sim_x", "sim s / wall s", "ge", 1000.0),
]


def parse_summary_median(text, label):
    """The median (us) from the summary line of bench_daqp.py or ivf bench-problems."""
    if label == "daqp":
        m = re.search(r"best of \d+: median ([0-9.]+) us", text)
    else:
        m = re.search(r"^\S+\s+goldfarb-idnani\s+\d+/\d+\s+([0-9.]+)\s", text, re.M)
    if not m:
        raise ValueError(f"no median in the {label} output:\n{text}")
    return float(m.group(1))


def parse_sim_ratio(text, name):
    """Simulated seconds per wall second of `name` from the sim bench's closing table."""
    for line in text.splitlines():
        if line.startswith(name + " ") or line.startswith(name + "\t"):
            return float(line.split()[-1])
    raise ValueError(f"no row {name!r} in the sim bench's table:\n{text}")


def bench_median(csv_text, group, benchmark, since):
    """`median_ns` of one row of results/bench.csv written at or after `since` (ISO UTC)."""
    for row in csv.DictReader(io.StringIO(csv_text)):
        if row["group"] == group and row["benchmark"] == benchmark:
            if row["date"] < since:
                raise ValueError(f"{group}/{benchmark}: row dated {row['date']}, before this run ({since})")
            return float(row["median_ns"])
    raise ValueError(f"{group}/{benchmark}: no row in results/bench.csv")


def readings(r):
    """The targets' readings from one round's raw figures (DAQP's: the slower of its two
    probes) or from the best ones."""
    return {
        "dense_us": r["dense_us"],
        "daqp_over_dense": r["daqp_us"] / r["dense_us"],
        "warm_over_cold": r["qp_warm"] / r["qp_cold"],
        "step_off_us": r["step_off"] * 1e-3,
        "step_on_us": r["step_on"] * 1e-3,
        "beta_ns": r["fk_j_beta"] - r["fk_j"],
        "sim_x": r["sim_x"],
    }


SIGN = {"le": "<=", "lt": "<", "ge": ">="}


def met(value, comparison, bound):
    return {"le": value <= bound, "lt": value < bound, "ge": value >= bound}[comparison]


def over_daqp(value, unit, daqp_us):
    """A time as a multiple of DAQP's probe `daqp_us` (a rate: the wall time of a simulated
    millisecond); empty for a ratio, which carries from host to host as it is."""
    per_us = {"us": value, "ns": value * 1e-3, "sim s / wall s": 1e3 / value if value > 0 else float("inf")}
    return f"{per_us[unit] / daqp_us:.4g}" if unit in per_us else ""


def best(rounds):
    """Every raw reading at its best over the rounds (the least disturbed by the neighbours: the
    fastest time, the highest rate), DAQP's probe likewise over both readings of every round."""
    b = {k: (max if k in RATES else min)(r[k] for r in rounds) for k in rounds[0]
         if k not in ("round", "daqp_first_us", "daqp_second_us", "daqp_us")}
    b["daqp_us"] = min(min(r["daqp_first_us"], r["daqp_second_us"]) for r in rounds)
    return b


def summarise(rounds):
    """Per target: the figure from the best readings, the range of the rounds' own figures, and
    whether the best figure meets the target."""
    b = best(rounds)
    rows = []
    for name, key, unit, comparison, bound in TARGETS:
        values = [readings(r)[key] for r in rounds]
        v = readings(b)[key]
        rows.append(dict(
            target=name, unit=unit, bound=f"{SIGN[comparison]} {bound:g}", daqp_probe_us=f"{b['daqp_us']:.3f}",
            value=f"{v:.4g}", low=f"{min(values):.4g}", high=f"{max(values):.4g}",
            met="yes" if met(v, comparison, bound) else "no",
            over_daqp=over_daqp(v, unit, b["daqp_us"]),
        ))
    return rows


def markdown(rows, meta):
    out = [f"Speed targets, {meta['rounds']} rounds on {meta['machine']} "
           f"(commit {meta['commit'][:12]}, {meta['date']}). Figure: from each reading's best round "
           f"(DAQP's best probe: {rows[0]['daqp_probe_us']} us); range: the rounds' own figures.", "",
           "| target | bound | figure | range | met | figure / DAQP |", "| --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        out.append(f"| {r['target']} | {r['bound']} {r['unit']} | {r['value']} | {r['low']}-{r['high']} | {r['met']} "
                   f"| {r['over_daqp']} |")
    return "\n".join(out) + "\n"


def run(cmd, cpu):
    full = (["taskset", "-c", str(cpu)] if cpu is not None and shutil.which("taskset") else []) + cmd
    p = subprocess.run(full, cwd=ROOT, capture_output=True, text=True)
    if p.returncode != 0:
        raise SystemExit(f"error: {' '.join(full)} exited {p.returncode}:\n{p.stderr[-2000:]}")
    return p.stdout + p.stderr


def build():
    """Build `ivf` and the four benches; their executables by bench target name."""
    exes = {}
    for cmd in (["cargo", "build", "--release", "--bin", "ivf", "--message-format=json"],
                ["cargo", "bench", "-p", "ivf-bench", "--no-run", "--message-format=json"]
                + [a for b in sorted(CRITERION) for a in ("--bench", b)]):
        p = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
        if p.returncode != 0:
            raise SystemExit(f"error: {' '.join(cmd)} failed:\n{p.stderr[-3000:]}")
        for line in p.stdout.splitlines():
            try:
                msg = json.loads(line)
            except ValueError:
                continue
            if msg.get("reason") == "compiler-artifact" and msg.get("executable"):
                exes[msg["target"]["name"]] = msg["executable"]
    missing = ({"ivf"} | set(CRITERION)) - set(exes)
    if missing:
        raise SystemExit(f"error: no executable built for {sorted(missing)}")
    return exes


def rust_regex_literal(text):
    """`text` as a literal in criterion's filter (Rust's regex: Python's `re.escape` also
    escapes spaces, which that syntax refuses)."""
    return "".join("\\" + c if c in "\\.+*?()|[]{}^$" else c for c in text)


def one_round(k, exes, a, tmp):
    r = {"round": k}
    daqp = [sys.executable, "scripts/bench_daqp.py", REFERENCE, "--repeat", "30",
            "--out", os.path.join(tmp, f"daqp_{k}.csv")]
    first = parse_summary_median(run(daqp, a.cpu), "daqp")
    r["dense_us"] = parse_summary_median(run(
        [exes["ivf"], "bench-problems", REFERENCE, "--solver", "goldfarb-idnani", "--repeat", "30", "--cold-only",
         "--out", os.path.join(tmp, f"dense_{k}")], a.cpu), "dense")
    timing = ["--bench", "--warm-up-time", str(a.warm_up), "--measurement-time", str(a.measure)]
    for group, benches in CRITERION.items():
        since = dt.datetime.now(dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
        ids = "|".join(rust_regex_literal(f"{group}/{bench}") for _, bench in benches)
        out = run([exes[group]] + timing + [f"^({ids})$"], a.cpu)
        with open(os.path.join(ROOT, "results", "bench.csv")) as f:
            rows = f.read()
        for key, bench in benches:
            r[key] = bench_median(rows, group, bench, since)
            if group == "sim":
                r["sim_x"] = parse_sim_ratio(out, bench)
    second = parse_summary_median(run(daqp, a.cpu), "daqp")
    r["daqp_first_us"], r["daqp_second_us"], r["daqp_us"] = first, second, max(first, second)
    return r


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--cpu", type=int, default=1, help="core to pin to (taskset); -1: no pinning")
    ap.add_argument("--warm-up", type=float, default=1.0, help="criterion warm-up time per benchmark (s)")
    ap.add_argument("--measure", type=float, default=3.0, help="criterion measurement time per benchmark (s)")
    ap.add_argument("--out", default=os.path.join(ROOT, "results", "speed_targets"))
    a = ap.parse_args()
    if a.rounds < 1:
        ap.error(f"--rounds {a.rounds}: expected at least 1")
    if a.warm_up <= 0 or a.measure <= 0:
        ap.error(f"--warm-up {a.warm_up} / --measure {a.measure}: expected positive seconds")
    if a.cpu < 0:
        a.cpu = None
    elif a.cpu >= (os.cpu_count() or 1):
        ap.error(f"--cpu {a.cpu}: this machine has cores 0-{(os.cpu_count() or 1) - 1}")
    exes = build()
    out = os.path.abspath(a.out)
    parent = os.path.dirname(out)
    os.makedirs(parent, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=".raw.", dir=parent) as raw:
        rounds = []
        for k in range(1, a.rounds + 1):
            rounds.append(one_round(k, exes, a, raw))
            print(f"round {k}: " + ", ".join(f"{x}={v:.4g}" for x, v in readings(rounds[-1]).items())
                  + f", DAQP {rounds[-1]['daqp_us']:.3f} us", file=sys.stderr)
        meta = dict(command=["scripts/speed_targets.py"] + sys.argv[1:], commit=commit(), machine=machine(),
                    date=dt.datetime.now(dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
                    rounds=a.rounds, cpu=a.cpu, warm_up_s=a.warm_up, measurement_s=a.measure)
        rows = summarise(rounds)
        stage = tempfile.mkdtemp(prefix=".speed_targets.", dir=parent)
        old = None
        try:
            with open(os.path.join(stage, "rounds.csv"), "w", newline="") as f:
                w = csv.DictWriter(f, fieldnames=list(rounds[0]) + list(readings(rounds[0])))
                w.writeheader()
                for r in rounds:
                    w.writerow({**r, **readings(r)})
            with open(os.path.join(stage, "summary.csv"), "w", newline="") as f:
                w = csv.DictWriter(f, fieldnames=list(rows[0]))
                w.writeheader()
                w.writerows(rows)
            with open(os.path.join(stage, "summary.md"), "w") as f:
                f.write(markdown(rows, meta))
            with open(os.path.join(stage, "manifest.json"), "w") as f:
                json.dump(meta, f, indent=1)
            # The old folder moves aside first (a folder cannot replace a non-empty one): a reader
            # sees the old run or the new one, and a failure leaves the old one in place.
            if os.path.exists(out):
                old = tempfile.mkdtemp(prefix=".speed_targets.old.", dir=parent)
                os.replace(out, os.path.join(old, "run"))
            os.replace(stage, out)
            if old:
                shutil.rmtree(old)
        except BaseException:
            shutil.rmtree(stage, ignore_errors=True)
            if old and not os.path.exists(out):
                os.replace(os.path.join(old, "run"), out)
            raise
    print(markdown(rows, meta), end="")
    print(f"written: {out}/ (rounds.csv, summary.csv, summary.md, manifest.json)")


if __name__ == "__main__":
    main()
