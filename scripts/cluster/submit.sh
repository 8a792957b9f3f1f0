#!/usr/bin/env bash
# Submits a sweep to a Slurm cluster in one command: a job array with one task
# per case of the table (scripts/cluster/sweep_array.sbatch; each task runs
# scripts/sweep_case.sh, the unit of work of scripts/sweep.sh), and a job that
# starts when every task has ended and writes the sweep tables
# (scripts/cluster/sweep_post.sbatch).
#
# Usage: scripts/cluster/submit.sh TABLE OUTDIR [--max-running K] [SBATCH OPTIONS ...]
#
#   TABLE          sweep table (docs/sweeps.md), checked exactly as sweep.sh
#                  checks it; nothing is submitted when it is refused
#   OUTDIR         the sweep folder of sweep.sh, plus slurm/ (the jobs' output);
#                  on a file system that every node sees, as the bed cache
#   --max-running  at most K array tasks at once (sbatch --array=...%K)
#   SBATCH OPTIONS given to both sbatch calls (--partition, --account,
#                  --time, ...); --ntasks=N gives every case N MPI ranks
#                  (default 1); the post-processing job always has one task;
#                  --dependency=LIST holds the array (e.g. until the beds
#                  are built), the post job waits for the array
#
# Submitting the same command again resumes the sweep: only the cases not
# done with their row's parameters and ranks are submitted (failed,
# unfinished and edited ones run again, as in sweep.sh). A sweep whose
# jobs are still queued or running is not submitted twice. The environment
# (LIGGGHTS_PFC, ROCKSHED_BED_CACHE, ROCKSHED_MPIRUN, ...) reaches the jobs
# through sbatch --export=ALL. SBATCH and SQUEUE name other commands.
set -euo pipefail
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
post="$repo/scripts/rockshed-post"
sbatch_cmd=${SBATCH:-sbatch}
squeue_cmd=${SQUEUE:-squeue}

