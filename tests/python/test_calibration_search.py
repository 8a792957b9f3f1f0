"""The search of run_calibration.sh for the preparation friction that meets
cal_phi_target (drivers/calibration.py, search_friction), on stand-in
preparations: a solid fraction that falls with compact_mu as the measured
ones do (docs/calibration.md "Preparation": 0.569 without compaction, 0.629
at compact_mu = 0 for the default specimen at 10 kPa), with and without a
scatter. Milliseconds.

Negative controls tried: the search stopping at twice the tolerance made
test_a_scattered_curve_is_met_or_fails_saying_so fail (a preparation 0.009
off returned); the range check dropped made
test_a_target_out_of_reach_fails_naming_the_range fail (the search ran its
12 preparations, extrapolating to compact_mu = 6.4, and named no range).
These tests check what the search returns, not its cost: plain bisection,
or regula falsi without the Illinois halving, passes them too.
"""

import math

import pytest

from rockshed.drivers import calibration as drv
from rockshed.drivers.case import check_arguments
from rockshed.drivers.folders import Failed

LOOSE, DENSE, MU_SOIL = 0.569, 0.629, 0.7


def smooth(mu):
    """Nearly linear in sqrt(mu), slightly curved, as measured."""
    x = math.sqrt(mu / MU_SOIL)
    return DENSE - (DENSE - LOOSE) * (1.2 * x - 0.2 * x * x)


def _search(monkeypatch, tmp_path, target, curve):
    setup = check_arguments([f"cal_phi_target={target}", "cal_size=0.6"], command="calibration")
    ran = []

    def fake_run_deck(setup_, folder, tag, words):
        i = words.index("compact_mu")
        mu = float(words[i + 1])
        assert words[words.index("cal_prepare_only") + 1] == "1"
        ran.append(mu)
        screen = folder / f"screen.{tag}.txt"
        phi = curve(MU_SOIL if mu < 0 else mu)
        screen.write_text(f"ROCKSHED-PHI: solid fraction {phi!r} at cal_p0 (from the volumes of the spheres)\n")
        return screen

    monkeypatch.setattr(drv, "run_deck", fake_run_deck)
    (tmp_path / "raw").mkdir(parents=True)
    return drv.search_friction(setup, tmp_path), ran


@pytest.mark.parametrize("target", [0.575, 0.58, 0.5805, 0.59, 0.60, 0.61, 0.62])
def test_a_smooth_curve_is_met(monkeypatch, tmp_path, target):
    (mu, runs, reach), ran = _search(monkeypatch, tmp_path, target, smooth)
    assert reach == (pytest.approx(LOOSE), pytest.approx(DENSE))
    assert ran[:2] == [-1.0, 0.0]                       # the two ends first
    # within the bracket: a compression friction the deck takes (0 to mu_soil)
    assert all(0 <= m < MU_SOIL for m in ran[1:]), ran
    assert 0 <= mu < MU_SOIL and abs(smooth(mu) - target) <= drv.PHI_TOL
    assert runs[-1] == (mu, pytest.approx(smooth(mu)))
    assert len(runs) <= 5, runs                         # regula falsi, not a blind scan


def test_the_loose_specimen_is_kept_when_it_meets_the_target(monkeypatch, tmp_path):
    (mu, runs, reach), ran = _search(monkeypatch, tmp_path, LOOSE + 0.004, smooth)
    assert mu == "off" and ran == [-1.0] and reach is None


def test_a_scattered_curve_is_met_or_fails_saying_so(monkeypatch, tmp_path):
    """A scatter of +-0.006 (the 98-sphere specimen's, larger than the
    tolerance): every target either returns a preparation within 0.005 or
    fails naming the closest one; none returns outside it."""
    def scattered(mu):
        return smooth(mu) + 0.006 * math.sin(1e4 * mu)

    for target in (0.575, 0.58, 0.59, 0.60, 0.61):
        try:
            (mu, runs, reach), ran = _search(monkeypatch, tmp_path / str(target), target, scattered)
        except Failed as e:
            assert "no preparation within 0.005" in str(e) and "the closest" in str(e)
            continue
        assert abs(scattered(MU_SOIL if mu == "off" else mu) - target) <= drv.PHI_TOL
        assert all(0 <= m < MU_SOIL for m in ran[1:]), ran
        assert len(runs) <= drv.SEARCH_RUNS


@pytest.mark.parametrize("target", [0.5, 0.7])
def test_a_target_out_of_reach_fails_naming_the_range(monkeypatch, tmp_path, target):
    with pytest.raises(Failed) as e:
        _search(monkeypatch, tmp_path, target, smooth)
    text = str(e.value)
    assert f"argument 'cal_phi_target={target:g}'" in text
    assert f"from {LOOSE:.4f}" in text and f"to {DENSE:.4f} (compact_mu = 0)" in text
    assert f"within [{LOOSE - 0.005:.3f}, {DENSE + 0.005:.3f}]" in text
