"""Speed against accuracy: cost and error of each setting of a benchmark sweep
(tests/benchmarks/speed_accuracy, docs/speed-accuracy.md).

A case folder is named ``<setting><value>_<seed>`` (``dt0.05_s2``, ``L2.0_s1``,
``fast_s3``; ``ref_s1`` is the reference). For every metric the converged
solution is the mean over the packings of the ``dt0.02`` cases (the
reference bed, 0.02 x the critical step). For each (setting, value):

- ``cost_drop`` = mean drop wall time / mean drop wall time of the ``ref``
  cases; ``cost_bed`` and ``cost_total`` (bed + drop) likewise. All come from
  the one session of the sweep, so they share the machine's state.
- ``err`` = (mean over its packings - converged) / converged, and
  ``spread`` = half the range over its packings / converged: an error within
  the spread cannot be told from a change of packing.
- ``err_paired`` (settings that keep the reference bed: time step, outputs,
  skin) = the mean over packings of (case - converged case of the same
  packing) / converged: the error of the setting alone, without packing noise.
"""

import csv
import json
import math
import re
from pathlib import Path

import numpy as np

from .errors import InputFileError
from .sweep import collect

METRICS = (("peak_slab_force_N", "peak slab load"),
           ("peak_block_force_N", "peak block force"),
           # the headline penetration: defined in every case, and within the
           # benchmark's t_max also for a block that does not rebound
           ("penetration_end_of_deceleration_m", "penetration at the end of deceleration"))

# setting prefix -> (label, value of the reference, keeps the reference bed)
SETTINGS = {
    "dt": ("time step / critical step", 0.1, True),
    "r": ("radius scale", 1.0, False),
    "L": ("bed side [m]", 3.4, False),
    "out": ("output interval [s]", 1e-4, True),
    "skin": ("neighbour skin / r_min", 0.5, True),
    "novtk": ("no VTK snapshots", None, True),
    "minimal": ("minimal outputs", None, True),
    "fast": ("preset fast", None, False),
    # the bed's protocol: its cost is the bed's, and each bed is a packing
    # of its own, so these compare as means over packings
    "dtsettle": ("settling step / critical step", 0.3, False),
    "fill": ("volume poured / bed volume", 1.3, False),
}
RADIUS_REF = 0.04  # r_min of the reference: the radius scale is r_min / this
CONVERGED = ("dt", 0.02)
_NAME = re.compile(r"^(?P<setting>[A-Za-z]+)(?P<value>[0-9][0-9.e+-]*)?_(?P<seed>s[0-9]+)$")


def parse_case_name(name):
    """(setting, value or None, seed label), or None for a foreign folder."""
    m = _NAME.match(name)
    if not m or (m.group("setting") not in SETTINGS and m.group("setting") != "ref"):
        return None
    value = m.group("value")
    return m.group("setting"), (float(value) if value else None), m.group("seed")


def load_cases(outdir):
    """[{name, setting, value, seed, status, reason, metrics..., wall times}]
    of the benchmark's case folders, read by sweep.collect (status from
    DONE/FAILED, checked metadata)."""
    out = []
    for r in collect(outdir):
        parsed = parse_case_name(r.name)
        if parsed is None:
            continue
        setting, value, seed = parsed
        rec = {"name": r.name, "setting": setting, "value": value, "seed": seed,
               "status": r.status, "reason": r.reason}
        if r.status == "done":
            summary, meta = r.summary, r.metadata
            for key, _ in METRICS:
                # undefined in that case (a block still sinking at t_max has no
                # first stop): left out of the means, not a crash
                rec[key] = float("nan") if summary.get(key) is None else float(summary[key])
            rec["particles"] = int(summary["particles"])
            rec["dt_s"] = float(summary["dt_s"])
            rec["energy_balance_error"] = summary.get("energy_balance_error")
            rec["wall_drop_s"] = float(meta["wall_time_drop_s"])
            rec["wall_bed_s"] = float(meta["bed"]["wall_time_s"])
            rec["preset"] = meta.get("preset", "reference")
            rec["seed_value"] = meta.get("seed")
        out.append(rec)
    return out


def _mean(values):
    return float(np.mean(values)) if values else math.nan


def _group(cases, setting, value):
    return [c for c in cases if c["setting"] == setting and c["value"] == value and c["status"] == "done"]


