#!/usr/bin/env bash
# Quick start 1: install what is missing, build the granbath executable and
# the Python package (only what they need: no tests, no benchmarks), run the
# default scene.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh granbath granbath_python
./build/bin/granbath parameters/default.prm --output output/default
echo "summary: output/default/summary.json"
