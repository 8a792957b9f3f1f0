"""The plate-load test (scripts/run_platetest.sh, inputs/platetest.lmp;
docs/platetest.md) against an exact result and against the equilibrium of
the tiny bed, its moduli recomputed from the raw file by hand.

1. One sphere on the slab under the plate: two linear contacts in series
   (plate-sphere and sphere-slab, both Kn_sw = kn kn_wall / (kn + kn_wall)),
   so the plate settles by 2 dF / Kn_sw and, exactly,
       M_E = D dp / ds = D Kn_sw / (2 A),   A = pi D^2 / 4,
   E_v = 0.75 M_E (DIN's fit of a straight line). This checks the servo
   (the level is held at its force), the plate's area and the settlement.
2. The tiny bed (conftest.TINY_BED) through run_platetest.sh: M_E1 and M_E2
   recomputed here from raw/platetest_levels.txt with nothing of
   rockshed.platetest; at every held level the slab carries the soil's
   weight plus the plate force (the side walls are frictionless, so that
   is vertical equilibrium of the soil at rest), and the first loading
   settles at every step.
"""

import json
import math
import os
import subprocess

import numpy as np
import pytest

from conftest import LMP, REPO, TINY_BED

from rockshed import params as P
from rockshed import platetest as pt

RUN_PLATETEST = REPO / "scripts" / "run_platetest.sh"
INPUTS = REPO / "inputs"


def run_platetest(outdir, args, cache, timeout=600):
    env = dict(os.environ, ROCKSHED_BED_CACHE=str(cache), LIGGGHTS_PFC=str(LMP))
    return subprocess.run([str(RUN_PLATETEST), str(outdir), *args], env=env, capture_output=True, text=True,
                          timeout=timeout, cwd="/")


def levels_by_hand(path):
    """(stage, force, z) of each level, parsed here on its own."""
    lines = [l.split() for l in path.read_text().splitlines()]
    head = [f.split("[")[0] for f in lines[0][1:]]
    col = {n: i for i, n in enumerate(head)}
    return [(r[col["stage"]], float(r[col["plate_fz"]]), float(r[col["plate_z"]]), float(r[col["target_fz"]]),
             float(r[col["slab_fz"]]), float(r[col["ke_soil"]]), int(float(r[col["plate_contacts"]])))
            for r in lines[1:] if r]


def secant_by_hand(rows, stage, p_lo, p_hi, D):
    """D (p_hi - p_lo) / (s_hi - s_lo) at the levels of STAGE nearest P_LO and P_HI."""
    area = math.pi * D * D / 4.0
    z_seat = rows[0][2]
    pts = [(f / area, z_seat - z) for st, f, z, *_ in rows if st == stage]
    lo = min(pts, key=lambda q: abs(q[0] - p_lo))
    hi = min(pts, key=lambda q: abs(q[0] - p_hi))
    return D * (hi[0] - lo[0]) / (hi[1] - lo[1])


def one_sphere_test(d, extra=()):
    """The plate test of inputs/platetest.lmp on a bed of one sphere, in D."""
    args = ["-var", "inputs", str(INPUTS), "-var", "L", "0.8", "-var", "seed_psd", "32452867", *extra]
    (d / "one.lmp").write_text(f"""
include {INPUTS}/defaults.lmp
include {INPUTS}/lib/setup.lmp
include {INPUTS}/lib/derived.lmp
region box block -0.4 0.4 -0.4 0.4 -0.04 0.5 units box
create_box 4 box
create_atoms 1 single 0 0 0.05 units box
set atom 1 diameter 0.1 density 2650
write_restart {d}/one.restart
""")
    p = subprocess.run([str(LMP), "-in", str(d / "one.lmp"), "-log", "none", *args], capture_output=True,
                       text=True, cwd=d, timeout=120)
    assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-2000:]
    pt.write_plate_stl(d / "plate.stl", 0.3)
    return subprocess.run([str(LMP), "-in", str(INPUTS / "platetest.lmp"), "-var", "out", str(d),
                           "-var", "bed", str(d / "one.restart"), "-var", "plate", str(d / "plate.stl"),
                           "-log", "none", *args], capture_output=True, text=True, cwd=d, timeout=300)


@pytest.fixture(scope="module")
def single_sphere(tmp_path_factory):
    d = tmp_path_factory.mktemp("plate_one")
    p = one_sphere_test(d)
    assert p.returncode == 0 and "ROCKSHED-END" in p.stdout, p.stdout[-3000:] + p.stderr[-2000:]
    return d


