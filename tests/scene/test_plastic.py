"""Plastic contacts (plastic_ratio, pair gran/lean, docs/scene.md "Plastic
contacts"): the exact restitution of a head-on collision, the energy it
takes booked in compute energy/budget, a drop whose budget closes with it,
restart from the plastic bed, and the refusals."""

import json
import math
import subprocess

import pytest

from conftest import REPO, RUN_CASE, TINY_BED, TINY_DROP, run_case, run_deck

# the tiny drop, 0.3 s of it
SHORT_DROP = [a for a in TINY_DROP if not a.startswith("t_max=")] + ["t_max=0.3", "vtk=0"]

# Two soil spheres (r = 5 cm) meet head on at 1 m/s, no gravity, no walls.
# A linear hysteretic spring gives them back the relative speed times
# 1 / sqrt(ratio); what is not given back is the plastic work.
HEAD_ON = """variable inputs index {inputs}
variable plastic_ratio index {ratio}
include ${{inputs}}/defaults.lmp
include ${{inputs}}/lib/setup.lmp
include ${{inputs}}/lib/derived.lmp
region box block -0.3 0.3 -0.3 0.3 -0.3 0.3 units box
create_box ${{ntypes}} box
neighbor 0.01 bin
neigh_modify delay 0
include ${{inputs}}/lib/contact.lmp
fix integ all nve/sphere
timestep 1e-6
create_atoms 1 single -0.06 0 0 units box
create_atoms 1 single 0.06 0 0 units box
set atom * diameter 0.1
set atom * density 2650
group a id 1
group b id 2
velocity a set 0.5 0 0
velocity b set -0.5 0 0
compute eb all energy/budget gravity 0
thermo_style custom step c_eb[5] c_eb[10]
thermo 10000
run 40000
variable vrel equal vx[2]-vx[1]
print "RESULT $(v_vrel) $(c_eb[5]) $(c_eb[10]) $(mass[1])"
"""


def head_on(tmp_path, ratio, ranks=1):
    d = tmp_path / f"r{ratio}_np{ranks}"
    d.mkdir()
    p = run_deck(d, HEAD_ON.format(inputs=REPO / "inputs", ratio=ratio), ranks=ranks)
    line = next(l for l in p.stdout.splitlines() if l.startswith("RESULT"))
    vrel, ke, wp, m = (float(x) for x in line.split()[1:])
    return vrel, ke, wp, m, p.stdout


@pytest.mark.parametrize("ratio", [1, 4, 9])
def test_head_on_restitution_and_plastic_work(tmp_path, ratio):
    """Relative speed after / before = 1 / sqrt(ratio) to 1e-5; the kinetic
    energy left plus the plastic work (c_eb's last element) is the kinetic
    energy before to 1e-5 (the step's own error, 1.3e-6 here, as for the
    elastic spring), and the work is 1/2 m_eff v^2 (1 - 1/ratio).
    ratio 1 is elastic: no plastic history, no work."""
    vrel, ke, wp, m, out = head_on(tmp_path, ratio)
    e = 1.0 / math.sqrt(ratio)
    assert vrel == pytest.approx(e, rel=1e-5)          # apart at +e m/s after meeting at -1 m/s
    ke0 = 2 * 0.5 * m * 0.5 ** 2
    assert ke + wp == pytest.approx(ke0, rel=1e-5)
    assert wp == pytest.approx(0.5 * (m / 2) * 1.0 ** 2 * (1 - 1 / ratio), rel=1e-5)
    assert ("plastic contacts" in out) == (ratio > 1)


def test_two_ranks_count_a_contact_across_them_once(tmp_path):
    """On two ranks the spheres are on either side of the split (x = 0): the
    pair is computed on both, its plastic work counted on one."""
    one = head_on(tmp_path, 4)
    two = head_on(tmp_path, 4, ranks=2)
    assert two[2] == pytest.approx(one[2], rel=1e-12)
    assert two[0] == pytest.approx(one[0], rel=1e-12)


def test_drop_budget_closes_with_plastic_work(tmp_path, cache, tiny):
    """The tiny drop on a plastic bed (built with the plastic contacts, read
    back from its restart file by the drop): the energies carry e_plastic,
    a share of the energy put in that the budget books, so its error stays
    at the elastic drop's level; without the column the residual would be
    that share. The critical step is that of the stiffer unloading spring:
    sqrt(max(3 Kn, 3.5 Kt) / max(Kn, 3.5 Kt)) = sqrt(15 / 8.75) times
    shorter with the seed's Kn = 5e6, Kt = 2.5e6 N/m between spheres."""
    out = tmp_path / "plastic"
    run_case(out, TINY_BED + SHORT_DROP + ["plastic_ratio=3"], cache)
    s = json.loads((out / "summary.json").read_text())
    meta = json.loads((out / "metadata.json").read_text())
    assert tiny.meta["dt_critical_s"] / meta["dt_critical_s"] == pytest.approx(math.sqrt(15 / 8.75), rel=1e-9)
    assert meta["parameters"]["plastic_ratio"] == 3
    header = (out / "raw" / "energies.txt").read_text().splitlines()[0]
    assert header.split()[-1] == "e_plastic[J]"
    share = s["energy_plastic_J"] / s["energy_input_J"]
    assert share > 0.05
    assert s["energy_balance_error"] < 1e-3 < share


def test_elastic_drop_has_no_plastic_column(tiny):
    """plastic_ratio = 1 (the default) writes the energies as before."""
    header = (tiny.path / "raw" / "energies.txt").read_text().splitlines()[0]
    assert "e_plastic" not in header
    assert "energy_plastic_J" not in json.loads((tiny.path / "summary.json").read_text())


@pytest.mark.parametrize("args, words", [
    (["plastic_ratio=3", "mu_roll=0.3"], ["plastic_ratio=3", "mu_roll", "rolling friction"]),
    (["plastic_ratio=3", "lean_pair=0"], ["plastic_ratio=3", "lean_pair=1"]),
    (["plastic_ratio=0.5"], ["plastic_ratio", ">= 1"]),
])
def test_refusals_name_the_argument(args, words):
    p = subprocess.run([str(RUN_CASE), "--check", *TINY_BED, *args], capture_output=True, text=True)
    assert p.returncode != 0
    for w in words:
        assert w in p.stderr, p.stderr[-2000:]


def test_pair_style_refuses_plastic_with_rolling_friction(tmp_path):
    """A deck that bypasses contact.lmp's checks gets the pair style's own
    error, naming the property and what the lean kernel does not compute."""
    body = HEAD_ON.format(inputs=REPO / "inputs", ratio=4).replace(
        "include ${inputs}/lib/contact.lmp",
        "include ${inputs}/lib/contact.lmp\n"
        "fix m_mur all property/global coefficientRollingFriction peratomtypepair ${ntypes} "
        "0.3 0.3 0.3 0.3  0.3 0.3 0.3 0.3  0.3 0.3 0.3 0.3  0.3 0.3 0.3 0.3\n"
        "pair_style gran/lean model hooke/stiffness tangential history rolling_friction epsd2\n"
        "pair_coeff * *")
    p = run_deck(tmp_path, body, check=False)
    assert p.returncode != 0
    assert "unloadingStiffnessRatio" in p.stdout and "rolling_friction epsd2" in p.stdout, p.stdout[-2000:]
