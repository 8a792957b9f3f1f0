"""The rolling-resistance study's table and figure (rockshed-post rolling)
on synthetic run folders whose packings and responses are known."""

import csv
import json

import numpy as np
import pytest

from rockshed.cli import main
from synthetic import Impact, make_run


def _case(root, name, mu, seed, spheres, phi, h=10.0):
    d = root / name
    make_run(d, Impact(h=h, params={"mu_roll": mu, "seed": seed}), seed=seed)
    meta = json.loads((d / "metadata.json").read_text())
    meta["bed"] = {"stats": {"particles": spheres, "solid_fraction_overall": phi}}
    (d / "metadata.json").write_text(json.dumps(meta))
    assert main(["summarize", str(d)]) == 0
    return json.loads((d / "summary.json").read_text())


def test_table_means_and_figure(tmp_path):
    sweep = tmp_path / "rolling"
    s = {}
    for mu, packs in ((0.0, [(5900, 0.55), (5800, 0.54)]), (0.2, [(5600, 0.52), (5640, 0.53)])):
        for k, (n, phi) in enumerate(packs):
            s[(mu, k)] = _case(sweep, f"roll_{mu:g}_s{k + 1}", mu, 1000 + k, n, phi)
    cal = tmp_path / "cal"
    cal.mkdir()
    with open(cal / "calibration_table.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["case", "mu_roll", "p0_kPa", "E_MPa", "phi_peak_deg", "phi_cs_deg"])
        w.writerow(["r0.0_p10k", "0", "10", "5.2", "24.0", "22.5"])
        w.writerow(["r0.2_p10k", "0.2", "10", "3.7", "31.5", "30.0"])
        w.writerow(["r0.2_p5k", "0.2", "5", "2.9", "33.0", "31.0"])
    assert main(["rolling", str(sweep), "--calibration", str(cal)]) == 0
    md = (sweep / "rolling.md").read_text().splitlines()
    rows = {l.split("|")[1].strip(): [c.strip() for c in l.split("|")[1:-1]] for l in md if l.startswith("| 0")}
    assert set(rows) == {"0", "0.2"}
    assert rows["0"][1] == "24.0 / 22.5" and rows["0.2"][1] == "31.5 / 30.0"   # the 10 kPa test, not 5 kPa
    assert rows["0"][3] == f"5850 ± {np.std([5900, 5800], ddof=1):.0f}"
    assert rows["0.2"][4] == "0.525 ± 0.007"
    assert rows["0"][5] == "2"
    pen = [s[(0.0, k)]["penetration_first_stop_m"] * 1e3 for k in range(2)]
    assert rows["0"][6] == f"{np.mean(pen):.1f} ± {np.std(pen, ddof=1):.1f}"
    with open(sweep / "rolling.csv") as fh:
        got = list(csv.DictReader(fh))
    assert len(got) == 4 and {float(r["mu_roll"]) for r in got} == {0.0, 0.2}
    assert (sweep / "rolling_penetration.png").stat().st_size > 10000


def test_no_finished_case_is_an_error(tmp_path, capsys):
    (tmp_path / "empty").mkdir()
    assert main(["rolling", str(tmp_path / "empty")]) == 2
    assert "no finished case" in capsys.readouterr().err