def test_servo_settles_where_its_uncapped_gain_would_oscillate(tmp_path):
    # A 50 Pa seat is 3.5 N: at plate_v_max the servo's gain per step
    # vel_max dt K / F (K = Kn_sw / 2, the two springs) is about 4, above the
    # 2 where a proportional control stops converging; without the deck's
    # cap on vel_max the plate jumps in and out of contact every step and
    # the seat is never held (the failure of a 0.35 m bed at 250 Pa).
    v = P.case_parameters(P.parse_assignments(["L=0.8", "plate_p0=50"]))
    kn_sw = v["kn"] * v["kn"] * v["k_wall_ratio"] / (v["kn"] + v["kn"] * v["k_wall_ratio"])
    F_seat = 50 * math.pi * 0.3 ** 2 / 4
    p = one_sphere_test(tmp_path, ["-var", "plate_p0", "50"])
    assert p.returncode == 0 and "ROCKSHED-END" in p.stdout, p.stdout[-3000:] + p.stderr[-2000:]
    dt = float(p.stdout.split("dt = ")[1].split()[0])
    assert v["plate_v_max"] * dt * 0.5 * kn_sw / F_seat > 2      # the case is one the cap must rescue
    rows = levels_by_hand(tmp_path / "platetest_levels.txt")
    assert rows[0][0] == "seat" and abs(rows[0][1] - F_seat) <= v["plate_tol"] * F_seat
    exact = 0.3 * kn_sw / (2.0 * math.pi * 0.3 ** 2 / 4.0)
    assert secant_by_hand(rows, "load1", v["plate_p_lo"], v["plate_p_hi"], 0.3) == pytest.approx(exact, rel=1e-6)


def test_single_sphere_modulus_is_the_two_springs(single_sphere):
    v = P.case_parameters(P.parse_assignments(["L=0.8"]))
    kn_sw = v["kn"] * v["kn"] * v["k_wall_ratio"] / (v["kn"] + v["kn"] * v["k_wall_ratio"])
    D = v["plate_diameter"]
    exact = D * kn_sw / (2.0 * math.pi * D * D / 4.0)
    rows = levels_by_hand(single_sphere / "platetest_levels.txt")
    for st, f, z, target, *_, contacts in rows:
        assert abs(f - target) <= v["plate_tol"] * target, (st, f, target)
        assert contacts == 1, (st, contacts)
    for stage in ("load1", "load2"):
        # exact once the servo has converged (the held force is the target
        # to 1e-12 here); 1e-6 leaves room for the round-off of the positions
        me = secant_by_hand(rows, stage, v["plate_p_lo"], v["plate_p_hi"], D)
        assert me == pytest.approx(exact, rel=1e-6), (stage, me, exact)
    res = pt.moduli(pt.read_levels(single_sphere / "platetest_levels.txt"), v)
    assert res["ME1"] == pytest.approx(exact, rel=1e-6)
    assert res["ME2"] == pytest.approx(exact, rel=1e-6)
    assert res["Ev1"] == pytest.approx(0.75 * exact, rel=1e-6)
    assert res["Ev2"] == pytest.approx(0.75 * exact, rel=1e-6)
    # two springs keep no settlement: back at the seat's stress, the plate
    # is back at the seat's height (to the springs' 2 dF / Kn_sw of plate_tol)
    seat, back = rows[0], [r for r in rows if r[0] == "unload"][-1]
    assert abs(back[2] - seat[2]) <= 2 * abs(back[1] - seat[1]) / kn_sw + 1e-9


@pytest.fixture(scope="module")
def tiny_test(tmp_path_factory):
    cache = tmp_path_factory.mktemp("plate_beds")
    out = tmp_path_factory.mktemp("plate_tiny") / "t"
    p = run_platetest(out, TINY_BED, cache)
    failed = out / "FAILED"
    assert p.returncode == 0, p.stderr[-3000:] + (failed.read_text() if failed.exists() else "")
    return out, p


