#!/usr/bin/env bash
# The triaxial calibration test of the soil spheres (--help for the usage).
# The work is done by scripts/rockshed/drivers/calibration.py; this name stays the command.
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
exec "${ROCKSHED_PYTHON:-/usr/bin/python3}" "$here/rockshed-run" calibration "$@"
