#!/usr/bin/env bash
# Stage-solve benchmark of issue 10 (docs/benchmarks.md, "Stage solves"):
# parameters/paper/fig1_M2_kramers_moyal_evolve.prm with the error estimate
# off (Kramers-Moyal gas at M = 2, 10 relaxation times, 68121 dofs), run
# back to back with Time stepping/Align steps = false and true (ARKODE's PID
# controller), and aligned with the I controller (Time stepping/Step
# controller = i, the default; docs/benchmarks.md, "Step controller"), and, when
# both are installed, with the reference BLAS and OpenBLAS (serial) picked
# by LD_LIBRARY_PATH: one table, and each row's wall time as a ratio to
# the first row's (the machine's speed drifts between runs of the script,
# not much within one).
#
# Usage: bash bench/km_evolve_M2.sh [GRANBATH] [REPEATS]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
granbath="${1:-$root/build/bin/granbath}"
# The runs start in parameters/paper: a relative GRANBATH is taken from the
# caller's directory.
granbath="$(realpath "$granbath")"
repeats="${2:-1}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
lib=/usr/lib/x86_64-linux-gnu
blas_variants=("default:")
if [ -e "$lib/blas/libblas.so.3" ] && [ -e "$lib/openblas-serial/libblas.so.3" ]; then
  blas_variants=("reference:$lib/blas:$lib/lapack" "openblas-serial:$lib/openblas-serial")
fi
# The scene includes ../include/paper_physics.prm relative to the cwd.
cd "$root/parameters/paper"
scene="_bench_km_evolve_M2_$$.prm"
trap 'rm -rf "$work" "$root/parameters/paper/$scene"' EXIT
printf '%s\n' "| BLAS | Align steps, controller | steps | factorisations | factorisation s | stage solves s | mass solves s | integration s | run s | run / first row |"
printf '%s\n' "|---|---|---|---|---|---|---|---|---|---|"
first=""
for variant in "${blas_variants[@]}"; do
  name="${variant%%:*}"
  path="${variant#*:}"
  for variant_steps in false:pid true:pid true:i; do
    align="${variant_steps%%:*}"
    controller="${variant_steps#*:}"
    for ((r = 0; r < repeats; ++r)); do
      sed "s#set Directory = .*#set Directory = $work/out#" fig1_M2_kramers_moyal_evolve.prm >"$scene"
      printf 'subsection Accuracy\n  set Error estimate = off\nend\nsubsection Output\n  set Plot = false\n  set Progress = false\nend\nsubsection Time stepping\n  set Align steps = %s\n  set Step controller = %s\nend\n' "$align" "$controller" >>"$scene"
      LD_LIBRARY_PATH="$path" "$granbath" "$scene" >/dev/null 2>&1
      row="$(/usr/bin/python3 - "$work/out/summary.json" "$name" "$align, $controller" "$first" <<'EOF'
import json, sys
d = json.load(open(sys.argv[1]))
t = d["time_integration"]
first = float(sys.argv[4]) if sys.argv[4] else d["wall_time_s"]
print("| %s | %s | %d | %d | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f" % (
    sys.argv[2], sys.argv[3], t["steps"], t["factorizations"],
    t["factorization_time_s"], t["linear_solve_time_s"], t["mass_solve_time_s"],
    t["wall_time_s"], d["wall_time_s"], d["wall_time_s"] / first, d["wall_time_s"]))
EOF
)"
      [ -n "$first" ] || first="${row##* }"
      printf '%s |\n' "${row% | *}"
    done
  done
done
