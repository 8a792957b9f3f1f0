#!/usr/bin/env bash
# Benchmark (not a test; issue 24: "at least 4x YADE" per simulated second):
# our drop against Debian's YADE 2023.02a on the same physics, side by side.
# YADE is a peer to measure against, never a dependency of the project
# (apt-get install -y yade).
#
# The same scene on both sides: the cached reference bed, the block (R 0.36 m,
# 500 kg) released just above the soil beneath it at v0 = sqrt(2 g h), h = 10 m
# (YADE reads the data file that tests/benchmarks/lammps_peer/bed_to_data.py
# writes from the bed), linear springs with tangential history at the decks'
# contact stiffness (every pair Kn 5e6, Kt 2.5e6 N/m), the decks' friction,
# the five walls, gravity 9.81, dt 5e-5 s, T_MAX = 0.1 s of simulated time.
# Two pairings, each in PAIRS interleaved pairs (one process at a time):
#   undamped (the physics of lammps_peer):
#     (a) ours: scripts/run_case.sh OUT h=10 render=0 vtk=0 t_max=T_MAX
#         out_dt=2e-3 alpha_soil=0 alpha_block=0 dt=5e-5 dt_fraction_sink=0;
#     (b) YADE: yade -n -j1 -x drop_yade.py bed.data T_MAX 5e-5 0;
#   damped (DAMPED=1, the default; the comparison issue 24 quotes):
#     (c) ours with its defaults: alpha_soil 0.3, alpha_block 0.05, the
#         default outputs (vtk=1, out_dt 1e-4, slip_work 1), but render=0
#         (ParaView's pictures come after the LIGGGHTS process, outside its
#         time) and dt=5e-5 dt_fraction_sink=0 (YADE's step throughout);
#     (d) YADE: NewtonIntegrator(damping=0.3), Cundall's local damping with
#         one alpha for every body (the block too: 0.3, not 0.05).
# Ours: wall_time_drop_s of OUT/metadata.json (the LIGGGHTS process of the
# drop) and its CPU user time (/usr/bin/time); YADE: the whole process's wall
# and CPU user time (/usr/bin/time; its start-up included, measured once
# on an empty script and printed, and the loop's own wall time beside it). Prints the
# times, the ratios YADE / ours per pair (above 1: ours faster; the goal is
# 4) and their medians, and the block centre z at T_MAX of both codes, which
# shows the work is the same. Then a control, untimed: our build with the
# decks' contact law from the same data file as YADE
# (tests/benchmarks/lammps_peer/in.drop_from_data.liggghts), without the
# bed's tangential contact history that bed.restart gives our drop: its block
# z against YADE's is the difference of the two codes' contact laws and
# integrators, against ours the effect of the bed's history; and both again
# with no sphere turning (ours fix nve, YADE blockedDOFs "XYZ"), the two laws
# without the parts that act through the spins.
#
# Usage: tests/benchmarks/yade_peer/run.sh [WORK_DIR] [PAIRS]
# Defaults: /tmp/yade_peer and 3 pairs (both pairings: about 5 minutes).
# A smoke test, under a minute: T_MAX=0.02 DAMPED=0 tests/benchmarks/yade_peer/run.sh
# /tmp/yade_smoke 1. Environment: T_MAX (0.1 s), DAMPED (1: both pairings;
# 0: the undamped one only),
# YADE_PEER (the YADE launcher, default yade), LIGGGHTS_PFC and
# ROCKSHED_BED_CACHE as for run_case.sh (the bed comes from the cache, the
# repo's cache/beds by default; built there first if it lacks it, about two
# minutes).
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(cd "$here/../../.." && pwd)
peer=$repo/tests/benchmarks/lammps_peer
usage="usage: tests/benchmarks/yade_peer/run.sh [WORK_DIR] [PAIRS]  (env T_MAX, DAMPED, YADE_PEER, LIGGGHTS_PFC, ROCKSHED_BED_CACHE)"
case "${1:-}" in -h|--help) echo "$usage"; exit 0;; esac
[ $# -le 2 ] || { echo "$usage" >&2; exit 2; }
work=${1:-/tmp/yade_peer}
pairs=${2:-3}
t_max=${T_MAX:-0.1}
damped=${DAMPED:-1}
yade=${YADE_PEER:-yade}
py=/usr/bin/python3
lig=${LIGGGHTS_PFC:-$repo/build/liggghts-pfc}
dt=5e-5
alpha_yade=0.3
[[ "$pairs" =~ ^[1-9][0-9]*$ ]] || { echo "run.sh: PAIRS '$pairs': a whole number >= 1; $usage" >&2; exit 2; }
[[ "$damped" =~ ^[01]$ ]] || { echo "run.sh: DAMPED '$damped': 0 or 1" >&2; exit 2; }
awk -v t="$t_max" 'BEGIN{exit !(t + 0 > 0 && t + 0 <= 5)}' \
  || { echo "run.sh: T_MAX '$t_max': a time in s, > 0 and <= 5" >&2; exit 2; }
# at least 10 rows within t_max (run_case.sh's rule), at most one every 2 ms
out_dt=$(awk -v t="$t_max" 'BEGIN{o=t/10; if (o > 2e-3) o = 2e-3; printf "%.6g", o}')
command -v "$yade" > /dev/null || { echo "run.sh: no YADE ('$yade'): apt-get install -y yade, or YADE_PEER=/path/to/yade" >&2; exit 2; }
[ -x "$lig" ] || { echo "run.sh: no LIGGGHTS build '$lig' (cmake --build build, or LIGGGHTS_PFC)" >&2; exit 2; }
mkdir -p "$work"
work=$(cd "$work" && pwd)
export ROCKSHED_QUIET=1 OMP_NUM_THREADS=1

. "$repo/tests/benchmarks/peer_common.sh"
echo "== YADE peer benchmark: $(date -u '+%Y-%m-%d %H:%M:%S UTC')"
echo "   command: $0 $*  (T_MAX=$t_max DAMPED=$damped)"
echo "   load: $(uptime)"
echo "   commit: $(peer_commit)"
echo "   YADE: $("$yade" --version 2>&1 | sed -n 's/^Yade version: *//p' | head -1) (Debian package yade $(dpkg-query -W -f '${Version}' yade 2>/dev/null || echo '?')), $(command -v "$yade"), one thread (-j1)"
echo "   ours: $lig"

peer_bed

yade_run() {  # yade_run DIR DAMPING [ROTATIONS]: prints whole-process wall s, CPU user s, block z at t_max, time, loop wall s
  local dir=$1 damping=$2 rotations=${3:-1}
  rm -rf "$dir"; mkdir -p "$dir"
  (cd "$dir" && /usr/bin/time -o time.txt -f "%e %U" "$yade" -n -j1 -x "$here/drop_yade.py" \
     "$work/bed.data" "$t_max" "$dt" "$damping" "$rotations" > screen.txt 2>&1) \
    || { tail -20 "$dir/screen.txt" >&2; exit 1; }
  "$py" - "$dir" <<'EOF'
import re, sys
d = sys.argv[1]
wall, cpu = open(f"{d}/time.txt").read().split()[-2:]
m = None
for line in open(f"{d}/screen.txt"):
    m = re.match(r"YADE-PEER-END: t = (\S+) s, step \d+, block z (\S+) m, .* loop (\S+) s", line) or m
if not m:
    sys.exit(f"run.sh: {d}/screen.txt: no YADE-PEER-END line (the run failed)")
print(wall, cpu, m.group(2), m.group(1), m.group(3))
EOF
}

# YADE's start-up alone (loading its plugins and Python), in every YADE time below
: > "$work/empty.py"
(cd "$work" && /usr/bin/time -o empty.time -f "%e %U" "$yade" -n -j1 -x empty.py > empty.log 2>&1) \
  || { tail -20 "$work/empty.log" >&2; exit 1; }
echo "   YADE's start-up (yade -n -j1 -x on an empty script): $(cut -d' ' -f1 "$work/empty.time") s wall, $(cut -d' ' -f2 "$work/empty.time") s CPU"

med() { printf '%s\n' "$@" | "$py" -c "import statistics,sys; print(statistics.median(float(v) for v in sys.stdin))"; }
ratio() { awk -v a="$1" -v b="$2" 'BEGIN{printf "%.3f", a/b}'; }

pairing() {  # pairing NAME YADE_DAMPING [OUR ARGS]: PAIRS interleaved pairs, then the medians
  local name=$1 damping=$2; shift 2
  local ow oc oz ot yw yc yz yt yl r rc
  local ratios=() cratios=() ours=() peers=() loops=()
  for p in $(seq "$pairs"); do
    # $(...), not < <(...): a failed run stops the benchmark (set -e)
    res=$(ours_run "$work/${name}_ours_$p" "$@"); read -r ow oc oz ot <<< "$res"
    res=$(yade_run "$work/${name}_yade_$p" "$damping"); read -r yw yc yz yt yl <<< "$res"
    r=$(ratio "$yw" "$ow"); rc=$(ratio "$yc" "$oc")
    ratios+=("$r"); cratios+=("$rc"); ours+=("$ow"); peers+=("$yw"); loops+=("$yl")
    echo "   pair $p: ours $ow s wall ($oc s CPU), YADE $yw s wall ($yc s CPU; its loop $yl s wall)"
    echo "           YADE / ours $r (CPU $rc)"
    echo "           block centre z at t = $ot s: ours $oz m; YADE (t = $yt s) $yz m"
    [ "$p" != 1 ] || echo "           YADE's contacts at t_max (distinct laws): $(sed -n 's/^YADE-PEER-CONTACTS: //p' "$work/${name}_yade_$p/screen.txt")"
  done
  echo "   medians over $pairs pairs: ours $(med "${ours[@]}") s, YADE $(med "${peers[@]}") s (its loop $(med "${loops[@]}") s)"
  echo "   YADE / ours $(med "${ratios[@]}") wall (per pair ${ratios[*]}), $(med "${cratios[@]}") CPU (per pair ${cratios[*]})"
  last_oz=$oz last_yz=$yz
}

echo "== undamped: $pairs interleaved pairs, (a) ours (alpha_soil=0 alpha_block=0, minimal outputs), (b) YADE (damping 0); t_max $t_max s, dt $dt s, out_dt $out_dt s"
pairing undamped 0 vtk=0 out_dt="$out_dt" alpha_soil=0 alpha_block=0
uz_ours=$last_oz uz_yade=$last_yz
echo "   (ours: wall_time_drop_s, the LIGGGHTS process of the drop; YADE: the whole yade process; a ratio above 1: ours faster)"

if [ "$damped" = 1 ]; then
  echo "== damped: $pairs interleaved pairs, (c) ours with its defaults (alpha_soil 0.3, alpha_block 0.05, default outputs, render=0), (d) YADE NewtonIntegrator(damping=$alpha_yade); t_max $t_max s, dt $dt s"
  echo "   differences that remain: YADE's Cundall damping has one alpha for all bodies ($alpha_yade for the block too, ours 0.05);"
  echo "   it takes the sign of v(t) estimated from the half step (cundallDamp2nd), ours of the half-step velocity (fix damping/local);"
  echo "   ours also writes its default outputs (time series every 1e-4 s, energies, slip work, 3 VTK snapshots), YADE none"
  pairing damped "$alpha_yade"
fi

# the controls, untimed: our build and the decks' contact law from the data
# file YADE reads (no tangential history at the start, as in YADE); then both
# codes with no sphere turning
control() {  # control DIR INTEG: prints the block z at t_max
  local dir=$1 integ=$2
  rm -rf "$dir"; mkdir -p "$dir"
  (cd "$dir" && /usr/bin/time -o time.txt -f "%e %U" "$lig" -in "$peer/in.drop_from_data.liggghts" \
     -var inputs "$repo/inputs" -var data "$work/bed4.data" -var t_max "$t_max" -var dt "$dt" -var integ "$integ" \
     -log log.liggghts -echo none > screen.txt 2>&1) \
    || { tail -20 "$dir/screen.txt" >&2; exit 1; }
  local z
  z=$(sed -n 's/^LIGGGHTS-FROM-DATA-END: .* block z \([^ ]*\) m.*/\1/p' "$dir/screen.txt")
  [ -n "$z" ] || { echo "run.sh: $dir: the control printed no block z" >&2; tail -20 "$dir/screen.txt" >&2; exit 1; }
  echo "$z"
}
echo "== controls, untimed, undamped: our LIGGGHTS build with the decks' contact law and walls (inputs/lib) from YADE's data file (lammps_peer/in.drop_from_data.liggghts)"
cz=$(control "$work/control" nve/sphere)
echo "   block centre z at t = $t_max s: $cz m (ours from bed.restart $uz_ours m, YADE $uz_yade m); its whole process $(cut -d' ' -f1 "$work/control/time.txt") s wall, $(cut -d' ' -f2 "$work/control/time.txt") s CPU"
nz=$(control "$work/control_norot" nve)
res=$(yade_run "$work/yade_norot" 0 0); read -r _ _ yn _ _ <<< "$res"
echo "   no sphere turning (ours fix nve, YADE blockedDOFs XYZ): block centre z at t = $t_max s: ours $nz m, YADE $yn m"
echo "   load at the end: $(uptime)"
