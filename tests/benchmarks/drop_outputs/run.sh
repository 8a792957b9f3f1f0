#!/usr/bin/env bash
# Benchmark (not a test): what the drop's outputs cost, and what fix
# neigh/single saves, on the reference case (h = 10 m, t_max = 0.5 s, one
# core). The same case runs with the default outputs, with minimal ones
# (out_dt=2e-3: one row every 46 steps instead of every 2) and with the
# default outputs but LIGGGHTS' own neighbour bins (neigh_single=0), so only
# one thing differs from the first. Two figures:
#   1. wall time of the drop (metadata.json wall_time_drop_s), interleaved
#      triples (default, minimal, neigh_single=0), and the ratios;
#   2. instructions executed by a short drop (callgrind, t_max = CG_TMAX):
#      the whole LIGGGHTS process (outputs and checks between runs
#      included), its time loop (Verlet::run) and the neighbour-list
#      builds in it; deterministic where the machine is shared.
# Usage: tests/benchmarks/drop_outputs/run.sh [WORK_DIR] [TRIPLES]
# Defaults: /tmp/drop_outputs (the settled bed is cached there) and 3 triples.
# LIGGGHTS_PFC as for run_case.sh. Needs valgrind for figure 2 (skipped
# without it).
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(cd "$here/../../.." && pwd)
work=${1:-/tmp/drop_outputs}
triples=${2:-3}
cg_tmax=${CG_TMAX:-0.02}   # at least 10 rows of the minimal outputs (out_dt = 2e-3 s) within it
lmp=${LIGGGHTS_PFC:-$repo/build/liggghts-pfc}
mkdir -p "$work"
export ROCKSHED_BED_CACHE="$work/beds" ROCKSHED_QUIET=1 LIGGGHTS_PFC="$lmp"
minimal="out_dt=2e-3"
stock="neigh_single=0"

# LIGGGHTS under /usr/bin/time: the CPU time of the drop, which other jobs
# on a shared machine disturb less than its wall time
timed="$work/timed_lmp.sh"
cat > "$timed" <<WRAP
#!/bin/sh
case " \$* " in *" -h "*) exec "\$INNER_LMP" "\$@";; esac
exec /usr/bin/time -o "\$TIME_OUT" -f "%e %U" "\$INNER_LMP" "\$@"
WRAP
chmod +x "$timed"

case_wall() {  # case_wall OUTDIR ARGS...: runs the case, prints the drop's wall and CPU (user) time
  local out=$1; shift
  rm -rf "$out"
  TIME_OUT="$out.time" INNER_LMP="${INNER_LMP:-$lmp}" LIGGGHTS_PFC="$timed" \
    "$repo/scripts/run_case.sh" "$out" h=10 render=0 "$@" > "$out.log" 2>&1 || { cat "$out.log" >&2; exit 1; }
  echo "$(/usr/bin/python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['wall_time_drop_s'])" "$out/metadata.json") $(cut -d' ' -f2 "$out.time")"
}

echo "== the reference bed (built once into $work/beds, about two minutes)"
case_wall "$work/bed_only" t_max=0.001 vtk=0 > /dev/null

echo "== wall time of the reference drop, $triples interleaved triples (default, $minimal, $stock)"
ratios=(); cratios=(); nratios=(); cpus=(); walls=()
for r in $(seq "$triples"); do
  read -r td cd < <(case_wall "$work/default_$r" t_max=0.5)
  read -r tm cm < <(case_wall "$work/minimal_$r" t_max=0.5 "$minimal")
  read -r tn cn < <(case_wall "$work/stock_$r" t_max=0.5 "$stock")
  ratios+=("$(awk -v a="$td" -v b="$tm" 'BEGIN{printf "%.3f", a/b}')")
  cratios+=("$(awk -v a="$cd" -v b="$cm" 'BEGIN{printf "%.3f", a/b}')")
  nratios+=("$(awk -v a="$td" -v b="$tn" 'BEGIN{printf "%.3f", a/b}')")
  cpus+=("$cd"); walls+=("$td")
  echo "   triple $r: default $td s wall ($cd s CPU), minimal $tm s wall ($cm s CPU), $stock $tn s wall ($cn s CPU)"
