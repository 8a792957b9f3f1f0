"""ParaView pictures of a finished run (scripts/render_case.sh; run_case.sh
calls render_case with render=1): pvbatch runs rockshed/render_paraview.py
on the snapshot at the peak slab load, in an X server of its own when there
is no display or when DISPLAY does not answer (a stale DISPLAY).

Writes RUNDIR/figures/force_chains.png, particles_peak.png and
paraview_render.json (docs/paraview.md); with --movie (render_movie) the
periodic snapshots (vtk_dt) as RUNDIR/figures/impact.avi and
impact_movie.json. Exit status: 0 written, 2 unusable input (a movie of a
run without periodic snapshots included), 3 ParaView missing, 1 ParaView
failed twice (RUNDIR/figures/render.log, movie.log).
"""

import contextlib
import json
import math
import os
import re
import shutil
import socket
import subprocess
import sys
import time
from pathlib import Path

from ..paths import PACKAGE_DIR
from . import process

PROG = "render_case.sh"
SCRIPT = PACKAGE_DIR / "render_paraview.py"
PICTURES = ("force_chains.png", "particles_peak.png")
MOVIE = "impact.avi"             # as render_paraview.py names it: Motion JPEG in AVI (docs/paraview.md)
MOVIE_JSON = "impact_movie.json"
MOVIE_FRAMES = 50                # frames the rerun command suggested for a run without them asks for
USAGE = """Usage: scripts/render_case.sh RUNDIR
       scripts/render_case.sh --movie RUNDIR
       scripts/render_case.sh --help

ParaView pictures of a finished run at its peak slab load (docs/paraview.md):
  RUNDIR/figures/force_chains.png      the contact network: mid-plane slice
                                       and 3D view, |force| on a log scale
  RUNDIR/figures/particles_peak.png    the soil spheres cut at y = 0, by speed
  RUNDIR/figures/paraview_render.json  what they show (time, block, range)
With --movie, instead, a movie of the impact from the run's periodic VTK
snapshots (a case run with vtk_dt > 0, one frame per snapshot):
  RUNDIR/figures/impact.avi            the mid-plane slice: soil cut at y = 0,
                                       translucent; the block's spheres; the
                                       force chains; the time since the release
                                       (AVI, Motion JPEG, 1280 x 720, 10 frames/s)
  RUNDIR/figures/impact_movie.json     what it shows (frames, times, range)
A run without periodic snapshots (vtk_dt=0, the default, or vtk=0) is
refused with the run_case.sh command that runs it again with them.
First converts raw/vtk/ (scripts/rockshed-post vtk RUNDIR) when its .pvd
files are missing or older than the LIGGGHTS snapshots.

Examples:
  scripts/render_case.sh runs/h10          # a case run with render=0
  for c in sweeps/heights/*/; do [ -f "$c/DONE" ] && scripts/render_case.sh "$c"; done
  ROCKSHED_PVBATCH=/opt/paraview/bin/pvbatch scripts/render_case.sh runs/h10
  scripts/run_case.sh runs/h10-movie h=10 vtk_dt=0.002 render=0
  scripts/render_case.sh --movie runs/h10-movie

Time: 10-20 s a case, the reference bed and a tiny one alike (ParaView's
start-up dominates), measured on a busy 2-core machine (docs/paraview.md).
The movie: 1-2 s a frame after ParaView's start-up; 17-21 s for the tiny
case's 5 frames, about a minute for the 26 of the reference drop with
vtk_dt=0.002, on the same machine (docs/paraview.md, "The movie").
Needs pvbatch (Debian paraview) and, without a display, Xvfb (Debian xvfb).
Exit status: 0 written, 2 unusable input (no periodic snapshots for a movie
included), 3 ParaView missing, 1 ParaView failed twice (see
RUNDIR/figures/render.log, or movie.log).
"""


