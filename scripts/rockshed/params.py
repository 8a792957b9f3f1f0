"""Parameters of the rock-shed decks, read from inputs/defaults.lmp.

inputs/defaults.lmp is the one place where a parameter and its default are
written. Each parameter line has the form

    variable NAME index DEFAULT  # [group] {range} unit: description

This module parses it (stdlib only), validates NAME=VALUE arguments against
it and computes the key of the settled-bed cache.
"""

import hashlib
import json
import math
import re
from pathlib import Path

from .paths import REPO_ROOT as REPO
INPUTS = REPO / "inputs"
DEFAULTS = INPUTS / "defaults.lmp"
PRESETS = INPUTS / "presets.txt"
SOILS = INPUTS / "soils.txt"
PLUGIN = REPO / "plugin"

# Run-control names that run_case.sh accepts besides the deck parameters.
RUN_CONTROL = {
    "np": {"default": 1, "range": "int>=1", "unit": "-",
           "description": "MPI ranks (1 = serial, no mpirun)"},
    "preset": {"default": "reference", "range": "preset", "unit": "-",
               "description": "a named set of settings from inputs/presets.txt; "
                              "NAME=VALUE arguments override it"},
    "soil": {"default": "seed", "range": "soil", "unit": "-",
             "description": "a named soil from inputs/soils.txt (seed, gravel): its [bed] settings; "
                            "a preset and NAME=VALUE arguments override them"},
}

# The deck that builds the settled bed. Its content and that of every file
# it includes (bed_deck_files) are part of the cache key, except defaults.lmp:
# the bed depends on it only through the values of the [bed] parameters,
# which are in the key, so a new drop or output parameter does not throw the
# cached beds away.
BED_DECK = "bed.lmp"
DEFAULTS_REL = "defaults.lmp"
_INCLUDE = re.compile(r"^\s*include\s+\$\{inputs\}/(?P<rel>\S+)")
# The bed settles under fix damping/local, so its source is part of the key
# too: a changed fix gives another packing (round-off grows chaotically).
PLUGIN_SOURCES = ("fix_damping_local.cpp", "fix_damping_local.h")

_LINE = re.compile(r"^variable\s+(?P<name>\w+)\s+index\s+(?P<value>\S+)\s*(?:#\s*(?P<comment>.*))?$")
_GROUP = re.compile(r"\[(\w+)\]")
_RANGE = re.compile(r"\{([^}]*)\}")


class ParameterError(ValueError):
    pass


# A range whose alternatives are all words ({epsd2|epsd}) makes a parameter
# a choice of names: its value is the word itself, not a number.
_WORD = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")


def choices(spec):
    """The names a choice parameter allows, or None for a numeric range."""
    alts = spec.split("|") if spec else []
    words = alts and all(_WORD.match(a) and a not in ("prime", "int", "file") for a in alts)
    return alts if words else None


def read_defaults(path=DEFAULTS):
    """{name: {default, group, range, unit, description}} in file order."""
    params = {}
    for lineno, line in enumerate(Path(path).read_text().splitlines(), 1):
        m = _LINE.match(line.strip())
        if not m:
            continue
        comment = m.group("comment") or ""
        g = _GROUP.search(comment)
        r = _RANGE.search(comment)
        rest = comment
        if g:
            rest = rest.replace(g.group(0), "", 1)
        if r:
            rest = rest.replace(r.group(0), "", 1)
        unit, _, desc = rest.strip().partition(":")
        name = m.group("name")
        if name in params:
            raise ParameterError(f"{path}:{lineno}: parameter '{name}' defined twice")
        spec = r.group(1) if r else ""
        params[name] = {
            "default": m.group("value") if choices(spec) or spec == "file" else float(m.group("value")),
            "default_text": m.group("value"),
            "group": g.group(1) if g else "",
            "range": r.group(1) if r else "",
            "unit": unit.strip(),
            "description": desc.strip(),
            "line": lineno,
        }
    if not params:
        raise ParameterError(f"{path}: no 'variable NAME index VALUE' lines found")
    return params


# LIGGGHTS reads its seeds as C ints and wants primes above 10000; the bed
# also uses the next prime above the seed (seed_psd), which must fit too.
INT_MAX = 2**31 - 1
SEED_MAX = 2147483629                  # the prime before INT_MAX (a prime): its next prime is INT_MAX
# LIGGGHTS refuses two fixes with one seed, and the size-class templates of
# bed.lmp and calibration.lmp have fixed seeds (10007 ... 10061): the seed
# and the next prime above it start above the highest (template_seeds).
_TEMPLATE_SEED = re.compile(r"^\s*fix\s+\S+\s+\S+\s+particletemplate/\S+\s+(\d+)")


def template_seeds(inputs=INPUTS):
    """The fixed seeds of the particle templates of the decks that draw spheres."""
    seeds = set()
    for deck in ("bed.lmp", "calibration.lmp"):
        path = Path(inputs) / deck
        if path.is_file():
            for line in path.read_text().splitlines():
                m = _TEMPLATE_SEED.match(line.split("#", 1)[0])
                if m:
                    seeds.add(int(m.group(1)))
    return seeds


def is_prime(n):
    """Exact test on integers (n is at most INT_MAX here: see SEED_MAX)."""
    if isinstance(n, float):
        if not n.is_integer():
            return False
        n = int(n)
    if n < 2:
        return False
    if n % 2 == 0:
        return n == 2
    f = 3
    while f * f <= n:
        if n % f == 0:
            return False
        f += 2
    return True


def next_prime(n):
    k = int(n) + 1
    while not is_prime(k):
        k += 1
    return k


# the first prime above 10000 and above every template seed
SEED_MIN = next_prime(max(template_seeds() | {10000}))


_TERM = re.compile(r"^(>=|<=|>|<)?\s*([-+0-9.eE]+)$")


