"""The calibration's triaxial test (inputs/lib/triaxial.lmp, the commands of
inputs/calibration.lmp) on a face-centred cubic packing of equal spheres
(tests/scene/decks/calibration_fcc.lmp), whose moduli follow in closed form
from the contact stiffnesses and the cube edge a, fitted by the calibration's
own code (scripts/rockshed/calibration.py: read, analyse, calibration.json).

Closed form. Contacts of normal stiffness Kn and tangential Kt between the 12
nearest neighbours; a Bravais lattice deforms affinely (every sphere is a
centre of symmetry: no net force, and by cubic symmetry no torque). The
energy of a strain eps is w = (1 / 2a) [(Kn - Kt) S + 4 Kt eps:eps],
S = sum over the 12 unit vectors n of (n.eps.n)^2, so in Voigt notation
  C11 = 2 (Kn + Kt) / a,  C12 = C44 = (Kn - Kt) / a
and along a cube axis (the test's z) at constant lateral stress
  E = (C11 - C12)(C11 + 2 C12) / (C11 + C12) = 4 Kn (Kn + 3 Kt) / (a (3 Kn + Kt)),
  nu = C12 / (C11 + C12) = (Kn - Kt) / (3 Kn + Kt).
Kn, Kt: the contact's, Kn_ss = kn kn / (kn + kn) of derived.lmp (PFC's series
convention, docs/scene.md "Stiffness"), so the deck's kn = 1e7 is Kn = 5e6.

What the test found (issue 29): the tangential springs of the calibration
take no part in the affine deformation. fix deform ... remap x moves the
spheres with the box without giving them the velocity of that motion, and
the tangential spring (tangential history) integrates the relative
velocity; so only the non-affine part of the motion stretches it. On this
lattice (no non-affine part) the record matches the closed form with Kt = 0
to 6e-4 and misses the one with Kt = Kn / 2 by 70 %. The test therefore runs
with ks at its smallest (1e3 N/m, Kt / Kn = 1e-4), where the two closed
forms agree within 3e-4, and the finding is reported, not built in.
"""

import re
import subprocess

import numpy as np
import pytest

from conftest import REPO, lmp_command

from rockshed import calibration

DECK = REPO / "tests" / "scene" / "decks" / "calibration_fcc.lmp"
KN, KS, R, P0, CELLS = 1e7, 1e3, 0.05, 1e4, 3
FIT = 5e-5
# Each row's stresses are means over the 20 steps of its chunk (fix ave/time
# 1 20 20), at the strains of the chunk's steps 0 to 19 (the stress of a step
# is computed before fix deform moves the box at its end), while its strains
# are those at the chunk's end: the mean lags the end by 0.525 of a chunk.
LAG = 0.525


@pytest.fixture(scope="module")
def fcc(tmp_path_factory):
    """The deck's run folder (raw/calibration.txt, raw/screen.txt) and its
    fit (calibration.json), as run_calibration.sh leaves them."""
    run = tmp_path_factory.mktemp("fcc")
    raw = run / "raw"
    raw.mkdir()
    p = subprocess.run(lmp_command(1) + ["-in", str(DECK), "-var", "inputs", str(REPO / "inputs"), "-var", "out",
                                         str(raw), "-var", "r_min", str(R), "-var", "r_max", str(R), "-var", "kn",
                                         str(KN), "-var", "ks", str(KS), "-var", "cal_p0", str(P0),
                                         "-var", "cal_strain", "1e-4", "-var", "cal_dt_fraction", "0.2",
                                         "-var", "cells", str(CELLS), "-log", "none", "-echo", "none"],
                       cwd=raw, capture_output=True, text=True, timeout=120)
    (raw / "screen.txt").write_text(p.stdout + p.stderr)
    assert p.returncode == 0, (p.stdout + p.stderr)[-3000:]
    box = float(re.search(r"ROCKSHED-ISO: .* (\d+) spheres, box ([-+0-9.eE]+) m", p.stdout).group(2))
    calibration.fit_run(run, FIT, 0.0025, P0, None, 4 * CELLS ** 3)
    import json
    return {"t": calibration.read(raw / "calibration.txt"), "a": box / CELLS,
            "res": json.loads((run / "calibration.json").read_text()), "out": p.stdout}


