#!/usr/bin/env bash
# One case of a sweep table: the unit of work of scripts/sweep.sh and of a
# Slurm job array (scripts/cluster/sweep_array.sbatch); --help for the usage.
# The work is done by scripts/rockshed/drivers/sweep.py; this name stays the command.
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
py="${ROCKSHED_PYTHON:-/usr/bin/python3}"
command -v "$py" > /dev/null || { echo "sweep_case.sh: '$py' not found (ROCKSHED_PYTHON)" >&2; exit 2; }
exec "$py" "$here/rockshed-run" sweep-case "$@"
