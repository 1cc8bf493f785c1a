#!/usr/bin/env bash
# The tests: set up, then execute the notebooks and run the unit, diagram and claim tests.
# One pytest session on pytest-xdist workers (-n auto: one per core): each notebook is one test
# (nbmake, with DRAKE_ACTUATORS_FAST=1), listed first so the long items start first and the short
# tests fill the workers up; --dist loadgroup keeps the tests of one xdist_group (a shared session
# fixture, see tests/analysis/conftest.py) in one worker. Every test writes only under its
# tmp_path, the notebooks only to temporary directories. Arguments go to pytest.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
export MPLBACKEND=Agg DRAKE_ACTUATORS_FAST=1
.venv/bin/python -m pytest -q -n auto --dist loadgroup --nbmake notebooks tests "$@"
