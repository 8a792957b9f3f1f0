#!/usr/bin/env bash
# Triaxial calibration test of the soil spheres (inputs/calibration.lmp);
# scripts/run_calibration.sh --help for the usage. Writes
#   OUTDIR/raw/calibration.txt, OUTDIR/raw/log.calibration.lammps,
#   OUTDIR/raw/screen.calibration.txt, OUTDIR/calibration.json, OUTDIR/DONE
# (or OUTDIR/FAILED with the reason). Environment as for run_case.sh; the
# fit window is CAL_FIT_STRAIN (default 5e-5).
set -uo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
# shellcheck source=lib/launch.sh
. "$here/lib/launch.sh"

usage() {
  cat <<'EOF'
usage: scripts/run_calibration.sh OUTDIR [NAME=VALUE ...]
       scripts/run_calibration.sh --help

Runs the triaxial compression test of the soil spheres (inputs/calibration.lmp)
into OUTDIR and fits its Young's modulus and Poisson's ratio
(docs/calibration.md). NAME=VALUE: the soil's [bed] parameters and the cal_*
group of inputs/defaults.lmp, plus np=N; the drop's parameters are refused
(they do nothing here).

Examples:
  scripts/run_calibration.sh runs/cal                      # the seed's soil
  scripts/run_calibration.sh runs/cal_mu05 mu_soil=0.5 np=2
  scripts/run_calibration.sh runs/cal_small cal_size=0.6   # a small specimen

Expected time: minutes on one core for the default 1.5 m specimen (about
1950 spheres; docs/calibration.md), far less for cal_size=0.6.
OUTDIR must be new, empty or a calibration folder: anything else in it is
refused, never deleted. Exit status: 0 done, 1 failed or interrupted
(OUTDIR/FAILED says why), 2 refused before anything ran.
EOF
}
refuse() { echo "run_calibration.sh: $*" >&2; exit 2; }
case "${1:-}" in
  -h|--help|help) usage; exit 0 ;;
  "") usage >&2; exit 2 ;;
  -*) refuse "unknown option '$1' (--help; an output folder may not start with '-')" ;;
esac
outdir="$1"
shift
if [[ "$outdir" =~ ^[A-Za-z_][A-Za-z0-9_]*= ]]; then
  refuse "the first argument must be the output folder, got '$outdir'"
fi
case "$outdir" in
  *[[:space:]\'\"\#\$\*%\&\;\\]*)
    refuse "the output folder '$outdir' holds a blank or one of ' \" # \$ * % & ; \\, which LIGGGHTS cannot take in a file name" ;;
esac
setup="$("$PY" "$here/lib/rockshed_case.py" validate --command calibration --prog run_calibration.sh -- "$@")" || exit 2
np=1
vars=()
while read -r kind a b; do
  case "$kind" in
    np) np="$a" ;;
    var) vars+=(-var "$a" "$b") ;;
  esac
done <<< "$setup"

if [ -e "$outdir" ] && [ ! -d "$outdir" ]; then refuse "'$outdir' exists and is not a folder"; fi
if [ -d "$outdir" ]; then
  for entry in "$outdir"/* "$outdir"/.[!.]*; do
    [ -e "$entry" ] || continue
    case "$(basename "$entry")" in
      raw|DONE|FAILED|calibration.json) ;;
      *) refuse "$outdir holds files that run_calibration.sh did not write ($(basename "$entry")); give a new or empty folder (nothing was deleted)" ;;
    esac
  done
fi
if ! err="$(mkdir -p "$outdir" 2>&1)"; then refuse "cannot create the output folder '$outdir' (${err##*: })"; fi
outdir="$(cd "$outdir" && pwd)"
rm -rf "$outdir/raw" "$outdir/DONE" "$outdir/FAILED" "$outdir/calibration.json"
mkdir -p "$outdir/raw"
fail() {
  { echo "$1"; [ -f "${2:-}" ] && { echo "--- last lines of $2:"; tail -n 15 "$2" | LC_ALL=C tr -cd '\11\12\15\40-\176'; echo; }; } > "$outdir/FAILED"
  echo "run_calibration.sh: FAILED: $1" >&2
  exit 1
}
# LIGGGHTS runs in the background, in raw/ (where a signal makes it write its
# restart_forced_*.data), so that a signal here ends it at once
child=""
on_signal() {
  trap '' INT TERM HUP
  if [ -n "$child" ]; then
    pkill -TERM -P "$child" 2>/dev/null
    kill -TERM "$child" 2>/dev/null
    wait "$child" 2>/dev/null
  fi
  rm -f "$outdir"/raw/restart_forced_liggghts_*.data
  fail "interrupted (SIG$1); run the same command again to rerun the calibration"
}
trap 'on_signal INT' INT
trap 'on_signal TERM' TERM
trap 'on_signal HUP' HUP
screen="$outdir/raw/screen.calibration.txt"
run_in_raw() { cd "$outdir/raw" && run_lmp "$@"; }
run_in_raw "$np" "$screen" -in "$inputs/calibration.lmp" -var inputs "$inputs" \
    -var out "$outdir/raw" "${vars[@]}" -log "$outdir/raw/log.calibration.lammps" &
child=$!
wait "$child"
rc=$?
child=""
if [ "$rc" -ne 0 ]; then
  r="$(grep -m1 -o 'ROCKSHED-ERROR: .*' "$screen")"
  [ -n "$r" ] || r="$(grep -m1 -E '^ERROR' "$screen")"
  fail "calibration failed: ${r:-LIGGGHTS exited with status $rc}" "$screen"
fi
trap - INT TERM HUP
rate="$(grep -m1 -o 'strain rate [-0-9.e+]*' "$screen" | awk '{print $3}')"
inertial="$(grep -m1 -o 'inertial number [-0-9.e+]*' "$screen" | awk '{print $3}')"
particles="$(grep -m1 -o '[0-9]* spheres, box' "$screen" | awk '{print $1}')"
p0="$("$PY" -c "import sys; sys.path.insert(0, '$here/lib'); import params as P; print(P.case_parameters(P.parse_assignments(sys.argv[1:]))['cal_p0'])" "$@")"
"$PY" "$here/lib/calibration.py" "$outdir" --fit-strain "${CAL_FIT_STRAIN:-5e-5}" \
    --rate "$rate" --p0 "$p0" --inertial "$inertial" --particles "$particles" \
  || fail "calibration analysis failed (scripts/lib/calibration.py $outdir)"
date -u +%Y-%m-%dT%H:%M:%SZ > "$outdir/DONE"
