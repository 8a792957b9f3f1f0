"""rockshed-post labiouse: the comparison with the design formula on
hand-made drops whose answer is known (docs/validation.md)."""

import csv
import json
import math

import numpy as np
import pytest

from rockshed import labiouse as L
from rockshed import params as P
from rockshed.cli import main
from rockshed.design import labiouse_peak_force_N

SEEDS = (32452843, 49979687, 67867967)
MASSES = {100: 0.2105, 500: 0.36, 1000: 0.4536}
HEIGHTS = (1, 2.5, 5, 10)


def _drop(seed, m, h, force, thickness=0.5, slab=None):
    return {"case": f"m{m}_h{h}_s{seed}", "bed": (("seed", seed), ("thickness", thickness)), "seed": seed,
            "thickness_m": thickness, "mass_kg": m, "radius_m": MASSES[m], "h_m": h, "g": 9.81,
            "impact_force_N": force, "peak_block_force_N": force,
            "peak_slab_force_N": slab if slab is not None else 0.8 * force + 1e4, "static_slab_force_N": 1e4}


def _matrix(make_force):
    return [_drop(s, m, h, make_force(s, m, h)) for s in SEEDS for m in MASSES for h in HEIGHTS]


def test_exponents_of_a_pure_power_law_are_recovered_exactly():
    # F = c_seed R^0.2 (m g)^0.45 H^0.7: the fit divides R^0.2 out and has one
    # intercept per packing, so the exponents come back to round-off with a
    # zero interval
    level = {SEEDS[0]: 1.0, SEEDS[1]: 1.2, SEEDS[2]: 0.9}
    fit = L.fit_exponents(_matrix(lambda s, m, h: 50 * level[s] * MASSES[m] ** 0.2 * (m * 9.81) ** 0.45 * h ** 0.7))
    assert fit["a"] == pytest.approx(0.45, abs=1e-10) and fit["b"] == pytest.approx(0.7, abs=1e-10)
    assert fit["a_ci"] < 1e-8 and fit["b_ci"] < 1e-8
    assert fit["n"] == 36 and fit["dof"] == 36 - 2 - 3 and fit["packings"] == 3


def test_mass_exponent_is_the_formulas_not_the_density_scaled_one():
    # the formula itself, at one density: a fit on mass alone would give
    # 0.6 + 0.2/3; with R^0.2 divided out it gives the formula's 0.6
    fit = L.fit_exponents(_matrix(lambda s, m, h: labiouse_peak_force_N(4e6, MASSES[m], m, h)))
    assert fit["a"] == pytest.approx(0.6, abs=1e-9) and fit["b"] == pytest.approx(0.6, abs=1e-9)


def test_interval_covers_the_true_exponent_with_noise():
    rng = np.random.default_rng(7)
    hits = 0
    for _ in range(100):
        fit = L.fit_exponents(_matrix(lambda s, m, h: labiouse_peak_force_N(4e6, MASSES[m], m, h)
                                      * math.exp(rng.normal(0, 0.05))))
        hits += abs(fit["b"] - 0.6) <= fit["b_ci"]
    # a 95 % interval: 95 of 100 expected (binomial SD 2.2); 88 is three SD below
    assert 88 <= hits <= 100


def test_too_few_cases_cannot_fit():
    assert L.fit_exponents([_drop(SEEDS[0], 500, 10, 1e5), _drop(SEEDS[0], 100, 1, 1e4)]) is None


def _plate(seed, thickness, me1, diameter=0.3, bed_p=0):
    return {"bed": (("seed", seed), ("thickness", thickness)), "seed": seed, "thickness_m": thickness,
            "plate_diameter_m": diameter, "plate_bed_p": bed_p, "ME1_Pa": me1, "ME2_Pa": 3 * me1, "path": None}


