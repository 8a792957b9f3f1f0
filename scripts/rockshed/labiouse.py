"""The model held against the design formula of Labiouse et al. (1996), like
for like (`rockshed-post labiouse`, docs/validation.md).

Every drop of a sweep (the matrix of inputs/sweeps/labiouse.txt) is compared
with the formula evaluated with the plate modulus M_E measured on its own bed
(scripts/run_platetest.sh on the same [bed] parameters). The model's impact
force is the block's mass times its peak deceleration, the way the tests
measured it (an accelerometer on the block); the formula was fitted to those
measurements.

The exponents on weight and height are fitted over the whole matrix by least
squares on logarithms, with one intercept per packing (the packings differ in
level, not in scaling), after the formula's own R^0.2 is divided out: the
matrix's blocks share one density, so R grows as m^(1/3) and a fit on mass
alone would measure 0.6 + 0.2/3, not the formula's 0.6.
"""

import csv
import json
import math
from pathlib import Path

import numpy as np

from . import params as P
from .design import labiouse_peak_force_N
from .errors import InputFileError
from .plotting import fmt
from .sweep import read_summary_csv

FORMULA_EXPONENT = 0.6
MODULI = {"ME1": "plate_modulus_ME1_Pa", "ME2": "plate_modulus_ME2_Pa"}
# The [bed] parameters that tell two beds apart in a sweep's summary.csv and
# a plate test's summary.json: every one of them, as params.bed_parameters
# names them, except the size-class seed the driver derives from seed.
CSV_PARAM = "param."


def bed_of(values):
    """The bed parameters (with sentinels resolved) as a comparable tuple."""
    eff = P.effective_values(values)
    try:
        bed = P.bed_parameters(eff)
    except KeyError as e:
        raise ValueError(f"no value for the bed parameter {e.args[0]}") from None
    bed.pop("seed_psd", None)
    return tuple(sorted((k, float(v) if isinstance(v, (int, float)) else v) for k, v in bed.items()))


# ---------------------------------------------------------------- inputs

def read_plate_tests(folder):
    """The plate tests under FOLDER: each subfolder (or FOLDER itself) with a
    plate test's summary.json. Returns a list of dicts with 'bed' (tuple),
    'seed', 'thickness_m', 'plate_diameter_m', 'ME1_Pa', 'ME2_Pa', 'path'."""
    folder = Path(folder)
    if not folder.is_dir():
        raise InputFileError(folder, "not a directory (the plate tests: a folder of scripts/run_platetest.sh OUTDIRs)")
    candidates = [folder] + sorted(p for p in folder.iterdir() if p.is_dir())
    tests = []
    for d in candidates:
        sj = d / "summary.json"
        if not sj.is_file():
            continue
        try:
            s = json.loads(sj.read_text())
        except ValueError as e:
            raise InputFileError(sj, f"not JSON: {e}") from None
        if not isinstance(s, dict) or MODULI["ME1"] not in s:
            continue  # a drop or something else: not a plate test
        par = s.get("parameters")
        # run_platetest.sh writes {"bed": {...}, "plate": {...}}
        if not (isinstance(par, dict) and isinstance(par.get("bed"), dict) and isinstance(par.get("plate"), dict)):
            raise InputFileError(sj, "no 'parameters' object with 'bed' and 'plate' (not written by "
                                     "scripts/run_platetest.sh?)")
        par = dict(par["bed"], **par["plate"])
        try:
            bed = bed_of(par)
        except ValueError as e:
            raise InputFileError(sj, str(e)) from None
        tests.append({"bed": bed, "seed": par.get("seed"), "thickness_m": par.get("thickness"),
                      "plate_diameter_m": par.get("plate_diameter"), "plate_bed_p": par.get("plate_bed_p", 0),
                      "ME1_Pa": s.get(MODULI["ME1"]), "ME2_Pa": s.get(MODULI["ME2"]), "path": d})
    if not tests:
        raise InputFileError(folder, f"no plate test found (a summary.json with {MODULI['ME1']} in it "
                                     "or in a subfolder): run scripts/run_platetest.sh first")
    return tests


