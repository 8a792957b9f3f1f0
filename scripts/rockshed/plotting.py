"""Common figure layout: Agg backend, parameter captions, saving."""

import textwrap

import matplotlib

# Runs happen on machines without a display; Agg must be chosen before pyplot.
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

DPI = 120

# Parameters the seed varies come first in captions so they are read first.
PRIORITY = ("h", "kn", "ks", "mu_soil", "mu_block", "alpha_soil", "alpha_block")
PARAM_UNITS = {"h": "m", "kn": "N/m", "ks": "N/m", "mu_soil": "-", "mu_block": "-",
               "alpha_soil": "-", "alpha_block": "-"}


def param_label(name):
    return f"{name} [{PARAM_UNITS.get(name, 'unit not stated')}]"


def fmt(v):
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def parameter_text(parameters, skip=()):
    keys = [k for k in PRIORITY if k in parameters] + sorted(k for k in parameters if k not in PRIORITY)
    return ", ".join(f"{k} = {fmt(parameters[k])}" for k in keys if k not in skip)


def run_caption(meta):
    head = f"case {meta.get('case', '?')}"
    extra = []
    for key, label in (("seed", "packing seed"), ("particles", "particles"), ("dt_s", "dt [s]")):
        if meta.get(key) is not None:
            extra.append(f"{label} = {fmt(meta[key])}")
    return f"{head}: {parameter_text(meta.get('parameters', {}))}; {', '.join(extra)}"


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