def test_each_drop_takes_the_modulus_of_its_own_bed():
    me = {SEEDS[0]: 2e6, SEEDS[1]: 8e6}
    drops = [_drop(s, 500, 10, 1.25 * labiouse_peak_force_N(me[s], 0.36, 500, 10)) for s in me]
    drops.append(_drop(SEEDS[2], 500, 10, 1e5))  # its bed has no plate test
    plates = [_plate(s, 0.5, me[s]) for s in me] + [_plate(SEEDS[0], 0.5, 1e9, diameter=0.6),
                                                    _plate(SEEDS[0], 0.5, 3e9, bed_p=4e4)]
    rows, unmatched = L.compare(drops, plates)
    assert [r["ratio"] for r in rows[:2]] == pytest.approx([1.25, 1.25], rel=1e-12)
    assert [r["ME_Pa"] for r in rows[:2]] == [2e6, 8e6]  # the 600 mm plate is not the 300 mm one
    # the drop without a plate test keeps its own measures, not a formula value
    assert unmatched == [f"m500_h10_s{SEEDS[2]}"]
    assert math.isnan(rows[2]["ratio"]) and rows[2]["slab_over_block"] == pytest.approx(0.8)
    rows2, _ = L.compare(drops, plates, modulus="ME2")
    assert rows2[0]["ratio"] == pytest.approx(1.25 / 3 ** 0.4, rel=1e-12)
    # the pressed-in test is another procedure: chosen by its stress, alone
    rows3, unmatched3 = L.compare(drops, plates, plate_bed_p=4e4)
    assert rows3[0]["ME_Pa"] == 3e9 and len(unmatched3) == 2


def _bed_values(seed, thickness):
    values = {n: p["default"] for n, p in P.read_defaults().items()}
    values.update(seed=seed, thickness=thickness)
    return values


