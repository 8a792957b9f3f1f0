# Sourced by the benchmarks that are a sweep table plus an analysis
# (speed_accuracy/run.sh, sink_step/run.sh): one way to take their
# arguments, run the sweep with the session's provenance and analyse it.
#
#   sweep_benchmark SCRIPT DEFAULT_JOBS BED_CACHE ANALYSIS OUTDIR [-j JOBS] [TABLE]
#
# SCRIPT: the calling run.sh (its header comment is the usage text);
# BED_CACHE: "own" (OUTDIR/beds, so that every bed is built and timed in
# the session) or "env" (ROCKSHED_BED_CACHE when set, else OUTDIR/beds);
# ANALYSIS: the `scripts/rockshed-post` subcommand run on OUTDIR after the
# sweep. TABLE defaults to cases.txt beside SCRIPT. Exits with the sweep's
# status (a failed case is a row of the analysis, not a stop).
sweep_benchmark() {
  local script=$1 jobs=$2 beds=$3 analysis=$4; shift 4
  local here repo outdir table started status=0
  here=$(cd "$(dirname "$script")" && pwd)
  repo=$(cd "$here/../../.." && pwd)
  [ $# -ge 1 ] || { sed -n '2,/^set -euo/p' "$script" | sed '$d' | sed 's/^# \{0,1\}//' >&2; exit 2; }
  outdir=$1; shift
  table="$here/cases.txt"
  while [ $# -gt 0 ]; do
    case "$1" in
      -j) jobs=$2; shift 2 ;;
      *) table=$1; shift ;;
    esac
  done
  mkdir -p "$outdir"
  outdir=$(cd "$outdir" && pwd)
  if [ "$beds" = own ] || [ -z "${ROCKSHED_BED_CACHE:-}" ]; then export ROCKSHED_BED_CACHE="$outdir/beds"; fi
  # written into OUTDIR once the sweep has made it a sweep folder (sweep.sh
  # refuses a folder that holds anything else)
  started="started $(date -u +%Y-%m-%dT%H:%M:%SZ), $(nproc) cores, jobs $jobs
git $(git -C "$repo" rev-parse HEAD 2>/dev/null || echo none) dirty=$(git -C "$repo" status --porcelain --untracked-files=no | grep -q . && echo yes || echo no)
$(uptime)"
  "$repo/scripts/sweep.sh" "$table" "$outdir" -j "$jobs" || status=$?
  { echo "$started"; echo "sweep finished $(date -u +%Y-%m-%dT%H:%M:%SZ) status $status"; } >> "$outdir/benchmark.log"
  "$repo/scripts/rockshed-post" "$analysis" "$outdir"
  exit "$status"
}
