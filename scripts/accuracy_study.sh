#!/usr/bin/env bash
# The work-precision studies of docs/accuracy.md ("Methods at M = 5 and
# M = 100", "Stationary solves"): Task = convergence runs of the paper's Fig. 1
# scenes, then scripts/accuracy_study.py draws docs/figures/accuracy_*.png and
# prints the tables. Run from the repository root after a build:
#   bash scripts/accuracy_study.sh [OUT]          (default OUT = output/accuracy_study)
# GRANBATH_STUDY_ONLY='M5_*' runs only those scenes (and draws nothing).
# Timings: run it on a quiet machine (or twice and take the minimum per rung:
#   GRANBATH_STUDY_REPEAT=2 bash scripts/accuracy_study.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-output/accuracy_study}
granbath=${GRANBATH:-build/bin/granbath}
only=${GRANBATH_STUDY_ONLY:-} # a glob of scene names to run (default: all)
repeat=${GRANBATH_STUDY_REPEAT:-1}
mkdir -p "$out/scenes"
root=$(pwd)
out=$(cd "$out" && pwd)
granbath=$(cd "$(dirname "$granbath")" && pwd)/$(basename "$granbath")

# scene NAME PAPER_SCENE CONVERGENCE_LINES [EXTRA_LINES]
scene() {
  local name=$1 paper=$2 conv=$3 extra=${4:-}
  {
    echo "include $root/parameters/paper/$paper"
    echo "set Task = convergence"
    echo "subsection Output"
    echo "  set Progress = false"
    echo "end"
    echo "subsection Convergence"
    echo -e "$conv"
    echo "end"
    echo -e "$extra"
  } > "$out/scenes/$name.prm"
}

for M in 5 100; do
  # Part 1: the methods against the exact process (D_tr included).
  scene M${M}_langevin fig1_M${M}_langevin.prm "  set Ladder = h\n  set Values = 0.5, 1, 2"
  scene M${M}_kramers_moyal fig1_M${M}_kramers_moyal.prm "  set Ladder = h\n  set Values = 0.5, 1, 2"
  scene M${M}_boltzmann fig1_M${M}_boltzmann.prm "  set Ladder = p\n  set Values = 2, 3, 4, 5"
  scene M${M}_monte_carlo fig1_M${M}_monte_carlo.prm \
    "  set Base task = monte-carlo\n  set Ladder = walkers\n  set Values = 1000, 4000, 16000, 64000" \
    "subsection Monte Carlo\n  set Measurement relaxation times = 100\n  set Threads = 2\nend"
done
# Part 3: stationary solves, discretisation error only (no D_tr), M = 5.
scene stat_langevin_density fig1_M5_langevin.prm \
  "  set Ladder = h\n  set Values = 0.5, 1, 2, 4\n  set Compute D_tr = false" \
  "subsection Discretization\n  set Unknown = density\nend"
scene stat_langevin_ratio fig1_M5_langevin.prm \
  "  set Ladder = h\n  set Values = 0.5, 1, 2, 4\n  set Compute D_tr = false"
scene stat_kramers_moyal fig1_M5_kramers_moyal.prm \
  "  set Ladder = h\n  set Values = 0.5, 1, 2\n  set Compute D_tr = false"
scene stat_boltzmann_h fig1_M5_boltzmann.prm \
  "  set Ladder = h\n  set Values = 0.5, 0.7, 1\n  set Compute D_tr = false"
# (boltzmann's p-ladder is M5_boltzmann's, whose times include the D_tr solve.)

for r in $(seq 1 "$repeat"); do
  for s in "$out"/scenes/*.prm; do
    name=$(basename "$s" .prm)
    # shellcheck disable=SC2053
    [ -n "$only" ] && [[ $name != $only ]] && continue
    dir="$out/$name"
    [ "$r" -gt 1 ] && dir="$out/$name.repeat$r"
    echo "== $name (pass $r)"
    # The paper scenes include ../include/paper_physics.prm, which deal.II
    # resolves against the working directory.
    (cd "$root/parameters/paper" && "$granbath" "$s" --output "$dir" | tail -n 12)
  done
done
[ -n "$only" ] || /usr/bin/python3 scripts/accuracy_study.py "$out" docs/figures