def _term_ok(value, term):
    if term == "int":
        return value == int(value)
    if ".." in term:
        lo, hi = (float(x) for x in term.split(".."))
        return lo <= value <= hi
    m = _TERM.match(term)
    op, x = m.group(1), float(m.group(2))
    return {None: value == x, ">": value > x, ">=": value >= x, "<": value < x, "<=": value <= x}[op]


def _term_text(term):
    if term == "int":
        return "a whole number"
    if ".." in term:
        lo, hi = term.split("..")
        return f"in [{lo}, {hi}]"
    m = _TERM.match(term)
    if m.group(1) is None:
        return m.group(2)
    return f"{m.group(1)} {m.group(2)}"


def range_text(spec):
    """What a range of defaults.lmp allows, in words."""
    if spec == "prime":
        return (f"a prime number from {SEED_MIN} to {SEED_MAX} (LIGGGHTS takes primes above 10000 "
                f"that fit a C int, the size classes use the next prime above it, and the seeds "
                f"{', '.join(str(x) for x in sorted(template_seeds()))} of the size-class templates are taken)")
    if spec == "0|1":
        return "0 (off) or 1 (on)"
    if spec == "file":
        return "the name of a readable file"
    if choices(spec):
        return "one of " + ", ".join(choices(spec))
    alts = []
    for alt in spec.split("|"):
        terms = alt.split()
        words = [_term_text(t) for t in terms]
        if words and words[0] == "a whole number":
            alts.append("a whole number " + " and ".join(words[1:]) if len(words) > 1 else words[0])
        elif len(terms) == 1 and ".." not in terms[0] and _TERM.match(terms[0]).group(1) is None:
            alts.append(words[0])
        else:
            alts.append("a number " + " and ".join(words))
    return " or ".join(alts)


def _check_range(name, value, spec):
    """None if value satisfies spec, else what is allowed.

    A spec is alternatives separated by '|', each a conjunction of terms
    separated by spaces: '>0', '>=1e-8', '<=100', 'LO..HI' (inclusive), a
    plain number (that value), 'int' (a whole number); 'prime' is a seed.
    The legacy forms '0..1', '0|1' and 'int>=1' are spelled the same way."""
    if not spec:
        return None
    if spec == "file":
        return None if isinstance(value, str) else range_text(spec)
    if choices(spec):
        return None if value in choices(spec) else range_text(spec)
    if isinstance(value, str):
        return range_text(spec)
    spec = spec.replace("int>=1", "int >=1")
    if spec == "prime":
        ok = SEED_MIN <= value <= SEED_MAX and is_prime(value)
        return None if ok else range_text(spec)
    try:
        for alt in spec.split("|"):
            if all(_term_ok(value, t) for t in alt.split()):
                return None
    except (AttributeError, ValueError):
        raise ParameterError(f"unknown range '{{{spec}}}' for parameter '{name}' in defaults.lmp") from None
    return range_text(spec)


def _read_named_lines(path, kind):
    """{name: [NAME=VALUE, ...]} of a file of named settings (presets.txt,
    soils.txt: a line "NAME  [NAME=VALUE ...]  # description")."""
    named = {}
    for lineno, raw in enumerate(Path(path).read_text().splitlines(), 1):
        fields = raw.split("#", 1)[0].split()
        if not fields:
            continue
        name, args = fields[0], fields[1:]
        if not re.match(r"^[A-Za-z][A-Za-z0-9_-]*$", name) or "=" in name:
            raise ParameterError(f"{path}:{lineno}: '{name}' is not a {kind} name (letters, digits, _ -)")
        if name in named:
            raise ParameterError(f"{path}:{lineno}: {kind} '{name}' defined twice")
        bad = [a for a in args if "=" not in a or a.startswith(tuple(f"{n}=" for n in RUN_CONTROL))]
        if bad:
            raise ParameterError(f"{path}:{lineno}: {kind} '{name}': '{bad[0]}' is not a deck "
                                 "parameter assignment NAME=VALUE")
        named[name] = args
    return named


def read_presets(path=PRESETS):
    """{preset name: [NAME=VALUE, ...]} in file order (format: the head of
    inputs/presets.txt). The assignments are checked when a preset is used."""
    return _read_named_lines(path, "preset")


# What a soil may not set: the bed's size and packing are the case's, not
# the soil's, so that soil=NAME changes the material and its preparation only.
NOT_SOIL = ("L", "thickness", "seed", "fill_factor", "fill_fraction", "settle_tmax")


def read_soils(path=SOILS, params=None):
    """{soil name: [NAME=VALUE, ...]} in file order (format: the head of
    inputs/soils.txt). A soil sets [bed] parameters only, and not the bed's
    size or packing (NOT_SOIL): the bed, the plate-load test and the
    calibration all take them. The values are checked when a soil is used."""
    soils = _read_named_lines(path, "soil")
    params = params if params is not None else read_defaults()
    for name, args in soils.items():
        for a in args:
            n = a.partition("=")[0]
            if params.get(n, {}).get("group") != "bed" or n in NOT_SOIL:
                raise ParameterError(f"{path}: soil '{name}': '{a}' is not a soil property: a soil sets "
                                     "parameters of the [bed] group of inputs/defaults.lmp, except "
                                     + ", ".join(NOT_SOIL))
    return soils


def _pick(args, kind, default, read, where):
    """(name, its settings, the other arguments) of a KIND=NAME among ARGS
    (a preset, a soil): DEFAULT and no settings without one; READ() gives
    the named sets of the file WHERE."""
    chosen = [a for a in args if a.strip().startswith(f"{kind}=")]
    rest = [a for a in args if not a.strip().startswith(f"{kind}=")]
    if not chosen:
        return default, [], rest
    if len(chosen) > 1:
        raise ParameterError(f"argument '{chosen[1]}': {kind} given twice ({chosen[0]}, {chosen[1]})")
    name = chosen[0].partition("=")[2].strip()
    table = read()
    if name not in table:
        raise ParameterError(f"argument '{chosen[0]}': unknown {kind} '{name}'; {kind}s "
                             f"({where}): {' '.join(table)}")
    return name, table[name], rest


