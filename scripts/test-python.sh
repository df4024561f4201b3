#!/usr/bin/env bash
# The Python package (crates/python): its wheel built from the repository with maturin (abi3,
# CPython >= 3.9; nothing prebuilt is downloaded but the build tools of scripts/requirements.txt),
# installed into the scripts' virtual environment, then its pytest suite: agreement with the Rust
# solver on the committed problem set, qpsolvers' registration, padding, qpbenchmark's runner on
# one family, bad inputs; the control step against `ivf step --json` (the binary in $IVF, default
# target/debug/ivf, which scripts/test.sh builds). `--build-only` builds and installs the wheel,
# `--test-only` runs the tests on the installed one; scripts/test.sh runs the two apart, the
# build beside the Rust tests.
set -euo pipefail
cd "$(dirname "$0")/.."
mode=${1:-all}
case "$mode" in
    all | --build-only | --test-only) ;;
    *) echo "test-python.sh: $mode: expected --build-only, --test-only or nothing" >&2; exit 2 ;;
esac
bin=$(bash scripts/venv.sh)
if [ "$mode" != --test-only ]; then
    out=crates/python/target/wheels
    rm -f "$out"/ivf-*.whl
    (cd crates/python && PYO3_PYTHON="$bin/python" "$bin/maturin" build --release -q -o target/wheels)
    "$bin/pip" install -q --force-reinstall --no-deps "$out"/ivf-*.whl
    ls "$out"/ivf-*.whl
fi
if [ "$mode" != --build-only ]; then
    "$bin/python" -m pytest -q crates/python/tests
fi
