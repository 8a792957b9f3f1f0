#!/usr/bin/env bash
# Triaxial calibration test of the soil spheres (inputs/calibration.lmp):
#   scripts/run_calibration.sh OUTDIR [NAME=VALUE ...]
# Same names as run_case.sh (inputs/defaults.lmp; the cal_* group and the
# soil's [bed] parameters matter here), plus np=N. Writes
#   OUTDIR/raw/calibration.txt, OUTDIR/raw/log.calibration.lammps,
#   OUTDIR/raw/screen.calibration.txt, OUTDIR/calibration.json, OUTDIR/DONE
# (or OUTDIR/FAILED with the reason). Environment as for run_case.sh; the
# fit window is CAL_FIT_STRAIN (default 5e-5).
set -uo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
# shellcheck source=lib/launch.sh
. "$here/lib/launch.sh"

if [ $# -lt 1 ] || [ "$1" = "-h" ] || [ "$1" = "--help" ]; then
  echo "usage: $(basename "$0") OUTDIR [NAME=VALUE ...]" >&2
  exit 2
fi
outdir="$1"
shift
setup="$("$PY" "$here/lib/rockshed_case.py" validate -- "$@")" || exit 2
np=1
vars=()
while read -r kind a b; do
  case "$kind" in
    np) np="$a" ;;
    var) vars+=(-var "$a" "$b") ;;
  esac
done <<< "$setup"

mkdir -p "$outdir" || exit 2
outdir="$(cd "$outdir" && pwd)"
rm -rf "$outdir/raw" "$outdir/DONE" "$outdir/FAILED" "$outdir/calibration.json"
mkdir -p "$outdir/raw"
fail() {
  { echo "$1"; [ -f "${2:-}" ] && { echo "--- last lines of $2:"; tail -n 15 "$2" | LC_ALL=C tr -cd '\11\12\15\40-\176'; echo; }; } > "$outdir/FAILED"
  echo "run_calibration.sh: FAILED: $1" >&2
  exit 1
}
screen="$outdir/raw/screen.calibration.txt"
if ! run_lmp "$np" "$screen" -in "$inputs/calibration.lmp" -var inputs "$inputs" \
    -var out "$outdir/raw" "${vars[@]}" -log "$outdir/raw/log.calibration.lammps"; then
  r="$(grep -m1 -o 'ROCKSHED-ERROR: .*' "$screen")"
  [ -n "$r" ] || r="$(grep -m1 -E '^ERROR' "$screen")"
  fail "calibration failed: ${r:-LIGGGHTS exited with an error}" "$screen"
fi
rate="$(grep -m1 -o 'strain rate [-0-9.e+]*' "$screen" | awk '{print $3}')"
inertial="$(grep -m1 -o 'inertial number [-0-9.e+]*' "$screen" | awk '{print $3}')"
particles="$(grep -m1 -o '[0-9]* spheres, box' "$screen" | awk '{print $1}')"
p0="$("$PY" -c "import sys; sys.path.insert(0, '$here/lib'); import params as P; print(P.case_parameters(P.parse_assignments(sys.argv[1:]))['cal_p0'])" "$@")"
"$PY" "$here/lib/calibration.py" "$outdir" --fit-strain "${CAL_FIT_STRAIN:-5e-5}" \
    --rate "$rate" --p0 "$p0" --inertial "$inertial" --particles "$particles" \
  || fail "calibration analysis failed (scripts/lib/calibration.py $outdir)"
date -u +%Y-%m-%dT%H:%M:%SZ > "$outdir/DONE"
