"""The seed's Table 2, generated: direction and size of each parameter's effect,
with its 95 % confidence interval over packings.

For one varied parameter x and one response y, within one group of cases in
which only x and the packing seed change:

  - end values, between the lowest value x_lo and the highest x_hi:
    paired (two or more seeds present at both ends): the change is the mean
    over those seeds of d = y(x_hi, seed) - y(x_lo, seed), SE = sd(d) /
    sqrt(n), n - 1 degrees of freedom (the same seed's packing at both ends
    cancels what the packings have in common); unpaired (otherwise, two or
    more packings at each end): mean y(x_hi) - mean y(x_lo), Welch's SE and
    degrees of freedom; fewer packings: no interval. The 95 % interval is
    change +- t_{0.975, df} SE (Student's t, two-sided);
  - slope, where x takes more than two values: for every packing with its
    own y(x_lo) and y at three or more values, the least-squares slope b of
    its relative change y(x, seed) / y(x_lo, seed) - 1 against u, where u is
    x or log x, whichever spaces the values more evenly (evenly spaced points
    weigh alike in a slope: log for a stiffness swept by factors of 2, x for a
    damping swept in steps of 0.1); the slope's change over the range is
    b (u(x_hi) - u(x_lo)), and its 95 % interval over packings mean(b) +-
    t_{0.975, n-1} sd(b) / sqrt(n);
  - direction: from the slope where there is one (two or more packings),
    else from the end values: 'up' if the whole 95 % interval is above 0,
    'down' if below, else 'not resolved' (also without an interval);
  - the relative change and its interval are divided by |mean y(x_lo)|;
  - elasticity E = b mean(x) / mean(y), b the least-squares slope through the
    means at every x, as a size over the whole range (CSV only).

Each cell is compared with the direction the seed gives for that parameter
and response (SEED_DIRECTIONS).
"""

import csv

import numpy as np
from scipy import stats

from . import sweep

