#!/usr/bin/env python3
"""Regenerate the measured tables of README.md, docs/benchmarks.md and experiments/README.md from results/.

Each table stands between the markers ``<!-- doc_tables:NAME -->`` and
``<!-- /doc_tables:NAME -->`` and names the machine, commit and date of what it shows:

  headline  (README.md)          results/exp1, results/exp2 (``ivf experiment paper``),
                                 results/latency/latency.csv (``ivf latency``),
                                 results/solver_comparison.csv (``scripts/compare_solvers.py``)
  solvers   (docs/benchmarks.md) results/solver_comparison.csv, the ``default`` level
  bench     (docs/benchmarks.md) results/bench.csv (``cargo bench -p ivf-bench``)
  latency   (docs/benchmarks.md) results/latency/latency.csv
  speed     (docs/benchmarks.md) results/speed_targets/summary.csv (``scripts/speed_targets.py``)
  verdicts  (experiments/README.md) results/verdicts/tables (``scripts/verdicts.sh``): the summary
  verdicts_detail (experiments/verdicts.md) the same: every level pooled, and its cells per seed
  ablations (experiments/README.md) results/sweeps/*/merged (``scripts/ablations.sh``)

A table whose inputs are missing is left as it is (and said so): a partial measurement never
erases another one. Standard library only, so it runs without the scripts' venv.
  python3 scripts/doc_tables.py [--results DIR] [--only NAME ...] [--check]
``--check`` writes nothing and exits 1 when a file would change.
"""

import argparse
import csv
import datetime
import json
import os
import re
import sys

from ivfscripts import write_atomic

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


class Missing(Exception):
    """An input of a table does not exist."""


def rows(path):
    if not os.path.exists(path):
        raise Missing(path)
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def manifest(path):
    if not os.path.exists(path):
        raise Missing(path)
    with open(path) as f:
        return json.load(f)


def date(unix):
    return datetime.datetime.fromtimestamp(int(unix), datetime.timezone.utc).strftime("%Y-%m-%d")


def short(commit):
    """A commit's first 10 hex digits, keeping the mark of a tree with uncommitted changes."""
    c = str(commit)
    return c[:10] + ("-dirty" if c.endswith("-dirty") else "")


def provenance(m):
    """machine, short commit and date of an ivf manifest."""
    return m.get("machine", "?"), short(m.get("commit", "?")), date(m["unix_time_s"]) if "unix_time_s" in m else "?"


def spread(summary, scheme, metric):
    """A scheme's median (IQR) of a metric, as summary.json holds it (computed by ivf-results)."""
    for sc in summary["schemes"]:
        if sc["scheme"] == scheme:
            for m in sc["metrics"]:
                if m["metric"] == metric:
                    if m["median"] is None:
                        return "n/a"
                    if m["n"] < 4:
                        return f"{m['median']:.3g}"
                    return f"{m['median']:.3g} ({m['q1']:.3g}-{m['q3']:.3g})"
    raise Missing(f"summary.json of {summary['experiment']}: no {metric} for {scheme}")


def experiment(results, name):
    """An experiment folder's summary.json (schema ivf-summary/2) and manifest."""
    d = os.path.join(results, name)
    path = os.path.join(d, "summary.json")
    try:
        with open(path) as f:
            summary = json.load(f)
    except FileNotFoundError:
        raise Missing(f"{path}: missing; run the main job (`cargo run --release --bin ivf -- experiment paper`)")
    if summary.get("schema") != "ivf-summary/2":
        raise Missing(f"{path}: schema {summary.get('schema')!r}, expected 'ivf-summary/2'")
    return summary, manifest(os.path.join(d, "manifest.json"))


