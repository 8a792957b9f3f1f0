"""The block's geometry as a body of spheres (scripts/rockshed/block_shapes.py):
mass, centre of mass, inertia against the closed form, orientations, the
include deck it writes, bad clump files."""

import math

import numpy as np
import pytest

from rockshed import block_shapes as bs
from rockshed.errors import InputFileError

M, R = 500.0, 0.36


@pytest.mark.parametrize("n", [1, 2, 3, 5, 8])
def test_cube_has_the_blocks_mass_volume_and_bounding_box(n):
    rho = bs.rho_block(M, R)
    a = bs.cube_side(M, rho)
    assert rho * a ** 3 == pytest.approx(M, rel=1e-12)
    body = bs.Body(bs.cube_spheres(a, n), M)
    assert body.mass == pytest.approx(M, rel=1e-12)
    assert np.abs(body.centre_of_mass()).max() < 1e-12
    lo = (body.centres - body.radii[:, None]).min(0)
    hi = (body.centres + body.radii[:, None]).max(0)
    np.testing.assert_allclose(lo, -a / 2, rtol=1e-12)
    np.testing.assert_allclose(hi, a / 2, rtol=1e-12)
    # the overlaps are counted by every sphere: one density below the block's
    # for n >= 2 (spheres n^3 (4/3 pi r^3) with r = a / (n + 1))
    assert body.density == pytest.approx(rho * (n + 1) ** 3 / (n ** 3 * 4 / 3 * math.pi), rel=1e-12)


@pytest.mark.parametrize("n", [1, 3, 5, 8])
def test_cube_inertia_against_the_solid_cube(n):
    a = bs.cube_side(M, bs.rho_block(M, R))
    body = bs.Body(bs.cube_spheres(a, n), M, bs.orientation("corner"))
    # isotropic: any orientation, the same tensor
    np.testing.assert_allclose(body.inertia(), np.eye(3) * body.inertia()[0, 0], atol=1e-9 * M * a * a)
    assert body.inertia()[0, 0] / (M * a * a / 6) == pytest.approx(bs.inertia_ratio(n), rel=1e-12)
    if n == 1:  # one sphere: 2/5 M r^2
        assert body.inertia()[0, 0] == pytest.approx(0.4 * M * (a / 2) ** 2, rel=1e-12)


def test_orientations_put_a_face_an_edge_a_corner_down():
    a = 1.0
    corners = np.array([[x, y, z] for x in (-.5, .5) for y in (-.5, .5) for z in (-.5, .5)])
    low = {}
    for spec in ("face", "edge", "corner"):
        z = corners @ bs.orientation(spec).T
        zmin = z[:, 2].min()
        low[spec] = (np.isclose(z[:, 2], zmin, atol=1e-12).sum(), -zmin)
    assert low["face"] == (4, pytest.approx(a / 2))
    assert low["edge"] == (2, pytest.approx(a / math.sqrt(2)))
    assert low["corner"] == (1, pytest.approx(a * math.sqrt(3) / 2))
    for spec in ("face", "edge", "corner", "10,20,30"):
        q = bs.orientation(spec)
        np.testing.assert_allclose(q @ q.T, np.eye(3), atol=1e-14)
        assert np.linalg.det(q) == pytest.approx(1.0)
    # three angles: about x, then y, then z
    np.testing.assert_allclose(bs.orientation("0,0,90") @ [1, 0, 0], [0, 1, 0], atol=1e-15)
    np.testing.assert_allclose(bs.orientation("90,0,0") @ [0, 1, 0], [0, 0, 1], atol=1e-15)
    np.testing.assert_allclose(bs.orientation("90,0,90") @ [0, 1, 0], bs._rot(2, 90) @ [0, 0, 1], atol=1e-15)
    with pytest.raises(ValueError, match="block_orientation is 'side'"):
        bs.orientation("side")