def test_command_from_a_summary_csv_and_plate_folders(tmp_path):
    """End to end: summary.csv of a sweep and plate-test folders as the
    drivers write them, one case of another cushion with no plate test."""
    sweep, plates = tmp_path / "sweep", tmp_path / "plates"
    sweep.mkdir(), plates.mkdir()
    me = {s: 3e6 + 1e6 * k for k, s in enumerate(SEEDS)}
    rows = []
    for s in SEEDS:
        for m in MASSES:
            for h in HEIGHTS:
                f = 1.5 * labiouse_peak_force_N(me[s], MASSES[m], m, h)
                rows.append((f"m{m}_h{h}_{s}", s, 0.5, m, h, f))
    rows.append(("thick", SEEDS[0], 1.0, 500, 10, 2e5))
    rows.append(("failed", SEEDS[0], 0.5, 500, 10, None))
    names = sorted(_bed_values(1, 1))
    with open(sweep / "summary.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["case", "status"] + [f"param.{n}" for n in names]
                   + ["block_mass_kg", "block_radius_m", "drop_height_m", "peak_block_acceleration_m_s2",
                      "peak_block_force_N", "peak_slab_force_N", "static_slab_force_N", "gravity_m_s2"])
        for name, s, th, m, h, f in rows:
            v = _bed_values(s, th)
            v.update(block_mass=m, block_radius=MASSES[m], h=h)
            w.writerow([name, "done" if f else "failed"] + [v[n] for n in names]
                       + [m, MASSES[m], h, (f or 0) / m, f or "", (f or 0) * 0.7 + 5e4, 5e4, 9.81])
    for s in SEEDS:
        d = plates / f"plate_{s}"
        d.mkdir()
        (d / "summary.json").write_text(json.dumps({
            "plate_modulus_ME1_Pa": me[s], "plate_modulus_ME2_Pa": 2 * me[s],
            "parameters": {"bed": _bed_values(s, 0.5), "plate": {"plate_diameter": 0.3, "plate_bed_p": 0.0}}}))
    assert main(["labiouse", str(sweep), "--platetest", str(plates)]) == 0
    md = (sweep / "validation" / "labiouse.md").read_text()
    assert "model / formula = 1.50 ± 0.00" in md
    assert "| on the height H | 0.600 ± 0.000 | 0.6 |" in md
    assert "No plate test of their bed (no formula value; their own measures are in): thick." in md
    # the thick cushion's row is in the thickness table, with no formula value
    assert "| 1 | 1 | - | 200 ± nan | - | - |" not in md and "| 1 | 1 | - | 200 | - | - | 190 | 0.70 |" in md
    assert (sweep / "validation" / "labiouse.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    table = list(csv.DictReader(open(sweep / "validation" / "labiouse.csv")))
    assert len(table) == len(SEEDS) * len(MASSES) * len(HEIGHTS) + 1
    ratios = [float(r["ratio"]) for r in table]
    assert {x for x in ratios if math.isfinite(x)} == {1.5} and sum(map(math.isnan, ratios)) == 1


def test_command_refuses_a_folder_without_plate_tests(tmp_path, capsys):
    (tmp_path / "empty").mkdir()
    (tmp_path / "empty" / "a_drop").mkdir()
    (tmp_path / "empty" / "a_drop" / "summary.json").write_text('{"peak_slab_force_N": 1}')
    with pytest.raises(L.InputFileError, match="no plate test found"):
        L.read_plate_tests(tmp_path / "empty")
    (tmp_path / "sweep").mkdir()
    (tmp_path / "sweep" / "summary.csv").write_text("case,status\nx,failed\n")
    assert main(["labiouse", str(tmp_path / "sweep"), "--platetest", str(tmp_path / "empty")]) == 2
    assert "no finished case" in capsys.readouterr().err
    assert main(["labiouse", str(tmp_path / "nowhere"), "--platetest", str(tmp_path / "empty")]) == 2
    err = capsys.readouterr().err
    assert "summary.csv" in err and "file not found" in err


def test_matrix_radii_are_the_seeds_block_density():
    """inputs/sweeps/labiouse.txt: every block at the density of the seed's
    500 kg sphere of 0.36 m, to the table's 4 digits."""
    from rockshed.paths import REPO_ROOT
    from rockshed.sweeptable import read_table
    rho0 = 500 / (4 / 3 * math.pi * 0.36 ** 3)
    cases = read_table(REPO_ROOT / "inputs" / "sweeps" / "labiouse.txt")
    assert len(cases) == 85
    for c in cases:
        v = dict(c.values)
        rho = float(v["block_mass"]) / (4 / 3 * math.pi * float(v["block_radius"]) ** 3)
        assert rho == pytest.approx(rho0, rel=1e-3), c.name


def test_a_plate_test_is_stored_with_the_provenance_of_its_summary(tmp_path):
    """rockshed-post reference on a plate test's folder (no metadata.json:
    its summary.json carries command, commit and versions)."""
    run = tmp_path / "plate"
    run.mkdir()
    (run / "DONE").write_text("")
    (run / "summary.json").write_text(json.dumps({
        "plate_modulus_ME1_Pa": 8e6, "command": f"scripts/run_platetest.sh {run} seed=32452843",
        "git_commit": "abc", "liggghts_version": "LIGGGHTS-PUBLIC 3.8.0", "np": 1,
        "parameters": {"bed": _bed_values(32452843, 0.5), "plate": {"plate_diameter": 0.3}}}))
    assert main(["reference", str(run), "x", "--dest", str(tmp_path / "stored")]) == 0
    prov = json.loads((tmp_path / "stored" / "provenance.json").read_text())
    assert prov["run_command"] == "scripts/run_platetest.sh RUNDIR seed=32452843"
    assert prov["run_git_commit"] == "abc" and prov["postprocessing_command"] is None
    # and the stored copy is a plate test labiouse reads
    (t,) = L.read_plate_tests(tmp_path / "stored")
    assert t["ME1_Pa"] == 8e6 and t["seed"] == 32452843
