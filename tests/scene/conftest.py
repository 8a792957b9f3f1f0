"""Shared pieces of the scene tests (issue 3): paths, a runner for
scripts/run_case.sh and the tiny cases the tests look at.

Run:  /usr/bin/python3 -m pytest tests/scene -q      (about a minute here)
The binary is $LIGGGHTS_PFC or <repo>/build/liggghts-pfc. Every test uses its
own bed cache under pytest's temporary directory, never the user's.
ROCKSHED_LONG=1 adds the full reference case (test_reference.py).
"""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
RUN_CASE = REPO / "scripts" / "run_case.sh"
RUN_CALIBRATION = REPO / "scripts" / "run_calibration.sh"
LMP = Path(os.environ.get("LIGGGHTS_PFC", REPO / "build" / "liggghts-pfc"))

sys.path.insert(0, str(REPO / "scripts"))

# A tiny bed: the seed's radii and contact law, a 0.8 m square (about 300
# spheres), a smaller block (R = 0.15 m, 36 kg). With alpha_block = 0.5 and a
# 0.2 m drop the block comes to rest within 0.4 s (a rolling block on the
# small bed takes much longer with 0.05). rest_ke_soil = 1e-5, stricter than
# the default: where the block alone is at rest on this bed the soil still
# holds 2e-5 of the energy put in, so the tiny case shows the deck refusing a
# rest while the soil moves (test_drop.py).
TINY_BED = ["L=0.8"]
TINY_DROP = ["block_radius=0.15", "block_mass=36", "h=0.2", "t_max=2.0", "rest_v=0.01", "alpha_block=0.5",
             "rest_ke_soil=1e-5"]


# The set-up of the pour tests' decks (after their variables): the decks'
# parameters and contact constants, a box of side L, its neighbour lists.
POUR_SETUP = """include ${inputs}/defaults.lmp
include ${inputs}/lib/setup.lmp
include ${inputs}/lib/derived.lmp
region box block -${half_L} ${half_L} -${half_L} ${half_L} -0.04 0.6 units box
create_box ${ntypes} box
neighbor 0.01 bin
neigh_modify delay 0"""
# A pour of 5 and 7 cm spheres (half of each) into the middle of a 0.6 m
# box, inserted at once: the start of the pour tests (test_pair_gran_lean,
# test_wall_gran_lean, test_plastic). Deck lines, no variables.
POUR_INSERT = """fix t1 all particletemplate/sphere 10007 atom_type 1 density constant 2600 radius constant 0.025
fix t2 all particletemplate/sphere 10009 atom_type 1 density constant 2600 radius constant 0.035
fix d  all particledistribution/discrete/numberbased 15485863 2 t1 0.5 t2 0.5
region pour block -0.24 0.24 -0.24 0.24 0.05 0.45 units box
fix pour all insert/pack seed 32452843 distributiontemplate d insert_every once overlapcheck yes all_in yes volumefraction_region 0.3 region pour
run 1
unfix pour"""


def lmp_command(ranks=1):
    """The command that starts the driver under test on RANKS MPI ranks
    (mpirun for more than one; as root, mpirun must be told it may run)."""
    if ranks == 1:
        return [str(LMP)]
    root = ["--allow-run-as-root"] if os.geteuid() == 0 else []
    return [shutil.which("mpirun")] + root + ["--oversubscribe", "-np", str(ranks), str(LMP)]


@pytest.fixture(scope="session", autouse=True)
def liggghts_driver():
    if not LMP.exists():
        pytest.fail(f"LIGGGHTS driver {LMP} not found: build it (cmake -S . -B build && "
                    "cmake --build build) or set LIGGGHTS_PFC", pytrace=False)
    return LMP


def run_case(outdir, args, cache, check=True, timeout=600):
    """Run scripts/run_case.sh OUTDIR ARGS with the bed cache CACHE; returns
    the CompletedProcess (stdout and stderr as text). No ParaView pictures
    (10-20 s a case) unless the arguments ask for them (test_paraview.py)."""
    if not any(str(a).startswith("render=") for a in args):
        args = [*args, "render=0"]
    env = dict(os.environ, ROCKSHED_BED_CACHE=str(cache), LIGGGHTS_PFC=str(LMP))
    p = subprocess.run([str(RUN_CASE), str(outdir), *args], env=env, capture_output=True, text=True,
                       timeout=timeout, cwd="/")
    if check and p.returncode != 0:
        failed = Path(outdir, "FAILED")
        reason = failed.read_text() if failed.exists() else ""
        raise AssertionError(f"run_case.sh {outdir} {' '.join(args)} failed ({p.returncode}):\n"
                             f"{p.stderr[-3000:]}\n{reason[-2000:]}")
    return p


