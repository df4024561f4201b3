#!/usr/bin/env bash
# Mutation testing (cargo-mutants) of the files that carry the paper's behaviour, the verdicts'
# statistics and claims, the trial metrics and the dense QP solver: every mutant of those files
# should make a test of its crate fail. Outcomes go to results/mutants/mutants.out/
# (cargo-mutants' own files); a whole-file run also regenerates docs/mutants.md
# (scripts/mutants_summary.py: catch rate per file, every survivor, and the ones judged
# equivalent in scripts/mutants-equivalent.txt with their reason).
#   bash scripts/mutants.sh                     every mutant of the files (hours on 2 cores)
#   bash scripts/mutants.sh --in-diff REV       only mutants on lines changed since REV
#   bash scripts/mutants.sh --iterate           skip the mutants a previous run caught
#   bash scripts/mutants.sh --shard K/N         one shard of the mutants (e.g. a SLURM array task)
#   bash scripts/mutants.sh --ci                the lines the last commit changed, when at most
#       MAX_CI_MUTANTS (15) mutants: in place (reusing target/, so only in a throwaway clone),
#       exit 1 on a survivor scripts/mutants-equivalent.txt does not explain
# Further arguments go to cargo mutants. Installs the pinned cargo-mutants when missing.
set -euo pipefail
cd "$(dirname "$0")/.."
version=27.1.0
files=(
    crates/guidance/src/beta.rs crates/guidance/src/cone.rs crates/guidance/src/admittance.rs
    crates/guidance/src/damping.rs crates/guidance/src/force.rs
    crates/ik/src/beta_term.rs crates/ik/src/formulation.rs crates/ik/src/classical.rs
    crates/ik/src/safety.rs crates/control/src/controller.rs
    crates/results/src/stats.rs crates/results/src/paired.rs crates/results/src/claim.rs
    crates/results/src/claim/pool.rs crates/results/src/claim/label.rs
    crates/results/src/claim/schema.rs
    crates/sim/src/metrics/beta.rs crates/sim/src/metrics/work.rs
    crates/sim/src/metrics/geometry.rs crates/sim/src/metrics/counts.rs
    crates/qp/src/goldfarb_idnani.rs
)
if [ "$(cargo mutants --version 2>/dev/null | awk '{print $2}')" != "$version" ]; then
    echo "== installing cargo-mutants $version" >&2
    cargo install -q cargo-mutants --version "$version" --locked
fi
args=()
whole=1
file_args=()
for f in "${files[@]}"; do file_args+=(--file "$f"); done
if [ "${1:-}" = "--ci" ]; then
    max=${MAX_CI_MUTANTS:-15}
    if ! git rev-parse -q --verify HEAD~1 >/dev/null; then
        echo "mutants.sh --ci: no parent commit to compare with; skipped"
        exit 0
    fi
    diff=$(mktemp)
    trap 'rm -f "$diff"' EXIT
    git diff HEAD~1 HEAD -- "${files[@]}" >"$diff"
    if [ ! -s "$diff" ]; then
        echo "mutants.sh --ci: the last commit changes none of the mutated files"
        exit 0
    fi
    n=$(cargo mutants --list --in-diff "$diff" "${file_args[@]}" 2>/dev/null | wc -l)
    if [ "$n" -eq 0 ]; then
        echo "mutants.sh --ci: no mutant on the lines the last commit changed"
        exit 0
    fi
    if [ "$n" -gt "$max" ]; then
        echo "mutants.sh --ci: $n mutants on the changed lines (more than $max, over 10 minutes here): skipped; run bash scripts/mutants.sh --in-diff HEAD~1"
        exit 0
    fi
    echo "== $n mutants on the lines the last commit changed"
    out=target/mutants-ci
    rm -rf "$out/mutants.out"
    mkdir -p "$out"
    cargo mutants --in-place --baseline skip --no-shuffle --in-diff "$diff" --output "$out" "${file_args[@]}" || true
    python3 scripts/mutants_summary.py "$out/mutants.out" --out "$out/summary.md" --partial
    exit $?
fi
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
mkdir -p results/mutants
status=0
cargo mutants --no-shuffle --output results/mutants "${file_args[@]}" "${args[@]}" || status=$?
# cargo-mutants exits 2 when mutants were missed, 3 on timeouts; other codes are its own failures.
# An --iterate run tests only what the previous one did not catch: the summary reads both.
if [ "$whole" = 1 ] && [ -f results/mutants/mutants.out/outcomes.json ]; then
    prev=()
    if [[ " ${args[*]} " == *" --iterate "* ]] && [ -f results/mutants/mutants.out.old/outcomes.json ]; then
        prev=(results/mutants/mutants.out.old)
    fi
    python3 scripts/mutants_summary.py "${prev[@]}" results/mutants/mutants.out --out docs/mutants.md
fi
exit "$status"
