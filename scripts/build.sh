#!/usr/bin/env bash
# Configure and build granbath (Ninja, 2 jobs). Idempotent: a second run
# rebuilds only what changed.
#   bash scripts/build.sh [TARGET...]   the named targets (e.g. granbath), or all
#   GRANBATH_BUILD_TYPE  Release (default) or Debug (deal.II's debug library,
#                        its Asserts active)
#   GRANBATH_BUILD_DIR   build directory (default: build, or build-debug for Debug)
#   GRANBATH_WERROR      ON (default): warnings are errors, in every build, so
#                        that the quick start's build and the test suite's
#                        share their objects; OFF for a local experiment
set -euo pipefail
cd "$(dirname "$0")/.."
type=${GRANBATH_BUILD_TYPE:-Release}
default_dir=build
[ "$type" = Debug ] && default_dir=build-debug
dir=${GRANBATH_BUILD_DIR:-$default_dir}
options=(-G Ninja -DCMAKE_BUILD_TYPE="$type" -DGRANBATH_WERROR="${GRANBATH_WERROR:-ON}")
mkdir -p "$dir"
cmake -S . -B "$dir" "${options[@]}" > "$dir/configure.log" || { cat "$dir/configure.log"; exit 1; }
cmake --build "$dir" -j2 ${1:+--target "$@"}
