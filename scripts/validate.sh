#!/usr/bin/env bash
# Run scripts/validate_qp.py in its own virtual environment (scripts/.venv, git-ignored),
# created from scripts/requirements.txt on first use or when the requirements change.
set -euo pipefail
cd "$(dirname "$0")/.."
venv=scripts/.venv
stamp="$venv/.requirements.sha"
want=$(sha256sum scripts/requirements.txt | cut -d' ' -f1)
if [ ! -x "$venv/bin/python" ] || [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
    echo "== creating $venv from scripts/requirements.txt"
    python3 -m venv "$venv"
    "$venv/bin/pip" install -q --upgrade pip
    "$venv/bin/pip" install -q -r scripts/requirements.txt
    echo "$want" > "$stamp"
fi
exec "$venv/bin/python" scripts/validate_qp.py "$@"
