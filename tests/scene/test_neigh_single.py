"""fix neigh/single (docs/fix_neigh_single.md) on the tiny bed
(tests/scene/decks/neigh_single.lmp): the largest pair cutoff it reports
against the radii of the bed and the block; the same contacts and forces as
without it, on 1 and 2 MPI ranks (the 2-rank split runs through the block);
that it changes the order of the neighbour lists (else it would do nothing);
a pair across two ranks farther than the soil's ghost cutoff, and a
periodic box; each refusal's own message."""

import re
import subprocess

import numpy as np
import pytest

from conftest import REPO, lmp_command, run_deck, run_on_tiny_bed

DECK = REPO / "tests" / "scene" / "decks" / "neigh_single.lmp"
BLOCK_R = 0.15           # the deck's block
SKIN = 0.5 * 0.04        # its neighbour skin, 0.5 r_min
NSTEPS = 300


def _run(bed, out, single, ranks=1, bx=0.05):
    out.mkdir(parents=True, exist_ok=True)
    cmd = lmp_command(ranks) + ["-in", str(DECK), "-var", "inputs", str(REPO / "inputs"), "-var", "bed", bed,
                                "-var", "out", str(out), "-var", "L", "0.8", "-var", "single", str(single),
                                "-var", "bx", str(bx),
                                "-log", "none", "-echo", "none"]
    p = subprocess.run(cmd, capture_output=True, text=True, errors="replace", timeout=300, cwd=out)
    assert p.returncode == 0, (p.stdout + p.stderr)[-3000:]
    rows = np.loadtxt(out / "rows.txt")
    atoms = np.loadtxt(out / "atoms.txt", skiprows=9)
    return p.stdout, rows, atoms


@pytest.fixture(scope="module")
def without(tiny_bed, tmp_path_factory):
    return _run(tiny_bed, tmp_path_factory.mktemp("neigh_single") / "without", 0)


def test_reports_the_cutoff_of_the_radii(tiny_bed, tmp_path, without):
    out, rows, atoms = _run(tiny_bed, tmp_path, 1)
    r_soil = atoms[atoms[:, 1] == 1, 2].max()
    lines = [l for l in out.splitlines() if l.startswith("fix neigh/single lone:")]
    # one line although the deck runs twice (before the block exists the fix changes nothing)
    assert len(lines) == 1, out[-2000:]
    m = re.search(r"largest pair cutoff (\S+) instead of (\S+) \(neighbour cutoff (\S+) with the skin\); "
                  r"the pairs of 1 listed atom\(s\) found directly within (\S+), ghost cutoff (\S+)", lines[0])
    assert m, lines[0]
    after, before, neigh, reach, ghost = (float(v) for v in m.groups())
    # the bins are the soil's, 2 r_max, instead of the block with itself, 2 R;
    # the block's own pairs reach R + r_max + skin; the ghosts stay as they were
    assert after == pytest.approx(2 * r_soil, rel=1e-5), lines[0]
    assert before == pytest.approx(2 * BLOCK_R, rel=1e-5), lines[0]
    assert neigh == pytest.approx(after + SKIN, rel=1e-5), lines[0]
    assert reach == pytest.approx(BLOCK_R + r_soil + SKIN, rel=1e-5), lines[0]
    assert ghost == pytest.approx(before + SKIN, rel=1e-5), lines[0]
    assert "neigh/single" not in without[0]


@pytest.mark.parametrize("ranks", [1, 2])
def test_same_contacts_as_without_it(tiny_bed, tmp_path, without, ranks):
    _, rows, atoms = _run(tiny_bed, tmp_path, 1, ranks)
    _, rows0, atoms0 = without
    assert rows.shape == rows0.shape == (NSTEPS, 7)
    # the block is in contact for most of the run
    assert (rows0[:, 5] != 0).sum() > NSTEPS // 2
    # forces (N) and slab load to round-off of the largest, every step; a
    # missed contact would be a jump of its whole force
    for col in (3, 4, 5, 6):
        scale = np.abs(rows0[:, col]).max()
        np.testing.assert_allclose(rows[:, col], rows0[:, col], rtol=0, atol=1e-10 * scale)
    np.testing.assert_allclose(rows[:, 1:3], rows0[:, 1:3], rtol=0, atol=1e-12)
    # every atom at the end: positions (m) and velocities (m/s)
    np.testing.assert_array_equal(atoms[:, :3], atoms0[:, :3])
    np.testing.assert_allclose(atoms[:, 3:6], atoms0[:, 3:6], rtol=0, atol=1e-12)
    np.testing.assert_allclose(atoms[:, 6:9], atoms0[:, 6:9], rtol=0, atol=1e-9)
    if ranks == 1:
        # the lists are built in another order: not bit for bit
        assert (rows[:, 5] != rows0[:, 5]).sum() > NSTEPS // 4