def read_drops(sweepdir):
    """The finished drops of a sweep folder (or a stored results-ref/sweeps
    folder) from its summary.csv: dicts with the case's bed, block, height
    and responses."""
    path = Path(sweepdir) / "summary.csv"
    if not path.is_file():
        raise InputFileError(path, "file not found (run scripts/rockshed-post sweep on the sweep folder first)")
    _, rows = read_summary_csv(path)
    drops = []
    for r in rows:
        if r.get("status") != "done":
            continue
        values = {k[len(CSV_PARAM):]: v for k, v in r.items() if k.startswith(CSV_PARAM)}
        try:
            drops.append(drop_of(r["case"], values, r))
        except ValueError as e:
            raise InputFileError(path, f"case {r.get('case')}: {e}") from None
    if not drops:
        raise InputFileError(path, "no finished case (status done)")
    return drops


DROP_NEEDS = ("block_mass_kg", "block_radius_m", "drop_height_m", "peak_block_acceleration_m_s2",
              "peak_slab_force_N", "static_slab_force_N", "gravity_m_s2")


def drop_of(case, values, summary):
    """One drop for compare(), from its parameters and its summary's
    measures; ValueError naming what is missing."""
    bed = bed_of(values)
    missing = [k for k in DROP_NEEDS if not isinstance(summary.get(k), (int, float))]
    if missing:
        raise ValueError(f"no number for {', '.join(missing)}")
    s = summary
    return {"case": case, "bed": bed, "seed": values.get("seed"), "thickness_m": values.get("thickness"),
            "mass_kg": s["block_mass_kg"], "radius_m": s["block_radius_m"], "h_m": s["drop_height_m"],
            "g": s["gravity_m_s2"], "impact_force_N": s["block_mass_kg"] * s["peak_block_acceleration_m_s2"],
            "peak_block_force_N": s.get("peak_block_force_N"), "peak_slab_force_N": s["peak_slab_force_N"],
            "static_slab_force_N": s["static_slab_force_N"]}


# ---------------------------------------------------------------- statistics

def t975(dof):
    from scipy.stats import t
    return float(t.ppf(0.975, dof))


def mean_sd(x):
    """Mean, SD and count of the finite values (NaN, NaN, 0 if none)."""
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    if not len(x):
        return math.nan, math.nan, 0
    return float(np.mean(x)), (float(np.std(x, ddof=1)) if len(x) > 1 else math.nan), len(x)


def fit_exponents(drops):
    """log(F / R^0.2) = c_packing + a log(m g) + b log(H), least squares.
    Returns {a, b, a_ci, b_ci (95 % half-widths), dof, n, packings, rms} or
    None when the matrix cannot determine both exponents."""
    seeds = sorted({d["seed"] for d in drops})
    rows, y = [], []
    for d in drops:
        if d["h_m"] <= 0:
            continue
        rows.append([math.log(d["mass_kg"] * d["g"]), math.log(d["h_m"])]
                    + [1.0 if d["seed"] == s else 0.0 for s in seeds])
        y.append(math.log(d["impact_force_N"] / d["radius_m"] ** 0.2))
    X, y = np.array(rows), np.array(y)
    n, p = X.shape if X.size else (0, 0)
    if n <= p or np.linalg.matrix_rank(X) < p:
        return None
    coef, *_ = np.linalg.lstsq(X, y, rcond=None)
    resid = y - X @ coef
    dof = n - p
    s2 = float(resid @ resid) / dof
    cov = s2 * np.linalg.inv(X.T @ X)
    t = t975(dof)
    return {"a": float(coef[0]), "b": float(coef[1]), "a_ci": t * math.sqrt(cov[0, 0]),
            "b_ci": t * math.sqrt(cov[1, 1]), "dof": dof, "n": n, "packings": len(seeds),
            "rms": math.sqrt(s2)}


# ---------------------------------------------------------------- comparison

def _procedure(t, plate_diameter, plate_bed_p):
    """Is plate test t of the given diameter and bedding stress?"""
    return (t["plate_diameter_m"] is not None and abs(t["plate_diameter_m"] - plate_diameter) <= 1e-9
            and abs((t.get("plate_bed_p") or 0) - plate_bed_p) <= 1e-9 * max(1.0, plate_bed_p))


