#!/usr/bin/env bash
# The tests: set up, then run the unit, diagram and claim tests and execute the notebooks.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
export MPLBACKEND=Agg DRAKE_ACTUATORS_FAST=1
.venv/bin/python -m pytest -q tests "$@"
.venv/bin/python -m pytest -q --nbmake notebooks
