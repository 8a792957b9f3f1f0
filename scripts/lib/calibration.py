"""Young's modulus and Poisson's ratio from a triaxial test written by
inputs/calibration.lmp (raw/calibration.txt), run with /usr/bin/python3:

    calibration.py RUNDIR [--fit-strain 5e-5] [--rate R --p0 P ...]

Definitions (compression positive for stresses, strains eps = ln(L/L0),
increments from the start of the axial loading, first row of the file):
  q       = sigma_z - (sigma_x + sigma_y) / 2        deviatoric stress
  eps_lat = (eps_x + eps_y) / 2
  E       = slope of q against -eps_z                 (least squares, through 0)
  nu      = slope of eps_lat against -eps_z
over the first fit-strain of axial strain (initial tangent: the packing is
elastic only at the smallest strains). As a check that the lateral servo
kept sigma_3 constant enough, the same data are also fitted with isotropic
Hooke's law on all three axes, using the actual stress increments.
Writes RUNDIR/calibration.json and prints a one-line result.
"""

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

TARGET_E_PA = 1.2e9
TARGET_NU = 0.27


def read(path):
    lines = Path(path).read_text().splitlines()
    header = [l for l in lines if l.startswith("#")][-1][1:].split()
    names = [h.split("[")[0] for h in header]
    data = np.array([[float(t) for t in l.split()] for l in lines if l.strip() and not l.startswith("#")])
    return {n: data[:, i] for i, n in enumerate(names)}


def through_origin(x, y):
    return float(np.dot(x, y) / np.dot(x, x))


def analyse(t, fit_strain):
    d = {k: v - v[0] for k, v in t.items()}
    ez = -d["eps_z"]                                   # axial shortening > 0
    q = d["sigma_z"] - 0.5 * (d["sigma_x"] + d["sigma_y"])
    elat = 0.5 * (d["eps_x"] + d["eps_y"])
    m = (ez > 0) & (ez <= fit_strain * (1 + 1e-9))
    if m.sum() < 3:
        raise ValueError(f"only {int(m.sum())} rows within the fit strain {fit_strain:g}; "
                         "lower cal_rate or raise --fit-strain")
    E = through_origin(ez[m], q[m])
    nu = through_origin(ez[m], elat[m])
    # Hooke on every axis: -d eps_i = (d sig_i - nu (d sig_j + d sig_k)) / E
    rows, rhs = [], []
    axes = ("x", "y", "z")
    for k in np.nonzero(m)[0]:
        for i, a in enumerate(axes):
            others = [b for b in axes if b != a]
            rows.append([d["sigma_" + a][k], -(d["sigma_" + others[0]][k] + d["sigma_" + others[1]][k])])
            rhs.append(-d["eps_" + a][k])
    (inv_E, nu_over_E), *_ = np.linalg.lstsq(np.array(rows), np.array(rhs), rcond=None)
    lateral = 0.5 * (t["sigma_x"] + t["sigma_y"])
    end = len(ez) - 1
    return {
        "E_Pa": E,
        "nu": nu,
        "fit_axial_strain": fit_strain,
        "fit_rows": int(m.sum()),
        "E_hooke_Pa": float(1.0 / inv_E) if inv_E > 0 else float("nan"),
        "nu_hooke": float(nu_over_E / inv_E) if inv_E > 0 else float("nan"),
        "E_secant_end_Pa": float(q[end] / ez[end]) if ez[end] > 0 else float("nan"),
        "axial_strain_end": float(ez[end]),
        "lateral_stress_range_Pa": [float(lateral.min()), float(lateral.max())],
        "solid_fraction": float(t["phi"][0]),
        "kinetic_energy_max_J": float(t["ke"].max()),
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("rundir")
    ap.add_argument("--fit-strain", type=float, default=5e-5)
    ap.add_argument("--rate", type=float, default=None)
    ap.add_argument("--p0", type=float, default=None)
    ap.add_argument("--size", type=float, default=None)
    ap.add_argument("--inertial", type=float, default=None)
    ap.add_argument("--particles", type=int, default=None)
    a = ap.parse_args(argv)
    run = Path(a.rundir)
    t = read(run / "raw" / "calibration.txt")
    res = analyse(t, a.fit_strain)
    res.update({
        "strain_rate_1_s": a.rate,
        "confining_stress_Pa": a.p0,
        "inertial_number": a.inertial,
        "particles": a.particles,
        "target_E_Pa": TARGET_E_PA,
        "target_nu": TARGET_NU,
        "E_over_target": res["E_Pa"] / TARGET_E_PA,
        "test": "drained triaxial compression, constant lateral stress, periodic cube",
    })
    (run / "calibration.json").write_text(json.dumps(res, indent=2) + "\n")
    print(f"calibration: E = {res['E_Pa'] / 1e6:.3g} MPa (target {TARGET_E_PA / 1e9:g} GPa, ratio "
          f"{res['E_over_target']:.3g}), nu = {res['nu']:.3f} (target {TARGET_NU}); Hooke check "
          f"E = {res['E_hooke_Pa'] / 1e6:.3g} MPa, nu = {res['nu_hooke']:.3f}; solid fraction "
          f"{res['solid_fraction']:.3f}; {res['fit_rows']} rows over {a.fit_strain:g} axial strain")
    return 0


if __name__ == "__main__":
    sys.exit(main())