def _given(args):
    return {a.partition("=")[0].strip() for a in args}


def expand_preset(args, presets=None):
    """(preset name, arguments): a preset=NAME among ARGS replaced by the
    preset's assignments, which the other arguments then override (an
    argument given explicitly always wins, wherever it stands)."""
    name, settings, rest = _pick(args, "preset", "reference",
                                 lambda: presets if presets is not None else read_presets(), "inputs/presets.txt")
    given = _given(rest)
    return name, [a for a in settings if a.partition("=")[0] not in given] + rest


def expand_soil(args, soils=None):
    """(soil name, arguments): a soil=NAME among ARGS replaced by the soil's
    assignments, which every other argument (a preset's too) overrides.
    With cal_phi_target the calibration chooses the specimen's compaction
    itself, so the soil's compact_mu (the bed's preparation) is left out
    then (docs/calibration.md "Preparation")."""
    name, settings, rest = _pick(args, "soil", "seed",
                                 lambda: soils if soils is not None else read_soils(), "inputs/soils.txt")
    given = _given(rest)
    for a in rest:
        n, _, text = a.partition("=")
        try:
            target = n.strip() == "cal_phi_target" and float(text) > 0
        except ValueError:
            target = False      # not a number: parse_assignments says so
        if target:
            given.add("compact_mu")
    return name, [a for a in settings if a.partition("=")[0] not in given] + rest


def parse_assignments(args, params=None, presets=None, soils=None):
    """NAME=VALUE strings -> {name: (value_float, text)}; raises ParameterError
    naming the argument and what is allowed. Nothing is run before this.
    A preset=NAME and a soil=NAME are expanded first (expand_preset,
    expand_soil: the arguments win over the preset, the preset over the
    soil); their names are returned as the entries 'preset': (None, NAME)
    and 'soil': (None, NAME)."""
    params = params if params is not None else read_defaults()
    preset, args = expand_preset(list(args), presets)
    soil, args = expand_soil(args, soils)
    allowed = {n: p for n, p in params.items() if p["group"] != "internal"}
    allowed.update(RUN_CONTROL)
    out = {}
    errors = []
    for arg in args:
        name, eq, text = arg.partition("=")
        name = name.strip()
        if not eq or not name:
            errors.append(f"argument '{arg}' is not NAME=VALUE")
            continue
        if name not in allowed:
            if name in params:
                errors.append(f"argument '{arg}': '{name}' is set by run_case.sh itself, not an option")
            else:
                close = [n for n in allowed if n.lower().startswith(name.lower()[:2])]
                hint = f" (similar: {', '.join(sorted(close)[:6])})" if close else ""
                errors.append(f"argument '{arg}': unknown name '{name}'{hint}; allowed names: "
                              + " ".join(sorted(allowed)))
            continue
        if allowed[name]["range"] == "file":
            # a file the drivers read (never the decks): kept as its absolute
            # path, so that it is found from the case's folder too
            path = Path(text.strip()).expanduser()
            if not text.strip() or not path.is_file():
                errors.append(f"argument '{arg}': {name} must be {range_text('file')}; "
                              f"'{text.strip()}' is not a file")
            elif name in out:
                errors.append(f"argument '{arg}': {name} given twice")
            else:
                out[name] = (str(path.resolve()), text.strip())
            continue
        if choices(allowed[name]["range"]):
            problem = _check_range(name, text.strip(), allowed[name]["range"])
            if problem:
                errors.append(f"argument '{arg}': {name} must be {problem}")
            elif name in out:
                errors.append(f"argument '{arg}': {name} given twice")
            else:
                out[name] = (text.strip(), text.strip())
            continue
        try:
            value = float(text)
        except ValueError:
            value = None
        if value is None or not math.isfinite(value):
            errors.append(f"argument '{arg}': '{text}' is not a number ({name} must be "
                          f"{_check_range(name, -math.inf, allowed[name]['range']) or 'a number'})")
            continue
        problem = _check_range(name, value, allowed[name]["range"])
        if problem:
            errors.append(f"argument '{arg}': {name} must be {problem}")
            continue
        if name in out:
            errors.append(f"argument '{arg}': {name} given twice")
            continue
        out[name] = (value, text.strip())
    if errors:
        if preset != "reference":
            errors.append(f"(preset '{preset}' of inputs/presets.txt was expanded to: "
                          + " ".join(read_presets()[preset] if presets is None else presets[preset]) + ")")
        if soil != "seed":
            errors.append(f"(soil '{soil}' of inputs/soils.txt was expanded to: "
                          + " ".join(read_soils()[soil] if soils is None else soils[soil]) + ")")
        raise ParameterError("\n".join(errors))
    out["preset"] = (None, preset)
    out["soil"] = (None, soil)
    return out


# A frictionless bed (mu_soil = 0) settles with its own damping and rms
# criterion when alpha_settle and settle_v are not given (defaults.lmp,
# docs/scene.md "Friction 0"): {parameter: the one whose value it takes then}.
# defaults.lmp makes the same choice for the decks run by hand.
FRICTIONLESS = {"alpha_settle": "alpha_settle_frictionless", "settle_v": "settle_v_frictionless"}


def case_parameters(assignments, params=None):
    """Every deck parameter of a case: defaults overridden by the assignments,
    with the derived internal ones (seed_psd) filled in, and on a frictionless
    soil the FRICTIONLESS defaults. {name: float}."""
    params = params if params is not None else read_defaults()
    values = {n: p["default"] for n, p in params.items()}
    for n, (v, _) in assignments.items():
        if n in values:
            values[n] = v
    values["seed_psd"] = float(next_prime(values["seed"]))
    if values.get("mu_soil") == 0:
        for name, alt in FRICTIONLESS.items():
            if name not in assignments and alt in values:
                values[name] = values[alt]
    # a body (block_shape cube or clump) moves under fix rigid, which fix
    # slip/work does not take: friction is then the budget's residual
    # (inputs/drop.lmp makes the same choice for the deck run by hand)
    if values.get("block_shape", "sphere") != "sphere" and "slip_work" not in assignments:
        values["slip_work"] = 0.0
    for name, p in params.items():
        problem = _check_range(name, values[name], p["range"])
        if problem:
            raise ParameterError(f"default of {name} ({values[name]}) must be {problem}")
    if values["r_min"] >= values["r_max"]:
        raise ParameterError(f"r_min ({values['r_min']:g}) must be below r_max ({values['r_max']:g})")
    return values