# what each refusal gets, on the tiny bed (types 1 soil, 2 block, 3 slab, 4 side walls)
FIX = "fix n all neigh/single"
BAD = [
    (FIX, "needs at least one atom type (1 to 4)"),
    (f"{FIX} 5", "TYPE must be an atom type from 1 to 4; got '5'"),
    (f"{FIX} two", "TYPE must be an atom type from 1 to 4; got 'two'"),
    (f"{FIX} 2 3 2", "type 2 is given twice"),
    (f"{FIX} 1", "the listed types hold 310 of 310 atoms; list only the types of a large body"),
    ("newton on off\npair_style gran model hooke/stiffness tangential no_history\npair_coeff * *\n"
     f"{FIX} 2", "needs 'newton off'"),
    (f"neighbor 0.01 multi\n{FIX} 2", "needs 'neighbor SKIN bin' or 'nsq'"),
    ("fix plate all mesh/surface file plate.stl type 3\n"
     "fix wm all wall/gran model hooke/stiffness tangential history mesh n_meshes 1 meshes plate\n"
     f"{FIX} 2", "not with mesh walls (fix"),
]

PLATE = """solid plate
 facet normal 0 0 1
  outer loop
   vertex -0.3 -0.3 0.02
   vertex 0.3 -0.3 0.02
   vertex 0.0 0.3 0.02
  endloop
 endfacet
endsolid plate
"""


@pytest.mark.parametrize("lines, words", BAD)
def test_bad_arguments(tiny_bed, tmp_path, lines, words):
    (tmp_path / "plate.stl").write_text(PLATE)
    rc, out = run_on_tiny_bed(tiny_bed, tmp_path, lines, "atoms")
    assert rc != 0 and "ERROR: Fix neigh/single n" in out and words in out, out[-1500:]


def _two_spheres(tmp_path, name, fix, ranks, bnd, box, big_x, small_x):
    """Forces (N, per atom ID) at a run 0 of a small sphere (ID 1, type 1,
    r = 0.05 m) overlapping a big one (ID 2, type 2, R = 0.3 m)."""
    body = f"""variable inputs index {REPO / 'inputs'}
include ${{inputs}}/defaults.lmp
variable bnd index "{bnd}"
include ${{inputs}}/lib/setup.lmp
region box block {box} units box
create_box 4 box
include ${{inputs}}/lib/derived.lmp
include ${{inputs}}/lib/contact.lmp
create_atoms 1 single {small_x} 0 0 units box
create_atoms 2 single {big_x} 0 0 units box
set type 1 diameter 0.1 density 2500
set type 2 diameter 0.6 density 2500
{fix}
run 0
write_dump all custom forces.txt id fx fy fz modify sort id format "%d %.17g %.17g %.17g"
"""
    out = tmp_path / name
    out.mkdir()
    p = run_deck(out, body, ranks=ranks)
    return p.stdout, np.loadtxt(out / "forces.txt", skiprows=9)


def test_a_pair_across_ranks_beyond_the_soil_ghost_cutoff(tmp_path):
    """On 2 ranks split at x = 0, the big sphere (on the split) touches the
    small one 0.3 m away on the other rank. LIGGGHTS sends an atom as a
    ghost within the ghost cutoff plus its own radius: without the fix's
    ghost cutoff (the soil's 0.1 m + skin + 0.05 m) the big sphere's rank
    would not hold the small sphere, and would miss the force on the big
    one."""
    args = dict(bnd="f f f", box="-1 1 -0.5 0.5 -0.5 0.5", big_x=0.01, small_x=-0.3)
    _, f0 = _two_spheres(tmp_path, "without", "", 1, **args)
    out, f = _two_spheres(tmp_path, "with", "fix n all neigh/single 2", 2, **args)
    assert "2 by 1 by 1 MPI processor grid" in out, out[-2000:]
    assert f0[0, 1] < -1e4 and f0[1, 1] > 1e4, f0   # the overlap pushes them apart
    np.testing.assert_allclose(f, f0, rtol=1e-12, atol=1e-9)


def test_a_periodic_box_with_the_big_sphere_on_its_images(tmp_path):
    """Periodic in x and 0.4 m long: the big sphere (0.6 m across) overlaps
    its own images and the small sphere's; the direct pass finds the same
    pairs as LIGGGHTS' bins."""
    args = dict(bnd="p f f", box="-0.2 0.2 -0.5 0.5 -0.5 0.5", big_x=0.07, small_x=-0.12)
    _, f0 = _two_spheres(tmp_path, "without", "", 1, **args)
    _, f = _two_spheres(tmp_path, "with", "fix n all neigh/single 2", 1, **args)
    assert np.abs(f0[:, 1]).min() > 1e4, f0
    np.testing.assert_allclose(f, f0, rtol=1e-12, atol=1e-9)
