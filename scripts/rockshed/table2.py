"""The seed's Table 2, generated: direction and size of each parameter's effect.

For one varied parameter x and one response y, within one group of cases in
which only x and the packing seed change:
  - y is averaged over packings at each x (the seed means);
  - slope b of the least-squares line through the seed means against x;
  - change over the range: delta = b (x_max - x_min);
  - size: elasticity E = b * mean(x) / mean(y), the relative change of y per
    relative change of x (defined when x = 0 is one of the values, unlike a
    log-log slope);
  - direction: 'up' if delta > threshold, 'down' if delta < -threshold, else
    'flat'; threshold = 2 * pooled packing standard deviation of y (sample
    standard deviations over seeds at equal parameters, pooled); when no value
    of x has two packings, threshold = 5 % of |mean(y)| and the row says so.
"""

import csv

import numpy as np

from . import sweep

RESPONSES = (
    ("max_penetration_m", "Penetration of the block"),
    ("peak_block_acceleration_m_s2", "Acceleration of the block"),
    ("peak_slab_force_N", "Slab loading"),
)
LABELS = {"alpha_soil": "Damping of the soil", "mu_soil": "Friction coefficient of the soil",
          "kn": "Stiffness of the soil", "h": "Drop height"}
SPREAD_FACTOR = 2.0
NO_SPREAD_FRACTION = 0.05
ARROWS = {"up": "↑", "down": "↓", "flat": "→"}

FIELDS = ["parameter", "coupled", "group", "response", "n_values", "n_cases", "x_min", "x_max",
          "y_at_x_min", "y_at_x_max", "delta", "packing_sd", "threshold", "threshold_basis",
          "direction", "elasticity"]


def trend(points):
    """points: sweep.aggregate output (>= 2 x values). Returns a dict of the
    fields above that depend on the data only."""
    x = np.array([p[0] for p in points])
    y = np.array([p[1] for p in points])
    slope = float(np.polyfit(x, y, 1)[0])
    delta = slope * (x.max() - x.min())
    dof = sum(p[3] - 1 for p in points if p[3] > 1)
    if dof > 0:
        pooled = float(np.sqrt(sum((p[3] - 1) * p[2] ** 2 for p in points if p[3] > 1) / dof))
        threshold, basis = SPREAD_FACTOR * pooled, f"{SPREAD_FACTOR:g} x pooled packing standard deviation"
    else:
        pooled = float("nan")
        threshold, basis = NO_SPREAD_FRACTION * abs(float(np.mean(y))), f"no packing replicates: {NO_SPREAD_FRACTION:.0%} of mean"
    direction = "up" if delta > threshold else "down" if delta < -threshold else "flat"
    ybar = float(np.mean(y))
    elasticity = slope * float(np.mean(x)) / ybar if ybar != 0 else float("nan")
    return {"n_values": len(x), "n_cases": int(sum(p[3] for p in points)), "x_min": float(x.min()),
            "x_max": float(x.max()), "y_at_x_min": float(y[0]), "y_at_x_max": float(y[-1]),
            "delta": delta, "packing_sd": pooled, "threshold": threshold, "threshold_basis": basis,
            "direction": direction, "elasticity": elasticity}


def group_text(key):
    return ", ".join(f"{k} = {v:g}" if isinstance(v, (int, float)) else f"{k} = {v}" for k, v in key) or "all cases"


def build(records):
    classes = sweep.varied_parameters(records)
    rows = []
    for pclass in classes:
        param = pclass[0]
        for key, recs in sweep.groups(records, pclass, classes).items():
            for rkey, _ in RESPONSES:
                pts = sweep.aggregate(recs, param, rkey)
                if len(pts) < 2:
                    continue
                row = {"parameter": param, "coupled": " ".join(pclass[1:]), "group": group_text(key), "response": rkey}
                row.update(trend(pts))
                rows.append(row)
    return rows


def write_csv(path, rows):
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=FIELDS)
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})


INTRO = ("Cell: direction (arrow) and elasticity E = relative change of the response per relative change "
         "of the parameter. Definitions: docs/postprocessing.md, 'Table 2'.")


def matrices(rows):
    """The seed's layout, one matrix per group of other parameters:
    [(group, header, body, footnote)], responses as rows, parameters as columns."""
    by_group = {}
    for r in rows:
        by_group.setdefault(r["group"], []).append(r)
    out = []
    for group, rs in by_group.items():
        params = list(dict.fromkeys(r["parameter"] for r in rs))
        header = [""] + [f"{LABELS.get(p, p)} ({p})" for p in params]
        body = []
        for rkey, rlabel in RESPONSES:
            cells = [rlabel]
            for p in params:
                hit = [r for r in rs if r["parameter"] == p and r["response"] == rkey]
                if hit:
                    r = hit[0]
                    cells.append(f"{ARROWS[r['direction']]} {r['direction']} (E = {r['elasticity']:+.2f})")
                else:
                    cells.append("n/a")
            body.append(cells)
        notes = sorted({r["threshold_basis"] for r in rs})
        notes += sorted({f"{r['parameter']} varies with {r['coupled']}" for r in rs if r["coupled"]})
        out.append((group, header, body, "Threshold for 'flat': " + "; ".join(notes).rstrip(".") + "."))
    return out


def markdown(rows):
    if not rows:
        return "No parameter takes two or more values among the finished cases: no trends to tabulate.\n"
    out = [INTRO, ""]
    for group, header, body, note in matrices(rows):
        out += [f"**Other parameters: {group}**", "", "| " + " | ".join(header) + " |",
                "|" + "---|" * len(header)]
        out += ["| " + " | ".join(b) + " |" for b in body]
        out += ["", note, ""]
    return "\n".join(out) + "\n"
