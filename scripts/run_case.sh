#!/usr/bin/env bash
# Run one drop case end to end:
#   scripts/run_case.sh OUTDIR [NAME=VALUE ...]
#   scripts/run_case.sh --check [NAME=VALUE ...]   only check the arguments
#
# 1. checks every NAME=VALUE against inputs/defaults.lmp (names, numbers,
#    ranges) before anything runs; np=N sets the MPI ranks;
# 2. builds the settled soil bed (inputs/bed.lmp) or reuses it from the cache
#    (ROCKSHED_BED_CACHE, default <repo>/cache/beds), keyed by everything that
#    defines the soil; a lock makes parallel cases wait for one build;
# 3. runs the drop (inputs/drop.lmp) into OUTDIR/raw;
# 4. writes OUTDIR/metadata.json, runs scripts/rockshed-post if present,
#    and writes OUTDIR/DONE last. On failure: OUTDIR/FAILED with the reason
#    and a non-zero exit status.
# Contract of OUTDIR: docs/run-outputs.md. Works from any directory.
#
# Environment: LIGGGHTS_PFC (default <repo>/build/liggghts-pfc),
# ROCKSHED_BED_CACHE, ROCKSHED_PYTHON (default /usr/bin/python3),
# ROCKSHED_MPIRUN (default mpirun; may carry options, e.g.
# "mpirun --hostfile hosts" to spread the ranks over several nodes).
set -uo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
# shellcheck source=lib/launch.sh
. "$here/lib/launch.sh"
cache="${ROCKSHED_BED_CACHE:-$repo/cache/beds}"
helper="$here/lib/rockshed_case.py"
t_start=$(date +%s%N)
seconds_since() { awk -v a="$1" -v b="$(date +%s%N)" 'BEGIN { printf "%.3f", (b - a) / 1e9 }'; }

usage() {
  echo "usage: $(basename "$0") OUTDIR [NAME=VALUE ...]   (names and defaults: inputs/defaults.lmp; np=N for MPI ranks)" >&2
  echo "       $(basename "$0") --check [NAME=VALUE ...]   (check the arguments only; exit 0 if they are accepted)" >&2
}

if [ $# -lt 1 ] || [ "$1" = "-h" ] || [ "$1" = "--help" ]; then
  usage
  exit 2
fi
if [ "$1" = "--check" ]; then
  shift
  "$PY" "$helper" validate -- "$@" > /dev/null || exit 2
  exit 0
fi
outdir="$1"
shift
case "$outdir" in
  *=*) echo "run_case.sh: the first argument must be the output folder, got '$outdir'" >&2; usage; exit 2 ;;
esac

# ---- 1. arguments (nothing has run yet, nothing is written on refusal)
for tool in "$PY" "$LMP"; do
  if [ ! -x "$tool" ] && ! command -v "$tool" >/dev/null 2>&1; then
    echo "run_case.sh: '$tool' not found or not executable (LIGGGHTS_PFC / ROCKSHED_PYTHON; build with cmake -S . -B build && cmake --build build)" >&2
    exit 2
  fi
done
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

if [ -e "$outdir/DONE" ]; then
  echo "run_case.sh: $outdir already holds a finished case (DONE); remove the folder to run it again" >&2
  exit 2
fi
mkdir -p "$outdir" || exit 2
outdir="$(cd "$outdir" && pwd)"
rm -rf "$outdir/raw" "$outdir/FAILED" "$outdir/metadata.json" "$outdir/summary.json" "$outdir/figures"
mkdir -p "$outdir/raw"

fail() {  # fail "reason" [log file]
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
  echo "run_case.sh: FAILED: $reason" >&2
  [ -n "$log" ] && echo "run_case.sh: see $log" >&2
  exit 1
}