# Sensors P3..P7 lie along +x from the impact point (inputs/drop.lmp).
SENSORS = ("P3", "P4", "P5", "P6", "P7")
# Density of the block implied by its mass and radius: bounds wide enough
# for any rock or metal block (the extremes benchmark uses 25 600 kg/m^3),
# narrow enough to catch a mass or radius typed in the wrong unit.
BLOCK_DENSITY = (10.0, 1e5)
# Rows of the time series within t_max, and within the time the block takes
# to cross the cushion at its impact speed (the impact lasts about that long:
# 19 ms against 36 ms in results-ref/h10-reference); the post-processing
# also warns when few rows lie between first contact and the peak force
# (scripts/rockshed/readers.py).
MIN_ROWS = 10


def max_ranks(environ=None):
    """(largest np, why): the Slurm allocation when there is one; with a
    launcher of one's own (ROCKSHED_MPIRUN, e.g. a hostfile) no limit here;
    else twice the cores of this machine (more ranks only slow a case down)."""
    import os
    env = os.environ if environ is None else environ
    if env.get("SLURM_NTASKS", "").isdigit():
        return int(env["SLURM_NTASKS"]), "the tasks of this Slurm allocation (SLURM_NTASKS)"
    if env.get("ROCKSHED_MPIRUN"):
        return None, ""
    try:
        cores = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        cores = os.cpu_count() or 1
    return 2 * cores, f"twice the {cores} cores of this machine; more ranks only slow a case down"


# The groups of defaults.lmp that do nothing in a command (refused there),
# and the command each belongs to.
USELESS = {"drop": ("calib", "plate"), "calibration": ("drop", "out", "plate"),
           "platetest": ("drop", "out", "calib")}
GROUP_COMMAND = {"calib": ("the calibration test", "scripts/run_calibration.sh"),
                 "plate": ("the plate-load test", "scripts/run_platetest.sh"),
                 "drop": ("the drop", "scripts/run_case.sh"), "out": ("the drop", "scripts/run_case.sh")}


def bed_errors(v):
    """What a settled bed of these parameters cannot be."""
    errors = []
    if v["thickness"] < 2 * v["r_min"]:
        errors.append(f"thickness ({v['thickness']:g} m) must be at least one layer of the smallest spheres, "
                      f"2 r_min = {2 * v['r_min']:g} m: the bed keeps only the spheres whose centre lies below "
                      "thickness after the first settling, so a thinner bed holds a partial layer or none; "
                      "raise thickness or lower r_min and r_max")
    return errors


def plate_errors(v):
    """What makes a plate-load test (scripts/run_platetest.sh) meaningless:
    a plate the side walls hold, a seat above the first load level, a
    secant of M_E whose ends are not load levels (docs/platetest.md)."""
    errors = []
    step = v["plate_p_max"] / v["plate_steps"]
    if v["plate_diameter"] > 0.5 * v["L"]:
        errors.append(f"plate_diameter ({v['plate_diameter']:g} m) must be at most L/2 = {0.5 * v['L']:g} m: "
                      f"the side walls of the {v['L']:g} m bed are symmetry planes, and a wider plate is held "
                      "by its mirror images")
    if v["plate_p0"] >= step:
        errors.append(f"plate_p0 ({v['plate_p0']:g} Pa) must be below the first load level plate_p_max / "
                      f"plate_steps = {step:g} Pa: the seat comes before the first loading")
    for n in ("plate_p_lo", "plate_p_hi"):
        k = v[n] / step
        if abs(k - round(k)) > 1e-9 * max(1.0, k) or not 1 <= round(k) <= v["plate_steps"]:
            levels = ", ".join(f"{step * j:g}" for j in range(1, int(v["plate_steps"]) + 1))
            errors.append(f"{n} ({v[n]:g} Pa) must be a load level, plate_p_max k / plate_steps ({levels} Pa): "
                          "the secant of M_E joins two held levels")
    if 0 < v["plate_bed_p"] <= v["plate_p0"]:
        errors.append(f"plate_bed_p ({v['plate_bed_p']:g} Pa) must be 0 (no bedding) or above plate_p0 "
                      f"({v['plate_p0']:g} Pa): the plate is pressed in before it is unloaded to the seat")
    if v["plate_p_lo"] >= v["plate_p_hi"]:
        errors.append(f"plate_p_lo ({v['plate_p_lo']:g} Pa) must be below plate_p_hi ({v['plate_p_hi']:g} Pa)")
    if v["plate_hold"] > v["plate_step_tmax"]:
        errors.append(f"plate_hold ({v['plate_hold']:g} s) must be at most plate_step_tmax "
                      f"({v['plate_step_tmax']:g} s): a level is held for plate_hold within plate_step_tmax")
    return errors


