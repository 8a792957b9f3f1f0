#!/bin/bash
# A sweep on a Slurm cluster: one array task per case of the table, each
# running scripts/sweep_case.sh (the same unit of work as scripts/sweep.sh,
# with its skip, retry and failure rules). Submit it with
#
#   scripts/cluster/submit.sh TABLE OUTDIR [SBATCH OPTIONS ...]
#
# which checks the table, submits this array over the cases not yet done and
# the post-processing job (sweep_post.sbatch) after it (docs/sweeps.md, "On a
# cluster"). By hand: sbatch --array=1-N sweep_array.sbatch TABLE OUTDIR, N the
# number of cases (scripts/rockshed-post sweep-cases TABLE | wc -l), from the
# repository's top folder or with ROCKSHED_REPO set (Slurm runs a copy of this
# script, so the repository is not found from the script's own path).
#
# Each task gets --ntasks MPI ranks for its case (np): run_case.sh starts them
# with mpirun, which takes the ranks and hosts of the task's allocation. One
# rank per case is the default: a sweep is many cases, and cases side by side
# use the cores better than ranks within a case (docs/sweeps.md, "Toward
# scale"). OUTDIR and the bed cache must be on a file system every node sees.
#SBATCH --job-name=rockshed-sweep
#SBATCH --ntasks=1
#SBATCH --time=02:00:00
#SBATCH --output=rockshed-sweep-%A_%a.out
set -euo pipefail
[ $# -eq 2 ] || { echo "usage: sbatch --array=1-N $0 TABLE OUTDIR" >&2; exit 2; }
repo=${ROCKSHED_REPO:-${SLURM_SUBMIT_DIR:?submit from the repository or set ROCKSHED_REPO}}
mkdir -p "$2"
exec "$repo/scripts/sweep_case.sh" "$1" "$2" "${SLURM_ARRAY_TASK_ID:?not a Slurm array task}" \
  "${SLURM_NTASKS:-1}"
