"""Helpers of scripts/run_case.sh (run with /usr/bin/python3).

  validate [opts] -- NAME=VALUE ...        check the arguments, print the case setup
                                           (--plan: what will run, for run_case.sh --check)
  checkbed DIR KEY                         is the cached bed DIR usable? (exit 1 and why if not)
  bedstats DIR [opts] -- NAME=VALUE ...    DIR/bed.json from a bed built by inputs/bed.lmp
  finalize OUTDIR [opts] -- NAME=VALUE ... slab files, metadata.json of a finished drop
  endline OUTDIR                           the end line of run_case.sh, from summary.json

The run folder layout is docs/run-outputs.md.
"""

import argparse
import datetime
import json
import math
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import params as P  # noqa: E402
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from rockshed.seed_study import SEED_SOLID_FRACTION, SEED_SPHERES  # noqa: E402


# ---------------------------------------------------------------- validate

# The soil's drop-only properties (inputs/drop.lmp): name -> (the bed's
# parameter it replaces, metadata key, the value that means "not given",
# as defaults.lmp states it).
DROP_SOIL = {"kn_drop": ("kn", "kn_N_m", 0), "ks_drop": ("ks", "ks_N_m", 0),
             "mu_soil_drop": ("mu_soil", "mu", -1)}


def drop_soil_given(values):
    """The drop-only soil properties given a value of their own."""
    return [n for n, (_, _, off) in DROP_SOIL.items() if values.get(n, off) != off]


def cmd_validate(a):
    prog = a.prog
    try:
        assignments = P.parse_assignments(a.assignments)
        values = P.case_parameters(assignments)
        errors, warnings = P.check_together(values, assignments, a.command)
        if errors:
            raise P.ParameterError("\n".join(errors))
    except P.ParameterError as e:
        for line in str(e).splitlines():
            print(f"{prog}: {line}", file=sys.stderr)
        return 2
    if a.errors_only:
        return 0
    for w in warnings:
        print(f"{prog}: warning: {w}", file=sys.stderr)
    np_ = int(assignments.get("np", (1, "1"))[0])
    key = P.bed_key(values, a.liggghts_version)
    if a.plan:
        print_plan(assignments, values, np_, key, a.cache)
        return 0
    print(f"np {np_}")
    # overrides given by the user, plus the derived seed of the size classes
    for name, (v, _) in assignments.items():
        if name in P.RUN_CONTROL:
            continue
        print(f"var {name} {P.deck_value(v)}")
    print(f"var seed_psd {P.deck_value(values['seed_psd'])}")
    print(f"bedkey {key}")
    return 0


def print_plan(assignments, values, np_, key, cache):
    """What run_case.sh OUTDIR ARGS would run, in words (run_case.sh --check)."""
    params = P.read_defaults()
    changed = [f"{n}={t}" for n, (v, t) in assignments.items() if n not in P.RUN_CONTROL]
    print("run_case.sh --check: the arguments are accepted; a case with them would run:")
    print(f"  preset      {assignments['preset'][1]}"
          + ("" if assignments["preset"][1] == "reference" else " (inputs/presets.txt)"))
    print(f"  changed     {' '.join(changed) if changed else 'nothing (the defaults of inputs/defaults.lmp)'}")
    print(f"  ranks       {np_}" + (" (serial, no mpirun)" if np_ == 1 else " MPI ranks (mpirun)"))
    bed = Path(cache) / key if cache else None
    soil = ", ".join(f"{n}={P.deck_value(values[n])}" for n in ("L", "thickness", "r_min", "r_max", "seed"))
    if bed is not None and not check_bed(bed, key):
        st = json.loads((bed / "bed.json").read_text()).get("stats", {})
        print(f"  bed         cached: {bed} ({st.get('particles', '?')} spheres), reused "
              "(reading it takes seconds)")
    else:
        where = f" into {bed}" if bed is not None else ""
        print(f"  bed         not cached: built first{where} ({soil}); the reference bed takes "
              "about 35 s on one core (README.md)")
    drop_soil = [f"{n}={P.deck_value(values[n])}" for n in drop_soil_given(values)]
    if drop_soil:
        print(f"  soil        during the drop {', '.join(drop_soil)}: the bed is brought back to rest under "
              "them before the release (docs/scene.md, 'Drop-only soil properties')")
    v0 = math.sqrt(2.0 * values["g"] * values["h"])
    print(f"  drop        h = {values['h']:g} m (v0 = {v0:.3g} m/s), block {values['block_mass']:g} kg, "
          f"R = {values['block_radius']:g} m; until rest or t_max = {values['t_max']:g} s")
    print(f"  outputs     a row every {values['out_dt'] * 1e3:g} ms, slab maps every "
          f"{values['slab_dt'] * 1e3:g} ms up to {values['slab_tmax'] * 1e3:g} ms, "
          f"VTK {'on' if values['vtk'] == 1 else 'off'} (docs/run-outputs.md)")
    del params


