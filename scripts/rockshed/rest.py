"""When a drop would have been called at rest under the block-alone rule and
under each soil threshold (`rockshed-post rest RUNDIR ...`, docs/scene.md
"End of the drop").

From a run's time series, with the deck's own definitions: the block is slow
when its speed is below rest_v and the soil pushes on it (block_fz > 0); the
soil is still when its kinetic energy (ke_soil: translation and rotation of
its spheres) is below a fraction of the deck's energy put in, the block's
kinetic energy at release plus its potential energy above the slab; at rest
is the first time either has held for rest_time. Run the drop with a small
rest_ke_soil (and a t_max) to see every threshold above it.
"""

from pathlib import Path

import numpy as np

from .analysis import read_keyvalues
from .readers import load_run

FRACTIONS = (1e-4, 3e-5, 1e-5, 3e-6, 1e-6)


def first_held(t, ok, hold):
    """First time at which ok has held for hold seconds (rows unevenly
    spaced), or None."""
    start = None
    for tk, okk in zip(t, ok):
        if okk:
            start = tk if start is None else start
            if tk - start >= hold - 1e-12:
                return float(tk)
        else:
            start = None
    return None


def deck_energy_input(run):
    kv = read_keyvalues(run.path / "raw" / "drop_summary.txt")
    m = float(kv["block_mass_kg"])
    return 0.5 * m * float(kv["v0_m_s"]) ** 2 + m * run.gravity * float(kv["block_z0_m"])


def rest_times(rundir, fractions=FRACTIONS):
    """dict: energy put in, the block-alone rest time and the soil's energy
    then, and for each fraction the rest time with the soil (None: not
    within the record) and the penetration there."""
    run = load_run(rundir)
    ts, p = run.timeseries, run.metadata["parameters"]
    t = ts["time"]
    speed = np.sqrt(ts["block_vz"] ** 2 + ts["block_vx"] ** 2 + ts["block_vy"] ** 2)
    slow = (speed < p["rest_v"]) & (ts["block_fz"] > 0)
    e_in = deck_energy_input(run)
    frac = ts["ke_soil"] / e_in
    z = ts["block_z"]

    def at(tq):
        return None if tq is None else int(np.searchsorted(t, tq))
    tb = first_held(t, slow, p["rest_time"])
    out = {"run": Path(rundir).name, "energy_put_in_J": e_in, "soil_mass_kg": run.metadata.get("soil_mass_kg"),
           "end_time_s": float(t[-1]), "block_alone_s": tb,
           "soil_fraction_then": None if tb is None else float(frac[at(tb)]),
           "z_block_alone_m": None if tb is None else float(z[at(tb)]), "with_soil": []}
    for f in fractions:
        tr = first_held(t, slow & (frac < f), p["rest_time"])
        out["with_soil"].append({"rest_ke_soil": f, "rest_s": tr,
                                 "extra_sink_mm": None if tr is None or tb is None
                                 else float(z[at(tb)] - z[at(tr)]) * 1e3})
    return out


def markdown(results):
    lines = ["| run | energy put in [J] | block alone at rest [s] | soil's kinetic energy then / energy put in | "
             + " | ".join(f"rest_ke_soil {f:g}: at rest [s] (further sink [mm])" for f in FRACTIONS) + " |",
             "|---|---|---|---|" + "---|" * len(FRACTIONS)]
    for r in results:
        cells = [r["run"], f"{r['energy_put_in_J']:.1f}",
                 "-" if r["block_alone_s"] is None else f"{r['block_alone_s']:.3f}",
                 "-" if r["soil_fraction_then"] is None else f"{r['soil_fraction_then']:.2g}"]
        for w in r["with_soil"]:
            cells.append(f"not by {r['end_time_s']:.2f}" if w["rest_s"] is None else
                         f"{w['rest_s']:.3f}" + ("" if w["extra_sink_mm"] is None else f" ({w['extra_sink_mm']:.2f})"))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
