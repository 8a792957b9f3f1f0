#!/usr/bin/env bash
# Run one drop case end to end (scripts/run_case.sh --help for the usage).
#
# 1. checks every NAME=VALUE against inputs/defaults.lmp (names, numbers,
#    ranges, what only makes sense together) before anything runs;
# 2. builds the settled soil bed (inputs/bed.lmp) or reuses it from the cache
#    (ROCKSHED_BED_CACHE, default <repo>/cache/beds), keyed by everything that
#    defines the soil; a lock makes parallel cases wait for one build, and a
#    cached bed is checked (bed.json, size and checksum of bed.restart)
#    before it is reused;
# 3. runs the drop (inputs/drop.lmp) into OUTDIR/raw;
# 4. writes OUTDIR/metadata.json, runs scripts/rockshed-post if present,
#    and writes OUTDIR/DONE last. On failure or interruption: OUTDIR/FAILED
#    with the reason and a non-zero exit status.
# Contract of OUTDIR: docs/run-outputs.md; what is never deleted and what an
# interrupt leaves: docs/run-outputs.md, "Guarantees". Works from any directory.
set -uo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
# shellcheck source=lib/launch.sh
. "$here/lib/launch.sh"
helper="$here/lib/rockshed_case.py"
t_start=$(date +%s%N)
seconds_since() { awk -v a="$1" -v b="$(date +%s%N)" 'BEGIN { printf "%.3f", (b - a) / 1e9 }'; }

usage() {
  cat <<'EOF'
usage: scripts/run_case.sh [--quiet] OUTDIR [NAME=VALUE ...]
       scripts/run_case.sh --check [NAME=VALUE ...]
       scripts/run_case.sh --help

Runs one drop case into the folder OUTDIR: the settled soil bed (built once
per soil and cached), the block's drop, the post-processing. NAME=VALUE
overrides a default of inputs/defaults.lmp (every name, its range and unit
are listed there); np=N runs on N MPI ranks; preset=NAME applies a line of
inputs/presets.txt (reference, fast, small, converged).

  --check   check the arguments and print what would run (the parameters
            changed, the ranks, whether the bed is cached or will be built);
            nothing is run or written; exit 0 if accepted, 2 if not
  --quiet   no progress lines (errors and warnings still go to stderr, the
            result line still to stdout); sets ROCKSHED_QUIET=1 for LIGGGHTS
  --help    this text

Examples:
  scripts/run_case.sh runs/reference h=10        # the reference case
  scripts/run_case.sh runs/h4 h=4 preset=fast    # a cheaper case
  scripts/run_case.sh --check h=4 np=2           # what would run, nothing runs

Expected times (one core, README.md): the reference bed is built once per
soil in about 35 s; a drop of the reference block from 10 m runs to rest in
35 to 90 s (t_max=0.1 stops it after the impact, in a few seconds); the
ParaView pictures take 10-20 s (render=0 skips them); a cached bed is read
in seconds. preset=fast is several times cheaper (docs/speed-accuracy.md).

OUTDIR must be new, empty, or a case folder of run_case.sh that did not
finish (a folder with DONE is refused; anything else in it is refused, never
deleted). Progress and the result line go to stdout, errors and warnings
to stderr. Exit status: 0 done, 1 the case failed or was interrupted
(OUTDIR/FAILED says why), 2 refused before anything ran.
Environment: LIGGGHTS_PFC, ROCKSHED_BED_CACHE, ROCKSHED_PYTHON,
ROCKSHED_MPIRUN (e.g. "mpirun --hostfile hosts"), ROCKSHED_QUIET=1.
EOF
}
say() { [ "$quiet" = 1 ] || echo "run_case.sh: $*"; }   # progress: stdout
refuse() {                                              # refused: nothing ran
  echo "run_case.sh: $*" >&2
  echo "run_case.sh: usage: scripts/run_case.sh OUTDIR [NAME=VALUE ...] (--help for more)" >&2
  exit 2
}
# LIGGGHTS splits its file names at blanks and substitutes $, #, quotes and
# &; dump names take * (the step) and % (the rank): refuse them up front
# rather than fail inside LIGGGHTS with a message that names no file.
check_path() {  # check_path WHAT PATH
  case "$2" in
    *[[:space:]\'\"\#\$\*%\&\;\\]*)
      refuse "$1 '$2' holds a blank or one of ' \" # \$ * % & ; \\, which LIGGGHTS cannot take in a file name; choose another" ;;
  esac
}

# ---- 0. options (anywhere), then OUTDIR and NAME=VALUE words
quiet="${ROCKSHED_QUIET:-0}"
check=0
words=()
for arg in "$@"; do
  case "$arg" in
    -h|--help|help) usage; exit 0 ;;
    -q|--quiet) quiet=1 ;;
    --check) check=1 ;;
    -*) refuse "unknown option '$arg' (options: --check, --quiet, --help; an output folder may not start with '-')" ;;
    *) words+=("$arg") ;;
  esac
