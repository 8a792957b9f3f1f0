#!/bin/bash
# The last job of a sweep on Slurm (scripts/cluster/submit.sh submits it with
# --dependency=afterany on the array, so it starts when every task has ended,
# done or not): writes OUTDIR/summary.csv, table2.md/.csv and figures/ as
# scripts/sweep.sh does at its end (scripts/rockshed-post sweep), and says
# which cases of OUTDIR/table.txt are done, failed or unfinished. Exit status
# 1 when a case is not done or the tables could not be written.
#SBATCH --job-name=rockshed-post
#SBATCH --ntasks=1
#SBATCH --time=00:30:00
#SBATCH --output=rockshed-post-%j.out
set -uo pipefail
[ $# -eq 1 ] || { echo "usage: sbatch $0 OUTDIR (submitted by scripts/cluster/submit.sh)" >&2; exit 2; }
repo=${ROCKSHED_REPO:-${SLURM_SUBMIT_DIR:?submit from the repository or set ROCKSHED_REPO}}
outdir=$1
post="$repo/scripts/rockshed-post"
log="$outdir/sweep.log"

post_rc=0
"$post" sweep "$outdir" >> "$log" 2>&1 || post_rc=$?
names=$("$post" sweep-cases "$outdir/table.txt" | cut -f 1) || exit 2
n=0 done=0 bad=()
for name in $names; do
  n=$((n + 1))
  if [ -f "$outdir/$name/DONE" ]; then
    done=$((done + 1))
  elif [ -f "$outdir/$name/FAILED" ]; then
    bad+=("failed: $name: $(head -n 1 "$outdir/$name/FAILED")")
  else
    # a task killed from outside (time limit, scancel, a lost node) leaves no reason
    bad+=("unfinished: $name: no DONE or FAILED (see $outdir/slurm/ for its task's output)")
  fi
done
{
  echo "sweep: $n cases, $done done, $((n - done)) not done (post-processing job ${SLURM_JOB_ID:-?})"
  for line in "${bad[@]+"${bad[@]}"}"; do echo "  $line"; done
  if [ "$post_rc" -ne 0 ]; then
    echo "sweep: the sweep tables could not be written (see $log)"
  else
    echo "sweep: tables and figures in $outdir (summary.csv, table2.md, figures/)"
  fi
} | tee -a "$log"
echo "# sweep post-processing ended $(date -u +%Y-%m-%dT%H:%M:%SZ)" >> "$log"
[ "$done" -eq "$n" ] && [ "$post_rc" -eq 0 ]
