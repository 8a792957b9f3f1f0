"""Operations on sampled signals: contact detection, peaks, derivatives, integrals.

All functions take plain numpy arrays so that they can be tested on analytic
signals without a run folder.
"""

import numpy as np


def first_contact(t, force):
    """(index, time) of first contact, or None if the force never becomes positive.

    index is the first sample with force > 0. The contact instant lies between
    that sample and the previous one; it is estimated by extending the force
    linearly back to zero through samples index and index+1 (a contact force
    rises from zero roughly linearly), clipped to [t[index-1], t[index]] so it
    can never move by more than one output interval.
    """
    t = np.asarray(t, dtype=float)
    force = np.asarray(force, dtype=float)
    hits = np.flatnonzero(force > 0)
    if hits.size == 0:
        return None
    i = int(hits[0])
    if i == 0:
        return 0, float(t[0])
    tc = float(t[i])
    if i + 1 < len(t) and force[i + 1] > force[i]:
        slope = (force[i + 1] - force[i]) / (t[i + 1] - t[i])
        tc = float(np.clip(t[i] - force[i] / slope, t[i - 1], t[i]))
    return i, tc


def value_at(t, y, tq):
    return float(np.interp(tq, t, y))


def peak(t, y, start_index=0):
    """(value, time, index) of the maximum of y over samples start_index.."""
    y = np.asarray(y, dtype=float)
    k = start_index + int(np.argmax(y[start_index:]))
    return float(y[k]), float(t[k]), k


def first_rise_to(t, y, level, start_index=0):
    """First time at or after sample start_index when y reaches level (linear
    interpolation between samples), or None."""
    y = np.asarray(y, dtype=float)
    idx = np.flatnonzero(y[start_index:] >= level)
    if idx.size == 0:
        return None
    j = start_index + int(idx[0])
    if j == start_index:
        # Already at the level when the search starts: no crossing to locate.
        return float(t[j])
    frac = (level - y[j - 1]) / (y[j] - y[j - 1])
    return float(t[j - 1] + frac * (t[j] - t[j - 1]))


def first_stop(t, vz, start_index, v_stop=0.0):
    """First time at or after sample start_index when the vertical velocity vz
    (up positive) reaches -v_stop, i.e. the block no longer descends faster
    than v_stop; None if it never does. v_stop = 0: the first zero crossing."""
    return first_rise_to(t, vz, -abs(v_stop), start_index)


def first_fall_to(t, y, level, start_index=0):
    """First time at or after sample start_index when y falls to level or
    below (linear interpolation between samples), or None."""
    return first_rise_to(t, -np.asarray(y, dtype=float), -level, start_index)


def rebound(t, penetration, t_stop):
    """(height, time) of the largest rise of the block above its position at
    t_stop over the rest of the record: penetration(t_stop) - min of the
    penetration after t_stop. (0, None) when it never rises above it."""
    t = np.asarray(t, dtype=float)
    p = np.asarray(penetration, dtype=float)
    p_stop = value_at(t, p, t_stop)
    after = np.flatnonzero(t > t_stop)
    if after.size == 0:
        return 0.0, None
    k = after[0] + int(np.argmin(p[after]))
    rise = p_stop - float(p[k])
    return (rise, float(t[k])) if rise > 0 else (0.0, None)


def derivative(t, y):
    """dy/dt by second-order central differences on the samples (one-sided
    second-order at both ends), valid for uneven spacing; no smoothing, so
    that the result is what the seed's 'deriving the velocity data' gives."""
    return np.gradient(np.asarray(y, dtype=float), np.asarray(t, dtype=float), edge_order=2)


def integral(t, y, t0=None, t1=None):
    """Trapezoidal integral of y over [t0, t1], the end values interpolated."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    t0 = t[0] if t0 is None else t0
    t1 = t[-1] if t1 is None else t1
    inside = (t > t0) & (t < t1)
    tt = np.concatenate(([t0], t[inside], [t1]))
    yy = np.concatenate(([np.interp(t0, t, y)], y[inside], [np.interp(t1, t, y)]))
    return float(np.trapz(yy, tt))


def window_mean(t, y, t0, t1):
    """(mean, n) of the samples with t0 <= t < t1; (nan, 0) if there are none."""
    t = np.asarray(t)
    sel = (t >= t0) & (t < t1)
    n = int(sel.sum())
    if n == 0:
        return float("nan"), 0
    return float(np.mean(np.asarray(y)[sel])), n


def max_drawdown(y):
    """Largest fall of y below its running maximum (0 for a non-decreasing y)."""
    y = np.asarray(y, dtype=float)
    return float(np.max(np.maximum.accumulate(y) - y))
