"""The moduli of scripts/rockshed/platetest.py on hand-made load-settlement
curves whose M_E and E_v are known by hand, the plate's STL disc, and the
reading of a levels file."""

import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "scripts"))
from rockshed import platetest as pt  # noqa: E402

D = 0.3
VALUES = {"plate_diameter": D, "plate_p0": 250.0, "plate_p_max": 2000.0, "plate_steps": 4,
          "plate_p_lo": 1000.0, "plate_p_hi": 2000.0}


def test_secant_on_hand_numbers():
    # settlements 0, 0.1, 0.25, 0.45 mm at 0, 1, 2, 3 kPa: between 1 and 3
    # kPa, ds = 0.35 mm, so M_E = 0.3 m x 2000 Pa / 0.35e-3 m = 1.714285... MPa
    p = [0.0, 1000.0, 2000.0, 3000.0]
    s = [0.0, 0.1e-3, 0.25e-3, 0.45e-3]
    me, lo, hi = pt.secant_modulus(p, s, 1000.0, 3000.0, D)
    assert me == pytest.approx(0.3 * 2000.0 / 0.35e-3, rel=1e-12)
    assert lo == (1000.0, 0.1e-3) and hi == (3000.0, 0.45e-3)
    with pytest.raises(ValueError, match="no load level at 1500 Pa"):
        pt.secant_modulus(p, s, 1500.0, 3000.0, D)
    with pytest.raises(ValueError, match="does not grow"):
        pt.secant_modulus(p, [0, 2e-4, 1e-4, 1e-4], 1000.0, 2000.0, D)


def test_din_fit_of_an_exact_parabola():
    # s = a0 + a1 p + a2 p^2 exactly: the least squares give it back, and
    # E_v = 1.5 r / (a1 + a2 p_max) is 0.75 D over the secant slope of the
    # parabola between 0.3 and 0.7 p_max (computed here from the parabola)
    a0, a1, a2, pmax = 1e-5, 1e-7, 2e-11, 2000.0
    p = np.array([250.0, 500.0, 1000.0, 1500.0, 2000.0])
    s = a0 + a1 * p + a2 * p ** 2
    ev, coef = pt.din_modulus(p, s, pmax, D)
    assert coef == pytest.approx((a0, a1, a2), rel=1e-6)
    assert ev == pytest.approx(1.5 * 0.15 / (a1 + a2 * pmax), rel=1e-9)
    sec = lambda q: a0 + a1 * q + a2 * q * q  # noqa: E731
    slope = (sec(0.7 * pmax) - sec(0.3 * pmax)) / (0.4 * pmax)
    assert ev == pytest.approx(0.75 * D / slope, rel=1e-9)
    with pytest.raises(ValueError, match="needs 3 levels"):
        pt.din_modulus(p[:2], s[:2], pmax, D)


def _levels(z_of):
    """Levels as the deck writes them, the plate at z_of(stage, p)."""
    area = math.pi * D * D / 4
    rows = []
    for k, (stage, p) in enumerate(pt.load_levels(250.0, 2000.0, 4), 1):
        rows.append({"level": k, "stage": stage, "target_p": p, "target_fz": p * area, "plate_fz": p * area,
                     "plate_z": z_of(stage, p), "time": 0.1 * k, "steps": 10 * k, "ke_soil": 0.0,
                     "slab_fz": 0.0})
    return rows


def test_moduli_of_a_hand_made_test(tmp_path):
    # first loading 1e-7 m/Pa, unloading and second loading 0.5e-7 m/Pa
    # (a permanent set of 0.0875 mm at the seat): M_E1 = D / 1e-7 = 3 MPa,
    # M_E2 = D / 0.5e-7 = 6 MPa, both straight lines so E_v = 0.75 M_E
    z0 = 0.5

    def z_of(stage, p):
        if stage in ("seat", "load1"):
            return z0 - 1e-7 * (p - 250.0)
        return z0 - 1e-7 * 1750.0 + 0.5e-7 * (2000.0 - p)

    rows = _levels(z_of)
    res = pt.moduli(rows, VALUES)
    assert res["ME1"] == pytest.approx(3e6, rel=1e-9)
    assert res["ME2"] == pytest.approx(6e6, rel=1e-9)
    assert res["Ev1"] == pytest.approx(0.75 * 3e6, rel=1e-6)
    assert res["Ev2"] == pytest.approx(0.75 * 6e6, rel=1e-6)
    # the same through the file the deck writes
    path = tmp_path / "platetest_levels.txt"
    names = ["level", "stage", "target_p", "target_fz", "plate_fz", "plate_z", "time", "steps", "ke_soil", "slab_fz"]
    path.write_text("# level stage target_p[Pa] target_fz[N] plate_fz[N] plate_z[m] time[s] steps ke_soil[J] "
                    "slab_fz[N]\n" + "".join(" ".join(f"{r[n]:.17g}" if n != "stage" else r[n] for n in names) + "\n"
                                             for r in rows))
    again = pt.moduli(pt.read_levels(path), VALUES)
    assert again["ME1"] == pytest.approx(res["ME1"], rel=1e-12)
    pt.figure(tmp_path / "f.png", res, VALUES)
    assert (tmp_path / "f.png").stat().st_size > 0


def test_read_levels_refuses_what_the_deck_does_not_write(tmp_path):
    path = tmp_path / "l.txt"
    path.write_text("# level stage target_p[Pa]\n1 sideways 5\n")
    with pytest.raises(ValueError, match="unknown stage 'sideways'"):
        pt.read_levels(path)
    path.write_text("# level stage target_p[Pa]\n1 seat\n")
    with pytest.raises(ValueError, match="2 fields, the header names 3"):
        pt.read_levels(path)


def test_plate_disc_has_the_circle_area(tmp_path):
    for d in (0.3, 0.6):
        area = pt.write_plate_stl(tmp_path / "p.stl", d)
        assert area == pytest.approx(math.pi * d * d / 4, rel=1e-12)
        text = (tmp_path / "p.stl").read_text()
        assert text.count("facet normal 0 0 1") == pt.DISC_SEGMENTS and text.startswith("solid plate")


def test_bedding_comes_first_and_settlements_count_from_the_seat():
    assert pt.load_levels(250.0, 2000.0, 4, 2e4)[:3] == [("bed", 2e4), ("seat", 250.0), ("load1", 500.0)]
    assert pt.load_levels(250.0, 2000.0, 4)[0] == ("seat", 250.0)
    area = math.pi * D * D / 4
    rows = [{"stage": st, "target_p": p, "target_fz": p * area, "plate_fz": p * area, "plate_z": z}
            for st, p, z in (("bed", 2e4, 0.40), ("seat", 250.0, 0.41), ("load1", 500.0, 0.405))]
    pts = pt.settlements(rows)
    assert [round(x, 12) for _, _, x in pts] == [0.01, 0.0, 0.005]
    with pytest.raises(ValueError, match="do not begin with the seat"):
        pt.settlements(rows[2:])
