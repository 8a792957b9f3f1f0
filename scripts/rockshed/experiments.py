"""Digitised experimental series: CSV format, validating loader, writer, matching.

Format (results-ref/experiments/README.md is the user's copy of this): one CSV
file holds any number of series, one row per point, with the header

    test_id,drop_height_m,block_mass_kg,bed_thickness_m,quantity,kind,time_s,value,unit,source,figure,digitised_by

and an optional trailing 'notes' column. Lines starting with '#' are comments.
Values are in the project's frame (docs/run-outputs.md): z up, so a falling
block has negative velocity and its deceleration is a positive acceleration;
penetration is positive into the soil; slab force positive pushing down.
time_s is the time since first contact of the block with the soil.
"""

import csv
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import InputFileError

COLUMNS = ["test_id", "drop_height_m", "block_mass_kg", "bed_thickness_m", "quantity", "kind",
           "time_s", "value", "unit", "source", "figure", "digitised_by"]
OPTIONAL = ["notes"]
PROVENANCE = ("source", "figure", "digitised_by")
KINDS = ("series", "peak")
QUANTITY_UNITS = {
    "penetration": "m",
    "slab_force": "N",
    "block_velocity": "m/s",
    "block_acceleration": "m/s^2",
}
_SENSOR = re.compile(r"^sensor_force_([A-Za-z0-9]+)$")
# The pressure gauges of the scene: the sensor regions rP3..rP7 of
# inputs/drop.lmp (a test checks that the two lists agree). A series of
# another gauge could never be overlaid on a run, so it is refused.
SCENE_SENSORS = ("P3", "P4", "P5", "P6", "P7")


def expected_unit(quantity):
    if quantity in QUANTITY_UNITS:
        return QUANTITY_UNITS[quantity]
    if _SENSOR.match(quantity):
        return "N"
    return None


@dataclass
class ExperimentSeries:
    test_id: str
    quantity: str
    kind: str
    drop_height_m: float
    block_mass_kg: float
    bed_thickness_m: float
    time_s: np.ndarray     # nan where a peak's time is not known
    value: np.ndarray
    unit: str
    source: str
    figure: str
    digitised_by: str
    notes: str = ""
    path: str = ""

    @property
    def label(self):
        return f"experiment {self.test_id} ({self.source}, {self.figure}; digitised by {self.digitised_by})"


def _number(path, line, col, text, allow_empty=False):
    text = text.strip()
    if text == "" and allow_empty:
        return float("nan")
    try:
        v = float(text)
    except ValueError:
        raise InputFileError(path, f"column '{col}': '{text}' is not a number", line) from None
    if not math.isfinite(v):
        raise InputFileError(path, f"column '{col}': {text} (values must be finite)", line)
    return v


