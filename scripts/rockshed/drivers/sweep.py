"""Sweeps: one case of a sweep table, a whole table, the shipped study
(scripts/sweep_case.sh, scripts/sweep.sh, scripts/run_study.sh).

  main_case   one row of a table into OUTDIR/<case>/: the unit of work, the
              same for sweep.sh and for a Slurm array task
              (scripts/cluster/sweep_array.sbatch), so that the skip, retry
              and failure rules are the same on both;
  main_sweep  every row checked first, then up to JOBS main_case children at
              once, progress lines, the sweep tables (rockshed-post sweep),
              the verdict;
  main_study  main_sweep over inputs/sweeps/*.txt, then each sweep's report.

The table is read by rockshed.sweeptable (the one reader of the format); the
case itself is ROCKSHED_RUN_CASE (default scripts/run_case.sh), always a
child, so that a stand-in can take its place in the tests.
"""

import contextlib
import os
import re
import signal
import subprocess
import sys
import time
import traceback
from pathlib import Path

from ..errors import NO_SPACE, InputFileError
from ..paths import REPO_ROOT, git_commit
from . import process
from .folders import UNSAFE_TEXT, Lock, Refused, lock_folder, low_on_space, now_utc, remove_entry, unsafe_for_liggghts

SCRIPTS = REPO_ROOT / "scripts"
ROCKSHED_RUN = SCRIPTS / "rockshed-run"
SWEEPS = REPO_ROOT / "inputs" / "sweeps"
STOP_WAIT_S = 20.0      # what the running cases get to stop their LIGGGHTS and write FAILED


def run_case_command():
    return os.environ.get("ROCKSHED_RUN_CASE") or str(SCRIPTS / "run_case.sh")


def whole_number(text):
    """The shell's ^[1-9][0-9]*$: no sign, no blank, no leading zero."""
    return re.fullmatch(r"[1-9][0-9]*", text) is not None


def read_cases(table, index=None):
    """The cases of TABLE (only number INDEX when given), or None after the
    message rockshed-post sweep-cases prints for a table it cannot use."""
    from ..sweeptable import select_cases
    try:
        return select_cases(table, index)
    except InputFileError as e:
        print(f"rockshed-post: error: {e}", file=sys.stderr)
        return None
    except UnicodeDecodeError as e:
        print(f"rockshed-post: error: a file is not UTF-8 text (byte 0x{e.object[e.start]:02x} at "
              f"offset {e.start})", file=sys.stderr)
        return None


def tee(log, line):
    """A line on stdout and at the end of the sweep's log (tee -a)."""
    try:
        print(line, flush=True)
    except OSError:
        pass        # stdout gone (a closed terminal): the log still says it
    try:
        with open(log, "a") as fh:
            fh.write(line + "\n")
    except OSError as e:
        # a full disk: the line was said on stdout; the log's loss is said too
        with contextlib.suppress(OSError):
            print(f"sweep: could not append to {log}: {e.strerror}", file=sys.stderr, flush=True)


def recorded_reason(folder):
    """The first line of FOLDER/FAILED; when it is empty or missing, what
    can still be told: a full disk, or that no reason was recorded."""
    said = first_line(Path(folder) / "FAILED", "").strip()
    if said:
        return said
    if low_on_space(folder):
        return f"{NO_SPACE} ({folder}): the case could not record why it failed"
    return "no reason recorded (FAILED is empty or missing)"


def case_failure_reason(folder, rc):
    """Why the case of the sweep in FOLDER failed (run_case.sh's exit status
    RC): FAILED's first line; if a full disk left it empty, run_case.sh's
    own words in run_case.log ('FAILED: ...', 'No space left on device'), or
    the disk found full now; else the exit status. Never empty."""
    d = Path(folder)
    said = first_line(d / "FAILED", "").strip()
    if said:
        return said
    try:
        lines = (d / "run_case.log").read_text(errors="replace").splitlines()
    except OSError:
        lines = []
    told = [m.group(1).strip() for m in (re.match(r"\S+: FAILED: (.+)", l) for l in lines) if m]
    told = told or [l.strip() for l in lines if NO_SPACE in l]
    if told and told[-1]:
        return told[-1]
    if low_on_space(d):
        return (f"{NO_SPACE} ({d}): the case could not record why it failed; free space and run the sweep "
                "again (the case is run again)")
    return f"run_case.sh exited with status {rc} (see run_case.log)"


