#!/usr/bin/env bash
# Benchmark (not a test): the cost of fix damping/local on a settled bed of
# 5832 spheres. The same deck runs with the fix at coefficients of 1e-12 (same
# dynamics) and without it, so only the overhead differs. Two figures:
#   1. instructions executed in the time loop (callgrind, deterministic);
#   2. loop-time ratio over interleaved repeated runs (noisy machine).
# Usage: tests/benchmarks/damping_overhead/run.sh [BUILD_DIR] [WORK_DIR]
# Defaults: <repo>/build and /tmp/damping_overhead (the settled bed is kept
# there and reused). Needs valgrind.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(cd "$here/../../.." && pwd)
build=$(cd "${1:-$repo/build}" && pwd)
work=${2:-/tmp/damping_overhead}
exe="$build/liggghts-pfc"
steps_cg=${STEPS_CG:-1000}
steps_time=2000
repeats=${PAIRS:-7}
mkdir -p "$work"
cd "$work"

run() {  # run DAMPING NSTEPS [wrapper...]
  local damping=$1 nsteps=$2; shift 2
  "$@" "$exe" -in "$here/step.lmp" -var decks "$here" -var bed "$work/bed.restart" \
    -var damping "$damping" -var nsteps "$nsteps" -log none
}

if [ ! -f bed.restart ]; then
  echo "== settling the bed (40000 steps, about 30 s)"
  "$exe" -in "$here/bed.lmp" -var decks "$here" -var bed "$work/bed.restart" -log bed.log > /dev/null
fi

echo "== callgrind, $steps_cg steps each"
declare -A instr
for d in 0 1; do
  run $d $steps_cg valgrind --tool=callgrind --toggle-collect='LAMMPS_NS::Verlet::run*' \
    --callgrind-out-file="cg.$d.out" > "cg.$d.log" 2>&1
  instr[$d]=$(sed -n 's/.*Collected : \([0-9]*\).*/\1/p' "cg.$d.log")
done

echo "== loop time, $steps_time steps, $repeats interleaved pairs"
ratios=()
for r in $(seq "$repeats"); do
  t0=$(run 0 $steps_time | sed -n 's/^Loop time of \([0-9.e+-]*\) .*/\1/p')
  t1=$(run 1 $steps_time | sed -n 's/^Loop time of \([0-9.e+-]*\) .*/\1/p')
  ratios+=("$(awk -v a="$t1" -v b="$t0" 'BEGIN{printf "%.4f", a/b}')")
  echo "   pair $r: without $t0 s, with $t1 s"
done
median=$(printf '%s\n' "${ratios[@]}" | sort -g | awk '{a[NR]=$1} END{print a[int((NR+1)/2)]}')

atoms=$(grep -m1 -o '[0-9]* atoms' "$work/cg.0.log" | head -1 || true)
commit=$(git -C "$repo" rev-parse --short HEAD 2>/dev/null || echo unknown)
echo
echo "commit $commit, $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')"
echo "instructions in Verlet::run, without the fix: ${instr[0]}"
echo "instructions in Verlet::run, with the fix:    ${instr[1]}"
awk -v a="${instr[1]}" -v b="${instr[0]}" 'BEGIN{printf "instruction overhead: %+.2f %%\n", 100*(a/b-1)}'
echo "loop-time ratios (with/without): ${ratios[*]}"
awk -v m="$median" 'BEGIN{printf "median loop-time overhead: %+.1f %%\n", 100*(m-1)}'
