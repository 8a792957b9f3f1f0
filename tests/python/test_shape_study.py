"""The block-shape study's table (rockshed-post shapes) on synthetic run
folders whose responses are known: a row per shape, orientation, angle and
resolution, and the ratios paired by packing."""

import csv
import json

import numpy as np
import pytest

from rockshed.cli import main
from synthetic import Impact, make_run


def _case(root, name, seed, T, **params):
    d = root / name
    make_run(d, Impact(T=T, params={"seed": seed, **params}), seed=seed)
    assert main(["summarize", str(d)]) == 0
    return json.loads((d / "summary.json").read_text())


def _table(path):
    md = path.read_text().splitlines()
    head = [c.strip() for c in md[0].split("|")[1:-1]]
    return [dict(zip(head, (c.strip() for c in l.split("|")[1:-1]))) for l in md[2:] if l.startswith("| ")]


def test_rows_and_paired_ratios(tmp_path):
    """Two packings; the cube's impact is longer (softer) on one packing
    than on the other. Its ratio to the sphere is the mean of the two
    per-packing ratios, not the ratio of the means."""
    sweep = tmp_path / "shapes"
    s = {}
    for k, (seed, t_sphere, t_cube) in enumerate(((1009, 0.04, 0.05), (1013, 0.03, 0.06))):
        s["sphere", k] = _case(sweep, f"sphere_s{k}", seed, t_sphere, block_shape="sphere", impact_angle=0)
        s["corner", k] = _case(sweep, f"corner_s{k}", seed, t_cube, block_shape="cube",
                               block_orientation="corner", impact_angle=0)
        s["sphere20", k] = _case(sweep, f"sphere20_s{k}", seed, t_sphere, block_shape="sphere", impact_angle=20)
    assert main(["shapes", str(sweep)]) == 0
    rows = _table(sweep / "shapes.md")
    assert [(r["block"], r["orientation"], r["impact angle (deg)"], r["spheres per edge"]) for r in rows] == \
        [("sphere", "-", "0", "-"), ("cube", "corner", "0", "5"), ("sphere", "-", "20", "-")]
    ratio = [s["corner", k]["peak_block_force_N"] / s["sphere", k]["peak_block_force_N"] for k in range(2)]
    assert rows[1]["peak block force / sphere's"] == f"{np.mean(ratio):.2f} ± {np.std(ratio, ddof=1):.2f}"
    assert rows[0]["peak block force / sphere's"] == "1"
    force = [s["corner", k]["peak_block_force_N"] / 1e3 for k in range(2)]
    assert rows[1]["peak block force (kN)"] == f"{np.mean(force):.0f} ± {np.std(force, ddof=1):.0f}"
    # the cube at 0 degrees has no sphere at 20 degrees to pair with: the
    # sphere at 20 degrees is its own reference
    assert rows[2]["peak block force / sphere's"] == "1"
    with open(sweep / "shapes.csv") as fh:
        got = list(csv.DictReader(fh))
    assert len(got) == 6
    assert (sweep / "shapes_penetration.png").stat().st_size > 10000


def test_a_resolution_sweep_is_paired_with_its_finest_cube(tmp_path):
    sweep = tmp_path / "res"
    s = {}
    for n, t in ((3, 0.06), (8, 0.04)):
        s[n] = _case(sweep, f"n{n}", 1009, t, block_shape="cube", block_orientation="corner", block_spheres=n)
    assert main(["shapes", str(sweep)]) == 0
    rows = _table(sweep / "shapes.md")
    assert [r["spheres per edge"] for r in rows] == ["3", "8"]
    key = "peak block force / finest cube's"
    assert rows[1][key] == "1"
    assert rows[0][key] == f"{s[3]['peak_block_force_N'] / s[8]['peak_block_force_N']:.2f}"


def test_no_finished_case_is_an_error(tmp_path, capsys):
    (tmp_path / "empty").mkdir()
    assert main(["shapes", str(tmp_path / "empty")]) == 2
    assert "no finished case" in capsys.readouterr().err
