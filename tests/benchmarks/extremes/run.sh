#!/usr/bin/env bash
# Stability at the extremes, full-size scene (issue 6; a benchmark, not a
# test: 30 minutes of two cores here, 20 of them the frictionless bed that
# gave up after settle_tmax; with alpha_settle_frictionless and
# settle_v_frictionless it settles in about 5 to 6 minutes, docs/scene.md
# "Friction 0").
#
#   tests/benchmarks/extremes/run.sh OUTDIR [-j JOBS]
#
# Runs cases.txt with scripts/sweep.sh into OUTDIR (bed cache $ROCKSHED_BED_CACHE, default OUTDIR/beds),
# then `rockshed-post stability OUTDIR` writes OUTDIR/stability.md and .csv:
# per case its outcome (ran with the budget closing, refused, stopped with
# which diagnosis), energy balance error and wall time. A refused or stopped
# case is an expected outcome here, so the sweep's failure status is not
# this script's: it fails only when the table cannot be written.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(cd "$here/../../.." && pwd)
[ $# -ge 1 ] || { sed -n '2,14p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//' >&2; exit 2; }
outdir=$1; shift
jobs=2
[ "${1:-}" = "-j" ] && jobs=$2
mkdir -p "$outdir"
outdir=$(cd "$outdir" && pwd)
export ROCKSHED_BED_CACHE="${ROCKSHED_BED_CACHE:-$outdir/beds}"
"$repo/scripts/sweep.sh" "$here/cases.txt" "$outdir" -j "$jobs" || true
"$repo/scripts/rockshed-post" stability "$outdir"
