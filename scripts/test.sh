#!/usr/bin/env bash
# The workbench's test command (README "Set up"): every Rust test of the default build (the
# back-ends classical, qp-goldfarb-idnani and qp-clarabel), in one build that the tests and the
# `ivf` binary they drive share. The optional back-ends (OSQP, Clarabel-faer) and the Python
# validations are in scripts/test-full.sh, which CI runs too.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --workspace "$@"
