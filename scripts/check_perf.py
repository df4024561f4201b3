#!/usr/bin/env python3
"""Compare gungraun's JSON summaries (one per line on stdin) with the committed instruction-count
baseline, print a table, and exit 1 when a benchmark grew by more than the threshold.

Usage: check_perf.py BASELINE.json [--threshold PCT] [--update]
Standard library only (runs before any venv exists).
"""
import argparse
import json
import sys


def instructions(line):
    d = json.loads(line)
    name = f"{d['function_name']}.{d['id']}"
    ir = d["profiles"][0]["data"]["total"]["metrics"]["Ir"]["values"]["new"]
    return name, int(ir)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("baseline")
    ap.add_argument("--threshold", type=float, default=3.0, help="allowed growth (%%)")
    ap.add_argument("--update", action="store_true", help="write the baseline instead")
    a = ap.parse_args()
    now = {}
    for line in sys.stdin:
        line = line.strip()
        if line.startswith("{"):
            name, ir = instructions(line)
            now[name] = ir
    if not now:
        print("check-perf: no benchmark summaries on stdin", file=sys.stderr)
        return 2
    if a.update:
        with open(a.baseline, "w") as f:
            json.dump({"unit": "instructions (callgrind Ir)", "benchmarks": now}, f, indent=2)
            f.write("\n")
        print(f"check-perf: wrote {len(now)} benchmarks to {a.baseline}")
        return 0
    try:
        with open(a.baseline) as f:
            base = json.load(f)["benchmarks"]
    except (OSError, ValueError, KeyError) as e:
        print(f"check-perf: cannot read baseline {a.baseline}: {e}", file=sys.stderr)
        return 2
    failed = []
    print(f"{'benchmark':<44} {'baseline':>12} {'now':>12} {'change':>9}")
    for name, ir in now.items():
        b = base.get(name)
        if b is None:
            print(f"{name:<44} {'-':>12} {ir:>12} {'new':>9}")
            continue
        change = (ir / b - 1.0) * 100.0
        flag = "  REGRESSED" if change > a.threshold else ""
        print(f"{name:<44} {b:>12} {ir:>12} {change:>+8.2f}%{flag}")
        if change > a.threshold:
            failed.append(name)
    for name in base:
        if name not in now:
            print(f"{name:<44} {base[name]:>12} {'-':>12} {'missing':>9}")
            failed.append(name)
    if failed:
        print(f"check-perf: FAILED, more than {a.threshold} % more instructions (or missing): "
              + ", ".join(failed))
        return 1
    print(f"check-perf: ok, no benchmark grew by more than {a.threshold} %")
    return 0


if __name__ == "__main__":
    sys.exit(main())
