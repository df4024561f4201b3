#!/usr/bin/env bash
# Remake the committed problem families (problems/README.md) with OSQP's solutions included.
# Each committed folder is taken out of the work tree with `git rm` first (which refuses a folder
# with local changes, so nothing uncommitted is lost) and exported anew; `git diff` then shows
# what changed. The reference set is frozen: its closed-loop states came
# from the closed loop of the commit that made it, which has changed since; pass --reference to
# remake it too (with other closed-loop states).
set -euo pipefail
cd "$(dirname "$0")/.."
bin=$(bash scripts/venv.sh)
command -v cmake >/dev/null 2>&1 || export PATH="$bin:$PATH"
cargo build --release -p ivf-cli --features osqp --bin ivf
ivf=./target/release/ivf
fresh() { if git ls-files --error-unmatch "$1" >/dev/null 2>&1; then git rm -rq "$1"; fi; }
if [ "${1:-}" = "--reference" ]; then
    fresh problems/ivf_reference
    $ivf export-problems --count 300 --closed-loop 100 --seed 1 --out problems/ivf_reference
fi
fresh problems/ivf_closed_loop
$ivf export-problems --family closed-loop --count 100 --seed 12 --out problems/ivf_closed_loop
for f in near-boundary near-target near-singular joint-limits hessian-on numeric-gradient; do
    fresh "problems/ivf_${f//-/_}"
    $ivf export-problems --family "$f" --count 40 --seed 12 --out "problems/ivf_${f//-/_}"
done