def test_clump_is_centred_on_its_centre_of_mass(tmp_path):
    f = tmp_path / "two.txt"
    f.write_text("# two spheres\n0 0 0 0.1\n\n0.3 0 0 0.2   # the big one\n")
    body = bs.block_body("clump", block_mass=9.0, block_clump=f, block_orientation="0,0,90")
    # masses by volume, 1 : 8; centre at 0.3 * 8/9 from the small one; then turned to y
    np.testing.assert_allclose(body.masses, [1.0, 8.0], rtol=1e-12)
    np.testing.assert_allclose(body.offset, [0.3 * 8 / 9, 0, 0], rtol=1e-12)
    np.testing.assert_allclose(body.centres, [[0, -0.3 * 8 / 9, 0], [0, 0.3 / 9, 0]], atol=1e-15)
    assert body.lowest() == pytest.approx(0.2)


@pytest.mark.parametrize("text,line,problem", [
    ("0 0 0 0.1\n0 0 0.1\n", 2, "3 values, expected 4"),
    ("0 0 0 0.1\n# c\n0 0 zero 0.1\n", 3, "is not four numbers"),
    ("0 0 0 -0.1\n", 1, "radius -0.1 is not > 0"),
    ("0 0 0 0\n", 1, "radius 0 is not > 0"),
    ("0 nan 0 0.1\n", 1, "not finite"),
    ("# nothing\n\n", None, "no sphere"),
    ("0 0 0 0.1\n1 0 0 0.1\n\n0 0 1e-6 0.001\n", 4, "within 2e-06 m of the centre on line 1"),
])
def test_bad_clump_files_name_file_line_and_problem(tmp_path, text, line, problem):
    f = tmp_path / "bad.txt"
    f.write_text(text)
    with pytest.raises(InputFileError) as e:
        bs.read_clump(f)
    assert str(f) in str(e.value) and problem in str(e.value)
    assert e.value.line == line
    with pytest.raises(InputFileError, match="cannot be read"):
        bs.read_clump(tmp_path / "missing.txt")


def test_include_creates_every_sphere_at_its_place(tmp_path):
    body = bs.block_body("cube", block_spheres=2, block_orientation="edge")
    text = body.include()
    creates = [l for l in text.splitlines() if l.startswith("create_atoms 2 single")]
    assert len(creates) == 8
    # one size: one set by type; several: one set per sphere
    assert text.count("\nset type 2 diameter") == 1 and "set region" not in text
    clump = bs.Body([[0, 0, 0, 0.1], [0.1, 0, 0, 0.05], [0, 0.1, 0, 0.1]], 1.0).include()
    assert clump.count("\nset region bsph diameter 0.10000000000000001 density") == 1
    assert clump.count("\nset region bsph diameter 0.20000000000000001 density") == 2
    assert "set type" not in clump
    # each offset as written, read back to the bit
    x0 = np.array([[float(w.split("+(")[1].rstrip(")")) for w in l.split()[3:6]] for l in creates])
    np.testing.assert_array_equal(x0, body.centres)
    assert f"variable block_lowest equal {body.lowest():.17g}" in text
    a = bs.cube_side(M, bs.rho_block(M, R))
    assert f"variable block_I_solid equal {M * a * a / 6:.17g}" in text
    assert "variable block_I_solid equal -1\n" in bs.block_body("sphere").include()
    assert bs.main([str(tmp_path / "b.lmp"), "block_shape=cube", "block_spheres=3"]) == 0
    assert (tmp_path / "b.lmp").read_text().count("create_atoms") == 27
    assert bs.main([str(tmp_path / "b.lmp"), "block_shape=cube", "block_spheres=0"]) == 2
    assert bs.main([str(tmp_path / "b.lmp"), "colour=red"]) == 2