def check_bed(bed, key):
    """None if the cached bed folder BED is usable for KEY, else why not:
    bed.json must be the JSON that bedstats wrote for this key, and
    bed.restart must have the size and checksum it recorded (a bed cut short
    by a full disk or a killed copy must never be reused)."""
    bed = Path(bed)
    meta, restart = bed / "bed.json", bed / "bed.restart"
    if not meta.is_file() or not restart.is_file():
        return "bed.json or bed.restart is missing"
    try:
        info = json.loads(meta.read_text())
    except (ValueError, UnicodeDecodeError) as e:
        return f"bed.json is not valid JSON ({e})"
    if not isinstance(info, dict) or not isinstance(info.get("stats"), dict):
        return "bed.json has no bed statistics"
    if info.get("key") != key:
        return f"bed.json is for key {info.get('key')!r}, not {key}"
    rec = info.get("restart")
    if not isinstance(rec, dict) or "sha256" not in rec or "bytes" not in rec:
        return "bed.json records no checksum of bed.restart (a bed cached by an older version)"
    size = restart.stat().st_size
    if size != rec["bytes"]:
        return f"bed.restart has {size} bytes, bed.json recorded {rec['bytes']} (truncated?)"
    if file_sha256(restart) != rec["sha256"]:
        return "bed.restart does not match the checksum recorded in bed.json"
    return None


def file_sha256(path):
    import hashlib
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def cmd_checkbed(a):
    why = check_bed(a.dir, a.key)
    if why:
        print(why)
        return 1
    return 0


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
    pen = _fmt(summ.get("max_penetration_m"), 1e3)
    if pen is not None:
        parts.append(f"max penetration {pen} mm")
    dur = _fmt(summ.get("impact_duration_s"), 1e3, 3)
    if dur is not None:
        parts.append(f"impact {dur} ms")
    end = meta.get("end", {})
    te = _fmt(end.get("time_s"), 1e3, 4)
    if end.get("reason") and te is not None:
        parts.append(f"ended ({end['reason']}) at {te} ms")
    return "; ".join(parts) if parts else "no impact quantities in summary.json"


def cmd_endline(a):
    try:
        print(end_line(a.outdir))
    except (OSError, ValueError) as e:
        print(f"(no summary: {e})")
    return 0


# ---------------------------------------------------------------- dumps

def read_dump(path):
    """(timestep, column names, rows as list of float lists) of a LIGGGHTS
    dump custom text file (first snapshot)."""
    lines = Path(path).read_text().splitlines()
    step = int(lines[lines.index("ITEM: TIMESTEP") + 1].split()[0])
    k = next(i for i, s in enumerate(lines) if s.startswith("ITEM: NUMBER OF ATOMS"))
    n = int(lines[k + 1].split()[0])
    k = next(i for i, s in enumerate(lines) if s.startswith("ITEM: ATOMS"))
    names = lines[k].split()[2:]
    rows = [[float(t) for t in s.split()] for s in lines[k + 1:k + 1 + n]]
    return step, names, rows


def read_keyvalues(path):
    out = {}
    for line in Path(path).read_text().splitlines():
        parts = line.split(None, 1)
        if len(parts) == 2:
            out[parts[0]] = parts[1].strip()
    return out


def _num(text):
    try:
        v = float(text)
    except (TypeError, ValueError):
        return text
    return int(v) if v == int(v) and abs(v) < 2**53 and "." not in text and "e" not in text.lower() else v


# ---------------------------------------------------------------- bed statistics

