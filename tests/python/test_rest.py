"""The rest criterion on hand-made series (scripts/rockshed/rest.py, the
same rule as the deck's: docs/scene.md "End of the drop")."""

import numpy as np
import pytest

from rockshed import rest


def test_first_held_needs_the_whole_window():
    t = np.round(np.arange(0.0, 1.0001, 0.01), 10)
    ok = (t >= 0.3) & ((t < 0.35) | (t >= 0.6))
    # slow from 0.30 to 0.34 only (shorter than 0.1 s), then from 0.60 on:
    # held for 0.1 s at 0.70
    assert rest.first_held(t, ok, 0.1) == pytest.approx(0.70)
    assert rest.first_held(t, ok, 0.05) == pytest.approx(0.65)
    assert rest.first_held(t, np.zeros_like(ok), 0.1) is None


def test_a_still_moving_soil_refuses_the_rest_of_the_block():
    # The block is slow from 0.3 s; the soil's kinetic energy falls as
    # 1e-3 e^(-t / 0.2) of the energy put in, below 1e-5 only after
    # 0.2 ln(100) = 0.921 s: block alone at rest at 0.3 + 0.02 = 0.32 s,
    # block and soil at the first sample at or after 0.921 + 0.02 = 0.941 s.
    t = np.round(np.arange(0.0, 2.0001, 0.005), 10)
    block_slow = t >= 0.3
    soil = 1e-3 * np.exp(-t / 0.2)
    assert rest.first_held(t, block_slow, 0.02) == pytest.approx(0.32)
    both = rest.first_held(t, block_slow & (soil < 1e-5), 0.02)
    assert both == pytest.approx(0.945)
    assert 0.2 * np.log(100) + 0.02 <= both < 0.2 * np.log(100) + 0.02 + 0.005
