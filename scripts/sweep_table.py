#!/usr/bin/env python3
"""Markdown tables of merged sweeps, from the summary.csv that `ivf sweep merge` writes (no
statistic is recomputed here).

    python3 scripts/sweep_table.py MERGED_DIR [MERGED_DIR ...]

One row per sweep, factor level and scheme: success share, medians of time, final position
error, rotation still to do at progress 0.9, beta on the approach, effort and work, and for the other
schemes the median paired difference of that rotation (other - I-VF) with the share of pairs in
which I-VF had less to do. Under the table: each sweep's file, cells and commit (from the
merge's manifest). Standard library only.
"""
import csv
import json
import pathlib
import sys

COLUMNS = [
    ("time (s)", "time_s", 1),
    ("position error (mm)", "position_error_mm", 3),
    ("rotation to do @0.9 (deg)", "rotation_to_do_at_90_deg", 1),
    ("beta approach (deg)", "beta_approach_mean_deg", 1),
    ("effort (N s)", "effort_force_ns", 1),
    ("work (J)", "energy_j", 2),
]


def num(s):
    try:
        return float(s)
    except ValueError:
        return float("nan")


def fmt(x, digits):
    return "-" if x != x else f"{x:.{digits}f}"


def load(folder):
    folder = pathlib.Path(folder)
    path = folder / "summary.csv"
    if not path.is_file():
        sys.exit(f"{folder}: no summary.csv; expected the output folder of `ivf sweep merge`")
    manifest = json.loads((folder / "manifest.json").read_text())
    groups = {}
    for r in csv.DictReader(open(path)):
        key = (r["factor"], r["level"], r["scheme"])
        groups.setdefault(key, {})[r["metric"]] = r
    return manifest, groups


def level_text(factor, level):
    level = " ".join(level.split())
    # A list of spreads (the grip offset): their means are what tells the levels apart.
    if level.startswith("[{") and "mean =" in level:
        means = [part.split(",")[0].strip() for part in level.split("mean =")[1:]]
        level = "means [" + ", ".join(means) + "]"
    return f"{factor} = {level}" if factor else "(all cells)"


def table(folders):
    head = ["sweep", "level", "scheme", "success"] + [c[0] for c in COLUMNS]
    head += ["paired rotation to do @0.9, other - I-VF (deg)", "I-VF lower"]
    lines = ["| " + " | ".join(head) + " |", "|" + " --- |" * len(head)]
    notes = []
    for folder in folders:
        manifest, groups = load(folder)
        name = pathlib.Path(manifest.get("sweep_file", folder)).stem
        for (factor, level, scheme), m in groups.items():
            row = [f"`{name}`", level_text(factor, level), scheme]
            s = m.get("success")
            row.append("-" if s is None else f"{num(s['mean']) * 100:.0f} % of {s['n']}")
            row += [fmt(num(m[c]["median"]), d) if c in m else "-" for _, c, d in COLUMNS]
            a = m.get("rotation_to_do_at_90_deg")
            if scheme == "ivf" or a is None or not a["paired_n"]:
                row += ["", ""]
            else:
                row += [f"{num(a['paired_diff_median']):+.1f}", f"{num(a['paired_share_positive']) * 100:.0f} %"]
            lines.append("| " + " | ".join(row) + " |")
        notes.append(
            f"- `{name}`: {manifest.get('cells')} cells from `{manifest.get('sweep_file')}`, "
            f"commit {manifest.get('commit')}"
        )
    return "\n".join(lines + [""] + notes)


def main(argv):
    if len(argv) < 2 or argv[1] in ("-h", "--help"):
        print(__doc__.strip())
        return 0 if len(argv) >= 2 else 2
    print(table(argv[1:]))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
