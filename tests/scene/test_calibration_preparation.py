"""The calibration specimen prepared like the bed (issue 25 item 3,
docs/calibration.md "Preparation"): compact_mu lowers the friction of its
isotropic compression, mu_soil comes back before the axial loading, and
cal_phi_target has run_calibration.sh choose that friction so that the
specimen reaches a solid fraction at cal_p0. On the tiny specimen (98
spheres, cal_size=0.6) at 10 kPa, and a tiny compacted bed: about a
minute and a half in all.

Negative controls tried (each made the test named fail):
- the friction not restored before the axial loading (the deck's line
  'fix m_mu ... ${mu_soil} ...' after iso_done removed): the compacted
  specimen's peak angle fell to 16.7 deg, below the loose one's 19.0
  (test_the_friction_comes_back);
- the servo's fixed gain 0.5 with compact_mu (erx, ery, erz with 0.5 for
  the adaptive gains): the compression at compact_mu = 0 did not converge
  in 20000 chunks (test_the_specimen_reaches_its_target);
- the adaptive servo's lines run without compact_mu too ('if "1"'): the
  default deck's record is not that of the deck without its compaction
  lines (test_the_default_is_the_deck_without_its_preparation);
- the deck's ROCKSHED-PHI from v_phi (the mean class volume, as
  calibration.txt counts it) instead of the spheres' own volumes: the
  search measured 0.483 to 0.541 and refused the target 0.60
  (test_the_specimen_reaches_its_target);
- the search's tolerance 0.02 for 0.005 (drivers/calibration.py PHI_TOL):
  the loose specimen, 0.010 off the compacted tiny bed's mid-depth value,
  was taken for it (test_the_specimen_of_a_compacted_bed);
- no refusal of cal_phi_target with compact_mu (params.py), and the range
  of cal_phi_target in defaults.lmp widened to {0..1}
  (test_bad_values_are_refused).
"""

import json
import math
import os
import re
import shutil
import subprocess

import pytest

from conftest import LMP, REPO, RUN_CALIBRATION, TINY_BED, TINY_DROP, run_case

from rockshed import params as P

TINY = ["cal_size=0.6", "cal_strain=2e-4", "cal_p0=1e4", "cal_dt_fraction=0.2"]
# a target inside this specimen's range at 10 kPa (0.560 loose, 0.627 at
# compact_mu = 0) that the loose specimen misses: the search must compact
TARGET = 0.60
TOL = 0.005


def _calibrate(out, args, check=True):
    env = dict(os.environ, LIGGGHTS_PFC=str(LMP))
    p = subprocess.run([str(RUN_CALIBRATION), str(out), *args], env=env, capture_output=True, text=True,
                       timeout=600)
    if check:
        failed = out / "FAILED"
        assert p.returncode == 0, p.stderr + (failed.read_text() if failed.exists() else "")
    return p


def _specimen_solid_fraction(path):
    """Solid fraction of a write_dump of the spheres (id radius x y z) in its
    periodic box: their volumes over the box's."""
    lines = path.read_text().splitlines()
    k = lines.index(next(l for l in lines if l.startswith("ITEM: BOX BOUNDS")))
    box = [[float(w) for w in lines[k + i].split()] for i in (1, 2, 3)]
    volume = math.prod(hi - lo for lo, hi in box)
    start = lines.index(next(l for l in lines if l.startswith("ITEM: ATOMS"))) + 1
    radii = [float(l.split()[1]) for l in lines[start:] if l.strip()]
    return sum(4.0 / 3.0 * math.pi * r ** 3 for r in radii) / volume, len(radii)


