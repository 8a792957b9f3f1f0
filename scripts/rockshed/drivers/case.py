"""One drop case, from its arguments to DONE (scripts/run_case.sh).

The order it runs, one function each below:
  1. `check_arguments`: every NAME=VALUE against inputs/defaults.lmp
     (params.py) before anything is written; --check prints the plan;
  2. `take_folder`: the output folder (new, empty, or an unfinished case of
     run_case.sh; a second run_case.sh on it is refused);
  3. the settled bed, reused or built (bedcache.py);
  4. the drop, inputs/drop.lmp, into OUTDIR/raw (process.py);
  5. metadata.json (metadata.py), the post-processing (rockshed-post run),
     the ParaView pictures (render.py), DONE, the end line.
A signal (INT, TERM, HUP) at any stage stops what runs, writes FAILED with
the stage and exits 130, 143 or 129. Exit status: 0 done, 1 failed or
interrupted, 2 refused before anything ran.
"""

import json
import math
import os
import sys
import time
from pathlib import Path

from .. import params as P
from ..paths import REPO_ROOT
from . import process
from .bedcache import BedFailed, SettledBed, cache_folder, check_bed
from .folders import ASSIGNMENT, UNSAFE_TEXT, Failed, Refused, claim, foreign_entries, os_error_text
from .folders import low_on_space, unsafe_for_liggghts
from .folders import write_done, write_failed
from .metadata import drop_soil_given, end_line, write_metadata

PROG = "run_case.sh"
USAGE = """usage: scripts/run_case.sh [--quiet] OUTDIR [NAME=VALUE ...]
       scripts/run_case.sh --check [NAME=VALUE ...]
       scripts/run_case.sh --help

Runs one drop case into the folder OUTDIR: the settled soil bed (built once
per soil and cached), the block's drop, the post-processing. NAME=VALUE
overrides a default of inputs/defaults.lmp (every name, its range and unit
are listed there); np=N runs on N MPI ranks; preset=NAME applies a line of
inputs/presets.txt (reference, fast, small, converged); soil=NAME one of
inputs/soils.txt (seed, the default, or gravel).

  --check   check the arguments and print what would run (the parameters
            changed, the ranks, whether the bed is cached or will be built);
            nothing is run or written; exit 0 if accepted, 2 if not
  --quiet   no progress lines (errors and warnings still go to stderr, the
            result line still to stdout); sets ROCKSHED_QUIET=1 for LIGGGHTS
  --help    this text

Examples:
  scripts/run_case.sh runs/reference h=10        # the reference case
  scripts/run_case.sh runs/h4 h=4 preset=fast    # a cheaper case
  scripts/run_case.sh --check h=4 np=2           # what would run, nothing runs

Expected times (one core, README.md): the reference bed is built once per
soil in about half a minute; a drop of the reference block from 10 m runs to rest
in about 12 s on the reference packing, longer on a packing where the block
creeps longer (t_max=0.1 stops it after the impact, in a few seconds); the
ParaView pictures take 10-20 s (render=0 skips them); a cached bed is read
in seconds. preset=fast is several times cheaper (docs/speed-accuracy.md).

OUTDIR must be new, empty, or a case folder of run_case.sh that did not
finish (a folder with DONE is refused; anything else in it is refused, never
deleted). Progress and the result line go to stdout, errors and warnings
to stderr. Exit status: 0 done, 1 the case failed or was interrupted
(OUTDIR/FAILED says why), 2 refused before anything ran.
Environment: LIGGGHTS_PFC, ROCKSHED_BED_CACHE, ROCKSHED_PYTHON,
ROCKSHED_MPIRUN (e.g. "mpirun --hostfile hosts"), ROCKSHED_QUIET=1.
"""
SHORT_USAGE = "usage: scripts/run_case.sh OUTDIR [NAME=VALUE ...] (--help for more)"

# What run_case.sh writes into OUTDIR (processed/: the post-processing's
# tables; sweep_row.txt: the sweep's row the case runs with; report.*:
# rockshed-post report; render.err: left by older versions). Anything else
# is foreign.
OURS = {"raw", "FAILED", "metadata.json", "summary.json", "processed", "figures", "post.log", "run_case.log",
        "render.err", "sweep_row.txt", "report.md", "report.html"}
# What a new run of the case replaces.
REPLACED = ("raw", "FAILED", "metadata.json", "summary.json", "processed", "figures", "post.log")
# The first file a case writes (raw/ is made and this put in it before
# anything else), so that a folder is known for a case's own: REPLACED is
# deleted only beside FAILED, metadata.json or a raw/ holding one of TRACES
# (the marker, or the drop's screen and log of a case of an older version).
MARKER = ".run_case"
TRACES = (MARKER, "screen.drop.txt", "log.drop.lammps")


