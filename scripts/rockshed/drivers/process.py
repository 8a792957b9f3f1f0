"""LIGGGHTS (and any other long child) run under supervision.

Every driver starts its long steps through this module, so that one set of
rules holds for all of them:

- the child runs in a process group of its own (a Ctrl-C in the terminal
  reaches the driver only; the driver decides what ends);
- INT, TERM and HUP to the driver raise `Interrupted` where the driver is,
  after the child and everything it started have been stopped (TERM, then
  KILL after `GRACE_S`);
- LIGGGHTS' screen output goes, line-buffered (stdbuf), into a file of the
  run folder, so that the message of a rank that aborts is kept; its
  progress lines ("Progress ...", fix progress) and the lines a deck tags
  ROCKSHED-STATUS (what a long phase is doing, e.g. the re-equilibration
  under kn_drop) are relayed to stdout as they come unless ROCKSHED_QUIET=1.

Environment: LIGGGHTS_PFC (default <repo>/build/liggghts-pfc), ROCKSHED_MPIRUN
(default mpirun; may carry options, e.g. "mpirun --hostfile hosts").
"""

import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

from ..paths import REPO_ROOT

GRACE_S = 10.0          # TERM, then KILL: what LIGGGHTS needs to write its forced restart and exit
SIGNALS = {signal.SIGINT: "INT", signal.SIGTERM: "TERM", signal.SIGHUP: "HUP"}
EXIT_ON_SIGNAL = {"INT": 130, "TERM": 143, "HUP": 129}     # the shell's 128 + signal number


class Interrupted(BaseException):
    """The driver received INT, TERM or HUP (its name in .name). A
    BaseException, as KeyboardInterrupt is: the handlers that turn any error
    of a stage into that stage's failure (the post-processing, a table) must
    not turn an interrupt into a failure."""

    def __init__(self, name):
        super().__init__(f"SIG{name}")
        self.name = name

    @property
    def exit_status(self):
        return EXIT_ON_SIGNAL[self.name]


def _raise_interrupted(signum, _frame):
    # The first signal wins: cleaning up must not be cut short by a second one.
    hold_signals()
    raise Interrupted(SIGNALS[signum])


def catch_signals():
    """From now on INT, TERM and HUP raise Interrupted in the main thread."""
    for s in SIGNALS:
        signal.signal(s, _raise_interrupted)


def hold_signals():
    """Ignore INT, TERM and HUP while a status file is written: a run must
    end with DONE or with FAILED, never with both or half of one."""
    for s in SIGNALS:
        signal.signal(s, signal.SIG_IGN)


def release_signals():
    """Back to the default dispositions (after DONE, nothing is left to clean)."""
    for s in SIGNALS:
        signal.signal(s, signal.SIG_DFL)


def quiet():
    return os.environ.get("ROCKSHED_QUIET", "0") == "1"


def liggghts_executable():
    return os.environ.get("LIGGGHTS_PFC") or str(REPO_ROOT / "build" / "liggghts-pfc")


def usable_executable(path):
    """True if PATH (a file or a name on PATH) can be executed."""
    if os.sep in path:
        return os.path.isfile(path) and os.access(path, os.X_OK)
    return shutil.which(path) is not None


def liggghts_command(ranks):
    """The command that starts LIGGGHTS on RANKS ranks (mpirun above one)."""
    exe = liggghts_executable()
    if ranks <= 1:
        return [exe]
    own = os.environ.get("ROCKSHED_MPIRUN", "").split()
    launcher = own or ["mpirun"]
    extra = ["--allow-run-as-root"] if os.geteuid() == 0 else []
    # beyond this machine's cores on the default launcher only: a launcher of
    # one's own (a hostfile) says itself where the ranks go, and its slots
    # must bound them (np=3 on a hostfile of one slot is refused by mpirun)
    if not own and ranks > (os.cpu_count() or 1):
        extra.append("--oversubscribe")
    return launcher + extra + ["-np", str(ranks), exe]


def liggghts_version():
    """'LIGGGHTS-PUBLIC 3.8.0' as the executable's help says, or 'unknown'."""
    try:
        p = subprocess.run([liggghts_executable(), "-log", "none", "-h"], capture_output=True, text=True,
                           errors="replace", timeout=60, stdin=subprocess.DEVNULL)
    except (OSError, subprocess.TimeoutExpired):
        return "unknown"
    m = re.search(r"LIGGGHTS-PUBLIC [0-9.]*", p.stdout)
    return m.group(0) if m else "unknown"


# ---------------------------------------------------------------- the process tree

def _children_map():
    """{ppid: [pid, ...]} of every process, from /proc."""
    kids = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as fh:
                stat = fh.read()
        except OSError:
            continue
        # the command name may hold blanks and parentheses: fields follow the last ')'
        fields = stat[stat.rfind(")") + 2:].split()
        kids.setdefault(int(fields[1]), []).append(int(entry))
    return kids


def descendants(pid):
    """Every live descendant of PID (children first found, then theirs)."""
    kids, out, todo = _children_map(), [], [pid]
    while todo:
        for c in kids.get(todo.pop(), []):
            out.append(c)
            todo.append(c)
    return out


def _alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def _signal_all(pids, sig):
    for p in pids:
        try:
            os.kill(p, sig)
        except (ProcessLookupError, PermissionError):
            pass


KILL_WAIT_S = 5.0       # KILL, then the wait for the killed to be gone (a loaded machine is slow to tear them down)


