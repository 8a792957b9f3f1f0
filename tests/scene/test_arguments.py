"""run_case.sh refuses bad arguments before anything runs, naming the
argument and what is allowed; the one defaults file drives the checks."""

import subprocess

import pytest

from conftest import REPO, RUN_CASE, run_case

from rockshed import params as P


@pytest.mark.parametrize("arg, words", [
    ("foo=1", ["'foo=1'", "unknown name 'foo'", "allowed names"]),
    ("h=ten", ["'h=ten'", "'ten' is not a number"]),
    ("h=nan", ["'h=nan'", "not a number"]),
    ("seed=12345", ["'seed=12345'", "prime"]),
    ("alpha_soil=1.5", ["'alpha_soil=1.5'", "[0, 1]"]),
    ("np=0", ["'np=0'", "whole number"]),
    ("kn=-1", ["'kn=-1'", ">= 1e3"]),
    # bounded in defaults.lmp, so that LIGGGHTS never fails on them without
    # naming them (issue 15)
    ("h=1e300", ["'h=1e300'", "h must be a number >= 0 and <= 100"]),
    ("slab_dt=1e-6", ["'slab_dt=1e-6'", ">= 1e-4"]),
    ("dt=1e-300", ["'dt=1e-300'", "0 or a number in [1e-8, 1e-3]"]),
    ("block_mass=1e-300", ["block density", "kg/m^3"]),
    ("seed=4294967311", ["'seed=4294967311'", "from 10067 to 2147483629"]),
    ("seed=2147483647", ["'seed=2147483647'", "next prime"]),
    ("seed=18446744073709551629", ["from 10067 to 2147483629"]),
    ("np=100000", ["'np=100000'", "cores"]),
    ("block_radius=5", ["block_radius (5 m) must be at most L/4"]),
    ("sensor_x0=5", ["every sensor lies off the slab"]),
    ("cal_size=1", ["'cal_size=1'", "run_calibration.sh", "does nothing here"]),
    ("plate_diameter=0.6", ["'plate_diameter=0.6'", "run_platetest.sh", "does nothing here"]),
    ("out_dt=0.05", ["out_dt (0.05 s) must be at most", "resolve the impact"]),
    ("seed_psd=10007", ["'seed_psd=10007'", "set by run_case.sh"]),
    ("h", ["'h' is not NAME=VALUE"]),
    ("vtk=2", ["'vtk=2'", "0 (off) or 1 (on)"]),
    ("preset=quick", ["'preset=quick'", "unknown preset 'quick'", "reference", "fast"]),
    # issue 28: values that make a measurement meaningless are bounded by what
    # it needs (cases 3, 4, 21) and the seeds clash with no fixed seed (22)
    ("rest_v=1e300", ["'rest_v=1e300'", "rest_v must be a number > 0 and <= 0.05"]),
    ("rest_time=1e-300", ["'rest_time=1e-300'", "rest_time must be a number >= 1e-4 and <= 100"]),
    ("rest_time=1e-3", ["rest_time (0.001 s) must be in [0.002, 100] s", "check_dt"]),
    ("settle_v=1e300", ["'settle_v=1e300'", "settle_v must be a number > 0 and <= 0.5"]),
    ("settle_f=1e300", ["'settle_f=1e300'", "settle_f must be a number > 0 and <= 0.5"]),
    ("seed=10007", ["'seed=10007'", "from 10067 to 2147483629", "size-class templates"]),
    ("seed=10061", ["'seed=10061'", "from 10067"]),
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
    # a folder named like a sweep's default case name is a folder (a path)
    out = tmp_path / "h=1"
    p = run_case(out, ["h=x"], tmp_path / "beds", check=False)
    assert p.returncode == 2 and "'h=x'" in p.stderr and "output folder" not in p.stderr, p.stderr


def test_sampling_that_cannot_resolve_the_impact_is_refused(tmp_path, monkeypatch):
    """out_dt = t_max = 0.02 s ran 0.04 s, kept 3 rows and gave a peak block
    force of 131 kN against 556 kN (issue 15): refused now."""
    p = run_case(tmp_path / "c", ["t_max=0.02", "out_dt=0.02"], tmp_path / "beds", check=False)
    assert p.returncode == 2
    assert "at least 10 rows within t_max" in p.stderr and "resolve the impact" in p.stderr, p.stderr
    # a 16-digit prime is refused by its range, before any trial division
    # (seconds on it): no number beyond SEED_MAX is ever tried for a prime
    p = run_case(tmp_path / "c", ["seed=1000000000000037"], tmp_path / "beds", check=False, timeout=120)
    assert p.returncode == 2 and "from 10067 to 2147483629" in p.stderr, p.stderr
    tried = []
    is_prime = P.is_prime
    monkeypatch.setattr(P, "is_prime", lambda n: tried.append(n) or is_prime(n))
    with pytest.raises(P.ParameterError, match="seed=1000000000000037"):
        P.parse_assignments(["seed=1000000000000037"])
    assert [n for n in tried if n > P.SEED_MAX] == [], tried
    P.parse_assignments(["seed=2147483629"])          # the check itself still runs on a seed in range
    assert tried == [2147483629], tried


def test_ranges_in_words():
    assert P._check_range("x", 2147483629, "prime") is None and P.next_prime(2147483629) == 2**31 - 1
    assert P._check_range("x", 1e-300, "0|1e-8..1e-3") == "0 or a number in [1e-8, 1e-3]"
    assert P._check_range("x", 0, "0|1e-8..1e-3") is None
    assert P._check_range("x", 2, "0..1") == "a number in [0, 1]"
    assert P._check_range("x", 0.5, "int >=0") == "a whole number >= 0"
    # the ranks: the allocation, a launcher of one's own, or the cores here
    assert P.max_ranks({"SLURM_NTASKS": "64"})[0] == 64
    assert P.max_ranks({"ROCKSHED_MPIRUN": "mpirun --hostfile h"})[0] is None
    assert P.max_ranks({})[0] >= 2
    # the sensors: all off the slab refused, some off the slab warned
    a = P.parse_assignments(["L=2.0"])
    errors, warnings = P.check_together(P.case_parameters(a), a)
    assert not errors and "P7 (x = 1.4 m)" in warnings[0]


@pytest.mark.parametrize("outdir, words", [
    ("", ["empty word"]),
    ("-x", ["unknown option '-x'"]),
    ("with space", ["holds a blank"]),
    ("afile", ["exists and is not a folder"]),
    ("afile/sub", ["cannot create the output folder"]),
])
def test_bad_output_folders(tmp_path, outdir, words):
    (tmp_path / "afile").write_text("x")
    p = subprocess.run([str(RUN_CASE), outdir, "h=4"], capture_output=True, text=True, cwd=tmp_path,
                       env=dict(__import__("os").environ, ROCKSHED_BED_CACHE=str(tmp_path / "beds")))
    assert p.returncode == 2, p.stderr
    for w in words:
        assert w in p.stderr, p.stderr
    assert "Traceback" not in p.stderr and not (tmp_path / "beds").exists()


def test_a_folder_that_is_not_a_case_is_kept(tmp_path):
    """run_case.sh deleted figures/, raw/ and summary.json of any folder
    (issue 15): a folder with files it did not write is refused, untouched."""
    d = tmp_path / "D"
    (d / "figures").mkdir(parents=True)
    (d / "figures" / "a.png").write_text("x")
    p = run_case(d, ["h=4", "t_max=0.02"], tmp_path / "beds", check=False)
    assert p.returncode == 2 and "holds figures but no trace of a case" in p.stderr, p.stderr
    assert (d / "figures" / "a.png").read_text() == "x"
    (d / "summary.json").write_text("{}")
    (d / "notes.txt").write_text("mine")
    p = run_case(d, ["h=4", "t_max=0.02"], tmp_path / "beds", check=False)
    assert p.returncode == 2 and "notes.txt" in p.stderr
    assert sorted(x.name for x in d.iterdir()) == ["figures", "notes.txt", "summary.json"]


SCRIPTS = ["run_case.sh", "sweep.sh", "sweep_case.sh", "run_study.sh", "run_calibration.sh", "run_platetest.sh",
           "setup.sh"]


@pytest.mark.parametrize("script", SCRIPTS)
@pytest.mark.parametrize("word", ["--help", "-h", "help"])
def test_help_exits_0_without_side_effects(tmp_path, script, word):
    """run_study.sh --help took --help for its folder and started the study."""
    p = subprocess.run(["bash", str(REPO / "scripts" / script), word], capture_output=True, text=True,
                       cwd=tmp_path, timeout=30)
    assert p.returncode == 0, p.stderr
    assert p.stdout.startswith("usage:") and "Example" in p.stdout and "time" in p.stdout.lower()
    assert list(tmp_path.iterdir()) == [], "--help must not write anything"


def test_no_option_like_word_is_a_folder(tmp_path):
    for cmd in (["run_study.sh", "--fast"], ["run_calibration.sh", "-o"], ["sweep.sh", "-x", "t"]):
        p = subprocess.run(["bash", str(REPO / "scripts" / cmd[0]), *cmd[1:]], capture_output=True,
                           text=True, cwd=tmp_path, timeout=30)
        assert p.returncode == 2 and "unknown option" in p.stderr, (cmd, p.stderr)
    assert list(tmp_path.iterdir()) == []


def test_check_says_what_will_run(tmp_path):
    env = dict(__import__("os").environ, ROCKSHED_BED_CACHE=str(tmp_path / "beds"))
    p = subprocess.run([str(RUN_CASE), "--check", "h=4", "np=2"], capture_output=True, text=True, env=env)
    assert p.returncode == 0, p.stderr
    assert "changed     h=4" in p.stdout and "ranks       2 MPI ranks" in p.stdout
    assert "bed         not cached: built first" in p.stdout
    assert not (tmp_path / "beds").exists()


def test_defaults_file_is_the_one_list():
    """Every parameter has a default, a group and a description; the decks
    read no parameter the defaults file does not define."""
    params = P.read_defaults()
    for name in ("h", "np", "seed", "dt", "kn", "ks", "mu_soil", "mu_block", "alpha_soil", "alpha_block"):
        assert name in params or name in P.RUN_CONTROL, name
    for name, p in params.items():
        assert p["group"] in ("bed", "drop", "out", "calib", "plate", "internal"), name
        assert p["description"], name
    # Table 1 of the seed paper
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
    with pytest.raises(P.ParameterError, match="L must be a number >= 0.2"):
        P.parse_assignments(["preset=fast"], presets=P.read_presets(f))


def test_soils_expand_and_presets_and_arguments_win():
    """soil=NAME (inputs/soils.txt): the soil's [bed] settings, under a
    preset and the arguments; recorded by name; the same bed key as the
    settings given one by one."""
    soils = P.read_soils()
    assert list(soils)[:2] == ["seed", "gravel"] and soils["seed"] == []
    gravel = P.parse_assignments(["soil=gravel"])
    assert gravel["soil"] == (None, "gravel") and P.parse_assignments([])["soil"] == (None, "seed")
    for a in soils["gravel"]:
        name, value = a.split("=")
        assert gravel[name][1] == value, a
    by_hand = P.parse_assignments(soils["gravel"])
    assert (P.bed_key(P.case_parameters(gravel), "v") == P.bed_key(P.case_parameters(by_hand), "v")
            != P.bed_key(P.case_parameters(P.parse_assignments([])), "v"))
    for args in (["soil=gravel", "mu_roll=0.2"], ["mu_roll=0.2", "soil=gravel"]):
        assert P.parse_assignments(args)["mu_roll"][0] == 0.2
    own = {"gravel": ["mu_roll=0.5"]}
    assert P.parse_assignments(["soil=gravel", "preset=p"], presets={"p": ["mu_roll=0.1"]},
                               soils=own)["mu_roll"][0] == 0.1
    # a target density leaves the bed's compaction to the calibration's search
    assert "compact_mu" in gravel
    assert "compact_mu" not in P.parse_assignments(["soil=gravel", "cal_phi_target=0.59"])
    assert "compact_mu" in P.parse_assignments(["soil=gravel", "cal_phi_target=0"])
    with pytest.raises(P.ParameterError, match="soil given twice"):
        P.parse_assignments(["soil=gravel", "soil=seed"])
    with pytest.raises(P.ParameterError, match=r"argument 'soil=sand': unknown soil 'sand'; soils "
                                               r"\(inputs/soils.txt\): seed gravel"):
        P.parse_assignments(["soil=sand"])
    for name in soils:
        P.case_parameters(P.parse_assignments([f"soil={name}"]))


def test_bad_soil_file_is_refused(tmp_path):
    f = tmp_path / "soils.txt"
    for text, message in (("a mu_roll=0.1\na mu_roll=0.2\n", "defined twice"),
                          ("a soil=seed\n", "not a deck parameter assignment"),
                          ("a h=4\n", "'h=4' is not a soil property"),
                          ("a L=2\n", "'L=2' is not a soil property")):
        f.write_text(text)
        with pytest.raises(P.ParameterError, match=message):
            P.read_soils(f)
    f.write_text("a mu_roll=2\n")
    with pytest.raises(P.ParameterError, match=r"mu_roll must be .*\n\(soil 'a' of inputs/soils.txt was "
                                               r"expanded to: mu_roll=2\)"):
        P.parse_assignments(["soil=a"], soils=P.read_soils(f))


def test_the_soil_reaches_every_command(tmp_path):
    """run_case.sh --check names the soil; the calibration and the plate
    test take it (their --check-free refusals would name it)."""
    p = subprocess.run([str(RUN_CASE), "--check", "soil=gravel"], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert "soil        gravel (inputs/soils.txt)" in p.stdout and "mu_roll=0.5" in p.stdout, p.stdout
    # the same bed as its settings given one by one
    by_hand = subprocess.run([str(RUN_CASE), "--check"] + P.read_soils()["gravel"], capture_output=True, text=True)
    bed = [l for l in p.stdout.splitlines() if l.strip().startswith("bed ")]
    assert bed and bed == [l for l in by_hand.stdout.splitlines() if l.strip().startswith("bed ")], by_hand.stdout
    p = subprocess.run([str(RUN_CASE), "--check", "soil=sand"], capture_output=True, text=True)
    assert p.returncode == 2 and "unknown soil 'sand'" in p.stderr, p.stderr
    for script in ("run_calibration.sh", "run_platetest.sh"):
        p = subprocess.run([str(RUN_CASE.parent / script), str(tmp_path / script), "soil=sand"],
                           capture_output=True, text=True)
        assert p.returncode == 2 and "unknown soil 'sand'" in p.stderr, (script, p.stderr)
        assert not (tmp_path / script).exists()


def test_rest_speed_is_small_against_the_impact_speed():
    # issue 28, case 3: a rest speed of the order of v0 ends the drop at the impact
    p = subprocess.run([str(RUN_CASE), "--check", "h=0.01", "rest_v=0.05"], capture_output=True, text=True)
    assert p.returncode == 2, p.stdout
    assert "rest_v (0.05 m/s) must be in (0, 0.0221] m/s" in p.stderr and "impact speed" in p.stderr, p.stderr
    assert "Traceback" not in p.stderr
    ok = subprocess.run([str(RUN_CASE), "--check", "h=0.01", "rest_v=0.02"], capture_output=True, text=True)
    assert ok.returncode == 0, ok.stderr


def test_no_seed_clashes_with_a_fixed_seed_of_the_decks():
    # issue 28, case 22: seed=10007 or 10061 (then the documented minimum)
    # passed --check and the bed build failed on the templates' seeds
    fixed = P.template_seeds()
    assert {10007, 10009, 10037, 10039, 10061} <= fixed
    assert P.SEED_MIN > max(fixed) and P.is_prime(P.SEED_MIN)
    for seed in (P.SEED_MIN, P.next_prime(P.SEED_MIN)):
        assert seed not in fixed and P.next_prime(seed) not in fixed
    ok = subprocess.run([str(RUN_CASE), "--check", f"seed={P.SEED_MIN}"], capture_output=True, text=True)
    assert ok.returncode == 0, ok.stderr
