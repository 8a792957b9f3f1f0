"""The rules every driver keeps for the folders it writes
(docs/run-outputs.md, "Guarantees"):

- a folder is filled only when it is new, empty, or holds nothing but what
  the same command writes; anything else is refused and never deleted;
- one driver at a time in a folder: an flock on the folder itself
  (lock_folder), the same for every command with an OUTDIR;
- a run ends with DONE (written last) or FAILED (first line: the reason).
"""

import datetime
import errno
import fcntl
import os
import re
import shutil
import sys
from pathlib import Path

from ..errors import low_on_space  # noqa: F401 - the drivers' name for it

# LIGGGHTS splits its file names at blanks and substitutes $, #, quotes and
# &; dump names take * (the step) and % (the rank).
_UNSAFE = re.compile(r"[\s'\"#$*%&;\\]")
UNSAFE_TEXT = "a blank or one of ' \" # $ * % & ; \\"
ASSIGNMENT = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*=")


class Refused(Exception):
    """Refused before anything ran (exit status 2); the message names what."""


class Failed(Exception):
    """A run failed (exit status 1): the reason goes into FAILED, with the
    last lines of LOG."""

    def __init__(self, reason, log=None):
        super().__init__(reason)
        self.log = log


def disk_full(error):
    """True if ERROR (an OSError) is a full disk or quota."""
    return isinstance(error, OSError) and error.errno in (errno.ENOSPC, errno.EDQUOT)


def os_error_text(error, where=None):
    """An OSError as a user reads it: the system's words first ("No space
    left on device"), then the file; for a full disk, what to do."""
    words = error.strerror or str(error)
    name = error.filename if error.filename is not None else where
    text = f"{words} ({name})" if name else words
    if disk_full(error):
        text += "; free space on that disk (or write elsewhere) and run the same command again"
    return text


def unsafe_for_liggghts(path):
    return bool(_UNSAFE.search(str(path)))


def now_utc():
    return datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")


def write_done(folder):
    """DONE, the last file a finished run writes: its time."""
    (Path(folder) / "DONE").write_text(now_utc() + "\n")


def printable(text):
    """LIGGGHTS sometimes prints stray bytes after an error message: keep text."""
    return "".join(c for c in text if c in "\t\n\r" or " " <= c <= "~")


def write_failed(folder, reason, log=None, lines=15):
    """FAILED: the reason on its first line, then the last LINES lines of LOG."""
    text = reason + "\n"
    if log is not None and Path(log).is_file():
        tail = Path(log).read_text(errors="replace").splitlines()[-lines:]
        text += f"--- last lines of {log}:\n" + printable("\n".join(tail) + "\n") + "\n"
    (Path(folder) / "FAILED").write_text(text)


def foreign_entries(folder, ours):
    """Names in FOLDER that are not in OURS (sorted)."""
    return sorted(e.name for e in Path(folder).iterdir() if e.name not in ours)


def remove_entry(path):
    path = Path(path)
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path)
    elif path.exists() or path.is_symlink():
        path.unlink()


def claim(folder, replaced, who):
    """Lock FOLDER for one WHO (a command's name) at a time, then clear what
    a former run left (REPLACED) and make a fresh raw/; the Lock. Refused
    when another WHO holds the folder: it would delete that one's raw/."""
    lock = lock_folder(folder, who)
    try:
        for name in replaced:
            remove_entry(Path(folder) / name)
        (Path(folder) / "raw").mkdir()
    except OSError as e:
        lock.release()
        raise Refused(f"cannot clear the output folder {folder} of its former run ({e})") from None
    return lock


def take_output_folder(outdir, ours, who):
    """OUTDIR of a command WHO (run_calibration.sh, run_platetest.sh) whose
    folder holds only OURS: absolute, created, locked and cleared of a
    former run (the Lock is returned with it); Refused if it holds anything
    else."""
    out = Path(outdir)
    if out.exists() and not out.is_dir():
        raise Refused(f"'{outdir}' exists and is not a folder")
    if out.is_dir():
        # the shell listed visible names before hidden ones: the same one is named first
        foreign = sorted(foreign_entries(out, ours), key=lambda n: (n.startswith("."), n))
        if foreign:
            raise Refused(f"{outdir} holds files that {who} did not write ({foreign[0]}); "
                          "give a new or empty folder (nothing was deleted)")
    make_folder(out)
    # the logical path (cd && pwd), not one with its symbolic links resolved:
    # the paths in FAILED and the messages are the ones the user gave
    out = Path(os.path.abspath(out))
    return out, claim(out, ours, who)


