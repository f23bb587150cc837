#!/usr/bin/env bash
# Quick start 2: install what is missing, build everything (warnings are
# errors, the flags of quick start 1, whose objects it reuses), run the test
# suite (GoogleTest unit tests, scene tests, rules, scene validation).
#   bash scripts/test.sh          every test but those labelled 'slow'
#   bash scripts/test.sh --all    every test (CI: .ci/run)
# GRANBATH_BUILD_TYPE=Debug runs it on a Debug build (build-debug/, deal.II's
# Asserts active; see scripts/build.sh). Further arguments go to ctest.
set -euo pipefail
cd "$(dirname "$0")/.."
select=(-LE slow)
if [ "${1:-}" = --all ]; then
  select=()
  shift
fi
bash scripts/install-deps.sh
bash scripts/build.sh
type=${GRANBATH_BUILD_TYPE:-Release}
default_dir=build
[ "$type" = Debug ] && default_dir=build-debug
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
ctest --test-dir "${GRANBATH_BUILD_DIR:-$default_dir}" -j2 --output-on-failure --timeout 1800 \
  "${select[@]}" "$@"
