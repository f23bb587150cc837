#!/usr/bin/env bash
# The transients study of docs/accuracy.md ("Transients"): the L2 error of P
# against the exact Ornstein-Uhlenbeck transient after one relaxation time,
# against wall time, for ARKODE DIRK orders 2-5 and the explicit method across
# tolerances and for element degrees 1-6. Two starts at M = 100 (paper
# physics, Langevin gas + bath): the hot offset Gaussian of the foundation
# bench, case (c) (T0 = 1, V0 = (0.1, 0.05)), and a start far from
# equilibrium (T0 = 20, at rest). Task = convergence runs, then
# scripts/transient_study.py draws docs/figures/accuracy_transients.png and
# prints the tables. Run from the repository root after a build, on a quiet
# machine:
#   bash scripts/transient_study.sh [OUT]      (default OUT = output/transient_study)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-output/transient_study}
granbath=${GRANBATH:-build/bin/granbath}
mkdir -p "$out/scenes"
root=$(pwd)
out=$(cd "$out" && pwd)
granbath=$(cd "$(dirname "$granbath")" && pwd)/$(basename "$granbath")

# scene NAME START LADDER VALUES EXTRA_LINES
scene() {
  local name=$1 start=$2 ladder=$3 values=$4 extra=${5:-}
  {
    echo "include $root/parameters/include/paper_physics.prm"
    echo "set Task = convergence"
    echo "subsection Physics"
    echo "  set Intruder mass = 100"
    echo "end"
    echo "subsection Initial condition"
    echo -e "$start"
    echo "end"
    echo "subsection Output"
    echo "  set Progress = false"
    echo "end"
    echo "subsection Convergence"
    echo "  set Base task = evolve"
    echo "  set Ladder    = $ladder"
    echo "  set Values    = $values"
    echo "end"
    echo "subsection Accuracy"
    echo "  set Error estimate = off"
    echo "end"
    echo -e "$extra"
  } > "$out/scenes/$name.prm"
}

# Time ladders on a mesh whose space error (Q5, core 5: 3.3e-7 for the hot
# offset) stays below the time errors of interest.
fine="subsection Discretization\n  set Element degree = 5\nend\nsubsection Mesh\n  set Core half width = 5\nend"
time="subsection Time stepping\n  set End time = 1\n  set Output interval = 1"
hot="  set Temperature   = 1\n  set Mean velocity = 0.1, 0.05"
far="  set Temperature   = 20"
# DIRK orders over the tolerance (order 2 stops at 1e-5: at 1e-7 it took
# 188 s for the far start), explicit orders 3 and 5.
scene hot_dirk2 "$hot" tolerance "1e-3, 1e-4, 1e-5" "$fine\n$time\n  set Order = 2\nend"
scene hot_dirk3 "$hot" tolerance "1e-3, 1e-4, 1e-5, 1e-6, 1e-7" "$fine\n$time\n  set Order = 3\nend"
for order in 4 5; do
  scene hot_dirk$order "$hot" tolerance "1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8" \
    "$fine\n$time\n  set Order = $order\nend"
done
for order in 3 5; do
  scene hot_erk$order "$hot" tolerance "1e-4, 1e-6" \
    "$fine\n$time\n  set Method = explicit\n  set Order = $order\nend"
done
scene far_dirk5 "$far" tolerance "1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8" "$fine\n$time\n  set Order = 5\nend"
# Degrees at a tight time tolerance (DIRK 5, 1e-8): the space error alone.
for s in hot far; do
  start=$hot
  [ $s = far ] && start=$far
  scene ${s}_degree "$start" p "1, 2, 3, 4, 5, 6" \
    "subsection Mesh\n  set Core half width = 5\nend\n$time\n  set Order = 5\n  set Relative tolerance = 1e-8\nend"
done

for f in "$out"/scenes/*.prm; do
  name=$(basename "$f" .prm)
  echo "== $name" >&2
  timeout 300 "$granbath" "$f" --output "$out/$name" > "$out/$name.log" 2>&1 || {
    echo "transient_study: $name failed (see $out/$name.log)" >&2
    exit 1
  }
done
/usr/bin/python3 scripts/transient_study.py "$out" docs/figures/accuracy_transients.png
