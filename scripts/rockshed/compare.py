"""Regression comparison of a summary.json with a reference summary.

A number passes when |value - reference| <= abs + rel * |reference|. The
tolerance of a key is the first entry of the table below whose pattern
(fnmatch) matches the flattened key, unless the reference folder holds a
tolerances.json ({"pattern": {"abs": a, "rel": r}}) whose entries are tried
first. Booleans and strings must be equal; keys matching IGNORE are reported
but never fail. A key of the reference missing from the summary fails.
"""

import fnmatch
import json
import math
from dataclasses import dataclass
from pathlib import Path

from . import paths
from .errors import InputFileError
from .summary import flatten

# (pattern, abs, rel). DEM impacts are chaotic in the packing: a rebuild or a
# different number of MPI ranks changes the result at the level of the packing
# spread, so dynamic results get a few percent, inputs none.
DEFAULT_TOLERANCES = [
    ("parameters.*", 0.0, 1e-9),
    ("particles", 0.0, 0.0),
    ("samples", 0.0, 0.0),
    ("seed", 0.0, 0.0),
    ("dt_s", 0.0, 1e-9),
    ("output_interval_s", 0.0, 1e-6),
    ("end_time_s", 0.0, 1e-6),
    ("drop_height_m", 0.0, 1e-9),
    ("bed_thickness_m", 0.0, 1e-9),
    ("block_mass_kg", 0.0, 1e-9),
    ("block_radius_m", 0.0, 1e-9),
    ("gravity_m_s2", 0.0, 1e-9),
    ("release_velocity_m_s", 0.0, 1e-6),
    ("energy_tolerance", 0.0, 0.0),
    ("static_slab_samples", 0.0, 0.0),
    ("impact_velocity_m_s", 0.0, 0.005),
    ("static_slab_force_N", 0.0, 0.01),
    ("soil_weight_N", 0.0, 0.01),
    ("time_of_first_contact_s", 2e-4, 0.0),
    ("static_slab_window_*", 2e-4, 0.0),
    ("contact_height_m", 2e-3, 0.0),
    ("contact_lowest_point_m", 2e-3, 0.0),
    # a body's turn: chaotic in the packing like the forces
    ("rotation_*_deg", 2.0, 0.1),
    ("time_of_*", 1e-3, 0.05),
    ("slab_map_time_s", 1e-3, 0.05),
    ("*penetration_m", 2e-3, 0.03),
    ("penetration_*_m", 2e-3, 0.03),
    # the creep at rest and the soil's energy then are statistics of the
    # packing's slow sink, bounded by the rest criterion (rest_v,
    # rest_ke_soil), not reproducible digits
    ("block_sink_rate_at_rest_m_s", 2e-3, 0.0),
    ("soil_kinetic_energy_end_J", 6.0, 0.0),
    ("impact_duration_s", 1e-3, 0.05),
    ("peak_*", 0.0, 0.05),
    ("slab_map_total_force_N", 0.0, 0.05),
    ("contact_impulse_N_s", 0.0, 0.02),
    ("energy_input_J", 0.0, 0.01),
    ("energy_balance_error", 0.01, 0.0),
    ("energy_negative_residual_rel", 0.01, 0.0),
    ("energy_*_J", 0.0, 0.05),
    ("*", 0.0, 0.05),
]
# Residuals are noise-level numbers whose relative change means nothing; they
# are covered by energy_balance_error and energy_dissipated_friction_J.
IGNORE = ("wall_time_s", "provenance.*", "case", "schema", "energy_residual_*")


@dataclass
class Check:
    key: str
    value: object
    reference: object
    ok: bool
    note: str


def tolerance_for(key, extra=()):
    for pattern, a, r in list(extra) + DEFAULT_TOLERANCES:
        if fnmatch.fnmatchcase(key, pattern):
            return a, r
    return 0.0, 0.05


def resolve(path):
    """A path as given, or, when it does not exist from here and is relative,
    the same path inside the repository (so that 'results-ref/h10-reference'
    works from any folder)."""
    p = Path(path)
    if not p.exists() and not p.is_absolute() and (paths.REPO_ROOT / p).exists():
        return paths.REPO_ROOT / p
    return p