def first_line(path, missing):
    try:
        with open(path, errors="replace") as fh:
            return fh.readline().rstrip("\n")
    except OSError:
        return missing


def line_buffered():
    # children write to the same stdout: our lines must be out before theirs
    with contextlib.suppress(AttributeError, ValueError):
        sys.stdout.reconfigure(line_buffering=True)


# ---------------------------------------------------------------- one case

CASE_USAGE = """usage: scripts/sweep_case.sh TABLE OUTDIR INDEX [NP]
       scripts/sweep_case.sh --help

Runs case number INDEX (1-based, in table order) of the sweep table TABLE
into OUTDIR/<case>/ with scripts/run_case.sh, on NP MPI ranks (default 1).
scripts/sweep.sh calls it for every row; a Slurm job array calls it once
per task (scripts/cluster/sweep_array.sbatch).

- A case whose folder holds DONE, run with the parameters of its row now, is
  skipped. One that ran with other parameters (the row was edited) is said
  and run again. Any other folder of the case (an interrupted or failed run)
  is removed and the case run again.
- A folder that does not look like a case folder (no sweep_row.txt, run_case.log, raw/,
  FAILED or metadata.json) is never removed: the case is refused.
- Two calls on the same case at once: the second is refused.
- On failure the folder holds FAILED, whose first line is the reason.

Example:
  scripts/sweep_case.sh inputs/sweeps/validation.txt runs/validation 2

Time: one case (README.md: about half a minute per reference drop, plus about
2 minutes when its soil's bed is built first).
Exit status: 0 done or skipped, 1 the case failed, 2 refused.
"""
CASE_MARKS = ("run_case.log", "raw", "FAILED", "metadata.json", "sweep_row.txt")   # what makes a folder a case's (sweep_row.txt: written first)
EXIT_CASE_INTERRUPTED = 143     # sweep_case.sh's trap said 143 for INT, TERM and HUP alike


def is_case_folder(d):
    if not d.is_dir():
        return False
    return not any(d.iterdir()) or any((d / m).exists() for m in CASE_MARKS)


