"""Slab load from the gauges: ring geometry and integrals of axisymmetric
pressure fields whose integral is known."""

import json
import math

import numpy as np
import pytest

import synthetic
from rockshed import sensors
from rockshed.readers import read_table
from rockshed.summary import SENSOR_TABLE, summarize


def grid_area(r, half, n=2001):
    """Area of disc(r) inside the square by counting cell centres (independent check)."""
    g = (np.arange(n) + 0.5) / n * 2 * half - half
    X, Y = np.meshgrid(g, g)
    return float(np.count_nonzero(X ** 2 + Y ** 2 < r * r)) * (2 * half / n) ** 2


@pytest.mark.parametrize("r", [0.5, 1.7, 1.9, 2.2, 2.4, 3.0])
def test_disc_in_square_area(r):
    half = 1.7
    exact = sensors.disc_in_square_area(r, half)
    assert exact == pytest.approx(grid_area(r, half), rel=2e-3)
    assert exact <= min(math.pi * r * r, 4 * half * half) + 1e-12


def test_disc_in_square_is_continuous_at_its_breaks():
    half = 1.0
    for r in (half, half * math.sqrt(2)):
        a, b = sensors.disc_in_square_area(r * (1 - 1e-9), half), sensors.disc_in_square_area(r * (1 + 1e-9), half)
        assert a == pytest.approx(b, rel=1e-6)


def shipped_rings(L=3.4):
    names = ["P3", "P4", "P5", "P6", "P7"]
    return sensors.rings(names, [0.0, 0.35, 0.7, 1.05, 1.4], [0.09] * 5, L / 2)


def test_ring_boundaries_are_midpoints_and_tile_the_slab():
    rl = shipped_rings()
    assert [r.inner_m for r in rl] == pytest.approx([0.0, 0.175, 0.525, 0.875, 1.225])
    assert [r.outer_m for r in rl[:-1]] == pytest.approx([0.175, 0.525, 0.875, 1.225])
    assert math.isinf(rl[-1].outer_m)
    assert rl[0].area_m2 == pytest.approx(math.pi * 0.175 ** 2)
    assert sum(r.area_m2 for r in rl) == pytest.approx(3.4 ** 2)


def test_uniform_pressure_gives_pressure_times_slab_area():
    rl = shipped_rings()
    p = 1234.5
    forces = {r.name: np.array([p * r.gauge_area_m2]) for r in rl}
    assert sensors.integrate(forces, rl)[0] == pytest.approx(p * 3.4 ** 2, rel=1e-12)


def test_pressure_constant_on_each_ring_is_integrated_exactly():
    # p(r) = p_k on ring k: the integral is sum p_k * ring area, with the ring
    # areas computed here from the disc and the square directly.
    rl = shipped_rings()
    pk = [9e5, 4e5, 1.5e5, 5e4, 2e4]
    b = [0.0, 0.175, 0.525, 0.875, 1.225]
    half = 1.7
    exact = sum(p * ((math.pi * b[k + 1] ** 2 if k < 4 else 4 * half * half) - math.pi * b[k] ** 2)
                for k, p in enumerate(pk))
    forces = {r.name: np.array([p * 0.09]) for r, p in zip(rl, pk)}
    assert sensors.integrate(forces, rl)[0] == pytest.approx(exact, rel=1e-12)


def test_gaussian_pressure_with_dense_gauges_converges_to_its_integral():
    # p = p0 exp(-r^2 / (2 s^2)) has integral 2 pi s^2 p0 over the plane (the
    # square slab of side 3.4 m misses a fraction exp(-1.7^2/(2 s^2)) < 1e-12).
    # Gauges of 2 cm every 2.5 cm along +x, each force integrated over its
    # square by a 21 x 21 midpoint rule: midpoint rings of a smooth field
    # converge as the spacing squared.
    p0, s = 2.0e5, 0.22
    xs = np.arange(0, 1.5, 0.025)
    size = 0.02
    q = (np.arange(21) + 0.5) / 21 * size - size / 2
    QX, QY = np.meshgrid(q, q)
    forces = {}
    for k, x in enumerate(xs):
        forces[f"G{k}"] = np.array([np.mean(p0 * np.exp(-((x + QX) ** 2 + QY ** 2) / (2 * s * s))) * size ** 2])
    rl = sensors.rings(list(forces), list(xs), [size ** 2] * len(xs), 1.7)
    assert sensors.integrate(forces, rl)[0] == pytest.approx(2 * math.pi * s * s * p0, rel=2e-3)


