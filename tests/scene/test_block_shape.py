"""Shaped blocks (issue 27): a cube or a clump dropped as a rigid body of
spheres through run_case.sh and inputs/drop.lmp, on the tiny bed.

What could go wrong and is checked here: the body released away from its
first touch (the touch height is rockshed.block_shapes', the contact is
LIGGGHTS'); its spin set on the spheres' velocities but not on their own
spin (fix rigid then sums a smaller angular momentum: 23 % less at 3
spheres per edge); an oblique velocity in the wrong plane; a body's summary
lacking what a sphere's has; two ranks giving another impact; the
arguments that cannot make a body refused before anything runs."""

import json
import math

import numpy as np
import pytest

from conftest import TINY_BED, TINY_DROP, read_table, run_case
from rockshed.analysis import rotation_angle

CUBE = ["block_shape=cube", "block_spheres=3"]
# the tiny drop cut after the impact
SHORT = [a for a in TINY_DROP if not a.startswith("t_max=")] + ["t_max=0.1"]


def summary(path):
    return json.loads((path / "summary.json").read_text())


def drop_summary(path):
    return dict(l.split(None, 1) for l in (path / "raw" / "drop_summary.txt").read_text().splitlines())


@pytest.fixture(scope="module")
def corner(tmp_path_factory, cache):
    """A cube of 27 spheres dropped corner first, to rest."""
    out = tmp_path_factory.mktemp("shape") / "corner"
    run_case(out, TINY_BED + TINY_DROP + CUBE + ["block_orientation=corner", "vtk=0", "slab_tmax=0.02"], cache)
    return out


def test_a_cube_has_every_measure_of_a_sphere(corner, tiny):
    cube, sphere = summary(corner), summary(tiny.path)
    missing = sorted(set(sphere) - set(cube))
    assert not missing, missing
    assert cube["came_to_rest"] is True and cube["end_reason"] == "rest"
    for key in ("peak_slab_force_N", "peak_block_force_N", "penetration_end_of_deceleration_m",
                "final_penetration_m", "rest_time_s", "impact_velocity_m_s", "rotation_end_deg"):
        assert cube[key] is not None and math.isfinite(cube[key]) and cube[key] > 0, (key, cube[key])
    # a sphere has no rotation to report
    assert sphere["rotation_end_deg"] is None
    ds = drop_summary(corner)
    assert ds["block_shape"] == "cube" and int(ds["block_spheres_count"]) == 27
    # the body's mass is the block's, summed over its spheres by LIGGGHTS
    assert float(ds["block_mass_kg"]) == pytest.approx(36.0, rel=1e-12)


def test_the_body_first_touches_where_it_was_released_for(corner):
    """LIGGGHTS' first contact comes at the height rockshed.block_shapes
    computed for it (z_touch), within one output interval's travel."""
    s, ds = summary(corner), drop_summary(corner)
    z_touch = float(ds["z_touch_m"])
    travel = s["impact_velocity_m_s"] * s["output_interval_s"]
    assert abs(s["contact_height_m"] - z_touch) <= travel, (s["contact_height_m"], z_touch, travel)
    # corner first: the lowest point is a corner sphere's bottom, below the
    # centre by the half diagonal's reach (block_lowest of the body file)
    lowest = next(float(l.split()[-1]) for l in (corner / "raw" / "block_body.lmp").read_text().splitlines()
                  if l.startswith("variable block_lowest "))
    assert s["contact_height_m"] - s["contact_lowest_point_m"] == pytest.approx(lowest, abs=1e-9)


def test_penetration_is_the_lowest_points(corner):
    ts, _ = read_table(corner / "raw" / "timeseries.txt")
    s = summary(corner)
    # block_zlow at every row, through the sink and past the end of the slab
    # maps (where the drop loop redefines variables: a compute that kept a
    # stale place in LIGGGHTS' variable list read another one there), is the
    # lowest sphere bottom of the body turned by the rotation of its
    # reference spheres
    from rockshed.block_shapes import read_include
    rows = read_include(corner / "raw" / "block_body.lmp")
    centre = np.stack([ts["block_x"], ts["block_y"], ts["block_z"]], axis=1)
    b = np.stack([np.stack([ts[f"ref{k}_{c}"] for c in "xyz"], axis=1) - centre for k in (1, 2, 3)], axis=2)
    rot = b @ np.linalg.inv(b[0])
    zlow = centre[:, 2] + (np.einsum("tij,kj->tki", rot, rows[:, :3])[:, :, 2] - rows[None, :, 3]).min(axis=1)
    assert ts["time"][-1] > 0.3 and drop_summary(corner)["sink_step"] != "-1"
    assert np.max(np.abs(zlow - ts["block_zlow"])) < 1e-9
    k = int(np.argmin(np.abs(ts["time"] - s["time_of_first_contact_s"])))
    zl = ts["block_zlow"]
    assert s["final_penetration_m"] == pytest.approx(s["contact_lowest_point_m"] - zl[-1], abs=1e-6)
    assert zl[k] == pytest.approx(s["contact_lowest_point_m"], abs=s["impact_velocity_m_s"] * s["output_interval_s"])


