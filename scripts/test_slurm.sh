#!/usr/bin/env bash
# The sweep on a real SLURM cluster (scripts/slurm-local.sh brings up a one-node one): a small
# sweep submitted as a 3-task job array merges to the bytes of a local run; a second copy
# cancelled part-way reports its missing cells, is resubmitted with --missing, and merges to
# the same bytes again. Fails (never skips) when SLURM cannot be brought up.
#   bash scripts/test_slurm.sh [IVF]     (default target/debug/ivf)
set -euo pipefail
cd "$(dirname "$0")/.."
ivf=$(realpath "${1:-target/debug/ivf}")
if ! bash scripts/slurm-local.sh; then
    echo "test_slurm: FAILED: could not bring up a local SLURM cluster (see above)" >&2
    exit 1
fi
work=$(mktemp -d /var/tmp/ivf-slurm-test.XXXXXX)
trap 'scancel --name=ivf-sweep >/dev/null 2>&1 || true' EXIT
cat >"$work/small.toml" <<'TOML'
base = "exp2"
seeds = [1, 2]
[set]
subjects = 2
trials = 1
[factors]
"operator.contact_patience_s.mean" = [1.0, 5.0]
"beta.k" = [0.0, 0.2]
TOML
fail() { echo "test_slurm: FAILED: $*" >&2; exit 1; }
# Wait (at most $2 s) until job $1 has left the queue.
wait_job() {
    for _ in $(seq 1 "$(( $2 * 5 ))"); do
        [ -z "$(squeue -h -j "$1" 2>/dev/null)" ] && return 0
        sleep 0.2
    done
    fail "job $1 still queued or running after $2 s"
}
done_cells() { "$ivf" sweep status "$1" --json | python3 -c 'import json,sys; print(json.load(sys.stdin)["done"])'; }

"$ivf" sweep plan "$work/small.toml" --out "$work/local" >/dev/null
"$ivf" sweep run "$work/local" 2>/dev/null >/dev/null
"$ivf" sweep merge "$work/local" >/dev/null

# 1. A 3-task array.
"$ivf" sweep plan "$work/small.toml" --out "$work/a" >/dev/null
job=$("$ivf" sweep slurm "$work/a" --tasks 3 --submit | tail -1)
[[ "$job" =~ ^[0-9]+$ ]] || fail "sweep slurm --submit printed '$job' as the job id"
wait_job "$job" 300
"$ivf" sweep status "$work/a"
"$ivf" sweep merge "$work/a" >/dev/null
cmp "$work/local/merged/sweep.csv" "$work/a/merged/sweep.csv" \
    || fail "the SLURM array's merge differs from the local run's"
grep -q '"array_task_id"' "$work"/a/cells/*/manifest.json || fail "no SLURM ids in the cells' manifests"

# 2. A second copy, cancelled after its first cell; recovered with --missing.
"$ivf" sweep plan "$work/small.toml" --out "$work/b" >/dev/null
job=$("$ivf" sweep slurm "$work/b" --tasks 3 --submit | tail -1)
for _ in $(seq 1 1500); do
    [ "$(done_cells "$work/b")" -ge 1 ] && break
    sleep 0.2
done
scancel "$job"
wait_job "$job" 60
missing=$("$ivf" sweep status "$work/b" --json | python3 -c 'import json,sys; s=json.load(sys.stdin); assert not s["broken"], s["broken"]; print(s["missing"])')
echo "test_slurm: cancelled with $missing of 8 cells missing" >&2
[ "$missing" -gt 0 ] || fail "the cancelled array had finished every cell: nothing to recover"
if "$ivf" sweep merge "$work/b" >/dev/null 2>&1; then fail "merge accepted a sweep with missing cells"; fi
job=$("$ivf" sweep slurm "$work/b" --tasks 3 --missing --submit | tail -1)
grep -q '^#SBATCH --array=[0-9,]*$' "$work/b/sweep.sbatch" || fail "--missing wrote no list of shards"
wait_job "$job" 300
[ "$(done_cells "$work/b")" = 8 ] || fail "the resubmitted shards left cells missing"
"$ivf" sweep merge "$work/b" >/dev/null
cmp "$work/local/merged/sweep.csv" "$work/b/merged/sweep.csv" \
    || fail "the recovered sweep's merge differs from the local run's"
rm -rf "$work"
echo "test_slurm: ok (3-task array, cancel and --missing recovery, merges byte-identical)" >&2
