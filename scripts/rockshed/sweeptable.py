"""Sweep tables: one case per row, columns named as run_case.sh's NAME=VALUE.

Format (docs/sweeps.md)::

    # comment; '#' starts a comment anywhere on a line
    case   h     mu_soil      <- header: column names
    low    1     0.7
    high   10,   0.7          <- values separated by whitespace and/or commas

The optional column ``case`` names the case folder; without it a case is
named from its values (``h=10_mu_soil=0.7``). The optional column
``preset`` names a preset of inputs/presets.txt for each row (the row's
other values override it). Every other column is a parameter of
scripts/run_case.sh, and its values must be numbers, or ``-`` for "not
given" (the default, or the preset's value): a table that varies one setting
at a time then never repeats a default. Whether a
name is a parameter, and whether a value is in range, is run_case.sh's to
say (``run_case.sh --check``): it reads the defaults of the decks, so the
table never repeats them.

This module is the one reader of the format: scripts/sweep.sh calls
``rockshed-post sweep-cases TABLE`` and Python code imports ``read_table``.
"""

import re

from .errors import InputFileError

CASE_COLUMN = "case"
PRESET_COLUMN = "preset"
NOT_GIVEN = "-"
_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_CASE = re.compile(r"^[A-Za-z0-9_.+=-]+$")


class Case:
    def __init__(self, name, values, line):
        self.name = name
        self.values = values  # list of (parameter, text) in column order
        self.line = line

    def arguments(self):
        return ["%s=%s" % (k, v) for k, v in self.values]


def _fields(text):
    return [f for f in re.split(r"[\s,]+", text.strip()) if f]


def _is_number(text):
    try:
        float(text)
    except ValueError:
        return False
    return text.lower() not in ("nan", "inf", "-inf", "+inf", "infinity", "-infinity")


def read_table(path):
    """The cases of a sweep table, in order; InputFileError names the file,
    the line and the problem."""
    try:
        with open(path) as handle:
            lines = handle.read().splitlines()
    except OSError as exc:
        raise InputFileError(path, "cannot read the sweep table (%s)" % exc.strerror)

    header = None
    cases = []
    names = set()
    for number, raw in enumerate(lines, start=1):
        fields = _fields(raw.split("#", 1)[0])
        if not fields:
            continue
        if header is None:
            for col in fields:
                if not _NAME.match(col):
                    raise InputFileError(path, "header column '%s' is not a parameter name "
                                         "(letters, digits, _)" % col, line=number)
            dup = [c for c in fields if fields.count(c) > 1]
            if dup:
                raise InputFileError(path, "header names column '%s' twice" % dup[0], line=number)
            if fields == [CASE_COLUMN]:
                raise InputFileError(path, "header has no parameter column", line=number)
            header = fields
            continue
        if len(fields) != len(header):
            raise InputFileError(path, "%d values for the %d columns of the header (%s)"
                                 % (len(fields), len(header), " ".join(header)), line=number)
        values, name = [], None
        for col, text in zip(header, fields):
            if text == NOT_GIVEN and col != CASE_COLUMN:
                continue
            if col == CASE_COLUMN:
                if not _CASE.match(text):
                    raise InputFileError(path, "case name '%s' may hold only letters, digits "
                                         "and _ . + = -" % text, line=number)
                name = text
            elif col == PRESET_COLUMN:
                if not _NAME.match(text.replace("-", "_")):
                    raise InputFileError(path, "preset '%s' is not a preset name" % text, line=number)
                values.append((col, text))
            elif not _is_number(text):
                raise InputFileError(path, "value '%s' of column '%s' is not a number"
                                     % (text, col), line=number)
            else:
                values.append((col, text))
        if name is None:
            name = "_".join("%s=%s" % kv for kv in values) or "defaults"
        if name in names:
            raise InputFileError(path, "case '%s' appears twice" % name, line=number)
        names.add(name)
        cases.append(Case(name, values, number))
    if header is None:
        raise InputFileError(path, "no header line (the table is empty)")
    if not cases:
        raise InputFileError(path, "a header but no case")
    return cases
