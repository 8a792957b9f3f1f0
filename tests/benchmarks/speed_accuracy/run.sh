#!/usr/bin/env bash
# Speed against accuracy benchmark (issue 6; a benchmark, not a test: it
# took 10 minutes of two cores here, docs/speed-accuracy.md).
#
#   tests/benchmarks/speed_accuracy/run.sh OUTDIR [-j JOBS] [TABLE]
#
# Runs the cases of TABLE (default: cases.txt next to this script) with
# scripts/sweep.sh into OUTDIR, with a bed cache of its own (OUTDIR/beds), so
# that every bed is built, and timed, in this one session. Then
# `rockshed-post speed-accuracy OUTDIR` writes OUTDIR/speed_accuracy.csv,
# .md and .png: wall time as a ratio to the reference cases of the same
# session, and the error of peak slab load, peak block force and maximum
# penetration against the converged cases (dt 0.02 x critical), with the
# spread over the packings. docs/speed-accuracy.md explains the numbers.
#
# JOBS (default 2) cases run at once. Run it on an otherwise idle machine:
# the wall-time ratios are only as good as the machine is quiet.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(cd "$here/../../.." && pwd)
[ $# -ge 1 ] || { sed -n '2,17p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//' >&2; exit 2; }
outdir=$1; shift
jobs=2 table="$here/cases.txt"
while [ $# -gt 0 ]; do
  case "$1" in
    -j) jobs=$2; shift 2 ;;
    *) table=$1; shift ;;
  esac
done
mkdir -p "$outdir"
outdir=$(cd "$outdir" && pwd)
export ROCKSHED_BED_CACHE="$outdir/beds"
# written into OUTDIR once the sweep has made it a sweep folder (sweep.sh
# refuses a folder that holds anything else)
started="started $(date -u +%Y-%m-%dT%H:%M:%SZ), $(nproc) cores, jobs $jobs
git $(git -C "$repo" rev-parse HEAD 2>/dev/null || echo none) dirty=$(git -C "$repo" status --porcelain --untracked-files=no | grep -q . && echo yes || echo no)
$(uptime)"
status=0
"$repo/scripts/sweep.sh" "$table" "$outdir" -j "$jobs" || status=$?
{ echo "$started"; echo "sweep finished $(date -u +%Y-%m-%dT%H:%M:%SZ) status $status"; } >> "$outdir/benchmark.log"
"$repo/scripts/rockshed-post" speed-accuracy "$outdir"
exit "$status"