done
[ "$quiet" = 1 ] && export ROCKSHED_QUIET=1
cache="${ROCKSHED_BED_CACHE:-$repo/cache/beds}"
[ -d "$cache" ] && cache="$(cd "$cache" && pwd)"

if [ "$check" = 1 ]; then
  lig_version="$("$LMP" -log none -h 2>/dev/null | grep -m1 -o 'LIGGGHTS-PUBLIC [0-9.]*' || true)"
  "$PY" "$helper" validate --plan --cache "$cache" --liggghts-version "${lig_version:-unknown}" \
    -- "${words[@]}" || exit 2
  exit 0
fi
[ ${#words[@]} -ge 1 ] || refuse "no output folder given"
outdir="${words[0]}"
set -- "${words[@]:1}"
[ -n "$outdir" ] || refuse "the output folder is an empty word ('')"
if [[ "$outdir" =~ ^[A-Za-z_][A-Za-z0-9_]*= ]]; then
  refuse "the first argument must be the output folder, got '$outdir' (a NAME=VALUE; for a folder of that name write ./$outdir)"
fi
check_path "the output folder" "$outdir"
check_path "the repository path" "$repo"
check_path "the bed cache (ROCKSHED_BED_CACHE)" "$cache"

# ---- 1. arguments (nothing has run yet, nothing is written on refusal);
for tool in "$PY" "$LMP"; do
  if [ ! -x "$tool" ] && ! command -v "$tool" >/dev/null 2>&1; then
    echo "run_case.sh: '$tool' not found or not executable (LIGGGHTS_PFC / ROCKSHED_PYTHON; build with cmake -S . -B build && cmake --build build)" >&2
    exit 2
  fi
done
# refused first without asking LIGGGHTS its version (that takes a second)
"$PY" "$helper" validate --errors-only -- "$@" || exit 2
lig_version="$("$LMP" -log none -h 2>/dev/null | grep -m1 -o 'LIGGGHTS-PUBLIC [0-9.]*' || true)"
[ -n "$lig_version" ] || lig_version="unknown"
setup="$("$PY" "$helper" validate --liggghts-version "$lig_version" -- "$@")" || exit 2

np=1
bedkey=""
vars=()
while read -r kind a b; do
  case "$kind" in
    np) np="$a" ;;
    var) vars+=(-var "$a" "$b") ;;
    bedkey) bedkey="$a" ;;
  esac
done <<< "$setup"

# ---- the output folder: never delete what is not ours
# (sweep_row.txt: written by sweep_case.sh, the row the case runs with)
ours=(raw FAILED metadata.json summary.json figures post.log run_case.log render.err sweep_row.txt report.md report.html)
if [ -e "$outdir" ] && [ ! -d "$outdir" ]; then
  refuse "the output folder '$outdir' exists and is not a folder"
fi
if [ -e "$outdir/DONE" ]; then
  refuse "$outdir already holds a finished case (DONE); remove the folder to run it again"
