#!/usr/bin/env bash
# Quick start 2: install what is missing, build, run the whole test suite
# (GoogleTest unit tests, scene tests, scene validation). CI runs exactly this.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
ctest --test-dir build -j2 --output-on-failure --timeout 900
