#!/bin/bash
# A sweep on a Slurm cluster: one array task per row of the table, each
# running scripts/sweep_case.sh (the same unit of work as scripts/sweep.sh).
# Submit from the repository's top folder (Slurm runs a copy of this script,
# so the repository is found as $SLURM_SUBMIT_DIR, or $ROCKSHED_REPO):
#
#   n=$(scripts/rockshed-post sweep-cases TABLE | wc -l)
#   jid=$(sbatch --parsable --array=1-$n scripts/cluster/sweep_array.sbatch TABLE OUTDIR)
#   sbatch --dependency=afterany:$jid --wrap "scripts/rockshed-post sweep OUTDIR"
#
# Resubmitting the same array resumes the sweep (finished cases are skipped).
# Each task gets --ntasks MPI ranks; run_case.sh starts them with mpirun,
# which takes the ranks and hosts of the Slurm allocation. Check the table
# first with `scripts/sweep.sh` semantics: `run_case.sh --check NAME=VALUE ...`.
# OUTDIR and the bed cache must be on a file system shared by the nodes; the
# bed cache lock uses flock, which some NFS setups do not honour: build the
# beds once beforehand (one case per soil) if in doubt.
#
# Not tested here (no cluster is available to this project): the script is
# only checked for syntax by the tests.
#SBATCH --job-name=rockshed-sweep
#SBATCH --ntasks=2
#SBATCH --time=02:00:00
#SBATCH --output=rockshed-sweep-%A_%a.out
set -euo pipefail
[ $# -eq 2 ] || { echo "usage: sbatch --array=1-N $0 TABLE OUTDIR" >&2; exit 2; }
repo=${ROCKSHED_REPO:-${SLURM_SUBMIT_DIR:?submit from the repository or set ROCKSHED_REPO}}
mkdir -p "$2"
exec "$repo/scripts/sweep_case.sh" "$1" "$2" "${SLURM_ARRAY_TASK_ID:?not a Slurm array task}" \
  "${SLURM_NTASKS:-1}"
