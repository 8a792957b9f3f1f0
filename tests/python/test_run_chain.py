"""The whole chain on a synthetic run folder: summary values against the
closed-form impact, figures without a display, the CLI and its errors."""

import json
import os
import sys

import numpy as np
import pytest

import synthetic
from rockshed.summary import summarize

from conftest import CLI, run_cli
REQUIRED = ["particles", "bed_thickness_m", "dt_s", "drop_height_m", "impact_velocity_m_s",
            "static_slab_force_N", "peak_slab_force_N", "time_of_peak_slab_force_s", "peak_block_force_N",
            "peak_block_acceleration_m_s2", "max_penetration_m", "final_penetration_m", "impact_duration_s",
            "energy_input_J", "energy_dissipated_damping_J", "energy_dissipated_friction_J",
            "energy_balance_error", "wall_time_s", "parameters"]
FIGURES = ["penetration.png", "slab_load.png", "block_velocity.png", "block_acceleration.png",
           "slab_force_map.png", "sensor_forces.png", "energy_budget.png"]


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    d = tmp_path_factory.mktemp("runs") / "h10"
    imp = synthetic.make_run(d)
    summary, analysis = summarize(d)
    return d, imp, summary, analysis


def test_summary_has_the_required_keys(run):
    d, imp, s, _ = run
    on_disk = json.loads((d / "summary.json").read_text(),
                         parse_constant=lambda c: pytest.fail(f"{c} in summary.json"))
    assert on_disk == s
    for k in REQUIRED:
        assert k in s, k
    assert s["particles"] == 5592 and s["dt_s"] == 5e-5 and s["drop_height_m"] == 10.0
    assert s["bed_thickness_m"] == 0.5 and s["wall_time_s"] == 1.5
    assert s["parameters"] == imp.parameters()


def test_summary_against_closed_form(run):
    d, imp, s, _ = run
    dt = imp.dt_out
    assert s["time_of_first_contact_s"] == pytest.approx(imp.t0, abs=1e-3 * dt)
    assert s["impact_velocity_m_s"] == pytest.approx(imp.V, rel=1e-5)
    fpk, tpk = imp.peak_force()
    assert s["peak_block_force_N"] == pytest.approx(fpk, rel=1e-5)
    assert s["time_of_peak_block_force_s"] == pytest.approx(tpk, abs=dt)
    assert s["peak_block_acceleration_from_force_m_s2"] == pytest.approx(fpk / imp.m - imp.g, rel=1e-5)
    assert s["peak_block_acceleration_m_s2"] == pytest.approx(fpk / imp.m - imp.g, rel=1e-3)
    assert s["max_penetration_m"] == pytest.approx(imp.max_penetration(), abs=1e-5)
    assert s["final_penetration_m"] == pytest.approx(imp.max_penetration(), abs=1e-5)
    assert s["impact_duration_s"] == pytest.approx(imp.T, abs=dt)
    assert s["contact_impulse_N_s"] == pytest.approx(imp.m * imp.V + imp.m * imp.g * imp.T, rel=1e-3)
    assert s["static_slab_force_N"] == pytest.approx(imp.static_slab, rel=1e-12)
    fine = np.arange(0, imp.times()[-1], 1e-7)
    slab = imp.slab(fine)
    assert s["peak_slab_force_N"] == pytest.approx(slab.max(), rel=1e-4)
    assert s["time_of_peak_slab_force_s"] == pytest.approx(fine[np.argmax(slab)], abs=dt)
    assert s["energy_input_J"] == pytest.approx(imp.energy_input(), rel=1e-6)
    assert s["energy_dissipated_damping_J"] == pytest.approx(imp.f_damp * imp.energy_input(), rel=1e-6)
    assert s["energy_dissipated_friction_J"] == pytest.approx((1 - imp.f_damp) * imp.energy_input(), rel=1e-6)
    assert s["energy_balance_error"] < 1e-6 and s["energy_balance_ok"] and not s["energy_created_by_numerics"]
    p3 = s["peak_sensor_force_N"]["P3"]
    assert p3 == pytest.approx((slab.max() - imp.static_slab) * imp.sensor_weight("P3")
                               + imp.static_slab * synthetic.SENSOR_SIZE ** 2 / synthetic.BED_L ** 2, rel=1e-4)
    assert s["slab_map_time_s"] == pytest.approx(s["time_of_peak_slab_force_s"], abs=20 * dt)
    assert s["slab_map_total_force_N"] == pytest.approx(imp.slab(s["slab_map_time_s"]), rel=1e-6)
    assert s["warnings"] == []


def test_acceleration_two_ways(run):
    _, imp, _, a = run
    # Away from the kinks at start and end of contact, differentiation of the
    # velocity agrees with the contact force to O(dt^2).
    inside = (a.t > imp.t0 + 2 * imp.dt_out) & (a.t < imp.t0 + imp.T - 2 * imp.dt_out)
    assert np.max(np.abs(a.acc_diff - a.acc_force)[inside]) < 0.05
    assert np.max(np.abs(a.acc_diff - a.acc_force)) > 0.1  # the kinks do show


def test_no_contact_gives_undefined_impact_values(tmp_path):
    d = tmp_path / "nocontact"
    imp = synthetic.make_run(d, synthetic.Impact(T=0.01, rest=0.001), slab_frames=False)
    c = imp.columns()
    c["block_fz"] = np.zeros_like(c["time"])
    synthetic.write_table(d / "raw" / "timeseries.txt", c, synthetic.UNITS)
    s, _ = summarize(d)
    assert s["max_penetration_m"] is None and s["impact_duration_s"] is None
    assert any("no contact" in w for w in s["warnings"])


def test_cli_run_from_another_directory_writes_summary_and_figures(cli_run):
    d, r = cli_run
    assert r.returncode == 0, r.stderr
    assert json.loads((d / "summary.json").read_text())["case"] == "case"
    for name in FIGURES:
        png = d / "figures" / name
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name


def test_cli_bad_input_is_one_line_and_status_2(tmp_path):
    d = tmp_path / "case"
    synthetic.make_run(d, synthetic.Impact(T=0.01, rest=0.001), slab_frames=False)
    ts = d / "raw" / "timeseries.txt"
    lines = ts.read_text().splitlines()
    lines[4] = " ".join(["nan"] + lines[4].split()[1:])
    ts.write_text("\n".join(lines) + "\n")
    r = run_cli("summarize", d, cwd=tmp_path)
    assert r.returncode == 2
    assert "Traceback" not in r.stderr
    assert r.stderr.count("\n") == 1
    assert str(ts) in r.stderr and "line 5" in r.stderr and "nan in column 'time'" in r.stderr
    r = run_cli("summarize", tmp_path / "missing", cwd=tmp_path)
    assert r.returncode == 2 and "not a directory" in r.stderr


def test_interpreter_is_debian_python():
    assert CLI.read_text().splitlines()[0] == "#!/usr/bin/python3"
    assert os.access(CLI, os.X_OK)
    assert sys.version_info >= (3, 9)
