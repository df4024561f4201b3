#!/usr/bin/env python3
"""Run the paper's experiments and every ablation file, and print the experiments/README.md
tables (markdown) from their CSVs.

    python scripts/ablations.py [--out results/ablations] [--ivf target/release/ivf] [FILE...]

Each experiment runs with its own seed into OUT/NAME/ (the folder is replaced: a rerun never
mixes with an old one). The table gives, per file and scheme, the median time, final position
error, orientation error on arrival, beta on the approach, effort and work, and per comparison
scheme the paired difference (other - I-VF) of the arrival error: its median and the share of
pairs in which I-VF is lower. Confidence intervals and Wilcoxon p are in each NAME/summary.txt.
The commit and the command come from each NAME/manifest.json and are printed under the table.
Standard library only.
"""
import argparse
import csv
import json
import pathlib
import statistics
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent
DEFAULT = ["exp1", "exp2"] + sorted(
    str(p.relative_to(ROOT)) for p in (ROOT / "experiments").glob("exp[12]-*.toml")
)


def median(xs):
    xs = [x for x in xs if x == x]  # NaN-free
    return statistics.median(xs) if xs else float("nan")


def run(ivf, spec, out):
    name = pathlib.Path(spec).stem if spec.endswith(".toml") else spec
    folder = out / name
    # ivf replaces only an earlier output of its own there (--force), whole.
    cmd = [ivf, "experiment", spec, "--out", str(out), "--no-figures", "--force"]
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed (exit {r.returncode}):\n{r.stderr}")
    if not (folder / "trials.csv").is_file():
        sys.exit(f"{folder}: expected trials.csv (the experiment's name must be the file's stem)")
    rows = list(csv.DictReader(open(folder / "trials.csv")))
    manifest = json.load(open(folder / "manifest.json"))
    return name, rows, manifest


def f(x, digits=1):
    return "-" if x != x else f"{x:.{digits}f}"


def table(results):
    lines = [
        "| file | scheme | success | time (s) | position error (mm) | arrival error (deg) | beta approach (deg) "
        "| effort (N s) | work (J) | paired arrival, other - I-VF (deg) | I-VF lower |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for name, rows, _ in results:
        schemes = list(dict.fromkeys(r["scheme"] for r in rows))
        by = {s: {(r["subject"], r["trial"]): r for r in rows if r["scheme"] == s} for s in schemes}
        for s in schemes:
            rs = list(by[s].values())
            col = lambda k: median(float(r[k]) for r in rs)
            ok = sum(r["success"] == "true" for r in rs)
            paired, share = "", ""
            if s != "ivf" and "ivf" in by:
                d = [
                    float(r["orientation_error_on_arrival_deg"])
                    - float(by["ivf"][k]["orientation_error_on_arrival_deg"])
                    for k, r in by[s].items()
                    if k in by["ivf"]
                ]
                d = [x for x in d if x == x]
                if d:
                    paired = f"{median(d):+.1f}"
                    share = f"{100 * sum(x > 0 for x in d) / len(d):.0f} %"
            lines.append(
                f"| `{name}` | {s} | {ok}/{len(rs)} | {f(col('time_s'))} | {f(col('position_error_mm'), 3)} "
                f"| {f(col('orientation_error_on_arrival_deg'))} | {f(col('beta_approach_mean_deg'))} "
                f"| {f(col('effort_force_ns'))} | {f(col('energy_j'), 2)} | {paired} | {share} |"
            )
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("specs", nargs="*", default=DEFAULT, metavar="FILE")
    ap.add_argument("--out", default="results/ablations", type=pathlib.Path)
    ap.add_argument("--ivf", default=str(ROOT / "target/release/ivf"))
    a = ap.parse_args()
    out = a.out if a.out.is_absolute() else ROOT / a.out
    results = [run(a.ivf, spec, out) for spec in a.specs]
    print(table(results))
    commits = sorted({m["commit"] for _, _, m in results})
    print(f"\ncommit {', '.join(commits)}; rows and manifests under {out}")


if __name__ == "__main__":
    main()
