#!/usr/bin/env bash
# The paper's claims judged across seeds and the parameters that drive them: every sweep file of
# experiments/verdicts/ is planned into OUT/sweeps/NAME and its missing cells run, then
# `ivf sweep verdicts` judges every claim on every cell (OUT/tables: verdicts.csv, verdicts.md)
# and the summary table of experiments/README.md is regenerated from it (scripts/doc_tables.py).
# Rerunning computes only what is missing; a folder whose cells another build of ivf ran is
# refused by the verdicts step (plan into a new OUT). About 20 minutes on 2 cores (about 330 cells).
#   bash scripts/verdicts.sh [OUT] [IVF]     (defaults: results/verdicts, target/release/ivf)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-results/verdicts}
ivf=${2:-target/release/ivf}
[ -x "$ivf" ] || { echo "verdicts: $ivf not found; build it with cargo build --release --bin ivf" >&2; exit 2; }
dirs=()
for f in experiments/verdicts/*.toml; do
    name=$(basename "$f" .toml)
    "$ivf" sweep plan "$f" --out "$out/sweeps/$name" >&2
    "$ivf" sweep run "$out/sweeps/$name" 2>/dev/null >&2
    dirs+=("$out/sweeps/$name")
done
"$ivf" sweep verdicts "${dirs[@]}" --out "$out/tables" --force
if [ "$out" = results/verdicts ]; then
    python3 scripts/doc_tables.py --only verdicts verdicts_detail >&2
fi
