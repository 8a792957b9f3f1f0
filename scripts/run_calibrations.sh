#!/usr/bin/env bash
# Runs a table of calibration tests (scripts/run_calibrations.sh --help).
set -uo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
PY="${ROCKSHED_PYTHON:-/usr/bin/python3}"

usage() {
  cat <<'TXT'
usage: scripts/run_calibrations.sh TABLE OUTDIR [-j JOBS]
       scripts/run_calibrations.sh --help

Runs scripts/run_calibration.sh once per row of TABLE (format: the head of
inputs/calibration/cushion.txt: a line "common NAME=VALUE ...", a header
"case NAME ...", one row per test) into OUTDIR/<case>/, then writes
OUTDIR/calibration_table.md and .csv (scripts/lib/calibration.py --table):
E, nu, the friction angles, the solid fraction and the inertial numbers of
every test, with the commit and the LIGGGHTS version.

  -j JOBS   tests run at once (default 1; each test runs on one core)

Every row is checked before anything runs (run_calibration.sh's own checks).
A test whose folder holds DONE is skipped when it ran with the same
parameters (OUTDIR/<case>.args), else run again; a failed test is recorded
(FAILED in its folder) and the others go on. Each test's terminal output is
in OUTDIR/<case>.log.
Expected time: 2 to 4 minutes per row of cushion.txt on one core.
Exit status: 0 all done, 1 a test failed, 2 refused before anything ran.
TXT
}
die() { echo "run_calibrations.sh: $*" >&2; exit 2; }
command_line="scripts/run_calibrations.sh $*"
table="" outdir="" jobs=1
while [ $# -gt 0 ]; do
  case "$1" in
    -h|--help|help) usage; exit 0 ;;
    -j) [ $# -ge 2 ] || die "-j needs a number of jobs"; jobs=$2; shift 2 ;;
    -*) die "unknown option '$1' (--help)" ;;
    *) if [ -z "$table" ]; then table=$1; elif [ -z "$outdir" ]; then outdir=$1; else die "unexpected argument '$1' (--help)"; fi; shift ;;
  esac
done
[ -n "$table" ] && [ -n "$outdir" ] || { usage >&2; exit 2; }
[ -f "$table" ] || die "no table '$table'"
[[ "$jobs" =~ ^[1-9][0-9]*$ ]] || die "-j must be a whole number >= 1, got '$jobs'"

# rows as: case<TAB>NAME=VALUE ... (common parameters first, a row's own win)
rows="$("$PY" "$here/lib/calibration.py" --rows "$table")" || exit 2
[ -n "$rows" ] || die "$table has no rows"
# every row checked before anything runs
while IFS=$'\t' read -r case args; do
  # shellcheck disable=SC2086
  "$PY" "$here/lib/rockshed_case.py" validate --command calibration --prog "run_calibrations.sh: $case" -- $args >/dev/null \
    || die "row '$case' refused (nothing was run)"
done <<< "$rows"
mkdir -p "$outdir" || die "cannot create '$outdir'"

failed=0
run_row() {
  local case=$1 args=$2 dir="$outdir/$1" log="$outdir/$1.log"
  if [ -f "$dir/DONE" ] && [ "$(cat "$outdir/$case.args" 2>/dev/null)" = "$args" ]; then
    echo "run_calibrations.sh: $case: done before with the same parameters, skipped"; return 0
  fi
  rm -f "$dir/DONE"
  printf '%s\n' "$args" > "$outdir/$case.args"
  # shellcheck disable=SC2086
  if "$here/run_calibration.sh" "$dir" $args > "$log" 2>&1; then
    echo "run_calibrations.sh: $case: $(grep -m1 'friction angle' "$log" || tail -n 1 "$log")"
  else
    echo "run_calibrations.sh: $case: FAILED ($(head -n 1 "$dir/FAILED" 2>/dev/null))" >&2; return 1
  fi
}
n=0
while IFS=$'\t' read -r case args; do
  while [ "$(jobs -rp | wc -l)" -ge "$jobs" ]; do wait -n || failed=1; done
  run_row "$case" "$args" &
  n=$((n + 1))
done <<< "$rows"
while [ "$(jobs -rp | wc -l)" -gt 0 ]; do wait -n || failed=1; done
"$PY" "$here/lib/calibration.py" --table "$table" "$outdir" || failed=1
# what ran, for the record next to the results
"$PY" - "$outdir/provenance.json" "$table" "$here/.." "$command_line" "$outdir" <<'PYEOF' || failed=1
import datetime, json, subprocess, sys
from pathlib import Path
out, table, repo, command, outdir = sys.argv[1:6]
# no path of this machine: the folder becomes OUTDIR, the checkout's own paths relative ones
# (a table outside the checkout by its name: its text is stored below)
root = str(Path(repo).resolve()) + "/"
tpath = str(Path(table).resolve())
command = command.replace(outdir, "OUTDIR").replace(table, tpath[len(root):] if tpath.startswith(root)
                                                    else Path(table).name).replace(root, "")
def git(*a):
    return subprocess.run(["git", "-C", repo, *a], capture_output=True, text=True).stdout.strip()
json.dump({"command": command, "table": Path(table).read_text(),
           "git_commit": git("rev-parse", "HEAD") or "unknown",
           "git_dirty": bool(git("status", "--porcelain", "--untracked-files=no")),
           "finished": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")},
          open(out, "w"), indent=1)
PYEOF
[ "$failed" -eq 0 ] && echo "run_calibrations.sh: $n tests done: $outdir/calibration_table.md" \
  || echo "run_calibrations.sh: some tests failed (FAILED in their folders); the table lists the others" >&2
exit "$failed"