def read_table(path, join=True):
    """{name: column} and {name: unit} of a '# name[unit] ...' file. A drop's
    raw/timeseries.txt comes with the energies of raw/energies.txt beside it
    joined as the post-processing joins them (readers.join_energies: each
    row the last sample at or before its time); join=False reads the file
    alone."""
    path = Path(path)
    lines = path.read_text().splitlines()
    header = lines[0]
    assert header.startswith("#"), f"{path}: first line is not a header"
    fields = header[1:].split()
    names = [f.split("[")[0] for f in fields]
    units = {f.split("[")[0]: f.split("[")[1].rstrip("]") for f in fields}
    data = np.array([[float(t) for t in l.split()] for l in lines[1:] if l.strip()])
    columns = {n: data[:, i] for i, n in enumerate(names)}
    energies = path.with_name("energies.txt")
    if join and path.name == "timeseries.txt" and energies.is_file():
        from rockshed import readers
        joined = readers.join_energies(readers.read_table(path, {}), readers.read_table(energies, {}))
        return dict(joined.columns), dict(joined.units)
    return columns, units


class Case:
    def __init__(self, path, proc):
        self.path = Path(path)
        self.proc = proc
        self.meta = json.loads((self.path / "metadata.json").read_text())
        self.ts, self.ts_units = read_table(self.path / "raw" / "timeseries.txt")

    @property
    def weight(self):
        return self.meta["soil_mass_kg"] * self.meta["gravity_m_s2"]


@pytest.fixture(scope="session")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("beds")


@pytest.fixture(scope="session")
def tiny(tmp_path_factory, cache):
    """The tiny frictional case on default soil: built once per session."""
    out = tmp_path_factory.mktemp("cases") / "tiny"
    proc = run_case(out, TINY_BED + TINY_DROP, cache)
    return Case(out, proc)


@pytest.fixture(scope="session")
def tiny_bed(tiny):
    """The restart file of the tiny case's bed (built once per session)."""
    return tiny.meta["bed"]["path"] + "/bed.restart"


def run_deck(tmp_path, body, ranks=1, check=True, name="in.lmp"):
    """LIGGGHTS on RANKS ranks on the deck BODY (written to tmp_path/NAME,
    run there); the CompletedProcess. With CHECK, it must succeed."""
    deck = tmp_path / name
    deck.write_text(body)
    p = subprocess.run(lmp_command(ranks) + ["-in", str(deck), "-log", "none", "-echo", "none"],
                       capture_output=True, text=True, errors="replace", timeout=120, cwd=tmp_path)
    if check:
        assert p.returncode == 0, (p.stdout + p.stderr)[-3000:]
    return p


def first_error(out):
    """The first ERROR line of LIGGGHTS' output ('' if none)."""
    return next((l for l in out.splitlines() if l.startswith("ERROR")), "")


def refusal(p, who):
    """The ERROR line of a run that must have stopped, checked to be WHO's
    ("Fix progress p"): a bad argument's message."""
    assert p.returncode != 0, p.stdout[-1500:]
    err = first_error(p.stdout)
    assert err.startswith(f"ERROR: {who}: "), p.stdout[-1500:]
    return err


def run_on_tiny_bed(bed, tmp_path, lines, thermo):
    """(exit status, output) of LIGGGHTS on the tiny bed (L = 0.8 m) with
    the drop's contact law, then LINES, then a run 0 whose thermo output
    reads THERMO (styles check their arguments at init): for the refusal
    tests."""
    p = run_deck(tmp_path, f"""variable inputs index {REPO / 'inputs'}
variable L index 0.8
include ${{inputs}}/defaults.lmp
include ${{inputs}}/lib/setup.lmp
read_restart {bed}
include ${{inputs}}/lib/derived.lmp
include ${{inputs}}/lib/contact.lmp
{lines}
thermo_style custom step {thermo}
run 0
""", check=False, name="refused.lmp")
    return p.returncode, p.stdout + p.stderr


# ---------------------------------------------------------------- the tiny calibrations' reference
# E, nu, the Hooke check, the friction angles and the solid fraction of the
# tiny calibration specimens of test_calibration_table.py and
# test_stability.py (98 spheres, cal_size=0.6), stored by this very mechanism:
#   ROCKSHED_REGEN_REFERENCE=1 /usr/bin/python3 -m pytest tests/scene/test_calibration_table.py tests/scene/test_stability.py -k calibration
# (only when the specimen or the test is meant to change; the regenerating
# run skips its comparisons, and shows as skipped, so that it never passes by
# comparing a run with itself).
CALIBRATION_REFERENCE = REPO / "tests" / "scene" / "reference" / "tiny_calibration.json"
CALIBRATION_KEYS = ("E_Pa", "nu", "E_hooke_Pa", "nu_hooke", "phi_peak_deg", "phi_cs_deg", "solid_fraction",
                    "particles", "fit_rows")
# Tolerance: none worth the name. Repeated runs on one rank are the same bit
# for bit (calibration.txt compared byte for byte), and a change at the last
# digit anywhere in the specimen's history is another specimen: the servo's
# stiffness changed in its 17th digit (an index variable for an equal one)
# moved this specimen's E by 27 % (4.46 to 5.67 MPa) and nu from 0.311 to
# 0.285, as much as another packing seed does. So the values are compared to
# 1e-9 (the fit's own rounding is 1e-15), and a change that is meant to give
# another specimen regenerates the file.
CALIBRATION_RTOL = 1e-9


