#!/usr/bin/env bash
# Benchmark (not a test; issue 24): our drop against Debian's LAMMPS
# 20220106 on the same physics, side by side. LAMMPS is a peer to measure
# against, never a dependency of the project (apt-get install -y lammps).
#
# The same scene on both sides: the cached reference bed, the block (R 0.36 m,
# 500 kg) released just above the soil beneath it at v0 = sqrt(2 g h), h = 10 m,
# linear springs with tangential history at the decks' contact stiffness
# (Kn 5e6, Kt 2.5e6 N/m), the decks' friction, no damping on either side,
# dt 5e-5 s, T_MAX = 0.1 s of simulated time, minimal outputs:
#   (a) ours: scripts/run_case.sh OUT h=10 render=0 vtk=0 t_max=T_MAX out_dt=2e-3
#       alpha_soil=0 alpha_block=0 dt=5e-5 dt_fraction_sink=0 (the impact's
#       step to the end); its time is wall_time_drop_s of OUT/metadata.json
#       (the LIGGGHTS process of the drop);
#   (b) LAMMPS: lmp -in in.drop.lammps on a data file written from the same
#       bed by bed_to_data.py; its time is the whole process's wall time
#       (/usr/bin/time).
# (c) ours again with LIGGGHTS' own kernel of pair_style gran (lean_pair=0,
# the same forces bit for bit as the default pair_style gran/lean).
# In PAIRS interleaved triples (a, b, c, one process at a time); prints the
# times (wall, and CPU user time), the ratios ours / LAMMPS per triple and the
# medians, and the block centre z at T_MAX of both codes (our time series,
# LAMMPS' thermo), which shows the work is the same. Then a control, untimed:
# our build with the decks' contact law on LAMMPS' data file
# (in.drop_from_data.liggghts), so from LAMMPS' start, without the
# tangential contact history that bed.restart gives our drop: its block z
# against LAMMPS' is the difference of the two codes' contact laws, against
# ours the effect of the bed's history.
#
# Usage: tests/benchmarks/lammps_peer/run.sh [WORK_DIR] [PAIRS]
# Defaults: /tmp/lammps_peer and 3 pairs. Environment: T_MAX (0.1 s; a
# smoke test: T_MAX=0.02), LAMMPS_PEER (the LAMMPS binary, default lmp),
# LIGGGHTS_PFC and ROCKSHED_BED_CACHE as for run_case.sh (the bed comes from
# the cache, the repo's cache/beds by default, which holds the reference
# bed, key 460b72a064d347ff8aff; built there first if it lacks it, about
# two minutes).
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(cd "$here/../../.." && pwd)
work=${1:-/tmp/lammps_peer}
pairs=${2:-3}
t_max=${T_MAX:-0.1}
lammps=${LAMMPS_PEER:-lmp}
py=/usr/bin/python3
lig=${LIGGGHTS_PFC:-$repo/build/liggghts-pfc}
dt=5e-5
# at least 10 rows within t_max (run_case.sh's rule), at most one every 2 ms
out_dt=$(awk -v t="$t_max" 'BEGIN{o=t/10; if (o > 2e-3) o = 2e-3; printf "%.6g", o}')
command -v "$lammps" > /dev/null || { echo "run.sh: no LAMMPS ('$lammps'): apt-get install -y lammps" >&2; exit 2; }
mkdir -p "$work"
work=$(cd "$work" && pwd)
export ROCKSHED_QUIET=1 OMP_NUM_THREADS=1

. "$repo/tests/benchmarks/peer_common.sh"
echo "== LAMMPS peer benchmark: $(date -u '+%Y-%m-%d %H:%M:%S UTC')"
echo "   command: $0 $*  (T_MAX=$t_max)"
echo "   load: $(uptime)"
echo "   commit: $(peer_commit)"
echo "   LAMMPS: $("$lammps" -h | sed -n '/Large-scale/{s/^Large-scale Atomic\/Molecular Massively Parallel Simulator - //p;q}') (Debian package lammps $(dpkg-query -W -f '${Version}' lammps 2>/dev/null || echo '?')), $(command -v "$lammps")"
echo "   ours: $lig"

peer_bed
# ours, undamped, minimal outputs (the header's (a)); ARGS after them
minimal=(vtk=0 out_dt="$out_dt" alpha_soil=0 alpha_block=0)

