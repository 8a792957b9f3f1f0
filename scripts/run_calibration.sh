#!/usr/bin/env bash
# The triaxial calibration test of the soil spheres (--help for the usage).
# The work is done by scripts/rockshed/drivers/calibration.py; this name stays the command.
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
py="${ROCKSHED_PYTHON:-/usr/bin/python3}"
command -v "$py" > /dev/null || { echo "run_calibration.sh: '$py' not found (ROCKSHED_PYTHON)" >&2; exit 2; }
exec "$py" "$here/rockshed-run" calibration "$@"