def test_the_specimen_reaches_its_target(tmp_path):
    """cal_phi_target: the tested specimen's solid fraction (its spheres'
    volumes over its box, from raw/specimen.txt, not the deck's number) is
    within 0.005 of the target; the loose specimen was not, so the friction
    chosen is a compaction's, below mu_soil; the test repeats the last
    preparation of the search; mu_soil comes back and the specimen is at
    cal_p0 again before the axial loading."""
    out = tmp_path / "target"
    p = _calibrate(out, TINY + [f"cal_phi_target={TARGET}"])
    prep = json.loads((out / "calibration.json").read_text())["preparation"]
    phi, n = _specimen_solid_fraction(out / "raw" / "specimen.txt")
    assert abs(phi - TARGET) <= TOL, f"{phi} against the target {TARGET}"
    assert prep["solid_fraction_spheres"] == pytest.approx(phi, abs=1e-4)
    assert prep["phi_target"] == TARGET and prep["phi_tolerance"] == TOL
    loose, dense = prep["reachable"]
    assert prep["search"][0] == {"compact_mu": None, "solid_fraction_spheres": loose}
    assert loose < TARGET - TOL < TARGET + TOL < dense
    assert 0 < prep["compact_mu"] < 0.7
    assert prep["search"][-1] == {"compact_mu": prep["compact_mu"], "solid_fraction_spheres":
                                  prep["solid_fraction_spheres"]}
    assert f"after {len(prep['search'])} preparations" in p.stdout
    screen = (out / "raw" / "screen.calibration.txt").read_text(errors="replace")
    assert f"ROCKSHED-COMPACTION: isotropic compression with mu = {P.deck_value(prep['compact_mu'])}" in screen
    assert "friction back to mu_soil = 0.7, back to cal_p0" in screen
    iso = re.search(r"ROCKSHED-ISO: stresses (\S+) (\S+) (\S+) Pa, .*?, (\d+) spheres", screen)
    assert iso and int(iso.group(4)) == n
    assert all(abs(float(iso.group(i)) / 1e4 - 1) < 0.01 for i in (1, 2, 3)), iso.group(0)


def test_the_specimen_of_a_compacted_bed(tmp_path):
    """The issue's check: the calibration specimen at the solid fraction of
    the bed it calibrates. The tiny bed compacted with compact_mu = 0.1
    (L = 0.8 m, seconds) and the tiny specimen brought to its mid-depth solid
    fraction (bed.json; docs/calibration.md "Preparation": the periodic
    specimen has none of the walls and surface that loosen the overall
    value) are within 0.005, where the loose specimen is not."""
    args = TINY_BED + [a for a in TINY_DROP if not a.startswith("t_max=")] + ["t_max=0.01", "vtk=0",
                                                                              "compact_mu=0.1"]
    run_case(tmp_path / "drop", args, tmp_path / "beds")
    bed = json.loads((tmp_path / "drop" / "metadata.json").read_text())["bed"]
    mid = json.loads((tmp_path / "beds" / bed["key"] / "bed.json").read_text())["stats"]["solid_fraction_mid"]
    target = round(mid, 4)
    out = tmp_path / "cal"
    _calibrate(out, TINY + [f"cal_phi_target={target}"])
    phi, _ = _specimen_solid_fraction(out / "raw" / "specimen.txt")
    assert abs(phi - mid) <= TOL, (phi, mid)
    loose = json.loads((out / "calibration.json").read_text())["preparation"]["search"][0]
    assert loose["compact_mu"] is None and abs(loose["solid_fraction_spheres"] - mid) > TOL, (loose, mid)


def test_the_friction_comes_back(tmp_path):
    """A specimen compressed with compact_mu = 0.1 and sheared with its
    mu_soil is denser and stronger than the loose one: its peak friction
    angle is the higher (24.9 against 19.0 deg on this specimen; kept at
    0.1 through the shearing it fell to 16.7)."""
    res = {}
    for c in ("-1", "0.1"):
        out = tmp_path / f"c{c}"
        _calibrate(out, TINY + ["cal_strain_shear=0.06", f"compact_mu={c}"])
        res[c] = json.loads((out / "calibration.json").read_text())
    assert "preparation" not in res["-1"]
    assert res["0.1"]["preparation"]["compact_mu"] == 0.1
    assert res["0.1"]["phi_peak_deg"] > res["-1"]["phi_peak_deg"], (res["0.1"]["phi_peak_deg"],
                                                                    res["-1"]["phi_peak_deg"])