def compare(drops, plates, modulus="ME1", plate_diameter=0.3, plate_bed_p=0.0):
    """Each drop with the formula at the M_E of its own bed, from the plate
    tests of one procedure (diameter, bedding stress). Returns (rows,
    unmatched case names)."""
    key = {"ME1": "ME1_Pa", "ME2": "ME2_Pa"}[modulus]
    by_bed = {}
    for t in plates:
        if not _procedure(t, plate_diameter, plate_bed_p):
            continue
        if not isinstance(t[key], (int, float)) or not t[key] > 0:
            continue
        by_bed.setdefault(t["bed"], []).append(t)
    rows, unmatched = [], []
    for d in drops:
        tests = by_bed.get(d["bed"])
        # a drop without a plate test of its bed keeps its own measures (the
        # fitted exponents and the slab load need no M_E); only the formula's
        # columns are undefined
        me = f = math.nan
        if tests:
            me = float(np.mean([t[key] for t in tests]))
            f = labiouse_peak_force_N(me, d["radius_m"], d["mass_kg"], d["h_m"], d["g"])
        else:
            unmatched.append(d["case"])
        rows.append(dict(d, ME_Pa=me, formula_N=f, ratio=d["impact_force_N"] / f if f > 0 else math.nan,
                         # what the impact adds to the slab: the DEM total less
                         # the soil's (and resting block's) static load
                         slab_over_block=(d["peak_slab_force_N"] - d["static_slab_force_N"]) / d["impact_force_N"]))
    return rows, unmatched


def reference_thickness(rows):
    """The cushion of the matrix: the thickness most cases share."""
    counts = {}
    for r in rows:
        counts[r["thickness_m"]] = counts.get(r["thickness_m"], 0) + 1
    return max(counts, key=lambda k: (counts[k], -k)) if counts else None


def _ratio(q, cases):
    """mean ± SD of the ratios, with their count when fewer cases have one."""
    text = _pm(*q[:2])
    return text if q[2] == cases or not q[2] else f"{text} (of {q[2]})"


def _kn(v):
    return f"{v / 1e3:.0f}"


def _pm(m, s, digits=2):
    if not math.isfinite(m):
        return "-"
    return f"{m:.{digits}f} ± {s:.{digits}f}" if math.isfinite(s) else f"{m:.{digits}f}"


