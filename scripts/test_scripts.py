#!/usr/bin/env python3
"""Tests of the Python scripts (run by scripts/test.sh in the scripts' venv).

* validate_qp.py: every malformed input exits 2 with a message naming the file and no traceback.
* compare_solvers.py: on a few problems, qpbenchmark rows and ivf bench-problems rows give one
  table with at least 6 solvers and a success rate and shifted geometric means per level.
"""

import csv
import json
import os
import shutil
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PY = sys.executable
IVF = os.environ.get("IVF", os.path.join(ROOT, "target", "debug", "ivf"))


def run(args, env=None):
    return subprocess.run(args, capture_output=True, text=True, cwd=ROOT, env=env)


def refused(tmp, label, mutate, npz_mutate=None, out=None):
    """Copy one committed problem into a fresh set, break it, expect exit 2 naming the file."""
    d = os.path.join(tmp, label)
    os.makedirs(os.path.join(d, "npz"))
    src = os.path.join(ROOT, "problems", "ivf_reference", "ivf_00000.json")
    dst = os.path.join(d, "ivf_00000.json")
    shutil.copy(src, dst)
    shutil.copy(os.path.join(ROOT, "problems", "ivf_reference", "npz", "ivf_00000.npz"), os.path.join(d, "npz"))
    if mutate:
        mutate(dst)
    if npz_mutate:
        npz_mutate(os.path.join(d, "npz", "ivf_00000.npz"))
    r = run([PY, "scripts/validate_qp.py", d, "--out", out or os.path.join(tmp, f"{label}.csv")])
    named = out or (dst if not npz_mutate else os.path.join(d, "npz", "ivf_00000.npz"))
    assert r.returncode == 2, f"{label}: exit {r.returncode}\n{r.stdout}\n{r.stderr}"
    assert "Traceback" not in r.stderr, f"{label}: traceback\n{r.stderr}"
    assert named in r.stderr, f"{label}: {named} not named in\n{r.stderr}"
    print(f"ok: validate_qp refuses {label}")


def edit_json(f):
    def m(path):
        d = json.load(open(path))
        f(d)
        json.dump(d, open(path, "w"))
    return m


def test_validate_qp(tmp):
    def null_x(d):
        d["solutions"]["dense"]["status"] = "solved"
        d["solutions"]["dense"]["x"] = [None] * 7
    refused(tmp, "null-x", edit_json(null_x))
    refused(tmp, "nan-x", lambda p: open(p, "w").write(open(p).read().replace('"x": [', '"x": [NaN, ', 1)
                                                       .replace('"x":[', '"x":[NaN,', 1)))
    refused(tmp, "binary-json", lambda p: open(p, "wb").write(b"\x89PNG\r\n\x1a\n\x00\xff\xfe"))
    refused(tmp, "not-an-object", lambda p: open(p, "w").write("[1, 2, 3]"))
    refused(tmp, "corrupt-npz", None, npz_mutate=lambda p: open(p, "wb").write(b"PK\x03\x04 this is no archive"))
    out = os.path.join(tmp, "no-such-dir-file")
    open(out, "w").write("x")
    refused(tmp, "unwritable-out", None, out=os.path.join(out, "sub", "validation.csv"))


def test_compare_solvers(tmp):
    env = dict(os.environ, IVF_TESTSET_FAMILIES="ivf_closed_loop,ivf_near_target", IVF_TESTSET_LIMIT="3")
    qpb = os.path.join(tmp, "qpb.csv")
    r = run([PY, "problems/ivf_testset.py", "--results-path", qpb, "run", "--author", "test"], env=env)
    assert r.returncode == 0 and os.path.exists(qpb), r.stderr[-2000:]
    # The same 6 problems for the Rust solvers: the first 3 of each family.
    sets = []
    for fam in ("ivf_closed_loop", "ivf_near_target"):
        d = os.path.join(tmp, fam)
        os.makedirs(os.path.join(d, "npz"))
        names = sorted(f for f in os.listdir(os.path.join(ROOT, "problems", fam)) if f.startswith("ivf_"))[:3]
        for n in names:
            shutil.copy(os.path.join(ROOT, "problems", fam, n), d)
        sets.append(d)
    rust = os.path.join(tmp, "rust.csv")
    r = run([IVF, "bench-problems", *sets, "--solver", "dense,clarabel", "--settings",
             "default,high_accuracy,low_accuracy", "--repeat", "3", "--out", rust])
    assert r.returncode == 0, r.stderr
    out = os.path.join(tmp, "comparison.csv")
    r = run([PY, "scripts/compare_solvers.py", "--qpbenchmark", qpb, "--rust", rust, "--out", out])
    assert r.returncode == 0, r.stderr
    rows = list(csv.DictReader(open(out)))
    solvers = {x["solver"] for x in rows}
    assert len(solvers) >= 6, solvers
    assert {"rust_goldfarb_idnani", "rust_goldfarb_idnani_warm", "rust_clarabel", "piqp", "proxqp"} <= solvers, solvers
    for level in ("default", "high_accuracy", "low_accuracy"):
        mine = [x for x in rows if x["settings"] == level]
        assert mine and all(x["problems"] == "6" for x in mine), (level, mine)
        assert min(float(x["runtime_shgeom"]) for x in mine) == 1.0
        assert all(0.0 <= float(x["success_rate_pct"]) <= 100.0 for x in mine)
    md = open(os.path.splitext(out)[0] + ".md").read()
    assert "Versions:" in md and "Commit:" in md and "Machine:" in md, md
    # A malformed input is refused by name.
    open(rust, "w").write("problem,solver\nx,y\n")
    r = run([PY, "scripts/compare_solvers.py", "--qpbenchmark", qpb, "--rust", rust, "--out", out])
    assert r.returncode == 2 and rust in r.stderr and "Traceback" not in r.stderr, r.stderr
    print(f"ok: compare_solvers on 6 problems, {len(solvers)} solvers")


def main():
    if not os.access(IVF, os.X_OK):
        print(f"error: {IVF} is not an executable (cargo build --bin ivf)", file=sys.stderr)
        return 2
    tmp = tempfile.mkdtemp(prefix="ivf-scripts-")
    try:
        test_validate_qp(tmp)
        test_compare_solvers(tmp)
    finally:
        shutil.rmtree(tmp)
    return 0


if __name__ == "__main__":
    sys.exit(main())
