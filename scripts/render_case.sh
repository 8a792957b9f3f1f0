#!/usr/bin/env bash
# Force chains and particles of a finished run, rendered by ParaView:
#   scripts/render_case.sh RUNDIR
# writes RUNDIR/figures/force_chains.png, particles_peak.png and
# paraview_render.json (what they show), from the snapshot at the peak slab
# load. Converts the VTK snapshots first when raw/vtk/particles.pvd is missing
# or older than them (scripts/rockshed-post vtk). scripts/run_case.sh calls it
# with render=1 (the default); anyone can rerun it on a run folder.
# 10-20 s a case, reference or tiny (measured: docs/paraview.md).
#
# Needs pvbatch (Debian paraview) and, without a display, Xvfb (Debian
# xvfb). ParaView sometimes aborts while it opens its window under Xvfb: one
# retry. Exit status: 0 written, 2 unusable input, 3 ParaView missing,
# 1 ParaView failed (see RUNDIR/figures/render.log).
set -uo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
PVBATCH="${ROCKSHED_PVBATCH:-pvbatch}"

usage() {
  cat << 'EOF'
Usage: scripts/render_case.sh RUNDIR
       scripts/render_case.sh --help

ParaView pictures of a finished run at its peak slab load (docs/paraview.md):
  RUNDIR/figures/force_chains.png      the contact network: mid-plane slice
                                       and 3D view, |force| on a log scale
  RUNDIR/figures/particles_peak.png    the soil spheres cut at y = 0, by speed
  RUNDIR/figures/paraview_render.json  what they show (time, block, range)
First converts raw/vtk/ (scripts/rockshed-post vtk RUNDIR) when its .pvd
files are missing or older than the LIGGGHTS snapshots.

Examples:
  scripts/render_case.sh runs/h10          # a case run with render=0
  for c in sweeps/heights/*/; do [ -f "$c/DONE" ] && scripts/render_case.sh "$c"; done
  ROCKSHED_PVBATCH=/opt/paraview/bin/pvbatch scripts/render_case.sh runs/h10

Time: 10-20 s a case, the reference bed and a tiny one alike (ParaView's
start-up dominates), measured on a busy 2-core machine (docs/paraview.md).
Needs pvbatch (Debian paraview) and, without a display, Xvfb (Debian xvfb).
Exit status: 0 written, 2 unusable input, 3 ParaView missing,
1 ParaView failed twice (see RUNDIR/figures/render.log).
EOF
}
case "${1:-}" in
  -h|--help) usage; exit 0 ;;
esac
if [ $# -ne 1 ] || [ "${1:0:1}" = "-" ]; then
  usage >&2
  exit 2
fi
run="$1"
if [ ! -f "$run/metadata.json" ]; then
  echo "render_case.sh: $run is not a run folder (no metadata.json)" >&2
  exit 2
fi
if [ ! -d "$run/raw/vtk" ]; then
  echo "render_case.sh: $run has no VTK snapshots (raw/vtk; the case ran with vtk=0): nothing to render" >&2
  exit 2
fi
if ! command -v "$PVBATCH" > /dev/null 2>&1; then
  echo "render_case.sh: ParaView's pvbatch not found: install Debian's paraview (scripts/setup.sh does), or set ROCKSHED_PVBATCH; no ParaView figures for $run" >&2
  exit 3
fi
own_x=no
if [ -z "${DISPLAY:-}" ]; then
  if ! command -v Xvfb > /dev/null 2>&1; then
    echo "render_case.sh: no display and no Xvfb: install Debian's xvfb (scripts/setup.sh does); no ParaView figures for $run" >&2
    exit 3
  fi
  own_x=yes
fi

# An X server of our own for each attempt: Xvfb picks a free display itself
# (-displayfd), so cases rendering at the same time never share one (xvfb-run
# -a can hand two of them the same number). 24-bit: ParaView's window fails
# more often on the default 8-bit screen.
xpid=""
start_x() {
  local dfile
  dfile="$(mktemp)"
  Xvfb -displayfd 3 -screen 0 1920x1440x24 -nolisten tcp 3> "$dfile" >> "$log" 2>&1 &
  xpid=$!
  for _ in $(seq 100); do
    [ -s "$dfile" ] && break
    kill -0 "$xpid" 2> /dev/null || break
    sleep 0.1
  done
  DISPLAY=":$(head -n 1 "$dfile")"
  export DISPLAY
  rm -f "$dfile"
  [ "$DISPLAY" != ":" ]
}
stop_x() {
  if [ -n "$xpid" ]; then kill "$xpid" 2> /dev/null; wait "$xpid" 2> /dev/null; xpid=""; fi
}
trap stop_x EXIT

pvd="$run/raw/vtk/particles.pvd"
if [ ! -f "$pvd" ] || [ -n "$(find "$run/raw/vtk" -maxdepth 1 -name '*.vtk' -newer "$pvd" -print -quit)" ]; then
  "$here/rockshed-post" vtk "$run" > /dev/null || exit 2
fi

mkdir -p "$run/figures"
rm -f "$run/figures/force_chains.png" "$run/figures/particles_peak.png" "$run/figures/paraview_render.json"
log="$run/figures/render.log"
: > "$log"
for attempt in 1 2; do
  ok=no
  if [ "$own_x" = no ] || start_x; then
    if "$PVBATCH" "$here/render_paraview.py" "$run" >> "$log" 2>&1 \
        && [ -s "$run/figures/force_chains.png" ] && [ -s "$run/figures/particles_peak.png" ]; then
      ok=yes
    fi
  fi
  [ "$own_x" = yes ] && stop_x
  if [ "$ok" = yes ]; then
    sed -n '/\.png$/p' "$log" | sort -u
    exit 0
  fi
  [ "$attempt" = 1 ] && echo "render_case.sh: ParaView failed (attempt 1, see $log); retrying once" >&2
done
echo "render_case.sh: ParaView failed twice; see $log" >&2
exit 1
