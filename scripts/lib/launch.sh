# Sourced by scripts/run_case.sh and scripts/run_calibration.sh: where the
# project's tools are, and how LIGGGHTS is started. One place, so that both
# entry points launch LIGGGHTS the same way.
#
# Environment: LIGGGHTS_PFC (default <repo>/build/liggghts-pfc),
# ROCKSHED_PYTHON (default /usr/bin/python3), ROCKSHED_MPIRUN (default mpirun;
# may carry options, e.g. "mpirun --hostfile hosts" for several nodes),
# ROCKSHED_QUIET (1 = no progress lines on stdout).
# Expects $here (the scripts/ folder) to be set.
repo="$(cd "$here/.." && pwd)"
inputs="$repo/inputs"
PY="${ROCKSHED_PYTHON:-/usr/bin/python3}"
LMP="${LIGGGHTS_PFC:-$repo/build/liggghts-pfc}"
MPIRUN="${ROCKSHED_MPIRUN:-mpirun}"

# run_lmp NP SCREENFILE ARGS... : LIGGGHTS on NP ranks; stdout line-buffered
# into SCREENFILE, so that an error of a single rank (MPI_Abort) is kept.
# The progress lines of fix progress ("Progress ...", at most one every 10 s)
# are also relayed to stdout as they come, unless ROCKSHED_QUIET=1.
run_lmp() {
  local n="$1" screen="$2"
  shift 2
  local cmd=("$LMP")
  if [ "$n" -gt 1 ]; then
    local extra=() launcher
    [ "$(id -u)" = "0" ] && extra+=(--allow-run-as-root)
    [ "$n" -gt "$(nproc 2>/dev/null || echo 1)" ] && extra+=(--oversubscribe)
    read -r -a launcher <<< "$MPIRUN"
    cmd=("${launcher[@]}" "${extra[@]}" -np "$n" "$LMP")
  fi
  if [ "${ROCKSHED_QUIET:-0}" = "1" ]; then
    stdbuf -oL -eL "${cmd[@]}" -echo none "$@" > "$screen" 2>&1
    return
  fi
  stdbuf -oL -eL "${cmd[@]}" -echo none "$@" 2>&1 | tee "$screen" | grep --line-buffered '^Progress '
  return "${PIPESTATUS[0]}"
}
