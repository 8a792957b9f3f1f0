#!/usr/bin/env bash
# The whole of the seed's study in one command (scripts/run_study.sh --help).
set -uo pipefail
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)

usage() {
  cat <<'EOF2'
usage: scripts/run_study.sh OUTDIR [-j JOBS] [--np RANKS] [--quiet] [SWEEP ...]
       scripts/run_study.sh --help

Runs every shipped sweep of inputs/sweeps/ (validation, stiffness,
friction, friction_rebuilt, damping, repeatability, rolling), each with
scripts/sweep.sh into
OUTDIR/<sweep>/, then writes a report of each (scripts/rockshed-post report).

  SWEEP        names of inputs/sweeps/*.txt to run (default: all of them)
  -j JOBS      cases run at once (default 1)
  --np RANKS   MPI ranks of each case (default 1)
  --quiet      no progress lines from the sweeps
  --help       this text

Examples:
  scripts/run_study.sh runs/study -j 2                 # the whole study
  scripts/run_study.sh runs/study -j 2 validation      # one sweep of it

Expected time: about 21 minutes with -j 2 on 2 cores (docs/sweeps.md, "The
shipped sweeps"), mostly building the beds of new soils. Resumable like
sweep.sh: run the same command again after an interruption.
Exit status: 0 all done, 1 a case of a sweep failed, 2 refused.
EOF2
}
die() { echo "run_study.sh: $*" >&2; exit 2; }
outdir="" options=() sweeps=()
while [ $# -gt 0 ]; do
  case "$1" in
    -h|--help|help) usage; exit 0 ;;
    -j|--np) [ $# -ge 2 ] || die "$1 needs a value"
             options+=("$1" "$2"); shift 2 ;;
    -q|--quiet) options+=(--quiet); shift ;;
    -*) die "unknown option '$1' (options: -j JOBS, --np RANKS, --quiet, --help)" ;;
    *) if [ -z "$outdir" ]; then outdir=$1; else sweeps+=("$1"); fi; shift ;;
  esac
done
[ -n "$outdir" ] || { usage >&2; exit 2; }
if [ ${#sweeps[@]} -eq 0 ]; then
  for f in "$repo"/inputs/sweeps/*.txt; do sweeps+=("$(basename "$f" .txt)"); done
fi
for s in "${sweeps[@]}"; do
  [ -f "$repo/inputs/sweeps/$s.txt" ] || die "no sweep '$s' in inputs/sweeps/ (there are: $(cd "$repo/inputs/sweeps" && ls ./*.txt | sed 's|^\./||; s|\.txt$||' | tr '\n' ' '))"
done

status=0
for s in "${sweeps[@]}"; do
  echo "== sweep $s"
  rc=0
  "$repo/scripts/sweep.sh" "$repo/inputs/sweeps/$s.txt" "$outdir/$s" "${options[@]}" || rc=$?
  [ "$rc" -eq 2 ] && exit 2          # refused: nothing of it ran
  [ "$rc" -eq 130 ] && exit 130      # interrupted: stop the study too
  [ "$rc" -eq 0 ] || status=1
  "$repo/scripts/rockshed-post" report "$outdir/$s" || status=1
done
exit $status