fi
if [ -d "$outdir" ]; then
  foreign=()
  while IFS= read -r -d '' entry; do
    name="$(basename "$entry")"
    [[ " ${ours[*]} " == *" $name "* ]] || foreign+=("$name")
  done < <(find "$outdir" -mindepth 1 -maxdepth 1 -print0)
  # figures/ alone is not a trace of a case: a case writes raw/ first
  if [ -e "$outdir/figures" ] && [ ! -e "$outdir/raw" ] && [ ! -e "$outdir/FAILED" ] \
      && [ ! -e "$outdir/metadata.json" ]; then
    foreign+=(figures)
  fi
  if [ ${#foreign[@]} -gt 0 ]; then
    refuse "the output folder $outdir holds files that run_case.sh did not write (${foreign[*]:0:5}); give a new or empty folder (nothing was deleted)"
  fi
fi
if ! err="$(mkdir -p "$outdir" 2>&1)"; then
  refuse "cannot create the output folder '$outdir' (${err##*: })"
fi
outdir="$(cd "$outdir" && pwd)"
if [ ! -w "$outdir" ] || ! touch "$outdir/.run_case.write_test" 2>/dev/null; then
  refuse "the output folder $outdir is not writable"
fi
rm -f "$outdir/.run_case.write_test"
# one case at a time in a folder: a second run_case.sh on it is refused
exec 8< "$outdir"
flock -n 8 || refuse "another run_case.sh is running in $outdir; wait for it or choose another folder"
rm -rf "$outdir/raw" "$outdir/FAILED" "$outdir/metadata.json" "$outdir/summary.json" "$outdir/figures" \
  "$outdir/post.log"
mkdir -p "$outdir/raw"

record_failed() {  # record_failed "reason" [log file]
  local reason="$1" log="${2:-}"
  {
    echo "$reason"
    if [ -n "$log" ] && [ -f "$log" ]; then
      echo "--- last lines of $log:"
      # LIGGGHTS sometimes prints stray bytes after an error message: keep text
      tail -n 15 "$log" | LC_ALL=C tr -cd '\11\12\15\40-\176'
      echo
    fi
  } > "$outdir/FAILED"
}
fail() {  # fail "reason" [log file]
  record_failed "$@"
  echo "run_case.sh: FAILED: $1" >&2
  if [ -n "${2:-}" ]; then
    if [ -f "$2" ]; then echo "run_case.sh: see $2" >&2; else echo "run_case.sh: ($2 was not written)" >&2; fi
  fi
  exit 1
}

# ---- every signal that ends the case ends what it started
child=""       # the running step (LIGGGHTS launcher, lock wait, post-processing)
child_cwd=""   # where LIGGGHTS runs (it writes restart_forced_*.data there on a signal)
stage="checking the arguments"
tmp=""         # a bed being built: never cached when cut short
descendants() {
  local c
  for c in $(pgrep -P "$1" 2>/dev/null); do descendants "$c"; echo "$c"; done
}
stop_tree() {  # stop_tree PID: TERM to PID and all its descendants, KILL after 10 s
  local pids k
  pids="$(descendants "$1") $1"
  # shellcheck disable=SC2086
  kill -TERM $pids 2>/dev/null
  for k in $(seq 100); do
    # shellcheck disable=SC2086
    kill -0 $pids 2>/dev/null || break
    sleep 0.1
  done
  # shellcheck disable=SC2086
  kill -KILL $pids 2>/dev/null
  wait "$1" 2>/dev/null
}
on_signal() {
  trap '' INT TERM HUP
  [ -n "$child" ] && stop_tree "$child"
  [ -n "$child_cwd" ] && rm -f "$child_cwd"/restart_forced_liggghts_*.data
  local note=""
  [ -n "$tmp" ] && { rm -rf "$tmp"; note="; the bed being built was discarded, nothing was cached"; }
  record_failed "interrupted (SIG$1) while $stage$note; run the same command again to rerun the case"
  echo "run_case.sh: interrupted (SIG$1) while $stage; $outdir/FAILED records it" >&2
  case "$1" in INT) exit 130 ;; HUP) exit 129 ;; *) exit 143 ;; esac
}
trap 'on_signal INT' INT
trap 'on_signal TERM' TERM
trap 'on_signal HUP' HUP

# in_background CMD...: run CMD so that a signal to this script reaches the
# trap at once (bash runs traps only between foreground commands)
in_background() {
  "$@" &
  child=$!
  wait "$child"
  local rc=$?
  child=""
  return $rc
}
# lmp_in DIR NP SCREEN ARGS...: LIGGGHTS with DIR as its working directory
run_lmp_in() { cd "$1" && shift && run_lmp "$@"; }
lmp_in() {
  local dir="$1"
  shift
  child_cwd="$dir"
  in_background run_lmp_in "$dir" "$@"
  local rc=$?
  # a LIGGGHTS stopped by a signal writes a 3 MB restart file where it runs
  rm -f "$dir"/restart_forced_liggghts_*.data
  child_cwd=""
  return $rc
}