def test_spin_and_oblique_release(tmp_path, cache):
    """In free flight a cube (isotropic inertia) turns at the spin it was
    given: the rotation from its reference spheres is w t until the first
    contact, to 1e-6. The velocity is impact_angle from the vertical in x-z."""
    out = tmp_path / "spin"
    run_case(out, TINY_BED + SHORT + CUBE + ["gap=0.1", "block_spin=5", "impact_angle=20", "vtk=0"], cache)
    ts, _ = read_table(out / "raw" / "timeseries.txt")
    s = summary(out)
    air = (ts["time"] > 0) & (ts["time"] < s["time_of_first_contact_s"])
    assert air.sum() > 100
    angle = rotation_angle(ts)[air]
    expected = np.degrees(5.0 * ts["time"][air])
    assert np.max(np.abs(angle - expected) / expected) < 1e-6
    # and about +y, as block_spin is documented (its bottom towards -x): the
    # axis of R = B(t) B(0)^-1 from its antisymmetric part
    centre = np.stack([ts["block_x"], ts["block_y"], ts["block_z"]], axis=1)
    b = np.stack([np.stack([ts[f"ref{k}_{c}"] for c in "xyz"], axis=1) - centre for k in (1, 2, 3)], axis=2)
    k = int(np.flatnonzero(air)[-1])
    r = b[k] @ np.linalg.inv(b[0])
    axis = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    assert axis[1] / np.linalg.norm(axis) > 1 - 1e-9, axis
    v0 = math.sqrt(2 * 9.81 * 0.2)
    assert ts["block_vx"][0] == pytest.approx(v0 * math.sin(math.radians(20)), rel=1e-12)
    assert ts["block_vz"][0] == pytest.approx(-v0 * math.cos(math.radians(20)), rel=1e-12)
    assert abs(ts["block_vy"][0]) < 1e-12


def test_two_ranks_give_the_same_impact(tmp_path, cache):
    args = TINY_BED + SHORT + CUBE + ["block_orientation=edge", "vtk=0"]
    one, two = tmp_path / "np1", tmp_path / "np2"
    run_case(one, args, cache)
    run_case(two, args + ["np=2"], cache)
    a, b = summary(one), summary(two)
    assert set(a) == set(b)
    # before the contact only the order of the sums differs (the first
    # contact is interpolated between rows: round-off, against a step of 4e-5 s)
    assert b["time_of_first_contact_s"] == pytest.approx(a["time_of_first_contact_s"], abs=1e-9)
    assert b["contact_height_m"] == pytest.approx(a["contact_height_m"], abs=1e-9)
    # after the contact round-off grows between the ranks' orders of summation
    assert b["peak_block_force_N"] == pytest.approx(a["peak_block_force_N"], rel=1e-3)


def test_a_clump_from_a_file(tmp_path, cache):
    """A dumbbell of two unequal spheres, lying along x: it lands flat (both
    spheres low) and its body's mass is the block's."""
    clump = tmp_path / "dumbbell.txt"
    clump.write_text("# x y z r\n-0.06 0 0 0.08\n0.08 0 0 0.06  # the smaller one\n")
    out = tmp_path / "clump"
    run_case(out, TINY_BED + SHORT + ["block_shape=clump", f"block_clump={clump}", "vtk=0"],
             cache)
    ds = drop_summary(out)
    assert int(ds["block_spheres_count"]) == 2
    assert float(ds["block_mass_kg"]) == pytest.approx(36.0, rel=1e-12)
    assert summary(out)["peak_block_force_N"] > 36 * 9.81


@pytest.mark.parametrize("args, words", [
    (["block_spin=3"], ["block_spin", "block_shape=cube or clump"]),
    (["block_shape=clump"], ["block_clump=FILE"]),
    (["block_shape=clump", "block_clump=/nonexistent/clump.txt"], ["block_clump", "not a file"]),
    (["block_shape=cube", "slip_work=1"], ["slip_work=1", "fix rigid"]),
    (["block_shape=cube", "block_spheres=1"], ["block_spheres", "[2, 20]"]),
    (["block_shape=cone"], ["block_shape", "sphere, cube, clump"]),
    (["block_shape=cube", "block_orientation=tilted"], ["block_orientation", "face, edge, corner"]),
])
def test_a_body_that_cannot_be_made_is_refused(tmp_path, cache, args, words):
    out = tmp_path / "refused"
    p = run_case(out, TINY_BED + TINY_DROP + args, cache, check=False)
    assert p.returncode == 2, p.stderr
    for w in words:
        assert w in p.stderr, (w, p.stderr)
    assert not (out / "raw").exists()


def test_neigh_single_serves_a_body(tmp_path, cache):
    """fix neigh/single takes each of the body's spheres out of the bins as
    it takes the one sphere: the same contacts as LIGGGHTS' own bins (the
    lists in another order, so round-off apart)."""
    args = TINY_BED + SHORT + CUBE + ["block_orientation=corner", "vtk=0"]
    runs = {}
    for flag in (0, 1):
        out = tmp_path / f"neigh_single_{flag}"
        run_case(out, args + [f"neigh_single={flag}"], cache)
        runs[flag] = summary(out)
        screen = (out / "raw" / "screen.drop.txt").read_text(errors="replace")
        assert ("fix neigh/single lone" in screen) == (flag == 1)
    a, b = runs[0], runs[1]
    assert b["time_of_first_contact_s"] == pytest.approx(a["time_of_first_contact_s"], abs=1e-9)
    for k in ("peak_block_force_N", "peak_slab_force_N", "penetration_end_of_deceleration_m"):
        assert b[k] == pytest.approx(a[k], rel=1e-3), k
