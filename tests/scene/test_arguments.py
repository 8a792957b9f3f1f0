"""run_case.sh refuses bad arguments before anything runs, naming the
argument and what is allowed; the one defaults file drives the checks."""

import subprocess

import pytest

from conftest import REPO, RUN_CASE, run_case

import params as P


@pytest.mark.parametrize("arg, words", [
    ("foo=1", ["'foo=1'", "unknown name 'foo'", "allowed names"]),
    ("h=ten", ["'h=ten'", "'ten' is not a number"]),
    ("h=nan", ["'h=nan'", "not a number"]),
    ("seed=12345", ["'seed=12345'", "prime"]),
    ("alpha_soil=1.5", ["'alpha_soil=1.5'", "[0, 1]"]),
    ("np=0", ["'np=0'", "whole number"]),
    ("kn=-1", ["'kn=-1'", "> 0"]),
    ("seed_psd=10007", ["'seed_psd=10007'", "set by run_case.sh"]),
    ("h", ["'h' is not NAME=VALUE"]),
    ("vtk=2", ["'vtk=2'", "0 (off) or 1 (on)"]),
    ("preset=quick", ["'preset=quick'", "unknown preset 'quick'", "reference", "fast"]),
])
def test_refused_before_anything_runs(tmp_path, arg, words):
    out = tmp_path / "case"
    p = run_case(out, ["h=4", arg], tmp_path / "beds", check=False)
    assert p.returncode == 2, p.stderr
    for w in words:
        assert w in p.stderr, f"{w!r} not in: {p.stderr}"
    assert not out.exists(), "a refused case must not create its folder"
    assert not (tmp_path / "beds").exists(), "a refused case must not touch the bed cache"


def test_check_mode():
    ok = subprocess.run([str(RUN_CASE), "--check", "h=4", "np=2", "mu_soil=0.5"], capture_output=True, text=True)
    assert ok.returncode == 0, ok.stderr
    bad = subprocess.run([str(RUN_CASE), "--check", "h=x"], capture_output=True, text=True)
    assert bad.returncode == 2 and "'h=x'" in bad.stderr


def test_first_argument_is_the_folder(tmp_path):
    p = subprocess.run([str(RUN_CASE), "h=4"], capture_output=True, text=True, cwd=tmp_path)
    assert p.returncode == 2 and "output folder" in p.stderr


def test_defaults_file_is_the_one_list():
    """Every parameter has a default, a group and a description; the decks
    read no parameter the defaults file does not define."""
    params = P.read_defaults()
    for name in ("h", "np", "seed", "dt", "kn", "ks", "mu_soil", "mu_block", "alpha_soil", "alpha_block"):
        assert name in params or name in P.RUN_CONTROL, name
    for name, p in params.items():
        assert p["group"] in ("bed", "drop", "out", "calib", "internal"), name
        assert p["description"], name
    # Table 1 defaults (FACTS.md section 5)
    d = {n: p["default"] for n, p in params.items()}
    assert (d["kn"], d["ks"], d["mu_soil"], d["mu_block"], d["alpha_soil"], d["alpha_block"]) == \
        (1e7, 5e6, 0.7, 0.5, 0.3, 0.05)
    assert (d["r_min"], d["r_max"], d["L"], d["thickness"], d["block_radius"], d["block_mass"]) == \
        (0.04, 0.06, 3.4, 0.5, 0.36, 500)
    # no deck re-defines a parameter with its own default
    for deck in (REPO / "inputs").rglob("*.lmp"):
        if deck.name == "defaults.lmp":
            continue
        for line in deck.read_text().splitlines():
            tok = line.split()
            if len(tok) >= 3 and tok[0] == "variable" and tok[2] == "index":
                assert tok[1] not in params, f"{deck}: redefines parameter {tok[1]}"


def test_presets_expand_and_arguments_win():
    presets = P.read_presets()
    assert list(presets)[:1] == ["reference"] and {"fast", "small", "converged"} <= set(presets)
    assert presets["reference"] == []  # the reference preset is the defaults
    fast = P.parse_assignments(["preset=fast"])
    assert fast["preset"] == (None, "fast")
    for a in presets["fast"]:
        name, value = a.split("=")
        assert fast[name][0] == float(value), a
    # an explicit argument overrides the preset, wherever it stands
    for args in (["preset=fast", "L=3.4"], ["L=3.4", "preset=fast"]):
        assert P.parse_assignments(args)["L"][0] == 3.4
    assert P.parse_assignments(["h=4"])["preset"] == (None, "reference")
    with pytest.raises(P.ParameterError, match="preset given twice"):
        P.parse_assignments(["preset=fast", "preset=small"])
    # every preset passes the checks of its values
    for name in presets:
        P.case_parameters(P.parse_assignments([f"preset={name}"]))


def test_bad_preset_file_is_refused(tmp_path):
    f = tmp_path / "presets.txt"
    f.write_text("fast L=2.0\nfast L=1.0\n")
    with pytest.raises(P.ParameterError, match="defined twice"):
        P.read_presets(f)
    f.write_text("fast np=2\n")
    with pytest.raises(P.ParameterError, match="not a deck parameter assignment"):
        P.read_presets(f)
    f.write_text("fast L=-1\n")
    with pytest.raises(P.ParameterError, match="L must be a number > 0"):
        P.parse_assignments(["preset=fast"], presets=P.read_presets(f))
