#!/usr/bin/env bash
# The settling protocol of the bed against an older one (issue 11; a
# benchmark, not a test: about 15 minutes of one core on an idle machine,
# docs/scene.md "Settling: cost and what it changes").
#
#   tests/benchmarks/bed/run.sh OUTDIR [OLD_COMMIT] [SEED ...]
#
# For each packing seed (default: seeds 1-3 of the repeatability sweep,
# inputs/sweeps/repeatability.txt), one after the other, never two at once:
#   1. the reference bed built by the decks of OLD_COMMIT (default 5d744e1,
#      the protocol before issue 11) into OUTDIR/old_K, timed, with the
#      statistics of scripts/rockshed/drivers/bedcache.py write_bed_json (bed.json);
#   2. the reference case on the current decks, scripts/run_case.sh
#      OUTDIR/new_K seed=SEED, with a bed cache of its own (OUTDIR/cache_K),
#      so that its bed is built, and timed, here.
# Old and new builds alternate, so that both see the same machine load.
# Then compare.py writes OUTDIR/bed_protocol.md and .csv: steps, wall time,
# the bed's statistics and the drop's results, against the spread over the
# packings of results-ref/sweeps/repeatability (the drops of the old beds).
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(cd "$here/../../.." && pwd)
[ $# -ge 1 ] || { sed -n '2,19p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//' >&2; exit 2; }
outdir=$1; shift
old=5d744e1
if [ $# -ge 1 ]; then old=$1; shift; fi
seeds=("$@")
[ ${#seeds[@]} -gt 0 ] || seeds=(32452843 49979687 67867967)
PY="${ROCKSHED_PYTHON:-/usr/bin/python3}"
LMP="${LIGGGHTS_PFC:-$repo/build/liggghts-pfc}"
mkdir -p "$outdir"
outdir=$(cd "$outdir" && pwd)
rm -rf "$outdir/old_inputs"
mkdir -p "$outdir/old_inputs"
git -C "$repo" archive "$old" inputs | tar -x -C "$outdir/old_inputs"
{
  echo "started $(date -u +%Y-%m-%dT%H:%M:%SZ) on $(hostname), $(nproc) cores; old decks $(git -C "$repo" rev-parse "$old")"
  echo "git $(git -C "$repo" rev-parse HEAD) dirty=$(git -C "$repo" status --porcelain --untracked-files=no | grep -q . && echo yes || echo no)"
  uptime
} >> "$outdir/benchmark.log"
now() { date +%s.%N; }
k=0
for seed in "${seeds[@]}"; do
  k=$((k + 1))
  psd=$("$PY" -c "import sys; sys.path.insert(0, '$repo/scripts'); from rockshed import params; print(params.next_prime($seed))")
  o="$outdir/old_$k"
  rm -rf "$o"; mkdir -p "$o"
  t0=$(now)
  stdbuf -oL "$LMP" -in "$outdir/old_inputs/inputs/bed.lmp" -var inputs "$outdir/old_inputs/inputs" -var out "$o" \
    -var seed "$seed" -var seed_psd "$psd" -echo none -log "$o/log.bed.lammps" > "$o/screen.bed.txt" 2>&1
  wall=$(awk -v a="$t0" -v b="$(now)" 'BEGIN { printf "%.2f", b - a }')
  "$PY" -c "import sys; sys.path.insert(0, '$repo/scripts'); from rockshed import params as P
from rockshed.drivers.bedcache import write_bed_json
v = P.case_parameters(P.parse_assignments(['seed=$seed']))
print(write_bed_json('$o', '', v, 1, $wall, ''))" >> "$outdir/benchmark.log"
  echo "old seed $seed: bed $wall s" >> "$outdir/benchmark.log"
  rm -rf "$outdir/new_$k" "$outdir/cache_$k"
  ROCKSHED_BED_CACHE="$outdir/cache_$k" "$repo/scripts/run_case.sh" "$outdir/new_$k" "seed=$seed" \
    > "$outdir/new_$k.log" 2>&1 || echo "new seed $seed: run_case.sh failed (see new_$k.log)" >> "$outdir/benchmark.log"
  echo "new seed $seed: done $(date -u +%H:%M:%S)" >> "$outdir/benchmark.log"
done
"$PY" "$here/compare.py" "$outdir"
