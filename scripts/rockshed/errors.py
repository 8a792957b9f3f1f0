"""Exceptions raised on bad input, so the CLI can report them in one line,
and the test of a full disk that the drivers and readers share."""

import os


class InputFileError(Exception):
    """A file (or folder) handed to the post-processing cannot be used.

    The message always names the file and the problem, and the line when one
    is known, because the person reading it is usually fixing a deck and needs
    to know where to look.
    """

    def __init__(self, path, problem, line=None):
        self.path = str(path)
        self.problem = problem
        self.line = line
        where = self.path if line is None else f"{self.path}, line {line}"
        super().__init__(f"{where}: {problem}")


NO_SPACE = "No space left on device"


def low_on_space(path, margin=1 << 20):
    """True if the file system of PATH has less than MARGIN bytes free (a
    program that does not check its writes, as LIGGGHTS' dumps and restarts,
    leaves truncated files then)."""
    try:
        st = os.statvfs(path)
    except OSError:
        return False
    return st.f_bavail * st.f_frsize < margin