def _load(path):
    p = resolve(path)
    if p.is_dir():
        p = p / "summary.json"
    if not p.is_file():
        raise InputFileError(p, "file not found")
    try:
        d = json.loads(p.read_text())
    except json.JSONDecodeError as e:
        raise InputFileError(p, f"invalid JSON: {e.msg}", e.lineno) from None
    if not isinstance(d, dict):
        raise InputFileError(p, "top level must be a JSON object")
    from .summary import upgrade
    return p, upgrade(d)


def _load_tolerances(ref_path):
    tp = ref_path.parent / "tolerances.json"
    if not tp.is_file():
        return []
    try:
        d = json.loads(tp.read_text())
        return [(k, float(v.get("abs", 0.0)), float(v.get("rel", 0.0))) for k, v in d.items()]
    except (json.JSONDecodeError, AttributeError, TypeError, ValueError) as e:
        raise InputFileError(tp, f"expected {{pattern: {{abs, rel}}}}: {e}") from None


def _num(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def compare(summary_path, reference_path):
    sp, s = _load(summary_path)
    rp, ref = _load(reference_path)
    extra = _load_tolerances(rp)
    fs, fr = flatten(s), flatten(ref)
    checks = []
    for key, rv in fr.items():
        if key == "warnings":
            continue
        ignored = any(fnmatch.fnmatchcase(key, p) for p in IGNORE)
        if key not in fs:
            checks.append(Check(key, None, rv, ignored, "ignored" if ignored else "missing from summary"))
            continue
        v = fs[key]
        if ignored:
            checks.append(Check(key, v, rv, True, "ignored"))
        elif _num(v) and _num(rv):
            a, r = tolerance_for(key, extra)
            diff = v - rv
            allowed = a + r * abs(rv)
            ok = math.isfinite(diff) and abs(diff) <= allowed
            rel = f", rel {diff / rv:+.3g}" if rv else ""
            checks.append(Check(key, v, rv, ok, f"diff {diff:+.4g}{rel}; tol abs {a:g} + rel {r:g} -> {allowed:.4g}"))
        elif rv is None or v is None:
            checks.append(Check(key, v, rv, v is None and rv is None, "both undefined" if v is None and rv is None else "defined in only one"))
        else:
            checks.append(Check(key, v, rv, v == rv, "equal" if v == rv else "differs"))
    for key in fs:
        if key not in fr and key != "warnings":
            checks.append(Check(key, fs[key], None, True, "not in reference (new key)"))
    return sp, rp, checks


def _input_differs(c):
    return c.key.startswith("parameters.") and c.value != c.reference


def format_report(sp, rp, checks, everything=False):
    """Inputs that differ first (a result that moves because an input moved is
    no regression), then what is outside tolerance, then, with everything,
    every key."""
    lines = [f"summary:   {sp}", f"reference: {rp}", ""]
    w = max((len(c.key) for c in checks), default=10)

    def row(c):
        flag = "ok  " if c.ok else "FAIL"
        return f"{flag} {c.key:<{w}}  {c.value!s:>14}  ref {c.reference!s:>14}  {c.note}"

    inputs = [c for c in checks if _input_differs(c)]
    if inputs:
        lines.append(f"inputs that differ ({len(inputs)}): the two runs are not the same case")
        lines += [f"  {c.key[len('parameters.'):]}: {c.value!s} (reference {c.reference!s})" for c in inputs]
    else:
        lines.append("inputs: the same parameters")
    failed = [c for c in checks if not c.ok]
    lines.append("")
    if failed:
        lines.append(f"outside tolerance ({len(failed)}):")
        lines += [row(c) for c in failed]
    if everything:
        lines += ["", "every key:"] + [row(c) for c in checks]
    lines.append("")
    lines.append(f"{len(checks)} keys compared, {len(failed)} outside tolerance"
                 + ("" if everything else " (--all lists every key)"))
    return "\n".join(lines)