def stop_tree(proc, grace=GRACE_S):
    """End PROC (a Popen started in a session of its own) and all its
    descendants: TERM to each and to its process group, KILL to what is left
    after GRACE seconds. Descendants that left the group (mpirun's daemons
    may) are found through /proc."""
    if proc.poll() is not None and not descendants(proc.pid):
        return proc.returncode
    pids = descendants(proc.pid) + [proc.pid]
    try:
        os.killpg(proc.pid, signal.SIGTERM)
    except (ProcessLookupError, PermissionError):
        pass
    _signal_all(pids, signal.SIGTERM)
    deadline = time.monotonic() + grace
    while time.monotonic() < deadline:
        proc.poll()
        if not any(_alive(p) for p in pids):
            break
        time.sleep(0.1)
    pids += [p for p in descendants(proc.pid) if p not in pids]
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass
    _signal_all([p for p in pids if _alive(p)], signal.SIGKILL)
    rc = proc.wait()
    # A killed process lives on until the kernel has torn it down, longer on
    # a loaded machine; a caller that removes files or releases a lock next
    # must not race its last writes. KILL cannot be ignored: a few seconds.
    deadline = time.monotonic() + KILL_WAIT_S
    while any(_alive(p) for p in pids) and time.monotonic() < deadline:
        time.sleep(0.02)
    return rc


def exit_status(returncode):
    """A Popen return code as the shell gives it (128 + N for signal N)."""
    return 128 - returncode if returncode < 0 else returncode


def _end_with_the_driver():
    """In the child, before exec: TERM when the driver dies, even by KILL
    (Linux' PR_SET_PDEATHSIG), so that no LIGGGHTS outlives a killed case.
    The driver has no threads when it starts a child, as preexec_fn needs."""
    import ctypes
    try:
        ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGTERM), 0, 0, 0)   # 1: PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass        # not Linux: the signals to the driver still end the tree


def start(cmd, **popen):
    """CMD started as every driver starts a child: in a session of its own
    (a Ctrl-C reaches the driver, which decides what ends) and ended by the
    kernel when the driver dies."""
    popen.setdefault("stdin", subprocess.DEVNULL)
    return subprocess.Popen(cmd, start_new_session=True, preexec_fn=_end_with_the_driver, **popen)


def supervise(cmd, *, cwd=None, stdout=None, stderr=None, relay=None, env=None):
    """Run CMD in a session of its own and wait for it; the exit status as
    the shell gives it. stdout/stderr: open files (default: inherited);
    RELAY(line) receives each line of its stdout instead when given. On
    Interrupted (a signal to the driver) the whole tree is stopped before
    the exception goes on."""
    proc = start(cmd, cwd=cwd, env=env, stdout=subprocess.PIPE if relay else stdout,
                 stderr=subprocess.STDOUT if relay and stderr is None else stderr)
    try:
        if relay:
            for raw in proc.stdout:
                relay(raw)
        proc.wait()
    except BaseException:
        stop_tree(proc)
        raise
    finally:
        if relay:
            proc.stdout.close()
    return exit_status(proc.returncode)


STATUS_TAG = b"ROCKSHED-STATUS: "    # a deck's word to the user on what it is doing (relayed like progress)


def run_liggghts(ranks, screen, args, cwd):
    """LIGGGHTS on RANKS ranks in CWD with ARGS; its screen output in the
    file SCREEN; progress lines relayed to stdout unless ROCKSHED_QUIET=1.
    The exit status (128 + N when killed by signal N). A forced restart file
    that LIGGGHTS writes where it runs when it gets a signal is removed."""
    cmd = ["stdbuf", "-oL", "-eL"] + liggghts_command(ranks) + ["-echo", "none"] + list(args)
    try:
        with open(screen, "wb") as out:
            if quiet():
                return supervise(cmd, cwd=cwd, stdout=out, stderr=subprocess.STDOUT)

            def relay(raw):
                out.write(raw)
                out.flush()
                if raw.startswith(b"Progress "):
                    sys.stdout.write(raw.decode(errors="replace"))
                    sys.stdout.flush()
                elif raw.startswith(STATUS_TAG):
                    # what a long phase without its own result line is doing
                    sys.stdout.write(raw[len(STATUS_TAG):].decode(errors="replace"))
                    sys.stdout.flush()
            return supervise(cmd, cwd=cwd, relay=relay)
    finally:
        remove_forced_restarts(cwd)


def remove_forced_restarts(folder):
    """LIGGGHTS writes restart_forced_liggghts_<step>.data (3 MB) where it
    runs when a signal stops it: never left behind."""
    for f in Path(folder).glob("restart_forced_liggghts_*.data"):
        try:
            f.unlink()
        except OSError:
            pass


def failure_reason(screen, status):
    """Why LIGGGHTS stopped, in its own words (from its screen output), with
    what to change for the failures a user meets most."""
    try:
        text = Path(screen).read_text(errors="replace")
    except OSError:
        text = None
    lines = (text or "").splitlines()
    reason = None
    m = re.search(r"ROCKSHED-ERROR: .*", text or "")
    if m:
        reason = m.group(0)
    reason = reason or next((l for l in lines if l.startswith("ERROR")), None)
    reason = reason or next((l for l in lines if re.search(r"error|signal|abort", l, re.I)), None)
    if reason is None:
        if status > 128:
            reason = f"LIGGGHTS was stopped by signal {status - 128} (killed from outside?)"
        elif text is not None:
            reason = f"LIGGGHTS exited with status {status} and no message"
        else:
            reason = f"LIGGGHTS could not be started (exit status {status}; no screen output {screen})"
    if "Lost atoms" in reason:
        reason = (f"unstable: spheres left the box through a wall or the slab ({reason}); "
                  "reduce dt or dt_fraction (docs/speed-accuracy.md, Stability)")
    elif "eighbor list overflow" in reason:
        reason = (f"too many neighbours per sphere ({reason}): a sphere has far more neighbours than a "
                  "packing allows, usually overlaps from an unstable step; reduce dt, or lower skin")
    return reason