def case_trace(out):
    """Whether OUT holds a trace that only run_case.sh writes."""
    out = Path(out)
    return ((out / "FAILED").is_file() or (out / "metadata.json").is_file()
            or any((out / "raw" / n).exists() for n in TRACES))


def say(text):
    """A progress line (stdout; none with --quiet)."""
    if not process.quiet():
        print(f"{PROG}: {text}", flush=True)


def warn(text):
    print(f"{PROG}: warning: {text}", file=sys.stderr, flush=True)


# ---------------------------------------------------------------- 1. the arguments

class Setup:
    """A case's arguments once accepted: the assignments and values
    (params.py), the ranks, the LIGGGHTS -var words, the bed key."""

    def __init__(self, words, command="drop"):
        self.assignments = P.parse_assignments(words)
        self.values = P.case_parameters(self.assignments)
        errors, self.warnings = P.check_together(self.values, self.assignments, command)
        errors += P.measurement_errors(self.values, command)
        if errors:
            raise P.ParameterError("\n".join(errors))
        self.words = list(words)
        self.ranks = int(self.assignments.get("np", (1, "1"))[0])
        # overrides given by the user, plus the seed of the size classes, which
        # params derives from seed (bed.lmp and calibration.lmp read it)
        self.deck_vars = []
        defaults = P.read_defaults()
        for name, (v, _) in self.assignments.items():
            # a file parameter (block_clump) is read here, not by the decks
            if name not in P.RUN_CONTROL and defaults.get(name, {}).get("range") != "file":
                self.deck_vars += ["-var", name, P.deck_value(v)]
        self.deck_vars += ["-var", "seed_psd", P.deck_value(self.values["seed_psd"])]

    def bed_key(self, lig_version):
        return P.bed_key(self.values, lig_version)


def check_arguments(words, command="drop"):
    """Setup of WORDS, or Refused with params.py's messages."""
    try:
        return Setup(words, command)
    except P.ParameterError as e:
        raise Refused(str(e)) from None


def print_plan(setup, key, cache):
    """What run_case.sh OUTDIR ARGS would run, in words (run_case.sh --check)."""
    a, values, np_ = setup.assignments, setup.values, setup.ranks
    changed = [f"{n}={t}" for n, (v, t) in a.items() if n not in P.RUN_CONTROL]
    print("run_case.sh --check: the arguments are accepted; a case with them would run:")
    print(f"  preset      {a['preset'][1]}" + ("" if a["preset"][1] == "reference" else " (inputs/presets.txt)"))
    print(f"  soil        {a['soil'][1]}" + (" (the seed's, the defaults)" if a["soil"][1] == "seed"
                                              else " (inputs/soils.txt)"))
    print(f"  changed     {' '.join(changed) if changed else 'nothing (the defaults of inputs/defaults.lmp)'}")
    print(f"  ranks       {np_}" + (" (serial, no mpirun)" if np_ == 1 else " MPI ranks (mpirun)"))
    bed = Path(cache) / key
    soil = ", ".join(f"{n}={P.deck_value(values[n])}" for n in ("L", "thickness", "r_min", "r_max", "seed"))
    if not check_bed(bed, key):
        st = json.loads((bed / "bed.json").read_text()).get("stats", {})
        print(f"  bed         cached: {bed} ({st.get('particles', '?')} spheres), reused "
              "(reading it takes seconds)")
    else:
        print(f"  bed         not cached: built first into {bed} ({soil}); the reference bed takes "
              "about a minute on one core (README.md)")
    drop_soil = [f"{n}={P.deck_value(values[n])}" for n in drop_soil_given(values)]
    if drop_soil:
        print(f"  soil        during the drop {', '.join(drop_soil)}: the bed is brought back to rest under "
              "them before the release (docs/scene.md, 'Drop-only soil properties')")
    v0 = math.sqrt(2.0 * values["g"] * values["h"])
    if values["block_shape"] == "sphere":
        block = f"block {values['block_mass']:g} kg, R = {values['block_radius']:g} m"
    else:
        from ..block_shapes import block_body
        body = block_body(**P.body_arguments(values))
        block = (f"block a {values['block_shape']} of {len(body.radii)} spheres, {body.mass:g} kg, "
                 f"{values['block_orientation']} first (a rigid body, docs/scene.md \"Shaped blocks\")")
    angle = f" at {values['impact_angle']:g} deg from the vertical" if values["impact_angle"] else ""
    print(f"  drop        h = {values['h']:g} m (v0 = {v0:.3g} m/s{angle}), {block}; until rest or t_max = "
          f"{values['t_max']:g} s")
    snaps, vtk, series = P.output_estimate(values)
    vtk_text = (f"VTK on ({snaps} snapshots, about {P.human_bytes(vtk)})" if values["vtk"] == 1 else "VTK off")
    print(f"  outputs     a row every {values['out_dt'] * 1e3:g} ms (at most {P.human_bytes(series)}), slab maps "
          f"every {values['slab_dt'] * 1e3:g} ms up to {values['slab_tmax'] * 1e3:g} ms, {vtk_text} "
          "(docs/run-outputs.md)")