def analyse(cases):
    """(rows, notes): one row per (setting, value), the reference included in
    every curve at its reference value; notes list what could not be used."""
    notes = [f"{c['name']}: {c['status']}: {c['reason']}" for c in cases if c["status"] != "done"]
    ref = _group(cases, "ref", None)
    conv = _group(cases, *CONVERGED)
    if not ref or not conv:
        raise InputFileError("benchmark", "needs done 'ref_*' and 'dt0.02_*' cases (the reference "
                             f"and the converged solution); found {len(ref)} and {len(conv)}")
    conv_by_seed = {c["seed"]: c for c in conv}
    conv_mean = {k: _mean([c[k] for c in conv]) for k, _ in METRICS}
    ref_drop = _mean([c["wall_drop_s"] for c in ref])
    ref_bed = _mean([c["wall_bed_s"] for c in ref])

    keys = sorted({(c["setting"], c["value"]) for c in cases if c["setting"] != "ref"},
                  key=lambda k: (list(SETTINGS).index(k[0]), k[1] if k[1] is not None else 0.0))
    rows = []

    def row(setting, value, group):
        label, ref_value, same_bed = SETTINGS[setting]
        r = {"setting": setting, "label": label,
             "value": value if value is not None else "",
             "seeds": " ".join(sorted(c["seed"] for c in group)), "n": len(group),
             "particles": _mean([c["particles"] for c in group]),
             "cost_drop": _mean([c["wall_drop_s"] for c in group]) / ref_drop,
             "cost_bed": _mean([c["wall_bed_s"] for c in group]) / ref_bed,
             "cost_total": (_mean([c["wall_drop_s"] + c["wall_bed_s"] for c in group])
                            / (ref_drop + ref_bed)),
             "wall_drop_s": _mean([c["wall_drop_s"] for c in group]),
             "wall_bed_s": _mean([c["wall_bed_s"] for c in group])}
        for key, _ in METRICS:
            vals = [c[key] for c in group]
            r[f"{key}_mean"] = _mean(vals)
            r[f"{key}_err"] = (_mean(vals) - conv_mean[key]) / conv_mean[key]
            r[f"{key}_spread"] = (max(vals) - min(vals)) / 2 / conv_mean[key] if len(vals) > 1 else math.nan
            paired = [(c[key] - conv_by_seed[c["seed"]][key]) / conv_by_seed[c["seed"]][key]
                      for c in group if c["seed"] in conv_by_seed]
            r[f"{key}_err_paired"] = _mean(paired) if same_bed and paired else math.nan
            r[f"{key}_err_paired_max"] = (max(abs(p) for p in paired)
                                         if same_bed and paired else math.nan)
        return r

    for setting in SETTINGS:
        values = [k[1] for k in keys if k[0] == setting]
        if not values:
            continue
        ref_value = SETTINGS[setting][1]
        if ref_value is not None and ref_value not in values:
            values.append(ref_value)  # the reference point of this curve
        for value in sorted(values, key=lambda v: -1 if v is None else v):
            group = ref if (value == ref_value and ref_value is not None) else _group(cases, setting, value)
            if not group:
                continue
            rows.append(row(setting, value, group))
    # the reference: the dt curve's row at the reference step, relabelled
    reference = row("dt", None, ref)
    reference.update(setting="reference", label="reference (defaults)", value="")
    rows.insert(0, reference)
    return rows, notes, {"converged": conv_mean, "ref_wall_drop_s": ref_drop, "ref_wall_bed_s": ref_bed,
                         "n_ref": len(ref), "n_converged": len(conv)}


def _pct(x):
    return "n/a" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{100 * x:+.1f}"


def _spread(x):
    return "" if isinstance(x, float) and math.isnan(x) else f" ± {100 * x:.1f}"


def error_of(row, key):
    """The error a row is judged by: paired where the setting keeps the
    reference bed (the packings cancel), else the difference of the means."""
    paired = row[f"{key}_err_paired"]
    return paired if not math.isnan(paired) else row[f"{key}_err"]