def test_gauges_off_the_line_use_their_distance_and_order():
    rl = sensors.rings(["b", "a"], [math.hypot(0.3, 0.4), 0.0], [0.04, 0.04], None)
    assert [r.name for r in rl] == ["a", "b"]
    assert rl[0].outer_m == pytest.approx(0.25) and rl[1].outer_m == pytest.approx(0.75)
    with pytest.raises(ValueError, match="same distance"):
        sensors.rings(["a", "b"], [0.5, 0.5], [0.04, 0.04], 1.0)


def test_run_folder_gives_the_static_load_and_a_table(tmp_path):
    # The synthetic gauges carry a uniform static pressure (static slab load
    # / L^2) before contact, so the gauge integral equals the static slab force.
    imp = synthetic.make_run(tmp_path / "r", slab_frames=False)
    s, a = summarize(tmp_path / "r")
    assert s["static_slab_force_from_sensors_N"] == pytest.approx(imp.static_slab, rel=1e-9)
    # the dynamic part: sum of gauge weights times ring area / gauge area
    w = sum(imp.sensor_weight(r.name) * r.area_m2 / r.gauge_area_m2 for r in a.sensor_load.rings)
    t = a.sensor_load.time
    expect = np.max((imp.slab(t) - imp.static_slab) * w + imp.static_slab)
    assert s["peak_slab_force_from_sensors_N"] == pytest.approx(expect, rel=1e-6)
    assert [r["sensor"] for r in s["sensor_rings"]] == ["P3", "P4", "P5", "P6", "P7"]
    assert s["sensor_rings"][-1]["outer_m"] is None and "L = 3.4 m" in s["sensor_ring_outer_edge"]
    table = read_table(tmp_path / "r" / SENSOR_TABLE, {"time": "s", "slab_fz_sensors": "N", "slab_fz": "N"})
    assert table["slab_fz_sensors"].max() == pytest.approx(s["peak_slab_force_from_sensors_N"], rel=1e-8)
    assert table.units["p_P3"] == "Pa"


def test_run_without_sensors_has_no_gauge_load(tmp_path):
    synthetic.make_run(tmp_path / "r", sensors=False, slab_frames=False)
    s, _ = summarize(tmp_path / "r")
    assert s["peak_slab_force_from_sensors_N"] is None
    assert not (tmp_path / "r" / SENSOR_TABLE).exists()


def test_gauges_beyond_a_small_slab_are_left_out_and_overhangs_count_their_part(tmp_path):
    # On a 0.8 m bed the default line of gauges (0 ... 1.4 m) leaves P5-P7 off
    # the slab and P4 (0.2 to 0.5 m) overhanging its edge at 0.4 m: a uniform
    # pressure must still integrate to p L^2.
    imp = synthetic.Impact(params={"L": 0.8})
    synthetic.make_run(tmp_path / "r", imp, slab_frames=False)
    meta_path = tmp_path / "r" / "metadata.json"
    meta = json.loads(meta_path.read_text())
    for sen in meta["sensors"]:
        sen["size"] = 0.3
    meta_path.write_text(json.dumps(meta))
    p = 1000.0
    cols = {"time": np.array([0.0, 1.0])}
    for sen in meta["sensors"]:
        cols[sen["name"]] = np.full(2, p * sensors.gauge_area_on_slab(sen["x"], sen["y"], 0.3, 0.4))
    synthetic.write_table(tmp_path / "r" / "raw" / "sensors.txt", cols, {"time": "s", **{n: "N" for n in cols if n != "time"}})
    s, a = summarize(tmp_path / "r")
    assert [r.name for r in a.sensor_load.rings] == ["P3", "P4"]
    assert a.sensor_load.rings[1].gauge_area_m2 == pytest.approx(0.2 * 0.3)
    assert a.sensor_load.force == pytest.approx(np.full(2, p * 0.64))
    assert any("P5, P6, P7 lie outside the slab" in w for w in s["warnings"])
