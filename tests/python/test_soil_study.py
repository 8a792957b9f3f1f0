"""The soils' table and the tests of issue 25 (rockshed-post soils) on
synthetic run folders whose responses are set by hand."""

import csv
import json

import pytest

from rockshed.cli import main
from synthetic import Impact, make_run


def _case(root, name, soil, h, seed, rebound, final, end=0.2, at_rest=True, budget=1e-5, extra=None):
    d = root / name
    params = {"seed": seed, **(extra or {})}
    make_run(d, Impact(h=h, params=params), seed=seed)
    meta = json.loads((d / "metadata.json").read_text())
    meta["soil"] = soil
    meta["bed"] = {"stats": {"particles": 6000 + seed % 7, "solid_fraction_mid": 0.59}}
    (d / "metadata.json").write_text(json.dumps(meta))
    assert main(["summarize", str(d)]) == 0
    s = json.loads((d / "summary.json").read_text())
    s.update(rebound_m=rebound, final_penetration_m=final, penetration_end_of_deceleration_m=end,
             came_to_rest=at_rest, energy_balance_error=budget, energy_input_J=1000.0,
             energy_dissipated_damping_J=600.0, energy_dissipated_friction_J=300.0, energy_rolling_J=100.0,
             end_reason="rest" if at_rest else "t_max")
    (d / "summary.json").write_text(json.dumps(s))


def _table(sweep):
    md = (sweep / "soils.md").read_text().splitlines()
    head = [c.strip() for c in md[0].split("|")[1:-1]]
    first = md[2:md.index("")]          # the table ends at its first blank line
    rows = [dict(zip(head, (c.strip() for c in l.split("|")[1:-1]))) for l in first]
    return head, rows, md


def test_rows_by_soil_and_height_and_the_tests(tmp_path):
    sweep = tmp_path / "soils"
    for k, seed in enumerate((1009, 1013)):
        _case(sweep, f"seed_h10_s{k}", "seed", 10.0, seed, rebound=0.01, final=0.30)   # creeps: 1.5
        _case(sweep, f"gravel_h4_s{k}", "gravel", 4.0, seed, rebound=0.05, final=0.2)
        # the gravel at 10 m: rebound 3 and 4 % of h, no creep, budget closed
        _case(sweep, f"gravel_h10_s{k}", "gravel", 10.0, seed, rebound=0.3 + 0.1 * k, final=0.22)
        # the same soil with a setting beside it: a row of its own, and its own tests
        _case(sweep, f"gravel_a_h10_s{k}", "gravel", 10.0, seed, rebound=0.6, final=0.25 + 0.02 * k,
              budget=2e-3, at_rest=k == 0, extra={"alpha_soil": 0.7})
    assert main(["soils", str(sweep)]) == 0
    head, rows, md = _table(sweep)
    got = [(r["soil"], r["settings"], r["h (m)"], r["packings"]) for r in rows]
    assert got == [("seed", "-", "10", "2"), ("gravel", "-", "4", "2"),
                   ("gravel", "-", "10", "2"), ("gravel", "alpha_soil=0.7", "10", "2")], got
    g10 = rows[2]
    assert g10["rebound (mm)"] == "350 ± 71" and g10["rebound / h (%)"] == "3.5 ± 0.7"
    assert g10["at rest / end of deceleration"] == "1.10 ± 0.00"
    assert g10["damping (% of E in)"] == "60.0 ± 0.0" and g10["rolling (% of E in)"] == "10.0 ± 0.0"
    assert g10["friction (% of E in)"] == "30.0 ± 0.0"
    # a case not at rest is left out of the values at rest, and said
    assert rows[3]["penetration at rest (mm)"] == "250.0 (1 of 2)"
    assert any("gravel_a_h10_s1 (ended by t_max)" in l for l in md)
    tests = [l for l in md if l.startswith("| gravel") and ("yes" in l or "NO" in l)]
    verdict = {(l.split("|")[1].strip(), l.split("|")[4].strip()[:12]): l.split("|")[5].strip() for l in tests}
    assert verdict == {("gravel", "penetration "): "yes", ("gravel", "rebound belo"): "yes",
                       ("gravel", "budget close"): "yes",
                       ("gravel alpha_soil=0.7", "penetration "): "NO", ("gravel alpha_soil=0.7", "rebound belo"): "NO",
                       ("gravel alpha_soil=0.7", "budget close"): "NO"}, verdict
    # the seed's soil is the reference, not tested
    assert not any(l.startswith("| seed") and "yes" in l for l in tests)
    with open(sweep / "soils.csv") as fh:
        out = list(csv.DictReader(fh))
    assert len(out) == 8 and {r["soil"] for r in out} == {"seed", "gravel"}


