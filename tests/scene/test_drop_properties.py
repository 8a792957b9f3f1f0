"""Drop-only soil properties (kn_drop, ks_drop, mu_soil_drop) on the tiny
bed: a stiffness or friction varied on the same packing (issue 10, item 4).

The bed keeps its key, so every value of a paired sweep reuses one packing;
the deck brings the bed back to rest under the new properties before the
block is released. Checked against what follows from statics alone: at rest
under gravity the contact forces carry the same weight whatever the spring,
so the elastic energy F^2 / (2 k) halves when the stiffness doubles, and the
critical step 2 sqrt(m / k) shrinks by sqrt(2).
"""

import json
import math

import numpy as np

from conftest import TINY_BED, TINY_DROP, Case, run_case


def _first_row(case):
    return {k: v[0] for k, v in case.ts.items()}


def test_bed_values_given_as_drop_values_change_nothing(tiny, tmp_path, cache):
    """kn_drop, ks_drop, mu_soil_drop equal to the bed's: no re-equilibration,
    the same run bit for bit as the defaults (0, 0, -1)."""
    out = tmp_path / "same"
    run_case(out, TINY_BED + TINY_DROP + ["kn_drop=1e7", "ks_drop=5e6", "mu_soil_drop=0.7"], cache)
    case = Case(out, None)
    assert case.meta["bed"]["key"] == tiny.meta["bed"]["key"]
    assert case.meta["soil_during_drop"]["reequilibrated_s"] == 0
    assert (out / "raw" / "timeseries.txt").read_text() == (tiny.path / "raw" / "timeseries.txt").read_text()


def test_drop_stiffness_reuses_the_bed_and_reequilibrates(tiny, tmp_path, cache):
    out = tmp_path / "stiff"
    p = run_case(out, TINY_BED + TINY_DROP + ["kn_drop=2e7", "ks_drop=1e7"], cache)
    assert "reusing the settled bed" in p.stdout
    case = Case(out, p)
    m, m0 = case.meta, tiny.meta
    assert m["bed"]["key"] == m0["bed"]["key"] and m["particles"] == m0["particles"]
    soil = m["soil_during_drop"]
    assert soil["kn_N_m"] == 2e7 and soil["ks_N_m"] == 1e7 and soil["mu"] == 0.7
    assert soil["reequilibrated_s"] > 0
    screen = (out / "raw" / "screen.drop.txt").read_text()
    assert "ROCKSHED-REEQUILIBRATE: soil kn 20000000 N/m" in screen
    # critical step of the drop from the drop's stiffness: 1/sqrt(2) of the bed's
    assert math.isclose(m["dt_critical_s"], m0["dt_critical_s"] / math.sqrt(2), rel_tol=1e-12)
    r, r0 = _first_row(case), _first_row(tiny)
    # at rest again before the release, by the bed's own criterion (settle_f)
    assert abs(r["slab_fz"] / case.weight - 1) < 1e-3
    # the settling's dissipation is not the drop's: f_dmp starts from 0
    assert r["e_damp"] == 0
    # same weight carried by springs twice as stiff: half the elastic energy
    # (the packing rearranges a little while it settles again: 10 %)
    ratio = r["e_elastic"] / r0["e_elastic"]
    assert 0.45 < ratio < 0.55, ratio
    summary = json.loads((out / "summary.json").read_text())
    assert not [w for w in summary["warnings"] if "energy" in w], summary["warnings"]
    # the stiffer soil stops the block sooner (seed Fig. 10)
    assert summary["peak_block_force_N"] > json.loads((tiny.path / "summary.json").read_text())["peak_block_force_N"]


def test_drop_friction_reuses_the_bed_and_reequilibrates(tiny, tmp_path, cache):
    out = tmp_path / "slippery"
    run_case(out, TINY_BED + TINY_DROP + ["mu_soil_drop=0.3"], cache)
    case = Case(out, None)
    assert case.meta["bed"]["key"] == tiny.meta["bed"]["key"]
    soil = case.meta["soil_during_drop"]
    assert soil["mu"] == 0.3 and soil["kn_N_m"] == 1e7 and soil["reequilibrated_s"] > 0
    r = _first_row(case)
    assert abs(r["slab_fz"] / case.weight - 1) < 1e-3 and r["e_damp"] == 0
    # the critical step does not depend on friction
    assert case.meta["dt_critical_s"] == tiny.meta["dt_critical_s"]
    assert np.all(np.isfinite(case.ts["block_z"]))


def test_drop_values_keep_the_bed_key_and_bed_values_change_it():
    """The rebuilt-bed variant (kn=..., mu_soil=...) settles a new packing;
    the drop-only variant keeps the packing. No LIGGGHTS run."""
    from rockshed import params as P

    def key(*args):
        return P.bed_key(P.case_parameters(P.parse_assignments(list(args))), "v")

    k0 = key()
    assert key("kn_drop=2e7", "ks_drop=1e7", "mu_soil_drop=0.3") == k0
    assert key("kn=2e7") != k0 and key("mu_soil=0.3") != k0


def test_reequilibration_says_what_it_does_and_shows_progress(tmp_path, cache):
    """kn_drop stiffer than the bed: the re-equilibration runs before the
    drop's progress fix exists, and on a large bed it takes minutes (a
    stiffer soil has a shorter critical step; issue 28, kn_drop=1e12 ran
    222 s without a line). It says on run_case.sh's terminal what it does
    and why it may take long, and gives its own progress lines."""
    out = tmp_path / "reeq_progress"
    drop = [a for a in TINY_DROP if not a.startswith("t_max=")] + ["t_max=0.005"]
    p = run_case(out, TINY_BED + drop + ["kn_drop=4e7", "progress_dt=0.001"], cache)
    lines = p.stdout.splitlines()
    shown = "\n".join(l for l in lines if not l.startswith("Progress drop:"))[-3000:]
    said = [l for l in lines if l.startswith("re-equilibrating the bed under the soil of the drop")]
    assert said and "kn 40000000 N/m" in said[0] and "shorter critical step" in said[0], shown
    progress = [i for i, l in enumerate(lines) if l.startswith("Progress reequilibration: t = ")]
    assert progress, shown
    # before the drop's own lines, after the word on what it is
    drop_lines = [i for i, l in enumerate(lines) if l.startswith("Progress drop:")]
    assert lines.index(said[0]) < progress[0] and (not drop_lines or progress[-1] < drop_lines[0])
