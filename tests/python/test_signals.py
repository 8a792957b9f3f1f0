"""Signal operations against analytic answers."""

import math

import numpy as np
import pytest

from rockshed import signals

DT = 1e-4


def half_sine(t, f0, t0, T):
    tau = t - t0
    return np.where((tau >= 0) & (tau <= T), f0 * np.sin(np.pi * np.clip(tau, 0, T) / T), 0.0)


@pytest.fixture
def pulse():
    # Contact starts between samples on purpose, so interpolation is exercised.
    f0, t0, T = 2.0e5, 0.00537, 0.031
    t = np.arange(0, 0.06, DT)
    return t, half_sine(t, f0, t0, T), f0, t0, T


def test_first_contact_is_located_between_samples(pulse):
    t, f, f0, t0, T = pulse
    i, tc = signals.first_contact(t, f)
    assert t[i - 1] < t0 <= t[i]
    assert abs(tc - t0) < 1e-3 * DT


def test_first_contact_none_and_at_start():
    t = np.arange(10) * DT
    assert signals.first_contact(t, np.zeros(10)) is None
    assert signals.first_contact(t, np.ones(10)) == (0, 0.0)


def test_half_sine_peak_time_and_impulse(pulse):
    t, f, f0, t0, T = pulse
    value, tp, _ = signals.peak(t, f)
    # Sampling can miss the crest by at most half an interval.
    assert f0 * math.cos(math.pi * DT / (2 * T)) <= value <= f0
    assert abs(tp - (t0 + T / 2)) <= DT / 2
    assert signals.integral(t, f) == pytest.approx(2 * f0 * T / math.pi, rel=1e-3)
    # Integral over a sub-interval with interpolated end points.
    assert signals.integral(t, f, t0, t0 + T / 2) == pytest.approx(f0 * T / math.pi, rel=1e-3)


def test_duration_of_a_pulse_that_stops_a_block(pulse):
    # g = 0: a half-sine of impulse m v0 brings the block exactly to rest at t0 + T.
    t, f, f0, t0, T = pulse
    m = 500.0
    v0 = 2 * f0 * T / (math.pi * m)
    tau = np.clip(t - t0, 0, T)
    v = -v0 + f0 * T / (math.pi * m) * (1 - np.cos(np.pi * tau / T))
    i, tc = signals.first_contact(t, f)
    t_rest = signals.first_rise_to(t, v, 0.0, i)
    assert abs((t_rest - tc) - T) <= DT


def test_first_rise_to_interpolates_linear_crossing():
    t = np.linspace(0, 3, 31)  # not aligned with the crossing at 1.537
    v = -3.074 + 2.0 * t
    assert signals.first_rise_to(t, v, 0.0) == pytest.approx(1.537, abs=1e-12)
    assert signals.first_rise_to(t, v, 100.0) is None
    assert signals.first_rise_to(t, v, -5.0) == 0.0


def test_parabolic_trajectory_maximum_and_exact_derivative():
    z0, v0, g = 0.86, 7.3, 9.81
    t = np.arange(0, 1.5, 1e-3)
    z = z0 + v0 * t - 0.5 * g * t ** 2
    zmax, tmax, _ = signals.peak(t, z)
    assert zmax == pytest.approx(z0 + v0 ** 2 / (2 * g), abs=0.5 * g * (1e-3) ** 2)
    assert tmax == pytest.approx(v0 / g, abs=1e-3)
    # Second-order differences are exact on a quadratic, ends included.
    np.testing.assert_allclose(signals.derivative(t, z), v0 - g * t, atol=1e-9)


def test_derivative_of_known_velocity_is_second_order():
    w = 2 * np.pi * 25.0
    for h in (1e-4, 2e-4):
        t = np.arange(0, 0.1, h)
        err = np.max(np.abs(signals.derivative(t, np.sin(w * t)) - w * np.cos(w * t)))
        assert err <= w ** 3 * h ** 2 / 2
    # Uneven spacing: still exact for a quadratic.
    t = np.sort(np.random.default_rng(3).uniform(0, 1, 50))
    np.testing.assert_allclose(signals.derivative(t, 3 * t ** 2 - t), 6 * t - 1, atol=1e-7)


def test_window_mean_and_drawdown():
    t = np.arange(10.0)
    assert signals.window_mean(t, t, 2, 5) == (3.0, 3)
    mean, n = signals.window_mean(t, t, 20, 30)
    assert n == 0 and math.isnan(mean)
    assert signals.max_drawdown([0, 1, 3, 2.5, 4, 1, 5]) == 3.0
    assert signals.max_drawdown([0, 1, 1, 2]) == 0.0
