#!/usr/bin/env bash
# Runs a parametric sweep: one scripts/run_case.sh case per row of a table
# (scripts/sweep.sh --help for the usage; docs/sweeps.md for the rules).
set -uo pipefail
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
run_case="${ROCKSHED_RUN_CASE:-$repo/scripts/run_case.sh}"
post="$repo/scripts/rockshed-post"

usage() {
  cat <<'EOF'
usage: scripts/sweep.sh TABLE OUTDIR [-j JOBS] [--np RANKS] [--quiet]
       scripts/sweep.sh --help

Runs one scripts/run_case.sh case per row of the sweep table TABLE
(docs/sweeps.md: a header naming run_case.sh parameters, one case per row;
inputs/sweeps/ holds the shipped ones) into OUTDIR/<case>/, then writes
OUTDIR/summary.csv, Table 2 (table2.md, table2.csv) and the influence plots.

  -j JOBS      cases run at once (default 1)
  --np RANKS   MPI ranks of each case (default 1)
  --quiet      no progress lines (the final verdict is still printed);
               sets ROCKSHED_QUIET=1 for the cases
  --check      only check the table (every row, as below), run nothing
  --help       this text

Every row is checked before anything runs. Cases whose folder holds DONE
and that ran with their row's parameters are skipped, so an interrupted
sweep resumes where it stopped; a case whose row was edited since it ran is
said and run again; an unfinished case is run again. A failed case is
recorded (FAILED in its folder) and the others go on. One sweep at a time
in OUTDIR: a second one is refused. A sweep never deletes a folder that is
not one of its case folders, and refuses an OUTDIR that holds other files.

Examples:
  scripts/sweep.sh inputs/sweeps/validation.txt runs/validation -j 2
  scripts/sweep.sh my_heights.txt runs/heights --np 2 --quiet

Expected times: the sum of the cases' (README.md: about half a minute per
reference drop on one core, plus about 2 minutes for each new soil's bed)
divided by the jobs when the cores allow; the shipped sweeps' times are in
docs/sweeps.md. While it runs it prints cases finished out of the total,
failures so far and the estimated time left.
Exit status: 0 all done, 1 a case failed or the sweep was interrupted,
2 refused before anything ran.
EOF
}
die() { echo "sweep.sh: $*" >&2; exit 2; }
quiet="${ROCKSHED_QUIET:-0}"

table="" outdir="" jobs=1 np=1 check_only=0
while [ $# -gt 0 ]; do
  case "$1" in
    -j) [ $# -ge 2 ] || die "-j needs a number of jobs"; jobs=$2; shift 2 ;;
    -j*) jobs=${1#-j}; shift ;;
    --np) [ $# -ge 2 ] || die "--np needs a number of MPI ranks"; np=$2; shift 2 ;;
    --np=*) np=${1#--np=}; shift ;;
    -q|--quiet) quiet=1; shift ;;
    # only the checks of the table, for scripts/cluster/submit.sh (exit 0: accepted)
    --check) check_only=1; shift ;;
    -h|--help|help) usage; exit 0 ;;
    -*) die "unknown option '$1' (options: -j JOBS, --np RANKS, --quiet, --check, --help)" ;;
    *) if [ -z "$table" ]; then table=$1; elif [ -z "$outdir" ]; then outdir=$1;
       else die "unexpected argument '$1' (usage: sweep.sh TABLE OUTDIR [-j JOBS] [--np RANKS] [--quiet])"; fi
       shift ;;
  esac