def markdown(rows, plates, fit, modulus, plate_diameter, unmatched, plate_bed_p=0.0):
    t_ref = reference_thickness(rows)
    out = [f"Formula: Labiouse et al. (1996), F = 1.765 M_E^0.4 R^0.2 (m g)^0.6 H^0.6 (kN, kPa, m), "
           f"with M_E = {modulus} of a {plate_diameter * 1e3:.0f} mm plate test on each case's own bed"
           + (f" (pressed in at {plate_bed_p / 1e3:g} kPa first). " if plate_bed_p else " (the command's defaults). ")
           +
           "Model: block mass x peak deceleration. Ratio = model / formula; ± one standard deviation "
           "over packings. Slab's rise: the peak slab load (DEM total) less its static value before the "
           "impact (the soil's weight), what the impact adds.", ""]
    # plate moduli per thickness
    # every plate test found, by procedure: the size effect beside the one used
    out += ["| cushion [m] | plate [mm] | pressed in at [kPa] | plate tests | M_E1 [MPa] | M_E2 [MPa] |",
            "|---|---|---|---|---|---|"]
    procs = sorted({(t["thickness_m"], t["plate_diameter_m"], t.get("plate_bed_p") or 0) for t in plates
                    if t["plate_diameter_m"] is not None})
    for th, dia, bp in procs:
        ts = [t for t in plates if t["thickness_m"] == th and _procedure(t, dia, bp)]
        num = lambda k: [t[k] / 1e6 for t in ts if isinstance(t[k], (int, float))]  # noqa: E731
        m1, m2 = mean_sd(num("ME1_Pa")), mean_sd(num("ME2_Pa"))
        used = " (used)" if dia == plate_diameter and bp == plate_bed_p else ""
        out.append(f"| {fmt(th)} | {dia * 1e3:.0f}{used} | {fmt(bp / 1e3)} | {len(ts)} | {_pm(m1[0], m1[1])} | "
                   f"{_pm(m2[0], m2[1])} |")
    out.append("")
    # the matrix
    matrix = [r for r in rows if r["thickness_m"] == t_ref]
    out += [f"Cushion {fmt(t_ref)} m:", "",
            "| block [kg] | H [m] | cases | model [kN] | formula [kN] | model / formula | slab's rise / model |",
            "|---|---|---|---|---|---|---|"]
    cells = sorted({(r["mass_kg"], r["h_m"]) for r in matrix})
    for m, h in cells:
        rs = [r for r in matrix if r["mass_kg"] == m and r["h_m"] == h]
        fm, fs, n = mean_sd([r["impact_force_N"] / 1e3 for r in rs])
        ff = mean_sd([r["formula_N"] / 1e3 for r in rs])[0]
        q = mean_sd([r["ratio"] for r in rs])
        sb = mean_sd([r["slab_over_block"] for r in rs])
        out.append(f"| {fmt(m)} | {fmt(h)} | {n} | {_pm(fm, fs, 0)} | {_pm(ff, math.nan, 0)} | {_ratio(q, n)} | "
                   f"{_pm(*sb[:2])} |")
    q = mean_sd([r["ratio"] for r in matrix])
    if q[2]:
        lo, hi = np.nanmin([r["ratio"] for r in matrix]), np.nanmax([r["ratio"] for r in matrix])
        out += ["", f"All {q[2]} cases of the matrix: model / formula = {_pm(q[0], q[1])} "
                    f"(from {lo:.2f} to {hi:.2f})."]
    if fit:
        out += ["", f"Exponents fitted over the matrix ({fit['n']} cases, one intercept per packing, "
                    f"{fit['dof']} degrees of freedom, rms residual {fit['rms']:.3f} in ln F), "
                    "with their 95 % intervals:", "",
                "| exponent | model | formula |", "|---|---|---|",
                f"| on the weight m g (R^0.2 divided out) | {fit['a']:.3f} ± {fit['a_ci']:.3f} | {FORMULA_EXPONENT} |",
                f"| on the height H | {fit['b']:.3f} ± {fit['b_ci']:.3f} | {FORMULA_EXPONENT} |"]
    # the cushion's thickness
    series = [r for r in rows if r["mass_kg"] == 500 and r["h_m"] == 10]
    ths = sorted({r["thickness_m"] for r in series})
    if len(ths) > 1:
        out += ["", "500 kg from 10 m on three cushions:", "",
                "| cushion [m] | cases | M_E [MPa] | model [kN] | formula [kN] | model / formula | "
                "peak slab load [kN] | slab's rise / model |", "|---|---|---|---|---|---|---|---|"]
        for th in ths:
            rs = [r for r in series if r["thickness_m"] == th]
            me = mean_sd([r["ME_Pa"] / 1e6 for r in rs])
            fm = mean_sd([r["impact_force_N"] / 1e3 for r in rs])
            ff = mean_sd([r["formula_N"] / 1e3 for r in rs])
            q = mean_sd([r["ratio"] for r in rs])
            sl = mean_sd([r["peak_slab_force_N"] / 1e3 for r in rs])
            sb = mean_sd([r["slab_over_block"] for r in rs])
            out.append(f"| {fmt(th)} | {fm[2]} | {_pm(*me[:2])} | {_pm(fm[0], fm[1], 0)} | {_pm(ff[0], math.nan, 0)} | "
                       f"{_ratio(q, fm[2])} | {_pm(sl[0], sl[1], 0)} | {_pm(*sb[:2])} |")
    if unmatched:
        out += ["", f"No plate test of their bed (no formula value; their own measures are in): "
                    f"{', '.join(unmatched)}."]
    return "\n".join(out) + "\n"


def write_csv(path, rows):
    cols = ["case", "seed", "thickness_m", "mass_kg", "radius_m", "h_m", "ME_Pa", "impact_force_N",
            "formula_N", "ratio", "peak_slab_force_N", "static_slab_force_N", "slab_over_block"]
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for r in rows:
            w.writerow([r[c] if not isinstance(r[c], float) else f"{r[c]:.6g}" for c in cols])


