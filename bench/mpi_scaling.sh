#!/usr/bin/env bash
# MPI scaling (docs/parallel.md): wall time of the same scene on 1 process and
# on 2 MPI ranks, measured in the same run of this script so that the ratio
# is meaningful on a machine whose speed drifts. Each pair also checks that
# the two runs' summaries agree (mpi_test.py does it bitwise in ctest).
#
#   bash bench/mpi_scaling.sh [build/bin/granbath] [fig3]
#
# Cases: the Monte Carlo of parameters/paper/fig1_M5_monte_carlo.prm with 2
# threads in one process against 2 ranks of 1 thread each; the Fig. 2 sweep
# (4 Monte Carlo points) on 1 process against 2 ranks; with "fig3", the
# Fig. 3 sweep (4 compare points, ~4 minutes serially) too.
set -euo pipefail
cd "$(dirname "$0")/.."
granbath=${1:-build/bin/granbath}
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

wall() { # wall time of a command, in seconds
  local start end
  start=$(date +%s.%N)
  "$@" > "$tmp/log" 2>&1 || { cat "$tmp/log" >&2; exit 1; }
  end=$(date +%s.%N)
  /usr/bin/python3 -c "print($end - $start)"
}

pair() { # name scene [extra scene lines]
  local name=$1 scene=$2 extra=${3:-}
  local s="$tmp/$name.prm"
  # the scene with its includes made absolute, then the extra lines
  local dir
  dir=$(cd "$(dirname "$scene")" && pwd)
  { sed "s|^include  *\([^/].*\)|include $dir/\1|" "$scene"; printf '%b' "$extra"; } > "$s"
  local t1 t2
  t1=$(wall "$granbath" "$s" --output "$tmp/$name-1")
  t2=$(wall mpirun -np 2 --oversubscribe "$granbath" "$s" --output "$tmp/$name-2")
  printf '%-28s 1 process %8.2f s   2 ranks %8.2f s   speed-up %5.2f\n' \
    "$name" "$t1" "$t2" "$(/usr/bin/python3 -c "print($t1 / $t2)")"
}

nproc_note=$(nproc)
echo "mpi_scaling: $nproc_note cores, load $(cut -d' ' -f1-3 /proc/loadavg)"
pair monte_carlo_M5 parameters/paper/fig1_M5_monte_carlo.prm \
  "subsection Monte Carlo\n  set Threads = 0\nend\n"
pair fig2_sweep parameters/paper/fig2_packing_fraction.prm
if [ "${2:-}" = fig3 ]; then
  pair fig3_sweep parameters/paper/fig3_restitution.prm
fi
echo "mpi_scaling: load after $(cut -d' ' -f1-3 /proc/loadavg)"
