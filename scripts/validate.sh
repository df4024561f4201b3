#!/usr/bin/env bash
# Run scripts/validate_qp.py in the scripts' virtual environment (scripts/venv.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
bin=$(bash scripts/venv.sh)
exec "$bin/python" scripts/validate_qp.py "$@"
