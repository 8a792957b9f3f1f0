"""The rolling-resistance study (inputs/sweeps/rolling.txt): one table of
the packing, the calibration and the drop's results per value of mu_roll,
and the penetration of every case against time since first contact.

    rockshed-post rolling SWEEPDIR [--calibration CALDIR] [--out DIR]

SWEEPDIR: the sweep's folder (scripts/sweep.sh); CALDIR: a folder of
scripts/run_calibrations.sh over inputs/calibration/cushion.txt (its
calibration_table.csv gives the friction angles and E of each mu_roll).
Writes DIR/rolling.md, rolling.csv and rolling_penetration.png (DIR:
SWEEPDIR by default). Means over packings with their standard deviation:
a row per value of mu_roll and of every other parameter the sweep varies
(a sweep of drop heights gives a row per height, never a mean over
heights). The values at rest (penetration at rest, rest time) are those of
the cases that came to rest only; the others are named under the table and
on stderr.
"""

import csv
from pathlib import Path

import numpy as np

from . import analysis, readers, sweep
from .plotting import finish, new_figure, plt
from .seed_study import SEED_SOLID_FRACTION, SEED_SPHERES
from .study_tables import at_rest, mean_sd, open_study, response_cells, write_table

# (key, heading, scale to the unit of the heading, digits), from summary.json
RESPONSES = [
    ("penetration_first_stop_m", "penetration at first stop (mm)", 1e3, 1),
    ("final_penetration_m", "penetration at rest (mm)", 1e3, 1),
    ("rebound_m", "rebound (mm)", 1e3, 1),
    ("peak_block_acceleration_m_s2", "peak block deceleration (g)", 1 / 9.81, 1),
    ("peak_slab_force_N", "peak slab load, DEM total (kN)", 1e-3, 0),
    ("peak_slab_force_from_sensors_N", "peak slab load, from the gauges (kN)", 1e-3, 0),
    ("rest_time_s", "at rest after (s)", 1.0, 2),
]
# the responses that mean something only for a case that came to rest
AT_REST = ("final_penetration_m", "rest_time_s")


def _not_at_rest_why(record):
    reason = record.summary.get("end_reason")
    return f"ended by {reason}" if reason and reason != "rest" else "not known to have come to rest"


def _other_varied(cases):
    """The parameters other than mu_roll (and the seed) that the sweep
    varies: each of their values is a row of its own."""
    return [c[0] for c in sweep.varied_parameters(cases) if "mu_roll" not in c] + sweep.varied_choices(cases)


def _text(v):
    return f"{v:g}" if isinstance(v, (int, float)) else str(v)


def _calibration(caldir):
    """{mu_roll: {p0_kPa: row}} from calibration_table.csv."""
    res = {}
    if caldir is None:
        return res
    with open(Path(caldir) / "calibration_table.csv") as fh:
        for row in csv.DictReader(fh):
            res.setdefault(float(row["mu_roll"]), {})[float(row["p0_kPa"])] = row
    return res


def study(sweepdir, caldir=None, outdir=None):
    sweepdir, outdir, cases = open_study(sweepdir, outdir)
    cal = _calibration(caldir)
    others = _other_varied(cases)
    by = {}
    for r in cases:
        key = (float(r.parameters["mu_roll"]),) + tuple(r.parameters.get(k) for k in others)
        by.setdefault(key, []).append(r)

    head = (["mu_roll"] + others + ["phi_peak / phi_cs at 10 kPa (deg)", "E at 10 kPa (MPa)", "spheres",
                                    "solid fraction", "packings"] + [h for _, h, _, _ in RESPONSES])
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    rows = []
    for key in sorted(by):
        mu, group = key[0], by[key]
        c10 = cal.get(mu, {}).get(10.0)
        phi = (f"{float(c10['phi_peak_deg']):.1f} / {float(c10['phi_cs_deg']):.1f}"
               if c10 and c10.get("phi_peak_deg") else "n/a")
        e10 = f"{float(c10['E_MPa']):.2f}" if c10 else "n/a"
        n = [r.metadata["bed"]["stats"]["particles"] for r in group]
        sf = [r.metadata["bed"]["stats"]["solid_fraction_overall"] for r in group]
        cells = [f"{mu:g}"] + [_text(v) for v in key[1:]] + [phi, e10, mean_sd(n, 1, 0), mean_sd(sf, 1, 3),
                                                             str(len(group))]
        cells += response_cells(group, RESPONSES, AT_REST, sweep.response)
        lines.append("| " + " | ".join(cells) + " |")
        for r in group:
            stats = r.metadata["bed"]["stats"]
            rows.append({"case": r.name, "mu_roll": mu, **{k: r.parameters.get(k) for k in others},
                         "seed": r.parameters["seed"],
                         "spheres": stats["particles"], "solid_fraction": stats["solid_fraction_overall"],
                         **{k: (r.summary.get(k) if k not in AT_REST or at_rest(r) else None)
                            for k, _, _, _ in RESPONSES},
                         "came_to_rest": r.summary.get("came_to_rest"),
                         "energy_rolling_J": r.summary.get("energy_rolling_J"),
                         "energy_input_J": r.summary.get("energy_input_J")})
    commits = sorted({r.metadata.get("git_commit", "unknown")[:12] for r in cases})
    each = "each value" if not others else f"each value of mu_roll and {', '.join(others)}"
    lines += ["", f"Means ± standard deviation over the packings of {each} (seeds of "
              f"`inputs/sweeps/rolling.txt`); seed's packing: {SEED_SPHERES} spheres, solid fraction about "
              f"{SEED_SOLID_FRACTION}. Friction angles and E: triaxial tests at 10 kPa "
              f"(`inputs/calibration/cushion.txt`). Commit {', '.join(commits)}."]
    moving = [r for r in cases if not at_rest(r)]
    note = None
    if moving:
        names = "; ".join(f"{r.name} ({_not_at_rest_why(r)})" for r in moving)
        note = (f"Not at rest at the end of the drop, so left out of the penetration at rest and the rest time: "
                f"{names}.")
    md = write_table(outdir, "rolling", lines, rows, note, "rolling")
    _figure(by, others, outdir / "rolling_penetration.png")
    return md


def _figure(by, others, path):
    fig, axes = new_figure()
    ax = axes[0, 0]
    for k, key in enumerate(sorted(by)):
        for j, r in enumerate(by[key]):
            a = analysis.analyze(readers.load_run(r.path))
            sel = np.isfinite(a.penetration)
            more = "".join(f", {n} = {_text(v)}" for n, v in zip(others, key[1:]))
            ax.plot(a.t[sel] - a.t_contact, a.penetration[sel] * 1e3, color=f"C{k % 10}", lw=1,
                    label=f"mu_roll = {key[0]:g}{more} ({len(by[key])} packings)" if j == 0 else None)
    ax.set_xlabel("time since first contact [s]")
    ax.set_ylabel("penetration of the block [mm]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    heights = sorted({r.metadata.get("drop_height_m") for g in by.values() for r in g})
    finish(fig, path, "Penetration against time, h = " + ", ".join(f"{x:g}" for x in heights) + " m, by rolling resistance",
           "One line per packing; penetration = height of the block at first contact minus its height now.")
