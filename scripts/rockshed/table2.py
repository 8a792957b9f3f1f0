"""The seed's Table 2, generated: direction and size of each parameter's effect,
with its uncertainty over packings.

For one varied parameter x and one response y, within one group of cases in
which only x and the packing seed change, between the lowest value x_lo and
the highest x_hi:

  - paired (two or more seeds present at both x_lo and x_hi): the change is
    the mean over those seeds of y(x_hi, seed) - y(x_lo, seed), its standard
    error SE = sd / sqrt(n) of these differences (the same seed's packing at
    both ends cancels what the packings have in common);
  - unpaired (otherwise, with two or more packings at each end): the change is
    mean y(x_hi) - mean y(x_lo), SE = sqrt(s_hi^2 / n_hi + s_lo^2 / n_lo);
  - fewer packings: no standard error;
  - direction: 'up' if change > 2 SE, 'down' if change < -2 SE, else
    'not resolved' (also when there is no standard error); no fixed threshold;
  - the relative change and its SE are divided by |mean y(x_lo)|;
  - elasticity E = b mean(x) / mean(y), b the least-squares slope through the
    means at every x, as a size over the whole range (CSV only).

Each cell is compared with the direction the seed gives for that parameter
and response (SEED_DIRECTIONS).
"""

import csv

import numpy as np

from . import sweep

RESPONSES = (
    ("penetration_first_stop_m", "Penetration of the block, at first stop"),
    ("final_penetration_m", "Penetration of the block, at rest"),
    ("peak_block_acceleration_m_s2", "Acceleration of the block"),
    ("peak_slab_force_N", "Slab loading, DEM total on the slab"),
    ("peak_slab_force_from_sensors_N", "Slab loading, from the gauges P3-P7"),
)
# Which row of the seed's Table 2 a response is compared with.
SEED_ROW = {"penetration_first_stop_m": "penetration", "final_penetration_m": "penetration",
            "peak_block_acceleration_m_s2": "acceleration", "peak_slab_force_N": "slab",
            "peak_slab_force_from_sensors_N": "slab"}
# Directions the seed states when the parameter goes up (its Table 2 and the
# text of its parametric study): damping - the block penetrates less, its
# acceleration rises, the slab load falls; friction - less penetration, more
# acceleration, a small rise of the slab load; stiffness - less penetration,
# more acceleration and slab load. The drop-only variants of a soil property
# (kn_drop, ...) answer the same question on a common bed.
_SEED = {"alpha_soil": {"penetration": "down", "acceleration": "up", "slab": "down"},
         "mu_soil": {"penetration": "down", "acceleration": "up", "slab": "up"},
         "kn": {"penetration": "down", "acceleration": "up", "slab": "up"}}
SEED_ALIASES = {"mu_soil_drop": "mu_soil", "kn_drop": "kn", "ks": "kn", "ks_drop": "kn"}
LABELS = {"alpha_soil": "Damping of the soil", "mu_soil": "Friction coefficient of the soil",
          "kn": "Stiffness of the soil", "h": "Drop height",
          "mu_soil_drop": "Friction coefficient of the soil during the drop",
          "kn_drop": "Stiffness of the soil during the drop"}
SE_FACTOR = 2.0
ARROWS = {"up": "↑", "down": "↓", "not resolved": "·"}
# Responses only meaningful in a case that came to rest.
AT_REST = ("final_penetration_m",)

FIELDS = ["parameter", "coupled", "group", "response", "n_values", "n_cases", "x_min", "x_max",
          "y_at_x_min", "y_at_x_max", "n_low", "n_high", "n_pairs", "pairing", "change", "change_se",
          "relative_change", "relative_change_se", "direction", "seed_direction", "comparison",
          "elasticity", "cases_with_warnings"]


def seed_direction(param, rkey):
    p = SEED_ALIASES.get(param, param)
    return _SEED.get(p, {}).get(SEED_ROW.get(rkey, ""))


def compare_with_seed(direction, seed_dir):
    if seed_dir is None:
        return "no seed direction"
    if direction == "not resolved":
        return "not resolved"
    return "agrees" if direction == seed_dir else "disagrees"


def _by_seed(records, param, x, key):
    """{seed: y} of the cases at parameter value x with a finite y (the mean
    if a seed appears twice)."""
    vals = {}
    for r in records:
        if r.parameters.get(param) != x:
            continue
        y = sweep.response(r, key)
        if key in AT_REST and r.summary.get("came_to_rest") is not True:
            y = float("nan")
        if np.isfinite(y):
            vals.setdefault(r.seed, []).append(y)
    return {s: float(np.mean(v)) for s, v in vals.items()}


def change_between(lo, hi):
    """lo, hi: {seed: y} at the low and high value. Returns (change, SE,
    n_pairs, pairing text); SE is nan when it cannot be estimated."""
    common = [s for s in lo if s in hi and s is not None]
    nan = float("nan")
    if len(common) >= 2:
        d = np.array([hi[s] - lo[s] for s in common])
        return float(d.mean()), float(d.std(ddof=1) / np.sqrt(d.size)), d.size, f"paired by seed ({d.size} pairs)"
    a, b = np.array(list(lo.values())), np.array(list(hi.values()))
    if a.size == 0 or b.size == 0:
        return nan, nan, 0, "no cases"
    change = float(b.mean() - a.mean())
    if a.size >= 2 and b.size >= 2:
        se = float(np.sqrt(a.var(ddof=1) / a.size + b.var(ddof=1) / b.size))
        return change, se, 0, f"unpaired ({a.size} + {b.size} packings)"
    return change, nan, 0, f"{a.size} + {b.size} packings: no standard error"