# why LIGGGHTS stopped, from its screen output
lmp_reason() {
  local screen="$1" r
  r="$(grep -m1 -o 'ROCKSHED-ERROR: .*' "$screen" 2>/dev/null)"
  [ -n "$r" ] || r="$(grep -m1 -E '^ERROR' "$screen" 2>/dev/null)"
  [ -n "$r" ] || r="$(grep -m1 -iE 'error|signal|abort' "$screen" 2>/dev/null)"
  [ -n "$r" ] || r="LIGGGHTS exited with an error and no message"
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
mkdir -p "$cache" || fail "cannot create the bed cache $cache"
bed="$cache/$bedkey"
lock="$cache/$bedkey.lock"
bed_reused=yes
wall_bed=0
exec 9> "$lock" || fail "cannot open the lock $lock"
if ! flock -n 9; then
  echo "run_case.sh: bed $bedkey is being built by another case; waiting" >&2
  flock 9
fi
if [ -f "$bed/bed.restart" ] && [ -f "$bed/bed.json" ]; then
  echo "run_case.sh: reusing the settled bed $bed" >&2
else
  bed_reused=no
  tmp="$cache/.build.$bedkey.$$"
  rm -rf "$tmp"
  mkdir -p "$tmp"
  echo "run_case.sh: building the settled bed $bedkey (np=$np)" >&2
  tb0=$(date +%s%N)
  if ! run_lmp "$np" "$tmp/screen.bed.txt" -in "$inputs/bed.lmp" -var inputs "$inputs" -var out "$tmp" \
      "${vars[@]}" -log "$tmp/log.bed.lammps"; then
    reason="$(lmp_reason "$tmp/screen.bed.txt")"
    mkdir -p "$cache/failed"
    rm -rf "$cache/failed/$bedkey"
    mv "$tmp" "$cache/failed/$bedkey"
    fail "bed build failed: $reason" "$cache/failed/$bedkey/screen.bed.txt"
  fi
  wall_bed=$(seconds_since "$tb0")
  if ! "$PY" "$helper" bedstats "$tmp" --key "$bedkey" --np "$np" --wall-time "$wall_bed" \
      --liggghts-version "$lig_version" -- "$@" >&2; then
    fail "bed statistics failed (scripts/lib/rockshed_case.py bedstats $tmp)"
  fi
  rm -rf "$bed"
  mv "$tmp" "$bed" || fail "cannot move the bed into the cache ($tmp -> $bed)"
fi
flock -u 9
exec 9>&-

# ---- 3. the drop
echo "run_case.sh: drop into $outdir (np=$np)" >&2
td0=$(date +%s%N)
if ! run_lmp "$np" "$outdir/raw/screen.drop.txt" -in "$inputs/drop.lmp" -var inputs "$inputs" \
    -var out "$outdir/raw" -var bed "$bed/bed.restart" "${vars[@]}" -log "$outdir/raw/log.drop.lammps"; then
  fail "drop failed: $(lmp_reason "$outdir/raw/screen.drop.txt")" "$outdir/raw/screen.drop.txt"
fi
grep -q 'ROCKSHED-END' "$outdir/raw/screen.drop.txt" || \
  fail "drop ended without its end line (ROCKSHED-END)" "$outdir/raw/screen.drop.txt"
wall_drop=$(seconds_since "$td0")
wall_all=$(seconds_since "$t_start")

# ---- 4. metadata, post-processing, DONE
cmdline="scripts/run_case.sh $outdir $*"
"$PY" "$helper" finalize "$outdir" --bed-json "$bed/bed.json" --bed-reused "$bed_reused" \
    --liggghts-version "$lig_version" --wall-time "$wall_all" --wall-time-drop "$wall_drop" \
    --wall-time-bed "$wall_bed" --command "$cmdline" -- "$@" \
  || fail "writing metadata.json failed (scripts/lib/rockshed_case.py finalize)"

post="$repo/scripts/rockshed-post"
if [ -f "$post" ] && [ -x "$post" ]; then
  if ! "$post" run "$outdir" > "$outdir/post.log" 2>&1; then
    fail "post-processing failed: scripts/rockshed-post run $outdir" "$outdir/post.log"
  fi
fi
# ---- 4b. ParaView pictures (render=1, docs/paraview.md): a case does not
# fail for want of them, it says so
render="$("$PY" -c 'import json, sys; print(int(json.load(open(sys.argv[1]))["parameters"].get("render", 0)))' \
    "$outdir/metadata.json" 2>/dev/null)"
if [ "$render" = 1 ] && [ -d "$outdir/raw/vtk" ]; then
  echo "run_case.sh: rendering the force chains with ParaView (render=0 to skip)" >&2
  tr0=$(date +%s%N)
  if "$here/render_case.sh" "$outdir" > /dev/null 2> "$outdir/render.err"; then
    echo "run_case.sh: ParaView figures in $outdir/figures ($(seconds_since "$tr0") s)" >&2
  else
    echo "run_case.sh: warning: no ParaView figures: $(tail -n 1 "$outdir/render.err")" >&2
  fi
  rm -f "$outdir/render.err"
elif [ "$render" = 1 ]; then
  echo "run_case.sh: no ParaView figures: the case has no VTK snapshots (vtk=0)" >&2
fi
grep -h 'ROCKSHED-END' "$outdir/raw/screen.drop.txt" | sed 's/^/run_case.sh: /' >&2
# the summary's warnings (energy made by the numerics, a budget that does not
# close, ...) are said here too, not only written into summary.json
grep -h 'warning' "$outdir/post.log" 2>/dev/null | sed 's/^rockshed-post: /run_case.sh: /' >&2
date -u +%Y-%m-%dT%H:%M:%SZ > "$outdir/DONE"
echo "run_case.sh: done: $outdir (wall time ${wall_all} s)" >&2
