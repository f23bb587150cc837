#!/usr/bin/env bash
# The transient work-precision study of docs/accuracy.md ("Transients"):
# L2 error at one relaxation time against wall time, for the hot offset start
# and a start far from equilibrium, DIRK orders 2-5 and the explicit method
# across tolerances, element degrees 1-6. Writes
# docs/figures/accuracy_transients.csv and .png. Run on an idle machine
# (the wall times are the point); about 5 minutes on 2 cores.
#   GRANBATH_BUILD_DIR  build directory (default: build)
set -euo pipefail
cd "$(dirname "$0")/.."
dir=${GRANBATH_BUILD_DIR:-build}
cmake --build "$dir" -j2 --target bench_fe_transient_bench
"$dir/bin/bench_fe_transient_bench" study > docs/figures/accuracy_transients.csv
/usr/bin/python3 scripts/plot_accuracy_transients.py docs/figures/accuracy_transients.csv \
  docs/figures/accuracy_transients.png
