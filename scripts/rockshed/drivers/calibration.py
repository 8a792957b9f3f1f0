"""The triaxial calibration test of the soil spheres (scripts/run_calibration.sh)
and a table of them (scripts/run_calibrations.sh); docs/calibration.md.

One test, `main_one`, in the order it runs:
  1. `check_arguments` (case.py, params.py): every NAME=VALUE before anything
     is written;
  2. `take_folder`: OUTDIR new, empty or a calibration folder, locked;
  3. with cal_phi_target, `search_friction`: preparations of the specimen
     to cal_p0 (raw/search/) until one is within PHI_TOL of the target;
  4. inputs/calibration.lmp into OUTDIR/raw (process.py), with the
     compact_mu so chosen;
  5. the fit (rockshed/calibration.py) into OUTDIR/calibration.json, with
     the preparation's record (`preparation_record`), DONE.
A signal (INT, TERM, HUP) stops LIGGGHTS, writes FAILED and exits 130, 143
or 129. Environment as for run_case.sh (LIGGGHTS_PFC, ROCKSHED_MPIRUN,
ROCKSHED_QUIET), and CAL_FIT_STRAIN, the fit window (default 5e-5).

A table, `main_table`: every row checked first, then one test per row as a
child `rockshed-run calibration` (at most -j at once), the table of results
(rockshed/calibration.py) and provenance.json.
"""

import json
import os
import re
import signal
import subprocess
import sys
import time
import traceback
from pathlib import Path

from .. import calibration as fit
from .. import params as P
from ..paths import REPO_ROOT, git_commit, git_dirty
from . import process
from .case import check_arguments
from . import folders
from .folders import ASSIGNMENT, UNSAFE_TEXT, Failed, Refused, lock_folder, take_output_folder
from .folders import now_utc, unsafe_for_liggghts, write_done, write_failed

PROG = "run_calibration.sh"
USAGE = """usage: scripts/run_calibration.sh OUTDIR [NAME=VALUE ...]
       scripts/run_calibration.sh --help

Runs the triaxial compression test of the soil spheres (inputs/calibration.lmp)
into OUTDIR and fits its Young's modulus and Poisson's ratio
(docs/calibration.md). NAME=VALUE: the soil's [bed] parameters and the cal_*
group of inputs/defaults.lmp, plus np=N; the drop's parameters are refused
(they do nothing here).

The specimen is compressed to cal_p0 with the soil's friction, or with
compact_mu=C below it (as the bed is compacted), mu_soil then restored; with
cal_phi_target=PHI the command chooses that friction itself, by a search
over preparations (raw/search/), until the solid fraction at cal_p0 is
within 0.005 of PHI, and fails naming the reachable range when it is out of
reach (docs/calibration.md "Preparation").

Examples:
  scripts/run_calibration.sh runs/cal                      # the seed's soil
  scripts/run_calibration.sh runs/cal_mu05 mu_soil=0.5 np=2
  scripts/run_calibration.sh runs/cal_small cal_size=0.6   # a small specimen
  scripts/run_calibration.sh runs/cal_dense cal_p0=1e4 cal_phi_target=0.58

Expected time: minutes on one core for the default 1.5 m specimen (about
1950 spheres; docs/calibration.md), far less for cal_size=0.6; with
cal_phi_target, a preparation more per step of the search (3 to 10).
OUTDIR must be new, empty or a calibration folder: anything else in it is
refused, never deleted. Exit status: 0 done, 1 failed or interrupted
(OUTDIR/FAILED says why), 2 refused before anything ran.
"""

# What run_calibration.sh writes into OUTDIR: all of it is replaced by a new run.
OURS = ("raw", "DONE", "FAILED", "calibration.json")
FIT_STRAIN_DEFAULT = "5e-5"


def refuse(message, prog=PROG):
    return folders.refuse(message, prog)


# ---------------------------------------------------------------- one test

def take_folder(outdir):
    return take_output_folder(outdir, OURS, "run_calibration.sh")


