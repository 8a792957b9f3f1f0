"""Labiouse et al. (1996) formula: a hand-computed value and its scalings."""

import numpy as np
import pytest

from rockshed.design import labiouse_peak_force_N


def test_hand_computed_value():
    # M_E = 5000 kPa, R = 0.36 m, m g = 500 * 9.81 / 1000 = 4.905 kN, H = 10 m:
    # 5000^0.4 = 30.1709, 0.36^0.2 = 0.81519, 4.905^0.6 = 2.59647, 10^0.6 = 3.98107
    # F = 1.765 * 30.1709 * 0.81519 * 2.59647 * 3.98107 = 448.72 kN
    f = labiouse_peak_force_N(plate_modulus_Pa=5.0e6, block_radius_m=0.36, block_mass_kg=500.0,
                              drop_height_m=10.0, gravity_m_s2=9.81)
    assert f == pytest.approx(448.72e3, rel=2e-5)


def test_scalings():
    h = np.array([1.0, 4.0, 7.0, 10.0])
    f = labiouse_peak_force_N(5e6, 0.36, 500.0, h)
    np.testing.assert_allclose(f / f[0], h ** 0.6, rtol=1e-12)
    f2 = labiouse_peak_force_N(5e6, 0.36, 500.0, 2 * h)
    np.testing.assert_allclose(f2 / f, 2 ** 0.6, rtol=1e-12)
    assert labiouse_peak_force_N(2e7, 0.36, 500.0, 10.0) / labiouse_peak_force_N(5e6, 0.36, 500.0, 10.0) == pytest.approx(4 ** 0.4)
    assert labiouse_peak_force_N(5e6, 0.36, 1000.0, 10.0) / labiouse_peak_force_N(5e6, 0.36, 500.0, 10.0) == pytest.approx(2 ** 0.6)
    assert labiouse_peak_force_N(5e6, 0.36, 500.0, 0.0) == 0.0


@pytest.mark.parametrize("args", [(0.0, 0.36, 500.0, 10.0), (5e6, -1.0, 500.0, 10.0), (5e6, 0.36, 500.0, -1.0)])
def test_rejects_bad_input(args):
    with pytest.raises(ValueError):
        labiouse_peak_force_N(*args)
