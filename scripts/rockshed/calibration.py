"""Young's modulus and Poisson's ratio from a triaxial test written by
inputs/calibration.lmp (raw/calibration.txt). The drivers call `fit_run`,
`read_rows` and `table` (rockshed/drivers/calibration.py); by hand:

    scripts/rockshed-run fit-calibration RUNDIR [--fit-strain 5e-5] [--rate R --p0 P ...]
    scripts/rockshed-run fit-calibration --rows TABLE          (the rows of a calibration table)
    scripts/rockshed-run fit-calibration --table TABLE OUTDIR  (OUTDIR/calibration_table.md, .csv)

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
With cal_strain_shear > 0 the loading goes on to large strain, and the
mobilised friction angle phi = asin((sigma_1 - sigma_3) / (sigma_1 + sigma_3)),
sigma_1 = sigma_z, sigma_3 = (sigma_x + sigma_y) / 2 (actual stresses, not
increments), gives
  phi_peak = its largest value,
  phi_cs   = its mean over the last quarter of the axial strain (critical
             state: the volume no longer changes; the dilatancy rate
             d eps_vol / d eps_axial over that quarter says how nearly; a
             specimen still dilating there mobilises more than its
             critical-state angle, so phi_cs is then an estimate from above).
Writes RUNDIR/calibration.json and prints a one-line result.
"""

import argparse
import json
import re
import sys
from pathlib import Path

import numpy as np

from .paths import git_commit
from . import params as P

TARGET_E_PA = 1.2e9
TARGET_NU = 0.27


def read(path):
    lines = Path(path).read_text().splitlines()
    heads = [l for l in lines if l.startswith("#")]
    if not heads:
        raise ValueError(f"{path} has no header line (# time[s] ...)")
    names = [h.split("[")[0] for h in heads[-1][1:].split()]
    try:
        data = np.array([[float(t) for t in l.split()] for l in lines if l.strip() and not l.startswith("#")])
    except ValueError:
        raise ValueError(f"{path} holds a row that is not numbers") from None
    if data.ndim != 2 or len(data) == 0:
        raise ValueError(f"{path} has no rows: the axial loading wrote none (a row every 20 steps); "
                         "see raw/screen.calibration.txt")
    if data.shape[1] != len(names):
        raise ValueError(f"{path}: rows of {data.shape[1]} columns under a header of {len(names)}")
    return {n: data[:, i] for i, n in enumerate(names)}


# How the fit window is set: the CLI's option; the drivers say their own
# (run_calibration.sh takes it from the environment: CAL_FIT_STRAIN).
WINDOW_OPTION = "--fit-strain {}"
MIN_FIT_ROWS = 3


def too_few_rows(rows, fit_strain, ez, rate=None, window=WINDOW_OPTION):
    """Why the fit window holds too few rows, and what to set: a slower
    loading (cal_rate, to the rate that puts MIN_FIT_ROWS rows in the
    window), or a wider window (WINDOW, a format of the setting's name)."""
    text = (f"only {rows} rows within the fit window of {fit_strain:g} axial strain "
            f"(at least {MIN_FIT_ROWS} are needed)")
    loaded = np.sort(ez[ez > 0])
    if len(loaded) < MIN_FIT_ROWS:
        return (f"{text}: the axial loading wrote {len(loaded)} rows in all (a row every 20 steps), to an axial "
                f"strain of {float(ez.max()):.3g}; lower cal_rate or cal_dt_fraction, or raise cal_strain")
    needed = float(loaded[MIN_FIT_ROWS - 1])          # the window that holds MIN_FIT_ROWS rows
    factor = needed / fit_strain
    slower = f"lower cal_rate {factor:.3g}-fold" + (f" (cal_rate <= {rate / factor:.3g} 1/s)" if rate else "")
    return (f"{text}: a row every {needed / MIN_FIT_ROWS:.3g} of axial strain (20 steps of the loading); "
            f"{slower} or cal_dt_fraction, or widen the window to {window.format(f'{needed * 1.01:.3g}')} "
            "(the initial tangent then becomes a secant over that strain)")


def through_origin(x, y):
    return float(np.dot(x, y) / np.dot(x, x))


def analyse(t, fit_strain, rate=None, window=WINDOW_OPTION):
    d = {k: v - v[0] for k, v in t.items()}
    ez = -d["eps_z"]                                   # axial shortening > 0
    q = d["sigma_z"] - 0.5 * (d["sigma_x"] + d["sigma_y"])
    elat = 0.5 * (d["eps_x"] + d["eps_y"])
    if not fit_strain > 0:
        raise ValueError(f"the fit window must be an axial strain > 0, got {fit_strain:g} "
                         f"({window.format(fit_strain)})")
    m = (ez > 0) & (ez <= fit_strain * (1 + 1e-9))
    if m.sum() < MIN_FIT_ROWS:
        raise ValueError(too_few_rows(int(m.sum()), fit_strain, ez, rate, window))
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
    res = friction_angles(t, ez)
    res.update({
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
    })
    return res