class XServer:
    """Xvfb on a display number of its own, so that cases rendering at the
    same time never share one, and without resets. ParaView opens the
    display twice (a window to test OpenGL, then its own); by default Xvfb
    resets when its last client leaves, and a connection made during the
    reset fails: ParaView aborts on 'bad X server connection'. On a loaded
    machine the reset is slow enough to meet: 4 renders of the tiny case in
    10 failed an attempt, 2 of them both (issue 28); none in 10 with
    -noreset. The
    number is named (Xvfb :n), not left to -displayfd, which takes no lock
    file: a named display takes /tmp/.X<n>-lock, which two servers cannot
    both create; the loser exits ('Server is already active') and the next
    number is tried. The display is used once it accepts a connection.
    24-bit: ParaView's window fails more often on the default 8-bit
    screen."""

    FIRST = 99               # above the numbers desktops and ssh -X take
    TRIES = 50
    READY_S = 10.0           # how long a new server may take to accept

    def __init__(self, log, first=None):
        self.proc = None
        self.display = None
        first = self.FIRST if first is None else first
        for n in range(first, first + self.TRIES):
            display = f":{n}"
            if os.path.exists(f"/tmp/.X{n}-lock") or display_answers(display, timeout=0.5):
                continue
            proc = process.start(["Xvfb", display, "-screen", "0", "1920x1440x24", "-nolisten", "tcp", "-noreset"],
                                 stdout=log, stderr=log)
            deadline = time.monotonic() + self.READY_S
            while proc.poll() is None and time.monotonic() < deadline:
                # ours once it answers: the lock file keeps every other server off n
                if display_answers(display, timeout=0.5):
                    self.proc, self.display = proc, display
                    return
                time.sleep(0.05)
            if proc.poll() is None:          # alive but silent: not usable
                process.stop_tree(proc, grace=2.0)

    def stop(self):
        if self.proc is not None:
            process.stop_tree(self.proc, grace=5.0)
            self.proc = None


X_SOCKETS = "/tmp/.X11-unix"
X_PROBE_S = 2.0         # how long a remote display may take to accept a connection


def display_answers(display, sockets=X_SOCKETS, timeout=X_PROBE_S):
    """Whether an X server accepts a connection on DISPLAY ([host]:n[.s]),
    without an X library: a local display by its socket SOCKETS/X<n> (Linux'
    abstract one first, as Xvfb and Xorg open both), a remote one by TCP on
    port 6000 + n. A stale DISPLAY (the server is gone, an ssh -X session
    ended) answers nothing: ParaView would fail on it."""
    m = re.fullmatch(r"(.*):(\d+)(\.\d+)?", display or "")
    if not m:
        return False
    host, n = m.group(1), int(m.group(2))
    if host.startswith("/"):            # a socket path (XQuartz's launchd display)
        paths = [host + ":" + m.group(2)]
    elif host in ("", "unix"):
        paths = ["\0" + f"{sockets}/X{n}", f"{sockets}/X{n}"]
    else:
        paths = []
    for path in paths:
        with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as s:
            s.settimeout(timeout)
            try:
                s.connect(path)
                return True
            except OSError:
                continue
    if paths:
        return False
    try:
        with socket.create_connection((host, 6000 + n), timeout=timeout):
            return True
    except OSError:
        return False


def choose_display(environ=None, answers=display_answers):
    """(own_x, note): whether to start an Xvfb of our own, and what to tell
    the user about it (None: nothing to say). No DISPLAY, or one that does
    not answer: our own Xvfb."""
    display = (os.environ if environ is None else environ).get("DISPLAY")
    if not display:
        return True, None
    if answers(display):
        return False, None
    return True, (f"DISPLAY={display} does not answer (no X server on it: a stale DISPLAY?); "
                  "rendering in an Xvfb of its own instead (unset DISPLAY to skip this check)")


def _needs_conversion(vtk):
    pvd = vtk / "particles.pvd"
    if not pvd.is_file():
        return True
    t = pvd.stat().st_mtime
    return any(f.stat().st_mtime > t for f in vtk.glob("*.vtk"))


def _tell(tell):
    return tell or (lambda m: print(f"{PROG}: {m}", file=sys.stderr, flush=True))


