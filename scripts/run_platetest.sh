#!/usr/bin/env bash
# The plate-load test on the cushion (--help for the usage).
# The work is done by scripts/rockshed/drivers/platetest.py; this name stays the command.
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
py="${ROCKSHED_PYTHON:-/usr/bin/python3}"
command -v "$py" > /dev/null || { echo "run_platetest.sh: '$py' not found (ROCKSHED_PYTHON)" >&2; exit 2; }
exec "$py" "$here/rockshed-run" platetest "$@"
