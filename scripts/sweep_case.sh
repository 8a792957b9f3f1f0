#!/usr/bin/env bash
# Runs case number INDEX (1-based, in table order) of a sweep table into
# OUTDIR/<case>/, the unit of work of scripts/sweep.sh and of a Slurm job
# array (scripts/cluster/sweep_array.sbatch).
#
# Usage: scripts/sweep_case.sh TABLE OUTDIR INDEX [NP]
#
# A case whose folder holds DONE is skipped; any other folder of it is removed
# and the case run again. On failure the folder holds FAILED, whose first line
# is the reason, and the exit status is 1.
set -euo pipefail
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
run_case="${ROCKSHED_RUN_CASE:-$repo/scripts/run_case.sh}"
[ $# -ge 3 ] || { sed -n '2,10p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//' >&2; exit 2; }
table=$1 outdir=$2 index=$3 np=${4:-1}

line=$("$repo/scripts/rockshed-post" sweep-cases "$table" | sed -n "${index}p")
[ -n "$line" ] || { echo "sweep_case.sh: $table has no case number $index" >&2; exit 2; }
name=${line%%$'\t'*}
read -r -a args <<< "${line#*$'\t'}"
dir="$outdir/$name"
log="$outdir/sweep.log"

if [ -f "$dir/DONE" ]; then
  echo "skip   $name (done before)" | tee -a "$log"
  exit 0
fi
rm -rf "$dir"
mkdir -p "$dir"
t0=$(date +%s)
echo "start  $name" | tee -a "$log"
rc=0
# ParaView pictures cost about 30 s a case: only when the table has a render
# column or ROCKSHED_SWEEP_RENDER=1
case " ${args[*]} " in
  *" render="*) ;;
  *) args+=("render=${ROCKSHED_SWEEP_RENDER:-0}") ;;
esac
"$run_case" "$dir" "${args[@]}" np="$np" > "$dir/run_case.log" 2>&1 || rc=$?
if [ "$rc" -eq 0 ] && [ -f "$dir/DONE" ]; then
  echo "done   $name ($(( $(date +%s) - t0 )) s)" | tee -a "$log"
  exit 0
fi
# run_case.sh writes FAILED with its reason; a case stopped from outside has
# none, so say so here.
[ -f "$dir/FAILED" ] || echo "run_case.sh exited with status $rc (see run_case.log)" > "$dir/FAILED"
rm -f "$dir/DONE"
echo "FAILED $name: $(head -n 1 "$dir/FAILED")" | tee -a "$log"
exit 1
