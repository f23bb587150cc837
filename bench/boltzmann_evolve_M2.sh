#!/usr/bin/env bash
# Evolution benchmark of issue 9 (docs/benchmarks.md, "Boltzmann evolution at
# M = 2"): parameters/paper/fig1_M2_boltzmann.prm with Task = evolve from its
# default hot start (T = 2), 10 relaxation times, an output every 0.5, the
# error estimate off. Run back to back: the static 0.5-cell mesh (the first
# row, the baseline), and the mesh that follows the distribution (Mesh/Adapt
# in time = true) at 0.3 and 0.5 cells per thermal speed; with --static-default
# also the static default mesh (about 140 s). One table: wall time and peak
# memory (/usr/bin/time), the ratio of each row's wall time to the first
# row's (the machine's speed drifts between runs of the script, not much
# within one), the stages, the worst min P / max P over the output times
# after t = 0 (the issue's bound: >= -1e-10), and T_tr and a2 at t = 10.
#
# Usage: bash bench/boltzmann_evolve_M2.sh [GRANBATH] [--static-default]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
granbath="$(realpath "${1:-$root/build/bin/granbath}")"
variants=("static:0.5" "staged:0.3" "staged:0.5")
[ "${2:-}" = "--static-default" ] && variants+=("static:1")
work="$(mktemp -d)"
# The scene includes ../include/paper_physics.prm relative to the cwd.
cd "$root/parameters/paper"
scene="_bench_boltzmann_evolve_M2_$$.prm"
trap 'rm -rf "$work" "$root/parameters/paper/$scene"' EXIT
printf '%s\n' "| mesh | cells/thermal speed | stages | largest dofs | run s | run / first row | peak memory GB | min P / max P (t > 0) | T_tr(10) | a2(10) |"
printf '%s\n' "|---|---|---|---|---|---|---|---|---|---|"
first=""
for variant in "${variants[@]}"; do
  kind="${variant%%:*}"
  cells="${variant#*:}"
  adapt=false
  [ "$kind" = staged ] && adapt=true
  sed -e "s#set Directory = .*#set Directory = $work/out#" \
      -e "s#^set Task = .*#set Task = evolve#" fig1_M2_boltzmann.prm |
    sed '/^subsection Expectations/,/^end/d' >"$scene"
  printf 'subsection Mesh\n  set Cells per thermal speed = %s\n  set Adapt in time = %s\nend\n' "$cells" "$adapt" >>"$scene"
  printf 'subsection Time stepping\n  set End time = 10\n  set Output interval = 0.5\nend\n' >>"$scene"
  printf 'subsection Accuracy\n  set Error estimate = off\nend\nsubsection Output\n  set Plot = false\n  set Progress = false\nend\n' >>"$scene"
  rm -rf "$work/out"
  /usr/bin/time -f "%e %M" -o "$work/time" "$granbath" "$scene" >/dev/null 2>&1
  row="$(/usr/bin/python3 - "$work/out" "$work/time" "$kind" "$cells" "$first" <<'EOF'
import csv, json, sys
out, timing, kind, cells, first = sys.argv[1:6]
d = json.load(open(out + "/summary.json"))
wall, rss_kb = open(timing).read().split()[-2:]
wall = float(wall)
rows = list(csv.DictReader(open(out + "/timeseries.csv")))
worst = min(float(r["min_P"]) / float(r["max_P"]) for r in rows if float(r["t"]) > 0)
stages = d.get("mesh_stages")
count = stages["count"] if stages else 1
dofs = max(s["n_dofs"] for s in stages["stages"]) if stages else d["n_dofs"]
base = float(first) if first else wall
print("| %s | %s | %d | %d | %.1f | %.2f | %.2f | %.2g | %.10f | %.10f | %.3f" % (
    kind, cells, count, dofs, wall, wall / base, float(rss_kb) / 1024 ** 2, worst,
    d["T_tr"], d["a2"], wall))
EOF
)"
  [ -n "$first" ] || first="${row##* }"
  printf '%s |\n' "${row% | *}"
done