def headline(results):
    lines = ["| figure | value | machine | commit | date |", "| --- | --- | --- | --- | --- |"]
    e1, m1 = experiment(results, "exp1")
    e2, m2 = experiment(results, "exp2")
    lat = rows(os.path.join(results, "latency", "latency.csv"))
    lm = manifest(os.path.join(results, "latency", "manifest.json"))
    cmp_rows = rows(os.path.join(results, "solver_comparison.csv"))
    cm = manifest(os.path.join(results, "solver_comparison.manifest.json"))

    def schemes(summary, metric, unit):
        return "; ".join(f"{sc['scheme']} {spread(summary, sc['scheme'], metric)}{unit}"
                         for sc in summary["schemes"])

    subjects = f"{e1['subjects']} subjects x {e1['trials']} trials"
    lines.append(f"| exp1 time to target, median (IQR), {subjects} | "
                 f"{schemes(e1, 'time_s', ' s')} | {' | '.join(provenance(m1))} |")
    lines.append(f"| exp2 beta on the approach, median (IQR) | "
                 f"{schemes(e2, 'beta_approach_mean_deg', ' deg')} | {' | '.join(provenance(m2))} |")
    lines.append("| exp2 successful trials | "
                 + "; ".join(f"{sc['scheme']} {sc['successes']}/{sc['trials']}" for sc in e2["schemes"])
                 + f" | {' | '.join(provenance(m2))} |")
    machine, commit, day = provenance(lm)
    for r in lat:
        if r["gradient"] == "analytic" and (r["backend"] == "classical" or r["hessian"] == "off"):
            what = r["backend"] + (", Hessian off" if r["backend"] != "classical" else "")
            lines.append(f"| control step ({what}), {r['workload']} workload, p50 / p99 / max | "
                         f"{float(r['p50_us']):.3g} / {float(r['p99_us']):.3g} / {float(r['max_us']):.4g} us "
                         f"({int(r['steps'])} steps, {r['pinned']}) | {machine} | {commit} | {day} |")
    default = {r["solver"]: r for r in cmp_rows if r["settings"] == "default"}
    problems = next(iter(default.values()), {}).get("problems", "?")
    for label, ours, daqp in (
            (f"QP solve on the {problems} committed problems, shifted geometric mean: our Goldfarb-Idnani / "
             "DAQP (its own timers)", "goldfarb-idnani", "daqp_own_timers"),
            ("QP solve on the same problems through qpsolvers (qpbenchmark's timer: conversion, Python call "
             "and solve), shifted geometric mean: ours (the `ivf` package) / DAQP", "ivf_goldfarb_idnani", "daqp")):
        if ours in default and daqp in default:
            a, b = float(default[ours]["runtime_shgeom_us"]), float(default[daqp]["runtime_shgeom_us"])
            lines.append(f"| {label} | {a:.3g} / {b:.3g} us ({a / b:.2f}x) | {cm.get('machine', '?')} | "
                         f"{short(cm.get('commit', '?'))} | {date(cm['unix_time_s']) if 'unix_time_s' in cm else '?'} |")
    lines += ["", "Sources: `ivf experiment paper` (default seeds), `ivf latency --steps 1000000 --pin 1`, "
              "the solver comparison of `docs/benchmarks.md`. The first QP row times the solve inside "
              "the solvers (Rust `QpSolver::solve`; DAQP's own timers); the second the whole call from "
              "Python, as qpbenchmark times every Python solver."]
    return lines


def solvers(results):
    t = rows(os.path.join(results, "solver_comparison.csv"))
    m = manifest(os.path.join(results, "solver_comparison.manifest.json"))
    lines = [f"Machine {m.get('machine', '?')}, commit {short(m.get('commit', '?'))}, "
             f"{date(m['unix_time_s']) if 'unix_time_s' in m else 'date not recorded'}; "
             f"{m.get('problems', '?')} problems, `default` level (`results/solver_comparison.md` has every level).", "",
             "| solver | timer | success (%) | runtime (norm.) | runtime (us) |", "| --- | --- | ---: | ---: | ---: |"]
    level = sorted((r for r in t if r["settings"] == "default"), key=lambda r: float(r["runtime_shgeom_us"]))
    for r in level:
        lines.append(f"| {r['solver']} | {r['timer']} | {float(r['success_rate_pct']):.1f} | "
                     f"{float(r['runtime_shgeom']):.5f} | {float(r['runtime_shgeom_us']):.3g} |")
    return lines


def bench(results):
    t = rows(os.path.join(results, "bench.csv"))
    lines = ["| group | benchmark | median | commit | cpu | date |", "| --- | --- | ---: | --- | --- | --- |"]
    for r in sorted(t, key=lambda r: (r["group"], r["benchmark"])):
        ns = float(r["median_ns"])
        value = f"{ns:.4g} ns" if ns < 1e3 else (f"{ns / 1e3:.4g} us" if ns < 1e6 else f"{ns / 1e6:.4g} ms")
        lines.append(f"| {r['group']} | {r['benchmark']} | {value} | {short(r['commit'])} | {r['cpu']} | {r['date'][:10]} |")
    return lines