def deck_vars(setup, compact_mu=None, prepare_only=False):
    """The -var words of the deck: the user's, with compact_mu replaced by
    COMPACT_MU (a number, or "off" for -1) when given, and the deck stopped
    once the specimen is at cal_p0 with PREPARE_ONLY."""
    words, given = [], setup.deck_vars
    for i in range(0, len(given), 3):
        if compact_mu is None or given[i + 1] != "compact_mu":
            words += given[i:i + 3]
    if compact_mu is not None:
        words += ["-var", "compact_mu", "-1" if compact_mu == "off" else P.deck_value(compact_mu)]
    if prepare_only:
        words += ["-var", "cal_prepare_only", "1"]
    return words


def run_deck(setup, folder, tag, words):
    """inputs/calibration.lmp in FOLDER with WORDS; its screen output (a
    failure raises Failed, naming what to change)."""
    inputs = str(P.INPUTS)
    screen = folder / f"screen.{tag}.txt"
    status = process.run_liggghts(setup.ranks, screen,
                                  ["-in", f"{inputs}/calibration.lmp", "-var", "inputs", inputs,
                                   "-var", "out", str(folder), *words,
                                   "-log", str(folder / f"log.{tag}.lammps")], cwd=folder)
    if status != 0:
        reason = process.failure_reason(screen, status)
        if "isotropic compression did not converge" in reason:
            reason += (f" (to cal_p0 = {setup.values['cal_p0']:g} Pa, within 20000 chunks of 20 steps; the "
                       "calibrations ran at 5e3 to 1e5 Pa: choose a cal_p0 nearer those, or check cal_phi_gen "
                       "and cal_size)")
        raise Failed(f"calibration failed: {reason}", screen)
    return screen


def run_test(setup, out, compact_mu=None):
    return run_deck(setup, out / "raw", "calibration", deck_vars(setup, compact_mu))


# ---------------------------------------------------------------- the preparation to a solid fraction

# cal_phi_target is met when the specimen's solid fraction at cal_p0 is
# within PHI_TOL of it (issue 25: the bed's solid fraction within 0.005).
PHI_TOL = 0.005
# preparations of the search at most, the two ends of the range included
SEARCH_RUNS = 12


def solid_fraction(screen):
    """The specimen's solid fraction at cal_p0 from the volumes of its
    spheres (the deck's ROCKSHED-PHI line)."""
    return _first_number(r"ROCKSHED-PHI: solid fraction ([-0-9.e+]*)", screen.read_text(errors="replace"),
                         float, "'ROCKSHED-PHI: solid fraction'")


