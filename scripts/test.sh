#!/usr/bin/env bash
# The tests: set up, then run the unit, diagram and claim tests and execute the notebooks.
# Both run on pytest-xdist workers (-n auto: one per core). --dist loadgroup keeps the tests of
# one xdist_group (a shared session fixture, see tests/analysis/conftest.py) in one worker.
# Every test writes only under its tmp_path; notebooks only to temporary directories.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
export MPLBACKEND=Agg DRAKE_ACTUATORS_FAST=1
.venv/bin/python -m pytest -q -n auto --dist loadgroup tests "$@"
.venv/bin/python -m pytest -q -n auto --nbmake notebooks