def read_experiments(path):
    """All series of one CSV file, validated."""
    path = Path(path)
    if not path.is_file():
        raise InputFileError(path, "file not found")
    raw = path.read_text(errors="replace").splitlines()
    numbered = [(k + 1, s) for k, s in enumerate(raw) if s.strip() and not s.lstrip().startswith("#")]
    if not numbered:
        raise InputFileError(path, "empty file")
    header_line, header_text = numbered[0]
    header = [h.strip() for h in next(csv.reader([header_text]))]
    for col in COLUMNS:
        if col not in header:
            raise InputFileError(path, f"missing column '{col}'", header_line)
    unknown = [h for h in header if h not in COLUMNS + OPTIONAL]
    if unknown:
        raise InputFileError(path, f"unknown column(s) {', '.join(unknown)}", header_line)
    if len(numbered) == 1:
        raise InputFileError(path, "header but no data rows")

    groups = {}
    for line, text in numbered[1:]:
        cells = next(csv.reader([text]))
        if len(cells) != len(header):
            raise InputFileError(path, f"expected {len(header)} fields, found {len(cells)}", line)
        row = {h: c.strip() for h, c in zip(header, cells)}
        q, kind = row["quantity"], row["kind"]
        unit = expected_unit(q)
        if unit is None:
            raise InputFileError(path, f"unknown quantity '{q}' (known: {', '.join(QUANTITY_UNITS)}, sensor_force_<name>)", line)
        m_sensor = _SENSOR.match(q)
        if m_sensor and m_sensor.group(1) not in SCENE_SENSORS:
            raise InputFileError(path, f"quantity '{q}': the scene has no sensor {m_sensor.group(1)} "
                                 f"(its sensors: {', '.join(SCENE_SENSORS)})", line)
        if kind not in KINDS:
            raise InputFileError(path, f"kind must be 'series' or 'peak', got '{kind}'", line)
        if row["unit"] != unit:
            raise InputFileError(path, f"quantity '{q}' must be in [{unit}], got [{row['unit']}]; convert to SI", line)
        if not row["test_id"]:
            raise InputFileError(path, "empty test_id", line)
        for col in PROVENANCE:
            if not row[col]:
                raise InputFileError(path, f"empty provenance column '{col}'", line)
        h = _number(path, line, "drop_height_m", row["drop_height_m"])
        m = _number(path, line, "block_mass_kg", row["block_mass_kg"])
        b = _number(path, line, "bed_thickness_m", row["bed_thickness_m"])
        if h <= 0 or m <= 0 or b <= 0:
            raise InputFileError(path, "drop_height_m, block_mass_kg and bed_thickness_m must be positive", line)
        t = _number(path, line, "time_s", row["time_s"], allow_empty=(kind == "peak"))
        v = _number(path, line, "value", row["value"])
        key = (row["test_id"], q, kind)
        fixed = (h, m, b, row["source"], row["figure"], row["digitised_by"])
        g = groups.setdefault(key, {"fixed": fixed, "t": [], "v": [], "lines": [], "notes": row.get("notes", "")})
        if g["fixed"] != fixed:
            raise InputFileError(path, f"series {key[0]}/{q}/{kind}: test conditions or provenance differ from its first row (line {g['lines'][0]})", line)
        g["t"].append(t)
        g["v"].append(v)
        g["lines"].append(line)

    out = []
    for (test_id, q, kind), g in groups.items():
        t = np.array(g["t"])
        if kind == "peak" and len(t) != 1:
            raise InputFileError(path, f"{test_id}/{q}: {len(t)} peak rows, expected one", g["lines"][1])
        if kind == "series":
            d = np.diff(t)
            if (d <= 0).any():
                k = int(np.argmax(d <= 0)) + 1
                raise InputFileError(path, f"{test_id}/{q}: time_s does not increase", g["lines"][k])
        h, m, b, src, fig, dig = g["fixed"]
        out.append(ExperimentSeries(test_id=test_id, quantity=q, kind=kind, drop_height_m=h, block_mass_kg=m,
                                    bed_thickness_m=b, time_s=t, value=np.array(g["v"]), unit=expected_unit(q),
                                    source=src, figure=fig, digitised_by=dig, notes=g["notes"], path=str(path)))
    return out


def write_experiments(path, series):
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(COLUMNS + OPTIONAL)
        for s in series:
            for t, v in zip(s.time_s, s.value):
                w.writerow([s.test_id, repr(s.drop_height_m), repr(s.block_mass_kg), repr(s.bed_thickness_m),
                            s.quantity, s.kind, "" if not np.isfinite(t) else repr(float(t)), repr(float(v)),
                            s.unit, s.source, s.figure, s.digitised_by, s.notes])


def csv_files(directory):
    """The *.csv files of a folder, or [directory] itself when it is a file."""
    d = Path(directory)
    if d.is_file():
        return [d]
    if not d.is_dir():
        raise InputFileError(d, "no such file or folder")
    return sorted(p for p in d.iterdir() if p.suffix.lower() == ".csv" and p.is_file())


def load_directory(directory):
    """All series of all *.csv files in directory (none is fine)."""
    out = []
    for p in csv_files(directory):
        out.extend(read_experiments(p))
    return out


def matching(series, drop_height_m=None, block_mass_kg=None, bed_thickness_m=None, rel_tol=0.02):
    """Series of the same test conditions as a run; a condition the run does
    not state (None) is not used to filter."""
    def close(a, b):
        return b is None or abs(a - b) <= rel_tol * abs(b)
    return [s for s in series if close(s.drop_height_m, drop_height_m)
            and close(s.block_mass_kg, block_mass_kg) and close(s.bed_thickness_m, bed_thickness_m)]
