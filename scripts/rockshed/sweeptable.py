"""Sweep tables: one case per row, columns named as run_case.sh's NAME=VALUE.

Format (docs/sweeps.md)::

    # comment; '#' starts a comment anywhere on a line
    case   h     mu_soil      <- header: column names
    low    1     0.7
    high   10,   0.7          <- values separated by whitespace and/or commas

The optional column ``case`` names the case folder; without it a case is
named from its values (``h=10_mu_soil=0.7``). The optional column
``preset`` names a preset of inputs/presets.txt for each row (the row's
other values override it), and ``soil`` a soil of inputs/soils.txt (the
preset and the row's other values override it). Every other column is a parameter of
scripts/run_case.sh, and its values must be numbers (a choice's names
where it is one, a file name for ``block_clump``), or ``-`` for "not
given" (the default, or the preset's value): a table that varies one setting
at a time then never repeats a default. Whether a
name is a parameter, and whether a value is in range, is run_case.sh's to
say (``run_case.sh --check``): it reads the defaults of the decks, so the
table never repeats them.

This module is the one reader of the format: scripts/sweep.sh calls
``rockshed-post sweep-cases TABLE`` and Python code imports ``read_table``.
"""

import json
import re
from pathlib import Path

from .errors import InputFileError

CASE_COLUMN = "case"
PRESET_COLUMN = "preset"
SOIL_COLUMN = "soil"
# what metadata.json records when the column is not given
NAMED_DEFAULT = {PRESET_COLUMN: "reference", SOIL_COLUMN: "seed"}
NOT_GIVEN = "-"
_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_CASE = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_.+=-]*$")
# What scripts/sweep.sh and the post-processing write beside the case
# folders: a case of that name would overwrite it or be taken for it.
RESERVED = ("table.txt", "sweep.log", "summary.csv", "table2.md", "table2.csv", "figures",
            "report.md", "report.html", "provenance.json", "beds", "validation")
MAX_NAME = 100
# Columns the sweep sets itself, not a row.
NOT_COLUMNS = {"np": "the MPI ranks of every case are sweep.sh's option --np"}
# The record of the row a case ran with, in its folder (written by sweep_case.sh).
ROW_FILE = "sweep_row.txt"


class Case:
    def __init__(self, name, values, line):
        self.name = name
        self.values = values  # list of (parameter, text) in column order
        self.line = line

    def arguments(self):
        return ["%s=%s" % (k, v) for k, v in self.values]


def _fields(text):
    return [f for f in re.split(r"[\s,]+", text.strip()) if f]


def choice_columns():
    """{name: [choices]} of the parameters whose values are names
    (inputs/defaults.lmp: a range of words, {epsd2|epsd})."""
    from .params import choices, read_defaults
    out = {}
    for name, spec in read_defaults().items():
        alts = choices(spec.get("range", ""))
        if alts:
            out[name] = alts
    return out


def file_columns():
    """The parameters whose values are file names (a range {file}:
    block_clump), taken as they are: absolute, or relative to the folder
    sweep.sh is run from."""
    from .params import read_defaults
    return {name for name, spec in read_defaults().items() if spec.get("range") == "file"}


def _is_number(text):
    try:
        float(text)
    except ValueError:
        return False
    return text.lower() not in ("nan", "inf", "-inf", "+inf", "infinity", "-infinity")


def check_case_name(path, text, number):
    """A case name is a folder name beside the sweep's own files."""
    if not _CASE.match(text):
        raise InputFileError(path, "case name '%s' may hold only letters, digits and _ . + = - "
                             "and must start with a letter, a digit or _" % text[:60], line=number)
    if text in RESERVED:
        raise InputFileError(path, "case name '%s' is a file or folder of the sweep itself (%s); "
                             "choose another" % (text, ", ".join(RESERVED)), line=number)
    if len(text) > MAX_NAME:
        raise InputFileError(path, "case name '%s...' has %d characters, at most %d (give the "
                             "table a 'case' column with shorter names)" % (text[:40], len(text), MAX_NAME),
                             line=number)


def _normalised(args):
    """{name: value} of NAME=VALUE words, numbers as floats (1 == 1.0)."""
    out = {}
    for a in args:
        name, _, text = a.partition("=")
        try:
            out[name] = float(text)
        except ValueError:
            out[name] = text
    return out


def case_status(outdir, case, extra=()):
    """('todo' | 'done' | 'changed', detail) of CASE in the sweep folder
    OUTDIR. A case is done only when its folder holds DONE and the parameters
    it ran with are the row's: those recorded by sweep_case.sh (ROW_FILE),
    and those in its metadata.json. EXTRA: words the sweep adds (np=N)."""
    d = Path(outdir) / case.name
    if not (d / "DONE").is_file():
        return "todo", ""
    want = _normalised(list(case.arguments()) + list(extra))
    diffs = []
    row = d / ROW_FILE
    if row.is_file():
        had = _normalised(row.read_text(errors="replace").split())
        for k in sorted(set(want) | set(had)):
            if want.get(k) != had.get(k):
                diffs.append("%s %s -> %s" % (k, _show(had.get(k)), _show(want.get(k))))
    try:
        meta = json.loads((d / "metadata.json").read_text())
    except (OSError, ValueError):
        meta = None
    if isinstance(meta, dict):
        params = meta.get("parameters") or {}
        for k, v in want.items():
            if k in NAMED_DEFAULT:
                got = meta.get(k, NAMED_DEFAULT[k])
            elif k in params:
                got = params[k]
            else:
                continue
            same = got == v if not isinstance(v, float) else (
                isinstance(got, (int, float)) and float(got) == v)
            if not same:
                d_ = "%s %s -> %s" % (k, _show(got), _show(v))
                if not any(x.startswith(k + " ") for x in diffs):
                    diffs.append(d_)
    if diffs:
        return "changed", ", ".join(diffs)
    return "done", ""


