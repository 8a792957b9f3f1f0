"""fix wall/gran/lean (docs/fix_wall_gran_lean.md) against LIGGGHTS' own
fix wall/gran: the same forces bit for bit, so the same bytes in every
output, on the bed, the drop and a pour with viscous contact damping and
wall friction, on one and on two ranks, continued over a restart file; the
stock code where the lean one does not apply, said on the screen; and a
mutant kernel (one term computed another way) that the comparison catches.
lean_wall=0 runs the stock style (inputs/lib/walls.lmp)."""

import os
import subprocess
from pathlib import Path

import pytest

from conftest import LMP, POUR_INSERT, REPO, run_deck, runs_with_and_without, same_bytes

LEAN = "fix wall/gran/lean wz: the lean kernel (plane, hooke/stiffness, tangential history)"
# the kernel built with one term computed another way (tests/CMakeLists.txt)
MUTANT = Path(os.environ.get("ROCKSHED_WALL_MUTANT", LMP.parent / "tests" / "liggghts-pfc-wallmutant"))


def first_difference(a, b):
    """'' if the texts A and B are equal, else their first differing lines
    (a short message: pytest's own diff of two long texts takes minutes)."""
    if a == b:
        return ""
    la, lb = a.splitlines(), b.splitlines()
    for k, (x, y) in enumerate(zip(la, lb)):
        if x != y:
            return f"line {k + 1}:\n  {x[:300]}\n  {y[:300]}"
    return f"{len(la)} lines against {len(lb)}"


def test_bed_and_drop_are_the_stock_ones_bit_for_bit(tmp_path):
    """The tiny bed built and a drop on it (settling against the five
    walls, the impact, the sink's longer step) with each wall style:
    identical bed.restart (positions, velocities and the walls' contact
    history), time series (the energy budget's wall springs among them),
    sensors and slab maps (the slab's stored wall forces). About 15 s."""
    _, screens = runs_with_and_without(tmp_path, "lean_wall")
    assert LEAN in screens[1] and "wall/gran/lean" not in screens[0]


# A pour between the five walls of walls.lmp with viscous damping in every
# contact (the walls' too: the kernel's gamma terms) and friction on the
# slab, so that spheres stick and slide on it; then the state to the last
# bit: atoms, the walls' stored forces and contact histories, and the
# energy budget's wall springs at every 50th step.
POUR = """variable inputs index {inputs}
variable L index 0.6
variable lean_wall index {lean}
variable mu_side index 0.3
include ${{inputs}}/defaults.lmp
include ${{inputs}}/lib/setup.lmp
include ${{inputs}}/lib/derived.lmp
{box}
neighbor 0.01 bin
neigh_modify delay 0
include ${{inputs}}/lib/contact.lmp
fix m_gn all property/global gamman peratomtypepair ${{ntypes}} 40 40 40 40  40 40 40 40  40 40 40 40  40 40 40 40
fix m_gt all property/global gammat peratomtypepair ${{ntypes}} 20 20 20 20  20 20 20 20  20 20 20 20  20 20 20 20
include ${{inputs}}/lib/walls.lmp
fix grav  all gravity 9.81 vector 0 0 -1
fix integ all nve/sphere
timestep 4e-5
{start}
compute eb all energy/budget gravity 9.81 walls wz wx1 wx2 wy1 wy2
variable ew_n equal c_eb[3]
variable ew_t equal c_eb[4]
fix ebp all print 50 "$(step) $(v_ew_n) $(v_ew_t)" file {tag}.budget screen no
dump d all custom 200 {tag}.state id x y z vx vy vz omegax omegay omegaz fx fy fz tqx tqy tqz &
  f_force_wz[1] f_force_wz[2] f_force_wz[3] f_force_wx2[1] f_force_wy1[2] &
  f_history_wz[1] f_history_wz[2] f_history_wz[3] f_history_wx2[2] f_history_wx2[3] f_history_wy1[1]
dump_modify d sort id format "%d{fmt}"
run {steps}
{end}
"""
NEW_BOX = """region box block -${half_L} ${half_L} -${half_L} ${half_L} -0.04 0.6 units box
create_box ${ntypes} box"""
INSERT = POUR_INSERT + "\nvelocity all set 0.6 -0.4 -1.0 sum yes"


def deck(lean, steps, box=NEW_BOX, start=INSERT, end="", tag="pour"):
    return POUR.format(inputs=REPO / "inputs", lean=lean, box=box, start=start, end=end, steps=steps, tag=tag,
                       fmt=" %.17g" * 26)


def pour(tmp_path, lean, steps=16000, ranks=1, exe=None, tag="pour", **parts):
    """The deck run in tmp_path (a new folder); its state and budget rows."""
    tmp_path.mkdir()
    body = deck(lean, steps, tag=tag, **parts)
    p = run_deck(tmp_path, body, ranks=ranks, name=f"in.{tag}.lmp") if exe is None else run_exe(exe, tmp_path, body, tag)
    assert (LEAN in p.stdout) == (lean == 1), p.stdout[-2000:]
    return (tmp_path / f"{tag}.state").read_text(), (tmp_path / f"{tag}.budget").read_text()


def run_exe(exe, tmp_path, body, tag):
    deck = tmp_path / f"in.{tag}.lmp"
    deck.write_text(body)
    p = subprocess.run([str(exe), "-in", str(deck), "-log", "none", "-echo", "none"], capture_output=True,
                       text=True, errors="replace", timeout=300, cwd=tmp_path)
    assert p.returncode == 0, p.stdout[-2000:]
    return p


