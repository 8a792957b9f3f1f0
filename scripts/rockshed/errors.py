"""Exceptions raised on bad input, so the CLI can report them in one line."""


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
