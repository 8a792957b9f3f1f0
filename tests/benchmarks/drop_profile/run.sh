#!/usr/bin/env bash
# Benchmark (not a test): where the reference drop to rest spends its time,
# by function, sampled with perf (Debian: apt-get install linux-perf). The
# reference case (h = 10 m, every default but render=0, the sink's step
# after the impact) runs once under `perf record`; shares.py sorts the
# samples of the LIGGGHTS process into the parts of a step (the pair
# kernel, the neighbour-list builds, the walls, the friction tally, the
# damping, the integration, the outputs and checks) and prints the table.
# Shares of samples, not wall times: a loaded machine slows every part
# alike, so they hold where the wall time does not.
# Usage: tests/benchmarks/drop_profile/run.sh [WORK_DIR]
#        PROFILE=bed tests/benchmarks/drop_profile/run.sh [WORK_DIR]
# Default /tmp/drop_profile. The bed comes from ROCKSHED_BED_CACHE (or is
# built into WORK_DIR/beds first, about half a minute, and not profiled).
# With PROFILE=bed the reference bed's build is profiled instead (built
# anew into WORK_DIR/beds_profiled, whatever the cache holds).
# LIGGGHTS_PFC as for run_case.sh.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(cd "$here/../../.." && pwd)
work=${1:-/tmp/drop_profile}
lmp=${LIGGGHTS_PFC:-$repo/build/liggghts-pfc}
command -v perf > /dev/null || { echo "drop_profile: needs perf (apt-get install linux-perf)" >&2; exit 1; }
[ -x "$lmp" ] || { echo "drop_profile: no LIGGGHTS at $lmp (build first, README.md, or set LIGGGHTS_PFC)" >&2; exit 1; }
profile=${PROFILE:-drop}
case "$profile" in drop|bed) ;; *) echo "drop_profile: PROFILE must be drop or bed, not '$profile'" >&2; exit 2;; esac
mkdir -p "$work"
export ROCKSHED_QUIET=1
if [ "$profile" = bed ]; then
  rm -rf "$work/beds_profiled"
  export ROCKSHED_BED_CACHE="$work/beds_profiled"
else
  export ROCKSHED_BED_CACHE="${ROCKSHED_BED_CACHE:-$work/beds}"
  echo "== the reference bed (cached in $ROCKSHED_BED_CACHE, or built there now)"
  rm -rf "$work/bed_only"
  LIGGGHTS_PFC="$lmp" "$repo/scripts/run_case.sh" "$work/bed_only" h=10 t_max=0.001 vtk=0 render=0 \
    > "$work/bed_only.log" 2>&1 || { cat "$work/bed_only.log" >&2; exit 1; }
fi

# perf only around the drop's LIGGGHTS (the -h probe of run_case.sh and
# the bed check run it too: their records are left out by name below)
wrap="$work/perf_lmp.sh"
cat > "$wrap" <<WRAP
#!/bin/sh
case " \$* " in *" -h "*) exec "$lmp" "\$@";; esac
exec perf record -q -F 997 -o "$work/perf.\$\$.data" "$lmp" "\$@"
WRAP
chmod +x "$wrap"
rm -rf "$work/drop" "$work"/perf.*.data
if [ "$profile" = bed ]; then
  echo "== the reference bed's build under perf record (and a drop of 1 ms on it)"
  args="t_max=0.001 vtk=0"
else
  echo "== the reference drop to rest under perf record"
  args=""
fi
# shellcheck disable=SC2086  # args: words
LIGGGHTS_PFC="$wrap" "$repo/scripts/run_case.sh" "$work/drop" h=10 render=0 $args > "$work/drop.log" 2>&1 \
  || { cat "$work/drop.log" >&2; exit 1; }
# the profiled run's record is the largest (the others are set-up probes
# or, with PROFILE=bed, the 1 ms drop)
data=$(ls -S "$work"/perf.*.data | head -1)
perf report -i "$data" --no-children --sort dso,symbol --stdio 2> /dev/null > "$work/report.txt"
{
  echo "commit: $(git -C "$repo" rev-parse HEAD) ($(if [ -n "$(git -C "$repo" status --porcelain --untracked-files=no)" ]; then echo "tree modified"; else echo "tree clean"; fi))"
  echo "date: $(date -u +%Y-%m-%dT%H:%M:%SZ), load at the end: $(cut -d' ' -f1-3 /proc/loadavg)"
  /usr/bin/python3 -c "import json,sys; m=json.load(open(sys.argv[1])); print('profiled:', sys.argv[2], '; under perf: wall_time_drop_s', m['wall_time_drop_s'], ', wall_time_bed_s', m['wall_time_bed_s'], '; bed', m['bed']['key'])" "$work/drop/metadata.json" "$profile"
  if [ "$profile" = drop ]; then grep -h "ROCKSHED-SINK\|ROCKSHED-END" "$work/drop/raw/log.drop.lammps" | cut -c1-160; fi
  /usr/bin/python3 "$here/shares.py" "$work/report.txt"
} | tee "$work/profile.txt"
echo "== wrote $work/profile.txt (perf's own report: $work/report.txt)"