# why LIGGGHTS stopped, from its screen output
lmp_reason() {
  local screen="$1" rc="${2:-1}" r
  r="$(grep -m1 -o 'ROCKSHED-ERROR: .*' "$screen" 2>/dev/null)"
  [ -n "$r" ] || r="$(grep -m1 -E '^ERROR' "$screen" 2>/dev/null)"
  [ -n "$r" ] || r="$(grep -m1 -iE 'error|signal|abort' "$screen" 2>/dev/null)"
  if [ -z "$r" ]; then
    if [ "$rc" -gt 128 ]; then r="LIGGGHTS was stopped by signal $((rc - 128)) (killed from outside?)"
    elif [ -f "$screen" ]; then r="LIGGGHTS exited with status $rc and no message"
    else r="LIGGGHTS could not be started (exit status $rc; no screen output $screen)"; fi
  fi
  # LIGGGHTS' own words, with what happened and what to change
  case "$r" in
    *"Lost atoms"*)
      r="unstable: spheres left the box through a wall or the slab ($r); reduce dt or dt_fraction (docs/speed-accuracy.md, Stability)" ;;
    *"neighbor list overflow"*|*"Neighbor list overflow"*)
      r="too many neighbours per sphere ($r): a sphere has far more neighbours than a packing allows, usually overlaps from an unstable step; reduce dt, or lower skin" ;;
  esac
  echo "$r"
}

# ---- 2. the settled bed (built once per key, also when cases run in parallel)
stage="preparing the bed cache"
mkdir -p "$cache" 2>/dev/null || fail "cannot create the bed cache $cache (ROCKSHED_BED_CACHE)"
cache="$(cd "$cache" && pwd)"
bed="$cache/$bedkey"
lock="$cache/$bedkey.lock"
bed_reused=yes
wall_bed=0
exec 9> "$lock" || fail "cannot open the lock $lock (ROCKSHED_BED_CACHE)"
if ! flock -n 9; then
  say "bed $bedkey is being built by another case; waiting"
  stage="waiting for another case to build the bed"
  in_background flock 9
fi
bad_bed=""
if [ -e "$bed" ]; then
  bad_bed="$("$PY" "$helper" checkbed "$bed" "$bedkey")"
fi
if [ -e "$bed" ] && [ -z "$bad_bed" ]; then
  say "reusing the settled bed $bed"
else
  if [ -n "$bad_bed" ]; then
    mkdir -p "$cache/failed"
    rm -rf "$cache/failed/$bedkey"
    mv "$bed" "$cache/failed/$bedkey"
    echo "run_case.sh: warning: the cached bed $bed is unusable ($bad_bed); moved to $cache/failed/$bedkey, building it again" >&2
  fi
  bed_reused=no
  tmp="$cache/.build.$bedkey.$$"
  rm -rf "$tmp"
  mkdir -p "$tmp"
  say "building the settled bed $bedkey (np=$np)"
  stage="building the settled bed"
  tb0=$(date +%s%N)
  lmp_in "$tmp" "$np" "$tmp/screen.bed.txt" -in "$inputs/bed.lmp" -var inputs "$inputs" -var out "$tmp" \
      "${vars[@]}" -log "$tmp/log.bed.lammps"
  rc=$?
  if [ "$rc" -ne 0 ]; then
    reason="$(lmp_reason "$tmp/screen.bed.txt" "$rc")"
    mkdir -p "$cache/failed"
    rm -rf "$cache/failed/$bedkey"
    mv "$tmp" "$cache/failed/$bedkey"
    tmp=""
    fail "bed build failed: $reason" "$cache/failed/$bedkey/screen.bed.txt"
  fi
  wall_bed=$(seconds_since "$tb0")
  if ! bedline="$("$PY" "$helper" bedstats "$tmp" --key "$bedkey" --np "$np" --wall-time "$wall_bed" \
      --liggghts-version "$lig_version" -- "$@")"; then
    fail "bed statistics failed (scripts/lib/rockshed_case.py bedstats $tmp)"
  fi
  say "$bedline"
  rm -rf "$bed"
  mv "$tmp" "$bed" || fail "cannot move the bed into the cache ($tmp -> $bed)"
  tmp=""