def _show(v):
    if v is None:
        return "(not given)"
    if isinstance(v, float):
        return "%g" % v
    return str(v)


def read_table(path):
    """The cases of a sweep table, in order; InputFileError names the file,
    the line and the problem."""
    try:
        with open(path, "rb") as handle:
            data = handle.read()
    except OSError as exc:
        raise InputFileError(path, "cannot read the sweep table (%s)" % exc.strerror)
    # UTF-8, with or without a byte-order mark; a byte that is not UTF-8 is
    # kept as a stand-in and refused only where it matters (not in comments)
    lines = data.decode("utf-8-sig", errors="surrogateescape").splitlines()

    header = None
    cases = []
    names = set()
    for number, raw in enumerate(lines, start=1):
        fields = _fields(raw.split("#", 1)[0])
        if not fields:
            continue
        for f in fields:
            bad = [c for c in f if "\udc80" <= c <= "\udcff" or c == "\ufeff"]
            if bad:
                what = ("a byte-order mark" if bad[0] == "\ufeff"
                        else "byte 0x%02x, which is not UTF-8 text" % (ord(bad[0]) - 0xdc00))
                raise InputFileError(path, "'%s' holds %s (save the table as UTF-8 or ASCII)"
                                     % (f.encode("utf-8", "replace").decode("utf-8", "replace"), what),
                                     line=number)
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
            for col in fields:
                if col in NOT_COLUMNS:
                    raise InputFileError(path, "column '%s' is not a case parameter in a table: %s"
                                         % (col, NOT_COLUMNS[col]), line=number)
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
                check_case_name(path, text, number)
                name = text
            elif col in NAMED_DEFAULT:
                if not _NAME.match(text.replace("-", "_")):
                    raise InputFileError(path, "%s '%s' is not a %s name" % (col, text, col), line=number)
                values.append((col, text))
            elif col in choice_columns():
                # a choice parameter (rolling_model): one of its names
                allowed = choice_columns()[col]
                if text not in allowed:
                    raise InputFileError(path, "value '%s' of column '%s' is not one of its choices: %s"
                                         % (text, col, ", ".join(allowed)), line=number)
                values.append((col, text))
            elif col in file_columns():
                values.append((col, text))
            elif not _is_number(text):
                raise InputFileError(path, "value '%s' of column '%s' is not a number"
                                     % (text, col), line=number)
            else:
                values.append((col, text))
        if name is None:
            name = "_".join("%s=%s" % kv for kv in values) or "defaults"
            check_case_name(path, name, number)
        if name in names:
            raise InputFileError(path, "case '%s' appears twice" % name, line=number)
        names.add(name)
        cases.append(Case(name, values, number))
    if header is None:
        raise InputFileError(path, "no header line (the table is empty)")
    if not cases:
        raise InputFileError(path, "a header but no case")
    return cases


SNAPSHOT = "table.txt"     # OUTDIR/table.txt: the rows a sweep runs, copied when it starts


def table_changes(old, new):
    """What differs between the cases OLD (the snapshot of a sweep's earlier
    run) and NEW (the table given now), by case name, not by row number:
    a list of lines, empty when they run the same cases."""
    before = {c.name: c for c in old}
    after = {c.name: c for c in new}
    lines = []
    for c in new:
        b = before.get(c.name)
        if b is None:
            lines.append("added:   %s (%s)" % (c.name, " ".join(c.arguments()) or "defaults"))
        else:
            was, now = _normalised(b.arguments()), _normalised(c.arguments())
            if was != now:
                diff = ["%s %s -> %s" % (k, _show(was.get(k)), _show(now.get(k)))
                        for k in sorted(set(was) | set(now)) if was.get(k) != now.get(k)]
                lines.append("changed: %s (%s)" % (c.name, ", ".join(diff)))
    for c in old:
        if c.name not in after:
            lines.append("removed: %s" % c.name)
    if not lines and [c.name for c in old] != [c.name for c in new]:
        lines.append("reordered: the same cases in another order")
    return lines


def select_cases(table, index=None):
    """The cases of TABLE, or only its case number INDEX (1-based, in table
    order: a Slurm array task's number)."""
    cases = read_table(table)
    if index is None:
        return cases
    if not 1 <= index <= len(cases):
        raise InputFileError(table, f"has no case number {index} (it has {len(cases)})")
    return [cases[index - 1]]
