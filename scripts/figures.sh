#!/usr/bin/env bash
# Regenerate the reference figures committed under docs/figures/ (shown in the README): the
# paper's experiments at their default seeds, then `ivf report`. The latency and solver figures
# are added when results/ holds their inputs (`ivf latency`, the solver comparison): they are
# measurements of this machine, not of the code alone.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --bin ivf
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
./target/release/ivf experiment paper --out "$work/results" --no-figures >/dev/null
[ -d results/latency ] && cp -r results/latency "$work/results/"
[ -d results/bench_problems ] && cp -r results/bench_problems "$work/results/"
[ -f results/daqp_own_timers.csv ] && cp results/daqp_own_timers.csv "$work/results/"
[ -f results/qpbenchmark/ivf_testset.csv ] && mkdir -p "$work/results/qpbenchmark" && cp results/qpbenchmark/ivf_testset.csv "$work/results/qpbenchmark/"
./target/release/ivf report --from "$work/results" --out "$work/figures"
mkdir -p docs/figures
rm -f docs/figures/*.svg
cp "$work"/figures/*.svg docs/figures/
cp "$work/figures/manifest.json" docs/figures/manifest.json
ls docs/figures