def refuse(message, prog):
    """Exit status 2 with MESSAGE on stderr, each line after PROG's name."""
    for line in str(message).splitlines():
        print(f"{prog}: {line}", file=sys.stderr)
    return 2


# the shell command of each rockshed-run command (drivers/main.py), to name a lock's holder
SHELL_NAMES = {"case": "run_case.sh", "calibration": "run_calibration.sh",
               "calibrations": "run_calibrations.sh", "sweep": "sweep.sh", "sweep-case": "sweep_case.sh",
               "study": "run_study.sh", "render": "render_case.sh"}


def lock_folder(folder, who, remedy="wait for it to end or choose another folder"):
    """The lock every command with an OUTDIR takes: an flock on the folder
    itself (run_case.sh, run_calibration.sh, run_calibrations.sh, sweep.sh),
    so that no two commands, alike or not, fill one folder at once. Refused
    naming the holder (its command and pid) when another holds it."""
    try:
        lock = Lock(folder, folder=True)
    except OSError as e:
        raise Refused(f"cannot open the output folder {folder} to lock it ({e.strerror})") from None
    if lock.try_acquire():
        return lock
    lock.release()
    pid, command = lock_holder(folder)
    if pid is None:
        raise Refused(f"another {who} is running in {folder} (or another command holds its lock; which one "
                      f"could not be told); {remedy}")
    held = f" (pid {pid}: {command})" if command else f" (pid {pid})"
    if command and command.split()[0] == who:
        raise Refused(f"another {who} is running in {folder}{held}; {remedy}")
    raise Refused(f"another command holds the lock of {folder}{held}; {remedy}")


def lock_holder(path):
    """(pid, command) of the process that holds an flock on PATH, from
    /proc/locks (Linux); a rockshed-run command is named by its shell
    command. (None, None) when it cannot be told."""
    try:
        st = os.stat(path)
        with open("/proc/locks") as fh:
            lines = fh.read().splitlines()
    except OSError:
        return None, None
    ident = f"{os.major(st.st_dev):02x}:{os.minor(st.st_dev):02x}:{st.st_ino}"
    pid = None
    for line in lines:
        f = line.split()
        # "1: FLOCK  ADVISORY  WRITE 30374 fe:00:11060630 0 EOF"; a waiter's line has "->"
        if len(f) >= 6 and f[1] == "FLOCK" and (f[5] == ident or f[5].endswith(f":{st.st_ino}")):
            pid = int(f[4])
            if f[5] == ident:
                break
    if pid is None:
        return None, None
    try:
        argv = Path(f"/proc/{pid}/cmdline").read_bytes().decode(errors="replace").split("\0")[:-1]
    except OSError:
        return pid, None
    for i, a in enumerate(argv[:-1]):
        if os.path.basename(a) == "rockshed-run" and argv[i + 1] in SHELL_NAMES:
            return pid, " ".join([SHELL_NAMES[argv[i + 1]]] + argv[i + 2:])
    return pid, " ".join(argv) or None


def make_folder(path, what="the output folder"):
    """Create PATH (and its parents); Refused with the system's reason."""
    try:
        Path(path).mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise Refused(f"cannot create {what} '{path}' ({e.strerror})") from None
    if not Path(path).is_dir():
        raise Refused(f"{what} '{path}' exists and is not a folder")


class Lock:
    """An exclusive flock held while the object lives (on a file that is
    created, or on an existing folder). flock, not a lock file's existence:
    a process that dies releases it."""

    def __init__(self, path, folder=False):
        self.path = Path(path)
        flags = os.O_RDONLY if folder else os.O_WRONLY | os.O_CREAT
        self.fd = os.open(self.path, flags, 0o644)

    def try_acquire(self):
        try:
            fcntl.flock(self.fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            return True
        except OSError as e:
            if e.errno in (errno.EWOULDBLOCK, errno.EAGAIN):
                return False
            raise

    def acquire(self):
        """Wait for the lock (a signal raises Interrupted meanwhile)."""
        fcntl.flock(self.fd, fcntl.LOCK_EX)

    def release(self):
        if self.fd is not None:
            os.close(self.fd)
            self.fd = None

    def __del__(self):
        self.release()
