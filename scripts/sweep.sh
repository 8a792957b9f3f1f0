#!/usr/bin/env bash
# A parametric sweep: one run_case.sh case per row of a table (--help for the
# usage; docs/sweeps.md for the rules). The work is done by
# scripts/rockshed/drivers/sweep.py; this name stays the command.
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
py="${ROCKSHED_PYTHON:-/usr/bin/python3}"
command -v "$py" > /dev/null || { echo "sweep.sh: '$py' not found (ROCKSHED_PYTHON)" >&2; exit 2; }
exec "$py" "$here/rockshed-run" sweep "$@"
