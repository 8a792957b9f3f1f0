"""Sweeps: status, summary table round trip, varied parameters, Table 2, plots."""

import math

import numpy as np
import pytest

import synthetic
from rockshed import sweep, table2
from rockshed.report import write_sweep_outputs

BASE = {"kn": 1e7, "alpha_soil": 0.3, "mu_soil": 0.7}


def case(outdir, name, seed, **params):
    p = dict(BASE, **params)
    p["ks"] = p["kn"] / 2  # tied to kn, as a deck would do
    # Synthetic trends: a stiffer soil or more friction shortens the impact
    # (T ~ kn^-1/2), damping has no effect; packings differ by +-0.5 %.
    T = 0.04 * (p["kn"] / 1e7) ** -0.5 * (1 - 0.1 * (p["mu_soil"] - 0.7)) * (1 + 0.005 * (1 if seed == 2 else -1))
    imp = synthetic.Impact(T=T, rest=0.005, params=p)
    synthetic.make_run(outdir / name, imp, seed=seed, slab_frames=False, sensors=False)


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep")
    for seed in (1, 2):
        for kn in (5e6, 1e7, 2e7):
            case(out, f"kn{kn:.0e}_s{seed}", seed, kn=kn)
        for a in (0.2, 0.4):
            case(out, f"alpha{a}_s{seed}", seed, alpha_soil=a)
        case(out, f"mu0.3_s{seed}", seed, mu_soil=0.3)
    synthetic.make_run(out / "crashed", synthetic.Impact(T=0.01, rest=0.001), failed="lost atoms at step 1234",
                       slab_frames=False, sensors=False)
    synthetic.make_run(out / "running", synthetic.Impact(T=0.01, rest=0.001), done=False, slab_frames=False, sensors=False)
    records, trows = write_sweep_outputs(out)
    return out, records, trows


def test_status_of_every_case(swept):
    out, records, _ = swept
    status = {r.name: (r.status, r.reason) for r in records}
    assert len(records) == 14
    assert status["crashed"] == ("failed", "lost atoms at step 1234")
    assert status["running"] == ("incomplete", "no DONE file")
    assert sum(s == "done" for s, _ in status.values()) == 12
    assert (out / "kn1e+07_s1" / "summary.json").is_file()
    assert not (out / "running" / "summary.json").exists()


def test_summary_csv_round_trip(swept):
    out, records, _ = swept
    columns, rows = sweep.table_rows(records)
    rcols, rrows = sweep.read_summary_csv(out / "summary.csv")
    assert rcols == columns
    for c in ("case", "status", "reason", "seed", "param.kn", "param.mu_soil", "max_penetration_m",
              "peak_slab_force_N", "energy_balance_error", "frictionless"):
        assert c in columns
    for a, b in zip(rows, rrows):
        for c in columns:
            va, vb = a.get(c), b.get(c)
            if isinstance(va, float) and not math.isfinite(va):
                va = None
            if va == "":
                va = None
            assert va == vb or (isinstance(va, float) and vb == pytest.approx(va, rel=1e-15)), (c, va, vb)
    crashed = next(r for r in rrows if r["case"] == "crashed")
    assert crashed["status"] == "failed" and crashed["max_penetration_m"] is None


def test_varied_parameters_and_coupling(swept):
    _, records, _ = swept
    assert sweep.varied_parameters(records) == [["alpha_soil"], ["mu_soil"], ["kn", "ks"]]


def test_table2_directions_and_sizes(swept):
    out, _, rows = swept
    got = {(r["parameter"], r["response"]): r for r in rows}
    expect = {
        "kn": ("down", "up", "up"),
        "mu_soil": ("down", "up", "up"),
        "alpha_soil": ("flat", "flat", "flat"),
    }
    for p, dirs in expect.items():
        for (rkey, _), d in zip(table2.RESPONSES, dirs):
            assert got[(p, rkey)]["direction"] == d, (p, rkey)
    # Penetration ~ v T ~ kn^-1/2 in this synthetic model.
    assert -0.7 < got[("kn", "max_penetration_m")]["elasticity"] < -0.3
    assert got[("kn", "max_penetration_m")]["threshold_basis"].startswith("2 x pooled")
    md = (out / "table2.md").read_text()
    assert "↓ down" in md and "→ flat" in md and "Stiffness of the soil (kn)" in md
    assert (out / "table2.csv").read_text().startswith(",".join(table2.FIELDS))


def test_trend_on_known_line():
    # y = 2 + 3x with two packings at each x, s.d. 0.1: slope 3, change 6,
    # elasticity 3 * mean(x) / mean(y) = 3 * 2 / 8.
    pts = [(x, 2 + 3 * x, 0.1, 2, np.array([1.9 + 3 * x, 2.1 + 3 * x])) for x in (1.0, 2.0, 3.0)]
    r = table2.trend(pts)
    assert r["delta"] == pytest.approx(6.0) and r["elasticity"] == pytest.approx(0.75)
    assert r["direction"] == "up" and r["packing_sd"] == pytest.approx(0.1)
    flat = [(x, 5 + 0.01 * x, 0.1, 2, None) for x in (1.0, 2.0, 3.0)]
    assert table2.trend(flat)["direction"] == "flat"
    single = [(x, 100 - x, float("nan"), 1, None) for x in (1.0, 2.0)]
    r = table2.trend(single)
    assert r["direction"] == "flat" and r["threshold_basis"].startswith("no packing replicates")


def test_sweep_figures(swept):
    out, _, _ = swept
    for name in ("influence_kn.png", "influence_mu_soil.png", "influence_alpha_soil.png",
                 "peak_force_vs_drop_height.png"):
        assert (out / "figures" / name).read_bytes()[:4] == b"\x89PNG", name


def test_case_that_cannot_be_read_is_an_error_row(tmp_path):
    synthetic.make_run(tmp_path / "ok", synthetic.Impact(T=0.01, rest=0.001), slab_frames=False, sensors=False)
    synthetic.make_run(tmp_path / "broken", synthetic.Impact(T=0.01, rest=0.001), slab_frames=False, sensors=False)
    (tmp_path / "broken" / "raw" / "timeseries.txt").write_text("")
    records = sweep.collect(tmp_path)
    bad = next(r for r in records if r.name == "broken")
    assert bad.status == "error" and "timeseries.txt: empty file" in bad.reason


def test_empty_sweep_folder_is_an_error(tmp_path, capsys):
    from rockshed.cli import main
    assert main(["sweep", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert str(tmp_path) in err and "no case folders" in err
