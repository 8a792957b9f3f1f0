"""compute energy/budget (docs/compute_energy_budget.md) on the tiny bed,
with a stiffness that differs for every type pair
(tests/scene/decks/energy_budget.lmp): against an independent sum in Python
over the dumped contacts and atoms, and against today's deck formulas (the
sum_normal_force_ accumulator and the pair virial for the normal springs,
per-atom variables for the walls, ke() + erotate/sphere, mass() xcm()), on
1 and 2 MPI ranks. Its bad arguments each get their own message."""

import subprocess

import numpy as np
import pytest

from conftest import REPO, lmp_command, run_on_tiny_bed

DECK = REPO / "tests" / "scene" / "decks" / "energy_budget.lmp"
# kn, kt [N/m] per type pair (1 soil, 2 block, 3 slab, 4 side walls), all different
KN = {(1, 1): 5.0e6, (1, 2): 7.1e6, (1, 3): 9.3e6, (1, 4): 4.2e6, (2, 2): 6.6e6, (2, 3): 8.8e6, (2, 4): 3.9e6}
KT = {(1, 1): 2.5e6, (1, 2): 3.05e6, (1, 3): 5.7e6, (1, 4): 1.55e6, (2, 2): 3.4e6, (2, 3): 2.55e6, (2, 4): 1.3e6}
G = 9.81
# the walls of inputs/lib/walls.lmp: fix ID, atom type, normal axis
WALLS = [("wz", 3, 2), ("wx1", 4, 0), ("wx2", 4, 0), ("wy1", 4, 1), ("wy2", 4, 1)]


def _k(table, a, b):
    return table[(min(a, b), max(a, b))]


def _run_deck(bed, out, np_ranks, extra=()):
    out.mkdir(parents=True, exist_ok=True)
    args = ["-in", str(DECK), "-var", "inputs", str(REPO / "inputs"), "-var", "bed", bed, "-var", "out", str(out),
            "-var", "L", "0.8", "-log", "none", "-echo", "none"]
    for (a, b), v in KN.items():
        args += ["-var", f"kn{a}{b}", repr(v)]
    for (a, b), v in KT.items():
        args += ["-var", f"kt{a}{b}", repr(v)]
    args += list(extra)
    cmd = lmp_command(np_ranks) + args
    p = subprocess.run(cmd, capture_output=True, text=True, errors="replace", timeout=300, cwd=out)
    assert p.returncode == 0, (p.stdout + p.stderr)[-3000:]
    return p


def _read_dump(path):
    lines = path.read_text().splitlines()
    k = next(i for i, l in enumerate(lines) if l.startswith("ITEM: ATOMS") or l.startswith("ITEM: ENTRIES"))
    names = lines[k].split()[2:]
    d = np.loadtxt(lines[k + 1:], ndmin=2) if len(lines) > k + 1 else np.zeros((0, len(names)))
    return names, d


def _independent(out, step):
    """The budget terms at STEP from the dumps alone."""
    names, a = _read_dump(out / f"atoms.{step}.txt")
    col = {n: a[:, i] for i, n in enumerate(names)}
    tid = dict(zip(col["id"].astype(int), col["type"].astype(int)))
    _, p = _read_dump(out / f"pairs.{step}.txt")
    en = et = 0.0
    for row in p:
        ti, tj = tid[int(row[6])], tid[int(row[7])]
        n = row[0:3] - row[3:6]
        n /= np.linalg.norm(n)
        f = row[9:12]
        ft = f - f.dot(n) * n
        en += 0.5 * _k(KN, ti, tj) * row[12] ** 2
        et += ft.dot(ft) / (2 * _k(KT, ti, tj))
    ewn = ewt = 0.0
    for wid, wtype, axis in WALLS:
        f = np.column_stack([col[f"f_force_{wid}[{c}]"] for c in (1, 2, 3)])
        kn = np.array([_k(KN, t, wtype) for t in col["type"].astype(int)])
        kt = np.array([_k(KT, t, wtype) for t in col["type"].astype(int)])
        fn = f[:, axis]
        ewn += float((0.5 * fn * fn / kn).sum())
        ewt += float((0.5 * ((f * f).sum(1) - fn * fn) / kt).sum())
    m, r = col["mass"], col["radius"]
    v2 = col["vx"] ** 2 + col["vy"] ** 2 + col["vz"] ** 2
    w2 = col["omegax"] ** 2 + col["omegay"] ** 2 + col["omegaz"] ** 2
    per = {}
    for name, sel in (("all", np.ones(len(m), bool)), ("soil", col["type"] == 1), ("block", col["type"] == 2)):
        per[name] = (float((0.5 * m * v2)[sel].sum()), float((0.2 * m * r * r * w2)[sel].sum()),
                     float((m * G * col["z"])[sel].sum()))
    return [en, et, ewn, ewt, *per["all"], *per["soil"], *per["block"]], len(p)


