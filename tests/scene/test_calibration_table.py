"""scripts/run_calibrations.sh on a small specimen: a table of two tests
(one of them sheared to large strain for its friction angles), their table
and provenance, a rerun that skips what is done, a bad row refused before
anything runs."""

import csv
import json
import os
import subprocess

from conftest import LMP, REPO

SCRIPT = REPO / "scripts" / "run_calibrations.sh"


def _run(table, out):
    env = dict(os.environ, LIGGGHTS_PFC=str(LMP))
    return subprocess.run([str(SCRIPT), str(table), str(out), "-j", "2"], env=env, capture_output=True,
                          text=True, timeout=900)


def test_table_of_two_tests(tmp_path):
    table = tmp_path / "t.txt"
    table.write_text("common  cal_size=0.6 cal_strain=2e-4 cal_p0=1e4 cal_dt_fraction=0.2\n"
                     "case    mu_roll  cal_strain_shear\n"
                     "small   0        0\n"
                     "sheared 0.2      0.06\n")
    out = tmp_path / "out"
    p = _run(table, out)
    assert p.returncode == 0, p.stdout + p.stderr
    with open(out / "calibration_table.csv") as fh:
        rows = {r["case"]: r for r in csv.DictReader(fh)}
    assert set(rows) == {"small", "sheared"}
    assert float(rows["small"]["p0_kPa"]) == 10.0 and float(rows["sheared"]["mu_roll"]) == 0.2
    assert rows["small"]["phi_peak_deg"] == ""                 # no shearing asked: no angle
    assert 10.0 < float(rows["sheared"]["phi_peak_deg"]) < 45.0
    assert float(rows["sheared"]["phi_cs_deg"]) <= float(rows["sheared"]["phi_peak_deg"])
    assert 1e5 < float(rows["small"]["E_MPa"]) * 1e6 < 1e9
    prov = json.loads((out / "provenance.json").read_text())
    assert str(tmp_path) not in prov["command"] and "OUTDIR" in prov["command"]
    assert len(prov["git_commit"]) == 40
    p = _run(table, out)
    assert p.returncode == 0 and p.stdout.count("skipped") == 2, p.stdout


def test_bad_row_is_refused_before_anything_runs(tmp_path):
    table = tmp_path / "t.txt"
    table.write_text("case  mu_roll\nok    0\nbad   3\n")
    p = _run(table, tmp_path / "out")
    assert p.returncode == 2
    assert "mu_roll" in p.stderr and "bad" in p.stderr
    assert not (tmp_path / "out").exists()
