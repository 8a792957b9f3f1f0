"""Sweep figures: influence of each varied parameter (seed Figs. 10, 12, 13)
and peak force against drop height with the Labiouse et al. (1996) formula."""

from pathlib import Path

import numpy as np

from . import sweep
from .design import labiouse_peak_force_N
from .plotting import finish, fmt, new_figure, non_default, param_label, parameter_text
from .table2 import LABELS, group_text

SEED_FIGURE = {"kn": "seed Fig. 10", "kn_drop": "seed Fig. 10", "mu_soil": "seed Fig. 12",
               "mu_soil_drop": "seed Fig. 12", "alpha_soil": "seed Fig. 13"}
# One panel per response of Table 2; two definitions of one response share a panel.
# The penetration at the end of the deceleration first: defined in every case
# (the first stop of a block that does not rebound is its rest).
PANELS = (((("penetration_end_of_deceleration_m", "at the end of deceleration"),
            ("penetration_first_stop_m", "at first stop"), ("final_penetration_m", "at rest")),
           "penetration [m]", 1.0),
          ((("peak_block_acceleration_m_s2", ""),), "peak block acceleration [m/s²]", 1.0),
          ((("peak_slab_force_N", "DEM total"), ("peak_slab_force_from_sensors_N", "from the gauges")),
           "peak slab force [kN]", 1e-3))
MARKERS = ("o", "s", "D")


def _common_parameters(records, skip):
    """Parameters equal in every finished case, for the caption."""
    recs = sweep.done(records)
    if not recs:
        return {}
    first = recs[0].parameters
    return {k: v for k, v in first.items()
            if k not in skip and all(r.parameters.get(k) == v for r in recs)}


def plot_influence(records, pclass, classes, outdir):
    param = pclass[0]
    grouped = sweep.groups(records, pclass, classes)
    grouped = {k: v for k, v in grouped.items() if len({r.parameters[param] for r in v}) > 1}
    if not grouped:
        return None
    fig, axes = new_figure(1, 3, size=(12, 4.4))
    xs = [r.parameters[param] for v in grouped.values() for r in v]
    logx = min(xs) > 0 and max(xs) / min(xs) >= 10
    for col, (keys, ylabel, scale) in enumerate(PANELS):
        ax = axes[0, col]
        for gi, (gkey, recs) in enumerate(grouped.items()):
            for ki, (key, what) in enumerate(keys):
                pts = sweep.aggregate(recs, param, key)
                if not pts:
                    continue
                x = np.array([p[0] for p in pts])
                m = np.array([p[1] for p in pts]) * scale
                sd = np.array([p[2] for p in pts]) * scale
                nmax = max(p[3] for p in pts)
                color = f"C{(gi * len(keys) + ki) % 10}"
                # With one group its fixed values go to the caption, keeping the legend short.
                prefix = f"{group_text(gkey)}: " if len(grouped) > 1 else ""
                prefix += f"{what}, " if what else ""
                mk = MARKERS[ki % len(MARKERS)]
                if nmax > 1:
                    ax.errorbar(x, m, yerr=np.where(np.isfinite(sd), sd, 0), marker=mk, capsize=3, color=color,
                                label=f"{prefix}mean ± 1 s.d. over packings")
                    xi = np.concatenate([np.full(p[3], p[0]) for p in pts])
                    yi = np.concatenate([p[4] for p in pts]) * scale
                    ax.plot(xi, yi, "x", ms=5, color=color, alpha=0.6, label=f"{prefix}single packings")
                else:
                    ax.plot(x, m, marker=mk, color=color, label=f"{prefix}one packing per value")
        if logx:
            ax.set_xscale("log")
        ax.set_xlabel(param_label(param) + (" (with " + ", ".join(pclass[1:]) + ")" if len(pclass) > 1 else ""))
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=6)
    title = (f"Influence of {LABELS.get(param, param).lower()} ({param})"
             + (f", {SEED_FIGURE[param]}" if param in SEED_FIGURE else ""))
    fixed = non_default(_common_parameters(records, set(pclass)))
    caption = (f"Fixed in all cases, away from the defaults: {parameter_text(fixed)}." if fixed
               else "Every other parameter at its default (inputs/defaults.lmp).")
    seeds = sorted({r.seed for r in sweep.done(records) if r.seed is not None})
    caption += f" Packing seeds: {', '.join(fmt(x) for x in seeds)}." if seeds else ""
    if len(grouped) == 1:
        only = next(iter(grouped))
        if only:
            caption += f" In this plot: {group_text(only)}."
    return finish(fig, Path(outdir) / f"influence_{param}.png", title, caption)


