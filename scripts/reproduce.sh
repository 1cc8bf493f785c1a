#!/usr/bin/env bash
# The main job: set up, then write the reproduction report (report/report.md, report.json, PNGs).
# Extra arguments go to `drake-actuators reproduce` (e.g. a paper key, --out DIR, --full).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
if [ "$#" -eq 0 ]; then set -- all --out report; fi
.venv/bin/drake-actuators reproduce "$@"