# ---------------------------------------------------------------- 2. the output folder

def take_folder(outdir):
    """The absolute output folder, created, checked and locked (the Lock
    is returned with it): never delete what is not ours."""
    out = Path(outdir)
    if out.exists() and not out.is_dir():
        raise Refused(f"the output folder '{outdir}' exists and is not a folder")
    if (out / "DONE").exists():
        raise Refused(f"{outdir} already holds a finished case (DONE); remove the folder to run it again")
    if out.is_dir():
        foreign = foreign_entries(out, OURS)
        if foreign:
            raise Refused(f"the output folder {outdir} holds files that run_case.sh did not write "
                          f"({' '.join(foreign[:5])}); give a new or empty folder (nothing was deleted)")
        # names of ours without a trace of a case (a user's raw/, figures/,
        # summary.json): not ours to delete
        present = [n for n in REPLACED if (out / n).exists() or (out / n).is_symlink()]
        if present and not case_trace(out):
            raise Refused(f"the output folder {outdir} holds {' '.join(present[:5])} but no trace of a case of "
                          f"run_case.sh (FAILED, metadata.json or raw/{MARKER}), so they are not its to replace; "
                          "give a new or empty folder (nothing was deleted)")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise Refused(f"cannot create the output folder '{outdir}' ({e.strerror})") from None
    out = out.resolve()
    probe = out / ".run_case.write_test"
    try:
        probe.touch()
        probe.unlink()
    except OSError:
        raise Refused(f"the output folder {out} is not writable") from None
    lock = claim(out, REPLACED, "run_case.sh")
    try:
        (out / "raw" / MARKER).write_text("raw/ and its folder are those of a case of scripts/run_case.sh\n")
    except OSError as e:
        lock.release()
        raise Refused(f"cannot write into the output folder {out} ({e.strerror})") from None
    return out, lock


# ---------------------------------------------------------------- 4. the drop

BODY_FILE = "block_body.lmp"


def write_body(setup, raw):
    """A body's include deck (block_shape cube or clump) in raw/, from
    rockshed.block_shapes; the -var words that give it to drop.lmp."""
    v = setup.values
    if v["block_shape"] == "sphere":
        return []
    import numpy as np
    from ..block_shapes import block_body
    body = block_body(**P.body_arguments(v))
    given = " ".join(f"{n}={t}" for n, (_, t) in setup.assignments.items() if n.startswith("block_"))
    (raw / BODY_FILE).write_text(body.include(header=f"the block of this case: {given}"))
    eig = sorted(float(x) for x in np.linalg.eigvalsh(body.inertia()))
    say(f"block: {v['block_shape']} of {len(body.radii)} spheres, {body.mass:.6g} kg, principal inertia "
        f"{eig[0]:.4g} {eig[1]:.4g} {eig[2]:.4g} kg m^2, reach {body.reach:.3g} m (raw/{BODY_FILE})")
    return ["-var", "block_body", str(raw / BODY_FILE)]


def run_drop(setup, out, bed):
    raw = out / "raw"
    inputs = str(P.INPUTS)
    screen = raw / "screen.drop.txt"
    body = write_body(setup, raw)
    status = process.run_liggghts(setup.ranks, screen,
                                  ["-in", f"{inputs}/drop.lmp", "-var", "inputs", inputs, "-var", "out", str(raw),
                                   "-var", "bed", str(bed / "bed.restart"), *setup.deck_vars, *body,
                                   "-log", str(raw / "log.drop.lammps")], cwd=raw)
    if status != 0:
        reason = process.failure_reason(screen, status)
        # LIGGGHTS does not check its writes: on a full disk it aborts on what it misreads
        if low_on_space(raw) and "No space left" not in reason:
            reason = f"No space left on device ({out}): {reason}; free space and run the same command again"
        if any(s in reason for s in ("read_restart", "restart file", "Did not assign all atoms")):
            reason += f" (reading the cached bed {bed}; remove it to have it built again)"
        if "unstable" in reason and "energy put in" in reason:
            reason += (f" (the stop of blowup = {setup.values['blowup']:g} x the energy put in"
                       + ("; raise blowup to its default 3 if it was lowered" if setup.values["blowup"] < 3 else "")
                       + ")")
        raise Failed(f"drop failed: {reason}", screen)
    if "ROCKSHED-END" not in screen.read_text(errors="replace"):
        raise Failed("drop ended without its end line (ROCKSHED-END)", screen)


