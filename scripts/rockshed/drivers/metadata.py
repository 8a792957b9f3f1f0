"""What a finished drop leaves besides LIGGGHTS' own files: the slab files
under their final names, metadata.json (docs/run-outputs.md), and the one
line of results that run_case.sh ends with."""

import datetime
import json
import math
import re
import shutil
from pathlib import Path

from ..readers import time_of_step
from ..paths import git_commit, git_dirty
from .bedcache import number, read_keyvalues

# The soil's drop-only properties (inputs/drop.lmp): name -> (the bed's
# parameter it replaces, metadata key, the value that means "not given",
# as defaults.lmp states it).
DROP_SOIL = {"kn_drop": ("kn", "kn_N_m", 0), "ks_drop": ("ks", "ks_N_m", 0),
             "mu_soil_drop": ("mu_soil", "mu", -1)}


def drop_soil_given(values):
    """The drop-only soil properties given a value of their own."""
    return [n for n, (_, _, off) in DROP_SOIL.items() if values.get(n, off) != off]


def relabel_slab(raw):
    """raw/slab_lig/*.txt (LIGGGHTS names the force column v_slab_fz) and the
    last peak candidate of raw/slab_peak/ -> raw/slab/slab.<step>.txt with the
    column named fz. Only the header line changes."""
    src = raw / "slab_lig"
    peak = raw / "slab_peak"
    dst = raw / "slab"
    dst.mkdir(exist_ok=True)
    files = sorted(src.glob("slab.*.txt")) if src.is_dir() else []
    cands = sorted(peak.glob("slab.*.txt"), key=lambda p: int(p.name.split(".")[1])) if peak.is_dir() else []
    peak_file = cands[-1] if cands else None
    for f in files + ([peak_file] if peak_file else []):
        text = f.read_text()
        text = re.sub(r"^(ITEM: ATOMS id x y) v_slab_fz\s*$", r"\1 fz", text, count=1, flags=re.M)
        (dst / f.name).write_text(text)
    for d in (src, peak):
        if d.is_dir():
            shutil.rmtree(d)
    return len(list(dst.glob("slab.*.txt"))), (int(peak_file.name.split(".")[1]) if peak_file else None)


def commit_and_dirty():
    """The checkout's commit (or why there is none) and whether tracked
    files differ from it, as metadata.json records them."""
    commit = git_commit()
    if commit is None:
        commit = "unknown (git not found)" if shutil.which("git") is None else "none (no commit yet)"
    return commit, git_dirty()


