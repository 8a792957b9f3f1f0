"""E, nu and the friction angles of scripts/rockshed/calibration.py on
synthetic triaxial curves whose values are known in closed form."""

import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "scripts"))
from rockshed import calibration  # noqa: E402


def _curve(strain_end=0.2, n=2001, p3=1e4, phi_peak=38.0, phi_cs=30.0, at_peak=0.04, dilate_to=0.6):
    """sigma_3 = p3, sigma_1 from a mobilised angle rising to phi_peak at
    axial strain at_peak, then decaying to phi_cs; volume dilating until
    dilate_to x strain_end, then constant (critical state)."""
    ez = np.linspace(0.0, strain_end, n)
    rise = phi_peak * np.sqrt(np.clip(ez / at_peak, 0, 1))
    decay = phi_cs + (phi_peak - phi_cs) * np.exp(-(ez - at_peak) / 0.01)
    phi = np.where(ez <= at_peak, rise, decay)
    s = np.sin(np.radians(phi))
    s1 = p3 * (1 + s) / (1 - s)
    ev = -0.1 * np.minimum(ez, dilate_to * strain_end)       # dilation (compression positive)
    # lateral strains from the volume: ev = -(2 e_lat + e_z), e_z = -ez
    elat = 0.5 * (-ev + ez)
    return {"time": ez / 0.01, "eps_x": elat, "eps_y": elat, "eps_z": -ez, "sigma_x": np.full(n, p3),
            "sigma_y": np.full(n, p3), "sigma_z": s1, "phi": np.full(n, 0.55), "ke": np.zeros(n)}


def test_angles_of_a_known_curve():
    t = _curve()
    res = calibration.friction_angles(t, -(t["eps_z"] - t["eps_z"][0]))
    assert res["phi_peak_deg"] == pytest.approx(38.0, abs=1e-9)
    assert res["axial_strain_at_peak"] == pytest.approx(0.04, abs=2e-4)
    # the last quarter (0.15-0.2) is phi_cs within exp(-11) of the excess
    assert res["phi_cs_deg"] == pytest.approx(30.0, abs=1e-3)
    assert res["dilatancy_rate_cs"] == pytest.approx(0.0, abs=1e-12)


def test_dilatancy_rate_is_measured():
    t = _curve(dilate_to=1.0)
    # still dilating to the end: the rate over the last quarter is the curve's, -0.1
    res = calibration.friction_angles(t, -(t["eps_z"] - t["eps_z"][0]))
    assert res["dilatancy_rate_cs"] == pytest.approx(-0.1, rel=1e-9)


def test_short_loading_gives_no_angle():
    t = _curve(strain_end=0.01, n=200)
    res = calibration.friction_angles(t, -(t["eps_z"] - t["eps_z"][0]))
    assert res["phi_peak_deg"] is None and res["phi_cs_deg"] is None


def test_analyse_reports_both():
    t = _curve()
    res = calibration.analyse(t, 5e-5 * 40)
    assert res["phi_peak_deg"] == pytest.approx(38.0, abs=1e-9)
    assert math.isfinite(res["E_Pa"])


# ---------------------------------------------------------------- E and nu of a known elastic curve
# Isotropic linear elasticity (compression positive for stresses, strains
# eps = ln(L/L0) with shortening negative, as calibration.txt holds them):
#   -d eps_i = (d sig_i - NU (d sig_j + d sig_k)) / E
# At constant lateral stress that is q = E eps_a and eps_lat = NU eps_a,
# calibration.py's definitions of E and nu. The values are not round, so that
# a constant slipped into the fit cannot hit them by chance.
E_KNOWN, NU_KNOWN, P3 = 4.6813e6, 0.2719, 1.0e4


