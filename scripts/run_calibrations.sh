#!/usr/bin/env bash
# A table of calibration tests, one run_calibration.sh per row (--help for the usage).
# The work is done by scripts/rockshed/drivers/calibration.py; this name stays the command.
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
exec "${ROCKSHED_PYTHON:-/usr/bin/python3}" "$here/rockshed-run" calibrations "$@"
