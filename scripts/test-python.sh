#!/usr/bin/env bash
# The Python package (crates/python): its wheel built from the repository with maturin (abi3,
# CPython >= 3.9; nothing prebuilt is downloaded but the build tools of scripts/requirements.txt),
# installed into the scripts' virtual environment, then its pytest suite: agreement with the Rust
# solver on the committed problem set, qpsolvers' registration, padding, qpbenchmark's runner on
# one family, bad inputs; the control step against `ivf step --json` (the binary in $IVF, default
# target/debug/ivf, which scripts/test.sh builds). Prints where the wheel is.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=$(bash scripts/venv.sh)
out=crates/python/target/wheels
rm -f "$out"/ivf-*.whl
(cd crates/python && PYO3_PYTHON="$bin/python" "$bin/maturin" build --release -q -o target/wheels)
"$bin/pip" install -q --force-reinstall --no-deps "$out"/ivf-*.whl
"$bin/python" -m pytest -q crates/python/tests
ls "$out"/ivf-*.whl
