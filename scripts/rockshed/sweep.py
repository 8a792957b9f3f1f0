"""Many run folders: status, summary table, varied parameters and their groups.

A sweep folder holds one sub-folder per case (each a run folder of
docs/run-outputs.md). The packing seed (metadata 'seed', or a 'seed'
parameter) marks replicates of the same case, not a parameter.
"""

import csv
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import InputFileError
from .params import effective_values, sentinels
from .readers import read_metadata, run_status
from .summary import flatten, summarize, upgrade

# seed_psd is derived from seed by run_case.sh (the next prime): a replicate too.
SEED_KEYS = ("seed", "seed_psd")
# The seed's parameters come first wherever varied parameters are listed.
ORDER = ("alpha_soil", "mu_soil", "mu_soil_drop", "kn", "kn_drop", "ks", "ks_drop", "h", "alpha_block", "mu_block")


@dataclass
class CaseRecord:
    name: str
    path: Path
    status: str          # done | failed | incomplete | error
    reason: str
    metadata: object     # dict or None
    summary: object      # dict or None

    @property
    def raw_parameters(self):
        """The parameters as metadata.json records them (a sentinel as given)."""
        return (self.metadata or {}).get("parameters", {})

    @property
    def parameters(self):
        """The parameters with each sentinel (kn_drop = 0, mu_soil_drop = -1,
        ...) as the value it stands for (params.effective_values): what is
        shown, compared and tabulated."""
        return effective_values(self.raw_parameters)

    @property
    def seed(self):
        meta = self.metadata or {}
        return meta.get("seed", self.parameters.get("seed"))


def discover(outdir):
    outdir = Path(outdir)
    if not outdir.is_dir():
        raise InputFileError(outdir, "not a directory")
    markers = ("metadata.json", "DONE", "FAILED", "raw")
    cases = sorted(p for p in outdir.iterdir() if p.is_dir() and not p.name.startswith(".")
                   and any((p / m).exists() for m in markers))
    if not cases:
        # Almost always a wrong path; an empty table would hide that.
        raise InputFileError(outdir, "no case folders (sub-folders with metadata.json, DONE, FAILED or raw/)")
    return cases


def collect(outdir, recompute=False, energy_tolerance=None):
    """One CaseRecord per case folder. Finished cases without summary.json (or
    all, with recompute) are summarised; a case whose files cannot be read
    becomes status 'error' with the reason, so one bad case does not stop the
    sweep."""
    records = []
    for p in discover(outdir):
        status, reason = run_status(p)
        meta = summ = None
        try:
            if (p / "metadata.json").is_file():
                meta = read_metadata(p / "metadata.json")
            if status == "done":
                sj = p / "summary.json"
                if recompute or not sj.is_file():
                    kw = {} if energy_tolerance is None else {"energy_tolerance": energy_tolerance}
                    summ, _ = summarize(p, **kw)
                else:
                    summ = upgrade(json.loads(sj.read_text()))
        except InputFileError as e:
            status, reason = "error", str(e)
        except ValueError as e:
            status, reason = "error", f"{p / 'summary.json'}: {e}"
        except Exception as e:  # noqa: BLE001 - one bad case must not block the others' tables
            status, reason = "error", f"{p}: post-processing failed ({type(e).__name__}: {e})"
        records.append(CaseRecord(p.name, p, status, reason, meta, summ))
    return records + not_started(outdir, {r.name for r in records})


NOT_STARTED = "not started"


def not_started(outdir, present):
    """A record per case of OUTDIR/table.txt (the sweep's copy of its table)
    that has no folder: a half-finished sweep's tables and reports list it,
    instead of leaving it out without a word."""
    from .sweeptable import read_table
    table = Path(outdir) / "table.txt"
    if not table.is_file():
        return []
    try:
        cases = read_table(table)
    except InputFileError:
        return []
    return [CaseRecord(c.name, Path(outdir) / c.name, NOT_STARTED, "no folder: the case of table.txt never started",
                       None, None) for c in cases if c.name not in present]


