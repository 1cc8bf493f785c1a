#!/usr/bin/env bash
# Build the documentation site into docs/_build/html (open docs/_build/html/index.html): the README
# and the docs/ pages (myst-parser), the API reference generated from the docstrings (autodoc,
# napoleon), the notebooks (myst-nb). The notebooks are not executed here: each page
# shows the copy that the test command executed (docs/_build/executed/, see scripts/test.sh), or
# the notebook without outputs where there is none. Warnings are errors (-W --keep-going: every
# warning is reported, then the build fails). Needs the venv of scripts/setup.sh (the test extra
# includes the docs extra; or pip install -e ".[docs]"). Arguments go to sphinx-build: -E for a
# full rebuild (an incremental build re-reads, and so reports the warnings of, changed pages only;
# the test command always passes -E).
set -euo pipefail
cd "$(dirname "$0")/.."
export MPLBACKEND=Agg
mkdir -p docs/_build
exec 9>docs/_build/.lock
flock 9  # one build at a time in this working tree (conf.py writes docs/api/ and docs/notebooks/)
.venv/bin/python -m sphinx -W --keep-going -q -j auto -b html -d docs/_build/doctrees \
    docs docs/_build/html "$@"
echo "docs: docs/_build/html/index.html"
