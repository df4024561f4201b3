#!/usr/bin/env bash
# The workbench's test command (README "Set up"): every Rust test with every back-end (OSQP and
# Clarabel-faer included), then the Python validation of the committed QP set against piqp and
# proxsuite, of `ivf fk` on third-party URDFs against Pinocchio, a sweep on a local SLURM
# cluster (scripts/test_slurm.sh: needs root to install and start it), and the scripts' own tests
# (malformed inputs, the solver comparison on a few problems). osqp-sys builds OSQP with cmake:
# a machine without cmake gets it from PyPI, in the scripts' virtual environment.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=$(bash scripts/venv.sh)
if ! command -v cmake >/dev/null 2>&1; then
    export PATH="$bin:$PATH"
fi
cargo test --workspace --all-features
# The same feature set as the tests: no second build of the binary.
cargo build --all-features --bin ivf
"$bin/python" scripts/validate_urdf.py --ivf target/debug/ivf
# The sweep as a SLURM job array on a one-node cluster brought up here (fails if it cannot be).
bash scripts/test_slurm.sh target/debug/ivf
# The scripts themselves: malformed inputs, the solver comparison on a few problems, and the
# parsers and summary of the speed figures (speed_targets.py).
IVF=target/debug/ivf "$bin/python" scripts/test_scripts.py
if [ -f scripts/validate_qp.py ] && compgen -G "problems/*/*.json" >/dev/null; then
    bash scripts/validate.sh
fi
