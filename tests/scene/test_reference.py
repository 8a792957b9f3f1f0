"""The full reference case (seed: 500 kg block, 10 m drop, 0.5 m soil on a
3.4 m square), on 2 MPI ranks. Long (several minutes): only with
ROCKSHED_LONG=1. Uses the bed cache ROCKSHED_BED_CACHE if set (so a built
reference bed is reused), else a temporary one."""

import os

import pytest

from conftest import REPO, Case, run_case

pytestmark = pytest.mark.skipif(os.environ.get("ROCKSHED_LONG") != "1",
                                reason="long reference case: set ROCKSHED_LONG=1")


def test_reference_case(tmp_path):
    cache = os.environ.get("ROCKSHED_BED_CACHE") or (tmp_path / "beds")
    out = tmp_path / "ref"
    case = Case(out, run_case(out, ["np=2"], cache, timeout=3600))
    m = case.meta
    assert abs(m["particles"] / 5592 - 1) < 0.10
    assert abs(m["surface_z_m"] - 0.5) < 0.02
    assert abs(case.ts["slab_fz"][0] / case.weight - 1) < 0.01
    # the impact: the slab load rises far above the static load
    assert case.ts["slab_fz"].max() > 5 * case.weight
    assert case.ts["block_fz"].max() > 50 * m["block_mass_kg"] * 9.81
    if (REPO / "scripts" / "rockshed-post").is_file():
        assert (out / "summary.json").is_file() and (out / "figures").is_dir()