usage() { sed -n '8,19p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; }
die() { echo "submit.sh: $*" >&2; exit 2; }

if [ $# -ge 1 ] && { [ "$1" = "-h" ] || [ "$1" = "--help" ] || [ "$1" = "help" ]; }; then usage; exit 0; fi
[ $# -ge 2 ] || { usage >&2; exit 2; }
cmdline="$0 $*"
table=$1 outdir=$2
shift 2
limit="" after="" opts=()
while [ $# -gt 0 ]; do
  case "$1" in
    --max-running) [ $# -ge 2 ] || die "--max-running needs a number of tasks"; limit=$2; shift 2 ;;
    --max-running=*) limit=${1#--max-running=}; shift ;;
    -a|--array|--array=*|-a*) die "'$1': the array is made from the table (use --max-running K to limit it)" ;;
    -d|--dependency) [ $# -ge 2 ] || die "$1 needs a dependency list"; after=$2; shift 2 ;;
    --dependency=*) after=${1#--dependency=}; shift ;;
    *) opts+=("$1"); shift ;;
  esac
done
[ -z "$limit" ] || [[ "$limit" =~ ^[1-9][0-9]*$ ]] || die "--max-running: '$limit' is not a whole number >= 1"
command -v "$sbatch_cmd" > /dev/null || die "'$sbatch_cmd' not found: run this on a Slurm login node (or set SBATCH)"

# 1. The checks of the local sweep, before anything is submitted or written.
"$repo/scripts/sweep.sh" "$table" "$outdir" --check || exit 2
table=$(cd "$(dirname "$table")" && pwd)/$(basename "$table")
listing=$("$post" sweep-cases "$table") || exit 2
names=()
while IFS=$'\t' read -r name _; do names+=("$name"); done <<< "$listing"
n=${#names[@]}

# Slurm numbers array tasks from 0 to MaxArraySize - 1, and task i runs row i.
if command -v scontrol > /dev/null; then
  # (no controller to ask, e.g. a login node without one: the array is sbatch's to refuse)
  max=$(scontrol show config 2>/dev/null | awk '$1 == "MaxArraySize" { print $3 }') || max=""
  if [ -n "$max" ] && [ "$n" -ge "$max" ]; then
    die "$table has $n cases, more than this cluster's MaxArraySize - 1 = $((max - 1)) array tasks: split the table (one OUTDIR per part)"
  fi
fi

mkdir -p "$outdir/slurm"
outdir=$(cd "$outdir" && pwd)
tag="rockshed-sweep:$outdir"

# 2. Not twice at once: two tasks of one case would remove each other's folder.
if command -v "$squeue_cmd" > /dev/null; then
  # squeue fails when no Slurm controller answers: said, not a silent exit 1
  if ! queue=$("$squeue_cmd" -h -u "$(id -un)" -o '%i %k' 2>&1); then
    echo "submit.sh: '$squeue_cmd' cannot list the queue: ${queue:-no message}" >&2
    die "no Slurm controller answers (is slurmctld running and this a Slurm login node?); nothing was submitted"
  fi
  busy=$(printf '%s\n' "$queue" | awk -v t="$tag" '
    { id = $1; $1 = ""; sub(/^ /, ""); if ($0 == t) printf "%s%s", (n++ ? " " : ""), id }')
  if [ -n "$busy" ]; then
    die "a sweep into $outdir is still queued or running (jobs $busy): wait for it, or scancel it, then submit again"
  fi
fi

# 3. The snapshot: the tasks read their rows by number from OUTDIR/table.txt,
# a copy of TABLE taken now, so that TABLE may be edited while they are
# queued or run. The cases to run are those of this copy; it must be what
# was checked above. On a resume, what differs from the earlier snapshot is
# said (the changed and added rows run as new cases, as in sweep.sh).
snap="$outdir/.table.txt.$$"
trap 'rm -f "$snap"' EXIT
cp "$table" "$snap" || die "cannot copy $table to $outdir ($snap), which the array tasks read their rows from; nothing was submitted"
[ "$("$post" sweep-cases "$snap")" = "$listing" ] \
  || die "$table was edited while submit.sh checked it; run the same command again (nothing was submitted)"
if [ -f "$outdir/table.txt" ] && ! cmp -s "$snap" "$outdir/table.txt"; then
  changes=$("$post" sweep-cases "$snap" --changes-from "$outdir/table.txt" 2>/dev/null) \
    || changes="  (the earlier snapshot cannot be read: every case is compared with its own folder's sweep_row.txt)"
  if [ -n "$changes" ]; then
    echo "submit: $table differs from $outdir/table.txt, the copy the earlier submission ran from:"
    printf '%s\n' "$changes" | sed 's/^/  /'
    echo "submit: the table as it is now is the sweep from here on: changed and added cases run as new cases," \
         "a removed case's folder is kept but left out of the sweep's tables"
  fi
fi

# The cases to run, as ranges of table rows (1-based): every case that is
# not done with its row's parameters and these ranks, by the rule of the
# local sweep (a case whose row or --ntasks changed since it ran is run again).
ntasks=1
for ((k = 0; k < ${#opts[@]}; k++)); do
  case "${opts[$k]}" in
    --ntasks=*) ntasks=${opts[$k]#--ntasks=} ;;
    -n|--ntasks) ntasks=${opts[$((k + 1))]:-1} ;;
    -n*) ntasks=${opts[$k]#-n} ;;
  esac
done
todo=()
k=0
while IFS=$'\t' read -r _ status _; do
  k=$((k + 1))
  [ "$status" = done ] || todo+=("$k")
done < <("$post" sweep-cases "$snap" --status "$outdir" --extra "np=$ntasks")
[ "$k" -eq "$n" ] || die "could not read the status of the cases of $table in $outdir"
spec=$(printf '%s\n' "${todo[@]+"${todo[@]}"}" | awk '
  NF { if (s == "") { s = p = $1 } else if ($1 == p + 1) { p = $1 }
       else { out = out sep (s == p ? s : s "-" p); sep = ","; s = p = $1 } }
  END { if (s != "") out = out sep (s == p ? s : s "-" p); print out }')

mv -f "$snap" "$outdir/table.txt" || die "cannot write $outdir/table.txt; nothing was submitted"
{
  echo "# sweep submitted to Slurm $(date -u +%Y-%m-%dT%H:%M:%SZ)"
  echo "# command: $cmdline"
  echo "# commit: $(git -C "$repo" rev-parse HEAD 2>/dev/null || echo unknown)"
} >> "$outdir/sweep.log"

export ROCKSHED_REPO="$repo"
common=(--parsable --export=ALL "--comment=$tag")
jid=""
if [ ${#todo[@]} -gt 0 ]; then
  jid=$("$sbatch_cmd" "${common[@]}" "--array=$spec${limit:+%$limit}" \
          "--output=$outdir/slurm/%x-%A_%a.out" "${opts[@]+"${opts[@]}"}" ${after:+"--dependency=$after"} \
          "$repo/scripts/cluster/sweep_array.sbatch" "$outdir/table.txt" "$outdir") \
    || { echo "submit.sh: sbatch refused the array (above); nothing was submitted" >&2; exit 1; }
  jid=${jid%%;*}
fi
# sbatch takes the last of a repeated option: the post job's own come last
dep=()
if [ -n "$jid" ]; then dep=("--dependency=afterany:$jid"); elif [ -n "$after" ]; then dep=("--dependency=$after"); fi
if ! pid=$("$sbatch_cmd" "${common[@]}" "--output=$outdir/slurm/%x-%j.out" "${opts[@]+"${opts[@]}"}" \
             "${dep[@]+"${dep[@]}"}" --nodes=1 --ntasks=1 \
             "$repo/scripts/cluster/sweep_post.sbatch" "$outdir"); then
  echo "submit.sh: sbatch refused the post-processing job (above); array job ${jid:-none} runs:" \
       "write the tables when it has ended with scripts/rockshed-post sweep $outdir" >&2
  exit 1
fi
pid=${pid%%;*}
echo "# submitted: array job ${jid:-none} (rows ${spec:-none}), post job $pid" >> "$outdir/sweep.log"

skipped=$((n - ${#todo[@]}))
if [ -n "$jid" ]; then
  echo "submit: $n cases; $skipped done before (skipped); array job $jid: ${#todo[@]} tasks (rows $spec)"
else
  echo "submit: $n cases, all done before; nothing to run"
fi
echo "submit: post-processing job $pid (summary.csv, table2.md, figures/ when the array has ended)"
echo "watch:  squeue -j ${jid:+$jid,}$pid     tail -f $outdir/sweep.log     ls $outdir/slurm/"
echo "cancel: scancel ${jid:+$jid }$pid       resume: the same submit.sh command again"