def figure(rows, fit, path, modulus):
    from .plotting import plt, DPI
    t_ref = reference_thickness(rows)
    matrix = [r for r in rows if r["thickness_m"] == t_ref]
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.6))
    colours = {}
    for k, m in enumerate(sorted({r["mass_kg"] for r in matrix})):
        colours[m] = f"C{k}"
        rs = [r for r in matrix if r["mass_kg"] == m]
        hs = sorted({r["h_m"] for r in rs})
        fm = [mean_sd([r["impact_force_N"] / 1e3 for r in rs if r["h_m"] == h]) for h in hs]
        ax1.errorbar(hs, [f[0] for f in fm], yerr=[0 if not math.isfinite(f[1]) else f[1] for f in fm],
                     fmt="o", color=colours[m], capsize=3, label=f"model, {fmt(m)} kg")
        me = mean_sd([r["ME_Pa"] for r in rs])[0]
        hh = np.geomspace(min(hs) * 0.8, max(hs) * 1.25, 50)
        if math.isfinite(me):
            ax1.plot(hh, labiouse_peak_force_N(me, rs[0]["radius_m"], m, hh, rs[0]["g"]) / 1e3, "--",
                     color=colours[m], label=f"formula, {fmt(m)} kg, M_E = {me / 1e6:.2f} MPa")
    ax1.set(xscale="log", yscale="log", xlabel="drop height H [m]", ylabel="peak impact force [kN]",
            title=f"cushion {fmt(t_ref)} m: model (mean ± SD over packings) and formula")
    ax1.legend(fontsize=7)
    rows = [r for r in rows if math.isfinite(r["formula_N"])]
    for r in rows:
        marker = "o" if r["thickness_m"] == t_ref else ("v" if r["thickness_m"] < t_ref else "^")
        ax2.plot(r["formula_N"] / 1e3, r["impact_force_N"] / 1e3, marker, ms=4,
                 color=colours.get(r["mass_kg"], "k"), alpha=0.7)
    if not rows:
        ax2.text(0.5, 0.5, "no plate test of these beds", ha="center", transform=ax2.transAxes)
        lim = None
    else:
        lim = [min(min(r["formula_N"], r["impact_force_N"]) for r in rows) / 1e3 * 0.8,
               max(max(r["formula_N"], r["impact_force_N"]) for r in rows) / 1e3 * 1.25]
        ax2.plot(lim, lim, "k-", lw=1, label="model = formula")
        ax2.set(xscale="log", yscale="log", xlim=lim, ylim=lim, xlabel=f"formula with the bed's {modulus} [kN]",
                ylabel="model [kN]", title="case by case (▼ thinner, ▲ thicker cushion)")
        ax2.legend(fontsize=7)
    if fit:
        fig.suptitle(f"fitted exponents: weight {fit['a']:.2f} ± {fit['a_ci']:.2f}, "
                     f"height {fit['b']:.2f} ± {fit['b_ci']:.2f} (formula 0.6, 0.6; 95 %)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


def run(sweepdir, platedir, out=None, modulus="ME1", plate_diameter=0.3, plate_bed_p=0.0):
    """Writes OUT/labiouse.md, labiouse.csv, labiouse.png (OUT defaults to
    SWEEPDIR/validation); returns their paths."""
    drops = read_drops(sweepdir)
    plates = read_plate_tests(platedir)
    rows, unmatched = compare(drops, plates, modulus, plate_diameter, plate_bed_p)
    if len(unmatched) == len(rows):
        raise InputFileError(Path(platedir), f"no plate test of {plate_diameter * 1e3:.0f} mm, pressed in at "
                                             f"{plate_bed_p:g} Pa, with a positive {modulus} on the bed of any "
                                             f"case of {sweepdir}")
    t_ref = reference_thickness(rows)
    fit = fit_exponents([r for r in rows if r["thickness_m"] == t_ref])
    out = Path(out) if out else Path(sweepdir) / "validation"
    out.mkdir(parents=True, exist_ok=True)
    md = out / "labiouse.md"
    md.write_text(markdown(rows, plates, fit, modulus, plate_diameter, unmatched, plate_bed_p))
    write_csv(out / "labiouse.csv", rows)
    fig = figure(rows, fit, out / "labiouse.png", modulus)
    return [md, out / "labiouse.csv", fig], unmatched
