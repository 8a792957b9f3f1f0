"""Slab load the experiment's way: the gauge pressures integrated over rings.

The EPFL tests measured the slab load "by the integration of the values
recorded by the pressure gauges" (P3-P7, on a line from the impact point).
A line of gauges sees one pressure per distance from the impact axis, so
the load follows only if the pressure is assumed axially symmetric. Here:

- pressure of a gauge = its force / its area (the square of side `size`);
- its distance from the impact axis r_k = hypot(x_k, y_k) (the block is
  released above x = y = 0);
- ring k, around the axis, holds the pressure of gauge k from the midpoint
  between r_{k-1} and r_k to the midpoint between r_k and r_{k+1}; the
  innermost ring is the disc from r = 0, the outermost ring runs to the
  edge of the slab;
- the slab is the square of side L centred on the axis (the bed's plan),
  so each ring's area is the part of the annulus inside that square. With a
  uniform pressure p the integral is then exactly p L^2, and the static load
  is comparable with the DEM's total force on the slab.

Everything is plain numpy so that it can be tested against fields whose
integral is known.
"""

import math
from dataclasses import dataclass

import numpy as np


def disc_in_square_area(r, half):
    """Area of the disc of radius r centred on the square [-half, half]^2,
    inside that square."""
    if r <= 0:
        return 0.0
    if r <= half:
        return math.pi * r * r
    if r >= half * math.sqrt(2.0):
        return 4.0 * half * half
    # Disc minus the four circular segments beyond the sides; they do not
    # overlap while r < half * sqrt(2).
    segment = r * r * math.acos(half / r) - half * math.sqrt(r * r - half * half)
    return math.pi * r * r - 4.0 * segment


@dataclass
class Ring:
    name: str
    radius_m: float       # distance of the gauge from the impact axis
    inner_m: float
    outer_m: float        # inf: to the edge of the slab
    area_m2: float        # inside the slab
    gauge_area_m2: float


def rings(names, radii, gauge_areas, slab_half_width):
    """One Ring per gauge, ordered by distance from the axis. slab_half_width
    None: no slab edge is known, and the outermost ring ends half a spacing
    beyond its gauge (a disc instead of the square)."""
    order = np.argsort(radii, kind="stable")
    r = np.asarray(radii, dtype=float)[order]
    if len(r) == 0:
        raise ValueError("no gauges")
    if len(set(r.tolist())) != len(r):
        raise ValueError("two gauges at the same distance from the impact axis: rings undefined")
    mids = list((r[1:] + r[:-1]) / 2)
    if slab_half_width is None:
        last = r[-1] + (r[-1] - r[-2]) / 2 if len(r) > 1 else 2 * r[-1]
        bounds = [0.0] + mids + [float(last)]
        area = lambda b: math.pi * b * b  # noqa: E731
    else:
        bounds = [0.0] + mids + [math.inf]
        area = lambda b: disc_in_square_area(b, slab_half_width)  # noqa: E731
    out = []
    for k, j in enumerate(order):
        a = area(bounds[k + 1]) - area(bounds[k])
        out.append(Ring(names[j], float(r[k]), float(bounds[k]), float(bounds[k + 1]), float(a),
                        float(gauge_areas[j])))
    return out


def integrate(forces, ring_list):
    """Slab load [N] from gauge forces: forces maps gauge name -> force array
    (N); each gauge's pressure (force / gauge area) times its ring's area."""
    total = 0.0
    for ring in ring_list:
        total = total + np.asarray(forces[ring.name], dtype=float) * (ring.area_m2 / ring.gauge_area_m2)
    return total


@dataclass
class SensorLoad:
    time: np.ndarray
    force: np.ndarray           # integrated slab load, N
    pressures: dict             # name -> Pa
    rings: list
    edge: str                   # how the outermost ring ends
    left_out: list              # gauges whose centre lies outside the slab


def gauge_area_on_slab(x, y, size, half):
    """Area of the square gauge of side size centred at (x, y) that lies on
    the slab [-half, half]^2 (the whole square when half is None)."""
    if half is None:
        return size * size
    h = size / 2
    wx = max(0.0, min(x + h, half) - max(x - h, -half))
    wy = max(0.0, min(y + h, half) - max(y - h, -half))
    return wx * wy


def slab_force_from_sensors(run):
    """(SensorLoad, None) of a run folder, or (None, reason) when it cannot be formed."""
    meta = run.metadata
    sens = run.sensors
    if sens is None:
        return None, "raw/sensors.txt missing"
    declared = meta.get("sensors") or []
    present = set(sens.names) - {"time"}
    L = (meta.get("parameters") or {}).get("L")
    half = float(L) / 2 if isinstance(L, (int, float)) and L > 0 else None
    # A gauge beyond the slab edge (the default line of gauges on a small bed)
    # measures nothing; one that overhangs it measures the part on the slab.
    inside = lambda s: half is None or (abs(s["x"]) < half and abs(s["y"]) < half)  # noqa: E731
    gauges = [s for s in declared if s["name"] in present and inside(s)]
    left_out = [s["name"] for s in declared if s["name"] in present and not inside(s)]
    if len(gauges) < 2:
        return None, "fewer than two sensors with a position on the slab in metadata.json"
    try:
        rl = rings([s["name"] for s in gauges], [math.hypot(s["x"], s["y"]) for s in gauges],
                   [gauge_area_on_slab(s["x"], s["y"], s["size"], half) for s in gauges], half)
    except ValueError as e:
        return None, str(e)
    edge = (f"edge of the slab (square of side L = {L:g} m)" if half is not None
            else "half a gauge spacing beyond the last gauge (no parameter L: slab size unknown)")
    pressures = {r.name: sens[r.name] / r.gauge_area_m2 for r in rl}
    return SensorLoad(sens["time"], integrate({n: sens[n] for n in present}, rl), pressures, rl, edge,
                      left_out), None