def _budget(out):
    d = np.loadtxt(out / "budget.txt", ndmin=2)
    return d


@pytest.mark.parametrize("ranks", [1, 2])
def test_budget_equals_the_dumps_and_the_deck_formulas(tiny_bed, tmp_path, ranks):
    out = tmp_path / f"np{ranks}"
    _run_deck(tiny_bed, out, ranks)
    rows = _budget(out)
    assert len(rows) >= 10
    sliding_seen = worst = 0.0
    for row in rows:
        step = int(row[0])
        eb = row[1:14]
        ind, ncontacts = _independent(out, step)
        # (the tiny bed of 310 spheres holds 150-250 contacts at a row)
        assert ncontacts > 100
        # every term equals the independent sum to round-off
        for k, (a, b) in enumerate(zip(eb, ind)):
            assert np.isclose(a, b, rtol=1e-9, atol=1e-9), (step, k + 1, a, b)
            worst = max(worst, abs(a - b) / max(abs(b), 1e-9))
        # and today's deck formulas
        e_el_n, e_wall, ke_soil, ke_block, pe_soil, pe_block, scalar = row[14:21]
        assert np.isclose(eb[0], e_el_n, rtol=1e-6, atol=1e-8), (step, eb[0], e_el_n)
        assert np.isclose(eb[2] + eb[3], e_wall, rtol=1e-12, atol=1e-12)
        assert np.isclose(eb[7] + eb[8], ke_soil, rtol=1e-12, atol=1e-12)
        assert np.isclose(eb[10] + eb[11], ke_block, rtol=1e-12, atol=1e-12)
        assert np.isclose(eb[9], pe_soil, rtol=1e-12) and np.isclose(eb[12], pe_block, rtol=1e-12)
        # the scalar is the whole budget of the compute's group; soil + block = all
        assert np.isclose(scalar, eb[:7].sum(), rtol=1e-14)
        for k in (4, 5, 6):
            assert np.isclose(eb[k], eb[k + 3] + eb[k + 6], rtol=1e-12, atol=1e-12)
        sliding_seen = max(sliding_seen, eb[1])
    assert sliding_seen > 0.01 * rows[:, 1].max()   # the tangential springs hold energy
    assert rows[:, 3].max() > 0 and rows[:, 4].max() > 0    # wall springs, normal and tangential


BAD = [
    ("compute e all energy/budget gravity", "gravity needs a value"),
    ("compute e all energy/budget gravity -1", "gravity must be a number >= 0"),
    ("compute e all energy/budget gravity x9", "gravity must be a number >= 0"),
    ("compute e all energy/budget gravity 9.81 gravity 9.81", "keyword gravity given twice"),
    ("compute e all energy/budget walls", "walls needs at least one fix ID"),
    ("compute e all energy/budget walls nope", "walls: no fix with ID 'nope'"),
    ("compute e all energy/budget walls grav", "walls: fix 'grav' is of style gravity, not wall/gran"),
    ("compute e all energy/budget walls wz walls wz", "keyword walls given twice"),
    ("compute e all energy/budget groups", "groups needs at least one group ID"),
    ("compute e all energy/budget groups nope", "groups: no group 'nope'"),
    ("compute e all energy/budget groups all groups all", "keyword groups given twice"),
    ("compute e all energy/budget colour red", "unknown keyword 'colour'"),
    ("fix wno all wall/gran model hooke/stiffness tangential history primitive type 3 zplane 1.0\n"
     "compute e all energy/budget walls wno", "walls: fix 'wno' needs store_force yes"),
]


def _refusal(tiny_bed, tmp_path, lines):
    return run_on_tiny_bed(tiny_bed, tmp_path, lines, "c_e")[1]


@pytest.mark.parametrize("lines, words", BAD)
def test_bad_arguments(tiny_bed, tmp_path, lines, words):
    out = _refusal(tiny_bed, tmp_path, "include ${inputs}/lib/walls.lmp\n"
                   "fix grav all gravity 9.81 vector 0 0 -1\n" + lines)
    assert "ERROR: Compute energy/budget e" in out and words in out, out[-1500:]


def test_refuses_another_contact_model(tiny_bed, tmp_path):
    out = _refusal(tiny_bed, tmp_path, "pair_style gran model hooke/stiffness tangential no_history\n"
                   "pair_coeff * *\ncompute e all energy/budget")
    assert "ERROR: Compute energy/budget e" in out and "not gran model hooke/stiffness tangential history" in out, \
        out[-1500:]