def test_the_rebound_test_fails_at_five_percent(tmp_path):
    """The limit itself: 5 % of h is not below 5 %."""
    sweep = tmp_path / "soils"
    _case(sweep, "g", "gravel", 10.0, 1009, rebound=0.5, final=0.2)
    assert main(["soils", str(sweep)]) == 0
    line = [l for l in (sweep / "soils.md").read_text().splitlines() if "rebound below" in l][0]
    assert "| NO |" in line and "5.0 %" in line


def test_a_case_not_at_rest_fails_the_creep_test(tmp_path):
    """A packing whose block has not come to rest cannot show that it does
    not creep: the test fails even when the resting ones pass."""
    sweep = tmp_path / "soils"
    _case(sweep, "g1", "gravel", 10.0, 1009, rebound=0.1, final=0.2)            # at rest, ratio 1.0
    _case(sweep, "g2", "gravel", 10.0, 1013, rebound=0.1, final=0.2, at_rest=False)
    assert main(["soils", str(sweep)]) == 0
    line = [l for l in (sweep / "soils.md").read_text().splitlines() if "penetration at rest <=" in l][0]
    assert "| NO |" in line and "largest 1.00; 1 of 2 not at rest" in line, line


def test_no_finished_case_is_an_error(tmp_path, capsys):
    (tmp_path / "empty").mkdir()
    assert main(["soils", str(tmp_path / "empty")]) == 2
    assert "no finished case" in capsys.readouterr().err


def test_each_soil_against_labiouse_with_its_own_plate_modulus(tmp_path):
    """--plates: a case meets the plate test of its own bed (same [bed]
    parameters, the gravel's settings among them), not the other soil's."""
    from rockshed import params as P
    from rockshed.design import labiouse_peak_force_N
    sweep, plates = tmp_path / "soils", tmp_path / "plates"
    defaults = {n: p["default"] for n, p in P.read_defaults().items()}
    gravel = P.case_parameters(P.parse_assignments(["soil=gravel"]))
    me = {"seed": 2e6, "gravel": 6e6}
    for soil, values in (("seed", defaults), ("gravel", gravel)):
        _case(sweep, f"{soil}_h10", soil, 10.0, 32452843, rebound=0.01, final=0.2,
              extra={k: v for k, v in values.items() if k != "h"})
        d = plates / soil
        d.mkdir(parents=True)
        bed = {k: v for k, v in values.items() if P.read_defaults()[k]["group"] == "bed"}
        (d / "summary.json").write_text(json.dumps({
            "plate_modulus_ME1_Pa": me[soil], "plate_modulus_ME2_Pa": 2 * me[soil],
            "parameters": {"bed": dict(bed, seed=32452843, seed_psd=32452867), "plate": {"plate_diameter": 0.3, "plate_bed_p": 0.0}}}))
    assert main(["soils", str(sweep), "--plates", str(plates)]) == 0
    with open(sweep / "soils.csv") as fh:
        rows = {r["soil"]: r for r in csv.DictReader(fh)}
    for soil in ("seed", "gravel"):
        s = json.loads((sweep / f"{soil}_h10" / "summary.json").read_text())
        want = s["block_mass_kg"] * s["peak_block_acceleration_m_s2"] / labiouse_peak_force_N(
            me[soil], s["block_radius_m"], s["block_mass_kg"], 10.0, s["gravity_m_s2"])
        assert float(rows[soil]["ME1_Pa"]) == me[soil]
        assert float(rows[soil]["model_over_labiouse"]) == pytest.approx(want, rel=1e-12)
    head = (sweep / "soils.md").read_text().splitlines()[0]
    assert head.endswith("| M_E1 (MPa) | model / Labiouse |")
