#!/usr/bin/env bash
# The whole of the seed's study in one command: every shipped sweep of
# inputs/sweeps/ (validation, stiffness, friction, damping, repeatability),
# each into OUTDIR/<sweep>/, then a report of each.
#
# Usage: scripts/run_study.sh OUTDIR [-j JOBS] [--np RANKS] [SWEEP ...]
#   SWEEP  names of inputs/sweeps/*.txt to run (default: all of them)
# Resumable like sweep.sh: run it again after an interruption. Exit status 1
# when any case of any sweep failed.
set -euo pipefail
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
[ $# -ge 1 ] || { sed -n '2,9p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//' >&2; exit 2; }
outdir=$1; shift
options=() sweeps=()
while [ $# -gt 0 ]; do
  case "$1" in
    -j|--np) [ $# -ge 2 ] || { echo "run_study.sh: $1 needs a value" >&2; exit 2; }
             options+=("$1" "$2"); shift 2 ;;
    -*) echo "run_study.sh: unknown option '$1' (options: -j JOBS, --np RANKS)" >&2; exit 2 ;;
    *) sweeps+=("$1"); shift ;;
  esac
done
if [ ${#sweeps[@]} -eq 0 ]; then
  for f in "$repo"/inputs/sweeps/*.txt; do sweeps+=("$(basename "$f" .txt)"); done
fi
for s in "${sweeps[@]}"; do
  [ -f "$repo/inputs/sweeps/$s.txt" ] || { echo "run_study.sh: no sweep '$s' in inputs/sweeps/" >&2; exit 2; }
done

status=0
for s in "${sweeps[@]}"; do
  echo "== sweep $s"
  "$repo/scripts/sweep.sh" "$repo/inputs/sweeps/$s.txt" "$outdir/$s" "${options[@]}" || status=1
  "$repo/scripts/rockshed-post" report "$outdir/$s" || status=1
done
exit $status
