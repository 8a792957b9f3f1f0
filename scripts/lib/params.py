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

REPO = Path(__file__).resolve().parents[2]
INPUTS = REPO / "inputs"
DEFAULTS = INPUTS / "defaults.lmp"
PRESETS = INPUTS / "presets.txt"
PLUGIN = REPO / "plugin"

# Run-control names that run_case.sh accepts besides the deck parameters.
RUN_CONTROL = {
    "np": {"default": 1, "range": "int>=1", "unit": "-",
           "description": "MPI ranks (1 = serial, no mpirun)"},
    "preset": {"default": "reference", "range": "preset", "unit": "-",
               "description": "a named set of settings from inputs/presets.txt; "
                              "NAME=VALUE arguments override it"},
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
        params[name] = {
            "default": float(m.group("value")),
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


def is_prime(n):
    if n < 2 or n != int(n):
        return False
    n = int(n)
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


def _check_range(name, value, spec):
    """None if value satisfies spec, else what is allowed."""
    if not spec:
        return None
    if spec == ">0":
        return None if value > 0 else "a number > 0"
    if spec == ">=0":
        return None if value >= 0 else "a number >= 0"
    if spec == "0..1":
        return None if 0 <= value <= 1 else "a number in [0, 1]"
    if spec == "0|1":
        return None if value in (0, 1) else "0 (off) or 1 (on)"
    if spec == "int>=1":
        return None if value >= 1 and value == int(value) else "a whole number >= 1"
    if spec == "prime":
        return None if value > 10000 and is_prime(value) else "a prime number > 10000 (LIGGGHTS seeds must be primes > 10000)"
    raise ParameterError(f"unknown range '{{{spec}}}' for parameter '{name}' in defaults.lmp")


def read_presets(path=PRESETS):
    """{preset name: [NAME=VALUE, ...]} in file order (format: the head of
    inputs/presets.txt). The assignments are checked when a preset is used."""
    presets = {}
    for lineno, raw in enumerate(Path(path).read_text().splitlines(), 1):
        fields = raw.split("#", 1)[0].split()
        if not fields:
            continue
        name, args = fields[0], fields[1:]
        if not re.match(r"^[A-Za-z][A-Za-z0-9_-]*$", name) or "=" in name:
            raise ParameterError(f"{path}:{lineno}: '{name}' is not a preset name (letters, digits, _ -)")
        if name in presets:
            raise ParameterError(f"{path}:{lineno}: preset '{name}' defined twice")
        bad = [a for a in args if "=" not in a or a.startswith(("preset=", "np="))]
        if bad:
            raise ParameterError(f"{path}:{lineno}: preset '{name}': '{bad[0]}' is not a deck "
                                 "parameter assignment NAME=VALUE")
        presets[name] = args
    return presets


def expand_preset(args, presets=None):
    """(preset name, arguments): a preset=NAME among ARGS replaced by the
    preset's assignments, which the other arguments then override (an
    argument given explicitly always wins, wherever it stands)."""
    chosen = [a for a in args if a.strip().startswith("preset=")]
    rest = [a for a in args if not a.strip().startswith("preset=")]
    if not chosen:
        return "reference", rest
    if len(chosen) > 1:
        raise ParameterError(f"argument '{chosen[1]}': preset given twice ({chosen[0]}, {chosen[1]})")
    name = chosen[0].partition("=")[2].strip()
    presets = presets if presets is not None else read_presets()
    if name not in presets:
        raise ParameterError(f"argument '{chosen[0]}': unknown preset '{name}'; presets "
                             f"(inputs/presets.txt): {' '.join(presets)}")
    given = {a.partition("=")[0].strip() for a in rest}
    return name, [a for a in presets[name] if a.partition("=")[0] not in given] + rest


def parse_assignments(args, params=None, presets=None):
    """NAME=VALUE strings -> {name: (value_float, text)}; raises ParameterError
    naming the argument and what is allowed. Nothing is run before this.
    A preset=NAME is expanded first (expand_preset); its name is returned
    as the entry 'preset': (None, NAME)."""
    params = params if params is not None else read_defaults()
    preset, args = expand_preset(list(args), presets)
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
        raise ParameterError("\n".join(errors))
    out["preset"] = (None, preset)
    return out


def case_parameters(assignments, params=None):
    """Every deck parameter of a case: defaults overridden by the assignments,
    with the derived internal ones (seed_psd) filled in. {name: float}."""
    params = params if params is not None else read_defaults()
    values = {n: p["default"] for n, p in params.items()}
    for n, (v, _) in assignments.items():
        if n in values:
            values[n] = v
    values["seed_psd"] = float(next_prime(values["seed"]))
    for name, p in params.items():
        problem = _check_range(name, values[name], p["range"])
        if problem:
            raise ParameterError(f"default of {name} ({values[name]:g}) must be {problem}")
    if values["r_min"] >= values["r_max"]:
        raise ParameterError(f"r_min ({values['r_min']:g}) must be below r_max ({values['r_max']:g})")
    return values


def deck_value(v):
    """A float as text LIGGGHTS reads back exactly."""
    if v == int(v) and abs(v) < 1e15:
        return str(int(v))
    return repr(v)


def bed_parameters(values, params=None):
    params = params if params is not None else read_defaults()
    names = [n for n, p in params.items() if p["group"] == "bed"] + ["seed_psd"]
    return {n: values[n] for n in names}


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
    h.update(json.dumps(bed_parameters(values, params), sort_keys=True).encode())
    for rel in bed_deck_files(inputs):
        h.update(rel.encode())
        h.update((Path(inputs) / rel).read_bytes())
    for rel in PLUGIN_SOURCES:
        h.update(rel.encode())
        h.update((Path(plugin) / rel).read_bytes())
    h.update(liggghts_version.encode())
    return h.hexdigest()[:20]