# Shorter loadings give no friction angle: the peak may not have come yet.
MIN_SHEAR_STRAIN = 0.05


def friction_angles(t, ez):
    """Peak and critical-state friction angles (degrees) of a loading to
    large strain; None for each when the loading stopped below
    MIN_SHEAR_STRAIN."""
    out = {"phi_peak_deg": None, "axial_strain_at_peak": None, "phi_cs_deg": None, "phi_cs_sd_deg": None,
           "dilatancy_rate_cs": None, "solid_fraction_end": float(t["phi"][-1])}
    if ez[-1] < MIN_SHEAR_STRAIN:
        return out
    s1 = t["sigma_z"]
    s3 = 0.5 * (t["sigma_x"] + t["sigma_y"])
    phi = np.degrees(np.arcsin(np.clip((s1 - s3) / (s1 + s3), -1.0, 1.0)))
    k = int(np.argmax(phi))
    last = ez >= 0.75 * ez[-1]
    # volumetric strain, compression positive
    ev = -((t["eps_x"] - t["eps_x"][0]) + (t["eps_y"] - t["eps_y"][0]) + (t["eps_z"] - t["eps_z"][0]))
    slope = np.polyfit(ez[last], ev[last], 1)[0]
    out.update({
        "phi_peak_deg": float(phi[k]),
        "axial_strain_at_peak": float(ez[k]),
        "phi_cs_deg": float(phi[last].mean()),
        "phi_cs_sd_deg": float(phi[last].std()),
        "dilatancy_rate_cs": float(slope),
    })
    return out


# A case names a folder and OUTDIR/<case>.log and .args beside it: a plain
# name inside OUTDIR, never a path, nor a file of the table itself.
CASE_NAME = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_.+=-]*$")
CASE_NAME_MAX = 100
TABLE_FILES = ("calibration_table.md", "calibration_table.csv", "provenance.json")
CASE_SUFFIXES = (".log", ".args")


def case_name_problem(name):
    """Why NAME cannot be a case of a calibration table (None if it can)."""
    if not CASE_NAME.match(name):
        return (f"case name '{name[:60]}' may hold only letters, digits and _ . + = - and must start with a "
                "letter, a digit or _ (it names a folder inside OUTDIR)")
    if len(name) > CASE_NAME_MAX:
        return f"case name '{name[:40]}...' has {len(name)} characters, at most {CASE_NAME_MAX}"
    if name in TABLE_FILES:
        return (f"case name '{name}' is a file of the table itself ({', '.join(TABLE_FILES)}); "
                "choose another")
    if name.endswith(CASE_SUFFIXES):
        return (f"case name '{name}' ends like the log or the arguments of another case "
                f"({', '.join(CASE_SUFFIXES)}); choose another")
    return None


def read_rows(table):
    """[(case, [NAME=VALUE, ...])] of a calibration table (format: the head
    of inputs/calibration/cushion.txt); the common line's assignments come
    first, so that a row's own win. At most one common line, before the
    header (it applies to every row); a case name is a plain folder name
    (case_name_problem). ValueError names the line."""
    common, names, rows = [], None, []
    common_line = None
    for lineno, raw in enumerate(Path(table).read_text().splitlines(), 1):
        f = raw.split("#", 1)[0].split()
        if not f:
            continue
        if f[0] == "common":
            if common_line is not None:
                raise ValueError(f"{table}:{lineno}: a second 'common' line (the first is line {common_line}); "
                                 "give every common parameter on one line")
            if names is not None:
                raise ValueError(f"{table}:{lineno}: the 'common' line must come before the header 'case "
                                 "NAME ...' (it applies to every row)")
            common, common_line = f[1:], lineno
            bad = [a for a in common if "=" not in a]
            if bad:
                raise ValueError(f"{table}:{lineno}: '{bad[0]}' on the 'common' line is not NAME=VALUE")
        elif names is None:
            if f[0] != "case":
                raise ValueError(f"{table}:{lineno}: expected the header 'case NAME ...', got '{raw.strip()}'")
            names = f[1:]
        else:
            if len(f) != len(names) + 1:
                raise ValueError(f"{table}:{lineno}: {len(f)} fields, the header has {len(names) + 1}")
            why = case_name_problem(f[0])
            if why:
                raise ValueError(f"{table}:{lineno}: {why}")
            rows.append((f[0], common + [f"{n}={v}" for n, v in zip(names, f[1:])]))
    seen = {}
    for c, _ in rows:
        seen[c] = seen.get(c, 0) + 1
    twice = [c for c, n in seen.items() if n > 1]
    if twice:
        raise ValueError(f"{table}: case name '{twice[0]}' appears twice")
    return rows


