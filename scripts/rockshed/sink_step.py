"""The sink's step: what a longer step after the impact changes and saves
(tests/benchmarks/sink_step, docs/scene.md "The sink").

A case folder is named ``sink<fraction>_<seed>``: the drop with
``dt_fraction_sink`` = fraction (0: the impact's step to the end, the
converged solution) on the packing <seed>; or ``dt<fraction>_<seed>``: the
drop at ``dt_fraction_drop`` = fraction throughout, no sink (a smaller step
than the impact's, to see whether sink0 itself is converged); or
``lists0_<seed>``: sink0 with LIGGGHTS' own neighbour lists (neigh_single=0),
the same contacts in another order: its differences are round-off alone. For each measure, a case is
compared with the ``sink0`` case of its own packing (paired: the packing's
own noise is not in the difference), and the difference is set against the
spread of the converged solution over the packings (half its range): a
difference within that spread is smaller than what a change of packing does.
"""

import csv
import math
import re
from pathlib import Path

from .sweep import collect

# (summary key, label, kind): "impact" measures must not move at all (the
# sink begins after them); "rest" ones are the slow phase the step changes
MEASURES = (
    ("peak_slab_force_N", "peak slab load [N]", "impact"),
    ("peak_block_force_N", "peak block force [N]", "impact"),
    ("penetration_end_of_deceleration_m", "penetration at the end of the deceleration [m]", "impact"),
    ("impact_duration_s", "impact duration [s]", "impact"),
    ("rest_time_s", "rest time [s]", "rest"),
    ("final_penetration_m", "penetration at rest [m]", "rest"),
    ("damping_share", "damping / energy put in", "rest"),
    ("friction_share", "friction / energy put in", "rest"),
    ("energy_balance_error", "energy budget error", "rest"),
)
_NAME = re.compile(r"^(?P<group>sink|dt|lists)(?P<fraction>[0-9][0-9.e+-]*)_(?P<seed>s[0-9]+)$")


def _number(v):
    try:
        x = float(v)
    except (TypeError, ValueError):
        return math.nan
    return x


def load_cases(outdir):
    """[{name, fraction, seed, status, reason, measures..., steps, wall_s}]."""
    out = []
    for r in collect(outdir):
        m = _NAME.match(r.name)
        if not m:
            continue
        rec = {"name": r.name, "group": m.group("group"), "fraction": float(m.group("fraction")),
               "seed": m.group("seed"), "status": r.status, "reason": r.reason}
        if r.status == "done":
            s, meta = r.summary, r.metadata
            for key, _, _ in MEASURES:
                rec[key] = _number(s.get(key))
            put_in = _number(s.get("energy_input_J"))
            rec["damping_share"] = _number(s.get("energy_dissipated_damping_J")) / put_in
            rec["friction_share"] = _number(s.get("energy_dissipated_friction_J")) / put_in
            rec["steps"] = _number((meta.get("end") or {}).get("step"))
            rec["wall_s"] = _number(meta.get("wall_time_drop_s"))
            rec["sink_time_s"] = _number((meta.get("sink") or {}).get("time_s"))
        out.append(rec)
    return out


def compare(cases):
    """(rows, spread): each done case with its paired differences from the
    sink0 case of its packing (d_<key>), and the half range of every
    measure over the packings' sink0 cases."""
    ref = {c["seed"]: c for c in cases if c["group"] == "sink" and c["fraction"] == 0 and c["status"] == "done"}
    spread = {}
    for key, _, _ in MEASURES:
        vals = [c[key] for c in ref.values() if math.isfinite(c[key])]
        spread[key] = 0.5 * (max(vals) - min(vals)) if len(vals) > 1 else math.nan
    rows = []
    for c in sorted(cases, key=lambda c: (c["group"], c["fraction"], c["seed"])):
        row = dict(c)
        r = ref.get(c["seed"])
        for key, _, _ in MEASURES:
            row["d_" + key] = (c[key] - r[key]) if (r and c["status"] == "done") else math.nan
        row["step_ratio"] = c["steps"] / r["steps"] if (r and c["status"] == "done") else math.nan
        row["wall_ratio"] = c["wall_s"] / r["wall_s"] if (r and c["status"] == "done") else math.nan
        rows.append(row)
    return rows, spread


def _g(x, digits=4):
    return "-" if not math.isfinite(x) else f"{x:.{digits}g}"


def write_outputs(outdir):
    """OUTDIR/sink_step.csv (one row per case) and sink_step.md (per
    fraction: the largest paired difference over the packings, against the
    converged packing spread); returns the paths written."""
    outdir = Path(outdir)
    cases = load_cases(outdir)
    rows, spread = compare(cases)
    keys = ["name", "group", "fraction", "seed", "status", "reason", "steps", "wall_s", "step_ratio", "wall_ratio",
            "sink_time_s"] + [k for k, _, _ in MEASURES] + ["d_" + k for k, _, _ in MEASURES]
    csv_path = outdir / "sink_step.csv"
    with csv_path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: r.get(k, "") for k in keys})

    columns = sorted({(r["group"], r["fraction"]) for r in rows if not (r["group"] == "sink" and r["fraction"] == 0)},
                     key=lambda c: (c[0] != "sink", c[1]))
    names = {"sink": "sink {:g}", "dt": "dt {:g} throughout", "lists": "LIGGGHTS' lists (round-off)"}
    titles = [names[g].format(f) for g, f in columns]
    lines = ["# The sink's step: paired differences from the impact's step to the end",
             "",
             "Each cell: the largest |case - sink0 case of the same packing| over the "
             "packings, and in brackets the spread (half range) of the sink0 cases over the packings. "
             f"Cases: {sum(r['status'] == 'done' for r in rows)} done, "
             f"{sum(r['status'] != 'done' for r in rows)} not.",
             "",
             "| measure | converged (sink0) mean | " + " | ".join(titles) + " |",
             "|---|---|" + "---|" * len(columns)]
    conv = [r for r in rows if r["group"] == "sink" and r["fraction"] == 0 and r["status"] == "done"]
    for key, label, kind in MEASURES:
        vals = [r[key] for r in conv if math.isfinite(r[key])]
        mean = sum(vals) / len(vals) if vals else math.nan
        cells = []
        for col in columns:
            d = [abs(r["d_" + key]) for r in rows if (r["group"], r["fraction"]) == col and math.isfinite(r["d_" + key])]
            cells.append(f"{_g(max(d)) if d else '-'} ({_g(spread[key], 3)})")
        lines.append(f"| {label} ({kind}) | {_g(mean, 6)} | " + " | ".join(cells) + " |")
    lines += ["", "| cost | " + " | ".join(titles) + " |",
              "|---|" + "---|" * len(columns)]
    for key, label in (("step_ratio", "steps / sink0 steps (mean)"), ("wall_ratio", "wall time / sink0 (mean)")):
        cells = []
        for col in columns:
            v = [r[key] for r in rows if (r["group"], r["fraction"]) == col and math.isfinite(r[key])]
            cells.append(_g(sum(v) / len(v), 3) if v else "-")
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    failed = [r for r in rows if r["status"] != "done"]
    if failed:
        lines += ["", "Not done: " + "; ".join(f"{r['name']} ({r['status']}: {r['reason']})" for r in failed)]
    md_path = outdir / "sink_step.md"
    md_path.write_text("\n".join(lines) + "\n")
    return [csv_path, md_path]