def _render(run, tell, what, args, outputs, also_stale, log_path):
    """The steps the pictures and the movie share: ParaView and a display
    there, the VTK files converted, RUN/figures' OUTPUTS (and ALSO_STALE)
    of an earlier render removed, then render_paraview.py with ARGS under
    pvbatch into LOG_PATH, which must write OUTPUTS. 0, or the exit status
    (3: no ParaView, 2: conversion failed, 1: the render failed)."""
    ready = _paraview_ready(run, tell, what)
    if ready == 3:
        return 3
    own_x, pvbatch = ready
    if not _convert_if_stale(run):
        return 2
    figures = run / "figures"
    figures.mkdir(exist_ok=True)
    for name in tuple(outputs) + tuple(also_stale):
        (figures / name).unlink(missing_ok=True)
    if not _pvbatch(pvbatch, [str(SCRIPT), str(run)] + list(args), own_x, [figures / n for n in outputs],
                    log_path, tell):
        return 1
    return 0


def _paraview_ready(run, tell, what="figures"):
    """(own_x, pvbatch) when pvbatch and a display are there (a stale
    DISPLAY told), else 3 with what to install told."""
    pvbatch = os.environ.get("ROCKSHED_PVBATCH", "pvbatch")
    if not process.usable_executable(pvbatch):
        tell("ParaView's pvbatch not found: install Debian's paraview (scripts/setup.sh does), or set "
             f"ROCKSHED_PVBATCH; no ParaView {what} for {run}")
        return 3
    own_x, note = choose_display()
    if note:
        tell(note)
    if own_x and shutil.which("Xvfb") is None:
        why = "no display" if not os.environ.get("DISPLAY") else f"DISPLAY={os.environ['DISPLAY']} does not answer"
        tell(f"{why} and no Xvfb: install Debian's xvfb (scripts/setup.sh does), or set DISPLAY to a "
             f"working X server; no ParaView {what} for {run}")
        return 3
    return own_x, pvbatch


def _convert_if_stale(run):
    """rockshed-post vtk RUN when raw/vtk's .pvd files are missing or older
    than a LIGGGHTS snapshot; False if the conversion failed."""
    if _needs_conversion(run / "raw" / "vtk"):
        from ..cli import main as post_main
        with open(os.devnull, "w") as null, contextlib.redirect_stdout(null):
            return post_main(["vtk", str(run)]) == 0
    return True


def _pvbatch(pvbatch, args, own_x, outputs, log_path, tell):
    """pvbatch ARGS (in an Xvfb of its own with OWN_X) with its output in
    LOG_PATH, retried once: True when it exited 0 and wrote every file of
    OUTPUTS, non-empty."""
    with open(log_path, "w") as log:
        # ParaView sometimes aborts while it opens its window under Xvfb: one retry
        for attempt in (1, 2):
            env = dict(os.environ)
            x = XServer(log) if own_x else None
            try:
                if x is None or x.display:
                    if x is not None:
                        env["DISPLAY"] = x.display
                    log.flush()
                    status = process.supervise([pvbatch, *args], stdout=log, stderr=subprocess.STDOUT, env=env)
                    if status == 0 and all(f.is_file() and f.stat().st_size > 0 for f in outputs):
                        return True
            finally:
                if x is not None:
                    x.stop()
            if attempt == 1:
                tell(f"ParaView failed (attempt 1, see {log_path}); retrying once")
    tell(f"ParaView failed twice; see {log_path}")
    return False


def render_case(run, tell=None, list_pictures=False):
    """The pictures of RUN; the exit status above. TELL(message) receives
    each message (default: printed to stderr with the command's name);
    LIST_PICTURES: print the pictures' paths (render_case.sh does)."""
    tell = _tell(tell)
    run = Path(run)
    if not (run / "metadata.json").is_file():
        tell(f"{run} is not a run folder (no metadata.json)")
        return 2
    if not (run / "raw" / "vtk").is_dir():
        tell(f"{run} has no VTK snapshots (raw/vtk; the case ran with vtk=0): nothing to render")
        return 2
    figures = run / "figures"
    log_path = figures / "render.log"
    status = _render(run, tell, "figures", [], PICTURES, ("paraview_render.json",), log_path)
    if status:
        return status
    if list_pictures:
        for line in sorted({l for l in log_path.read_text(errors="replace").splitlines() if l.endswith(".png")}):
            print(line)
    return 0


# ---------------------------------------------------------------- the movie

PERIODIC = re.compile(r"particles\.(\d+)\.vtk")


