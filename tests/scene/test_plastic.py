"""Plastic contacts (plastic_ratio, pair gran/lean, docs/scene.md "Plastic
contacts"): the exact restitution of a head-on collision, the energy it
takes booked in compute energy/budget, a drop whose budget closes with it,
restart from the plastic bed, and the refusals."""

import json
import math
import subprocess

import pytest

from conftest import (LMP, POUR_INSERT, POUR_SETUP, REPO, RUN_CALIBRATION, RUN_CASE, TINY_BED, TINY_DROP,
                      run_case, run_deck)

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


def test_a_contact_that_comes_apart_starts_anew(tmp_path):
    """With R = 4 the pair parts at 0.25 m/s each; 2.8 ms later, 1.4 mm
    apart (still neighbours, their contact history kept), both are sent back
    at 0.25 m/s. A new contact loads from zero overlap, so it too parts at
    1 / sqrt(R) of its approach speed; one that kept the first contact's
    largest overlap would carry no force below its residual overlap and let
    the spheres through. (LIGGGHTS also clears the history of a pair apart:
    with the kernel's own reset taken out this still passes, even with no
    neighbour-list rebuild between the collisions.)"""
    body = HEAD_ON.format(inputs=REPO / "inputs", ratio=4).replace(
        "run 40000\n",
        "run 24000\nvelocity a set 0.25 0 0\nvelocity b set -0.25 0 0\nrun 20000\n")
    d = tmp_path / "twice"
    d.mkdir()
    p = run_deck(d, body)
    line = next(l for l in p.stdout.splitlines() if l.startswith("RESULT"))
    assert float(line.split()[1]) == pytest.approx(0.5 / 2, rel=1e-4)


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


# A pour of 5 and 7 cm spheres between the five walls, with compute pressure
# on every thermo step (the triaxial test's stresses are its virial).
POUR = """variable inputs index {inputs}
variable L index 0.6
{pre}
{setup}
{prop}
include ${{inputs}}/lib/contact.lmp
include ${{inputs}}/lib/walls.lmp
fix grav  all gravity 9.81 vector 0 0 -1
fix integ all nve/sphere
timestep 4e-5
{insert}
compute T all temp
compute P all pressure T
thermo_style custom step atoms c_P[1] c_P[2] c_P[3]
thermo_modify format float %.17g
thermo 500
run 6000
dump d all custom 1 state.txt id x y z vx vy vz fx fy fz
dump_modify d sort id format "%d %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g"
run 0
"""


def test_virial_of_the_plastic_kernel_is_the_stock_one(tmp_path):
    """compute pressure with plastic contacts: the lean kernel tallies the
    virial itself. With every ratio 1 its contacts are elastic, so the
    pressure of each thermo step and the final state are those of the
    elastic pour (whose virial steps run the stock kernel) to the last bit;
    with ratio 3 the pour runs (no refusal) and its pressure differs. (The
    deck's plastic_ratio must be above 1 to define the property; the ratio-1
    pour defines it itself.)"""
    out = {}
    ones = "fix m_k2 all property/global unloadingStiffnessRatio peratomtypepair 4" + " 1" * 16
    for name, pre, prop in (("stock", "", ""), ("ratio1", "", ones), ("ratio3", "variable plastic_ratio index 3", "")):
        d = tmp_path / name
        d.mkdir()
        p = run_deck(d, POUR.format(inputs=REPO / "inputs", pre=pre, prop=prop, setup=POUR_SETUP,
                                    insert=POUR_INSERT))
        # the rows of the pressure's thermo (the default thermo before it has the CPU time)
        rows = [l.split() for l in p.stdout.split("P[3]", 1)[1].splitlines()
                if l.strip() and l.split()[0].isdigit() and len(l.split()) == 5]
        out[name] = (rows, (d / "state.txt").read_text(), p.stdout)
    assert "plastic contacts" in out["ratio3"][2] and "plastic contacts" not in out["stock"][2]
    assert len(out["stock"][0]) >= 12
    assert any(float(r[4]) != 0.0 for r in out["stock"][0])   # a virial, not zeros
    assert out["ratio1"][0] == out["stock"][0]
    assert out["ratio1"][1] == out["stock"][1]
    assert "plastic contacts: unloading stiffness up to 1 x kn" in out["ratio1"][2]
    assert out["ratio3"][0] != out["stock"][0]


def test_calibration_of_a_plastic_soil_converges(tmp_path):
    """The triaxial test with plastic contacts: the servo adapts its gain (a
    fixed one, tuned to the loading stiffness, overshot on every unloading
    and never reached cal_p0), the virial is the lean kernel's, and the
    modulus comes out."""
    out = tmp_path / "cal"
    env = dict(__import__("os").environ, LIGGGHTS_PFC=str(LMP))
    p = subprocess.run([str(RUN_CALIBRATION), str(out), "plastic_ratio=3", "cal_size=0.6", "cal_strain=2e-4",
                        "cal_p0=1e4", "cal_dt_fraction=0.2"], env=env, capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr[-3000:]
    cal = json.loads((out / "calibration.json").read_text())
    assert cal["plastic_ratio"] == 3
    assert cal["E_Pa"] > 0 and math.isfinite(cal["E_Pa"])