done
med() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END{print a[int((NR+1)/2)]}'; }
steps=$(/usr/bin/python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['end']['step'])" "$work/default_1/metadata.json")

if command -v valgrind > /dev/null; then
  echo "== callgrind: instructions of the drop and of its Verlet::run, t_max = $cg_tmax s"
  wrap="$work/callgrind_lmp.sh"
  cat > "$wrap" <<WRAP
#!/bin/sh
case " \$* " in *" -h "*) exec "$lmp" "\$@";; esac
exec valgrind --tool=callgrind --callgrind-out-file="\$CG_OUT" "$lmp" "\$@"
WRAP
  chmod +x "$wrap"
  declare -A whole instr neigh
  for kind in default minimal stock; do
    extra=(); [ "$kind" = minimal ] && extra=("$minimal"); [ "$kind" = stock ] && extra=("$stock")
    CG_OUT="$work/cg.$kind.out" INNER_LMP="$wrap" case_wall "$work/cg_$kind" t_max="$cg_tmax" "${extra[@]}" > /dev/null
    whole[$kind]=$(sed -n 's/^summary: *\([0-9]*\).*/\1/p' "$work/cg.$kind.out")
    # the time loop, and in it the neighbour-list builds of the granular
    # pair style (newton off)
    instr[$kind]=$(callgrind_annotate --inclusive=yes --threshold=100 "$work/cg.$kind.out" 2>/dev/null |
      awk '/LAMMPS_NS::Verlet::run\(int\)/ && !seen {gsub(",","",$1); print $1; seen=1}')
    neigh[$kind]=$(callgrind_annotate --inclusive=no --threshold=100 "$work/cg.$kind.out" 2>/dev/null |
      awk '/Neighbor::granular_bin_no_newton\(/ && !seen {gsub(",","",$1); print $1; seen=1}')
    echo "   $kind: ${whole[$kind]} in all, ${instr[$kind]:-?} in Verlet::run (neighbour-list builds ${neigh[$kind]:-?})"
  done
fi

commit=$(git -C "$repo" rev-parse --short HEAD 2>/dev/null || echo unknown)
echo
echo "commit $commit, $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), load $(cut -d' ' -f1-3 /proc/loadavg)"
echo "reference drop: $steps steps"
echo "wall-time ratios default / minimal: ${ratios[*]} (median $(med "${ratios[@]}"))"
echo "CPU-time ratios default / minimal:  ${cratios[*]} (median $(med "${cratios[@]}"))"
echo "wall-time ratios default / $stock: ${nratios[*]} (median $(med "${nratios[@]}"))"
echo "default outputs, drop wall times: ${walls[*]} s (median $(med "${walls[@]}") s)"
echo "default outputs, drop CPU times: ${cpus[*]} s (median $(med "${cpus[@]}") s)"
if [ -n "${instr[default]:-}" ]; then
  awk -v a="${whole[default]}" -v b="${whole[minimal]}" -v c="${whole[stock]}" 'BEGIN{
    printf "instruction ratio of the whole drop, default / minimal (t_max = '"$cg_tmax"' s): %.3f\n", a/b
    printf "instruction ratio of the whole drop, default / '"$stock"' (t_max = '"$cg_tmax"' s): %.3f\n", a/c }'
  awk -v a="${instr[default]}" -v b="${instr[minimal]}" -v c="${instr[stock]}" 'BEGIN{
    printf "instruction ratio of Verlet::run, default / minimal (t_max = '"$cg_tmax"' s): %.3f\n", a/b
    printf "instruction ratio of Verlet::run, default / '"$stock"' (t_max = '"$cg_tmax"' s): %.3f\n", a/c }'
  if [ -n "${neigh[default]:-}" ] && [ -n "${neigh[stock]:-}" ]; then
    awk -v a="${neigh[default]}" -v b="${neigh[stock]}" 'BEGIN{
      printf "neighbour-list builds default / '"$stock"': %.3f\n", a/b }'
  fi
fi