def bed_statistics(atoms_path, L, thickness, r_max):
    """Counts, mass and packing of a settled bed, measured from the spheres.

    Surface level: the horizontally averaged solid fraction phi(z) (exact
    sphere cross-sections, 1 mm bins) falls, near the top, to half of its
    mean phi_ref over the middle of the bed (0.3..0.7 of the thickness); a
    sharp surface there holds the same solid as the rough one. Also given:
    the mean over square cells (side 2 r_max) of the highest sphere top.
    """
    import numpy as np

    step, names, rows = read_dump(atoms_path)
    d = np.array(rows)
    col = {n: d[:, i] for i, n in enumerate(names)}
    r, z, x, y, m = col["radius"], col["z"], col["x"], col["y"], col["mass"]
    top = float((z + r).max())
    dz = 1e-3
    zs = np.arange(0.0, top + dz, dz) + 0.5 * dz
    area = np.zeros_like(zs)
    for zc, rc in zip(z, r):
        lo, hi = np.searchsorted(zs, [zc - rc, zc + rc])
        seg = zs[lo:hi]
        area[lo:hi] += np.pi * np.clip(rc * rc - (seg - zc) ** 2, 0.0, None)
    phi = area / (L * L)
    mid = (zs > 0.3 * thickness) & (zs < 0.7 * thickness)
    phi_ref = float(phi[mid].mean())
    # first level from the top down where phi reaches half of phi_ref
    above = np.nonzero(phi >= 0.5 * phi_ref)[0]
    k = int(above[-1])
    if k + 1 < len(zs):
        # interpolate between bin k (>= half) and k+1 (< half)
        f0, f1 = phi[k], phi[k + 1]
        surface = float(zs[k] + dz * (f0 - 0.5 * phi_ref) / (f0 - f1)) if f0 != f1 else float(zs[k])
    else:
        surface = float(zs[k])
    cell = 2.0 * r_max
    nc = max(1, int(round(L / cell)))
    ix = np.clip(((x + 0.5 * L) / L * nc).astype(int), 0, nc - 1)
    iy = np.clip(((y + 0.5 * L) / L * nc).astype(int), 0, nc - 1)
    tops = np.full((nc, nc), np.nan)
    for i, j, t in zip(ix, iy, z + r):
        if not (tops[i, j] >= t):
            tops[i, j] = t
    volume = float((4.0 / 3.0 * np.pi * r ** 3).sum())
    radii, counts = np.unique(np.round(r, 9), return_counts=True)
    return {
        "particles": int(len(r)),
        "soil_mass_kg": float(m.sum()),
        "solid_volume_m3": volume,
        "surface_z_m": surface,
        "surface_definition": "height where the horizontally averaged solid fraction falls to half its mean over 0.3-0.7 of the thickness",
        "top_envelope_mean_m": float(np.nanmean(tops)),
        "top_envelope_cell_m": cell,
        "highest_point_m": top,
        "solid_fraction_mid": phi_ref,
        "solid_fraction_overall": volume / (L * L * surface),
        "solid_fraction_at_thickness": volume / (L * L * thickness),
        "size_classes": [{"radius_m": float(a), "count": int(c)} for a, c in zip(radii, counts)],
        "step": step,
    }


def cmd_bedstats(a):
    d = Path(a.dir)
    values = P.case_parameters(P.parse_assignments(a.assignments))
    stats = bed_statistics(d / "bed_atoms.txt", values["L"], values["thickness"], values["r_max"])
    summ = read_keyvalues(d / "bed_summary.txt")
    line = summ.get("ROCKSHED-BED:", "")
    tok = line.split()
    kv = {tok[i]: _num(tok[i + 1]) for i in range(0, len(tok) - 1)
          if tok[i] in ("particles", "mass", "weight", "slab", "step", "dt")}
    stats["weight_N"] = kv.get("weight")
    stats["slab_load_at_rest_N"] = kv.get("slab")
    if isinstance(kv.get("weight"), float) and isinstance(kv.get("slab"), float):
        stats["slab_load_over_weight"] = kv["slab"] / kv["weight"]
    stats["dt_s"] = kv.get("dt")
    bed = {
        "key": a.key,
        "parameters": P.bed_parameters(values),
        "stats": stats,
        "np": a.np,
        "wall_time_s": a.wall_time,
        "liggghts_version": a.liggghts_version,
        "built": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        # checked before every reuse (check_bed): a cut-short restart is never reused
        "restart": {"bytes": (d / "bed.restart").stat().st_size, "sha256": file_sha256(d / "bed.restart")},
    }
    (d / "bed.json").write_text(json.dumps(bed, indent=2) + "\n")
    s = stats
    print(f"bed: {s['particles']} spheres (seed study: {SEED_SPHERES}), surface at {s['surface_z_m']:.4f} m, "
          f"solid fraction {s['solid_fraction_overall']:.3f} (seed: {SEED_SOLID_FRACTION} at {SEED_SPHERES} in 0.5 m), "
          f"slab load / weight at rest {s.get('slab_load_over_weight', float('nan')):.5f}")
    return 0


# ---------------------------------------------------------------- finalize a drop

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


def git_commit(repo):
    try:
        out = subprocess.run(["git", "-C", str(repo), "rev-parse", "HEAD"], capture_output=True, text=True)
        commit = out.stdout.strip() if out.returncode == 0 else "none (no commit yet)"
        st = subprocess.run(["git", "-C", str(repo), "status", "--porcelain", "--untracked-files=no"],
                            capture_output=True, text=True)
        dirty = bool(st.stdout.strip()) if st.returncode == 0 else None
        return commit, dirty
    except OSError:
        return "unknown (git not found)", None


