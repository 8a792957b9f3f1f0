#!/usr/bin/env bash
# Runs one case of a sweep table: the unit of work of scripts/sweep.sh and of
# a Slurm job array (scripts/cluster/sweep_array.sbatch). --help for usage.
set -euo pipefail
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
run_case="${ROCKSHED_RUN_CASE:-$repo/scripts/run_case.sh}"
post="$repo/scripts/rockshed-post"

usage() {
  cat <<'EOF'
usage: scripts/sweep_case.sh TABLE OUTDIR INDEX [NP]
       scripts/sweep_case.sh --help

Runs case number INDEX (1-based, in table order) of the sweep table TABLE
into OUTDIR/<case>/ with scripts/run_case.sh, on NP MPI ranks (default 1).
scripts/sweep.sh calls it for every row; a Slurm job array calls it once
per task (scripts/cluster/sweep_array.sbatch).

- A case whose folder holds DONE, run with the parameters of its row now, is
  skipped. One that ran with other parameters (the row was edited) is said
  and run again. Any other folder of the case (an interrupted or failed run)
  is removed and the case run again.
- A folder that does not look like a case folder (no run_case.log, raw/,
  FAILED or metadata.json) is never removed: the case is refused.
- Two calls on the same case at once: the second is refused.
- On failure the folder holds FAILED, whose first line is the reason.

Example:
  scripts/sweep_case.sh inputs/sweeps/validation.txt runs/validation 2

Time: one case (README.md: about half a minute per reference drop, plus about
2 minutes when its soil's bed is built first).
Exit status: 0 done or skipped, 1 the case failed, 2 refused.
EOF
}
case "${1:-}" in -h|--help|help) usage; exit 0 ;; esac
[ $# -ge 3 ] && [ $# -le 4 ] || { usage >&2; exit 2; }
table=$1 outdir=$2 index=$3 np=${4:-1}
for a in "$table" "$outdir" "$index" "$np"; do
  case "$a" in -*) echo "sweep_case.sh: '$a' looks like an option, not a TABLE, OUTDIR, INDEX or NP (--help)" >&2; exit 2 ;; esac
done
[[ "$index" =~ ^[1-9][0-9]*$ ]] || { echo "sweep_case.sh: INDEX '$index' is not a whole number >= 1" >&2; exit 2; }
[[ "$np" =~ ^[1-9][0-9]*$ ]] || { echo "sweep_case.sh: NP '$np' is not a whole number >= 1" >&2; exit 2; }
[ -d "$outdir" ] || mkdir -p "$outdir" 2>/dev/null || { echo "sweep_case.sh: cannot create the sweep folder '$outdir'" >&2; exit 2; }

line=$("$post" sweep-cases "$table" --index "$index") || exit 2
name=${line%%$'\t'*}
read -r -a args <<< "${line#*$'\t'}"
dir="$outdir/$name"
log="$outdir/sweep.log"

# one process per case: a second sweep_case.sh (or a second sweep) on it waits for nothing
mkdir -p "$outdir/.locks"
exec 7> "$outdir/.locks/$name.lock"
flock -n 7 || { echo "sweep_case.sh: case '$name' is being run by another process; refused" >&2; exit 2; }

status_line=$("$post" sweep-cases "$table" --index "$index" --status "$outdir" --extra "np=$np")
status=$(printf '%s' "$status_line" | cut -f2)
detail=$(printf '%s' "$status_line" | cut -f3)
if [ "$status" = done ]; then
  echo "skip   $name (done before)" | tee -a "$log"
  exit 0
fi
if [ "$status" = changed ]; then
  echo "rerun  $name: it ran with other parameters than its row now ($detail); its old results are replaced" | tee -a "$log"
fi
if [ -e "$dir" ]; then
  if [ ! -d "$dir" ] || { [ -n "$(ls -A "$dir")" ] && [ ! -e "$dir/run_case.log" ] && [ ! -e "$dir/raw" ] \
      && [ ! -e "$dir/FAILED" ] && [ ! -e "$dir/metadata.json" ]; }; then
    echo "sweep_case.sh: $dir exists and is not a case folder of a sweep; it was not touched, the case is refused" >&2
    exit 2
  fi
  rm -rf "$dir"
fi
mkdir -p "$dir"
# the row this case runs with, compared on the next call (a case is done only
# when it ran with its row's parameters)
printf '%s\n' "${args[@]}" "np=$np" > "$dir/sweep_row.txt"
t0=$(date +%s)
echo "start  $name" | tee -a "$log"
rc=0
# ParaView pictures cost 10-20 s a case (docs/paraview.md): only when the table has a render
# column or ROCKSHED_SWEEP_RENDER=1
case " ${args[*]} " in
  *" render="*) ;;
  *) args+=("render=${ROCKSHED_SWEEP_RENDER:-0}") ;;
esac
"$run_case" "$dir" "${args[@]}" np="$np" > "$dir/run_case.log" 2>&1 &
child=$!
# a signal to this script ends the case too (bash runs traps between commands)
trap 'kill -TERM "$child" 2>/dev/null; wait "$child" 2>/dev/null; exit 143' TERM INT HUP
wait "$child" || rc=$?
trap - TERM INT HUP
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
