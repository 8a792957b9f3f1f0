#!/usr/bin/env bash
# The sink's step benchmark (issue 24; a benchmark, not a test: about 25
# minutes of one core here, docs/scene.md "The sink").
#
#   tests/benchmarks/sink_step/run.sh OUTDIR [-j JOBS] [TABLE]
#
# Runs the cases of TABLE (default: cases.txt next to this script) with
# scripts/sweep.sh into OUTDIR, then `rockshed-post sink-step OUTDIR` writes
# OUTDIR/sink_step.csv and .md: per case, the measures of the impact and
# of the rest, their difference from the case of the same packing at the
# impact's step to the end (dt_fraction_sink = 0), the spread of those
# over the packings, and the drop's steps and wall time.
# The beds come from ROCKSHED_BED_CACHE when it is set (a cache of settled
# beds, docs/run-outputs.md), else are built into OUTDIR/beds.
# JOBS (default 1) cases at once; the wall times are only as good as the
# machine is quiet.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/../sweep_benchmark.sh"
sweep_benchmark "${BASH_SOURCE[0]}" 1 env sink-step "$@"