# ---------------------------------------------------------------- 5. after the drop

def post_process(out):
    """summary.json, figures/ and the ParaView files (rockshed-post run),
    its output in post.log; raises Failed with its first error."""
    import contextlib
    import traceback
    from ..cli import main as post_main
    say("post-processing (summary.json, figures/)")
    with open(out / "post.log", "w") as log, contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
        try:
            status = post_main(["run", str(out)])
        except Exception:      # noqa: BLE001 - a bug of the post-processing is this case's failure, said in full
            traceback.print_exc()
            status = 1
    if status != 0:
        text = (out / "post.log").read_text(errors="replace")
        first = next((l for l in text.splitlines() if "error" in l.lower()), f"scripts/rockshed-post run {out}")
        raise Failed(f"post-processing failed: {first}", out / "post.log")


def render_pictures(out, values):
    """The ParaView pictures (render=1, docs/paraview.md): a case does not
    fail for want of them, it says so."""
    if int(values.get("render", 0)) != 1:
        return
    if not (out / "raw" / "vtk").is_dir():
        warn("no ParaView figures: the case has no VTK snapshots (vtk=0)")
        return
    from .render import render_case
    say("rendering the force chains with ParaView (render=0 to skip)")
    t0 = time.monotonic()
    messages = []
    if render_case(out, messages.append) == 0:
        say(f"ParaView figures in {out / 'figures'} ({time.monotonic() - t0:.3f} s)")
    else:
        warn(f"no ParaView figures: {messages[-1] if messages else 'ParaView failed'}")


# ---------------------------------------------------------------- the whole case

def main(argv):
    t_start = time.monotonic()
    check, words = False, []
    for arg in argv:
        if arg in ("-h", "--help", "help"):
            sys.stdout.write(USAGE)
            return 0
        if arg in ("-q", "--quiet"):
            os.environ["ROCKSHED_QUIET"] = "1"
        elif arg == "--check":
            check = True
        elif arg.startswith("-"):
            return refuse(f"unknown option '{arg}' (options: --check, --quiet, --help; an output folder may not "
                          "start with '-')")
        else:
            words.append(arg)
    cache = cache_folder()
    if cache.is_dir():
        cache = cache.resolve()
    try:
        if check:
            setup = check_arguments(words)
            for w in setup.warnings:
                warn(w)
            print_plan(setup, setup.bed_key(process.liggghts_version()), cache)
            return 0
        if not words:
            raise Refused("no output folder given")
        outdir, words = words[0], words[1:]
        if outdir == "":
            raise Refused("the output folder is an empty word ('')")
        if ASSIGNMENT.match(outdir):
            raise Refused(f"the first argument must be the output folder, got '{outdir}' (a NAME=VALUE; for a "
                          f"folder of that name write ./{outdir})")
        for what, path in (("the output folder", outdir), ("the repository path", REPO_ROOT),
                           ("the bed cache (ROCKSHED_BED_CACHE)", cache)):
            if unsafe_for_liggghts(path):
                raise Refused(f"{what} '{path}' holds {UNSAFE_TEXT}, which LIGGGHTS cannot take in a file name; "
                              "choose another")
        for tool, env in ((sys.executable, "ROCKSHED_PYTHON"), (process.liggghts_executable(), "LIGGGHTS_PFC")):
            if not process.usable_executable(tool):
                print(f"{PROG}: '{tool}' not found or not executable ({env}; build with cmake -S . -B build && "
                      "cmake --build build)", file=sys.stderr)
                return 2
        setup = check_arguments(words)      # refused before asking LIGGGHTS its version (a second)
        lig_version = process.liggghts_version()
        key = setup.bed_key(lig_version)
        for w in setup.warnings:
            warn(w)
        out, folder_lock = take_folder(outdir)
    except Refused as e:
        return refuse(str(e))
    return Case(setup, out, cache, key, lig_version, t_start).run(folder_lock)


