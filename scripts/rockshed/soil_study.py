"""The soils side by side (inputs/sweeps/gravel.txt, gravel_candidates.txt):
a row per soil, its other settings and drop height, with means over the
packings, and the tests of issue 25 on every soil other than the seed's.

    rockshed-post soils SWEEPDIR [--plates DIR] [--out DIR]

SWEEPDIR: the sweep's folder (scripts/sweep.sh). DIR of --plates: plate-load
tests (scripts/run_platetest.sh) of the sweep's beds; each case is then held
against Labiouse et al. (1996) with the M_E1 of its own bed, as
`rockshed-post labiouse` does. Writes DIR/soils.md and soils.csv (DIR of
--out: SWEEPDIR by default).

A case's soil is the soil=NAME it ran with (metadata.json); settings given
beside it (alpha_soil=0.7, say) make a row of their own, named by them.
The values at rest (penetration at rest, rest time, their ratio) are those
of the cases that came to rest only; the others are named under the table.

The tests (docs/scene.md "Soils"), on each soil other than the seed's
at its largest drop height, every packing:
- no bearing creep: penetration at rest at most CREEP_LIMIT x the
  penetration at the end of deceleration;
- no springy cushion: the first rebound's height below REBOUND_LIMIT x h;
- the budget closes: energy_balance_error at most BUDGET_LIMIT of the
  energy put in.
"""

import math

from . import labiouse, params as P
from .errors import InputFileError
from .study_tables import at_rest, mean_sd, open_study, response_cells, write_table
from .sweeptable import read_table

CREEP_LIMIT = 1.15
REBOUND_LIMIT = 0.05
BUDGET_LIMIT = 1e-3

# (key, heading, scale to the heading's unit, digits); keys of summary.json,
# or of _derived below
RESPONSES = [
    ("peak_block_force_N", "peak block force (kN)", 1e-3, 0),
    ("peak_slab_force_N", "peak slab load (kN)", 1e-3, 0),
    ("penetration_end_of_deceleration_m", "penetration at the end of deceleration (mm)", 1e3, 1),
    ("final_penetration_m", "penetration at rest (mm)", 1e3, 1),
    ("creep_ratio", "at rest / end of deceleration", 1.0, 2),
    ("rebound_m", "rebound (mm)", 1e3, 0),
    ("rebound_share", "rebound / h (%)", 100.0, 1),
    ("rest_time_s", "at rest after (s)", 1.0, 2),
    ("damping_share", "damping (% of E in)", 100.0, 1),
    ("friction_share", "friction (% of E in)", 100.0, 1),
    ("rolling_share", "rolling (% of E in)", 100.0, 1),
    ("plastic_share", "plastic contacts (% of E in)", 100.0, 1),
    ("energy_balance_error", "budget error (of E in)", 1.0, 6),
]
AT_REST = ("final_penetration_m", "creep_ratio", "rest_time_s")
# what does not tell one soil's rows apart
NOT_A_SETTING = ("seed", "seed_psd", "h")


def _number(v):
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else math.nan


def _derived(record):
    """The summary's responses, with the ratios the tests read."""
    s = dict(record.summary)
    e_in = _number(s.get("energy_input_J"))
    for key, share in (("energy_dissipated_damping_J", "damping_share"),
                       ("energy_dissipated_friction_J", "friction_share"), ("energy_rolling_J", "rolling_share"),
                       ("energy_plastic_J", "plastic_share")):
        s[share] = _number(s.get(key)) / e_in if e_in > 0 else math.nan
    # elastic contacts (plastic_ratio 1) write no plastic work: none
    if "energy_plastic_J" not in s and e_in > 0:
        s["plastic_share"] = 0.0
    h = _number(s.get("drop_height_m"))
    s["rebound_share"] = _number(s.get("rebound_m")) / h if h > 0 else math.nan
    end = _number(s.get("penetration_end_of_deceleration_m"))
    s["creep_ratio"] = _number(s.get("final_penetration_m")) / end if end > 0 else math.nan
    return s


def soil_of(record):
    return (record.metadata or {}).get("soil", "seed")


def _settings(cases):
    """{case name: 'NAME=VALUE ...'}: the soil and drop settings of each case
    that differ from its soil's own (the defaults under inputs/soils.txt);
    the packing, the height and the outputs are not settings."""
    params = P.read_defaults()
    own = {}
    out = {}
    for r in cases:
        soil = soil_of(r)
        if soil not in own:
            own[soil] = P.case_parameters(P.parse_assignments([] if soil == "seed" else [f"soil={soil}"]))
        diff = []
        for k in params:
            # as given (a sentinel as such: kn_drop = 0 is "the bed's kn")
            raw = r.raw_parameters
            if params[k]["group"] not in ("bed", "drop") or k in NOT_A_SETTING or k not in raw:
                continue
            v, base = raw[k], own[soil].get(k)
            same = (float(v) == float(base)) if isinstance(v, (int, float)) and isinstance(base, (int, float)) \
                else str(v) == str(base)
            if not same:
                diff.append(f"{k}={P.deck_value(v) if isinstance(v, (int, float)) else v}")
        out[r.name] = " ".join(diff)
    return out


def _formula(cases, platedir):
    """{case name: (M_E1 in Pa, model / formula)} from the plate tests of
    their beds (labiouse.compare); the cases without one are left out."""
    if platedir is None:
        return {}
    plates = labiouse.read_plate_tests(platedir)
    drops = []
    for r in cases:
        try:
            drops.append(labiouse.drop_of(r.name, r.parameters, r.summary))
        except ValueError:
            continue        # a case without the measures: no formula value for it
    rows, _ = labiouse.compare(drops, plates)
    return {r["case"]: (r["ME_Pa"], r["ratio"]) for r in rows if math.isfinite(r["ratio"])}