def test_touch_height_of_a_body_over_a_soil(tmp_path):
    rng = np.random.default_rng(7)
    soil = np.column_stack([rng.uniform(-0.5, 0.5, (400, 2)), rng.uniform(0, 0.3, 400), rng.uniform(0.03, 0.05, 400)])
    # one sphere: the formula of inputs/drop.lmp
    R = 0.2
    reach = (R + soil[:, 3]) ** 2 - (soil[:, 0] ** 2 + soil[:, 1] ** 2)
    want = (soil[reach > 0, 2] + np.sqrt(reach[reach > 0])).max()
    assert bs.touch_height([[0, 0, 0, R]], soil) == pytest.approx(want, rel=1e-14)
    # a corner-first cube there touches, and does not overlap, the soil
    body = bs.block_body("cube", block_mass=100, block_radius=0.2, block_spheres=3, block_orientation="corner")
    rows = np.column_stack([body.centres, body.radii])
    for x0, y0 in ((0.0, 0.0), (0.1, -0.05)):
        z = bs.touch_height(rows, soil, x0, y0)
        c = body.centres + [x0, y0, z]
        gap = np.linalg.norm(c[:, None, :] - soil[None, :, :3], axis=2) - body.radii[:, None] - soil[None, :, 3]
        assert abs(gap.min()) < 1e-12
        assert gap.min() >= -1e-12
    assert bs.touch_height(rows, soil[:1] + [5, 5, 0, 0]) is None
    # the command: a dump of the soil, the body's include file, the result
    f = tmp_path / "body.lmp"
    f.write_text(body.include())
    np.testing.assert_array_equal(bs.read_include(f), rows)
    dump = tmp_path / "soil.txt"
    dump.write_text("ITEM: ATOMS id x y z radius\n" + "".join(f"{i + 1} {x!r} {y!r} {z!r} {r!r}\n"
                                                          for i, (x, y, z, r) in enumerate(soil)))
    assert bs.main(["touch", str(f), str(dump), str(tmp_path / "t.lmp"), "0.1", "-0.05"]) == 0
    got = {l.split()[1]: float(l.split()[-1]) for l in (tmp_path / "t.lmp").read_text().splitlines()}
    assert got["block_z_touch"] == bs.touch_height(rows, soil, 0.1, -0.05)
    # and how far the body reaches from its centre: the deck sizes the box by it
    assert got["block_reach"] == pytest.approx(body.reach, rel=1e-14)


def test_rotation_from_the_reference_spheres():
    """rockshed.analysis.rotation_angle: a body turned about an oblique axis
    by known angles (and moved) gives those angles back from the positions
    of the three reference spheres the include file marks."""
    from rockshed.analysis import rotation_angle
    body = bs.block_body("cube", block_mass=100, block_radius=0.2, block_spheres=3, block_orientation="edge")
    refs = body.references()
    d = body.centres[list(refs)] - body.centre_of_mass()
    assert abs(np.linalg.det(d)) > 1e-3 * np.abs(d).max() ** 3     # they span the space
    axis = np.array([1.0, 2.0, 3.0]) / np.sqrt(14.0)
    angles = np.array([0.0, 1e-3, 10.0, 90.0, 179.0])
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    ts = {"block_x": 0.3 * angles, "block_y": -angles, "block_z": 0.5 + 0 * angles}
    for j in range(3):
        for c in "xyz":
            ts[f"ref{j + 1}_{c}"] = np.zeros_like(angles)
    for i, a in enumerate(np.radians(angles)):
        r = np.eye(3) + np.sin(a) * k + (1 - np.cos(a)) * k @ k      # Rodrigues
        for j in range(3):
            p = r @ d[j] + [ts["block_x"][i], ts["block_y"][i], ts["block_z"][i]]
            for c, v in zip("xyz", p):
                ts[f"ref{j + 1}_{c}"][i] = v
    np.testing.assert_allclose(rotation_angle(ts), angles, rtol=1e-9, atol=1e-12)
    # a sphere's rows have no reference columns; a row of spheres no rotation
    assert rotation_angle({"block_x": angles}) is None
    for c in "xyz":
        ts[f"ref3_{c}"] = ts[f"ref2_{c}"]
    assert rotation_angle(ts) is None