def check_together(values, assignments, command="drop", environ=None):
    """(errors, warnings) about what only makes sense together: the block
    and the sensors on the bed, the sampling against t_max, the ranks against
    the cores, the names that do nothing in this command. Each message names
    the arguments and what is allowed."""
    errors, warnings = [], []
    params = read_defaults()
    given = {n for n in assignments if n not in RUN_CONTROL}
    for n in sorted(given):
        group = params.get(n, {}).get("group")
        if group in USELESS[command]:
            what, other = GROUP_COMMAND[group]
            errors.append(f"argument '{n}={assignments[n][1]}': {n} is a parameter of {what} "
                          f"({other}), it does nothing here")
    if values.get("mu_soil", 0) != 0:
        for n in sorted(set(FRICTIONLESS.values()) & given):
            warnings.append(f"argument '{n}={assignments[n][1]}': {n} applies to a frictionless bed "
                            f"(mu_soil=0) only; with mu_soil={deck_value(values['mu_soil'])} it does nothing")
    else:
        for name, alt in FRICTIONLESS.items():
            if name in given and alt in given:
                warnings.append(f"argument '{alt}={assignments[alt][1]}': {name}={assignments[name][1]} "
                                f"is given too and wins")
    if "eta_roll" in given and (values.get("mu_roll", 0) == 0 or values.get("rolling_model") != "epsd"):
        warnings.append(f"argument 'eta_roll={assignments['eta_roll'][1]}': eta_roll is the rolling dashpot "
                        f"of rolling_model=epsd with mu_roll > 0; with mu_roll={deck_value(values['mu_roll'])} "
                        f"and rolling_model={values.get('rolling_model')} it does nothing")
    if "np" in assignments:
        limit, why = max_ranks(environ)
        np_ = int(assignments["np"][0])
        if limit is not None and np_ > limit:
            errors.append(f"argument 'np={assignments['np'][1]}': np must be a whole number from 1 to "
                          f"{limit} ({why})")
    v = values
    warnings += far_from_defaults(v, command)
    c = v.get("compact_mu", -1)
    if c > v["mu_soil"]:
        errors.append(f"argument 'compact_mu={deck_value(c)}': compact_mu must be -1 (no compaction) or from 0 "
                      f"to mu_soil = {deck_value(v['mu_soil'])}: the compaction pours and first settles the "
                      "bed with a friction below the soil's own (docs/scene.md \"Compaction\")")
    if v.get("plastic_ratio", 1) > 1 and v.get("mu_roll", 0) > 0:
        errors.append(f"argument 'plastic_ratio={deck_value(v['plastic_ratio'])}': plastic contacts are "
                      "computed by pair gran/lean, which has no rolling friction: give plastic_ratio=1 or "
                      f"mu_roll=0 (mu_roll is {deck_value(v['mu_roll'])}; docs/scene.md \"Plastic contacts\")")
    if v.get("plastic_ratio", 1) > 1 and v.get("lean_pair", 1) == 0:
        errors.append(f"argument 'plastic_ratio={deck_value(v['plastic_ratio'])}': only pair gran/lean "
                      "computes plastic contacts (lean_pair=1); stock pair gran would ignore them")
    if command == "calibration":
        if v.get("cal_phi_target", 0) > 0 and "compact_mu" in given:
            errors.append(f"argument 'compact_mu={assignments['compact_mu'][1]}': cal_phi_target="
                          f"{assignments['cal_phi_target'][1]} chooses the friction of the specimen's "
                          "compression (compact_mu) itself; give compact_mu or cal_phi_target, not both "
                          "(docs/calibration.md \"Preparation\")")
        return errors, warnings
    errors += bed_errors(v)
    if command == "platetest":
        return errors + plate_errors(v), warnings
    e, w = shape_errors(v, assignments)
    errors, warnings = errors + e, warnings + w
    half = 0.5 * v["L"]
    if v["block_radius"] > 0.25 * v["L"]:
        errors.append(f"block_radius ({v['block_radius']:g} m) must be at most L/4 = {0.25 * v['L']:g} m "
                      f"(the block's width at most half the bed's side L = {v['L']:g} m, so that the "
                      "side walls do not hold the cushion under it)")
    rho = v["block_mass"] / (4.0 / 3.0 * 3.141592653589793 * v["block_radius"] ** 3)
    if not BLOCK_DENSITY[0] <= rho <= BLOCK_DENSITY[1]:
        errors.append(f"block_mass ({v['block_mass']:g} kg) and block_radius ({v['block_radius']:g} m) "
                      f"give a block density of {rho:.3g} kg/m^3; it must lie in "
                      f"[{BLOCK_DENSITY[0]:g}, {BLOCK_DENSITY[1]:g}] kg/m^3 (rock: about 2600)")
    off = []
    for k, name in enumerate(SENSORS):
        x = v["sensor_x0"] + k * v["sensor_dx"]
        if x - 0.5 * v["sensor_size"] >= half:
            off.append(f"{name} (x = {x:g} m)")
    if len(off) == len(SENSORS):
        errors.append(f"sensor_x0 ({v['sensor_x0']:g} m): every sensor lies off the slab (the slab "
                      f"spans |x| <= L/2 = {half:g} m); sensor_x0 must be below {half:g} m")
    elif off:
        warnings.append(f"sensors {', '.join(off)} lie off the slab (|x| <= L/2 = {half:g} m): "
                        "their forces will be 0 (sensor_x0, sensor_dx)")
    v0 = math.sqrt(2.0 * v["g"] * v["h"])
    if v0 > 0 and v["out_dt"] > v["thickness"] / (MIN_ROWS * v0):
        errors.append(f"out_dt ({v['out_dt']:g} s) must be at most thickness / ({MIN_ROWS} v0) = "
                      f"{v['thickness'] / (MIN_ROWS * v0):.3g} s: the block enters the "
                      f"{v['thickness']:g} m cushion at v0 = {v0:.3g} m/s and is stopped within about "
                      f"thickness / v0, which the time series must sample at least {MIN_ROWS} times "
                      "to resolve the impact")
    if v["out_dt"] * MIN_ROWS > v["t_max"]:
        errors.append(f"out_dt ({v['out_dt']:g} s) must be at most t_max / {MIN_ROWS} = "
                      f"{v['t_max'] / MIN_ROWS:g} s: the time series needs at least {MIN_ROWS} rows "
                      f"within t_max = {v['t_max']:g} s")
    if v["dt"] > 0:
        if v["t_max"] / v["dt"] > 1e9:
            errors.append(f"t_max / dt = {v['t_max'] / v['dt']:.3g} steps: at most 1e9 (LIGGGHTS counts "
                          "steps in C ints); raise dt or lower t_max")
        for n in ("slab_dt", "check_dt"):
            if v[n] < v["dt"]:
                errors.append(f"{n} ({v[n]:g} s) must be at least the time step dt ({v['dt']:g} s)")
    warnings += output_warnings(v)
    return errors, warnings