def search_friction(setup, out):
    """The friction of the isotropic compression that brings the specimen
    to cal_phi_target at cal_p0: ("off" or compact_mu, the preparations run
    as [(compact_mu, solid fraction)], the reachable range or None).

    A lower friction packs denser, so the solid fraction falls with
    compact_mu from compact_mu = 0 to mu_soil (no compaction): the two ends
    are run first (the range; a target outside it by more than PHI_TOL
    fails, naming it), then regula falsi (the Illinois variant) in
    sqrt(compact_mu), in which the measured solid fraction is nearly linear
    (docs/calibration.md "Preparation"). Each preparation is a run of the
    deck to cal_p0 (cal_prepare_only) into raw/search/; the runs are
    deterministic on one rank, so the test proper repeats the chosen one."""
    target, v = setup.values["cal_phi_target"], setup.values
    folder = out / "raw" / "search"
    folder.mkdir(parents=True, exist_ok=True)
    runs = []

    def prepare(mu):
        tag = f"{len(runs) + 1:02d}_mu{'off' if mu == 'off' else P.deck_value(mu)}"
        phi = solid_fraction(run_deck(setup, folder, tag, deck_vars(setup, mu, prepare_only=True)))
        runs.append((mu, phi))
        print(f"{PROG}: preparation {len(runs)}: compact_mu = "
              f"{'off (mu_soil = ' + P.deck_value(v['mu_soil']) + ')' if mu == 'off' else P.deck_value(mu)}: "
              f"solid fraction {phi:.4f} at cal_p0 (target {target:g})", flush=True)
        return phi

    loose = prepare("off")
    if abs(loose - target) <= PHI_TOL:
        return "off", runs, None
    dense = prepare(0.0) if v["mu_soil"] > 0 else loose
    reach = (loose, dense)
    if not loose - PHI_TOL <= target <= dense + PHI_TOL:
        raise Failed(f"argument 'cal_phi_target={P.deck_value(target)}': this specimen cannot reach it: at "
                     f"cal_p0 = {v['cal_p0']:g} Pa it reaches solid fractions from {loose:.4f} (compressed with "
                     f"mu_soil = {P.deck_value(v['mu_soil'])}, no compaction) to {dense:.4f} (compact_mu = 0); "
                     f"give cal_phi_target within [{loose - PHI_TOL:.3f}, {dense + PHI_TOL:.3f}] (the range "
                     f"+- {PHI_TOL}), or 0 for no target (raw/search/ holds the two preparations)")
    if abs(dense - target) <= PHI_TOL:
        return 0.0, runs, reach
    # f(x) = phi - target at x = sqrt(compact_mu): f(a) > 0 (dense), f(b) < 0 (loose)
    a, fa = 0.0, dense - target
    b, fb = v["mu_soil"] ** 0.5, loose - target
    side = 0
    while len(runs) < SEARCH_RUNS:
        x = (a * fb - b * fa) / (fb - fa)
        # 4 significant digits: the value recorded is the value run
        mu = float(f"{x * x:.4g}")
        f = prepare(mu) - target
        if abs(f) <= PHI_TOL:
            return mu, runs, reach
        x = mu ** 0.5
        if f > 0:
            a, fa = x, f
            if side == -1:
                fb *= 0.5
            side = -1
        else:
            b, fb = x, f
            if side == 1:
                fa *= 0.5
            side = 1
    best = min(runs, key=lambda r: abs(r[1] - target))
    raise Failed(f"argument 'cal_phi_target={P.deck_value(target)}': no preparation within {PHI_TOL} of it in "
                 f"{SEARCH_RUNS} runs (the closest: compact_mu = {best[0]}, solid fraction {best[1]:.4f}; "
                 f"reachable {reach[0]:.4f} to {reach[1]:.4f}): the solid fraction of this specimen does not "
                 "fall steadily with compact_mu; a larger cal_size (more spheres) smooths it")


def preparation_record(setup, screen, chosen=None, runs=None, reach=None):
    """What calibration.json says of the preparation (nothing for the
    default, loose specimen: its calibration.json is what it was), and the
    line to print."""
    v = setup.values
    target = v["cal_phi_target"]
    if target <= 0 and not P.compaction_on(v):
        return {}, []
    mu = chosen if target > 0 else v["compact_mu"]
    phi = solid_fraction(screen)
    rec = {"compact_mu": None if mu == "off" else mu, "solid_fraction_spheres": phi}
    line = (f"calibration: prepared with compact_mu = "
            f"{'off (mu_soil)' if mu == 'off' else P.deck_value(mu)}: solid fraction {phi:.4f} at cal_p0 "
            "(from the volumes of the spheres)")
    if target > 0:
        rec.update({"phi_target": target, "phi_tolerance": PHI_TOL,
                    "search": [{"compact_mu": None if m == "off" else m, "solid_fraction_spheres": p}
                               for m, p in runs],
                    "reachable": list(reach) if reach else None})
        line += f", target {target:g} +- {PHI_TOL}, after {len(runs)} preparations"
        if abs(phi - target) > PHI_TOL:
            raise Failed(f"argument 'cal_phi_target={P.deck_value(target)}': the test's specimen reached "
                         f"{phi:.4f}, not the {runs[-1][1]:.4f} of its preparation in raw/search/ (the same "
                         "run should give the same specimen: more than one rank?)", screen)
    return {"preparation": rec}, [line]


def _first_number(pattern, text, kind, what):
    m = re.search(pattern, text)
    if not m or not m.group(1):
        raise ValueError(f"no {what} in the screen output (raw/screen.calibration.txt)")
    return kind(m.group(1))