def periodic_steps(vtk):
    """The steps of LIGGGHTS' periodic particle snapshots in VTK (vtk_dt > 0), in order."""
    return sorted(int(m.group(1)) for f in vtk.iterdir() if (m := PERIODIC.fullmatch(f.name)))


def _nice(x):
    """X rounded down to one significant digit (0.002 for 0.0025)."""
    e = math.floor(math.log10(x))
    return math.floor(x / 10 ** e * (1 + 1e-9)) * 10 ** e


def rerun_command(run, meta):
    """The run_case.sh command that runs RUN's case again with periodic
    frames (vtk=1, a vtk_dt of about 50 frames up to slab_tmax) into a new
    folder beside it (a finished folder is refused), and the movie command
    after it."""
    p = meta.get("parameters", {})
    words = [w for w in str(meta.get("command", "")).split()[2:] if w.split("=")[0] not in ("vtk", "vtk_dt")]
    slab_tmax = float(p.get("slab_tmax", 0.1) or 0)
    extra = []
    if slab_tmax <= 0:                     # no periodic frames after slab_tmax
        words = [w for w in words if not w.startswith("slab_tmax=")]
        slab_tmax = 0.1
        extra.append(f"slab_tmax={slab_tmax:g}")
    if int(p.get("vtk", 1)) != 1:          # vtk=0 given or from the preset
        extra.append("vtk=1")
    extra.append(f"vtk_dt={max(_nice(slab_tmax / MOVIE_FRAMES), 1e-5):.3g}")      # vtk_dt's range starts at 1e-5
    new = f"{str(run).rstrip('/')}-movie"
    args = " ".join(words + extra)
    return f"scripts/run_case.sh {new} {args}", f"scripts/render_case.sh --movie {new}"


def render_movie(run, tell=None, list_movie=False):
    """The movie of RUN's periodic VTK frames (vtk_dt), RUN/figures/MOVIE;
    the exit status of render_case. A run without frames is refused with
    the command that makes them."""
    tell = _tell(tell)
    run = Path(run)
    if not (run / "metadata.json").is_file():
        tell(f"{run} is not a run folder (no metadata.json)")
        return 2
    try:
        meta = json.loads((run / "metadata.json").read_text())
    except ValueError as e:
        tell(f"{run}/metadata.json is not JSON ({e})")
        return 2
    vtk = run / "raw" / "vtk"
    p = meta.get("parameters", {})
    if not vtk.is_dir() or not periodic_steps(vtk):
        rerun, movie = rerun_command(run, meta)
        if not vtk.is_dir():
            why = "no VTK snapshots at all (raw/vtk; the case ran with vtk=0)"
        elif float(p.get("vtk_dt", 0) or 0) > 0 and float(p.get("slab_tmax", 1) or 0) <= 0:
            why = (f"no periodic VTK frames: vtk_dt={p['vtk_dt']:g} writes them only up to slab_tmax, "
                   "and the case ran with slab_tmax=0")
        else:
            why = (f"no periodic VTK frames (raw/vtk/particles.<step>.vtk): the case ran with "
                   f"vtk_dt={float(p.get('vtk_dt', 0) or 0):g}, which writes none")
        tell(f"{run} has {why}; a movie needs frames every vtk_dt > 0 (s). Run the case again with them "
             f"and make the movie of that run:\n  {rerun}\n  {movie}")
        return 2
    figures = run / "figures"
    status = _render(run, tell, "movie", ["--movie"], (MOVIE, MOVIE_JSON), (), figures / "movie.log")
    if status:
        return status
    if list_movie:
        print(figures / MOVIE)
    return 0


def main(argv):
    if argv[:1] in (["-h"], ["--help"]):
        sys.stdout.write(USAGE)
        return 0
    movie = "--movie" in argv
    rest = [a for a in argv if a != "--movie"]
    if len(rest) != 1 or rest[0].startswith("-") or argv.count("--movie") > 1:
        sys.stderr.write(USAGE)
        return 2
    process.catch_signals()
    try:
        if movie:
            return render_movie(rest[0], list_movie=True)
        return render_case(rest[0], list_pictures=True)
    except process.Interrupted as sig:
        print(f"{PROG}: interrupted (SIG{sig.name})", file=sys.stderr)
        return sig.exit_status

