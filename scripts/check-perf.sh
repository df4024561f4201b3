#!/usr/bin/env bash
# Instruction-count regression gate: run the gungraun benchmarks (bench/benches/instructions.rs,
# Callgrind under valgrind), compare with the committed baseline bench/perf-baseline.json, exit 1
# when any benchmark needs more than THRESHOLD % (default 3) more instructions.
#   scripts/check-perf.sh            check
#   scripts/check-perf.sh --update   rewrite the baseline (after an intended change; commit it)
# Instruction counts are repeatable for the same binary and inputs whatever the machine's load,
# but depend on the toolchain and CPU family: the baseline is for this project's CI machine kind
# (x86_64, Rust 1.95). Installs valgrind (Debian) and the pinned gungraun-runner when missing.
set -euo pipefail
cd "$(dirname "$0")/.."
threshold=${THRESHOLD:-3}
runner_version=0.20.0
if ! command -v valgrind >/dev/null 2>&1; then
    echo "== installing valgrind" >&2
    (apt-get install -y -q valgrind >/dev/null 2>&1) || (apt-get update -q >/dev/null && apt-get install -y -q valgrind >/dev/null)
fi
if [ "$(gungraun-runner --version 2>/dev/null | awk '{print $2}')" != "$runner_version" ]; then
    echo "== installing gungraun-runner $runner_version" >&2
    cargo install -q gungraun-runner --version "$runner_version" --locked
fi
args=()
[ "${1:-}" = "--update" ] && args+=(--update)
cargo bench -q -p ivf-bench --bench instructions -- --output-format=json \
    | python3 scripts/check_perf.py bench/perf-baseline.json --threshold "$threshold" "${args[@]}"