def _elastic_curve(d_sig_lat, fit_strain=5e-5, rows_in=11, rows_beyond=30, skew=0.07):
    """Rows of an elastic triaxial test: axial shortening in steps of
    FIT_STRAIN / ROWS_IN, lateral stress increments D_SIG_LAT(k) (x, y) at
    row k, strains from the elastic law above. Beyond the fit window the
    curve softens (q grows at a tenth of the rate, the volume dilates), so a
    fit that reaches past the window is wrong. SKEW: eps_x and eps_y split
    by +-skew eps_a (a packing is never quite isotropic laterally) so that
    only their mean is NU eps_a."""
    n = rows_in + rows_beyond + 1
    step = fit_strain / rows_in
    # the start of the axial loading: after the isotropic compression, not zero
    sx0, sy0, sz0 = P3 * 1.0003, P3 * 0.9998, P3 * 1.0001
    ex0, ey0, ez0 = -1.1e-3, -1.3e-3, -0.9e-3
    rows = []
    for k in range(n):
        ea = step * k
        dsx, dsy = d_sig_lat(k)
        # at constant lateral stress the axial stress is E ea; with lateral
        # increments the elastic law gives d sig_z for the same shortening
        dsz = E_KNOWN * ea + NU_KNOWN * (dsx + dsy)
        dex = -(dsx - NU_KNOWN * (dsy + dsz)) / E_KNOWN
        dey = -(dsy - NU_KNOWN * (dsx + dsz)) / E_KNOWN
        dex, dey = dex + skew * ea, dey - skew * ea
        if k > rows_in:                      # beyond the window: softening and dilation
            extra = ea - fit_strain
            dsz -= 0.9 * E_KNOWN * extra
            dex += 0.5 * extra
            dey += 0.5 * extra
        rows.append((k * 0.02, ex0 + dex, ey0 + dey, ez0 - ea, sx0 + dsx, sy0 + dsy, sz0 + dsz, 0.55, 1e-6))
    return rows


def _write(path, rows):
    """calibration.txt as inputs/calibration.lmp writes it (its header; the
    numbers with 17 significant digits, so that reading them back is exact)."""
    head = "# time[s] eps_x[-] eps_y[-] eps_z[-] sigma_x[Pa] sigma_y[Pa] sigma_z[Pa] phi[-] ke[J]\n"
    path.write_text(head + "".join(" ".join(f"{v:.17g}" for v in r) + "\n" for r in rows))


COLUMNS = ["time", "eps_x", "eps_y", "eps_z", "sigma_x", "sigma_y", "sigma_z", "phi", "ke"]


def _table(rows):
    """The columns of ROWS, as calibration.read returns them."""
    return {n: np.array(c) for n, c in zip(COLUMNS, zip(*rows))}


# Tolerance: the data are exact to rounding (each value is a few operations
# on doubles, ~1e-16 relative) and the fit is a ratio of two sums of 11
# products, so E and nu come out within ~1e-14; 1e-9 leaves room for the
# strains' offsets (1e-3 subtracted from 1e-3 + 5e-5: about 1e-12 relative of
# an increment) and is still 1e8 times tighter than any mutant of a factor.
REL = 1e-9


def test_E_and_nu_of_a_known_elastic_curve(tmp_path):
    """The whole fit of a run folder (read, analyse, calibration.json) on an
    elastic curve at constant lateral stress: E and nu are the curve's, and
    the Hooke check agrees with them."""
    run = tmp_path / "cal"
    (run / "raw").mkdir(parents=True)
    _write(run / "raw" / "calibration.txt", _elastic_curve(lambda k: (0.0, 0.0)))
    lines = calibration.fit_run(run, 5e-5, 0.0025, P3, 1e-4, 98)
    res = json.loads((run / "calibration.json").read_text())
    assert res["fit_rows"] == 11
    assert res["E_Pa"] == pytest.approx(E_KNOWN, rel=REL)
    assert res["nu"] == pytest.approx(NU_KNOWN, rel=REL)
    # the Hooke check is isotropic on all three axes: exact once eps_x = eps_y
    iso = _table(_elastic_curve(lambda k: (0.0, 0.0), skew=0.0))
    res0 = calibration.analyse(iso, 5e-5)
    assert res0["E_hooke_Pa"] == pytest.approx(E_KNOWN, rel=REL)
    assert res0["nu_hooke"] == pytest.approx(NU_KNOWN, rel=REL)
    assert res["E_over_target"] == pytest.approx(E_KNOWN / calibration.TARGET_E_PA, rel=REL)
    assert lines[0].startswith(f"calibration: E = {E_KNOWN / 1e6:.3g} MPa") and f"nu = {NU_KNOWN:.3f}" in lines[0]


