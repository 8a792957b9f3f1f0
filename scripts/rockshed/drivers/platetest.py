"""The plate-load test on the cushion (scripts/run_platetest.sh); docs/platetest.md.

The order it runs:
  1. `check_arguments` (case.py, params.py, command "platetest"): every
     NAME=VALUE before anything is written; the drop's and the
     calibration's parameters are refused;
  2. `take_folder`: OUTDIR new, empty or a plate-test folder, locked;
  3. the settled bed of the given soil, reused or built (bedcache.py, as a
     drop case obtains it);
  4. the plate as an STL disc into OUTDIR/raw, inputs/platetest.lmp on the
     bed (process.py);
  5. the moduli (rockshed/platetest.py) into OUTDIR/summary.json, the
     figure OUTDIR/figures/load_settlement.png, DONE.
A signal (INT, TERM, HUP) stops what runs, writes FAILED and exits 130, 143
or 129. Exit status: 0 done, 1 failed or interrupted, 2 refused.
"""

import json
import sys
import time

from .. import params as P
from .. import platetest as pt
from ..paths import REPO_ROOT
from . import process
from .bedcache import BedFailed, SettledBed, cache_folder
from .case import check_arguments
from . import folders
from .folders import ASSIGNMENT, UNSAFE_TEXT, Failed, Refused, take_output_folder
from .folders import now_utc, os_error_text, unsafe_for_liggghts, write_done, write_failed
from .metadata import commit_and_dirty

PROG = "run_platetest.sh"
USAGE = """usage: scripts/run_platetest.sh OUTDIR [NAME=VALUE ...]
       scripts/run_platetest.sh --help

Runs a plate-load test on the settled soil bed (the cached bed of the given
[bed] parameters, built first if it is not cached) into OUTDIR: a rigid
circular plate on the surface at the bed's centre, loaded in steps,
unloaded and reloaded, each level held until the plate force stays at its
target. It reports the plate moduli M_E1 and M_E2 (SN 670 317b) and E_v1,
E_v2 (DIN 18134) in OUTDIR/summary.json, and the load-settlement curve in
OUTDIR/figures/load_settlement.png (docs/platetest.md).
NAME=VALUE: the soil's [bed] parameters and the plate_* group of
inputs/defaults.lmp, plus np=N; the drop's and the calibration's
parameters are refused (they do nothing here).

Examples:
  scripts/run_platetest.sh runs/plate300                     # the reference bed, 300 mm plate
  scripts/run_platetest.sh runs/plate600 plate_diameter=0.6  # a 600 mm plate
  scripts/run_platetest.sh runs/plate_s2 seed=49979687       # another packing

Expected time: a few minutes on one core on the reference bed (once it is
cached; building it takes about 35 s more).
OUTDIR must be new, empty or a plate-test folder: anything else in it is
refused, never deleted. Exit status: 0 done, 1 failed or interrupted
(OUTDIR/FAILED says why), 2 refused before anything ran.
Environment: LIGGGHTS_PFC, ROCKSHED_BED_CACHE, ROCKSHED_PYTHON,
ROCKSHED_MPIRUN, ROCKSHED_QUIET=1.
"""

# Fewer spheres than this under the plate over the range of M_E: a rigid
# flat plate free to tilt would need three to rest on; with fewer, the
# moduli are the grains' (warned).
FEW_CONTACTS = 3
# What run_platetest.sh writes into OUTDIR: all of it is replaced by a new run.
OURS = ("raw", "DONE", "FAILED", "summary.json", "figures")


def say(text):
    if not process.quiet():
        print(f"{PROG}: {text}", flush=True)


def warn(text):
    print(f"{PROG}: warning: {text}", file=sys.stderr, flush=True)


def refuse(message):
    return folders.refuse(message, PROG)


def take_folder(outdir):
    return take_output_folder(outdir, OURS, PROG)