def tests(by, derived):
    """The issue's tests on each soil other than the seed's, at its largest
    height: [(soil and settings, h, [(test, passed, what was measured)])]."""
    out = []
    soils = sorted({k[0:2] for k in by if k[0] != "seed"})
    for soil, setting in soils:
        h = max(k[2] for k in by if k[0:2] == (soil, setting))
        group = by[(soil, setting, h)]
        ds = [derived[r.name] for r in group]
        creep = [d["creep_ratio"] for d, r in zip(ds, group) if at_rest(r)]
        rebound = [d["rebound_share"] for d in ds]
        budget = [_number(d.get("energy_balance_error")) for d in ds]
        moving = len(group) - len(creep)
        results = [
            (f"penetration at rest <= {CREEP_LIMIT:g} x at the end of deceleration",
             not moving and bool(creep) and max(creep) <= CREEP_LIMIT,
             (f"largest {max(creep):.2f}" if creep else "no case at rest")
             + (f"; {moving} of {len(group)} not at rest" if moving else "")),
            (f"rebound below {100 * REBOUND_LIMIT:g} % of h", all(x < REBOUND_LIMIT for x in rebound),
             f"largest {100 * max(rebound):.1f} % ({max(rebound) * h:.2f} m)"),
            (f"budget closes to {BUDGET_LIMIT:g} of the energy put in", all(x <= BUDGET_LIMIT for x in budget),
             f"largest {max(budget):.1e}"),
        ]
        out.append((soil + (f" {setting}" if setting else ""), h, len(group), results))
    return out


def study(sweepdir, platedir=None, outdir=None):
    sweepdir, outdir, cases = open_study(sweepdir, outdir)
    settings = _settings(cases)
    derived = {r.name: _derived(r) for r in cases}
    formula = _formula(cases, platedir)
    by = {}
    for r in cases:
        by.setdefault((soil_of(r), settings[r.name], float(r.summary["drop_height_m"])), []).append(r)

    head = (["soil", "settings", "h (m)", "packings", "spheres", "mid-depth solid fraction"]
            + [h for _, h, _, _ in RESPONSES] + (["M_E1 (MPa)", "model / Labiouse"] if formula else []))
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    rows = []
    # the seed's soil first, then the rows in the order of the sweep's table
    # (OUTDIR/table.txt), each soil's heights rising
    place = {}
    try:
        place = {c.name: i for i, c in enumerate(read_table(sweepdir / "table.txt"))}
    except InputFileError:
        pass
    first = {}
    for key, group in by.items():
        first[key[:2]] = min([first.get(key[:2], len(place))] + [place.get(r.name, len(place)) for r in group])
    order = sorted(by, key=lambda k: (k[0] != "seed", first[k[:2]], k[0], k[1], k[2]))
    for key in order:
        group = by[key]
        stats = [r.metadata["bed"]["stats"] for r in group]
        cells = [key[0], key[1] or "-", f"{key[2]:g}", str(len(group)),
                 mean_sd([s["particles"] for s in stats], 1, 0),
                 mean_sd([s.get("solid_fraction_mid") for s in stats], 1, 3)]
        cells += response_cells(group, RESPONSES, AT_REST, lambda r, k: _number(derived[r.name].get(k)), of="")
        if formula:
            cells += [mean_sd([formula[r.name][0] for r in group if r.name in formula], 1e-6, 1),
                      mean_sd([formula[r.name][1] for r in group if r.name in formula], 1, 2)]
        lines.append("| " + " | ".join(cells) + " |")
        for r in group:
            d = derived[r.name]
            rows.append({"case": r.name, "soil": key[0], "settings": key[1], "h_m": key[2],
                         "seed": int(r.parameters["seed"]), "spheres": r.metadata["bed"]["stats"]["particles"],
                         "solid_fraction_mid": r.metadata["bed"]["stats"].get("solid_fraction_mid"),
                         "came_to_rest": r.summary.get("came_to_rest"),
                         **{k: (d.get(k) if k not in AT_REST or at_rest(r) else None) for k, _, _, _ in RESPONSES},
                         "ME1_Pa": formula.get(r.name, (None, None))[0],
                         "model_over_labiouse": formula.get(r.name, (None, None))[1],
                         "wall_time_s": r.summary.get("wall_time_s")})
    commits = sorted({r.metadata.get("git_commit", "unknown")[:12] for r in cases})
    lines += ["", "Means ± standard deviation over the packings (the seeds of the sweep's table); a soil is the "
                  "soil=NAME of `inputs/soils.txt` its cases ran with, settings what its rows set beside it. Energy "
                  "shares: of the energy put in (the block's fall and the soil's), at the end of the drop. "
                  + ("Labiouse et al. (1996) with the M_E1 of each case's own bed (a 300 mm plate test). "
                     if formula else "") + f"Commit {', '.join(commits)}."]
    verdicts = tests(by, derived)
    if verdicts:
        lines += ["", "Tests (docs/scene.md \"Soils\"), every packing at the largest height:", "",
                  "| soil | h (m) | packings | test | passed | measured |", "|---|---|---|---|---|---|"]
        for name, h, n, results in verdicts:
            for test, ok, what in results:
                lines.append(f"| {name} | {h:g} | {n} | {test} | {'yes' if ok else 'NO'} | {what} |")
    moving = [r for r in cases if not at_rest(r)]
    note = None
    if moving:
        names = "; ".join(f"{r.name} (ended by {r.summary.get('end_reason')})" for r in moving)
        note = (f"Not at rest at the end of the drop, so left out of the values at rest: {names}.")
    return write_table(outdir, "soils", lines, rows, note, "soils")
