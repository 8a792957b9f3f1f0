"""summary.json of one run folder: every scalar result, in SI units.

Key names end in their unit (_m, _s, _N, _J, _m_s, _m_s2, _kg); keys without
a unit suffix are dimensionless or counts. NaN (undefined) is written as null.
"""

import json
import math
import platform
from pathlib import Path

import numpy as np

from . import __version__
from .analysis import analyze, slab_frame_at
from .energy import DEFAULT_TOLERANCE
from .readers import load_run

SCHEMA = "rockshed-summary/2"

# rockshed-summary/1 named the end of the deceleration (the earlier of the
# first stop and the contact force back to the weight) "end of impact", and
# called "end of deceleration" the force back to the weight alone. Summaries
# of that schema (results-ref/ holds many) are read under today's names: the
# keys renamed all at once, since one old name is another's new name.
LEGACY_KEYS = {
    "time_of_end_of_deceleration_s": "time_of_force_back_to_weight_s",
    "time_of_end_of_impact_s": "time_of_end_of_deceleration_s",
    "end_of_impact_by": "end_of_deceleration_by",
    "penetration_end_of_impact_m": "penetration_end_of_deceleration_m",
    "velocity_end_of_impact_m_s": "velocity_end_of_deceleration_m_s",
}
LEGACY_VALUES = {"end_of_deceleration_by": {"end of deceleration": "force back to weight"}}


def upgrade(summary):
    """A summary (summary.json, or a flattened summary.csv row) under the
    keys of SCHEMA; one of schema rockshed-summary/1 renamed, any other
    returned as it is."""
    if not isinstance(summary, dict) or summary.get("schema") != "rockshed-summary/1":
        return summary
    out = {LEGACY_KEYS.get(k, k): v for k, v in summary.items()}
    for k, values in LEGACY_VALUES.items():
        if out.get(k) in values:
            out[k] = values[out[k]]
    out["schema"] = SCHEMA
    return out


def _clean(v):
    """JSON-safe value: numpy scalars to Python, NaN and inf to None."""
    if isinstance(v, dict):
        return {k: _clean(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_clean(x) for x in v]
    if isinstance(v, (np.bool_, bool)):
        return bool(v)
    if isinstance(v, (np.integer,)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        v = float(v)
        return v if math.isfinite(v) else None
    return v


def software_versions():
    import matplotlib
    return {"rockshed": __version__, "python": platform.python_version(),
            "numpy": np.__version__, "matplotlib": matplotlib.__version__}


def build_summary(analysis):
    run = analysis.run
    meta = run.metadata
    s = analysis.scalars
    out = {
        "schema": SCHEMA,
        "case": run.case,
        "seed": meta.get("seed"),
        "particles": meta.get("particles"),
        "bed_thickness_m": meta.get("bed_thickness_m"),
        "dt_s": meta["dt_s"],
        "drop_height_m": meta.get("drop_height_m", meta["parameters"].get("h")),
        "block_mass_kg": run.mass,
        "block_radius_m": meta.get("block_radius_m"),
        "gravity_m_s2": run.gravity,
        "release_velocity_m_s": meta.get("impact_velocity_m_s"),
    }
    out.update(s)
    peak_frame = slab_frame_at(run, s["time_of_peak_slab_force_s"])
    if peak_frame is not None:
        out["slab_map_time_s"] = peak_frame.time_s
        out["slab_map_total_force_N"] = float(np.sum(peak_frame.fz))
    out["wall_time_s"] = meta.get("wall_time_s")
    out["warnings"] = list(analysis.warnings)
    out["parameters"] = dict(meta["parameters"])
    out["provenance"] = {
        "liggghts_version": meta.get("liggghts_version"),
        "git_commit": meta.get("git_commit"),
        "command": meta.get("command"),
        "np": meta.get("np"),
        "postprocessing": software_versions(),
        "definitions": "docs/postprocessing.md",
    }
    return _clean(out)


def summarize(rundir, energy_tolerance=DEFAULT_TOLERANCE, write=True):
    """Analyse a run folder; write RUNDIR/summary.json; return (summary, analysis)."""
    run = load_run(rundir)
    analysis = analyze(run, energy_tolerance)
    summary = build_summary(analysis)
    if write:
        write_json(Path(rundir) / "summary.json", summary)
        write_sensor_table(analysis)
    return summary, analysis


SENSOR_TABLE = Path("processed") / "slab_force_from_sensors.txt"


def write_sensor_table(analysis):
    """RUNDIR/processed/slab_force_from_sensors.txt: time, each gauge's
    pressure and ring share, their sum, and the DEM total at the same times
    (same '# name[unit]' format as raw/, readable by readers.read_table)."""
    load = analysis.sensor_load
    if load is None:
        return None
    path = Path(analysis.run.path) / SENSOR_TABLE
    path.parent.mkdir(exist_ok=True)
    cols = [("time", "s", load.time)]
    cols += [(f"p_{r.name}", "Pa", load.pressures[r.name]) for r in load.rings]
    cols += [(f"ring_{r.name}", "N", load.pressures[r.name] * r.area_m2) for r in load.rings]
    cols += [("slab_fz_sensors", "N", load.force),
             ("slab_fz", "N", np.interp(load.time, analysis.t, analysis.slab_fz))]
    ring_text = "; ".join(f"{r.name}: r = {r.radius_m:g} m, ring {r.inner_m:g} to "
                          + (f"{r.outer_m:g} m" if math.isfinite(r.outer_m) else "the slab edge")
                          + f", {r.area_m2:.6g} m^2" for r in load.rings)
    with open(path, "w") as fh:
        fh.write(f"# slab load from the gauges (docs/postprocessing.md); rings: {ring_text}; outermost ring to the {load.edge}\n")
        fh.write("# " + " ".join(f"{n}[{u}]" for n, u, _ in cols) + "\n")
        np.savetxt(fh, np.column_stack([c for _, _, c in cols]), fmt="%.10g")
    return path


def write_json(path, obj):
    Path(path).write_text(json.dumps(_clean(obj), indent=2, allow_nan=False) + "\n")


def flatten(d, prefix=""):
    """{'a': {'b': 1}} -> {'a.b': 1}; lists are dropped (not scalars)."""
    out = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(flatten(v, key + "."))
        elif not isinstance(v, (list, tuple)):
            out[key] = v
    return out
