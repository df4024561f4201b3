#!/usr/bin/env python3
"""Tests of the Python scripts (run by scripts/test-full.sh in the scripts' venv).

* validate_qp.py: every malformed input exits 2 with a message naming the file and no traceback.
* compare_solvers.py: on a few problems, qpbenchmark rows and ivf bench-problems rows give one
  table with at least 6 solvers and a success rate and shifted geometric means per level.
* speed_targets.py: its parsers read the real outputs of ivf bench-problems and bench_daqp.py
  (on three problems), and its summary takes each reading at its best over the rounds.
* doc_tables.py: the verdict tables are cut from a real `ivf sweep verdicts` output (summary to
  experiments/README.md, cells to experiments/verdicts.md), a missing one is kept, and
  `--check` writes nothing.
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
        d["solutions"]["goldfarb-idnani"]["status"] = "solved"
        d["solutions"]["goldfarb-idnani"]["x"] = [None] * 7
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
    rust = os.path.join(tmp, "rust", "results.csv")
    r = run([IVF, "bench-problems", *sets, "--solver", "goldfarb-idnani,clarabel", "--settings",
             "default,high_accuracy,low_accuracy", "--repeat", "3", "--out", os.path.dirname(rust)])
    assert r.returncode == 0, r.stderr
    out = os.path.join(tmp, "comparison.csv")
    r = run([PY, "scripts/compare_solvers.py", "--qpbenchmark", qpb, "--rust", rust, "--out", out])
    assert r.returncode == 0, r.stderr
    rows = list(csv.DictReader(open(out)))
    solvers = {x["solver"] for x in rows}
    assert len(solvers) >= 6, solvers
    assert {"goldfarb-idnani", "goldfarb-idnani-warm", "clarabel-rust", "piqp", "proxqp"} <= solvers, solvers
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


def test_speed_targets(tmp):
    sys.path.insert(0, os.path.join(ROOT, "scripts"))
    import speed_targets as st

    d = os.path.join(tmp, "three")
    os.makedirs(d)
    for k in range(3):
        shutil.copy(os.path.join(ROOT, "problems", "ivf_reference", f"ivf_0000{k}.json"), d)
    r = run([IVF, "bench-problems", d, "--solver", "goldfarb-idnani", "--repeat", "2", "--cold-only",
             "--out", os.path.join(tmp, "three_dense")])
    assert r.returncode == 0, r.stderr
    assert 0 < st.parse_summary_median(r.stdout + r.stderr, "goldfarb-idnani") < 1e3
    r = run([PY, "scripts/bench_daqp.py", d, "--repeat", "2", "--out", os.path.join(tmp, "three_daqp.csv")])
    assert r.returncode == 0, r.stderr
    assert 0 < st.parse_summary_median(r.stdout + r.stderr, "daqp") < 1e3
    try:
        st.parse_summary_median("no summary here", "daqp")
        raise AssertionError("a missing median was accepted")
    except ValueError:
        pass
    table = ("scheme / back-end      simulated s  median wall s  sim s/wall s\n"
             "ivf / classical              10.0          0.010        1000.0\n"
             "ivf / qp-goldfarb-idnani     10.0          0.014         714.3\n")
    assert st.parse_sim_ratio(table, "ivf / qp-goldfarb-idnani") == 714.3
    rows = "group,benchmark,median_ns,date\nstep,a,1000.5,2026-12-18T12:00:00Z\n"
    assert st.bench_median(rows, "step", "a", "2026-12-18T11:59:59Z") == 1000.5
    try:
        st.bench_median(rows, "step", "a", "2026-12-18T12:00:01Z")
        raise AssertionError("a row older than the run was accepted")
    except ValueError:
        pass
    # Each reading at its best over the rounds (a time's minimum, a rate's maximum), DAQP over
    # both of its readings in every round.
    base = dict(dense_us=0.6, qp_warm=300.0, qp_cold=500.0, step_off=1000.0, step_on=2100.0,
                fk_j=100.0, fk_j_beta=215.0, sim_x=700.0, daqp_first_us=2.0, daqp_second_us=2.2, daqp_us=2.2)
    rounds = [dict(base, round=1, sim_x=800.0, daqp_second_us=1.5),
              dict(base, round=2, dense_us=0.45, step_on=1900.0, daqp_first_us=1.9)]
    summary = st.summarise(rounds)
    assert [r["target"] for r in summary] == [t[0] for t in st.TARGETS]
    cold, ratio, warm, off, on, beta, sim = summary
    assert cold["value"] == "0.45" and cold["met"] == "yes" and cold["daqp_probe_us"] == "1.500", cold
    assert cold["low"] == "0.45" and cold["high"] == "0.6" and cold["over_daqp"] == "0.3", cold
    assert ratio["value"] == f"{1.5 / 0.45:.4g}" and ratio["over_daqp"] == "", ratio
    assert warm["met"] == "yes" and off["met"] == "yes" and on["met"] == "yes", (warm, off, on)
    assert beta["value"] == "115" and beta["met"] == "no", beta
    assert sim["value"] == "800" and sim["met"] == "no", sim
    assert sim["over_daqp"] == f"{1e3 / 800 / 1.5:.4g}" and sim["low"] == "700", sim
    print("ok: speed_targets parses bench-problems and DAQP summaries, takes the best readings")


def test_doc_tables(tmp):
    sys.path.insert(0, os.path.join(ROOT, "scripts"))
    import doc_tables
    sweep = os.path.join(tmp, "vsweep")
    with open(os.path.join(tmp, "v.toml"), "w") as f:
        f.write('base = "exp1"\nseeds = [1]\n[set]\nsubjects = 2\ntrials = 1\ntimeout_s = 10.0\n')
    for args in (["sweep", "plan", os.path.join(tmp, "v.toml"), "--out", sweep], ["sweep", "run", sweep]):
        r = run([IVF] + args)
        assert r.returncode == 0, r.stderr
    results = os.path.join(tmp, "results")
    r = run([IVF, "sweep", "verdicts", sweep, "--out", os.path.join(results, "verdicts", "tables")])
    assert r.returncode == 0, r.stderr
    head = doc_tables.verdicts(results)
    assert head[0].startswith("Cells run by commit ") and "[verdicts.md](verdicts.md)" in head[0], head[0]
    assert any(l.startswith("| S-VF takes longer than I-VF") for l in head), head
    assert not any("Per level and seed" in l or "seed 1 |" in l for l in head), head
    detail = doc_tables.verdicts_detail(results)
    assert any(l.startswith("| level | pooled: effect [95 % CI] subjects | seed 1 |") for l in detail), detail
    # A missing input keeps the table; --check writes nothing.
    try:
        doc_tables.verdicts(os.path.join(tmp, "nothing"))
        raise AssertionError("expected Missing")
    except doc_tables.Missing:
        pass
    before = open(os.path.join(ROOT, "experiments", "README.md")).read()
    r = run([PY, "scripts/doc_tables.py", "--results", results, "--only", "verdicts", "--check"])
    assert r.returncode in (0, 1), r.stderr
    assert open(os.path.join(ROOT, "experiments", "README.md")).read() == before
    print("ok: doc_tables cuts the verdict tables from ivf sweep verdicts; --check writes nothing")


def main():
    if not os.access(IVF, os.X_OK):
        print(f"error: {IVF} is not an executable (cargo build --bin ivf)", file=sys.stderr)
        return 2
    tmp = tempfile.mkdtemp(prefix="ivf-scripts-")
    try:
        test_validate_qp(tmp)
        test_compare_solvers(tmp)
        test_speed_targets(tmp)
        test_doc_tables(tmp)
    finally:
        shutil.rmtree(tmp)
    return 0


if __name__ == "__main__":
    sys.exit(main())