def common_parameters(table):
    """The assignments of the table's common line (read_rows' rule)."""
    for raw in Path(table).read_text().splitlines():
        f = raw.split("#", 1)[0].split()
        if f and f[0] == "common":
            return f[1:]
    return []


TABLE_COLUMNS = [  # (heading, key of calibration.json or of the row, format)
    ("case", "case", "{}"), ("mu_roll", "mu_roll", "{}"), ("sigma_3 (kPa)", "p0_kPa", "{:g}"),
    ("spheres", "particles", "{}"), ("solid fraction at sigma_3", "solid_fraction", "{:.3f}"),
    ("E (MPa)", "E_MPa", "{:.2f}"), ("nu", "nu", "{:.2f}"),
    ("phi_peak (deg)", "phi_peak_deg", "{:.1f}"), ("at axial strain", "axial_strain_at_peak", "{:.3f}"),
    ("phi_cs: phi over the last quarter (deg)", "phi_cs_deg", "{:.1f}"),
    ("dilatancy rate there", "dilatancy_rate_cs", "{:.3f}"),
    ("solid fraction at the end", "solid_fraction_end", "{:.3f}"),
    ("inertial number (shear)", "inertial_shear", "{:.1e}"),
]


PREPARED_COLUMNS = [("solid fraction target (cal_phi_target)", "phi_target", "{:.4f}"),
                    ("compression friction found (compact_mu)", "compact_mu_chosen", "{:.4g}")]


