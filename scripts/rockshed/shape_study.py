"""The block-shape study (inputs/sweeps/shapes.txt): a row per shape,
orientation and impact angle, with the means over packings and the change
against the sphere on the same packing at the same angle.

    rockshed-post shapes SWEEPDIR [--out DIR]

Writes DIR/shapes.md, shapes.csv and shapes_penetration.png (DIR: SWEEPDIR
by default). A cell is the mean ± standard deviation over the packings; a
ratio column is the mean ± standard deviation of the per-packing ratio to
the sphere of the same seed and impact angle (pairs: the packing noise
that both share cancels). The values at rest (penetration at rest, rotation
at rest, rest time) are those of the cases that came to rest only.
"""


import numpy as np

from . import analysis, readers, sweep
from .plotting import finish, new_figure
from .study_tables import mean_sd, open_study, write_table

# (key, heading, scale to the heading's unit, digits)
RESPONSES = [
    ("peak_block_force_N", "peak block force (kN)", 1e-3, 0),
    ("peak_block_acceleration_m_s2", "peak block deceleration (g)", 1 / 9.81, 1),
    ("peak_slab_force_N", "peak slab load (kN)", 1e-3, 0),
    ("impact_duration_s", "impact duration (ms)", 1e3, 1),
    ("penetration_end_of_deceleration_m", "penetration, end of deceleration (mm)", 1e3, 0),
    ("final_penetration_m", "penetration at rest (mm)", 1e3, 0),
    ("rotation_end_of_deceleration_deg", "rotation, end of deceleration (deg)", 1.0, 1),
    ("rotation_end_deg", "rotation at rest (deg)", 1.0, 1),
    ("rest_time_s", "at rest after (s)", 1.0, 2),
]
AT_REST = ("final_penetration_m", "rotation_end_deg", "rest_time_s")
# the per-packing ratios to the sphere's (same seed, same impact angle)
RATIOS = [("peak_block_force_N", "peak block force / sphere's"),
          ("peak_slab_force_N", "peak slab load / sphere's"),
          ("penetration_end_of_deceleration_m", "penetration, end of deceleration / sphere's")]
KEY = ("block_shape", "block_orientation", "impact_angle")


def _key(r):
    """(shape, orientation, impact angle, spheres per edge): a row."""
    p = r.parameters
    shape = p.get("block_shape", "sphere")
    return (shape, "-" if shape == "sphere" else p.get("block_orientation", "face"), float(p.get("impact_angle", 0)),
            int(float(p.get("block_spheres", 5))) if shape == "cube" else 0)


def _value(r, k):
    if k in AT_REST and r.summary.get("came_to_rest") is not True:
        return None
    return sweep.response(r, k)


