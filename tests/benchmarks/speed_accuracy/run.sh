#!/usr/bin/env bash
# Speed against accuracy benchmark (issue 6; a benchmark, not a test: it
# took 10 minutes of two cores here, docs/speed-accuracy.md).
#
#   tests/benchmarks/speed_accuracy/run.sh OUTDIR [-j JOBS] [TABLE]
#
# Runs the cases of TABLE (default: cases.txt next to this script) with
# scripts/sweep.sh into OUTDIR, with a bed cache of its own (OUTDIR/beds), so
# that every bed is built, and timed, in this one session. Then
# `rockshed-post speed-accuracy OUTDIR` writes OUTDIR/speed_accuracy.csv,
# .md and .png: wall time as a ratio to the reference cases of the same
# session, and the error of peak slab load, peak block force and maximum
# penetration against the converged cases (dt 0.02 x critical), with the
# spread over the packings. docs/speed-accuracy.md explains the numbers.
#
# JOBS (default 2) cases run at once. Run it on an otherwise idle machine:
# the wall-time ratios are only as good as the machine is quiet.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/../sweep_benchmark.sh"
sweep_benchmark "${BASH_SOURCE[0]}" 2 own speed-accuracy "$@"
