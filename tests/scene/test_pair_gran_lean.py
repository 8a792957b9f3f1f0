"""pair_style gran/lean (docs/pair_gran_lean.md) against LIGGGHTS' own
pair_style gran: the same forces bit for bit, so the same bytes in every
output, on the bed, the drop and a pour with viscous contact damping, on one
and on two ranks; and the stock kernel where the lean one does not apply,
said on the screen. lean_pair=0 runs the stock style (inputs/lib/contact.lmp)."""

import json

import pytest

from conftest import POUR_INSERT, POUR_SETUP, REPO, run_deck, runs_with_and_without

LEAN = "pair gran/lean: the lean kernel (hooke/stiffness, tangential history)"


def test_bed_and_drop_are_the_stock_ones_bit_for_bit(tmp_path):
    """The tiny bed built and a drop on it (impact, Coulomb sliding, walls,
    the block's pairs added by neigh/single, the sink's longer step) with
    each pair style: identical bed.restart, time series, sensors and slab
    maps. About 15 s."""
    out, screens = runs_with_and_without(tmp_path, "lean_pair")
    assert LEAN in screens[1] and "pair gran/lean" not in screens[0]
    meta = json.loads((out[1] / "metadata.json").read_text())
    assert meta["sink"] is not None      # the drop went on at the sink's step too


POUR = """variable inputs index {inputs}
variable L index 0.6
variable lean_pair index {lean}
{setup}
include ${{inputs}}/lib/contact.lmp
# viscous damping in the contacts (the seed has none): the kernel's gamma terms
fix m_gn all property/global gamman peratomtypepair ${{ntypes}} 40 40 40 40  40 40 40 40  40 40 40 40  40 40 40 40
fix m_gt all property/global gammat peratomtypepair ${{ntypes}} 20 20 20 20  20 20 20 20  20 20 20 20  20 20 20 20
include ${{inputs}}/lib/walls.lmp
fix grav  all gravity 9.81 vector 0 0 -1
fix integ all nve/sphere
timestep 4e-5
{insert}
velocity all set 0.3 -0.2 -1.0 sum yes
run 10000
dump d all custom 1 state.txt id x y z vx vy vz omegax omegay omegaz fx fy fz
dump_modify d sort id format "%d %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g"
run 0
"""


@pytest.mark.parametrize("ranks", [1, 2])
def test_pour_with_viscous_damping_bit_for_bit(tmp_path, ranks):
    """A pour of 5 and 7 cm spheres between the five walls with normal and
    tangential viscous damping in the contacts, 0.4 s: positions,
    velocities, spins and forces the same bytes with either style, on one
    and on two ranks (ghost pairs)."""
    state = {}
    for lean in (0, 1):
        d = tmp_path / f"lean{lean}"
        d.mkdir()
        deck = POUR.format(inputs=REPO / "inputs", lean=lean, setup=POUR_SETUP, insert=POUR_INSERT)
        p = run_deck(d, deck, ranks=ranks)
        assert (LEAN in p.stdout) == (lean == 1), p.stdout[-2000:]
        state[lean] = (d / "state.txt").read_text()
    assert state[0] == state[1]
    rows = [l for l in state[1].splitlines()[9:] if l.strip()]
    assert len(rows) > 100                       # a pour, not an empty box
    landed = sum(float(l.split()[3]) < 0.1 for l in rows)
    assert landed > 20                           # on the slab and on each other: contacts


def test_the_stock_kernel_runs_where_the_lean_one_does_not_apply(tmp_path):
    """Rolling resistance (a model the lean kernel does not compute): the
    style runs pair gran's own kernel and says so, naming the words."""
    deck = POUR.format(inputs=REPO / "inputs", lean=1, setup=POUR_SETUP, insert=POUR_INSERT).replace(
        "include ${inputs}/defaults.lmp", "variable mu_roll index 0.2\ninclude ${inputs}/defaults.lmp")
    deck = deck.replace("run 10000", "run 10")
    p = run_deck(tmp_path, deck)
    assert "pair gran/lean: the stock kernel of pair gran (the model's words 'rolling_friction epsd2')" in p.stdout, \
        p.stdout[-2000:]
    assert LEAN not in p.stdout