fi
flock -u 9
exec 9>&-

# ---- 3. the drop
say "drop into $outdir (np=$np)"
stage="running the drop"
td0=$(date +%s%N)
lmp_in "$outdir/raw" "$np" "$outdir/raw/screen.drop.txt" -in "$inputs/drop.lmp" -var inputs "$inputs" \
    -var out "$outdir/raw" -var bed "$bed/bed.restart" "${vars[@]}" -log "$outdir/raw/log.drop.lammps"
rc=$?
if [ "$rc" -ne 0 ]; then
  reason="$(lmp_reason "$outdir/raw/screen.drop.txt" "$rc")"
  case "$reason" in
    *"read_restart"*|*"restart file"*|*"Did not assign all atoms"*)
      reason="$reason (reading the cached bed $bed; remove it to have it built again)" ;;
  esac
  fail "drop failed: $reason" "$outdir/raw/screen.drop.txt"
fi
grep -q 'ROCKSHED-END' "$outdir/raw/screen.drop.txt" || \
  fail "drop ended without its end line (ROCKSHED-END)" "$outdir/raw/screen.drop.txt"
wall_drop=$(seconds_since "$td0")
wall_all=$(seconds_since "$t_start")

# ---- 4. metadata, post-processing, DONE
stage="post-processing"
cmdline="scripts/run_case.sh $outdir $*"
"$PY" "$helper" finalize "$outdir" --bed-json "$bed/bed.json" --bed-reused "$bed_reused" \
    --liggghts-version "$lig_version" --wall-time "$wall_all" --wall-time-drop "$wall_drop" \
    --wall-time-bed "$wall_bed" --command "$cmdline" -- "$@" \
  || fail "writing metadata.json failed (scripts/lib/rockshed_case.py finalize)"

post="$repo/scripts/rockshed-post"
if [ -f "$post" ] && [ -x "$post" ]; then
  say "post-processing (summary.json, figures/)"
  if ! in_background "$post" run "$outdir" > "$outdir/post.log" 2>&1; then
    fail "post-processing failed: $(grep -m1 'error' "$outdir/post.log" || echo "scripts/rockshed-post run $outdir")" \
      "$outdir/post.log"
  fi
fi
# ---- 4b. ParaView pictures (render=1, docs/paraview.md): a case does not
# fail for want of them, it says so
render="$("$PY" -c 'import json, sys; print(int(json.load(open(sys.argv[1]))["parameters"].get("render", 0)))' \
    "$outdir/metadata.json" 2>/dev/null)"
if [ "$render" = 1 ] && [ -d "$outdir/raw/vtk" ]; then
  say "rendering the force chains with ParaView (render=0 to skip)"
  tr0=$(date +%s%N)
  if in_background "$here/render_case.sh" "$outdir" > /dev/null 2> "$outdir/render.err"; then
    say "ParaView figures in $outdir/figures ($(seconds_since "$tr0") s)"
  else
    echo "run_case.sh: warning: no ParaView figures: $(tail -n 1 "$outdir/render.err")" >&2
  fi
  rm -f "$outdir/render.err"
elif [ "$render" = 1 ]; then
  echo "run_case.sh: warning: no ParaView figures: the case has no VTK snapshots (vtk=0)" >&2
fi
# the summary's warnings (energy made by the numerics, a budget that does not
# close, too coarse a sampling, ...) are said here too, not only written into
# summary.json
grep -h 'warning' "$outdir/post.log" 2>/dev/null | sed 's/^rockshed-post: /run_case.sh: /' >&2
date -u +%Y-%m-%dT%H:%M:%SZ > "$outdir/DONE"
trap - INT TERM HUP
result="no summary.json (scripts/rockshed-post not found)"
[ -f "$outdir/summary.json" ] && result="$("$PY" "$helper" endline "$outdir")"
echo "run_case.sh: done: $outdir: $result (wall time $(printf '%.0f' "$wall_all") s)"
