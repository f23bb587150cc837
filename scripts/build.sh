#!/usr/bin/env bash
# Configure and build granbath (Ninja, 2 jobs). Idempotent: a second run
# rebuilds only what changed.
#   GRANBATH_BUILD_TYPE  Release (default) or Debug (deal.II's debug library,
#                        its Asserts active)
#   GRANBATH_BUILD_DIR   build directory (default: build, or build-debug for Debug)
#   GRANBATH_WERROR      ON: warnings are errors (scripts/test.sh, i.e. CI);
#                        unset: keep the build directory's setting (OFF when new)
set -euo pipefail
cd "$(dirname "$0")/.."
type=${GRANBATH_BUILD_TYPE:-Release}
default_dir=build
[ "$type" = Debug ] && default_dir=build-debug
dir=${GRANBATH_BUILD_DIR:-$default_dir}
options=(-G Ninja -DCMAKE_BUILD_TYPE="$type")
[ -n "${GRANBATH_WERROR:-}" ] && options+=(-DGRANBATH_WERROR="$GRANBATH_WERROR")
mkdir -p "$dir"
cmake -S . -B "$dir" "${options[@]}" > "$dir/configure.log" || { cat "$dir/configure.log"; exit 1; }
cmake --build "$dir" -j2