def plot_peak_force_vs_height(point_groups, me_kpa, radius_m, mass_kg, gravity, path, caption):
    """point_groups: [(label, [{'drop_height_m', 'peak_block_force_N', 'peak_slab_force_N'}, ...])]."""
    fig, axes = new_figure(size=(7.5, 5.2))
    ax = axes[0, 0]
    hmax = 10.0
    for gi, (label, pts) in enumerate(point_groups):
        pts = [p for p in pts if p.get("drop_height_m") is not None]
        if not pts:
            continue
        h = np.array([p["drop_height_m"] for p in pts], dtype=float)
        hmax = max(hmax, float(h.max()))
        fb = np.array([p["peak_block_force_N"] for p in pts], dtype=float) / 1e3
        fs = np.array([p["peak_slab_force_N"] for p in pts], dtype=float) / 1e3
        ax.plot(h, fb, "o", color=f"C{2 * gi}", label=f"simulated peak block force, {label}")
        ax.plot(h, fs, "s", mfc="none", color=f"C{2 * gi + 1}", label=f"simulated peak slab force, {label}")
    note = ""
    if me_kpa and radius_m:
        hh = np.linspace(0.0, hmax * 1.1, 200)
        for k, me in enumerate(me_kpa):
            f = labiouse_peak_force_N(me * 1e3, radius_m, mass_kg, hh, gravity) / 1e3
            ax.plot(hh, f, ls="--", color="k", alpha=0.4 + 0.6 * (k + 1) / len(me_kpa),
                    label=f"Labiouse et al. (1996), M_E = {me:g} kPa")
        note = f" Formula with R = {radius_m:g} m, m = {mass_kg:g} kg, g = {gravity:g} m/s²."
    elif me_kpa:
        note = " No block_radius_m in metadata: formula not drawn."
    else:
        note = " No M_E given (--me-kpa): formula not drawn."
    ax.set_xlabel("drop height H [m]")
    ax.set_ylabel("peak force [kN]")
    ax.set_xlim(left=0)
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    return finish(fig, path, "Peak impact force against drop height", caption + "." + note)


def peak_force_groups(records):
    """Simulated points for plot_peak_force_vs_height: one group per set of
    other parameters (a group with a single h too), or all cases together.
    Every finished case is a point: the caption counts them all."""
    classes = sweep.varied_parameters(records)
    hclass = next((c for c in classes if "h" in c), None)
    def point(r):
        return {"drop_height_m": r.summary.get("drop_height_m"),
                "peak_block_force_N": r.summary.get("peak_block_force_N"),
                "peak_slab_force_N": r.summary.get("peak_slab_force_N")}
    if hclass is None:
        return [("all finished cases", [point(r) for r in sweep.done(records)])]
    return [(group_text(key), [point(r) for r in recs])
            for key, recs in sweep.groups(records, hclass, classes).items()]


def sweep_figures(records, outdir, me_kpa=()):
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    classes = sweep.varied_parameters(records)
    paths = [plot_influence(records, c, classes, outdir) for c in classes]
    recs = sweep.done(records)
    if recs:
        s0 = recs[0].summary
        fixed = non_default(_common_parameters(records, {"h"}))
        caption = (f"{len(recs)} finished cases; fixed away from the defaults: {parameter_text(fixed)}" if fixed
                   else f"{len(recs)} finished cases")
        paths.append(plot_peak_force_vs_height(peak_force_groups(records), me_kpa, s0.get("block_radius_m"),
                                               s0.get("block_mass_kg"), s0.get("gravity_m_s2") or 9.81,
                                               outdir / "peak_force_vs_drop_height.png", caption))
    return [p for p in paths if p is not None]