def cmd_finalize(a):
    out = Path(a.outdir)
    raw = out / "raw"
    assignments = P.parse_assignments(a.assignments)
    values = P.case_parameters(assignments)
    nslab, peak_step = relabel_slab(raw)
    drop = {k: _num(v) for k, v in read_keyvalues(raw / "drop_summary.txt").items()}
    bed = json.loads(Path(a.bed_json).read_text())
    st = bed["stats"]
    g = values["g"]
    h = values["h"]
    sensors = []
    for k, name in enumerate(("P3", "P4", "P5", "P6", "P7")):
        sensors.append({"name": name, "x": values["sensor_x0"] + k * values["sensor_dx"], "y": 0.0,
                        "size": values["sensor_size"], "shape": "square",
                        "description": "vertical force of the spheres on the slab whose contact point lies in the square of this side centred at (x, y)"})
    commit, dirty = git_commit(P.REPO)
    meta = {
        "case": out.resolve().name,
        "preset": assignments["preset"][1],
        "parameters": {n: values[n] for n in values},
        "seed": int(values["seed"]),
        "seed_size_classes": int(values["seed_psd"]),
        "dt_s": drop["dt_s"],
        "dt_critical_s": drop.get("dt_crit_s"),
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
                "criterion": f"block speed below rest_v = {values['rest_v']:g} m/s with a contact force for "
                             f"rest_time = {values['rest_time']:g} s, or t_max = {values['t_max']:g} s"},
        "peak_slab": {"force_N": drop.get("peak_slab_N"), "step": drop.get("peak_step"),
                      "time_s": (drop["peak_step"] * drop["dt_s"]) if isinstance(drop.get("peak_step"), (int, float)) else None,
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
        "bed": {"key": bed["key"], "path": str(Path(a.bed_json).parent), "reused": a.bed_reused == "yes",
                "np_built": bed.get("np"), "wall_time_s": bed.get("wall_time_s"), "stats": st},
        "liggghts_version": a.liggghts_version,
        "git_commit": commit,
        "git_dirty": dirty,
        "wall_time_s": a.wall_time,
        "wall_time_drop_s": a.wall_time_drop,
        "wall_time_bed_s": a.wall_time_bed,
        "command": a.command,
        "finished": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
    }
    (out / "metadata.json").write_text(json.dumps(meta, indent=2) + "\n")
    return 0


def main(argv=None):
    ap = argparse.ArgumentParser(prog="rockshed_case")
    sub = ap.add_subparsers(dest="cmd", required=True)
    v = sub.add_parser("validate")
    v.add_argument("--liggghts-version", default="")
    v.add_argument("--command", choices=("drop", "calibration"), default="drop")
    v.add_argument("--prog", default="run_case.sh")
    v.add_argument("--plan", action="store_true")
    v.add_argument("--errors-only", action="store_true",
                   help="only refuse (exit 2 with the messages); print nothing when accepted")
    v.add_argument("--cache", default="")
    c = sub.add_parser("checkbed")
    c.add_argument("dir")
    c.add_argument("key")
    e = sub.add_parser("endline")
    e.add_argument("outdir")
    b = sub.add_parser("bedstats")
    b.add_argument("dir")
    b.add_argument("--key", default="")
    b.add_argument("--np", type=int, default=1)
    b.add_argument("--wall-time", type=float, default=None)
    b.add_argument("--liggghts-version", default="")
    f = sub.add_parser("finalize")
    f.add_argument("outdir")
    f.add_argument("--bed-json", required=True)
    f.add_argument("--bed-reused", default="no")
    f.add_argument("--liggghts-version", default="")
    f.add_argument("--wall-time", type=float, default=None)
    f.add_argument("--wall-time-drop", type=float, default=None)
    f.add_argument("--wall-time-bed", type=float, default=None)
    f.add_argument("--command", default="")
    argv = list(sys.argv[1:] if argv is None else argv)
    # the case's NAME=VALUE arguments follow "--"
    assignments = []
    if "--" in argv:
        k = argv.index("--")
        argv, assignments = argv[:k], argv[k + 1:]
    a = ap.parse_args(argv)
    a.assignments = assignments
    return {"validate": cmd_validate, "bedstats": cmd_bedstats, "finalize": cmd_finalize,
            "checkbed": cmd_checkbed, "endline": cmd_endline}[a.cmd](a)


if __name__ == "__main__":
    sys.exit(main())
