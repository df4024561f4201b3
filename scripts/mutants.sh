#!/usr/bin/env bash
# Mutation testing (cargo-mutants) of the files that carry the paper's behaviour: every mutant of
# those files should make a test of its crate fail. Outcomes go to results/mutants/mutants.out/
# (cargo-mutants' own files); a whole-file run also regenerates docs/mutants.md
# (scripts/mutants_summary.py: catch rate per file, every survivor, and the ones judged
# equivalent in scripts/mutants-equivalent.txt with their reason).
#   bash scripts/mutants.sh                     every mutant of the files (hours on 2 cores)
#   bash scripts/mutants.sh --in-diff REV       only mutants on lines changed since REV
#   bash scripts/mutants.sh --iterate           skip the mutants a previous run caught
#   bash scripts/mutants.sh --shard K/N         one shard of the mutants (e.g. a SLURM array task)
# Further arguments go to cargo mutants. Installs the pinned cargo-mutants when missing.
set -euo pipefail
cd "$(dirname "$0")/.."
version=27.1.0
files=(
    crates/guidance/src/beta.rs crates/guidance/src/cone.rs crates/guidance/src/admittance.rs
    crates/guidance/src/damping.rs crates/guidance/src/force.rs
    crates/ik/src/beta_term.rs crates/ik/src/formulation.rs crates/ik/src/classical.rs
    crates/ik/src/safety.rs crates/control/src/controller.rs
)
if [ "$(cargo mutants --version 2>/dev/null | awk '{print $2}')" != "$version" ]; then
    echo "== installing cargo-mutants $version" >&2
    cargo install -q cargo-mutants --version "$version" --locked
fi
args=()
whole=1
while [ $# -gt 0 ]; do
    case "$1" in
        --in-diff)
            [ $# -ge 2 ] || { echo "mutants.sh: --in-diff needs a revision" >&2; exit 2; }
            diff=$(mktemp)
            trap 'rm -f "$diff"' EXIT
            git diff "$2" -- "${files[@]}" >"$diff"
            if [ ! -s "$diff" ]; then
                echo "mutants.sh: no change to the mutated files since $2"
                exit 0
            fi
            args+=(--in-diff "$diff")
            whole=0
            shift 2;;
        --shard) args+=(--shard "$2"); whole=0; shift 2;;
        *) args+=("$1"); shift;;
    esac
done
file_args=()
for f in "${files[@]}"; do file_args+=(--file "$f"); done
mkdir -p results/mutants
status=0
cargo mutants --no-shuffle --output results/mutants "${file_args[@]}" "${args[@]}" || status=$?
# cargo-mutants exits 2 when mutants were missed, 3 on timeouts; other codes are its own failures.
if [ "$whole" = 1 ] && [ -f results/mutants/mutants.out/outcomes.json ]; then
    python3 scripts/mutants_summary.py results/mutants/mutants.out --out docs/mutants.md
fi
exit "$status"
