#!/usr/bin/env bash
# The workbench's test command (README "Set up"): Rust tests, then the Python validation of the
# exported QP set against piqp and proxsuite, when that set exists.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --workspace
if [ -f scripts/validate_qp.py ] && compgen -G "problems/*/*.json" >/dev/null; then
    bash scripts/validate.sh
fi
