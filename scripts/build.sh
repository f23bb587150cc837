#!/usr/bin/env bash
# Configure (once) and build granbath in build/ (Release, Ninja, 2 jobs).
set -euo pipefail
cd "$(dirname "$0")/.."
if [ ! -f build/build.ninja ]; then
  cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
fi
cmake --build build -j2
