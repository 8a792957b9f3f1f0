"""Synthetic run folders with a closed-form impact, for testing without LIGGGHTS.

The block (mass m) is released at t = 0 with speed v0 = sqrt(2 g h) downwards,
a gap above the soil. It falls freely until contact at t0, then feels for a
time T the contact force

    F(tau) = A sin(pi tau / T) + (m g / 2)(1 - cos(pi tau / T)),  tau = t - t0,

and F = m g afterwards. With A = pi m (V + g T / 2) / (2 T), V the speed at
contact, the block comes to rest exactly at tau = T and stays there, so the
impact duration is T, the maximum penetration p(T), and F is continuous.
Velocity and penetration are integrated in closed form below.

Energy: the soil does not move; what the block loses goes to damping (a
fraction f_damp) and friction (the rest), so the residual R equals the
friction work and the balance closes exactly.
"""

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

COLUMNS = ["time", "block_z", "block_vz", "block_az", "block_fz", "slab_fz",
           "ke_block", "ke_soil", "pe_block", "pe_soil", "e_damp", "e_elastic"]
UNITS = {"time": "s", "block_z": "m", "block_vz": "m/s", "block_az": "m/s^2", "block_fz": "N",
         "slab_fz": "N", "ke_block": "J", "ke_soil": "J", "pe_block": "J", "pe_soil": "J",
         "e_damp": "J", "e_elastic": "J"}
SENSOR_X = {"P3": 0.0, "P4": 0.35, "P5": 0.7, "P6": 1.05, "P7": 1.4}
SENSOR_SIZE = 0.2
BED_L = 3.4


@dataclass
class Impact:
    h: float = 10.0
    T: float = 0.04
    m: float = 500.0
    g: float = 9.81
    gap: float = 1e-3
    dt_out: float = 1e-4
    rest: float = 0.02
    f_damp: float = 0.4
    soil_mass: float = 8000.0
    slab_delay: float = 0.002
    slab_gain: float = 0.3
    surface_z: float = 0.5
    radius: float = 0.36
    e_elastic0: float = 50.0
    energy_glitch: object = None   # (time, J) added to ke_soil from that time on
    params: dict = field(default_factory=dict)

    @property
    def v0(self):
        return math.sqrt(2 * self.g * self.h)

    @property
    def z_c(self):
        return self.surface_z + self.radius

    @property
    def z0(self):
        return self.z_c + self.gap

    @property
    def t0(self):
        return (-self.v0 + math.sqrt(self.v0 ** 2 + 2 * self.g * self.gap)) / self.g

    @property
    def V(self):
        return self.v0 + self.g * self.t0

    @property
    def A(self):
        return math.pi * self.m * (self.V + self.g * self.T / 2) / (2 * self.T)

    @property
    def static_slab(self):
        return 0.95 * self.soil_mass * self.g

    # ---- closed-form answers
    def force(self, t):
        tau = np.asarray(t, dtype=float) - self.t0
        x = np.pi * np.clip(tau, 0, self.T) / self.T
        f = self.A * np.sin(x) + 0.5 * self.m * self.g * (1 - np.cos(x))
        return np.where(tau < 0, 0.0, np.where(tau > self.T, self.m * self.g, f))

    def velocity(self, t):
        t = np.asarray(t, dtype=float)
        tau = t - self.t0
        tc = np.clip(tau, 0, self.T)
        x = np.pi * tc / self.T
        v = (-self.V + self.A * self.T / (np.pi * self.m) * (1 - np.cos(x))
             - 0.5 * self.g * (tc + self.T / np.pi * np.sin(x)))
        return np.where(tau < 0, -self.v0 - self.g * t, np.where(tau > self.T, 0.0, v))

    def penetration(self, t):
        tau = np.asarray(t, dtype=float) - self.t0
        tc = np.clip(tau, 0, self.T)
        x = np.pi * tc / self.T
        p = (self.V * tc - self.A * self.T / (np.pi * self.m) * (tc - self.T / np.pi * np.sin(x))
             + 0.5 * self.g * (tc ** 2 / 2 + (self.T / np.pi) ** 2 * (1 - np.cos(x))))
        return np.where(tau < 0, np.nan, p)

    def z(self, t):
        t = np.asarray(t, dtype=float)
        free = self.z0 - self.v0 * t - 0.5 * self.g * t ** 2
        return np.where(t < self.t0, free, self.z_c - np.nan_to_num(self.penetration(t)))

    def acceleration(self, t):
        return self.force(t) / self.m - self.g

    def peak_force(self):
        x = math.pi - math.atan(2 * self.A / (self.m * self.g))
        return self.A * math.sin(x) + 0.5 * self.m * self.g * (1 - math.cos(x)), self.t0 + x * self.T / math.pi

    def max_penetration(self):
        return float(self.penetration(self.t0 + self.T))

    def slab(self, t):
        t = np.asarray(t, dtype=float)
        tau = t - self.slab_delay - self.t0
        extra = np.where((tau >= 0) & (tau <= self.T), self.slab_gain * self.A * np.sin(np.pi * np.clip(tau, 0, self.T) / self.T), 0.0)
        return self.static_slab + self.force(t - self.slab_delay) + extra

    def sensor_weight(self, name):
        return 0.1 * math.exp(-(SENSOR_X[name] / 0.6) ** 2)

    def sensor(self, name, t):
        dyn = self.slab(t) - self.static_slab
        return dyn * self.sensor_weight(name) + self.static_slab * SENSOR_SIZE ** 2 / BED_L ** 2

    def times(self):
        n = int(round((self.t0 + self.T + self.rest) / self.dt_out))
        return np.arange(n + 1) * self.dt_out

    def energy_input(self):
        return 0.5 * self.m * self.v0 ** 2 + self.m * self.g * (self.z0 - (self.z_c - self.max_penetration()))

    def columns(self):
        t = self.times()
        v = self.velocity(t)
        z = self.z(t)
        f = self.force(t)
        ke = 0.5 * self.m * v ** 2
        pe = self.m * self.g * z
        lost = (ke[0] + pe[0]) - (ke + pe)
        ke_soil = np.zeros_like(t)
        if self.energy_glitch is not None:
            tg, de = self.energy_glitch
            ke_soil = np.where(t >= tg, de, 0.0)
        return {
            "time": t, "block_z": z, "block_vz": v, "block_az": f / self.m - self.g, "block_fz": f,
            "slab_fz": self.slab(t), "ke_block": ke, "ke_soil": ke_soil, "pe_block": pe,
            "pe_soil": np.full_like(t, 0.25 * self.soil_mass * self.g),
            "e_damp": self.f_damp * lost, "e_elastic": np.full_like(t, self.e_elastic0),
        }

    def parameters(self):
        p = {"h": self.h, "kn": 1e7, "ks": 5e6, "mu_soil": 0.7, "mu_block": 0.5,
             "alpha_soil": 0.3, "alpha_block": 0.05, "L": BED_L}
        p.update(self.params)
        return p


