#!/usr/bin/env bash
# Create ./.venv (Python 3.10+) and install drake-actuators with its test extra from PyPI.
# Idempotent. The install is skipped when the environment already matches: .venv/.setup-stamp
# holds the hash of pyproject.toml, the Python version and the package folders' names that the
# last complete install was made from (an edited pyproject.toml, a new top-level package or a
# new Python reinstalls; delete the stamp, or set DRAKE_ACTUATORS_REINSTALL=1, to force it).
set -euo pipefail
cd "$(dirname "$0")/.."
PY="${PYTHON:-python3}"
if [ ! -x .venv/bin/python ]; then
    "$PY" -m venv .venv
fi
stamp_of_tree() {
    {
        cat pyproject.toml
        .venv/bin/python -c 'import sys; print(sys.version)'
        ls -d */__init__.py 2>/dev/null || true
    } | sha256sum | cut -d' ' -f1
}
want=$(stamp_of_tree)
if [ "${DRAKE_ACTUATORS_REINSTALL:-0}" != "1" ] && [ -f .venv/.setup-stamp ] \
        && [ "$(cat .venv/.setup-stamp)" = "$want" ]; then
    exit 0                     # the environment matches pyproject.toml: nothing to install
fi
rm -f .venv/.setup-stamp
.venv/bin/python -m pip install --quiet --upgrade pip
.venv/bin/python -m pip install --quiet -e ".[test]"
.venv/bin/python -m ipykernel install --sys-prefix --name python3 >/dev/null
echo "$want" > .venv/.setup-stamp   # written last: an interrupted install leaves no stamp