def test_fit_stays_in_its_window():
    """Negative control of the window: a window twice as wide takes in the
    softening rows and must give another (smaller) E and nu; the given one
    must not."""
    t = _table(_elastic_curve(lambda k: (0.0, 0.0)))
    inside = calibration.analyse(t, 5e-5)
    wide = calibration.analyse(t, 1e-4)
    assert inside["E_Pa"] == pytest.approx(E_KNOWN, rel=REL)
    assert wide["E_Pa"] < 0.9 * E_KNOWN and wide["nu"] > 1.5 * NU_KNOWN


def test_hooke_check_with_a_lateral_stress_that_drifts():
    """A servo that does not hold sigma_3: with lateral increments of up to
    5 % of q the slopes of q and eps_lat are no longer E and nu, but the
    Hooke check on all three axes is still exact (it uses the actual
    stresses). The slope of q misses by the lateral terms, which is what the
    check is there to show."""
    drift = lambda k: (6.0 * k * (1 + 0.3 * np.sin(k)), 4.0 * k)        # noqa: E731 (Pa; q is ~21 Pa a row)
    t = _table(_elastic_curve(drift, skew=0.0))
    res = calibration.analyse(t, 5e-5)
    assert res["E_hooke_Pa"] == pytest.approx(E_KNOWN, rel=REL)
    assert res["nu_hooke"] == pytest.approx(NU_KNOWN, rel=REL)
    # q = E ea + (2 NU - 1) d sig_lat (the elastic law at these increments)
    assert abs(res["E_Pa"] / E_KNOWN - 1) > 1e-3


def test_table_of_prepared_specimens_and_a_soil(tmp_path):
    """A table whose specimens were prepared to a target (cal_phi_target)
    shows the target and the friction the search found; a soil of
    inputs/soils.txt gives the mu_roll column; a table without a target
    keeps its columns (the stored ones)."""
    import csv
    import json
    from rockshed import calibration as C
    t = tmp_path / "t.txt"
    t.write_text("common soil=gravel cal_phi_target=0.56\ncase cal_p0\na 5e3\nb 1e4\n")
    for case, p0, mu in (("a", 5e3, 0.2), ("b", 1e4, 0.19)):
        d = tmp_path / "out" / case
        (d / "raw").mkdir(parents=True)
        (d / "DONE").write_text("")
        (d / "raw" / "screen.calibration.txt").write_text("LIGGGHTS (Version test)\n")
        (d / "calibration.json").write_text(json.dumps({
            "confining_stress_Pa": p0, "E_Pa": 1e7, "solid_fraction": 0.561,
            "preparation": {"compact_mu": mu, "phi_target": 0.56}}))
    assert C.table(t, tmp_path / "out") == 0
    md = (tmp_path / "out" / "calibration_table.md").read_text().splitlines()
    assert md[0].endswith("| solid fraction target (cal_phi_target) | compression friction found (compact_mu) |")
    assert md[2].startswith("| a | 0.5 | 5 |") and md[2].endswith("| 0.5600 | 0.2 |"), md[2]
    with open(tmp_path / "out" / "calibration_table.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["compact_mu_chosen"] for r in rows] == ["0.2", "0.19"]
    t.write_text("case mu_roll\na 0.3\n")
    (tmp_path / "out" / "a" / "calibration.json").write_text(json.dumps({"confining_stress_Pa": 5e3, "E_Pa": 1e7}))
    assert C.table(t, tmp_path / "out") == 0
    head = (tmp_path / "out" / "calibration_table.md").read_text().splitlines()[0]
    assert "target" not in head and head.endswith("| inertial number (shear) |")
