"""fix neigh/single (docs/fix_neigh_single.md) on the tiny bed
(tests/scene/decks/neigh_single.lmp): the largest pair cutoff it reports
against the radii of the bed and the block; the same contacts and forces as
without it, on 1 and 2 MPI ranks (the 2-rank split runs through the block);
that it changes the order of the neighbour lists (else it would do nothing);
each refusal's own message."""

import re
import subprocess

import numpy as np
import pytest

from conftest import LMP, REPO, lmp_command, run_on_tiny_bed

DECK = REPO / "tests" / "scene" / "decks" / "neigh_single.lmp"
BLOCK_R = 0.15           # the deck's block
SKIN = 0.5 * 0.04        # its neighbour skin, 0.5 r_min
NSTEPS = 300


def _run(bed, out, single, ranks=1):
    out.mkdir(parents=True, exist_ok=True)
    cmd = lmp_command(ranks) + ["-in", str(DECK), "-var", "inputs", str(REPO / "inputs"), "-var", "bed", bed,
                                "-var", "out", str(out), "-var", "L", "0.8", "-var", "single", str(single),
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
    m = re.search(r"largest pair cutoff (\S+) instead of (\S+) \(neighbour cutoff (\S+) with the skin\)", lines[0])
    assert m, lines[0]
    after, before, neigh = (float(v) for v in m.groups())
    # the block's pairs with the soil, R + r_max, instead of the block with itself, 2 R
    assert after == pytest.approx(BLOCK_R + r_soil, rel=1e-5), lines[0]
    assert before == pytest.approx(2 * BLOCK_R, rel=1e-5), lines[0]
    assert neigh == pytest.approx(after + SKIN, rel=1e-5), lines[0]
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
    (f"{FIX} 1", "type 1 has 310 atoms; only a type with at most one atom"),
    ("run 0 post no\ncreate_atoms 2 single 0 0 0.8 units box\ncreate_atoms 2 single 0 0 1.2 units box\n"
     f"set type 2 diameter 0.3\n{FIX} 2", "type 2 has 2 atoms"),
    ("fix pts all particletemplate/sphere 15485863 atom_type 2 density constant 2500 radius constant 0.05\n"
     "fix pdd all particledistribution/discrete 32452843 1 pts 1.0\n"
     "region ins block -0.3 0.3 -0.3 0.3 0.8 1.0 units box\n"
     "fix ins all insert/pack seed 49979687 distributiontemplate pdd insert_every once "
     "overlapcheck yes all_in yes particles_in_region 1 region ins\n"
     f"{FIX} 2", "may insert atoms of type 2"),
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


def test_refuses_a_periodic_box_shorter_than_the_self_cutoff(tmp_path):
    """The single atom would touch its own image across x."""
    deck = tmp_path / "periodic.lmp"
    deck.write_text(f"""variable inputs index {REPO / 'inputs'}
include ${{inputs}}/defaults.lmp
variable bnd index "p f f"
include ${{inputs}}/lib/setup.lmp
region box block -0.1 0.1 -1 1 -1 1 units box
create_box 4 box
include ${{inputs}}/lib/derived.lmp
include ${{inputs}}/lib/contact.lmp
create_atoms 1 single 0 0 0.6 units box
create_atoms 2 single 0 0 0 units box
set type 1 diameter 0.08 density 2500
set type 2 diameter 0.3 density 2500
fix n all neigh/single 2
run 0
""")
    p = subprocess.run([str(LMP), "-in", str(deck), "-log", "none"], capture_output=True, text=True,
                       errors="replace", timeout=120, cwd=tmp_path)
    out = p.stdout + p.stderr
    assert p.returncode != 0 and "ERROR: Fix neigh/single n: the box is periodic in x and 0.2 long" in out \
        and "type 2's self cutoff 0.3" in out, out[-1500:]