def main_case(argv):
    """scripts/sweep_case.sh TABLE OUTDIR INDEX [NP]."""
    line_buffered()
    if argv[:1] and argv[0] in ("-h", "--help", "help"):
        sys.stdout.write(CASE_USAGE)
        return 0
    if not 3 <= len(argv) <= 4:
        sys.stderr.write(CASE_USAGE)
        return 2
    table, outdir, index = argv[:3]
    np_ = argv[3] if len(argv) == 4 else "1"
    for a in (table, outdir, index, np_):
        if a.startswith("-"):
            print(f"sweep_case.sh: '{a}' looks like an option, not a TABLE, OUTDIR, INDEX or NP (--help)",
                  file=sys.stderr)
            return 2
    if not whole_number(index):
        print(f"sweep_case.sh: INDEX '{index}' is not a whole number >= 1", file=sys.stderr)
        return 2
    if not whole_number(np_):
        print(f"sweep_case.sh: NP '{np_}' is not a whole number >= 1", file=sys.stderr)
        return 2
    out = Path(outdir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError:
        pass
    if not out.is_dir():
        print(f"sweep_case.sh: cannot create the sweep folder '{outdir}'", file=sys.stderr)
        return 2
    cases = read_cases(table, int(index))
    if cases is None:
        return 2
    case = cases[0]
    previous = {s: signal.getsignal(s) for s in process.SIGNALS}
    process.catch_signals()
    try:
        return CaseOfSweep(table, out, case, np_).run()
    except process.Interrupted:
        return EXIT_CASE_INTERRUPTED
    finally:
        for s, h in previous.items():
            signal.signal(s, h)


class CaseOfSweep:
    """One row of a table in its folder OUTDIR/<case>/, under the case's lock."""

    def __init__(self, table, out, case, np_):
        self.table, self.out, self.case, self.np = table, out, case, np_
        self.name = case.name
        self.dir = out / case.name
        self.log = out / "sweep.log"
        self.started = False

    def run(self):
        # One process per case: a second sweep_case.sh (or a second sweep) on
        # it waits for nothing. An flock, so that a killed one leaves no lock.
        locks = self.out / ".locks"
        try:
            locks.mkdir(exist_ok=True)
            lock = Lock(locks / f"{self.name}.lock")
        except OSError as e:
            print(f"sweep_case.sh: cannot write the lock {locks / (self.name + '.lock')} ({e.strerror})",
                  file=sys.stderr)
            return 2
        try:
            if not lock.try_acquire():
                print(f"sweep_case.sh: case '{self.name}' is being run by another process; refused",
                      file=sys.stderr)
                return 2
            try:
                return self.run_locked()
            except process.Interrupted as sig:
                self.record_interrupt(sig)
                raise
        finally:
            # released only once the case's tree has been stopped (supervise
            # stops it before Interrupted reaches here)
            lock.release()

    def run_locked(self):
        from ..sweeptable import case_status
        status, detail = case_status(self.out, self.case, [f"np={self.np}"])
        if status == "done":
            tee(self.log, f"skip   {self.name} (done before)")
            return 0
        if status == "changed":
            tee(self.log, f"rerun  {self.name}: it ran with other parameters than its row now ({detail}); "
                          "its old results are replaced")
        d = self.dir
        if os.path.lexists(d):
            if not is_case_folder(d):
                print(f"sweep_case.sh: {d} exists and is not a case folder of a sweep; it was not touched, "
                      "the case is refused", file=sys.stderr)
                return 2
            # An orphan run_case.sh of a killed sweep_case.sh still holds the
            # folder (case.py's lock): removing it under that run would mix two runs.
            if d.is_dir() and not d.is_symlink():
                held = Lock(d, folder=True)
                free = held.try_acquire()
                held.release()
                if not free:
                    print(f"sweep_case.sh: case '{self.name}': a run_case.sh still runs in {d}; refused",
                          file=sys.stderr)
                    return 2
            try:
                remove_entry(d)
            except OSError as e:
                print(f"sweep_case.sh: cannot remove {d} ({e.strerror})", file=sys.stderr)
                return 1
        d.mkdir(parents=True)
        self.started = True
        args = self.case.arguments()
        # the row this case runs with, compared on the next call (a case is
        # done only when it ran with its row's parameters)
        try:
            (d / "sweep_row.txt").write_text("".join(f"{a}\n" for a in args + [f"np={self.np}"]))
        except OSError as e:
            # a full disk before the case could start: said, and recorded if it can be
            reason = f"{e.strerror} ({d / 'sweep_row.txt'}): the case was not started"
            with contextlib.suppress(OSError):
                (d / "FAILED").write_text(reason + "\n")
            tee(self.log, f"FAILED {self.name}: {reason}")
            return 1
        t0 = int(time.time())
        tee(self.log, f"start  {self.name}")
        # ParaView pictures cost 10-20 s a case (docs/paraview.md): only when
        # the table has a render column or ROCKSHED_SWEEP_RENDER=1
        if not any(a.startswith("render=") for a in args):
            args.append(f"render={os.environ.get('ROCKSHED_SWEEP_RENDER') or '0'}")
        rc = self.run_case(args)
        if rc == 0 and (d / "DONE").is_file():
            tee(self.log, f"done   {self.name} ({int(time.time()) - t0} s)")
            return 0
        # run_case.sh writes FAILED with its reason; a case stopped from
        # outside has none, and a full disk may have left it empty: the
        # reason is recorded here (issue 28, case 19)
        reason = case_failure_reason(d, rc)
        if not first_line(d / "FAILED", "").strip():
            try:
                (d / "FAILED").write_text(reason + "\n")
            except OSError:
                pass            # still full: the log and stdout say it
        with contextlib.suppress(FileNotFoundError):
            (d / "DONE").unlink()
        tee(self.log, f"FAILED {self.name}: {reason}")
        return 1

    def run_case(self, args):
        """run_case.sh DIR ARGS np=NP in a session of its own, its output in
        run_case.log; its exit status as the shell gives it."""
        cmd = [run_case_command(), str(self.dir), *args, f"np={self.np}"]
        with open(self.dir / "run_case.log", "wb") as log:
            try:
                return process.supervise(cmd, stdout=log, stderr=subprocess.STDOUT)
            except OSError as e:
                # the shell's words and statuses for a command it cannot run
                log.write(f"sweep_case.sh: {cmd[0]}: {e.strerror}\n".encode())
                return 126 if isinstance(e, PermissionError) else 127

    def record_interrupt(self, sig):
        """A case stopped by a signal to this driver: its folder says so (the
        case writes FAILED itself when it can; a stand-in or a case killed
        before it could did not), and so does the sweep's log."""
        d = self.dir
        if not self.started or not d.is_dir() or (d / "DONE").exists():
            return
        try:
            if not (d / "FAILED").exists():
                (d / "FAILED").write_text(f"interrupted (SIG{sig.name}) while run_case.sh ran (see run_case.log); "
                                          "the next sweep over this folder runs the case again\n")
            tee(self.log, f"FAILED {self.name}: {first_line(d / 'FAILED', '')}")
        except OSError:
            pass


# ---------------------------------------------------------------- a table

SWEEP_USAGE = """usage: scripts/sweep.sh TABLE OUTDIR [-j JOBS] [--np RANKS] [--quiet]
       scripts/sweep.sh --help

Runs one scripts/run_case.sh case per row of the sweep table TABLE
(docs/sweeps.md: a header naming run_case.sh parameters, one case per row;
inputs/sweeps/ holds the shipped ones) into OUTDIR/<case>/, then writes
OUTDIR/summary.csv, Table 2 (table2.md, table2.csv) and the influence plots.

  -j JOBS      cases run at once (default 1)
  --np RANKS   MPI ranks of each case (default 1)
  --quiet      no progress lines (the final verdict is still printed);
               sets ROCKSHED_QUIET=1 for the cases
  --check      only check the table (every row, as below), run nothing
  --help       this text

Every row is checked before anything runs. Cases whose folder holds DONE
and that ran with their row's parameters are skipped, so an interrupted
sweep resumes where it stopped; a case whose row was edited since it ran is
said and run again; an unfinished case is run again. A failed case is
recorded (FAILED in its folder) and the others go on. One sweep at a time
in OUTDIR: a second one is refused. A sweep never deletes a folder that is
not one of its case folders, and refuses an OUTDIR that holds other files.
The rows are read from OUTDIR/table.txt, a copy of TABLE made when the
sweep starts: TABLE may be edited while it runs. A resume with an edited
TABLE lists what changed (by case name) and runs the changed and added rows.

Examples:
  scripts/sweep.sh inputs/sweeps/validation.txt runs/validation -j 2
  scripts/sweep.sh my_heights.txt runs/heights --np 2 --quiet

Expected times: the sum of the cases' (README.md: about half a minute per
reference drop on one core, plus about 2 minutes for each new soil's bed)
divided by the jobs when the cores allow; the shipped sweeps' times are in
docs/sweeps.md. While it runs it prints cases finished out of the total,
failures so far and the estimated time left.
Exit status: 0 all done, 1 a case failed or the sweep was interrupted,
2 refused before anything ran.
"""
EXIT_SWEEP_INTERRUPTED = 130    # sweep.sh said 130 for INT, TERM and HUP alike


class StopFlag:
    """INT, TERM and HUP noted, not raised: the sweep loop decides where it
    stops, so that no case is ever started without being known (a raise
    inside Popen could leave one running unseen). The first signal wins."""

    def __init__(self):
        self.name = None
        self.previous = {}

    def __enter__(self):
        for s in process.SIGNALS:
            self.previous[s] = signal.signal(s, self.note)
        return self

    def note(self, signum, _frame):
        if self.name is None:
            self.name = process.SIGNALS[signum]

    def restore(self):
        for s, h in self.previous.items():
            signal.signal(s, h)
        self.previous = {}

    def __exit__(self, *exc):
        self.restore()
        return False


def human(s):
    """Seconds -> 'about 3 min'."""
    if s < 90:
        return f"about {s} s"
    if s < 5400:
        return f"about {(s + 30) // 60} min"
    return f"about {s // 3600} h {(s % 3600 + 30) // 60} min"


def parse_sweep_options(argv, quiet):
    """(table, outdir, jobs, np, quiet, check_only); 'help' for the usage."""
    table = outdir = ""
    jobs, np_, check_only = "1", "1", False
    i = 0
    while i < len(argv):
        a = argv[i]
        if a == "-j":
            if i + 1 >= len(argv):
                raise Refused("-j needs a number of jobs")
            jobs, i = argv[i + 1], i + 2
            continue
        if a == "--np":
            if i + 1 >= len(argv):
                raise Refused("--np needs a number of MPI ranks")
            np_, i = argv[i + 1], i + 2
            continue
        i += 1
        if a.startswith("-j"):
            jobs = a[2:]
        elif a.startswith("--np="):
            np_ = a[5:]
        elif a in ("-q", "--quiet"):
            quiet = True
        elif a == "--check":
            # only the checks of the table, for scripts/cluster/submit.sh (exit 0: accepted)
            check_only = True
        elif a in ("-h", "--help", "help"):
            return "help"
        elif a.startswith("-"):
            raise Refused(f"unknown option '{a}' (options: -j JOBS, --np RANKS, --quiet, --check, --help)")
        elif not table:
            table = a
        elif not outdir:
            outdir = a
        else:
            raise Refused(f"unexpected argument '{a}' (usage: sweep.sh TABLE OUTDIR [-j JOBS] [--np RANKS] "
                          "[--quiet])")
    return table, outdir, jobs, np_, quiet, check_only


def check_rows(table, cases, np_, stop):
    """Every row through ROCKSHED_RUN_CASE --check (a few at once: each asks
    LIGGGHTS its version); True if all were accepted. The refusals are said
    in table order."""
    run_case = run_case_command()
    width = max(1, min(8, os.cpu_count() or 1))
    started, results, nxt = [], {}, 0
    while (nxt < len(cases) or started) and stop.name is None:
        while nxt < len(cases) and len(started) < width:
            cmd = [run_case, "--check", *cases[nxt].arguments(), f"np={np_}"]
            try:
                p = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                     stderr=subprocess.PIPE)
            except OSError as e:
                results[nxt] = (127, f"cannot run {run_case} ({e.strerror})")
            else:
                started.append((nxt, p))
            nxt += 1
        if started:
            i, p = started.pop(0)
            err = p.communicate()[1]
            results[i] = (p.returncode, err.decode(errors="replace"))
    for _, p in started:        # a signal came: what still checks is not waited for
        p.kill()
        p.wait()
    if stop.name is not None:
        return None
    ok = True
    for i, case in enumerate(cases):
        rc, msg = results[i]
        if rc != 0:
            print(f"sweep.sh: {table}: case '{case.name}': {msg.rstrip(chr(10))}", file=sys.stderr)
            ok = False
    return ok