# The headline measures of the impact first: defined in every case
# (docs/postprocessing.md), unlike the first stop, which without a rebound
# is the rest.
RESPONSES = (
    ("penetration_end_of_deceleration_m", "Penetration of the block, at the end of deceleration"),
    ("impact_duration_s", "Impact duration, first contact to the end of deceleration"),
    ("penetration_first_stop_m", "Penetration of the block, at first stop"),
    ("final_penetration_m", "Penetration of the block, at rest"),
    ("peak_block_acceleration_m_s2", "Acceleration of the block"),
    ("peak_slab_force_N", "Slab loading, DEM total on the slab"),
    ("peak_slab_force_from_sensors_N", "Slab loading, from the gauges P3-P7"),
)
# Which row of the seed's Table 2 a response is compared with.
SEED_ROW = {"penetration_end_of_deceleration_m": "penetration", "penetration_first_stop_m": "penetration", "final_penetration_m": "penetration",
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
CONFIDENCE = 0.95
ARROWS = {"up": "↑", "down": "↓", "not resolved": "·"}
# Responses only meaningful in a case that came to rest.
AT_REST = ("final_penetration_m",)

FIELDS = ["parameter", "coupled", "group", "response", "n_values", "n_cases", "x_min", "x_max",
          "y_at_x_min", "y_at_x_max", "n_low", "n_high", "n_pairs", "pairing", "change", "change_se",
          "change_df", "change_ci95", "relative_change", "relative_change_se", "relative_change_ci95",
          "slope_axis", "n_slope_packings", "slope_relative_change", "slope_relative_change_se",
          "slope_relative_change_ci95", "decided_by", "direction", "seed_direction", "comparison",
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


def t_quantile(df):
    """Two-sided CONFIDENCE quantile of Student's t with df degrees of
    freedom (2.776 for 4, 4.303 for 2); nan without degrees of freedom."""
    if not (np.isfinite(df) and df > 0):
        return float("nan")
    return float(stats.t.ppf(0.5 + CONFIDENCE / 2, df))


def change_between(lo, hi):
    """lo, hi: {seed: y} at the low and high value. Returns (change, SE, df,
    n_pairs, pairing text); SE and df are nan when they cannot be estimated."""
    common = [s for s in lo if s in hi and s is not None]
    nan = float("nan")
    if len(common) >= 2:
        d = np.array([hi[s] - lo[s] for s in common])
        return (float(d.mean()), float(d.std(ddof=1) / np.sqrt(d.size)), float(d.size - 1), d.size,
                f"paired by seed ({d.size} pairs)")
    a, b = np.array(list(lo.values())), np.array(list(hi.values()))
    if a.size == 0 or b.size == 0:
        return nan, nan, nan, 0, "no cases"
    change = float(b.mean() - a.mean())
    if a.size >= 2 and b.size >= 2:
        va, vb = a.var(ddof=1) / a.size, b.var(ddof=1) / b.size
        se = float(np.sqrt(va + vb))
        # Welch-Satterthwaite: the two ends need not scatter alike
        df = float((va + vb) ** 2 / (va ** 2 / (a.size - 1) + vb ** 2 / (b.size - 1))) if va + vb > 0 else nan
        return change, se, df, 0, f"unpaired ({a.size} + {b.size} packings)"
    return change, nan, nan, 0, f"{a.size} + {b.size} packings: no standard error"


def slope_axis(xs):
    """'log' if every value is positive and log x spaces them more evenly
    than x (a sweep by factors), else 'linear'."""
    xs = np.sort(np.asarray(xs, dtype=float))

    def unevenness(u):
        d = np.diff(u)
        return float((d.max() - d.min()) / d.mean())
    if xs.size < 3 or xs[0] <= 0:
        return "linear"
    return "log" if unevenness(np.log(xs)) < unevenness(xs) else "linear"


def packing_slopes(by_x, axis):
    """by_x: {x: {seed: y}}. The least-squares slope of each packing's
    relative change y(x) / y(x_lo) - 1 against u (x or ln x), times the
    range of u: [change over the range per packing]. A packing needs its own
    nonzero y(x_lo) and three or more values."""
    xs = sorted(by_x)
    u_of = (lambda x: np.log(x)) if axis == "log" else (lambda x: x)
    span = float(u_of(xs[-1]) - u_of(xs[0]))
    out = []
    for seed, y0 in by_x[xs[0]].items():
        if seed is None or y0 == 0:
            continue
        pts = [(u_of(x), by_x[x][seed] / y0 - 1.0) for x in xs if seed in by_x[x]]
        if len(pts) < 3:
            continue
        u, r = np.array(pts).T
        out.append(float(np.polyfit(u, r, 1)[0]) * span)
    return out


def mean_interval(values):
    """(mean, SE, half-width of the CONFIDENCE interval) over packings; SE
    and half-width nan for fewer than two."""
    v = np.asarray(values, dtype=float)
    if v.size == 0:
        return float("nan"), float("nan"), float("nan")
    if v.size < 2:
        return float(v.mean()), float("nan"), float("nan")
    se = float(v.std(ddof=1) / np.sqrt(v.size))
    return float(v.mean()), se, t_quantile(v.size - 1) * se


def direction_of(change, half_width):
    """'up' or 'down' if the interval change +- half_width lies wholly on
    one side of 0, else 'not resolved'."""
    if not (np.isfinite(change) and np.isfinite(half_width)):
        return "not resolved"
    if change - half_width > 0:
        return "up"
    if change + half_width < 0:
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
    change, se, df, npairs, pairing = change_between(lo, hi)
    ci = t_quantile(df) * se
    ylo, yhi = float(np.mean(list(lo.values()))), float(np.mean(list(hi.values())))
    ref = abs(ylo)
    x = np.array([p[0] for p in pts])
    y = np.array([p[1] for p in pts])
    elasticity = float("nan")
    if len(x) >= 2 and np.mean(y) != 0:
        elasticity = float(np.polyfit(x, y, 1)[0] * np.mean(x) / np.mean(y))
    nan = float("nan")
    axis, slopes = "", []
    if len(xs) > 2:
        by_x = {v: _by_seed(group_records, param, v, key) for v in xs}
        by_x = {v: d for v, d in by_x.items() if d}
        if lo_x in by_x and len(by_x) > 2:
            axis = slope_axis(list(by_x))
            slopes = packing_slopes(by_x, axis)
    s_mean, s_se, s_ci = mean_interval(slopes) if slopes else (nan, nan, nan)
    rel = lambda v: v / ref if ref else nan  # noqa: E731
    if len(slopes) >= 2:
        direction = direction_of(s_mean, s_ci)
        decided = f"slope over {len(xs)} values ({'log ' if axis == 'log' else ''}{param}, {len(slopes)} packings)"
    else:
        direction = direction_of(change, ci)
        decided = "end values" + (f" ({pairing})" if pairing else "")
    return {"n_values": len(xs), "n_cases": len(group_records), "x_min": float(lo_x), "x_max": float(hi_x),
            "y_at_x_min": ylo, "y_at_x_max": yhi, "n_low": len(lo), "n_high": len(hi), "n_pairs": npairs,
            "pairing": pairing, "change": change, "change_se": se, "change_df": df, "change_ci95": ci,
            "relative_change": rel(change), "relative_change_se": rel(se), "relative_change_ci95": rel(ci),
            "slope_axis": axis, "n_slope_packings": len(slopes), "slope_relative_change": s_mean,
            "slope_relative_change_se": s_se, "slope_relative_change_ci95": s_ci, "decided_by": decided,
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
         "parameter, relative to its mean at the lowest value, +- the half-width of its two-sided 95 % "
         "confidence interval over packings (Student's t, n - 1 degrees of freedom for n pairs); where the "
         "parameter takes more than two values, also the change over the range of the per-packing "
         "least-squares slopes of the relative change (against the parameter or its log, said in the cell) "
         "with its 95 % interval, and the direction is that slope's. A direction is given only where the "
         "whole interval lies on one side of zero, otherwise 'not resolved'; then how the direction compares "
         "with the seed's. Definitions: docs/postprocessing.md, 'Table 2'.")


def _pct(v):
    return f"{100 * v:+.1f} %" if np.isfinite(v) else "undefined"


def _pm(v):
    return f" ± {100 * v:.1f} %" if np.isfinite(v) else " (no interval)"


def cell(r):
    seed = r["seed_direction"]
    cmp_ = f"; seed {ARROWS.get(seed, '')} {seed}: {r['comparison']}" if seed else ""
    n = f"{r['n_pairs']} pairs" if r["n_pairs"] else f"{r['n_low']}+{r['n_high']}"
    slope = ""
    if r.get("n_slope_packings", 0) >= 2:
        axis = "log " if r["slope_axis"] == "log" else ""
        slope = (f"; slope over {r['n_values']} values ({axis}x, {r['n_slope_packings']} packings): "
                 f"{_pct(r['slope_relative_change'])}{_pm(r['slope_relative_change_ci95'])}")
    return (f"{ARROWS[r['direction']]} {r['direction']}: {_pct(r['relative_change'])}"
            f"{_pm(r['relative_change_ci95'])} ({n}){slope}{cmp_}")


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