done
[ -n "$table" ] && [ -n "$outdir" ] || { usage >&2; exit 2; }
[ "$quiet" = 1 ] && export ROCKSHED_QUIET=1
say() { [ "$quiet" = 1 ] || echo "$@"; }
[[ "$jobs" =~ ^[1-9][0-9]*$ ]] || die "-j: '$jobs' is not a whole number >= 1"
[[ "$np" =~ ^[1-9][0-9]*$ ]] || die "--np: '$np' is not a whole number >= 1"
[ -f "$table" ] || die "no sweep table '$table'"
table=$(cd "$(dirname "$table")" && pwd)/$(basename "$table")
case "$outdir" in
  *[[:space:]\'\"\#\$\*%\&\;\\]*) die "OUTDIR '$outdir' holds a blank or one of ' \" # \$ * % & ; \\, which LIGGGHTS cannot take in a file name" ;;
esac
if [ -e "$outdir" ] && [ ! -d "$outdir" ]; then die "OUTDIR '$outdir' exists and is not a folder"; fi

# 1. The whole table is read and every case checked before anything runs.
listing=$("$post" sweep-cases "$table") || exit 2
names=() ; args=()
while IFS=$'\t' read -r name rest; do
  names+=("$name"); args+=("$rest")
done <<< "$listing"
bad=0
for i in "${!names[@]}"; do
  # shellcheck disable=SC2086  # the arguments are NAME=VALUE words
  if ! msg=$("$run_case" --check ${args[$i]} np="$np" 2>&1 >/dev/null); then
    echo "sweep.sh: $table: case '${names[$i]}': $msg" >&2
    bad=1
  fi
done
[ "$bad" -eq 0 ] || die "the table was refused; nothing was run"
[ "$check_only" -eq 0 ] || exit 0

# An OUTDIR that holds anything but a sweep's files is not ours to fill.
if [ -d "$outdir" ] && [ -n "$(ls -A "$outdir")" ] && [ ! -e "$outdir/sweep.log" ] && [ ! -e "$outdir/table.txt" ]; then
  die "OUTDIR '$outdir' is not empty and is not a sweep folder (no sweep.log or table.txt); give a new or empty folder (nothing was touched)"
fi
if ! err=$(mkdir -p "$outdir" 2>&1); then die "cannot create OUTDIR '$outdir' (${err##*: })"; fi
outdir=$(cd "$outdir" && pwd)
[ -w "$outdir" ] || die "OUTDIR $outdir is not writable"
# One sweep at a time in OUTDIR: a second one (a "resume" while the first
# still runs) would remove the first one's running cases.
exec 9> "$outdir/.sweep.lock" || die "cannot write the lock $outdir/.sweep.lock"
flock -n 9 || die "another sweep is running in $outdir; wait for it to end (or stop it) before resuming"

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
kill_tree() {  # kill_tree PID SIGNAL
  local child
  for child in $(pgrep -P "$1" 2>/dev/null); do kill_tree "$child" "$2"; done
  kill "-$2" "$1" 2>/dev/null || true
}
pids=()
stop() {
  trap - INT TERM HUP
  echo "sweep.sh: interrupted; run the same command again to resume" >&2
  # each case first, so that it stops its LIGGGHTS and records "interrupted"
  # (docs/run-outputs.md, Guarantees); what is left after 20 s is killed
  local pid k
  for pid in "${pids[@]}"; do kill -TERM "$pid" 2>/dev/null; done
  for k in $(seq 200); do
    jobs -rp | grep -q . || break
    sleep 0.1
  done
  for pid in "${pids[@]}"; do kill_tree "$pid" KILL; done
  wait 2>/dev/null || true
  echo "# sweep interrupted after $(( $(date +%s) - start )) s" >> "$log"
  exit 130
}
trap stop INT TERM HUP

total=${#names[@]}
skipped=0 finished=0 failures=0 running=0
t_run=$(date +%s)
human() {  # seconds -> "about 3 min"
  local s=$1
  if [ "$s" -lt 90 ]; then echo "about $s s"; elif [ "$s" -lt 5400 ]; then echo "about $(( (s + 30) / 60 )) min";
  else echo "about $(( s / 3600 )) h $(( (s % 3600 + 30) / 60 )) min"; fi
}
progress() {
  local done_now=$((skipped + finished)) left=$((total - skipped - finished)) eta="" elapsed
  elapsed=$(( $(date +%s) - t_run ))
  if [ "$left" -eq 0 ]; then eta="none left"
  elif [ "$finished" -gt 0 ]; then eta="$(human $(( elapsed * left / finished ))) left"
  else eta="time left not known yet"; fi
  say "sweep: $done_now of $total cases finished ($skipped done before), $failures failed, $eta"
}
reap() {  # wait for one case to end; count it
  local rc=0
  wait -n || rc=$?
  [ "$rc" -eq 127 ] && return 0   # nothing was running
  running=$((running - 1))
  finished=$((finished + 1))
  [ "$rc" -eq 0 ] || failures=$((failures + 1))
  progress
}
# cases already done with their row's parameters are skipped here, so that
# they do not count in the rate of the time left
statuses=$("$post" sweep-cases "$table" --status "$outdir" --extra "np=$np") || exit 2
mapfile -t status_lines <<< "$statuses"
for i in "${!names[@]}"; do
  if [ "$(printf '%s' "${status_lines[$i]}" | cut -f2)" = done ]; then
    echo "skip   ${names[$i]} (done before)" | tee -a "$log"
    skipped=$((skipped + 1))
    continue
  fi
  while [ "$running" -ge "$jobs" ]; do reap; done
  "$repo/scripts/sweep_case.sh" "$table" "$outdir" "$((i + 1))" "$np" &
  pids+=($!)
  running=$((running + 1))
done
[ "$skipped" -gt 0 ] && progress
while [ "$running" -gt 0 ]; do reap; done
trap - INT TERM HUP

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
  echo "sweep: the sweep tables could not be written (see $log)" >&2
else
  echo "sweep: tables and figures in $outdir (summary.csv, table2.md, figures/)"
fi
[ "${#failed[@]}" -eq 0 ] && [ "$post_rc" -eq 0 ]
