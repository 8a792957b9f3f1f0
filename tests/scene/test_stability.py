"""Time step limits and the stop on instability; calibration smoke test. (The
drop on two MPI ranks: test_two_ranks.py.)"""

import json

import numpy as np

from conftest import LMP, RUN_CALIBRATION, TINY_BED, check_calibration_reference, read_table, run_case

SHORT = TINY_BED + ["block_radius=0.15", "block_mass=36", "h=1", "t_max=0.004"]


def test_time_step_beyond_the_limit_is_refused(tiny, cache, tmp_path):
    crit = tiny.meta["dt_critical_s"]
    out = tmp_path / "big_dt"
    p = run_case(out, SHORT + [f"dt={0.7 * crit}"], cache, check=False)
    assert p.returncode != 0
    failed = (out / "FAILED").read_text()
    assert "stable limit" in failed and "critical step" in failed
    assert not (out / "DONE").exists()
    assert f"{0.5 * crit:.6g}"[:5] in failed.replace("e-0", "e-0")  # the limit is given


def test_large_time_step_warns(tiny, cache, tmp_path):
    crit = tiny.meta["dt_critical_s"]
    out = tmp_path / "warn_dt"
    run_case(out, SHORT + [f"dt={0.3 * crit}"], cache)
    screen = (out / "raw" / "screen.drop.txt").read_text()
    assert "ROCKSHED-WARNING: time step" in screen
    assert np.isclose(json.loads((out / "metadata.json").read_text())["dt_s"], 0.3 * crit, rtol=1e-12)


def test_blow_up_is_diagnosed(cache, tmp_path):
    """A kinetic energy above `blowup` x the energy put in stops the run with
    a diagnosis (a tiny blowup factor triggers the check at once)."""
    out = tmp_path / "blowup"
    p = run_case(out, SHORT + ["blowup=0.01"], cache, check=False)
    assert p.returncode != 0
    assert "unstable at t =" in (out / "FAILED").read_text()


def test_calibration_smoke(tmp_path):
    import os
    import subprocess
    out = tmp_path / "cal"
    env = dict(os.environ, LIGGGHTS_PFC=str(LMP))
    args = ["cal_size=0.6", "cal_strain=2e-4"]
    p = subprocess.run([str(RUN_CALIBRATION), str(out), *args], env=env,
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr + (out / "FAILED").read_text() if (out / "FAILED").exists() else p.stderr
    res = json.loads((out / "calibration.json").read_text())
    cal, units = read_table(out / "raw" / "calibration.txt")
    assert units["sigma_z"] == "Pa" and units["eps_z"] == "-"
    assert res["inertial_number"] < 1e-3
    assert abs(cal["sigma_x"] / 1e5 - 1).max() < 0.05        # lateral stress held
    # E, nu, ... of this specimen as stored (conftest.py: why to 1e-9)
    check_calibration_reference({"smoke": (args, res)})