def write_table(path, columns, units, fmt="%.12e", header=None):
    names = list(columns)
    head = header if header is not None else "# " + " ".join(f"{n}[{units[n]}]" for n in names)
    data = np.column_stack([columns[n] for n in names])
    with open(path, "w") as fh:
        fh.write(head + "\n")
        np.savetxt(fh, data, fmt=fmt)


def write_slab_dump(path, step, x, y, fz):
    with open(path, "w") as fh:
        fh.write(f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{len(x)}\n")
        fh.write("ITEM: BOX BOUNDS pp pp fm\n-1.7 1.7\n-1.7 1.7\n0 1.5\nITEM: ATOMS id x y fz\n")
        for k, (a, b, c) in enumerate(zip(x, y, fz), start=1):
            fh.write(f"{k} {a:.6f} {b:.6f} {c:.10e}\n")


DT_S = 5e-5
DROP_START = 20000


def make_run(path, impact=None, *, seed=1, done=True, failed=None, slab_frames=True, sensors=True,
             frame_every=20, end_reason="rest"):
    """Write a run folder for `impact` at path; return the Impact. end_reason:
    what raw/drop_summary.txt says ended the drop ('rest', 't_max'); None:
    no such file."""
    imp = impact or Impact()
    path = Path(path)
    (path / "raw" / "slab").mkdir(parents=True, exist_ok=True)
    params = imp.parameters()
    meta = {
        "case": path.name, "parameters": params, "seed": seed, "dt_s": DT_S,
        "drop_start_step": DROP_START, "np": 1, "particles": 5592, "bed_thickness_m": 0.5,
        "surface_z_m": imp.surface_z, "block_radius_m": imp.radius, "block_mass_kg": imp.m,
        "drop_height_m": imp.h, "impact_velocity_m_s": imp.v0, "gravity_m_s2": imp.g,
        "soil_mass_kg": imp.soil_mass,
        "sensors": [{"name": n, "x": x, "y": 0.0, "size": SENSOR_SIZE} for n, x in SENSOR_X.items()],
        "liggghts_version": "synthetic", "git_commit": "0" * 40, "wall_time_s": 1.5,
        "command": f"synthetic make_run {path.name}",
    }
    (path / "metadata.json").write_text(json.dumps(meta, indent=1))
    cols = imp.columns()
    write_table(path / "raw" / "timeseries.txt", cols, UNITS)
    t = cols["time"]
    if end_reason is not None:
        (path / "raw" / "drop_summary.txt").write_text(
            f"reason {end_reason}\nend_step {DROP_START + len(t) - 1}\nend_time_s {t[-1]!r}\ndt_s {DT_S!r}\n")
    if sensors:
        sc = {"time": t}
        sc.update({n: imp.sensor(n, t) for n in SENSOR_X})
        write_table(path / "raw" / "sensors.txt", sc, {"time": "s", **{n: "N" for n in SENSOR_X}})
    if slab_frames:
        g1 = np.linspace(-1.6, 1.6, 17)
        X, Y = np.meshgrid(g1, g1)
        X, Y = X.ravel(), Y.ravel()
        w = np.exp(-(X ** 2 + Y ** 2) / 0.5 ** 2)
        w /= w.sum()
        for k in range(0, len(t), frame_every):
            tot = float(imp.slab(t[k]))
            fz = imp.static_slab / len(X) + (tot - imp.static_slab) * w
            step = DROP_START + int(round(t[k] / DT_S))
            write_slab_dump(path / "raw" / "slab" / f"slab.{step}.txt", step, X, Y, fz)
    if failed is not None:
        (path / "FAILED").write_text(failed + "\n")
    elif done:
        (path / "DONE").write_text("")
    return imp