def check_calibration_reference(runs):
    """RUNS, {name: (args, calibration.json)} of tiny specimens, against the
    stored ones; with ROCKSHED_REGEN_REFERENCE=1 they are stored instead,
    and the test skips."""
    import json as _json
    stored = _json.loads(CALIBRATION_REFERENCE.read_text()) if CALIBRATION_REFERENCE.exists() else {}
    if os.environ.get("ROCKSHED_REGEN_REFERENCE") == "1":
        for name, (args, res) in runs.items():
            stored[name] = {"args": list(args), **{k: res[k] for k in CALIBRATION_KEYS}}
        CALIBRATION_REFERENCE.write_text(_json.dumps(stored, indent=1, sort_keys=True) + "\n")
        pytest.skip(f"{CALIBRATION_REFERENCE.name}: {', '.join(runs)} regenerated; run again without "
                    "ROCKSHED_REGEN_REFERENCE to compare")
    for name, (args, res) in runs.items():
        assert name in stored, f"{CALIBRATION_REFERENCE} has no '{name}' (ROCKSHED_REGEN_REFERENCE=1 stores it)"
        ref = stored[name]
        assert ref["args"] == list(args), (f"{CALIBRATION_REFERENCE.name}: '{name}' was stored for {ref['args']}, "
                                           f"the test runs {list(args)}: regenerate it (ROCKSHED_REGEN_REFERENCE=1)")
        for k in CALIBRATION_KEYS:
            if ref[k] is None or isinstance(ref[k], int):
                assert res[k] == ref[k], f"{name}: {k} {res[k]} against the stored {ref[k]}"
            else:
                assert res[k] == pytest.approx(ref[k], rel=CALIBRATION_RTOL), \
                    f"{name}: {k} {res[k]!r} against the stored {ref[k]!r}"


def same_bytes(a, b):
    return Path(a).read_bytes() == Path(b).read_bytes()


def runs_with_and_without(tmp_path, switch):
    """The tiny bed built and a drop on it (impact, walls, the sink's longer
    step) with SWITCH=0 and SWITCH=1 (a lean kernel: lean_pair, lean_wall),
    each with a bed cache of its own. Asserts that both beds have one key
    and the same bed.restart and bed_atoms.txt bytes, and that the drops'
    raw/*.txt outputs (but the screens and drop_summary.txt, which hold wall
    times) are the same bytes. Returns {0: folder, 1: folder} and
    {0: screen, 1: screen}."""
    args = TINY_BED + ["block_radius=0.15", "block_mass=36", "h=0.2", "t_max=0.1", "vtk=0"]
    out = {}
    for on in (0, 1):
        out[on] = tmp_path / f"{switch}{on}"
        run_case(out[on], args + [f"{switch}={on}"], tmp_path / f"beds{on}")
    beds = [json.loads((out[k] / "metadata.json").read_text())["bed"] for k in (0, 1)]
    assert beds[0]["key"] == beds[1]["key"] and not beds[0]["reused"] and not beds[1]["reused"]
    for name in ("bed.restart", "bed_atoms.txt"):
        assert same_bytes(tmp_path / "beds0" / beds[0]["key"] / name, tmp_path / "beds1" / beds[1]["key"] / name), name
    files = sorted(p.relative_to(out[0] / "raw") for p in (out[0] / "raw").rglob("*")
                   if p.is_file() and (p.suffix == ".txt" and "screen" not in p.name and p.name != "drop_summary.txt"))
    assert any(f.parts[0] == "slab" for f in files) and len(files) > 3, files
    assert any(f.name == "energies.txt" for f in files), files
    for f in files:
        if f.name == "energies.txt":
            same_energies(out[0] / "raw" / f, out[1] / "raw" / f)
        else:
            assert same_bytes(out[0] / "raw" / f, out[1] / "raw" / f), f
    return out, {k: (out[k] / "raw" / "screen.drop.txt").read_text() for k in (0, 1)}


def same_energies(a, b):
    """Two raw/energies.txt of runs with the same forces: every column the
    same text but e_friction, which fix slip/work sums per sphere from pair
    gran/lean's tally and per contact otherwise: the same terms in another
    order, so equal to round-off (1e-12 of the largest value; measured a
    difference in the 15th digit of one row in 88)."""
    la, lb = Path(a).read_text().splitlines(), Path(b).read_text().splitlines()
    assert len(la) == len(lb) and la[0] == lb[0], (a, b)
    k = la[0].split().index("e_friction[J]") - 1   # the header's first word is "#"
    fa = [float(l.split()[k]) for l in la[1:]]
    fb = [float(l.split()[k]) for l in lb[1:]]
    scale = max(abs(v) for v in fa + fb) or 1.0
    assert max(abs(x - y) for x, y in zip(fa, fb)) <= 1e-12 * scale, "e_friction"
    strip = lambda lines: [l.split()[:k] + l.split()[k + 1:] for l in lines[1:]]
    assert strip(la) == strip(lb), "energies.txt: a column other than e_friction differs"