lammps_run() {  # lammps_run DIR: prints whole-process wall s, CPU user s, block z at t_max (thermo), time, loop time
  local dir=$1
  rm -rf "$dir"; mkdir -p "$dir"
  (cd "$dir" && /usr/bin/time -o time.txt -f "%e %U" "$lammps" -in "$here/in.drop.lammps" \
     -var data "$work/bed.data" -var t_max "$t_max" -var dt "$dt" -log log.lammps -screen none) \
    || { tail -20 "$dir/log.lammps" >&2; exit 1; }
  "$py" - "$dir" <<'EOF'
import sys
d = sys.argv[1]
wall, cpu = open(f"{d}/time.txt").read().split()[-2:]
cols, last, loop = None, None, "?"
for line in open(f"{d}/log.lammps"):
    f = line.split()
    if f[:2] == ["Step", "Time"]:
        cols = f
    elif f[:3] == ["Loop", "time", "of"]:
        loop, cols = f[3], None
    elif cols and len(f) == len(cols):
        try:
            last = dict(zip(cols, map(float, f)))
        except ValueError:
            pass
print(wall, cpu, repr(last["v_bz"]), repr(last["Time"]), loop)
EOF
}

echo "== $pairs interleaved triples: (a) ours, (b) LAMMPS, (c) ours with LIGGGHTS' own pair kernel (lean_pair=0); t_max $t_max s, dt $dt s, out_dt $out_dt s"
ratios=(); cratios=(); sratios=(); scratios=(); ours=(); peers=(); stocks=()
for p in $(seq "$pairs"); do
  # $(...), not < <(...): a failed run stops the benchmark (set -e)
  res=$(ours_run "$work/ours_$p" "${minimal[@]}"); read -r ow oc oz ot <<< "$res"
  res=$(lammps_run "$work/lammps_$p"); read -r lw lc lz lt ll <<< "$res"
  res=$(ours_run "$work/stock_$p" "${minimal[@]}" lean_pair=0); read -r sw sc sz st <<< "$res"
  r=$(awk -v a="$ow" -v b="$lw" 'BEGIN{printf "%.3f", a/b}')
  rc=$(awk -v a="$oc" -v b="$lc" 'BEGIN{printf "%.3f", a/b}')
  rs=$(awk -v a="$sw" -v b="$lw" 'BEGIN{printf "%.3f", a/b}')
  rsc=$(awk -v a="$sc" -v b="$lc" 'BEGIN{printf "%.3f", a/b}')
  ratios+=("$r"); cratios+=("$rc"); sratios+=("$rs"); scratios+=("$rsc"); ours+=("$ow"); peers+=("$lw"); stocks+=("$sw")
  echo "   triple $p: ours $ow s wall ($oc s CPU), LAMMPS $lw s wall ($lc s CPU; its loop $ll s), ours with the stock kernel $sw s wall ($sc s CPU)"
  echo "           ours / LAMMPS $r (CPU $rc); stock kernel / LAMMPS $rs (CPU $rsc)"
  echo "           block centre z at t = $ot s: ours $oz m, with the stock kernel $sz m; LAMMPS (t = $lt s) $lz m"
  [ "$oz" = "$sz" ] || echo "           NOTE: the two kernels' block z differ (they are meant to be bit-identical)"
done
med() { printf '%s\n' "$@" | "$py" -c "import statistics,sys; print(statistics.median(float(v) for v in sys.stdin))"; }
echo "== medians over $pairs triples: ours $(med "${ours[@]}") s, LAMMPS $(med "${peers[@]}") s, stock kernel $(med "${stocks[@]}") s"
echo "   ours / LAMMPS $(med "${ratios[@]}") wall (per triple ${ratios[*]}), $(med "${cratios[@]}") CPU (per triple ${cratios[*]})"
echo "   stock kernel / LAMMPS $(med "${sratios[@]}") wall (per triple ${sratios[*]}), $(med "${scratios[@]}") CPU (per triple ${scratios[*]})"
echo "   (ours: wall_time_drop_s, the LIGGGHTS process of the drop; LAMMPS: the whole lmp process; a ratio above 1: ours slower)"

# the control, untimed: our build and the decks' contact law from LAMMPS'
# data file (no tangential history at the start, as in LAMMPS)
echo "== control: our LIGGGHTS build, the decks' contact law and walls (inputs/lib), from LAMMPS' data file (in.drop_from_data.liggghts)"
rm -rf "$work/control"; mkdir -p "$work/control"
(cd "$work/control" && /usr/bin/time -o time.txt -f "%e %U" "$lig" -in "$here/in.drop_from_data.liggghts" \
   -var inputs "$repo/inputs" -var data "$work/bed4.data" -var t_max "$t_max" -var dt "$dt" -log log.liggghts -echo none > screen.txt 2>&1) \
  || { tail -20 "$work/control/screen.txt" >&2; exit 1; }
cz=$(sed -n 's/^LIGGGHTS-FROM-DATA-END: .* block z \([^ ]*\) m.*/\1/p' "$work/control/screen.txt")
echo "   block centre z at t = $t_max s: $cz m (ours from bed.restart $oz m, LAMMPS $lz m); its whole process $(cut -d' ' -f1 "$work/control/time.txt") s wall, $(cut -d' ' -f2 "$work/control/time.txt") s CPU"
echo "   load at the end: $(uptime)"