def main_sweep(argv):
    """scripts/sweep.sh TABLE OUTDIR [-j JOBS] [--np RANKS] [--quiet] [--check]."""
    line_buffered()
    with StopFlag() as stop:
        try:
            return Sweep(stop).main(argv)
        except Refused as e:
            print(f"sweep.sh: {e}", file=sys.stderr)
            return 2


class Sweep:
    def __init__(self, stop):
        self.stop = stop
        self.running = []           # Popen of the sweep_case children
        self.total = self.skipped = self.finished = self.failures = 0
        self.quiet = False

    def say(self, text):
        if not self.quiet:
            print(text, flush=True)

    def main(self, argv):
        parsed = parse_sweep_options(argv, os.environ.get("ROCKSHED_QUIET", "0") == "1")
        if parsed == "help":
            sys.stdout.write(SWEEP_USAGE)
            return 0
        table, outdir, jobs, np_, self.quiet, check_only = parsed
        if not table or not outdir:
            sys.stderr.write(SWEEP_USAGE)
            return 2
        if self.quiet:
            os.environ["ROCKSHED_QUIET"] = "1"
        if not whole_number(jobs):
            raise Refused(f"-j: '{jobs}' is not a whole number >= 1")
        if not whole_number(np_):
            raise Refused(f"--np: '{np_}' is not a whole number >= 1")
        if not os.path.isfile(table):
            raise Refused(f"no sweep table '{table}'")
        table = os.path.join(os.path.abspath(os.path.dirname(table)), os.path.basename(table))
        if unsafe_for_liggghts(outdir):
            raise Refused(f"OUTDIR '{outdir}' holds {UNSAFE_TEXT}, which LIGGGHTS cannot take in a file name")
        if os.path.exists(outdir) and not os.path.isdir(outdir):
            raise Refused(f"OUTDIR '{outdir}' exists and is not a folder")

        # 1. The whole table is read and every case checked before anything runs.
        cases = read_cases(table)
        if cases is None:
            return 2
        accepted = check_rows(table, cases, np_, self.stop)
        if accepted is None:
            print("sweep.sh: interrupted while checking the table; nothing was run", file=sys.stderr)
            return EXIT_SWEEP_INTERRUPTED
        if not accepted:
            raise Refused("the table was refused; nothing was run")
        if check_only:
            return 0

        out = self.take_outdir(outdir)
        # the lock of every command with an OUTDIR (folders.lock_folder): a
        # second sweep (a "resume" while the first still runs) would remove
        # the first one's running cases
        lock = lock_folder(out, "sweep.sh", "wait for it to end (or stop it) before resuming")
        try:
            snapshot = self.take_snapshot(table, out, cases)
            return self.run(table, snapshot, out, cases, int(jobs), np_)
        finally:
            lock.release()

    def take_snapshot(self, table, out, cases):
        """OUTDIR/table.txt: the rows this sweep runs, copied from TABLE now;
        every case of the sweep reads its row from it by number, so that an
        edit of TABLE while the sweep runs changes nothing of it (issue 28:
        the cases shifted by one). On a resume, what differs from the earlier
        run's snapshot is said; the table as it is now becomes the snapshot
        (its changed and new rows run as new cases: docs/sweeps.md)."""
        from ..sweeptable import SNAPSHOT, read_table, table_changes
        snap = out / SNAPSHOT
        try:
            with open(table, "rb") as fh:
                data = fh.read()
        except OSError as e:
            raise Refused(f"cannot read the sweep table {table} ({e.strerror}); nothing was run") from None
        if snap.is_file() and not os.path.samefile(snap, table):
            try:
                old = read_table(snap)
            except (InputFileError, UnicodeDecodeError):
                old = None
            changes = (["the earlier snapshot cannot be read: every case is compared with its own "
                        "folder's sweep_row.txt"] if old is None else table_changes(old, cases))
            if changes:
                text = (f"sweep.sh: {table} differs from {snap}, the copy the earlier run of this sweep "
                        f"ran from:\n" + "".join(f"  {c}\n" for c in changes)
                        + "sweep.sh: the table as it is now is the sweep from here on: changed and added "
                          "cases run as new cases, a removed case's folder is kept but left out of the "
                          "sweep's tables, the unchanged cases that are done are skipped")
                self.say(text)
                with contextlib.suppress(OSError), open(out / "sweep.log", "a") as fh:
                    fh.write("# table changed since the earlier run:\n"
                             + "".join(f"#   {c}\n" for c in changes))
        if not (snap.is_file() and os.path.samefile(snap, table)):
            tmp = out / f".{SNAPSHOT}.{os.getpid()}"
            try:
                tmp.write_bytes(data)
                os.replace(tmp, snap)
            except OSError as e:
                with contextlib.suppress(OSError):
                    tmp.unlink()
                raise Refused(f"cannot copy the sweep table {table} to {snap} ({e.strerror}), which the cases "
                              "read their rows from; free space there and run the same command again "
                              "(nothing was run)") from None
        # the table may have been edited between its checks and the copy:
        # the copy is what runs, so it must be what was checked
        now = read_cases(str(snap))
        if now is None or [(c.name, c.arguments()) for c in now] != [(c.name, c.arguments()) for c in cases]:
            raise Refused(f"{table} was edited while sweep.sh checked it; run the same command again "
                          "(nothing was run)")
        return snap

    def take_outdir(self, outdir):
        """OUTDIR, new, empty or a sweep folder; created; absolute."""
        d = Path(outdir)
        # An OUTDIR that holds anything but a sweep's files is not ours to fill.
        if d.is_dir() and any(d.iterdir()) and not os.path.lexists(d / "sweep.log") \
                and not os.path.lexists(d / "table.txt"):
            raise Refused(f"OUTDIR '{outdir}' is not empty and is not a sweep folder (no sweep.log or table.txt); "
                          "give a new or empty folder (nothing was touched)")
        try:
            d.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise Refused(f"cannot create OUTDIR '{outdir}' ({e.strerror})") from None
        out = Path(os.path.abspath(d))
        if not os.access(out, os.W_OK):
            raise Refused(f"OUTDIR {out} is not writable")
        return out

    def run(self, table, snapshot, out, cases, jobs, np_):
        log = out / "sweep.log"
        start = time.time()
        commit = git_commit() or "unknown"
        with open(log, "a") as fh:
            fh.write(f"# sweep started {now_utc()}\n"
                     f"# command: {SCRIPTS / 'sweep.sh'} {table} {out} -j {jobs} --np {np_}\n"
                     f"# commit: {commit}\n")

        # 2. JOBS cases at a time. A Ctrl-C or a kill stops the running cases
        # too (with everything they started); their folders have no DONE, so
        # the next call runs them again.
        from ..sweeptable import case_status
        self.total = len(cases)
        self.t_run = int(time.time())
        # cases already done with their row's parameters are skipped here,
        # so that they do not count in the rate of the time left
        done_before = [case_status(out, c, [f"np={np_}"])[0] == "done" for c in cases]
        for i, case in enumerate(cases):
            if self.stop.name:
                break
            if done_before[i]:
                tee(log, f"skip   {case.name} (done before)")
                self.skipped += 1
                continue
            while len(self.running) >= jobs and not self.stop.name:
                self.reap()
            if self.stop.name:
                break
            cmd = [sys.executable, str(ROCKSHED_RUN), "sweep-case", str(snapshot), str(out), str(i + 1), np_]
            # a Ctrl-C reaches this driver, which stops the cases in order
            # (each its LIGGGHTS first, then FAILED)
            self.running.append(process.start(cmd))
        if self.skipped > 0 and not self.stop.name:
            self.progress()
        while self.running and not self.stop.name:
            self.reap()
        if self.stop.name:
            return self.interrupted(log, start)
        # from here on a signal ends the sweep as it did the Bash one: nothing
        # runs that would be left behind
        self.stop.restore()

        # 3. Sweep-level tables and figures, then the verdict.
        failed = [c.name for c in cases if not (out / c.name / "DONE").is_file()]
        post_rc = post_sweep(out, log)
        with open(log, "a") as fh:
            fh.write(f"# sweep ended after {int(time.time() - start)} s\n")
        print()
        print(f"sweep: {len(cases)} cases, {len(cases) - len(failed)} done, {len(failed)} failed")
        for name in failed:
            print(f"  failed: {name}: {recorded_reason(out / name)}")
        if post_rc != 0:
            print(f"sweep: the sweep tables could not be written (see {log})", file=sys.stderr)
        else:
            print(f"sweep: tables and figures in {out} (summary.csv, table2.md, figures/)")
        return 0 if not failed and post_rc == 0 else 1

    def progress(self):
        done_now = self.skipped + self.finished
        left = self.total - done_now
        elapsed = int(time.time()) - self.t_run
        if left == 0:
            eta = "none left"
        elif self.finished > 0:
            eta = f"{human(elapsed * left // self.finished)} left"
        else:
            eta = "time left not known yet"
        self.say(f"sweep: {done_now} of {self.total} cases finished ({self.skipped} done before), "
                 f"{self.failures} failed, {eta}")

    def reap(self):
        """Wait for one case to end and count it (returns early on a signal)."""
        while not self.stop.name:
            for p in self.running:
                if p.poll() is not None:
                    self.running.remove(p)
                    self.finished += 1
                    if p.returncode != 0:
                        self.failures += 1
                    self.progress()
                    return
            time.sleep(0.1)

    def interrupted(self, log, start):
        try:
            print("sweep.sh: interrupted; run the same command again to resume", file=sys.stderr, flush=True)
        except OSError:
            pass
        # each case first, so that it stops its LIGGGHTS and records
        # "interrupted" (docs/run-outputs.md, Guarantees); what is left after
        # STOP_WAIT_S is killed
        for p in self.running:
            with contextlib.suppress(ProcessLookupError):
                p.send_signal(signal.SIGTERM)
        deadline = time.monotonic() + STOP_WAIT_S
        while time.monotonic() < deadline and any(p.poll() is None for p in self.running):
            time.sleep(0.1)
        for p in self.running:
            process.stop_tree(p, grace=0)
        with open(log, "a") as fh:
            fh.write(f"# sweep interrupted after {int(time.time() - start)} s\n")
        return EXIT_SWEEP_INTERRUPTED


