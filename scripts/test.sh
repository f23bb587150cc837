#!/usr/bin/env bash
# Quick start 2: install what is missing, build (warnings are errors), run the
# whole test suite (GoogleTest unit tests, scene tests, scene validation).
# CI runs exactly this. GRANBATH_BUILD_TYPE=Debug runs it on a Debug build
# (build-debug/, deal.II's Asserts active; see scripts/build.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
GRANBATH_WERROR=ON bash scripts/build.sh
type=${GRANBATH_BUILD_TYPE:-Release}
default_dir=build
[ "$type" = Debug ] && default_dir=build-debug
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
ctest --test-dir "${GRANBATH_BUILD_DIR:-$default_dir}" -j2 --output-on-failure --timeout 1800
