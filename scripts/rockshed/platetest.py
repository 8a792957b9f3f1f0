"""The plate-load test's analysis (docs/platetest.md): the plate as an STL
disc, the load levels the deck held, the moduli M_E (SN 670 317b) and E_v
(DIN 18134) of the first and second loading, the load-settlement figure.

Everything here works on numbers only (no LIGGGHTS): the driver
(drivers/platetest.py) calls it on the deck's raw/platetest_levels.txt, and
the tests call it on hand-made curves.
"""

import math
from pathlib import Path

import numpy as np

# Triangles of the STL disc. The polygon has the area of the circle (its
# corners lie a little outside it), so that the mean stress under the plate
# is exactly force / (pi D^2 / 4).
DISC_SEGMENTS = 96
STAGES = ("bed", "seat", "load1", "unload", "load2")


def polygon_radius(diameter, segments=DISC_SEGMENTS):
    """Circumradius of the regular SEGMENTS-gon of area pi (D/2)^2."""
    r = 0.5 * diameter
    return r * math.sqrt(2.0 * math.pi / (segments * math.sin(2.0 * math.pi / segments)))


def write_plate_stl(path, diameter, segments=DISC_SEGMENTS):
    """An ASCII STL of the plate: a fan of SEGMENTS triangles in z = 0
    around the z axis, normals up; returns the polygon's area."""
    rc = polygon_radius(diameter, segments)
    lines = ["solid plate"]
    area = 0.0
    for k in range(segments):
        a0, a1 = 2.0 * math.pi * k / segments, 2.0 * math.pi * (k + 1) / segments
        p1 = (rc * math.cos(a0), rc * math.sin(a0))
        p2 = (rc * math.cos(a1), rc * math.sin(a1))
        area += 0.5 * (p1[0] * p2[1] - p1[1] * p2[0])
        lines += ["  facet normal 0 0 1", "    outer loop", "      vertex 0 0 0",
                  f"      vertex {p1[0]:.15g} {p1[1]:.15g} 0", f"      vertex {p2[0]:.15g} {p2[1]:.15g} 0",
                  "    endloop", "  endfacet"]
    lines.append("endsolid plate")
    Path(path).write_text("\n".join(lines) + "\n")
    return area


def load_levels(plate_p0, p_max, steps, bed_p=0.0):
    """[(stage, target stress)] in the order the deck holds them
    (inputs/platetest.lmp): the bedding (BED_P > 0), the seat, the first
    loading in STEPS equal steps to P_MAX, the unloading to 0.5 and 0.25
    P_MAX and the seat, the second loading as the first."""
    loads = [p_max * k / steps for k in range(1, int(steps) + 1)]
    return ([("bed", bed_p)] * (bed_p > 0) + [("seat", plate_p0)] + [("load1", p) for p in loads]
            + [("unload", 0.5 * p_max), ("unload", 0.25 * p_max), ("unload", plate_p0)]
            + [("load2", p) for p in loads])


def read_levels(path):
    """The levels of raw/platetest_levels.txt: a list of dicts (level,
    stage, target_p, target_fz, plate_fz, plate_z, time, steps, ke_soil,
    slab_fz) in the order held; ValueError if the file is not the deck's."""
    lines = Path(path).read_text().splitlines()
    if not lines or not lines[0].startswith("#"):
        raise ValueError(f"{path}: no header line")
    names = [f.split("[")[0] for f in lines[0][1:].split()]
    rows = []
    for n, line in enumerate(lines[1:], 2):
        parts = line.split()
        if not parts:
            continue
        if len(parts) != len(names):
            raise ValueError(f"{path}:{n}: {len(parts)} fields, the header names {len(names)}")
        row = {}
        for name, text in zip(names, parts):
            row[name] = text if name == "stage" else float(text)
        if row["stage"] not in STAGES:
            raise ValueError(f"{path}:{n}: unknown stage '{row['stage']}'")
        rows.append(row)
    return rows


def settlements(levels):
    """(stage, stress, settlement) of each level: the stress the plate
    force gives (force / area is the target within plate_tol; the force
    itself is used), the settlement from the seat, positive downwards."""
    stages = [lv["stage"] for lv in levels]
    first = stages.index("seat") if "seat" in stages else -1
    if first < 0 or any(st != "bed" for st in stages[:first]):
        raise ValueError("the levels do not begin with the seat (after the bedding, if any)")
    z0 = levels[first]["plate_z"]
    area = levels[first]["target_fz"] / levels[first]["target_p"]
    return [(lv["stage"], lv["plate_fz"] / area, z0 - lv["plate_z"]) for lv in levels]


