#!/usr/bin/env bash
# Create or refresh the scripts' virtual environment (scripts/.venv, git-ignored) from
# scripts/requirements.txt: the Python reference solvers, and cmake for osqp-sys. Idempotent;
# rebuilt when the requirements change. Source it or run it; prints the venv's bin folder.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
venv=scripts/.venv
stamp="$venv/.requirements.sha"
want=$(sha256sum scripts/requirements.txt | cut -d' ' -f1)
if [ ! -x "$venv/bin/python" ] || [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
    echo "== creating $venv from scripts/requirements.txt" >&2
    python3 -m venv "$venv"
    "$venv/bin/pip" install -q --upgrade pip >&2
    "$venv/bin/pip" install -q -r scripts/requirements.txt >&2
    echo "$want" > "$stamp"
fi
echo "$PWD/$venv/bin"
