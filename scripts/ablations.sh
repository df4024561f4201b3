#!/usr/bin/env bash
# The ablations and sensitivity sweeps of experiments/sweeps/, and their table: each sweep is
# planned into OUT/NAME (a folder holding the same plan is kept), its missing cells run, and
# merged into OUT/NAME/merged; then the markdown table of every merge is printed
# (scripts/sweep_table.py, from the merges' summary.csv). Rerunning computes only what is
# missing. About 2 minutes on 2 cores.
#   bash scripts/ablations.sh [OUT] [IVF]     (defaults: results/sweeps, target/release/ivf)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-results/sweeps}
ivf=${2:-target/release/ivf}
[ -x "$ivf" ] || { echo "ablations: $ivf not found; build it with cargo build --release --bin ivf" >&2; exit 2; }
merged=()
for f in experiments/sweeps/*.toml; do
    name=$(basename "$f" .toml)
    "$ivf" sweep plan "$f" --out "$out/$name" >&2
    "$ivf" sweep run "$out/$name" 2>/dev/null >&2
    "$ivf" sweep merge "$out/$name" >&2
    merged+=("$out/$name/merged")
done
python3 scripts/sweep_table.py "${merged[@]}"
if [ "$out" = results/sweeps ]; then
    python3 scripts/doc_tables.py --only ablations >&2
fi
