#!/usr/bin/env bash
# A table of calibration tests, one run_calibration.sh per row (--help for the usage).
# The work is done by scripts/rockshed/drivers/calibration.py; this name stays the command.
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
py="${ROCKSHED_PYTHON:-/usr/bin/python3}"
command -v "$py" > /dev/null || { echo "run_calibrations.sh: '$py' not found (ROCKSHED_PYTHON)" >&2; exit 2; }
exec "$py" "$here/rockshed-run" calibrations "$@"