def _stiffness(a, kn=KN / 2, kt=KS / 2):
    c11, c12 = 2 * (kn + kt) / a, (kn - kt) / a
    return c11, c12, (c11 - c12) * (c11 + 2 * c12) / (c11 + c12), c12 / (c11 + c12)


def test_the_lattice_holds_its_stress(fcc):
    """Before the loading: 108 spheres at the servo's stress, their overlap
    the one the closed form of the isotropic stress says (4 sqrt(2) Kn delta
    / a^2, the deck's own choice of a checked against the virial), within
    1 %: row 0 is the mean over the isotropic compression's last chunk, a
    the box at its end (measured 0.7 %)."""
    assert f" {4 * CELLS ** 3} spheres, box" in fcc["out"]
    t = fcc["t"]
    p = np.mean([t["sigma_x"][0], t["sigma_y"][0], t["sigma_z"][0]])
    assert abs(p / P0 - 1) < 0.01                        # the deck's convergence rule
    delta = 2 * R - fcc["a"] / np.sqrt(2)
    assert 4 * np.sqrt(2) * (KN / 2) * delta / fcc["a"] ** 2 == pytest.approx(p, rel=0.01)


def test_record_against_the_closed_form(fcc):
    """Every row's stress increments against C11, C12 applied to the strain
    increments of the record (the chunk means, LAG): within 2e-3 of the
    largest increment (measured 6e-4: the lateral servo changes its rates
    between chunks, and the preload's geometric terms, delta / d = 7e-5).
    A wrong stiffness convention (Kn = kn, not kn / 2) misses by 100 %."""
    t, a = fcc["t"], fcc["a"]
    c11, c12, _, _ = _stiffness(a)
    e = -np.array([t["eps_x"], t["eps_y"], t["eps_z"]])            # compression positive
    s = np.array([t["sigma_x"], t["sigma_y"], t["sigma_z"]])
    mean = e[:, :-1] + (1 - LAG) * (e[:, 1:] - e[:, :-1])         # strain of row k's stress, k >= 1
    de, ds = np.diff(mean, axis=1), np.diff(s[:, 1:], axis=1)     # from row 2 on: row 0 has no chunk of its own
    predicted = np.array([c11 * de[i] + c12 * (de.sum(axis=0) - de[i]) for i in range(3)])
    assert ds.shape[1] >= 10
    assert np.abs(ds - predicted).max() < 2e-3 * np.abs(ds).max()


def test_fit_against_the_closed_form(fcc):
    """The fit of the record (calibration.json). Its Hooke check (the actual
    stresses on all three axes, exact for a cubic crystal loaded along a cube
    axis) against E and nu of the closed form: E times the factor that the
    stresses' lag gives a fit through the origin over the window's N rows,
    1 - LAG sum(k) / sum(k^2), nu unchanged by it; within 3 % (measured 1 %
    and 1.4 %: the first row's stress is the mean of the isotropic
    compression's last chunk, whose strains the record does not hold). E
    itself, the slope of q, is lower still: the servo lets sigma_3 rise
    (here by 5 % over the loading) and q = E eps_a - (1 - 2 nu) d sigma_3;
    it is bounded by the Hooke value and 60 % of it."""
    res = fcc["res"]
    _, _, e_closed, nu_closed = _stiffness(fcc["a"])
    k = np.arange(1, res["fit_rows"] + 1)
    lagged = 1 - LAG * k.sum() / (k * k).sum()
    assert res["fit_rows"] >= 5
    assert res["E_hooke_Pa"] == pytest.approx(lagged * e_closed, rel=0.03)
    assert res["nu_hooke"] == pytest.approx(nu_closed, rel=0.03)
    assert 0.6 * res["E_hooke_Pa"] < res["E_Pa"] < res["E_hooke_Pa"]
    assert 0 < res["nu"] < nu_closed
