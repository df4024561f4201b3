#!/usr/bin/env bash
# Remake the committed problem families (problems/README.md) with OSQP's solutions included.
# Replaces the folders whole (--force). The reference set is frozen: its closed-loop states came
# from the closed loop of the commit that made it, which has changed since; pass --reference to
# remake it too (with other closed-loop states).
set -euo pipefail
cd "$(dirname "$0")/.."
bin=$(bash scripts/venv.sh)
command -v cmake >/dev/null 2>&1 || export PATH="$bin:$PATH"
cargo build --release -p ivf-cli --features osqp --bin ivf
ivf=./target/release/ivf
if [ "${1:-}" = "--reference" ]; then
    $ivf export-problems --count 300 --closed-loop 100 --seed 1 --out problems/ivf_reference --force
fi
$ivf export-problems --family closed-loop --count 100 --seed 12 --out problems/ivf_closed_loop --force
for f in near-boundary near-target near-singular joint-limits hessian-on numeric-gradient; do
    $ivf export-problems --family "$f" --count 40 --seed 12 --out "problems/ivf_${f//-/_}" --force
done