def write_metadata(outdir, assignments, values, bed_json, bed_reused, lig_version, wall_time,
                   wall_time_drop, wall_time_bed, command):
    """OUTDIR/metadata.json of a finished drop (docs/run-outputs.md): every
    parameter, the seeds, the time step, the bed and its statistics, the
    versions and the commit, the wall times, the command. The slab files
    are given their final names first."""
    out = Path(outdir)
    raw = out / "raw"
    nslab, peak_step = relabel_slab(raw)
    drop = {k: number(v) for k, v in read_keyvalues(raw / "drop_summary.txt").items()}
    bed = json.loads(Path(bed_json).read_text())
    st = bed["stats"]
    g = values["g"]
    h = values["h"]
    sensors = []
    for k, name in enumerate(("P3", "P4", "P5", "P6", "P7")):
        sensors.append({"name": name, "x": values["sensor_x0"] + k * values["sensor_dx"], "y": 0.0,
                        "size": values["sensor_size"], "shape": "square",
                        "description": "vertical force of the spheres on the slab whose contact point lies in the square of this side centred at (x, y)"})
    commit, dirty = commit_and_dirty()
    # the sink after the impact at a longer step (docs/scene.md "The sink"):
    # where it began; the steps after it are dt_sink_s long
    sink = ({"step": int(drop["sink_step"]), "time_s": drop["sink_time_s"], "dt_s": drop["dt_sink_s"]}
            if isinstance(drop.get("sink_step"), (int, float)) and drop["sink_step"] >= 0 else None)
    meta = {
        "case": out.resolve().name,
        "preset": assignments["preset"][1],
        "soil": assignments["soil"][1],
        "parameters": {n: values[n] for n in values},
        "seed": int(values["seed"]),
        "seed_size_classes": int(values["seed_psd"]),
        "dt_s": drop["dt_s"],
        "dt_critical_s": drop.get("dt_crit_s"),
        "dt_sink_s": drop.get("dt_sink_s", 0),
        "sink": sink,
        "output_every_steps": drop.get("out_every_steps"),
        "output_interval_s": drop["dt_s"] * drop["out_every_steps"] if isinstance(drop.get("out_every_steps"), (int, float)) else None,
        "drop_start_step": 0,
        "np": int(assignments.get("np", (1, ""))[0]),
        "particles": st["particles"],
        "bed_thickness_m": values["thickness"],
        "surface_z_m": st["surface_z_m"],
        "block_radius_m": values["block_radius"],
        "block_mass_kg": values["block_mass"],
        "block_start_z_m": drop.get("block_z0_m"),
        "drop_height_m": h,
        # the soil's contact properties during the drop (kn_drop, ks_drop,
        # mu_soil_drop; the bed's where not given) and the settling under them
        "soil_during_drop": {
            **{unit: values[n if n in drop_soil_given(values) else bed]
               for n, (bed, unit, _) in DROP_SOIL.items()},
            "reequilibrated_s": drop.get("reequilibrated_s", 0)},
        "impact_velocity_m_s": math.sqrt(2.0 * g * h),
        "gravity_m_s2": g,
        "soil_mass_kg": drop.get("soil_mass_kg", st["soil_mass_kg"]),
        "sensors": sensors,
        "end": {"reason": drop.get("reason"), "time_s": drop.get("end_time_s"), "step": drop.get("end_step"),
                "criterion": f"block speed below rest_v = {values['rest_v']:g} m/s with a contact force, and the "
                             f"soil's kinetic energy below rest_ke_soil = {values['rest_ke_soil']:g} x the energy "
                             f"put in, for rest_time = {values['rest_time']:g} s, or t_max = {values['t_max']:g} s",
                "soil_kinetic_energy_J": drop.get("soil_kinetic_energy_J")},
        "peak_slab": {"force_N": drop.get("peak_slab_N"), "step": drop.get("peak_step"),
                      "time_s": (time_of_step(drop["peak_step"], drop["dt_s"], 0, sink)
                                 if isinstance(drop.get("peak_step"), (int, float)) else None),
                      "note": "at a check (every check_dt); raw/vtk/peak_* and the peak slab file are at this step"},
        "slab_files": nslab,
        "vtk": ({"before": ["vtk/before_particles.vtk", "vtk/before_contacts.vtp"],
                 "peak": ["vtk/peak_particles.vtk", "vtk/peak_contacts.vtp"],
                 "end": ["vtk/end_particles.vtk"]} if values["vtk"] == 1 else {}),
        "energy_note": ("e_elastic = normal and tangential springs of every contact, walls included "
                        "(compute energy/budget, docs/compute_energy_budget.md)"
                        if values.get("energy_tangential", 1) == 1 else
                        "e_elastic = normal springs of all contacts + normal and tangential springs of the walls; "
                        "the tangential springs between spheres are left out (energy_tangential=0)"),
        "bed": {"key": bed["key"], "path": str(Path(bed_json).parent), "reused": bool(bed_reused),
                "np_built": bed.get("np"), "wall_time_s": bed.get("wall_time_s"), "stats": st},
        "liggghts_version": lig_version,
        "git_commit": commit,
        "git_dirty": dirty,
        "wall_time_s": wall_time,
        "wall_time_drop_s": wall_time_drop,
        "wall_time_bed_s": wall_time_bed,
        "command": command,
        "finished": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
    }
    (out / "metadata.json").write_text(json.dumps(meta, indent=2) + "\n")
    return meta



def _fmt(v, scale, digits=4):
    if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v):
        return None
    return f"{v * scale:.{digits}g}"


def end_line(outdir):
    """One line of results in kN, ms and mm, taken from summary.json (and the
    end reason from metadata.json), so that it says what the files say."""
    out = Path(outdir)
    summ = json.loads((out / "summary.json").read_text())
    try:
        meta = json.loads((out / "metadata.json").read_text())
    except (OSError, ValueError):
        meta = {}
    parts = []
    for label, key, tkey in (("peak slab load", "peak_slab_force_N", "time_of_peak_slab_force_s"),
                             ("peak block force", "peak_block_force_N", "time_of_peak_block_force_s")):
        f, t = _fmt(summ.get(key), 1e-3), _fmt(summ.get(tkey), 1e3, 3)
        if f is not None:
            parts.append(f"{label} {f} kN" + (f" at {t} ms" if t is not None else ""))
    # the headline measures first: defined in every case with a contact
    pen = _fmt(summ.get("penetration_end_of_deceleration_m"), 1e3)
    if pen is not None:
        parts.append(f"penetration at the end of deceleration {pen} mm")
    dur = _fmt(summ.get("impact_duration_s"), 1e3, 3)
    if dur is not None:
        parts.append(f"impact {dur} ms")
    pen = _fmt(summ.get("max_penetration_m"), 1e3)
    if pen is not None:
        parts.append(f"max penetration {pen} mm")
    sink = _fmt(summ.get("block_sink_rate_at_rest_m_s"), 1e3, 3)
    if sink is not None:
        parts.append(f"still sinking {sink} mm/s at rest")
    end = meta.get("end", {})
    te = _fmt(end.get("time_s"), 1e3, 4)
    if end.get("reason") and te is not None:
        parts.append(f"ended ({end['reason']}) at {te} ms")
    return "; ".join(parts) if parts else "no impact quantities in summary.json"
