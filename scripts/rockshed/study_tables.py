"""Pieces the study tables share (rockshed.rolling, rockshed.shape_study,
rockshed.soil_study): the sweep's finished cases, a cell of mean and spread
over packings, and the Markdown and CSV files of a table."""

import csv
import sys
from pathlib import Path

import numpy as np

from . import sweep
from .errors import InputFileError


def open_study(sweepdir, outdir=None):
    """(sweep folder, output folder, made, and the sweep's finished cases)
    of a study table; OUTDIR defaults to the sweep folder."""
    sweepdir = Path(sweepdir)
    outdir = Path(outdir) if outdir else sweepdir
    outdir.mkdir(parents=True, exist_ok=True)
    return sweepdir, outdir, finished_cases(sweepdir)


def finished_cases(sweepdir):
    """The finished cases of a sweep folder (rockshed.sweep's records);
    ValueError when there is none."""
    try:
        recs = sweep.done(sweep.collect(sweepdir))
    except InputFileError:
        recs = []
    if not recs:
        raise ValueError(f"{sweepdir}: no finished case (DONE and summary.json)")
    return recs


def mean_sd(values, scale, digits):
    """'mean ± standard deviation' of the finite VALUES x SCALE, the one
    value alone, or 'n/a' when there is none."""
    v = np.array([x for x in values if x is not None and np.isfinite(x)], dtype=float) * scale
    if len(v) == 0:
        return "n/a"
    if len(v) == 1:
        return f"{v[0]:.{digits}f}"
    return f"{v.mean():.{digits}f} ± {v.std(ddof=1):.{digits}f}"


def at_rest(record):
    """Whether the case's block came to rest (summary.json came_to_rest)."""
    return record.summary.get("came_to_rest") is True


def response_cells(group, responses, at_rest_keys, value, of=" at rest"):
    """A cell per (key, heading, scale, digits) of RESPONSES over the cases
    of GROUP, VALUE(case, key) each. A key of AT_REST_KEYS means something
    only for a case at rest: its cell takes those alone, says how many
    ("(k of n" + OF + ")"), or "none at rest"."""
    resting = [r for r in group if at_rest(r)]
    cells = []
    for k, _, sc, dg in responses:
        if k not in at_rest_keys:
            cells.append(mean_sd([value(r, k) for r in group], sc, dg))
        elif not resting:
            cells.append("none at rest")
        else:
            cell = mean_sd([value(r, k) for r in resting], sc, dg)
            cells.append(cell if len(resting) == len(group) else f"{cell} ({len(resting)} of {len(group)}{of})")
    return cells


def write_table(outdir, stem, lines, rows, note=None, command=None):
    """OUTDIR/STEM.md (LINES, then NOTE as a paragraph, which also goes to
    stderr as COMMAND's warning) and OUTDIR/STEM.csv (ROWS, dicts with the
    same keys); the path of the .md."""
    if note:
        lines = lines + ["", note]
        print(f"rockshed-post {command}: warning: {note}", file=sys.stderr)
    md = outdir / f"{stem}.md"
    md.write_text("\n".join(lines) + "\n")
    with open(outdir / f"{stem}.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    return md
