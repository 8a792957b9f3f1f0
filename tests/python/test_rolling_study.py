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


def _rolling_md(sweep):
    md = (sweep / "rolling.md").read_text().splitlines()
    head = [c.strip() for c in md[0].split("|")[1:-1]]
    return head, [dict(zip(head, (c.strip() for c in l.split("|")[1:-1]))) for l in md[2:] if l.startswith("| ")], md


def test_a_sweep_of_heights_is_not_averaged_as_packings(tmp_path):
    """Issue 28, case 17: on a sweep of drop heights (mu_roll 0 in every
    case), the heights were averaged as if they were packings. Each height
    is a row of its own, headed by h."""
    sweep = tmp_path / "heights"
    for h in (5.0, 10.0, 20.0):
        for k in range(2):
            _case(sweep, f"h{h:g}_s{k + 1}", 0.0, 1000 + k, 5800 + k, 0.55, h=h)
    assert main(["rolling", str(sweep)]) == 0
    head, rows, _ = _rolling_md(sweep)
    assert head[:2] == ["mu_roll", "h"], head
    assert [(r["mu_roll"], r["h"], r["packings"]) for r in rows] == [("0", "5", "2"), ("0", "10", "2"),
                                                                      ("0", "20", "2")]
    first = [float(r["penetration at first stop (mm)"].split()[0]) for r in rows]
    assert first[0] < first[1] < first[2], first       # a higher drop goes deeper: not one mean
    with open(sweep / "rolling.csv") as fh:
        assert sorted({float(r["h"]) for r in csv.DictReader(fh)}) == [5.0, 10.0, 20.0]


def test_values_at_rest_only_of_cases_at_rest(tmp_path, capsys):
    """Issue 28, case 17: a case that never came to rest (t_max) gave a
    'penetration at rest' and an 'at rest after'. Those cells hold the cases
    at rest only, say how many, and the others are named."""
    sweep = tmp_path / "rolling"
    for mu in (0.0, 0.2):
        for k in range(2):
            d = sweep / f"roll_{mu:g}_s{k + 1}"
            moving = mu == 0.2 and k == 1 or mu == 0.0
            make_run(d, Impact(h=10.0, params={"mu_roll": mu, "seed": 1000 + k}), seed=1000 + k,
                     end_reason="t_max" if moving else "rest")
            meta = json.loads((d / "metadata.json").read_text())
            meta["bed"] = {"stats": {"particles": 5800, "solid_fraction_overall": 0.55}}
            (d / "metadata.json").write_text(json.dumps(meta))
            assert main(["summarize", str(d)]) == 0
    capsys.readouterr()
    assert main(["rolling", str(sweep)]) == 0
    err = capsys.readouterr().err
    head, rows, md = _rolling_md(sweep)
    by = {r["mu_roll"]: r for r in rows}
    assert by["0"]["penetration at rest (mm)"] == "none at rest" and by["0"]["at rest after (s)"] == "none at rest"
    assert by["0.2"]["penetration at rest (mm)"].endswith("(1 of 2 at rest)"), by["0.2"]
    assert by["0.2"]["at rest after (s)"].endswith("(1 of 2 at rest)"), by["0.2"]
    assert by["0"]["penetration at first stop (mm)"] not in ("n/a", "none at rest")
    note = [l for l in md if l.startswith("Not at rest")]
    assert note and "roll_0_s1 (ended by t_max)" in note[0] and "roll_0.2_s2 (ended by t_max)" in note[0], md
    assert "roll_0.2_s1" not in note[0]
    assert "warning: Not at rest" in err and "roll_0_s2 (ended by t_max)" in err
    with open(sweep / "rolling.csv") as fh:
        got = {r["case"]: r for r in csv.DictReader(fh)}
    assert got["roll_0_s1"]["final_penetration_m"] == "" and got["roll_0_s1"]["rest_time_s"] == ""
    assert got["roll_0.2_s1"]["final_penetration_m"] != "" and got["roll_0.2_s1"]["came_to_rest"] == "True"