def markdown(rows, notes, info):
    conv = info["converged"]
    lines = [
        "Converged solution (mean of the dt 0.02 x critical cases, n = %d): peak slab load %.4g N, "
        "peak block force %.4g N, %s %.4g m. Reference: drop %.1f s, bed %.1f s "
        "(mean of %d cases)." % (info["n_converged"], conv["peak_slab_force_N"], conv["peak_block_force_N"],
                                 METRICS[2][1], conv[METRICS[2][0]], info["ref_wall_drop_s"],
                                 info["ref_wall_bed_s"], info["n_ref"]),
        "",
        "Errors in % of the converged value. `paired`: the setting keeps the reference bed, so each "
        "case is compared with the converged case of its own packing (mean over the packings; the "
        "packings cancel). `means`: the setting needs its own bed; the mean over its packings is "
        "compared with the converged mean, ± half the range over its packings.",
        "",
        "| setting | value | packings | spheres | drop cost | bed cost | total cost | compared | "
        + " | ".join(label for _, label in METRICS) + " |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        paired = not math.isnan(r["peak_slab_force_N_err_paired"])
        cells = []
        for key, _ in METRICS:
            c = _pct(error_of(r, key))
            if not paired:
                c += _spread(r[f"{key}_spread"])
            cells.append(c)
        value = r["value"] if r["value"] == "" else f"{r['value']:g}"
        lines.append(f"| {r['label']} | {value} | {r['n']} | {r['particles']:.0f} | {r['cost_drop']:.2f} | "
                     f"{r['cost_bed']:.2f} | {r['cost_total']:.2f} | {'paired' if paired else 'means'} | "
                     + " | ".join(cells) + " |")
    ref = rows[0]
    lines += ["", "Spread over the packings of the reference (half the range, % of the converged "
              "value): " + ", ".join(f"{label} {100 * ref[f'{k}_spread']:.1f}" for k, label in METRICS) + "."]
    if notes:
        lines += ["", "Cases not used:"] + [f"- {n}" for n in notes]
    return "\n".join(lines) + "\n"


def plot(rows, info, path):
    from .plotting import finish, new_figure
    fig, axes = new_figure(1, 3, size=(13, 4.6))
    curves = [s for s in SETTINGS if any(r["setting"] == s for r in rows)]
    markers = "osD^v<>p"
    for ax, (key, title) in zip(axes[0], METRICS):
        ref = rows[0]
        if not math.isnan(ref[f"{key}_spread"]):
            ax.axhspan(0, 100 * ref[f"{key}_spread"], color="0.85",
                       label="packing spread of the reference")
        for k, s in enumerate(curves):
            pts = [r for r in rows if r["setting"] == s]
            x = [r["cost_drop"] for r in pts]
            y = [100 * abs(error_of(r, key)) for r in pts]
            ax.plot(x, y, marker=markers[k % len(markers)], label=SETTINGS[s][0])
            for r, xi, yi in zip(pts, x, y):
                if r["value"] != "":
                    ax.annotate(f"{r['value']:g}", (xi, yi), fontsize=6, xytext=(3, 3),
                                textcoords="offset points")
        ax.set_xscale("log")
        ax.set_xlabel("drop wall time / reference drop")
        ax.set_ylabel(f"|error of the {title}| [%]")
        ax.set_title(title, fontsize=9)
        ax.grid(True, which="both", alpha=0.3)
    axes[0][0].legend(fontsize=7)
    caption = ("Error against the converged solution (dt = 0.02 x critical) against the drop's cost; one "
               "curve per setting, points labelled by the setting's value. Settings that keep the reference "
               "bed are compared packing by packing with the converged case of the same packing; the others "
               "by the mean over their packings. Grey: half the range of the reference over its packings. "
               "Data: speed_accuracy.csv.")
    return finish(fig, path, "Speed against accuracy (tests/benchmarks/speed_accuracy)", caption)


def stored_cases(outdir):
    """The cases of a stored benchmark (results-ref/speed-accuracy: no case
    folders): names, settings and wall times from its speed_accuracy.json,
    each metric from its summary.csv, read under today's keys, so that a
    metric added or renamed since is tabulated from what the cases stored."""
    from .sweep import read_summary_csv
    outdir = Path(outdir)
    path = outdir / "speed_accuracy.json"
    if not path.is_file():
        raise InputFileError(path, "file not found: --stored needs the benchmark's speed_accuracy.json")
    cases = json.loads(path.read_text())["cases"]
    _, rows = read_summary_csv(outdir / "summary.csv")
    by_name = {r["case"]: r for r in rows}
    for c in cases:
        row = by_name.get(c["name"])
        if c["status"] != "done":
            continue
        if row is None:
            raise InputFileError(outdir / "summary.csv", f"no row for case {c['name']} of speed_accuracy.json")
        for key, _ in METRICS:
            v = row.get(key)
            c[key] = float("nan") if not isinstance(v, (int, float)) or isinstance(v, bool) else float(v)
    return cases


def write_outputs(outdir, stored=False):
    outdir = Path(outdir)
    cases = stored_cases(outdir) if stored else load_cases(outdir)
    rows, notes, info = analyse(cases)
    fields = list(rows[0].keys())
    with open(outdir / "speed_accuracy.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=fields)
        w.writeheader()
        w.writerows(rows)
    (outdir / "speed_accuracy.md").write_text(markdown(rows, notes, info))
    (outdir / "speed_accuracy.json").write_text(json.dumps(
        {"info": info, "notes": notes, "cases": cases}, indent=1) + "\n")
    plot(rows, info, outdir / "speed_accuracy.png")
    return rows, notes, [outdir / n for n in ("speed_accuracy.csv", "speed_accuracy.md",
                                              "speed_accuracy.json", "speed_accuracy.png")]