def table(table_path, outdir, prog="calibration.py"):
    """OUTDIR/calibration_table.md and .csv from the tests of a table; 1 if
    a test is not done (its row is left out), else 0. PROG: the command the
    line printed is said to come from."""
    import csv
    import re
    outdir = Path(outdir)
    out, missing = [], []
    for case, args in read_rows(table_path):
        d = outdir / case
        if not (d / "DONE").exists():
            missing.append(case)
            continue
        res = json.loads((d / "calibration.json").read_text())
        kv = dict(a.split("=", 1) for a in args)
        if "soil" in kv and "mu_roll" not in kv:      # a soil of inputs/soils.txt sets it
            kv["mu_roll"] = P.parse_assignments(args)["mu_roll"][1]
        screen = (d / "raw" / "screen.calibration.txt").read_text(errors="replace")
        m = re.search(r"ROCKSHED-SHEAR: .*inertial number ([-+0-9.eE]+)", screen)
        res.update(case=case, mu_roll=kv.get("mu_roll", "0"), p0_kPa=res["confining_stress_Pa"] / 1e3,
                   E_MPa=res["E_Pa"] / 1e6, inertial_shear=float(m.group(1)) if m else None)
        out.append(res)
    commits = sorted({r["git_commit"][:12] for r in out if r.get("git_commit")})
    commit = ("commit " + ", ".join(commits)) if commits else "commit not recorded in the tests (provenance.json)"
    version = ""
    for res in out:
        m = re.search(r"LIGGGHTS \(([^)]*)\)", (outdir / res["case"] / "raw" / "screen.calibration.txt")
                      .read_text(errors="replace"))
        version = m.group(1) if m else version
    fmt = lambda r, k, f: "n/a" if r.get(k) is None else f.format(r[k])  # noqa: E731
    columns = list(TABLE_COLUMNS)
    # a prepared specimen (cal_phi_target): its target and the friction its
    # search chose, so that the table shows what the specimen was made to be
    for r in out:
        prep = r.get("preparation") or {}
        r["phi_target"], r["compact_mu_chosen"] = prep.get("phi_target"), prep.get("compact_mu")
    if any(r["phi_target"] for r in out):
        columns += PREPARED_COLUMNS
    lines = ["| " + " | ".join(h for h, _, _ in columns) + " |",
             "|" + "---|" * len(columns)]
    lines += ["| " + " | ".join(fmt(r, k, f) for _, k, f in columns) + " |" for r in out]
    common = common_parameters(table_path)
    lines += ["", f"Tests of `{Path(table_path).name}` (common parameters: {' '.join(common) or 'none'}), "
              f"{commit}, LIGGGHTS {version or 'version unknown'}."]
    if missing:
        lines.append(f"Not done (no DONE in their folders): {', '.join(missing)}.")
    (outdir / "calibration_table.md").write_text("\n".join(lines) + "\n")
    with open(outdir / "calibration_table.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow([k for _, k, _ in columns])
        for r in out:
            w.writerow(["" if r.get(k) is None else r[k] for _, k, _ in columns])
    print(f"{prog}: {len(out)} tests in {outdir / 'calibration_table.md'}"
          + (f"; not done: {', '.join(missing)}" if missing else ""))
    return 1 if missing else 0


def fit_run(rundir, fit_strain, rate, p0, inertial, particles, size=None, window=WINDOW_OPTION, extra=None):
    """The fit of the triaxial test in RUNDIR (RUNDIR/raw/calibration.txt)
    into RUNDIR/calibration.json; the result lines to print. RATE, P0,
    INERTIAL, PARTICLES are recorded as given (the driver reads them from
    the screen output and the parameters). SIZE is accepted for the CLI's
    --size but not recorded: calibration.json never held it. WINDOW: how
    the user sets the fit window, for the message of a window too narrow.
    EXTRA: more entries of calibration.json (the preparation's record)."""
    run = Path(rundir)
    t = read(run / "raw" / "calibration.txt")
    res = analyse(t, fit_strain, rate, window)
    res.update({
        "strain_rate_1_s": rate,
        "confining_stress_Pa": p0,
        "inertial_number": inertial,
        "particles": particles,
        "target_E_Pa": TARGET_E_PA,
        "target_nu": TARGET_NU,
        "E_over_target": res["E_Pa"] / TARGET_E_PA,
        "test": "drained triaxial compression, constant lateral stress, periodic cube",
        "git_commit": git_commit(),
    })
    # the preparation to a solid fraction (drivers/calibration.py), when any;
    # a fit again (fit-calibration) keeps the record the test wrote
    if extra is None and (run / "calibration.json").is_file():
        try:
            old = json.loads((run / "calibration.json").read_text())
        except ValueError:
            old = {}
        extra = {k: old[k] for k in ("preparation",) if k in old}
    res.update(extra or {})
    (run / "calibration.json").write_text(json.dumps(res, indent=2) + "\n")
    lines = [f"calibration: E = {res['E_Pa'] / 1e6:.3g} MPa (target {TARGET_E_PA / 1e9:g} GPa, ratio "
             f"{res['E_over_target']:.3g}), nu = {res['nu']:.3f} (target {TARGET_NU}); Hooke check "
             f"E = {res['E_hooke_Pa'] / 1e6:.3g} MPa, nu = {res['nu_hooke']:.3f}; solid fraction "
             f"{res['solid_fraction']:.3f}; {res['fit_rows']} rows over {fit_strain:g} axial strain"]
    if res["phi_peak_deg"] is not None:
        lines.append(f"calibration: friction angle peak {res['phi_peak_deg']:.1f} deg at axial strain "
                     f"{res['axial_strain_at_peak']:.3f}, critical state {res['phi_cs_deg']:.1f} deg "
                     f"(sd {res['phi_cs_sd_deg']:.1f} deg, dilatancy rate {res['dilatancy_rate_cs']:.3f}) over "
                     f"the last quarter of {res['axial_strain_end']:.3f}")
    return lines


def main(argv=None):
    argv = sys.argv[1:] if argv is None else list(argv)
    try:
        if argv[:1] == ["--rows"] and len(argv) == 2:
            for case, args in read_rows(argv[1]):
                print(case + "\t" + " ".join(args))
            return 0
        if argv[:1] == ["--table"] and len(argv) == 3:
            return table(argv[1], argv[2])
    except (OSError, ValueError) as e:
        print(f"calibration.py: {e}", file=sys.stderr)
        return 2
    ap = argparse.ArgumentParser(prog="rockshed-run fit-calibration", description=__doc__.split("\n")[0])
    ap.add_argument("rundir")
    ap.add_argument("--fit-strain", type=float, default=5e-5)
    ap.add_argument("--rate", type=float, default=None)
    ap.add_argument("--p0", type=float, default=None)
    ap.add_argument("--size", type=float, default=None)
    ap.add_argument("--inertial", type=float, default=None)
    ap.add_argument("--particles", type=int, default=None)
    a = ap.parse_args(argv)
    for line in fit_run(a.rundir, a.fit_strain, a.rate, a.p0, a.inertial, a.particles, a.size):
        print(line)
    return 0


if __name__ == "__main__":
    sys.exit(main())