def test_tiny_bed_moduli_recomputed_by_hand(tiny_test):
    out, proc = tiny_test
    assert (out / "DONE").is_file() and (out / "figures" / "load_settlement.png").stat().st_size > 0
    s = json.loads((out / "summary.json").read_text())
    v = P.case_parameters(P.parse_assignments(TINY_BED))
    rows = levels_by_hand(out / "raw" / "platetest_levels.txt")
    D = s["plate_diameter_m"]
    assert D == v["plate_diameter"] and s["plate_load_range_Pa"] == [v["plate_p_lo"], v["plate_p_hi"]]
    for n, stage in ((1, "load1"), (2, "load2")):
        assert s[f"plate_modulus_ME{n}_Pa"] == pytest.approx(
            secant_by_hand(rows, stage, v["plate_p_lo"], v["plate_p_hi"], D), rel=1e-12)
    assert s["seed"] == int(v["seed"]) and s["git_commit"] and s["liggghts_version"]
    assert [lv["settlement_m"] for lv in s["levels"]] == pytest.approx([rows[0][2] - r[2] for r in rows], abs=1e-15)
    assert [lv["plate_contacts"] for lv in s["levels"]] == [r[-1] for r in rows]
    assert f"M_E1 = {s['plate_modulus_ME1_Pa'] / 1e6:.4g} MPa" in proc.stdout
    # the spheres on the plate over the secants' levels, and the warning when few
    lo, hi = v["plate_p_lo"], v["plate_p_hi"]
    few = [r[-1] for r in rows if r[0] in ("load1", "load2") and lo - 1e-6 <= r[3] / (math.pi * D * D / 4) <= hi + 1e-6]
    assert s["plate_contacts_in_range"] == [min(few), max(few)]
    assert ("the plate rested on" in proc.stderr) == (min(few) < 3), proc.stderr


def test_tiny_bed_is_in_equilibrium_at_every_level(tiny_test):
    out, _ = tiny_test
    s = json.loads((out / "summary.json").read_text())
    weight = s["bed"]["soil_weight_N"]
    rows = levels_by_hand(out / "raw" / "platetest_levels.txt")
    v = P.case_parameters(P.parse_assignments(TINY_BED))
    for st, f, z, target, slab, ke, contacts in rows:
        assert abs(f - target) <= v["plate_tol"] * target
        assert contacts >= 1
        # the soil at rest on frictionless side walls: slab = weight + plate
        # force, within 1 % of the weight (settle_f holds the bed to 0.1 %;
        # a level is taken when the plate force is held, not the slab's)
        assert abs(slab - weight - f) < 0.01 * weight, (st, slab, weight, f)
    first = [z for st, _, z, *_ in rows if st in ("seat", "load1")]
    assert all(b < a for a, b in zip(first, first[1:])), "the plate sinks at every step of the first loading"


def test_refused_before_anything_runs(tmp_path):
    for args, words in ((["h=4"], ["'h=4'", "run_case.sh", "does nothing here"]),
                        (["cal_size=1"], ["'cal_size=1'", "run_calibration.sh"]),
                        (["plate_diameter=5"], ["plate_diameter must be a number >= 0.05 and <= 3"]),
                        (["plate_diameter=2", "L=3"], ["plate_diameter (2 m) must be at most L/2 = 1.5 m"]),
                        (["plate_p_lo=1200"], ["plate_p_lo (1200 Pa) must be a load level", "500, 1000, 1500, 2000"]),
                        (["plate_p0=600"], ["plate_p0 (600 Pa) must be below the first load level"]),
                        (["plate_p_lo=2000"], ["plate_p_lo (2000 Pa) must be below plate_p_hi (2000 Pa)"]),
                        (["plate_steps=2.5"], ["plate_steps must be a whole number"]),
                        (["plate_bed_p=100"], ["plate_bed_p (100 Pa) must be 0 (no bedding) or above plate_p0"])):
        out = tmp_path / "t"
        p = run_platetest(out, args, tmp_path / "beds")
        assert p.returncode == 2, (args, p.stderr)
        for w in words:
            assert w in p.stderr, (w, p.stderr)
        assert p.stderr.startswith("run_platetest.sh: ")
        assert not out.exists() and not (tmp_path / "beds").exists()
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "notes.txt").write_text("x")
    p = run_platetest(tmp_path / "mine", [], tmp_path / "beds")
    assert p.returncode == 2 and "notes.txt" in p.stderr and (tmp_path / "mine" / "notes.txt").exists()


def test_a_folder_with_files_of_others_is_refused_and_kept(tmp_path):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("mine\n")
    p = run_platetest(out, ["L=0.8"], tmp_path / "beds", timeout=120)
    assert p.returncode == 2, p.stderr
    assert "run_platetest.sh: " in p.stderr and "holds files that run_platetest.sh did not write (notes.txt)" in p.stderr
    assert sorted(e.name for e in out.iterdir()) == ["notes.txt"] and (out / "notes.txt").read_text() == "mine\n"