def _is_number(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def summary_scalars(summary):
    flat = flatten({k: v for k, v in summary.items() if k not in ("parameters", "provenance", "warnings")})
    return {k: v for k, v in flat.items() if v is None or isinstance(v, (int, float, bool, str))}


WARNING_SEPARATOR = " | "


def case_warnings(record):
    """The warnings a finished case's summary.json recorded (empty otherwise)."""
    return [str(w) for w in (record.summary or {}).get("warnings") or []]


def warnings_text(record):
    # One line per case: a CSV cell, a terminal line and a table note stay one line each.
    return WARNING_SEPARATOR.join(" ".join(w.split()) for w in case_warnings(record))


def table_rows(records):
    """(columns, rows) of the sweep summary table, one row per case."""
    params, scalars = [], []
    for r in records:
        for k in r.parameters:
            if k not in params:
                params.append(k)
        if r.summary:
            for k in summary_scalars(r.summary):
                if k not in scalars and k not in ("case", "seed", "n_warnings"):
                    scalars.append(k)
    # Next to status and reason: a warning can make a case's numbers as doubtful as a failure.
    columns = (["case", "status", "reason", "n_warnings", "warnings", "seed"] + [f"param.{k}" for k in params]
               + scalars)
    rows = []
    for r in records:
        row = {"case": r.name, "status": r.status, "reason": r.reason, "seed": r.seed,
               "n_warnings": len(case_warnings(r)) if r.summary else None, "warnings": warnings_text(r)}
        for k in params:
            row[f"param.{k}"] = r.parameters.get(k)
        if r.summary:
            row.update({k: v for k, v in summary_scalars(r.summary).items() if k in scalars})
        rows.append(row)
    return columns, rows


def _cell(v):
    if v is None:
        return ""
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else ""
    return str(v)


def write_summary_csv(path, columns, rows):
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(columns)
        for row in rows:
            w.writerow([_cell(row.get(c)) for c in columns])


def _parse_cell(text):
    if text == "":
        return None
    if text in ("True", "False"):
        return text == "True"
    try:
        return int(text)
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        return text


def read_summary_csv(path):
    path = Path(path)
    if not path.is_file():
        raise InputFileError(path, "file not found")
    with open(path, newline="") as fh:
        data = list(csv.reader(fh))
    if not data:
        raise InputFileError(path, "empty file")
    columns = data[0]
    if "case" not in columns:
        raise InputFileError(path, "missing column 'case'", 1)
    rows = []
    for k, cells in enumerate(data[1:], start=2):
        if len(cells) != len(columns):
            raise InputFileError(path, f"expected {len(columns)} fields, found {len(cells)}", k)
        rows.append(upgrade({c: _parse_cell(x) for c, x in zip(columns, cells)}))
    # a file of an older schema is read under today's column names
    columns = list(rows[0]) if rows else columns
    return columns, rows


def records_from_csv(path):
    """CaseRecords of a stored summary.csv (results-ref/sweeps/NAME/): each
    row's param.* columns as its parameters, the rest as its summary, the
    warnings cell as its list of warnings. For the tables that need no raw
    files (Table 2), made again without the case folders."""
    _, rows = read_summary_csv(path)
    out = []
    for row in rows:
        params = {k[len("param."):]: v for k, v in row.items() if k.startswith("param.")}
        summ = {k: v for k, v in row.items() if not k.startswith("param.")}
        text = summ.get("warnings")
        summ["warnings"] = [w for w in str(text).split(WARNING_SEPARATOR) if w] if text else []
        meta = {"parameters": params, "seed": row.get("seed")}
        status = row.get("status") or "done"
        out.append(CaseRecord(str(row["case"]), Path(path).parent / str(row["case"]), status,
                              row.get("reason") or "", meta, summ if status == "done" else None))
    return out


# ---------------------------------------------------------------- varied parameters

def done(records):
    return [r for r in records if r.status == "done" and r.summary]


def varied_parameters(records):
    """Classes of numeric parameters that take more than one value among the
    finished cases. Parameters that vary together one-to-one (ks tied to kn,
    say) cannot be told apart by the data, so they form one class, named by
    its first member in ORDER."""
    recs = done(records)
    stands_for = sentinels()
    names = []
    for r in recs:
        for k, v in r.parameters.items():
            if k in SEED_KEYS or k in names or not _is_number(v):
                continue
            # a sentinel in every case is not a parameter of its own: it
            # follows the one it stands for
            if k in stands_for and all(x.raw_parameters.get(k) == stands_for[k][0] for x in recs):
                continue
            names.append(k)
    varied = [k for k in names if len({r.parameters.get(k) for r in recs}) > 1
              and all(_is_number(r.parameters.get(k)) for r in recs)]
    varied.sort(key=lambda k: (ORDER.index(k) if k in ORDER else len(ORDER), k))

    def one_to_one(a, b):
        fwd, back = {}, {}
        for r in recs:
            x, y = r.parameters[a], r.parameters[b]
            if fwd.setdefault(x, y) != y or back.setdefault(y, x) != x:
                return False
        return True

    classes = []
    for k in varied:
        for c in classes:
            if one_to_one(c[0], k):
                c.append(k)
                break
        else:
            classes.append([k])
    return classes


def varied_choices(records):
    """The parameters whose values are names (rolling_model) that take more
    than one value among the finished cases: never an axis, always a group."""
    recs = done(records)
    names = sorted({k for r in recs for k, v in r.parameters.items() if isinstance(v, str) and k not in SEED_KEYS
                    and k not in ("name", "preset")})
    return [k for k in names if len({r.parameters.get(k) for r in recs}) > 1]


def groups(records, pclass, all_classes):
    """Cases grouped by the values of every other varied class and of every
    varied choice (rolling_model); within a group only the parameter
    (class) pclass and the seed change."""
    others = [c[0] for c in all_classes if c is not pclass and c[0] != pclass[0]] + varied_choices(records)
    out = {}
    for r in done(records):
        key = tuple((k, r.parameters.get(k)) for k in others)
        out.setdefault(key, []).append(r)
    return out


def response(record, key):
    v = record.summary.get(key)
    return float(v) if _is_number(v) else float("nan")


def aggregate(group_records, param, key):
    """Per value of param: (x, mean, sample std over seeds or nan, n, values)."""
    by_x = {}
    for r in group_records:
        by_x.setdefault(r.parameters[param], []).append(response(r, key))
    out = []
    for x in sorted(by_x):
        v = np.array([y for y in by_x[x] if np.isfinite(y)])
        if v.size == 0:
            continue
        sd = float(np.std(v, ddof=1)) if v.size > 1 else float("nan")
        out.append((float(x), float(np.mean(v)), sd, int(v.size), v))
    return out