class PlateTest:
    """A test whose arguments and folder are accepted: its stages, and what
    an interrupt at each of them leaves (as a drop case, case.py)."""

    def __init__(self, setup, out, cache, key, lig_version, command):
        self.setup, self.out, self.cache, self.key = setup, out, cache, key
        self.lig_version, self.command = lig_version, command
        self.stage = "checking the arguments"
        self.bed = None
        self.t0 = time.monotonic()

    def set_stage(self, text):
        self.stage = text

    def run(self, lock):
        process.catch_signals()
        try:
            return self.outcome()
        finally:
            lock.release()

    def outcome(self):
        try:
            self.stages()
            return 0
        except process.Interrupted as sig:
            process.hold_signals()
            note = ""
            if self.bed is not None and self.bed.discard_build():
                note = "; the bed being built was discarded, nothing was cached"
            reason = (f"interrupted (SIG{sig.name}) while {self.stage}{note}; run the same command again to "
                      "rerun the test")
            self.record_failure(reason)
            print(f"{PROG}: FAILED: {reason}", file=sys.stderr)
            return sig.exit_status
        except (Failed, BedFailed) as e:
            process.hold_signals()
            self.record_failure(str(e), e.log)
            print(f"{PROG}: FAILED: {e}", file=sys.stderr)
            return 1
        except OSError as e:
            process.hold_signals()
            if self.bed is not None:
                self.bed.discard_build()
            reason = f"{os_error_text(e)} while {self.stage}"
            self.record_failure(reason)
            print(f"{PROG}: FAILED: {reason}", file=sys.stderr)
            return 1

    def record_failure(self, reason, log=None):
        try:
            write_failed(self.out, reason, log)
        except OSError as e:
            print(f"{PROG}: could not write {self.out}/FAILED: {os_error_text(e)}", file=sys.stderr)

    def stages(self):
        s, out = self.setup, self.out
        self.bed = SettledBed(self.cache, self.key, s.values, s.deck_vars, s.ranks, self.lig_version,
                              say, warn, self.set_stage)
        self.bed.obtain()
        self.stage = "running the plate test"
        raw = out / "raw"
        raw.mkdir(exist_ok=True)
        pt.write_plate_stl(raw / "plate.stl", s.values["plate_diameter"])
        say(f"plate test into {out} (D = {s.values['plate_diameter']:g} m, np={s.ranks})")
        t_run = time.monotonic()
        screen = raw / "screen.platetest.txt"
        inputs = str(P.INPUTS)
        status = process.run_liggghts(s.ranks, screen,
                                      ["-in", f"{inputs}/platetest.lmp", "-var", "inputs", inputs,
                                       "-var", "out", str(raw), "-var", "bed", str(self.bed.folder / "bed.restart"),
                                       "-var", "plate", str(raw / "plate.stl"), *s.deck_vars,
                                       "-log", str(raw / "log.platetest.lammps")], cwd=raw)
        if status != 0:
            reason = process.failure_reason(screen, status)
            if "not held" in reason and "force was 0 N" in reason:
                # no sphere under the plate when time ran out: the servo, not the soil
                reason += (" (the plate was out of contact: the servo overshot the small overlap the target "
                           "needs; lower plate_v_max, docs/platetest.md \"The servo\")")
            elif "not held" in reason:
                reason += (" (the soil under the plate kept yielding: a load above its bearing capacity; lower "
                           "plate_p_max, docs/platetest.md \"Departures\")")
            raise Failed(f"plate test failed: {reason}", screen)
        if "ROCKSHED-END" not in screen.read_text(errors="replace"):
            raise Failed("plate test ended without its end line (ROCKSHED-END)", screen)
        wall_run = time.monotonic() - t_run
        self.stage = "computing the moduli"
        try:
            summary = self.analyse(raw, round(wall_run, 3))
        except (ValueError, KeyError, OSError) as e:
            raise Failed(f"plate test analysis failed: {e}") from None
        process.hold_signals()
        write_done(out)
        process.release_signals()
        print(f"{PROG}: done: {out}: M_E1 = {summary['plate_modulus_ME1_Pa'] / 1e6:.4g} MPa, "
              f"M_E2 = {summary['plate_modulus_ME2_Pa'] / 1e6:.4g} MPa over "
              f"{s.values['plate_p_lo']:g}-{s.values['plate_p_hi']:g} Pa, D = {s.values['plate_diameter']:g} m "
              f"(wall time {time.monotonic() - self.t0:.0f} s)", flush=True)

    def analyse(self, raw, wall_run):
        v = self.setup.values
        levels = pt.read_levels(raw / "platetest_levels.txt")
        expected = pt.load_levels(v["plate_p0"], v["plate_p_max"], v["plate_steps"], v["plate_bed_p"])
        if [lv["stage"] for lv in levels] != [st for st, _ in expected] or any(
                abs(lv["target_p"] - p) > 1e-9 * p for lv, (_, p) in zip(levels, expected)):
            raise ValueError(f"raw/platetest_levels.txt holds {len(levels)} levels that are not the test's "
                             f"{len(expected)} (inputs/platetest.lmp and rockshed/platetest.py disagree)")
        res = pt.moduli(levels, v)
        # the levels of the secants: how many spheres carry the plate there
        in_range = [int(lv["plate_contacts"]) for lv in levels
                    if lv["stage"] in ("load1", "load2") and v["plate_p_lo"] * (1 - 1e-9) <= lv["target_p"]
                    <= v["plate_p_hi"] * (1 + 1e-9)]
        if min(in_range) < FEW_CONTACTS:
            warn(f"the plate rested on {min(in_range)} to {max(in_range)} sphere(s) over the range of M_E: the "
                 "moduli are those of the grains under it more than of the cushion (docs/platetest.md, "
                 "\"The plate rests on the highest spheres\")")
        figures = self.out / "figures"
        figures.mkdir(exist_ok=True)
        pt.figure(figures / "load_settlement.png", res, v)
        bed = json.loads((self.bed.folder / "bed.json").read_text())
        commit, dirty = commit_and_dirty()
        plate_names = [n for n, p in P.read_defaults().items() if p["group"] == "plate"]
        summary = {
            "test": "plate-load test (docs/platetest.md)",
            "plate_diameter_m": v["plate_diameter"],
            "plate_modulus_ME1_Pa": res["ME1"],
            "plate_modulus_ME2_Pa": res["ME2"],
            "plate_ME2_over_ME1": res["ME2"] / res["ME1"],
            "plate_load_range_Pa": [v["plate_p_lo"], v["plate_p_hi"]],
            "plate_modulus_Ev1_Pa": res["Ev1"],
            "plate_modulus_Ev2_Pa": res["Ev2"],
            "plate_Ev_range_Pa": [0.3 * v["plate_p_max"], 0.7 * v["plate_p_max"]],
            "plate_Ev_fit": {"first": res["fit1"], "second": res["fit2"],
                             "form": "s = a0 + a1 p + a2 p^2 [m, Pa], least squares over the loading's levels"},
            "plate_contacts_in_range": [min(in_range), max(in_range)],
            "plate_secants": {"first": res["secant1"], "second": res["secant2"],
                              "form": "[[p_lo, s(p_lo)], [p_hi, s(p_hi)]] in Pa and m"},
            "levels": [{"level": int(lv["level"]), "stage": st, "target_p_Pa": lv["target_p"],
                        "p_Pa": p, "force_N": lv["plate_fz"], "plate_z_m": lv["plate_z"], "settlement_m": s_,
                        "time_s": lv["time"], "ke_soil_J": lv["ke_soil"], "slab_fz_N": lv["slab_fz"],
                        "plate_contacts": int(lv["plate_contacts"])}
                       for lv, (st, p, s_) in zip(levels, res["points"])],
            "seed": int(v["seed"]),
            "seed_psd": int(v["seed_psd"]),
            "soil": self.setup.assignments["soil"][1],
            "parameters": {"bed": P.bed_parameters(v), "plate": {n: v[n] for n in plate_names}},
            "bed": {"key": self.key, "reused": self.bed.reused,
                    "particles": bed["stats"].get("particles"), "surface_z_m": bed["stats"].get("surface_z_m"),
                    "solid_fraction_mid": bed["stats"].get("solid_fraction_mid"),
                    "soil_weight_N": bed["stats"].get("weight_N")},
            "liggghts_version": self.lig_version,
            "python_version": sys.version.split()[0],
            "git_commit": commit,
            "git_dirty": dirty,
            "np": self.setup.ranks,
            "wall_time_s": round(time.monotonic() - self.t0, 3),
            "wall_time_test_s": wall_run,
            "wall_time_bed_s": round(self.bed.wall_time, 3),
            "command": self.command,
            "finished": now_utc(),
        }
        (self.out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
        return summary


def main(argv):
    argv = list(argv)
    first = argv[0] if argv else ""
    if first in ("-h", "--help", "help"):
        sys.stdout.write(USAGE)
        return 0
    if first == "":
        sys.stderr.write(USAGE)
        return 2
    cache = cache_folder()
    if cache.is_dir():
        cache = cache.resolve()
    try:
        if first.startswith("-"):
            raise Refused(f"unknown option '{first}' (--help; an output folder may not start with '-')")
        outdir, words = first, argv[1:]
        if ASSIGNMENT.match(outdir):
            raise Refused(f"the first argument must be the output folder, got '{outdir}' (a NAME=VALUE; for a "
                          f"folder of that name write ./{outdir})")
        for what, path in (("the output folder", outdir), ("the repository path", REPO_ROOT),
                           ("the bed cache (ROCKSHED_BED_CACHE)", cache)):
            if unsafe_for_liggghts(path):
                raise Refused(f"{what} '{path}' holds {UNSAFE_TEXT}, which LIGGGHTS cannot take in a file name; "
                              "choose another")
        setup = check_arguments(words, command="platetest")
        if not process.usable_executable(process.liggghts_executable()):
            raise Refused(f"'{process.liggghts_executable()}' not found or not executable (LIGGGHTS_PFC; build "
                          "with cmake -S . -B build && cmake --build build)")
        for w in setup.warnings:
            warn(w)
        lig_version = process.liggghts_version()
        key = setup.bed_key(lig_version)
        out, lock = take_folder(outdir)
    except Refused as e:
        return refuse(e)
    command = f"scripts/run_platetest.sh {outdir} {' '.join(words)}".rstrip()
    return PlateTest(setup, out, cache, key, lig_version, command).run(lock)
