"""Helpers of scripts/run_case.sh (run with /usr/bin/python3).

  validate [opts] -- NAME=VALUE ...        check the arguments, print the case setup
  bedstats DIR [opts] -- NAME=VALUE ...    DIR/bed.json from a bed built by inputs/bed.lmp
  finalize OUTDIR [opts] -- NAME=VALUE ... slab files, metadata.json of a finished drop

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


# ---------------------------------------------------------------- validate

def cmd_validate(a):
    try:
        assignments = P.parse_assignments(a.assignments)
        values = P.case_parameters(assignments)
    except P.ParameterError as e:
        for line in str(e).splitlines():
            print(f"run_case.sh: {line}", file=sys.stderr)
        return 2
    np_ = int(assignments.get("np", (1, "1"))[0])
    print(f"np {np_}")
    # overrides given by the user, plus the derived seed of the size classes
    for name, (v, _) in assignments.items():
        if name in P.RUN_CONTROL:
            continue
        print(f"var {name} {P.deck_value(v)}")
    print(f"var seed_psd {P.deck_value(values['seed_psd'])}")
    print(f"bedkey {P.bed_key(values, a.liggghts_version)}")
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
    }
    (d / "bed.json").write_text(json.dumps(bed, indent=2) + "\n")
    s = stats
    print(f"bed: {s['particles']} spheres (seed study: 5592), surface at {s['surface_z_m']:.4f} m, "
          f"solid fraction {s['solid_fraction_overall']:.3f} (seed: 0.53 at 5592 in 0.5 m), "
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
    return {"validate": cmd_validate, "bedstats": cmd_bedstats, "finalize": cmd_finalize}[a.cmd](a)


if __name__ == "__main__":
    sys.exit(main())