# The parameters that shape a body, and the shapes they apply to.
BODY_ONLY = {"block_spheres": ("cube",), "block_clump": ("clump",), "block_orientation": ("cube", "clump"),
             "block_rot_x": ("cube", "clump"), "block_rot_y": ("cube", "clump"), "block_rot_z": ("cube", "clump")}


def shape_errors(v, assignments):
    """(errors, warnings) of the block's shape: what a shape needs, what does
    nothing with it, and a body that cannot be built (its clump file read
    here, before anything runs)."""
    errors, warnings = [], []
    shape = v.get("block_shape", "sphere")
    for n, shapes in BODY_ONLY.items():
        if n in assignments and shape not in shapes:
            warnings.append(f"argument '{n}={assignments[n][1]}': {n} shapes a block_shape={' or '.join(shapes)}; "
                            f"with block_shape={shape} it does nothing")
    if v.get("block_spin", 0) != 0 and shape == "sphere":
        errors.append(f"argument 'block_spin={assignments['block_spin'][1]}': block_spin needs a rigid body, "
                      "block_shape=cube or clump (a one-sphere clump file gives a spinning sphere)")
    if shape == "sphere":
        return errors, warnings
    if shape == "clump" and v.get("block_clump", "none") == "none":
        errors.append("block_shape=clump needs block_clump=FILE (rows 'x y z r' of the clump's spheres)")
        return errors, warnings
    if assignments.get("slip_work", (0,))[0] == 1:
        errors.append(f"argument 'slip_work=1': with block_shape={shape} the block is a rigid body (fix rigid), "
                      "which fix slip/work does not take; leave slip_work out (0: friction is the energy "
                      "budget's residual)")
    from .block_shapes import block_body          # numpy: only for a body
    from .errors import InputFileError
    try:
        body = block_body(**body_arguments(v))
    except (ValueError, InputFileError) as e:
        errors.append(f"block_shape={shape}: {e}")
        return errors, warnings
    if body.reach > 0.25 * v["L"]:
        errors.append(f"block_shape={shape}: the body reaches {body.reach:.3g} m from its centre of mass; it must "
                      f"stay within L/4 = {0.25 * v['L']:g} m (the block's width at most half the bed's side), "
                      "so that the side walls do not hold the cushion under it")
    return errors, warnings


def body_arguments(v):
    """The keyword arguments of block_shapes.block_body for the values V."""
    return {"shape": v["block_shape"], "block_mass": v["block_mass"], "block_radius": v["block_radius"],
            "block_spheres": int(v["block_spheres"]),
            "block_clump": None if v.get("block_clump", "none") == "none" else v["block_clump"],
            "block_orientation": v["block_orientation"],
            "angles": (v["block_rot_x"], v["block_rot_y"], v["block_rot_z"])}


# Bytes of the outputs, as measured on the reference case (5870 spheres,
# docs/paraview.md): a VTK snapshot (particles and contacts) 3.7 MB as the
# drop writes it, and its XML copies of the post-processing 3.15 MB more; a
# row of the time series about 330 bytes. The estimate of the spheres is a
# bed of solid fraction 0.55 of spheres of the mean radius.
VTK_BYTES_PER_SPHERE = (3.7e6 + 3.15e6) / 5870
ROW_BYTES = 330
LARGE_OUTPUT_BYTES = 2e9       # --check and the run warn above this


def estimated_spheres(values):
    r = 0.5 * (values["r_min"] + values["r_max"])
    return values["L"] ** 2 * values["thickness"] * 0.55 / (4.0 / 3.0 * math.pi * r ** 3)


def output_estimate(values):
    """(vtk snapshots, vtk bytes, time-series bytes) a drop writes at most
    (the whole t_max; a drop that comes to rest writes less)."""
    snaps = 0
    if values["vtk"] == 1:
        snaps = 3 + (int(values["slab_tmax"] / values["vtk_dt"] + 1e-9) if values["vtk_dt"] > 0 else 0)
    vtk = snaps * VTK_BYTES_PER_SPHERE * estimated_spheres(values)
    rows = values["t_max"] / values["out_dt"]
    return snaps, vtk, rows * ROW_BYTES