def fit_test(setup, out, screen, extra=None):
    """The fit, in this process; its result lines. What the deck printed
    (the rate, the inertial number, the spheres) goes into calibration.json."""
    text = screen.read_text(errors="replace")
    rate = _first_number(r"strain rate ([-0-9.e+]*)", text, float, "'strain rate'")
    inertial = _first_number(r"inertial number ([-0-9.e+]*)", text, float, "'inertial number'")
    particles = _first_number(r"([0-9]*) spheres, box", text, int, "'N spheres, box'")
    given = os.environ.get("CAL_FIT_STRAIN") or FIT_STRAIN_DEFAULT
    try:
        fit_strain = float(given)
    except ValueError:
        raise ValueError(f"CAL_FIT_STRAIN (the fit window, in the environment) must be an axial strain > 0 "
                         f"such as {FIT_STRAIN_DEFAULT}, got '{given}'") from None
    # run_calibration.sh takes the window from the environment, not as an option
    return fit.fit_run(out, fit_strain, rate, setup.values["cal_p0"], inertial, particles,
                       window="CAL_FIT_STRAIN={} in the environment", extra=extra)


def run_one(setup, out, lock):
    """The test in the taken folder OUT; the exit status. The lock is
    released only after FAILED or DONE is written: a second test must not
    take the folder while this one still writes into it."""
    process.catch_signals()
    try:
        return _run_one(setup, out)
    finally:
        lock.release()


def _run_one(setup, out):
    try:
        chosen, runs, reach = None, [], None
        if setup.values["cal_phi_target"] > 0:
            chosen, runs, reach = search_friction(setup, out)
        screen = run_test(setup, out, chosen)
        extra, said = preparation_record(setup, screen, chosen, runs, reach)
        soil = setup.assignments["soil"][1]
        if soil != "seed":      # the seed's soil: calibration.json as it was
            extra["soil"] = soil
        if setup.values.get("plastic_ratio", 1) > 1:     # plastic contacts (elastic: as it was)
            extra["plastic_ratio"] = setup.values["plastic_ratio"]
        try:
            lines = fit_test(setup, out, screen, extra) + said
        except process.Interrupted:
            raise
        except Exception as e:      # noqa: BLE001 - any failure of the fit is this test's, said in FAILED
            expected = isinstance(e, (ValueError, OSError)) and str(e)
            if not expected:
                traceback.print_exc()       # a bug of the fit: where, for whoever mends it
            raise Failed(f"calibration analysis failed: {e if expected else f'{type(e).__name__}: {e}'}") from None
        for line in lines:
            print(line, flush=True)
        # a signal now must find either no DONE or all of it, never DONE and FAILED
        process.hold_signals()
        write_done(out)
        process.release_signals()
        return 0
    except process.Interrupted as sig:
        process.hold_signals()
        process.remove_forced_restarts(out / "raw")
        reason = f"interrupted (SIG{sig.name}); run the same command again to rerun the calibration"
        write_failed(out, reason)
        print(f"{PROG}: FAILED: {reason}", file=sys.stderr)
        return sig.exit_status
    except Failed as e:
        process.hold_signals()
        write_failed(out, str(e), e.log)
        print(f"{PROG}: FAILED: {e}", file=sys.stderr)
        return 1


def main_one(argv):
    argv = list(argv)
    first = argv[0] if argv else ""
    if first in ("-h", "--help", "help"):
        sys.stdout.write(USAGE)
        return 0
    if first == "":
        sys.stderr.write(USAGE)
        return 2
    try:
        if first.startswith("-"):
            raise Refused(f"unknown option '{first}' (--help; an output folder may not start with '-')")
        outdir, words = first, argv[1:]
        if ASSIGNMENT.match(outdir):
            raise Refused(f"the first argument must be the output folder, got '{outdir}'")
        if unsafe_for_liggghts(outdir):
            raise Refused(f"the output folder '{outdir}' holds {UNSAFE_TEXT}, which LIGGGHTS cannot take in a "
                          "file name")
        setup = check_arguments(words, command="calibration")
        for w in setup.warnings:
            print(f"{PROG}: warning: {w}", file=sys.stderr)
        out, lock = take_folder(outdir)
    except Refused as e:
        return refuse(e)
    return run_one(setup, out, lock)


# ---------------------------------------------------------------- a table of tests

