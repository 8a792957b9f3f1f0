"""The speed/accuracy analysis (rockshed/speed_accuracy.py) on hand-made
benchmark folders whose costs and errors are known by construction."""

import json
import math

import pytest

from conftest import run_cli
from rockshed import speed_accuracy as sa
from rockshed.errors import InputFileError


def make_case(root, name, slab, block, pen, drop_s, bed_s, particles=5800, failed=None):
    d = root / name
    d.mkdir()
    if failed:
        (d / "FAILED").write_text(failed + "\n")
        return
    (d / "summary.json").write_text(json.dumps({
        "peak_slab_force_N": slab, "peak_block_force_N": block, "penetration_end_of_deceleration_m": pen,
        "particles": particles, "dt_s": 4e-5, "energy_balance_error": 1e-4}))
    (d / "metadata.json").write_text(json.dumps({
        "wall_time_drop_s": drop_s, "bed": {"wall_time_s": bed_s}, "preset": "reference", "seed": 1,
        "dt_s": 4e-5, "block_mass_kg": 500.0, "parameters": {}}))
    (d / "DONE").write_text("x\n")


@pytest.fixture
def bench(tmp_path):
    # converged: slab 100/110 (mean 105), block 50, penetration 0.2
    make_case(tmp_path, "dt0.02_s1", 100.0, 50.0, 0.20, 50.0, 100.0)
    make_case(tmp_path, "dt0.02_s2", 110.0, 50.0, 0.20, 50.0, 100.0)
    make_case(tmp_path, "ref_s1", 102.0, 51.0, 0.21, 10.0, 100.0)
    make_case(tmp_path, "ref_s2", 112.0, 51.0, 0.21, 10.0, 100.0)
    make_case(tmp_path, "dt0.3_s1", 120.0, 60.0, 0.25, 4.0, 100.0)
    make_case(tmp_path, "dt0.3_s2", 130.0, 60.0, 0.25, 6.0, 100.0)
    make_case(tmp_path, "L2.0_s1", 90.0, 50.0, 0.20, 3.0, 30.0, particles=2000)
    make_case(tmp_path, "L2.0_s2", 100.0, 50.0, 0.20, 5.0, 40.0, particles=2000)
    make_case(tmp_path, "skin1.0_s1", 0, 0, 0, 0, 0, failed="drop failed: ROCKSHED-ERROR: unstable")
    # a faster settling: a bed of its own, cheaper, the same drop cost
    make_case(tmp_path, "dtsettle0.45_s1", 104.0, 50.0, 0.20, 10.0, 70.0)
    make_case(tmp_path, "dtsettle0.45_s2", 114.0, 50.0, 0.20, 10.0, 70.0)
    (tmp_path / "not_a_case").mkdir()
    return tmp_path


def test_case_names():
    assert sa.parse_case_name("dt0.05_s2") == ("dt", 0.05, "s2")
    assert sa.parse_case_name("ref_s1") == ("ref", None, "s1")
    assert sa.parse_case_name("fast_s3") == ("fast", None, "s3")
    assert sa.parse_case_name("out5e-5_s1") == ("out", 5e-5, "s1")
    assert sa.parse_case_name("dtsettle0.45_s2") == ("dtsettle", 0.45, "s2")
    assert sa.parse_case_name("fill1.15_s3") == ("fill", 1.15, "s3")
    assert sa.parse_case_name("beds") is None
    assert sa.parse_case_name("foo1_s1") is None


def test_costs_errors_and_spread(bench):
    rows, notes, info = sa.analyse(sa.load_cases(bench))
    by = {(r["setting"], r["value"]): r for r in rows}
    assert info["converged"]["peak_slab_force_N"] == pytest.approx(105.0)
    dt3 = by[("dt", 0.3)]
    assert dt3["cost_drop"] == pytest.approx(0.5)            # 5 s / 10 s
    assert dt3["cost_total"] == pytest.approx(105.0 / 110.0)
    assert dt3["peak_slab_force_N_err"] == pytest.approx((125.0 - 105.0) / 105.0)
    assert dt3["peak_slab_force_N_spread"] == pytest.approx(5.0 / 105.0)
    # paired: (120-100)/100 and (130-110)/110, averaged
    assert dt3["peak_slab_force_N_err_paired"] == pytest.approx(0.5 * (0.2 + 20.0 / 110.0))
    assert dt3["penetration_end_of_deceleration_m_err"] == pytest.approx(0.25)
    small = by[("L", 2.0)]
    assert small["cost_bed"] == pytest.approx(0.35)
    assert math.isnan(small["peak_slab_force_N_err_paired"])  # another bed: no paired error
    assert small["peak_slab_force_N_err"] == pytest.approx(-10.0 / 105.0)
    # every curve holds the reference point at its reference value
    assert by[("dt", 0.1)]["cost_drop"] == pytest.approx(1.0)
    assert by[("L", 3.4)]["peak_block_force_N_err"] == pytest.approx(0.02)
    # the bed's protocol: its cost is the bed's, compared as a mean (own beds)
    settle = by[("dtsettle", 0.45)]
    assert settle["cost_bed"] == pytest.approx(0.7) and settle["cost_drop"] == pytest.approx(1.0)
    assert settle["peak_slab_force_N_err"] == pytest.approx(4.0 / 105.0)
    assert math.isnan(settle["peak_slab_force_N_err_paired"])
    assert by[("dtsettle", 0.3)]["cost_bed"] == pytest.approx(1.0)   # its curve's reference point
    assert rows[0]["setting"] == "reference"
    assert any("skin1.0_s1: failed" in n for n in notes)


def test_needs_reference_and_converged(tmp_path):
    make_case(tmp_path, "ref_s1", 1.0, 1.0, 1.0, 1.0, 1.0)
    with pytest.raises(InputFileError, match="dt0.02"):
        sa.analyse(sa.load_cases(tmp_path))


def test_command_writes_table_and_plot(bench):
    p = run_cli("speed-accuracy", bench, cwd=bench.anchor)
    assert p.returncode == 0, p.stderr
    md = (bench / "speed_accuracy.md").read_text()
    assert "| time step / critical step | 0.3 | 2 |" in md and "| paired |" in md and "| means |" in md
    assert "skin1.0_s1: failed" in md and "skin1.0_s1" in p.stderr
    assert (bench / "speed_accuracy.png").stat().st_size > 10000
    lines = (bench / "speed_accuracy.csv").read_text().splitlines()
    # reference; dt 0.02, 0.1, 0.3; L 2.0, 3.4; skin 0.5 (its failed 1.0 is
    # left out); settling step 0.3, 0.45
    assert lines[0].startswith("setting,label,value") and len(lines) == 1 + 9


def test_stored_benchmark_remade_from_its_files(tmp_path):
    """results-ref/speed-accuracy's table is what --stored makes of its
    speed_accuracy.json and summary.csv (no case folders)."""
    import shutil
    from rockshed import paths
    src = paths.RESULTS_REF_DIR / "speed-accuracy"
    shutil.copytree(src, tmp_path / "sa")
    sa.write_outputs(tmp_path / "sa", stored=True)
    assert (tmp_path / "sa" / "speed_accuracy.md").read_text() == (src / "speed_accuracy.md").read_text()
    assert "penetration at the end of deceleration" in (src / "speed_accuracy.md").read_text()
