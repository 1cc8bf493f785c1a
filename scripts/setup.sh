#!/usr/bin/env bash
# Create ./.venv (Python 3.10+) and install drake-actuators with its test extra from PyPI.
# Idempotent: a second run only re-checks the install.
set -euo pipefail
cd "$(dirname "$0")/.."
PY="${PYTHON:-python3}"
if [ ! -x .venv/bin/python ]; then
    "$PY" -m venv .venv
fi
.venv/bin/python -m pip install --quiet --upgrade pip
.venv/bin/python -m pip install --quiet -e ".[test]"
.venv/bin/python -m ipykernel install --sys-prefix --name python3 >/dev/null