def direction_of(change, se):
    if not (np.isfinite(change) and np.isfinite(se)):
        return "not resolved"
    if change > SE_FACTOR * se:
        return "up"
    if change < -SE_FACTOR * se:
        return "down"
    return "not resolved"


def trend(group_records, param, key):
    """Row fields of one (parameter, group, response), or None if the
    parameter takes fewer than two values with a finite response."""
    pts = [p for p in sweep.aggregate(group_records, param, key)]
    xs = sorted({r.parameters[param] for r in group_records})
    lo_x, hi_x = xs[0], xs[-1]
    lo, hi = _by_seed(group_records, param, lo_x, key), _by_seed(group_records, param, hi_x, key)
    if len(xs) < 2 or not lo or not hi:
        return None
    change, se, npairs, pairing = change_between(lo, hi)
    ylo, yhi = float(np.mean(list(lo.values()))), float(np.mean(list(hi.values())))
    ref = abs(ylo)
    x = np.array([p[0] for p in pts])
    y = np.array([p[1] for p in pts])
    elasticity = float("nan")
    if len(x) >= 2 and np.mean(y) != 0:
        elasticity = float(np.polyfit(x, y, 1)[0] * np.mean(x) / np.mean(y))
    direction = direction_of(change, se)
    return {"n_values": len(xs), "n_cases": len(group_records), "x_min": float(lo_x), "x_max": float(hi_x),
            "y_at_x_min": ylo, "y_at_x_max": yhi, "n_low": len(lo), "n_high": len(hi), "n_pairs": npairs,
            "pairing": pairing, "change": change, "change_se": se,
            "relative_change": change / ref if ref else float("nan"),
            "relative_change_se": se / ref if ref else float("nan"),
            "direction": direction, "seed_direction": seed_direction(param, key) or "",
            "comparison": compare_with_seed(direction, seed_direction(param, key)),
            "elasticity": elasticity}


def group_text(key):
    return ", ".join(f"{k} = {v:g}" if isinstance(v, (int, float)) else f"{k} = {v}" for k, v in key) or "all cases"


def build(records):
    classes = sweep.varied_parameters(records)
    rows = []
    for pclass in classes:
        param = pclass[0]
        for key, recs in sweep.groups(records, pclass, classes).items():
            for rkey, _ in RESPONSES:
                t = trend(recs, param, rkey)
                if t is None:
                    continue
                row = {"parameter": param, "coupled": " ".join(pclass[1:]), "group": group_text(key), "response": rkey}
                row.update(t)
                # A trend resting on a case that warned (no rest, no contact, ...) is to be read with care.
                row["cases_with_warnings"] = " ".join(r.name for r in recs if sweep.case_warnings(r))
                rows.append(row)
    return rows


def write_csv(path, rows):
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=FIELDS)
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})


INTRO = ("Cell: direction, then the mean change of the response from the lowest to the highest value of the "
         "parameter, relative to its mean at the lowest value, +- one standard error over packings, and how "
         "the direction compares with the seed's. A direction is given only where |change| > 2 SE, otherwise "
         "'not resolved'. Definitions: docs/postprocessing.md, 'Table 2'.")


def _pct(v):
    return f"{100 * v:+.1f} %" if np.isfinite(v) else "undefined"


def cell(r):
    se = f" ± {100 * r['relative_change_se']:.1f} %" if np.isfinite(r["relative_change_se"]) else " (no SE)"
    seed = r["seed_direction"]
    cmp_ = f"; seed {ARROWS.get(seed, '')} {seed}: {r['comparison']}" if seed else ""
    n = f"{r['n_pairs']} pairs" if r["n_pairs"] else f"{r['n_low']}+{r['n_high']}"
    return f"{ARROWS[r['direction']]} {r['direction']}: {_pct(r['relative_change'])}{se} ({n}){cmp_}"


def matrices(rows):
    """The seed's layout, one matrix per group of other parameters:
    [(group, header, body, footnote)], responses as rows, parameters as columns."""
    by_group = {}
    for r in rows:
        by_group.setdefault(r["group"], []).append(r)
    out = []
    for group, rs in by_group.items():
        params = list(dict.fromkeys(r["parameter"] for r in rs))
        header = [""] + [f"{LABELS.get(p, p)} ({p} {_range(rs, p)})" for p in params]
        body = []
        for rkey, rlabel in RESPONSES:
            cells = [rlabel]
            for p in params:
                hit = [r for r in rs if r["parameter"] == p and r["response"] == rkey]
                cells.append(cell(hit[0]) if hit else "n/a")
            body.append(cells)
        notes = sorted({f"{r['parameter']}: {r['pairing']}" for r in rs if r["response"] == RESPONSES[0][0]})
        notes += sorted({f"{r['parameter']} varies with {r['coupled']}" for r in rs if r["coupled"]})
        note = "Packings: " + "; ".join(notes) + "."
        warned = sorted({c for r in rs for c in r.get("cases_with_warnings", "").split()})
        if warned:
            note += (f" Cases with warnings ({len(warned)}; texts in summary.csv, column warnings): "
                     + ", ".join(warned) + ".")
        out.append((group, header, body, note))
    return out


def _range(rs, p):
    r = next(r for r in rs if r["parameter"] == p)
    return f"{r['x_min']:g} → {r['x_max']:g}"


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