def touching(state):
    """Over the dumped steps: sphere-steps, those with a slab force, with a
    shear spring on the slab, with one on a side wall (x = L/2, y = -L/2)."""
    rows = [l.split() for l in state.splitlines() if len(l.split()) == 27]
    loaded = sum(float(r[18]) > 0.0 for r in rows)
    sheared = sum(float(r[21]) != 0.0 or float(r[22]) != 0.0 for r in rows)
    sides = sum(float(r[24]) != 0.0 or float(r[26]) != 0.0 for r in rows)
    return len(rows), loaded, sheared, sides


@pytest.mark.parametrize("ranks", [1, 2])
def test_pour_bit_for_bit(tmp_path, ranks):
    """The pour, 0.64 s: positions, velocities, spins, forces, torques, the
    walls' stored forces and shear histories every 200 steps and the energy
    budget's wall springs every 50 the same bytes with either wall style, on
    one and on two ranks; and the walls did work (contacts on the slab and
    on the side walls, shear springs in them)."""
    got = {lean: pour(tmp_path / f"l{lean}", lean, ranks=ranks) for lean in (0, 1)}
    for part in (0, 1):
        diff = first_difference(got[0][part], got[1][part])
        assert not diff, ("state", "budget")[part] + ": " + diff
    n, loaded, sheared, sides = touching(got[1][0])
    assert n > 4000 and loaded > 200 and sheared > 200 and sides > 50, (n, loaded, sheared, sides)
    budget = [l.split() for l in got[1][1].splitlines() if l.strip() and not l.startswith("#")]
    assert len(budget) > 100 and float(budget[-1][1]) > 0 and float(budget[-1][2]) > 0, budget[-3:]


def test_restart_continues_bit_for_bit(tmp_path):
    """8000 steps, write_restart, a new process reads the file and makes
    8000 more: the lean walls continue their contact history from the file
    as the stock ones do (the same bytes of the second run's trajectory and
    wall springs, the file of either style read by either; the two files
    the same bytes)."""
    files = {}
    for lean in (0, 1):
        d = tmp_path / f"w{lean}"
        pour(d, lean, steps=8000, end=f"write_restart {d}/half.restart", tag="half")
        files[lean] = d / "half.restart"
    assert same_bytes(files[0], files[1])
    states = {}
    for wrote in (0, 1):
        for lean in (0, 1):
            states[wrote, lean] = pour(tmp_path / f"r{wrote}{lean}", lean, steps=8000,
                                       box=f"read_restart {files[wrote]}", start="", tag="second")
    for key in ((0, 1), (1, 0), (1, 1)):
        for part in (0, 1):
            diff = first_difference(states[0, 0][part], states[key][part])
            assert not diff, f"file of lean_wall={key[0]} read with lean_wall={key[1]}: " + diff
    n, loaded, sheared, sides = touching(states[1, 1][0])
    assert loaded > 100 and sheared > 100 and sides > 20, (n, loaded, sheared, sides)


def test_the_stock_code_runs_where_the_lean_one_does_not_apply(tmp_path):
    """Rolling resistance (a model the lean kernel does not compute): the
    style runs fix wall/gran's own code and says so, naming the words; fix
    rolling/work takes its walls as fix wall/gran walls."""
    body = deck(1, 10, tag="roll").replace(
        "include ${inputs}/defaults.lmp", "variable mu_roll index 0.2\ninclude ${inputs}/defaults.lmp").replace(
        "compute eb all", "fix rw all rolling/work walls wz wx1 wx2 wy1 wy2\ncompute eb all")
    p = run_deck(tmp_path, body)
    assert ("fix wall/gran/lean wz: the stock code of fix wall/gran (the model's words "
            "'rolling_friction epsd2')") in p.stdout, p.stdout[-2000:]
    assert LEAN not in p.stdout


def test_a_mutant_kernel_is_caught(tmp_path):
    """Negative control: the kernel storing the wall force it computed
    instead of what the atom's force gained, as the stock code books it
    (the two differ in the last bits; tests/CMakeLists.txt builds it),
    gives other bytes than the stock walls, which the comparison of
    test_pour_bit_for_bit would have reported."""
    if not MUTANT.exists():
        pytest.fail(f"mutant driver {MUTANT} not found: build the tests (cmake --build build) or set "
                    "ROCKSHED_WALL_MUTANT", pytrace=False)
    stock = pour(tmp_path / "stock", 0, steps=2000)
    mutant = pour(tmp_path / "mutant", 1, steps=2000, exe=MUTANT)
    assert first_difference(stock[0], mutant[0])


def test_a_bad_argument_is_refused_naming_it(tmp_path):
    """The arguments are fix wall/gran's, checked by it: a wall type outside
    the box's types stops the run with an error naming the fix and the
    keyword."""
    body = deck(1, 10).replace("fix grav", "fix wbad all wall/gran/lean model hooke/stiffness tangential history "
                                           "primitive type 9 zplane 0.5\nfix grav")
    p = run_deck(tmp_path, body, check=False)
    assert p.returncode != 0
    err = next((l for l in p.stdout.splitlines() if l.startswith("ERROR")), "")
    assert err.startswith("ERROR: Fix wall/gran/lean (id wbad): 1 <= type <= max type"), p.stdout[-1500:]