def post_sweep(out, log):
    """rockshed-post sweep OUTDIR, its output at the end of LOG; its status."""
    from ..cli import main as post_main
    with open(log, "a") as fh, contextlib.redirect_stdout(fh), contextlib.redirect_stderr(fh):
        try:
            return post_main(["sweep", str(out)])
        except SystemExit as e:
            return e.code if isinstance(e.code, int) else 1
        except Exception:      # noqa: BLE001 - a bug of the post-processing is said in the log, the sweep says where
            traceback.print_exc()
            return 1


# ---------------------------------------------------------------- the study

STUDY_USAGE = """usage: scripts/run_study.sh OUTDIR [-j JOBS] [--np RANKS] [--quiet] [SWEEP ...]
       scripts/run_study.sh --help

Runs every shipped sweep of inputs/sweeps/ (every table there: validation,
stiffness, friction, friction_rebuilt, damping, repeatability, rolling,
labiouse, shapes, cube_resolution, gravel, gravel_candidates, plastic), each with scripts/sweep.sh into
OUTDIR/<sweep>/, then writes a report of each (scripts/rockshed-post report).

  SWEEP        names of inputs/sweeps/*.txt to run (default: all of them)
  -j JOBS      cases run at once (default 1)
  --np RANKS   MPI ranks of each case (default 1)
  --quiet      no progress lines from the sweeps
  --help       this text

Examples:
  scripts/run_study.sh runs/study -j 2                 # the whole study
  scripts/run_study.sh runs/study -j 2 validation      # one sweep of it

Expected time: several hours with -j 2 on 2 cores, labiouse's 85 cases the
most of it (docs/sweeps.md, "The shipped sweeps", gives each sweep's wall
time). Resumable like
sweep.sh: run the same command again after an interruption.
Exit status: 0 all done, 1 a case of a sweep failed, 2 refused.
"""


