#!/usr/bin/env bash
# Runs a parametric sweep: one scripts/run_case.sh case per row of a table.
#
# Usage: scripts/sweep.sh TABLE OUTDIR [-j JOBS] [--np RANKS]
#
#   TABLE   sweep table (docs/sweeps.md): a header naming run_case.sh
#           parameters, one case per row; inputs/sweeps/ holds the shipped ones
#   OUTDIR  one folder per case, OUTDIR/<case>/, plus summary.csv, the
#           influence plots and Table 2 of the whole sweep
#   -j      cases run at once (default 1)
#   --np    MPI ranks of each case (default 1)
#
# Every row is checked before anything runs. Cases whose folder holds DONE are
# skipped, so an interrupted sweep resumes where it stopped; a folder without
# DONE is removed and its case run again. A failed case is recorded (FAILED in
# its folder, with the reason) and the others go on; the exit status is 1 when
# any case failed. Cases on the same soil share one settled bed, which
# run_case.sh builds once even when several cases ask for it at the same time.
set -euo pipefail
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
run_case="${ROCKSHED_RUN_CASE:-$repo/scripts/run_case.sh}"
post="$repo/scripts/rockshed-post"

usage() {
  sed -n '4,11p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//' >&2
  exit 2
}
die() { echo "sweep.sh: $*" >&2; exit 2; }

table="" outdir="" jobs=1 np=1 check_only=0
while [ $# -gt 0 ]; do
  case "$1" in
    -j) [ $# -ge 2 ] || die "-j needs a number of jobs"; jobs=$2; shift 2 ;;
    -j*) jobs=${1#-j}; shift ;;
    --np) [ $# -ge 2 ] || die "--np needs a number of MPI ranks"; np=$2; shift 2 ;;
    --np=*) np=${1#--np=}; shift ;;
    # only the checks of step 1, for scripts/cluster/submit.sh (exit 0: accepted)
    --check) check_only=1; shift ;;
    -h|--help) usage ;;
    -*) die "unknown option '$1' (options: -j JOBS, --np RANKS)" ;;
    *) if [ -z "$table" ]; then table=$1; elif [ -z "$outdir" ]; then outdir=$1;
       else die "unexpected argument '$1' (usage: sweep.sh TABLE OUTDIR [-j JOBS] [--np RANKS])"; fi
       shift ;;
  esac
done
[ -n "$table" ] && [ -n "$outdir" ] || usage
[[ "$jobs" =~ ^[1-9][0-9]*$ ]] || die "-j: '$jobs' is not a whole number >= 1"
[[ "$np" =~ ^[1-9][0-9]*$ ]] || die "--np: '$np' is not a whole number >= 1"
[ -f "$table" ] || die "no sweep table '$table'"
table=$(cd "$(dirname "$table")" && pwd)/$(basename "$table")

# 1. The whole table is read and every case checked before anything runs.
listing=$("$post" sweep-cases "$table") || exit 2
names=() ; args=()
while IFS=$'\t' read -r name rest; do
  names+=("$name"); args+=("$rest")
done <<< "$listing"
bad=0
for i in "${!names[@]}"; do
  # shellcheck disable=SC2086  # the arguments are NAME=VALUE words
  if ! msg=$("$run_case" --check ${args[$i]} np="$np" 2>&1); then
    echo "sweep.sh: $table: case '${names[$i]}': $msg" >&2
    bad=1
  fi
done
[ "$bad" -eq 0 ] || die "the table was refused; nothing was run"
[ "$check_only" -eq 0 ] || exit 0

mkdir -p "$outdir"
outdir=$(cd "$outdir" && pwd)
log="$outdir/sweep.log"
start=$(date +%s)
{
  echo "# sweep started $(date -u +%Y-%m-%dT%H:%M:%SZ)"
  echo "# command: $0 $table $outdir -j $jobs --np $np"
  echo "# commit: $(git -C "$repo" rev-parse HEAD 2>/dev/null || echo unknown)"
} >> "$log"
cp "$table" "$outdir/table.txt"

# 2. JOBS cases at a time. A Ctrl-C or a kill stops the running cases too
# (with everything they started); their folders have no DONE, so the next call
# runs them again.
kill_tree() {
  local child
  for child in $(pgrep -P "$1" 2>/dev/null); do kill_tree "$child"; done
  kill -TERM "$1" 2>/dev/null || true
}
pids=()
stop() {
  trap - INT TERM
  echo "sweep.sh: interrupted; run the same command again to resume" >&2
  for pid in "${pids[@]}"; do kill_tree "$pid"; done
  wait 2>/dev/null || true
  exit 130
}
trap stop INT TERM
for i in "${!names[@]}"; do
  while [ "$(jobs -rp | wc -l)" -ge "$jobs" ]; do wait -n || true; done
  "$repo/scripts/sweep_case.sh" "$table" "$outdir" "$((i + 1))" "$np" &
  pids+=($!)
done
wait || true
trap - INT TERM

# 3. Sweep-level tables and figures, then the verdict.
failed=()
for name in "${names[@]}"; do
  [ -f "$outdir/$name/DONE" ] || failed+=("$name")
done
post_rc=0
"$post" sweep "$outdir" >> "$log" 2>&1 || post_rc=$?
echo "# sweep ended after $(( $(date +%s) - start )) s" >> "$log"

echo
echo "sweep: ${#names[@]} cases, $(( ${#names[@]} - ${#failed[@]} )) done, ${#failed[@]} failed"
for name in "${failed[@]}"; do
  echo "  failed: $name: $(head -n 1 "$outdir/$name/FAILED" 2>/dev/null || echo 'no reason recorded')"
done
if [ "$post_rc" -ne 0 ]; then
  echo "sweep: the sweep tables could not be written (see $log)"
else
  echo "sweep: tables and figures in $outdir (summary.csv, table2.md, figures/)"
fi
[ "${#failed[@]}" -eq 0 ] && [ "$post_rc" -eq 0 ]