TABLE_PROG = "run_calibrations.sh"
TABLE_USAGE = """usage: scripts/run_calibrations.sh TABLE OUTDIR [-j JOBS]
       scripts/run_calibrations.sh --help

Runs scripts/run_calibration.sh once per row of TABLE (format: the head of
inputs/calibration/cushion.txt: a line "common NAME=VALUE ...", a header
"case NAME ...", one row per test) into OUTDIR/<case>/, then writes
OUTDIR/calibration_table.md and .csv (scripts/rockshed/calibration.py):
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
"""
POLL_S = 0.1


def parse_table_options(argv):
    """(table, outdir, jobs), or an exit status (help, or refused)."""
    table = outdir = ""
    jobs = "1"
    i = 0
    while i < len(argv):
        a = argv[i]
        if a in ("-h", "--help", "help"):
            sys.stdout.write(TABLE_USAGE)
            return 0
        if a == "-j":
            if i + 1 >= len(argv):
                return refuse("-j needs a number of jobs", TABLE_PROG)
            jobs = argv[i + 1]
            i += 2
            continue
        if a.startswith("-"):
            return refuse(f"unknown option '{a}' (--help)", TABLE_PROG)
        if not table:
            table = a
        elif not outdir:
            outdir = a
        else:
            return refuse(f"unexpected argument '{a}' (--help)", TABLE_PROG)
        i += 1
    if not table or not outdir:
        sys.stderr.write(TABLE_USAGE)
        return 2
    if not Path(table).is_file():
        return refuse(f"no table '{table}'", TABLE_PROG)
    if not re.fullmatch(r"[1-9][0-9]*", jobs):
        return refuse(f"-j must be a whole number >= 1, got '{jobs}'", TABLE_PROG)
    return table, outdir, int(jobs)


def check_rows(rows):
    """Refused (after run_calibration.sh's messages, prefixed with the
    row's case) at the first row it would refuse."""
    for case, args in rows:
        prog = f"{TABLE_PROG}: {case}"
        try:
            setup = check_arguments(args, command="calibration")
        except Refused as e:
            refuse(e, prog)
            raise Refused(f"row '{case}' refused (nothing was run)") from None
        for w in setup.warnings:
            print(f"{prog}: warning: {w}", file=sys.stderr)


class Row:
    """One test of the table, run as a child rockshed-run calibration."""

    def __init__(self, outdir, case, args):
        self.case, self.args = case, args
        self.dir = Path(outdir) / case
        self.log = Path(outdir) / f"{case}.log"
        self.args_file = Path(outdir) / f"{case}.args"
        self.proc = None

    def done_before(self):
        try:
            recorded = self.args_file.read_text().rstrip("\n")
        except OSError:
            return False
        return (self.dir / "DONE").is_file() and recorded == " ".join(self.args)

    def start(self):
        try:
            (self.dir / "DONE").unlink()
        except FileNotFoundError:
            pass
        self.args_file.write_text(" ".join(self.args) + "\n")
        with open(self.log, "wb") as log:
            # this driver stops every test itself on a signal (stop_tests)
            self.proc = process.start([sys.executable, str(REPO_ROOT / "scripts" / "rockshed-run"),
                                       "calibration", str(self.dir), *self.args],
                                      stdout=log, stderr=subprocess.STDOUT)

    def result(self):
        """The line said when the test has ended; True if it succeeded."""
        if self.proc.returncode == 0:
            lines = self.log.read_text(errors="replace").splitlines()
            said = next((l for l in lines if "friction angle" in l), lines[-1] if lines else "")
            print(f"{TABLE_PROG}: {self.case}: {said}", flush=True)
            return True
        try:
            first = (self.dir / "FAILED").read_text(errors="replace").splitlines()[:1]
        except OSError:
            first = []
        print(f"{TABLE_PROG}: {self.case}: FAILED ({first[0] if first else ''})", file=sys.stderr, flush=True)
        return False


