#!/usr/bin/env bash
# The workbench's test command (README "Set up"): the Rust tests of the default build (the
# back-ends classical, qp-goldfarb-idnani and qp-clarabel), in one build that the tests and the
# `ivf` binary they drive share; then the Python package's tests (crates/python: its wheel built
# from the repository with maturin and installed into the scripts' virtual environment, which is
# created when missing; then pytest, whose step tests drive that `ivf`). The wheel builds beside
# the Rust tests, its log in crates/python/target/build.log. Arguments go to `cargo test` and
# skip the Python package (a filtered run). scripts/test-full.sh, which CI runs too, has the
# optional back-ends (OSQP, Clarabel-faer), the Python validations and the benchmark crate's two
# tests (bench/: its dev-dependencies criterion and gungraun would add half a minute here).
set -euo pipefail
cd "$(dirname "$0")/.."
if [ $# -gt 0 ]; then
    exec cargo test --workspace "$@"
fi
mkdir -p crates/python/target
log=crates/python/target/build.log
# Its own session, so that a failed Rust test stops the whole build (maturin and cargo under it).
setsid bash scripts/test-python.sh --build-only >"$log" 2>&1 &
wheel=$!
trap 'kill -- -"$wheel" 2>/dev/null || true' EXIT
cargo test --workspace --exclude ivf-bench
if ! wait "$wheel"; then
    cat "$log" >&2
    echo "the Python package's wheel did not build (log above: $log)" >&2
    exit 1
fi
trap - EXIT
IVF=target/debug/ivf bash scripts/test-python.sh --test-only