def human_bytes(n):
    for unit, size in (("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{n:.0f} bytes"


def output_warnings(values):
    """A warning when the outputs of a drop are far above the defaults'
    (tens of MB), naming what makes them so and the remedy."""
    snaps, vtk, series = output_estimate(values)
    out = []
    if vtk > LARGE_OUTPUT_BYTES:
        out.append(f"vtk_dt={values['vtk_dt']:g} writes about {snaps} VTK snapshots up to slab_tmax = "
                   f"{values['slab_tmax']:g} s, about {human_bytes(vtk)} in raw/vtk with their XML copies (about "
                   f"{human_bytes(VTK_BYTES_PER_SPHERE * estimated_spheres(values))} each); raise vtk_dt (1e-3: "
                   f"{3 + int(values['slab_tmax'] / 1e-3 + 1e-9)} snapshots), lower slab_tmax, or vtk_dt=0")
    if series > LARGE_OUTPUT_BYTES:
        out.append(f"out_dt={values['out_dt']:g} over t_max = {values['t_max']:g} s writes up to "
                   f"{values['t_max'] / values['out_dt']:.3g} rows, about {human_bytes(series)} in "
                   "raw/timeseries.txt; raise out_dt or lower t_max")
    if values.get("debug_pairs", 0) > 0:
        per = 3 * estimated_spheres(values) * 120
        out.append(f"debug_pairs={values['debug_pairs']:g} writes every sphere contact (about "
                   f"{human_bytes(per)} a file) every {values['debug_pairs']:g} steps into raw/pairs.*.txt, "
                   "for the whole drop: meant for a short run (small t_max); debug_pairs=0 writes none")
    return out


# The confining stresses the calibrations ran at (inputs/calibration/cushion.txt
# 5 to 20 kPa, the default 100 kPa): outside CAL_P0_TRIED, a warning
CAL_P0_TRIED = (1e3, 1e6)
RSA_LIMIT = 0.38         # random insertion without overlaps fills at most about this much of a region


def far_from_defaults(v, command="drop"):
    """Warnings for values that run but do not do what their name says,
    each naming the parameter and the remedy (the deck would fail or
    mislead later, without naming it)."""
    out = []
    if command == "calibration":
        p0 = v["cal_p0"]
        if not CAL_P0_TRIED[0] <= p0 <= CAL_P0_TRIED[1]:
            out.append(f"cal_p0={p0:g} Pa is far from the confining stresses calibrated so far "
                       f"({CAL_P0_TRIED[0]:g} to {CAL_P0_TRIED[1]:g} Pa; inputs/calibration/cushion.txt: 5e3 to "
                       "2e4): the isotropic compression to cal_p0 may not converge (its servo gives up after "
                       "20000 chunks) or take long")
        return out
    if v["fill_factor"] < 1.0:
        out.append(f"fill_factor={v['fill_factor']:g} pours less solid than a bed of thickness = "
                   f"{v['thickness']:g} m holds (fill_factor is the solid poured over that of a thickness-high "
                   "bed at solid fraction 0.6; a settled packing holds about 0.55): the bed will end below "
                   "thickness; raise fill_factor (default 1.3)")
    if v["fill_fraction"] > RSA_LIMIT:
        out.append(f"fill_fraction={v['fill_fraction']:g}: random insertion without overlaps (fix insert/pack) "
                   f"fills at most about {RSA_LIMIT:g} of a region, so fewer spheres than fill_factor asks are "
                   "poured and the bed may end below thickness; keep fill_fraction at most 0.35 (default 0.3)")
    if v["blowup"] < 1.5:
        out.append(f"blowup={v['blowup']:g}: the drop is stopped as unstable when the kinetic energy exceeds "
                   "blowup x the energy put in, and a sound drop's kinetic energy reaches about 1 x at the "
                   "impact: with blowup below 1.5 it is stopped there; keep the default 3")
    return out


def deck_value(v):
    """A float as text LIGGGHTS reads back exactly (a choice's name as it is)."""
    if isinstance(v, str):
        return v
    if v == int(v) and abs(v) < 1e15:
        return str(int(v))
    return repr(v)


def bed_parameters(values, params=None):
    params = params if params is not None else read_defaults()
    # the frictionless values reach the bed only as alpha_settle and
    # settle_v (case_parameters), which are in the key
    names = [n for n, p in params.items()
             if p["group"] == "bed" and n not in FRICTIONLESS.values()] + ["seed_psd"]
    # without rolling resistance the rolling model is not used: the same bed
    if values.get("mu_roll", 0) == 0:
        names = [n for n in names if n != "rolling_model"]
    # epsd2 has no rolling dashpot: eta_roll does not reach its bed
    if values.get("mu_roll", 0) == 0 or values.get("rolling_model") != "epsd":
        names = [n for n in names if n != "eta_roll"]
    # pair_style gran/lean and gran, fix wall/gran/lean and wall/gran build
    # the same bed bytes (tests/scene/test_pair_gran_lean.py,
    # test_wall_gran_lean.py): one bed for all four
    names = [n for n in names if n not in ("lean_pair", "lean_wall")]
    # no compaction (-1, or the soil's own friction) is the loose bed of old:
    # its key is what it was (and the deck's compaction blocks are left out
    # of it, bed_key)
    if not compaction_on(values):
        names = [n for n in names if n != "compact_mu"]
    # elastic contacts (plastic_ratio 1) are the seed's: their key is what it
    # was (and the deck's plastic block is left out of it, bed_key)
    if values.get("plastic_ratio", 1) == 1:
        names = [n for n in names if n != "plastic_ratio"]
    # -0 is 0 to the decks (deck_value writes both as 0): one bed, one key
    return {n: (0.0 if isinstance(values[n], float) and values[n] == 0 else values[n]) for n in names}


def compaction_on(values):
    """True when the bed is compacted: poured and first settled with
    compact_mu below mu_soil (inputs/bed.lmp; -1 = no compaction)."""
    c = values.get("compact_mu", -1)
    return isinstance(c, (int, float)) and 0 <= c < values.get("mu_soil", 0)


# A block of a bed deck between the lines '#>NAME' and '#<NAME' (NAME a [bed]
# parameter) runs only when NAME is part of the bed key (bed_parameters) and
# does nothing otherwise; it is part of the key text only then. So a step that
# is off by default (compaction) leaves the key of every other bed as it was.
_BLOCK = re.compile(r"^#>(\w+)")


def key_text(text, names):
    """TEXT of a bed deck with the blocks of the parameters not in NAMES
    taken out, whole lines with their markers."""
    out, skip = [], None
    for line in text.splitlines(keepends=True):
        if skip is None:
            m = _BLOCK.match(line)
            if m and m.group(1) not in names:
                skip = m.group(1)
                continue
            out.append(line)
        elif line.startswith(f"#<{skip}"):
            skip = None
    if skip is not None:
        raise ParameterError(f"bed deck: block '#>{skip}' has no closing '#<{skip}' line")
    return "".join(out)


def bed_deck_files(inputs=INPUTS):
    """The deck files that build the bed, relative to INPUTS: bed.lmp and
    every file it includes as ${inputs}/..., recursively, in first-include
    order; defaults.lmp left out (see BED_DECK). An include that is not of
    this form would escape the key, so it is refused."""
    inputs = Path(inputs)
    files, todo = [], [BED_DECK]
    while todo:
        rel = todo.pop(0)
        if rel in files or rel == DEFAULTS_REL:
            continue
        files.append(rel)
        for lineno, line in enumerate((inputs / rel).read_text().splitlines(), 1):
            code = line.split("#", 1)[0]
            if not re.match(r"^\s*include\s", code):
                continue
            m = _INCLUDE.match(code)
            if not m:
                raise ParameterError(f"{inputs / rel}:{lineno}: include of the bed deck not of the form "
                                     "'include ${inputs}/FILE', so the bed cache key cannot follow it")
            todo.append(m.group("rel"))
    return files


def bed_key(values, liggghts_version="", params=None, inputs=INPUTS, plugin=PLUGIN):
    """Key of a settled bed: its parameters, the content of the deck files
    that build it (bed_deck_files), the source of the damping fix and the
    LIGGGHTS version. Not the number of MPI ranks."""
    h = hashlib.sha256()
    bed = bed_parameters(values, params)
    h.update(json.dumps(bed, sort_keys=True).encode())
    for rel in bed_deck_files(inputs):
        h.update(rel.encode())
        h.update(key_text((Path(inputs) / rel).read_bytes().decode(), bed).encode())
    for rel in PLUGIN_SOURCES:
        h.update(rel.encode())
        h.update((Path(plugin) / rel).read_bytes())
    h.update(liggghts_version.encode())
    return h.hexdigest()[:20]


# A sentinel: a value that stands for another parameter's value, as the
# description in defaults.lmp says it ("0 = the bed's kn", "-1 = the bed's
# mu_soil", "0 = dt_fraction"). Wherever a value is shown, compared or
# tabulated (summary.csv, Table 2, the sweep figures), it is the value it
# stands for (effective_values).
_SENTINEL = re.compile(r"(?:^|[;(,]\s*)(-?\d+(?:\.\d+)?) = (?:the bed's )?(\w+)\b")


def sentinels(params=None):
    """{name: (sentinel value, name of the parameter it stands for)}, read from
    the descriptions of defaults.lmp."""
    params = params if params is not None else _defaults_cached()
    out = {}
    for name, p in params.items():
        for m in _SENTINEL.finditer(p["description"]):
            other = m.group(2)
            if other in params and other != name and not choices(params[other]["range"]):
                out[name] = (float(m.group(1)), other)
                break
    return out


_CACHE = {}


def _defaults_cached():
    key = DEFAULTS.stat().st_mtime_ns if DEFAULTS.is_file() else None
    if _CACHE.get("key") != key or "params" not in _CACHE:
        _CACHE.update(key=key, params=read_defaults())
    return _CACHE["params"]


def effective_values(values, table=None):
    """values with each sentinel replaced by the value it stands for (when
    that value is there); everything else as it is."""
    table = table if table is not None else sentinels()
    out = dict(values)
    for name, (off, other) in table.items():
        v = values.get(name)
        if isinstance(v, (int, float)) and not isinstance(v, bool) and v == off and other in values:
            out[name] = values[other]
    return out


# ---------------------------------------------------------------- what a measurement needs
# A value in range of defaults.lmp can still make a measurement meaningless
# (issue 28): a rest speed of the order of the impact speed ends the drop at
# the impact, a rest time of one check takes a bounce's turning point for
# rest. These bounds follow from what the measurement needs, in one place;
# each message names the parameter and the allowed range.
REST_V_FRACTION = 0.05   # rest_v at most this fraction of the impact speed v0
MIN_REST_CHECKS = 4      # rest_time at least this many checks (check_dt)
MIN_IMPACT_CHECKS = 2    # check_dt: at least this many checks while the block crosses the cushion


def measurement_errors(values, command="drop"):
    """What makes the rest measurement of a drop meaningless, in words
    (empty if nothing): rest_v against the impact speed, rest_time against
    the interval of the checks."""
    if command != "drop":
        return []
    v, errors = values, []
    v0 = math.sqrt(2.0 * v["g"] * v["h"])
    # the checks (rest, stability, the peak's snapshots) run every check_dt:
    # at least MIN_IMPACT_CHECKS of them while the block crosses the cushion
    # (about thickness / v0), and one within t_max
    check_limit = min(v["thickness"] / (MIN_IMPACT_CHECKS * v0) if v0 > 0 else math.inf, v["t_max"])
    check_bad = v["check_dt"] > check_limit * (1 + 1e-9)
    if check_bad:
        errors.append(f"check_dt ({v['check_dt']:g} s) must be in [1e-6, {check_limit:.3g}] s: at most "
                      f"thickness / ({MIN_IMPACT_CHECKS} v0) = {v['thickness'] / (MIN_IMPACT_CHECKS * v0):.3g} s "
                      f"and t_max = {v['t_max']:g} s; the rest, stability and peak checks run every check_dt, "
                      f"and the block crosses the {v['thickness']:g} m cushion at v0 = {v0:.3g} m/s in about "
                      "thickness / v0: a longer check_dt takes the peak's snapshots late and checks the "
                      "stability too seldom (default 5e-4 s)")
    if v0 > 0 and v["rest_v"] > REST_V_FRACTION * v0:
        errors.append(f"rest_v ({v['rest_v']:g} m/s) must be in (0, {REST_V_FRACTION * v0:.3g}] m/s, at most "
                      f"{REST_V_FRACTION:g} v0 (the impact speed v0 = sqrt(2 g h) = {v0:.3g} m/s): a block "
                      "slower than rest_v is taken for at rest, so a larger rest_v ends the drop during the "
                      "impact")
    if v["rest_time"] < MIN_REST_CHECKS * v["check_dt"] and not check_bad:
        errors.append(f"rest_time ({v['rest_time']:g} s) must be in [{MIN_REST_CHECKS * v['check_dt']:g}, 100] s, "
                      f"at least {MIN_REST_CHECKS} x check_dt ({v['check_dt']:g} s): rest is checked every "
                      f"check_dt, and fewer checks take the turning point of a bounce for rest")
    return errors