def study(sweepdir, outdir=None):
    sweepdir, outdir, cases = open_study(sweepdir, outdir)
    by = {}
    for r in cases:
        by.setdefault(_key(r), []).append(r)
    # the reference of the ratios: the sphere on the same packing at the same
    # angle; in a sweep without a sphere (the cube's resolution), the finest
    # cube of the same orientation and angle
    spheres = any(k[0] == "sphere" for k in by)
    finest = {}
    for k in by:
        if k[0] == "cube":
            finest[k[1:3]] = max(finest.get(k[1:3], 0), k[3])
    ref = {}
    for k, g in by.items():
        if (k[0] == "sphere") if spheres else (k[0] == "cube" and k[3] == finest[k[1:3]]):
            for r in g:
                ref[(float(r.parameters["seed"]), k[2]) if spheres else (float(r.parameters["seed"]),) + k[1:3]] = r
    ref_name = "sphere's" if spheres else "finest cube's"

    def reference(key, r):
        return ref.get((float(r.parameters["seed"]), key[2]) if spheres
                       else (float(r.parameters["seed"]),) + key[1:3])

    order = sorted(by, key=lambda k: (k[2], k[0] != "sphere", ("face", "edge", "corner").index(k[1])
                                      if k[1] in ("face", "edge", "corner") else 9, k[1], k[3]))
    head = ["block", "orientation", "impact angle (deg)", "spheres per edge", "packings"] + \
        [h for _, h, _, _ in RESPONSES] + ["drop's wall time (s)"] + [h.replace("sphere's", ref_name)
                                                                         for _, h in RATIOS]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    rows = []
    for key in order:
        group = by[key]
        cells = [key[0], key[1], f"{key[2]:g}", str(key[3]) if key[3] else "-", str(len(group))]
        for k, _, sc, dg in RESPONSES:
            vals = [_value(r, k) for r in group]
            cell = mean_sd(vals, sc, dg)
            n_ok = sum(v is not None and np.isfinite(v) for v in vals)
            if k in AT_REST and 0 < n_ok < len(group):
                cell += f" ({n_ok} of {len(group)} at rest)"
            cells.append(cell)
        cells.append(mean_sd([r.metadata.get("wall_time_drop_s") for r in group], 1.0, 0))
        for k, _ in RATIOS:
            ratios = []
            for r in group:
                s = reference(key, r)
                a, b = sweep.response(r, k), (sweep.response(s, k) if s is not None else float("nan"))
                if np.isfinite(a) and np.isfinite(b) and b != 0:
                    ratios.append(a / b)
            cells.append("1" if group[0] is reference(key, group[0]) else mean_sd(ratios, 1.0, 2))
        lines.append("| " + " | ".join(cells) + " |")
        for r in group:
            rows.append({"case": r.name, "block_shape": key[0], "block_orientation": key[1],
                         "impact_angle": key[2], "block_spheres": key[3] or None, "seed": r.parameters["seed"],
                         **{k: _value(r, k) for k, _, _, _ in RESPONSES},
                         "came_to_rest": r.summary.get("came_to_rest"),
                         "wall_time_drop_s": r.metadata.get("wall_time_drop_s")})
    commits = sorted({r.metadata.get("git_commit", "unknown")[:12] for r in cases})
    against = ("the sphere on the same packing at the same impact angle" if spheres else
               "the cube of the most spheres per edge on the same packing, orientation and angle")
    heights = sorted({float(r.parameters.get("h", 10)) for r in cases})
    masses = sorted({float(r.summary.get("block_mass_kg") or "nan") for r in cases})
    lines += ["", f"Means ± standard deviation over the packings; a ratio is the mean ± standard deviation of "
              f"the per-packing ratio to {against}. h = {', '.join(f'{x:g}' for x in heights)} m, "
              f"{', '.join(f'{m:g}' for m in masses)} kg. "
              f"Drop's wall time: one core each, two cases at a time on two cores. "
              f"Commit {', '.join(commits)}."]
    moving = [r for r in cases if r.summary.get("came_to_rest") is not True]
    note = None
    if moving:
        note = ("Not at rest at the end of the drop, so left out of the values at rest: "
                + "; ".join(f"{r.name} (ended by {r.summary.get('end_reason')})" for r in moving) + ".")
    md = write_table(outdir, "shapes", lines, rows, note, "shapes")
    _figure(by, order, outdir / "shapes_penetration.png")
    return md


def _figure(by, order, path):
    """Penetration and block force against time since contact, the first
    packing of each row (the others alike within the spread of the table)."""
    fig, axes = new_figure(1, 2, size=(11.0, 4.8))
    for k, key in enumerate(order):
        r = sorted(by[key], key=lambda r: float(r.parameters["seed"]))[0]
        a = analysis.analyze(readers.load_run(r.path))
        sel = np.isfinite(a.penetration) & (a.t - a.t_contact <= 0.15)
        label = (f"{key[0]}" + (f" {key[1]}" if key[0] != "sphere" else "") + f", {key[2]:g} deg"
                 + (f", {key[3]}^3 spheres" if key[3] else ""))
        style = "-" if key[2] == 0 else "--"
        axes[0, 0].plot((a.t[sel] - a.t_contact) * 1e3, a.penetration[sel] * 1e3, style, color=f"C{k % 4}",
                        lw=1, label=label)
        axes[0, 1].plot((a.t[sel] - a.t_contact) * 1e3, a.block_fz[sel] * 1e-3, style, color=f"C{k % 4}", lw=1,
                        label=label)
    axes[0, 0].set_ylabel("penetration of the lowest point [mm]")
    axes[0, 1].set_ylabel("soil's force on the block [kN]")
    for ax in axes[0]:
        ax.set_xlabel("time since first contact [ms]")
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7)
    finish(fig, path, "Block shapes: the sphere and the cube of the same mass and density",
           "First packing of each row of the table; solid: vertical release, dashed: at an angle from the "
           "vertical. Penetration at the body's lowest point from its height at first contact.")