def main_study(argv):
    """scripts/run_study.sh OUTDIR [-j JOBS] [--np RANKS] [--quiet] [SWEEP ...]."""
    line_buffered()

    def die(message):
        print(f"run_study.sh: {message}", file=sys.stderr)
        return 2

    outdir, options, sweeps = "", [], []
    i = 0
    while i < len(argv):
        a = argv[i]
        i += 1
        if a in ("-h", "--help", "help"):
            sys.stdout.write(STUDY_USAGE)
            return 0
        if a in ("-j", "--np"):
            if i >= len(argv):
                return die(f"{a} needs a value")
            options += [a, argv[i]]
            i += 1
        elif a in ("-q", "--quiet"):
            options.append("--quiet")
        elif a.startswith("-"):
            return die(f"unknown option '{a}' (options: -j JOBS, --np RANKS, --quiet, --help)")
        elif not outdir:
            outdir = a
        else:
            sweeps.append(a)
    if not outdir:
        sys.stderr.write(STUDY_USAGE)
        return 2
    shipped = sorted(p.stem for p in SWEEPS.glob("*.txt"))
    sweeps = sweeps or shipped
    for s in sweeps:
        if not (SWEEPS / f"{s}.txt").is_file():
            return die(f"no sweep '{s}' in inputs/sweeps/ (there are: {''.join(n + ' ' for n in shipped)})")

    from ..cli import main as post_main
    status = 0
    for s in sweeps:
        print(f"== sweep {s}")
        rc = main_sweep([str(SWEEPS / f"{s}.txt"), f"{outdir}/{s}", *options])
        if rc == 2:                 # refused: nothing of it ran
            return 2
        if rc == EXIT_SWEEP_INTERRUPTED:
            return EXIT_SWEEP_INTERRUPTED       # interrupted: stop the study too
        if rc != 0:
            status = 1
        try:
            if post_main(["report", f"{outdir}/{s}"]) != 0:
                status = 1
        except SystemExit as e:
            status = status or (1 if e.code else 0)
        except Exception:      # noqa: BLE001 - one sweep's report must not lose the others'
            traceback.print_exc()
            status = 1
    return status
