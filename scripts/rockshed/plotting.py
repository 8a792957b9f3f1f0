"""Common figure layout: Agg backend, parameter captions, saving."""

import functools
import math
import textwrap

import matplotlib

# Runs happen on machines without a display; Agg must be chosen before pyplot.
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


DPI = 120

# Parameters the seed varies come first in captions so they are read first.
PRIORITY = ("h", "kn", "ks", "kn_drop", "ks_drop", "mu_soil", "mu_soil_drop", "mu_block", "alpha_soil",
            "alpha_block")
PARAM_UNITS = {"h": "m", "kn": "N/m", "ks": "N/m", "kn_drop": "N/m", "ks_drop": "N/m", "mu_soil": "-",
               "mu_soil_drop": "-", "mu_block": "-", "alpha_soil": "-", "alpha_block": "-"}


def param_label(name):
    return f"{name} [{PARAM_UNITS.get(name, 'unit not stated')}]"


def fmt(v, digits=4):
    """A value as a caption or table shows it: an integer whole (a seed of
    32452843 stays rerunnable), any other number to `digits` significant
    digits, unless fewer digits give it exactly (1e+07, 0.7)."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return str(v)
    if isinstance(v, int):
        return str(v)
    if not math.isfinite(v):
        return str(v)
    short = f"{v:.{digits}g}"
    if float(short) == v:
        return short
    if v == int(v) and abs(v) < 1e15:
        return str(int(v))
    return short


@functools.lru_cache(maxsize=1)
def deck_defaults():
    """{name: {default, group, unit, ...}} of inputs/defaults.lmp, read by the
    decks' own parser (params.py); {} if it cannot be read."""
    from .params import read_defaults
    try:
        return read_defaults()
    except Exception:  # a caption must not cost a run its figures
        return {}


# Shown apart (packing seed) or derived from one that is shown.
# the seeds have their own place in a caption; the switches of pictures and
# progress lines change nothing a figure shows
NOT_IN_CAPTION = ("seed", "seed_psd", "render", "vtk", "vtk_dt", "progress_dt")


def non_default(parameters):
    """The parameters whose value differs from the deck default (all of them
    when the defaults cannot be read), internal ones left out."""
    d = deck_defaults()
    out = {}
    for k, v in parameters.items():
        if k in NOT_IN_CAPTION or (k in d and d[k].get("group") == "internal"):
            continue
        if k in d and isinstance(v, (int, float)) and not isinstance(v, bool) and float(v) == d[k]["default"]:
            continue
        if k in d and isinstance(v, str) and v == d[k]["default"]:
            continue
        out[k] = v
    return out


def _with_unit(k, v):
    unit = deck_defaults().get(k, {}).get("unit", PARAM_UNITS.get(k, ""))
    return f"{k} = {fmt(v)}" + (f" {unit}" if unit and unit != "-" else "")


def parameter_text(parameters, skip=()):
    keys = [k for k in PRIORITY if k in parameters] + sorted(k for k in parameters if k not in PRIORITY)
    return ", ".join(_with_unit(k, parameters[k]) for k in keys if k not in skip)


def run_caption(meta):
    changed = non_default(meta.get("parameters", {}))
    text = (parameter_text(changed) + " (the other parameters at their defaults, inputs/defaults.lmp)"
            if changed else "all parameters at their defaults (inputs/defaults.lmp)")
    extra = []
    seed = meta.get("seed", meta.get("parameters", {}).get("seed"))
    if seed is not None:
        extra.append(f"packing seed {fmt(seed)}")
    if meta.get("particles") is not None:
        extra.append(f"{fmt(meta['particles'])} spheres")
    return f"case {meta.get('case', '?')}: {text}; " + ", ".join(extra)


def new_figure(nrows=1, ncols=1, size=(7.5, 4.8), sharex=False, height_ratios=None):
    kw = {"gridspec_kw": {"height_ratios": height_ratios}} if height_ratios else {}
    fig, axes = plt.subplots(nrows, ncols, figsize=size, sharex=sharex, squeeze=False, **kw)
    return fig, axes


def finish(fig, path, title, caption):
    """Title on top, wrapped caption at the bottom, then save as PNG."""
    lines = textwrap.wrap(caption, 120)
    cap_h = 0.028 * len(lines) + 0.025
    fig.suptitle(title, fontsize=11)
    fig.tight_layout(rect=(0, cap_h, 1, 0.97))
    fig.text(0.01, cap_h - 0.01, "\n".join(lines), fontsize=7, va="top", ha="left")
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path
