#!/usr/bin/env bash
# The long checks (CI runs them after scripts/test.sh): every Rust test again with every optional
# back-end (OSQP, whose C sources osqp-sys builds with cmake, and Clarabel-faer) and the fault
# injection; then, with the `ivf` binary that build made, the Python validation of the committed
# QP set against piqp and proxsuite, of `ivf fk` on third-party URDFs against Pinocchio, a sweep
# as a job array on a local one-node SLURM cluster (scripts/test_slurm.sh: needs root to install
# and start it), and the scripts' own tests (the Python package's are in scripts/test.sh). A
# machine without cmake gets it from PyPI, in the scripts' virtual environment (scripts/venv.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
bin=$(bash scripts/venv.sh)
if ! command -v cmake >/dev/null 2>&1; then
    export PATH="$bin:$PATH"
fi
cargo test --workspace --all-features
# The binary the tests above drove (cargo test builds it with the test profile into
# target/debug): no second build.
ivf=target/debug/ivf
"$bin/python" scripts/validate_urdf.py --ivf "$ivf"
bash scripts/test_slurm.sh "$ivf"
# The scripts themselves: malformed inputs, the solver comparison on a few problems, and the
# parsers and summary of the speed figures (speed_targets.py).
IVF="$ivf" "$bin/python" scripts/test_scripts.py
if [ -f scripts/validate_qp.py ] && compgen -G "problems/*/*.json" >/dev/null; then
    bash scripts/validate.sh
fi