def test_the_default_is_the_deck_without_its_preparation(tmp_path):
    """Off (compact_mu -1, or mu_soil), the calibration deck runs none of its
    compaction lines (the blocks #>compact_mu ... #<compact_mu of
    inputs/lib/triaxial.lmp): its record is the same bytes as that of the
    deck without them, and run_calibration.sh with compact_mu=-1 or 0.7
    writes what the default writes, without a preparation record. (The
    default's E, nu, ... against the stored tiny specimens:
    test_stability.py::test_calibration_smoke.)"""
    stripped = tmp_path / "inputs"
    shutil.copytree(REPO / "inputs", stripped)
    deck = stripped / "lib" / "triaxial.lmp"
    full = deck.read_text()
    assert full.count("#>compact_mu") >= 4
    deck.write_text(P.key_text(full, {}))
    assert "fix m_mu" not in deck.read_text() and "v_gx" not in deck.read_text()
    words = ["-var", "cal_size", "0.6", "-var", "cal_strain", "2e-4", "-var", "seed_psd", "32452867"]
    for name, inputs in (("full", REPO / "inputs"), ("stripped", stripped)):
        (tmp_path / name).mkdir()
        p = subprocess.run([str(LMP), "-in", str(inputs / "calibration.lmp"), "-var", "inputs", str(inputs),
                            "-var", "out", str(tmp_path / name), *words, "-log", "none", "-echo", "none"],
                           capture_output=True, text=True, errors="replace", timeout=300, cwd=tmp_path / name)
        assert p.returncode == 0, p.stdout[-2000:]
    assert (tmp_path / "full" / "calibration.txt").read_bytes() == \
        (tmp_path / "stripped" / "calibration.txt").read_bytes()
    runs = {}
    for extra in ([], ["compact_mu=-1"], ["compact_mu=0.7"]):
        out = tmp_path / ("cal" + "".join(extra))
        _calibrate(out, ["cal_size=0.6", "cal_strain=2e-4", *extra])
        runs[tuple(extra)] = out
    base = runs[()]
    for extra, out in runs.items():
        assert (out / "raw" / "calibration.txt").read_bytes() == (base / "raw" / "calibration.txt").read_bytes()
        assert (out / "calibration.json").read_bytes() == (base / "calibration.json").read_bytes(), extra
        assert not (out / "raw" / "specimen.txt").exists() and not (out / "raw" / "search").exists()


def test_bad_values_are_refused(tmp_path):
    """A target outside {0|0.3..0.74}, or with compact_mu, or compact_mu
    above mu_soil is refused before anything runs, naming the argument; the
    deck refuses compact_mu above mu_soil itself; a target the specimen
    cannot reach fails after the two ends of its range, naming
    cal_phi_target and the range it measured."""
    cases = {("cal_phi_target=0.8",): ["'cal_phi_target=0.8'", "in [0.3, 0.74]"],
             ("cal_phi_target=0.2",): ["'cal_phi_target=0.2'", "in [0.3, 0.74]"],
             ("cal_phi_target=0.59", "compact_mu=0.3"): ["'compact_mu=0.3'", "cal_phi_target=0.59",
                                                          "not both"],
             ("compact_mu=0.9",): ["'compact_mu=0.9'", "from 0 to mu_soil = 0.7"]}
    for args, words in cases.items():
        out = tmp_path / "refused"
        # on the tiny specimen: what is not refused runs in seconds
        p = _calibrate(out, TINY + list(args), check=False)
        assert p.returncode == 2, (args, p.stderr)
        for w in words:
            assert w in p.stderr, (args, w, p.stderr)
        assert not out.exists()
    p = subprocess.run([str(LMP), "-in", str(REPO / "inputs" / "calibration.lmp"), "-var", "inputs",
                        str(REPO / "inputs"), "-var", "out", str(tmp_path), "-var", "cal_size", "0.6",
                        "-var", "compact_mu", "0.9", "-log", "none", "-echo", "none"],
                       capture_output=True, text=True, errors="replace", timeout=120, cwd=tmp_path)
    assert p.returncode != 0
    assert "ROCKSHED-ERROR: compact_mu = 0.9 is above mu_soil = 0.7" in p.stdout, p.stdout[-1500:]
    out = tmp_path / "unreachable"
    p = _calibrate(out, TINY + ["cal_phi_target=0.7"], check=False)
    assert p.returncode == 1, p.stderr
    failed = (out / "FAILED").read_text()
    ends = [float(re.search(r"ROCKSHED-PHI: solid fraction (\S+)", (out / "raw" / "search" / f).read_text())
                  .group(1)) for f in ("screen.01_muoff.txt", "screen.02_mu0.txt")]
    assert ends[0] < ends[1] < 0.7 - TOL
    assert (f"argument 'cal_phi_target=0.7': this specimen cannot reach it: at cal_p0 = 10000 Pa it reaches "
            f"solid fractions from {ends[0]:.4f}") in failed, failed
    assert f"to {ends[1]:.4f} (compact_mu = 0)" in failed
    assert not (out / "calibration.json").exists()
