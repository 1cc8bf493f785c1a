#!/usr/bin/env bash
# The tests: set up, then execute the notebooks and run the unit, diagram and claim tests, then
# build the documentation site with warnings as errors.
# One pytest session on pytest-xdist workers (-n auto: one per core): each notebook is one test
# (nbmake, with DRAKE_ACTUATORS_FAST=1), listed first so the long items start first and the short
# tests fill the workers up; --dist loadgroup keeps the tests of one xdist_group (a shared session
# fixture, see tests/analysis/conftest.py) in one worker. Every test writes only under its
# tmp_path, the notebooks only to temporary directories -- except that the notebooks run on copies
# in docs/.nbrun.XXXX/, a folder of this run (a notebook finds the repository from its folder; not
# under _build/, which nbmake does not collect), where nbmake --overwrite saves each executed copy;
# they then replace docs/_build/executed/, which the docs show (scripts/docs.sh: the docs build
# never executes a notebook).
# Arguments go to pytest. Exit status: pytest's if it failed, else the docs build's.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
export MPLBACKEND=Agg DRAKE_ACTUATORS_FAST=1
# the notebooks' kernel draws figures inline, Jupyter's own default, which MPLBACKEND=Agg would
# turn off: the executed copies keep the figures of plt.show() for the docs
.venv/bin/python -m ipykernel install --sys-prefix --name drake-actuators-inline \
    --display-name "Python 3 (drake-actuators, inline figures)" \
    --env MPLBACKEND module://matplotlib_inline.backend_inline >/dev/null
mkdir -p docs/_build
run=$(mktemp -d docs/.nbrun.XXXX)
trap 'rm -rf "$run"' EXIT
cp notebooks/*.ipynb "$run"/
status=0
.venv/bin/python -m pytest -q -n auto --dist loadgroup --nbmake --overwrite \
    --nbmake-kernel=drake-actuators-inline "$run" tests "$@" || status=$?
(
    flock 9  # one docs build at a time in this working tree
    rm -rf docs/_build/executed
    mv "$run" docs/_build/executed
) 9>docs/_build/.lock
t0=$(date +%s)
bash scripts/docs.sh -E || { rc=$?; [ "$status" -ne 0 ] || status=$rc; }
echo "docs built in $(( $(date +%s) - t0 )) s"
exit "$status"