def latency(results):
    t = rows(os.path.join(results, "latency", "latency.csv"))
    m = manifest(os.path.join(results, "latency", "manifest.json"))
    machine, commit, day = provenance(m)
    lines = [f"Machine {machine}, commit {commit}, {day}; workload `{t[0]['workload'] if t else '?'}`, "
             f"{t[0]['steps'] if t else '?'} steps a row, {t[0]['pinned'] if t else '?'}; in us.", "",
             "| back-end / gradient / Hessian | mean | p50 | p99 | p99.9 | p99.99 | max | > 10 us | > budget |",
             "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]
    for r in t:
        f = {k: float(r[k]) for k in ("mean_us", "p50_us", "p99_us", "p999_us", "p9999_us", "max_us")}
        lines.append(f"| {r['backend']} / {r['gradient']} / {r['hessian']} | {f['mean_us']:.3g} | {f['p50_us']:.3g} | "
                     f"{f['p99_us']:.3g} | {f['p999_us']:.3g} | {f['p9999_us']:.3g} | {f['max_us']:.4g} | "
                     f"{r['over_10us']} | {r['over_budget']} |")
    return lines


def speed(results):
    d = os.path.join(results, "speed_targets")
    t = rows(os.path.join(d, "summary.csv"))
    m = manifest(os.path.join(d, "manifest.json"))
    if not t:
        return ["(no rows)"]
    cols = list(t[0])
    lines = [f"Machine {m.get('machine', '?')}, commit {short(m.get('commit', '?'))}, {str(m.get('date', '?'))[:10]}.", "",
             "| " + " | ".join(cols) + " |", "|" + " --- |" * len(cols)]
    lines += ["| " + " | ".join(r[c] for c in cols) + " |" for r in t]
    return lines


def ablations(results):
    import glob
    import sweep_table  # beside this script, on its path
    folders = sorted(glob.glob(os.path.join(results, "sweeps", "*", "merged")))
    if not folders:
        raise Missing(os.path.join(results, "sweeps", "*", "merged"))
    lines = sweep_table.table(folders).split("\n")
    # The sweep files by their path in the repository, not the folder they ran in.
    return [l.replace(ROOT + os.sep, "") for l in lines]


def verdicts_parts(results):
    """(provenance line, summary tables, per level and seed tables) of ``ivf sweep verdicts``."""
    d = os.path.join(results, "verdicts", "tables")
    m = manifest(os.path.join(d, "manifest.json"))
    path = os.path.join(d, "verdicts.md")
    if not os.path.exists(path):
        raise Missing(path)
    with open(path) as f:
        text = f.read()
    head, _, detail = text.split("# Verdicts\n", 1)[-1].partition("## Per level and seed")
    machine, _, day = provenance(m)
    line = (f"Cells run by commit {short(m.get('cells_commit', '?'))}; judged on machine {machine}, {day}, "
            f"by `bash scripts/verdicts.sh`.")
    return line, head.strip("\n").split("\n"), detail.strip("\n").split("\n")


def verdicts(results):
    line, head, _ = verdicts_parts(results)
    return [line + " Every level pooled and its cells per seed, with their CIs: [verdicts.md](verdicts.md); the forest plots: `ivf report`.", ""] + head


def verdicts_detail(results):
    line, _, detail = verdicts_parts(results)
    return [line, ""] + detail


TABLES = {"headline": ("README.md", headline), "solvers": ("docs/benchmarks.md", solvers),
          "bench": ("docs/benchmarks.md", bench), "latency": ("docs/benchmarks.md", latency),
          "speed": ("docs/benchmarks.md", speed), "verdicts": ("experiments/README.md", verdicts),
          "ablations": ("experiments/README.md", ablations),
          "verdicts_detail": ("experiments/verdicts.md", verdicts_detail)}


def replace(text, name, body):
    pat = re.compile(r"(<!-- doc_tables:%s -->\n).*?(<!-- /doc_tables:%s -->)" % (name, name), re.S)
    if not pat.search(text):
        raise ValueError(f"no markers for table {name!r}")
    return pat.sub(lambda m: m.group(1) + "\n".join(body) + "\n" + m.group(2), text)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--results", default=os.path.join(ROOT, "results"))
    ap.add_argument("--check", action="store_true", help="write nothing; exit 1 if a file would change")
    ap.add_argument("--only", nargs="+", choices=sorted(TABLES), help="regenerate these tables only")
    a = ap.parse_args()
    texts = {}
    for name, (doc, make) in TABLES.items():
        if a.only and name not in a.only:
            continue
        path = os.path.join(ROOT, doc)
        if path not in texts:
            with open(path) as f:
                texts[path] = f.read()
        try:
            body = make(a.results)
        except Missing as e:
            print(f"{name}: kept ({e.args[0]} not found)")
            continue
        except (KeyError, ValueError) as e:
            print(f"error: {name}: malformed input ({e})", file=sys.stderr)
            return 2
        texts[path] = replace(texts[path], name, body)
        print(f"{name}: regenerated in {doc}")
    changed = []
    for path, text in texts.items():
        with open(path) as f:
            if f.read() != text:
                changed.append(os.path.relpath(path, ROOT))
                if not a.check:
                    write_atomic(path, text)
    if a.check and changed:
        print("would change: " + ", ".join(changed))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
