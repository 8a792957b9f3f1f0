"""Friction angles of scripts/rockshed/calibration.py on synthetic triaxial
curves whose angles are known in closed form."""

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