def branch(points, stage):
    """(stresses, settlements) of one loading: its levels, preceded by the
    level it starts from (the seat for the first, the end of the unloading
    for the second)."""
    idx = [i for i, (st, _, _) in enumerate(points) if st == stage]
    if not idx:
        raise ValueError(f"no level of stage {stage}")
    sel = [idx[0] - 1] + idx if idx[0] > 0 else idx
    return np.array([points[i][1] for i in sel]), np.array([points[i][2] for i in sel])


def secant_modulus(p, s, p_lo, p_hi, diameter, rtol=0.05):
    """M_E = D (p_hi - p_lo) / (s(p_hi) - s(p_lo)), SN 670 317b's modulus,
    with s at the levels whose stress is P_LO and P_HI (each within RTOL of
    the stress asked); ValueError if there is none, or if the settlement
    does not grow between them."""
    p, s = np.asarray(p, float), np.asarray(s, float)
    ends = []
    for target in (p_lo, p_hi):
        k = int(np.argmin(np.abs(p - target)))
        if abs(p[k] - target) > rtol * target:
            raise ValueError(f"no load level at {target:g} Pa (nearest {p[k]:g} Pa)")
        ends.append(k)
    (klo, khi) = ends
    ds = s[khi] - s[klo]
    if not ds > 0:
        raise ValueError(f"the settlement does not grow from {p[klo]:g} to {p[khi]:g} Pa (ds = {ds:g} m)")
    return diameter * (p[khi] - p[klo]) / ds, (float(p[klo]), float(s[klo])), (float(p[khi]), float(s[khi]))


def din_modulus(p, s, p_max, diameter):
    """DIN 18134's E_v of one loading: the settlement fitted by least
    squares as s = a0 + a1 p + a2 p^2 over the branch, and
    E_v = 1.5 r / (a1 + a2 p_max), i.e. 0.75 D times the secant slope of
    the fitted curve between 0.3 and 0.7 p_max. (E_v, (a0, a1, a2))."""
    p, s = np.asarray(p, float), np.asarray(s, float)
    if len(p) < 3:
        raise ValueError(f"a quadratic fit needs 3 levels, the branch has {len(p)}")
    a2, a1, a0 = np.polyfit(p, s, 2)
    slope = a1 + a2 * p_max
    if not slope > 0:
        raise ValueError("the fitted settlement does not grow between 0.3 and 0.7 p_max")
    return 1.5 * (0.5 * diameter) / slope, (float(a0), float(a1), float(a2))


def moduli(levels, values):
    """The results of a test: M_E1, M_E2 over [plate_p_lo, plate_p_hi],
    E_v1, E_v2 over [0.3, 0.7] plate_p_max, the ratio M_E2 / M_E1, the
    points of the secants; VALUES: the parameters of the test."""
    pts = settlements(levels)
    D = values["plate_diameter"]
    out = {"points": pts}
    for n, stage in ((1, "load1"), (2, "load2")):
        p, s = branch(pts, stage)
        me, lo, hi = secant_modulus(p, s, values["plate_p_lo"], values["plate_p_hi"], D)
        ev, coef = din_modulus(p, s, values["plate_p_max"], D)
        out[f"ME{n}"], out[f"secant{n}"] = me, (lo, hi)
        out[f"Ev{n}"], out[f"fit{n}"] = ev, coef
    return out


def figure(path, result, values, title=""):
    """The load-settlement curve (settlement downwards, as the standards
    draw it) with the two secants the moduli M_E1 and M_E2 come from."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    pts = result["points"]
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    p = np.array([q for _, q, _ in pts]) / 1e3
    s = np.array([x for _, _, x in pts]) * 1e3
    test = np.array([t != "bed" for t, _, _ in pts])    # the bedding is off the test's scale
    ax.plot(p[test], s[test], "-", color="0.6", lw=1, zorder=1)
    marks = {"seat": ("k", "s"), "load1": ("C0", "o"), "unload": ("C2", "v"), "load2": ("C1", "^")}
    labels = {"seat": "seat", "load1": "first loading", "unload": "unloading", "load2": "second loading"}
    for st in STAGES[1:]:
        sel = [i for i, (t, _, _) in enumerate(pts) if t == st]
        if sel:
            ax.plot(p[sel], s[sel], marks[st][1], color=marks[st][0], label=labels[st], zorder=2)
    for n, color in ((1, "C0"), (2, "C1")):
        (p1, s1), (p2, s2) = result[f"secant{n}"]
        ax.plot([p1 / 1e3, p2 / 1e3], [s1 * 1e3, s2 * 1e3], "--", color=color, lw=2,
                label=f"M_E{n} = {result[f'ME{n}'] / 1e6:.3g} MPa (E_v{n} = {result[f'Ev{n}'] / 1e6:.3g} MPa)")
    ax.invert_yaxis()
    ax.set_xlabel("mean stress under the plate p [kPa]")
    ax.set_ylabel("settlement s [mm]")
    ax.set_title(title or f"plate-load test, D = {values['plate_diameter'] * 1e3:g} mm")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower left")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