def refuse(message):
    for line in str(message).splitlines():
        print(f"{PROG}: {line}", file=sys.stderr)
    print(f"{PROG}: {SHORT_USAGE}", file=sys.stderr)
    return 2


class Case:
    """A case whose arguments and folder are accepted: its stages, and what
    an interrupt at each of them leaves."""

    def __init__(self, setup, out, cache, key, lig_version, t_start):
        self.setup, self.out, self.cache, self.key = setup, out, cache, key
        self.lig_version, self.t_start = lig_version, t_start
        self.stage = "checking the arguments"
        self.bed = None

    def set_stage(self, text):
        self.stage = text

    def run(self, folder_lock):
        process.catch_signals()
        try:
            return self.outcome()
        finally:
            # released only once FAILED or DONE is written: a second run_case.sh
            # on the folder must not start before this one has said how it ended
            folder_lock.release()

    def outcome(self):
        """The exit status of the stages, with FAILED written when they fail."""
        try:
            self.stages()
        except process.Interrupted as sig:
            note = ""
            if self.bed is not None and self.bed.discard_build():
                note = "; the bed being built was discarded, nothing was cached"
            self.record_failure(f"interrupted (SIG{sig.name}) while {self.stage}{note}; run the same command "
                                "again to rerun the case")
            print(f"{PROG}: interrupted (SIG{sig.name}) while {self.stage}; {self.out}/FAILED records it",
                  file=sys.stderr)
            return sig.exit_status
        except (Failed, BedFailed) as e:
            process.hold_signals()
            self.record_failure(str(e), e.log)
            print(f"{PROG}: FAILED: {e}", file=sys.stderr)
            if e.log is not None:
                print(f"{PROG}: see {e.log}" if Path(e.log).is_file() else f"{PROG}: ({e.log} was not written)",
                      file=sys.stderr)
            return 1
        except OSError as e:
            # a full disk, a folder removed under the case: the system's words, no traceback
            process.hold_signals()
            if self.bed is not None:
                self.bed.discard_build()
            reason = f"{os_error_text(e)} while {self.stage}"
            self.record_failure(reason)
            print(f"{PROG}: FAILED: {reason}", file=sys.stderr)
            return 1
        except Exception as e:      # noqa: BLE001 - a bug: the case still says how it ended
            import traceback
            traceback.print_exc()
            self.record_failure(f"internal error while {self.stage}: {type(e).__name__}: {e} (the traceback is "
                                "on stderr; please report it)")
            print(f"{PROG}: FAILED: internal error while {self.stage}: {e}", file=sys.stderr)
            return 1
        return 0

    def record_failure(self, reason, log=None):
        """FAILED with REASON; on a disk too full even for that, said on stderr."""
        try:
            write_failed(self.out, reason, log)
        except OSError as e:
            print(f"{PROG}: could not write {self.out}/FAILED: {os_error_text(e)}", file=sys.stderr)

    def stages(self):
        s, out = self.setup, self.out
        self.bed = SettledBed(self.cache, self.key, s.values, s.deck_vars, s.ranks, self.lig_version,
                              say, warn, self.set_stage)
        self.bed.obtain()
        say(f"drop into {out} (np={s.ranks})")
        self.stage = "running the drop"
        t_drop = time.monotonic()
        run_drop(s, out, self.bed.folder)
        wall_drop = round(time.monotonic() - t_drop, 3)
        wall_all = round(time.monotonic() - self.t_start, 3)
        self.stage = "post-processing"
        try:
            write_metadata(out, s.assignments, s.values, self.bed.folder / "bed.json", self.bed.reused,
                           self.lig_version, wall_all, wall_drop, round(self.bed.wall_time, 3),
                           f"scripts/run_case.sh {out} {' '.join(s.words)}".rstrip())
        except (OSError, ValueError, KeyError) as e:
            raise Failed(f"writing metadata.json failed ({e})")
        post_process(out)
        self.stage = "rendering the ParaView pictures"
        render_pictures(out, s.values)
        # the summary's warnings (energy made by the numerics, a budget that
        # does not close, too coarse a sampling, ...) are said here too
        for line in (out / "post.log").read_text(errors="replace").splitlines():
            if "warning" in line:
                print(line.replace("rockshed-post: ", f"{PROG}: ", 1), file=sys.stderr)
        process.hold_signals()
        write_done(out)
        process.release_signals()
        try:
            result = end_line(out)
        except (OSError, ValueError) as e:
            result = f"(no summary: {e})"
        print(f"{PROG}: done: {out}: {result} (wall time {wall_all:.0f} s)", flush=True)