def run_rows(rows, outdir, jobs):
    """Every row's test, at most JOBS at once, in the table's order; False
    if one failed. On Interrupted every running test is stopped (each writes
    its own FAILED) before the exception goes on."""
    ok = True
    waiting = [Row(outdir, case, args) for case, args in rows]
    running = []
    try:
        while waiting or running:
            for r in [r for r in running if r.proc.poll() is not None]:
                running.remove(r)
                ok = r.result() and ok
            while waiting and len(running) < jobs:
                r = waiting.pop(0)
                if r.done_before():
                    print(f"{TABLE_PROG}: {r.case}: done before with the same parameters, skipped", flush=True)
                    continue
                running.append(r)       # before it starts: an interrupt must find it
                r.start()
            if running:
                time.sleep(POLL_S)
    except BaseException as e:
        # the tests learn the signal this driver got (their FAILED names it)
        sig = getattr(signal, f"SIG{e.name}") if isinstance(e, process.Interrupted) else signal.SIGTERM
        stop_tests([r.proc for r in running if r.proc is not None], sig)
        raise
    return ok


def stop_tests(procs, sig=signal.SIGTERM):
    """SIG to each test's driver first, so that it stops its LIGGGHTS and
    writes its FAILED itself (a LIGGGHTS ended under it first would make it
    report a failure, not the interrupt); what is left after its own grace
    is stopped here, tree and all."""
    for proc in procs:
        try:
            os.kill(proc.pid, sig)
        except ProcessLookupError:
            pass
    deadline = time.monotonic() + process.GRACE_S + 5.0
    for proc in procs:
        try:
            proc.wait(timeout=max(0.0, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            pass
    for proc in procs:
        process.stop_tree(proc)


def write_provenance(path, table, command, outdir):
    """What ran, for the record next to the results: no path of this machine
    (the folder becomes OUTDIR, the checkout's own paths relative ones; a
    table outside the checkout by its name: its text is stored too)."""
    root = str(REPO_ROOT.resolve()) + "/"
    tpath = str(Path(table).resolve())
    command = command.replace(outdir, "OUTDIR").replace(table, tpath[len(root):] if tpath.startswith(root)
                                                        else Path(table).name).replace(root, "")
    with open(path, "w") as fh:
        json.dump({"command": command, "table": Path(table).read_text(),
                   "git_commit": git_commit() or "unknown",
                   "git_dirty": bool(git_dirty()),
                   "finished": now_utc()}, fh, indent=1)


def main_table(argv):
    argv = list(argv)
    command = "scripts/run_calibrations.sh " + " ".join(argv)
    parsed = parse_table_options(argv)
    if isinstance(parsed, int):
        return parsed
    table, outdir, jobs = parsed
    try:
        try:
            rows = fit.read_rows(table)
        except (OSError, ValueError) as e:
            raise Refused(str(e)) from None
        if not rows:
            raise Refused(f"{table} has no rows")
        check_rows(rows)
        try:
            Path(outdir).mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise Refused(f"cannot create '{outdir}' ({e.strerror})") from None
        # one command at a time in OUTDIR (issue 28, case 9: two tables on one
        # OUTDIR ran the same tests into the same folders), held to the end
        lock = lock_folder(outdir, TABLE_PROG)
    except Refused as e:
        return refuse(e, TABLE_PROG)
    try:
        return _run_table(table, outdir, jobs, rows, command)
    finally:
        lock.release()


def _run_table(table, outdir, jobs, rows, command):
    process.catch_signals()
    try:
        ok = run_rows(rows, outdir, jobs)
    except process.Interrupted as sig:
        process.hold_signals()
        print(f"{TABLE_PROG}: interrupted (SIG{sig.name}); the tests that ran were stopped (FAILED in their "
              "folders); run the same command again to go on", file=sys.stderr)
        return sig.exit_status
    process.release_signals()
    try:
        if fit.table(table, outdir, prog=TABLE_PROG) != 0:
            ok = False
    except Exception as e:      # noqa: BLE001 - a table that cannot be made fails the command, said
        print(f"{TABLE_PROG}: the table of results failed: {e}", file=sys.stderr)
        ok = False
    try:
        write_provenance(Path(outdir) / "provenance.json", table, command, outdir)
    except Exception as e:      # noqa: BLE001 - as for the table
        print(f"{TABLE_PROG}: provenance.json failed: {e}", file=sys.stderr)
        ok = False
    if ok:
        print(f"{TABLE_PROG}: {len(rows)} tests done: {outdir}/calibration_table.md")
        return 0
    print(f"{TABLE_PROG}: some tests failed (FAILED in their folders); the table lists the others",
          file=sys.stderr)
    return 1
