"""scripts/run_calibrations.sh on a small specimen: a table of two tests
(one of them sheared to large strain for its friction angles), their table
and provenance, a rerun that skips what is done, a bad row refused before
anything runs. Each test's E, nu and friction angles against the stored
tiny specimens (conftest.py, check_calibration_reference), and against the
1945-sphere specimens of results-ref/calibration/cushion at the tiny
specimens' spread over packing seeds."""

import csv
import json
import os
import subprocess

from conftest import LMP, REPO, check_calibration_reference

from rockshed import calibration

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
    assert float(rows["sheared"]["phi_cs_deg"]) <= float(rows["sheared"]["phi_peak_deg"])
    args = dict(calibration.read_rows(table))
    results = {case: json.loads((out / case / "calibration.json").read_text()) for case in rows}
    for case, res in results.items():
        assert float(rows[case]["E_MPa"]) == res["E_Pa"] / 1e6
    _against_results_ref(results)
    prov = json.loads((out / "provenance.json").read_text())
    assert str(tmp_path) not in prov["command"] and "OUTDIR" in prov["command"]
    assert len(prov["git_commit"]) == 40
    p = _run(table, out)
    assert p.returncode == 0 and p.stdout.count("skipped") == 2, p.stdout
    check_calibration_reference({f"table_{case}": (args[case], res) for case, res in results.items()})


# The same soil, confining stress, loading rate and step as the stored
# 1945-sphere tests (results-ref/calibration/cushion: r0.0_p10k for 'small',
# r0.2_p10k for 'sheared'), on about 100 spheres. A specimen that small is one
# sample of a wide spread; over seven packing seeds (the default, 49979687,
# 15485867, 86028121, 104729, 1299709, 32452867: the table's rows with
# seed=S) E was 0.57 to 1.33 x the stored E for 'small', 0.87 to 1.70 x for
# 'sheared', and phi_peak of 'sheared' within -8.4 and +9.0 deg of the
# stored angle (its shearing at cal_rate_shear 0.01 /s, not 0.02, moves it
# by less than 1 deg: docs/calibration.md). Bounds just outside that spread:
# a modulus off by a factor (E x10, or x0.1) or an angle by far falls
# outside; finer changes are the tiny reference's to catch.
SPREAD_E = (0.5, 2.0)
SPREAD_PHI = 12.0


def _against_results_ref(results):
    stored = REPO / "results-ref" / "calibration" / "cushion"
    small = json.loads((stored / "r0.0_p10k" / "calibration.json").read_text())
    sheared = json.loads((stored / "r0.2_p10k" / "calibration.json").read_text())
    for case, ref in (("small", small), ("sheared", sheared)):
        assert ref["confining_stress_Pa"] == results[case]["confining_stress_Pa"]
        assert ref["strain_rate_1_s"] == results[case]["strain_rate_1_s"]
        ratio = results[case]["E_Pa"] / ref["E_Pa"]
        assert SPREAD_E[0] < ratio < SPREAD_E[1], f"{case}: E {ratio:.3g} x results-ref's"
    assert abs(results["sheared"]["phi_peak_deg"] - sheared["phi_peak_deg"]) < SPREAD_PHI


def test_bad_row_is_refused_before_anything_runs(tmp_path):
    table = tmp_path / "t.txt"
    table.write_text("case  mu_roll\nok    0\nbad   3\n")
    p = _run(table, tmp_path / "out")
    assert p.returncode == 2
    assert "mu_roll" in p.stderr and "bad" in p.stderr
    assert not (tmp_path / "out").exists()
