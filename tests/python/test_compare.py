"""Regression comparison against a reference summary."""

import json
import pytest

import synthetic
from rockshed.cli import main
from rockshed.compare import compare, tolerance_for
from rockshed.summary import summarize


@pytest.fixture
def pair(tmp_path):
    d = tmp_path / "run"
    synthetic.make_run(d, synthetic.Impact(T=0.02, rest=0.002), slab_frames=False)
    s, _ = summarize(d)
    ref = tmp_path / "ref"
    ref.mkdir()
    (ref / "summary.json").write_text(json.dumps(s))
    return d, ref, s


def rewrite(ref, **changes):
    s = json.loads((ref / "summary.json").read_text())
    s.update(changes)
    (ref / "summary.json").write_text(json.dumps(s))


def failing(checks):
    return [c.key for c in checks if not c.ok]


def test_identical_passes(pair):
    d, ref, _ = pair
    _, _, checks = compare(d / "summary.json", ref)
    assert failing(checks) == []
    assert any(c.key == "parameters.kn" for c in checks)


def test_relative_tolerance_on_peak_force(pair):
    d, ref, s = pair
    assert tolerance_for("peak_slab_force_N") == (0.0, 0.05)
    rewrite(ref, peak_slab_force_N=s["peak_slab_force_N"] / 1.04)
    assert failing(compare(d, ref)[2]) == []
    rewrite(ref, peak_slab_force_N=s["peak_slab_force_N"] / 1.06)
    assert failing(compare(d, ref)[2]) == ["peak_slab_force_N"]


def test_absolute_tolerance_and_exact_inputs(pair):
    d, ref, s = pair
    rewrite(ref, max_penetration_m=s["max_penetration_m"] + 0.0019, particles=5593,
            parameters=dict(s["parameters"], kn=1.1e7), wall_time_s=999.0)
    assert sorted(failing(compare(d, ref)[2])) == ["parameters.kn", "particles"]
    # Allowed: |x - r| <= 2 mm + 3 % of |r|; place r just inside, then just outside.
    assert tolerance_for("max_penetration_m") == (2e-3, 0.03)
    x = s["max_penetration_m"]
    rewrite(ref, max_penetration_m=(x - 2e-3) / 1.03 + 1e-5)
    assert "max_penetration_m" not in failing(compare(d, ref)[2])
    rewrite(ref, max_penetration_m=(x - 2e-3) / 1.03 - 1e-5)
    assert "max_penetration_m" in failing(compare(d, ref)[2])


def test_missing_key_and_changed_flag_fail(pair):
    d, ref, s = pair
    rewrite(ref, an_old_key=1.0, frictionless=True)
    assert sorted(failing(compare(d, ref)[2])) == ["an_old_key", "frictionless"]


def test_tolerances_json_overrides(pair):
    d, ref, s = pair
    rewrite(ref, peak_slab_force_N=s["peak_slab_force_N"] / 1.2)
    (ref / "tolerances.json").write_text(json.dumps({"peak_slab_force_N": {"rel": 0.25}}))
    assert failing(compare(d, ref)[2]) == []


def test_cli_exit_status(pair, capsys):
    d, ref, s = pair
    assert main(["compare", str(d), str(ref)]) == 0
    assert "0 outside tolerance" in capsys.readouterr().out
    rewrite(ref, peak_block_force_N=2 * s["peak_block_force_N"])
    assert main(["compare", str(d / "summary.json"), str(ref / "summary.json")]) == 1
    assert "FAIL peak_block_force_N" in capsys.readouterr().out
    (ref / "summary.json").write_text("{broken")
    assert main(["compare", str(d), str(ref)]) == 2
    err = capsys.readouterr().err
    assert "invalid JSON" in err and err.count("\n") == 1


def test_report_puts_input_differences_first_and_lists_only_failures(pair, capsys):
    d, ref, s = pair
    rewrite(ref, parameters=dict(s["parameters"], h=9.0),
            peak_block_force_N=2 * s["peak_block_force_N"])
    assert main(["compare", str(d), str(ref)]) == 1
    out = capsys.readouterr().out
    lines = out.splitlines()
    first_input = next(k for k, l in enumerate(lines) if l.startswith("inputs that differ"))
    first_fail = next(k for k, l in enumerate(lines) if l.startswith("FAIL"))
    assert first_input < first_fail
    assert f"h: {s['parameters']['h']} (reference 9.0)" in out
    # only what fails is listed without --all; everything with it
    assert not any(l.startswith("ok  ") for l in lines)
    assert main(["compare", str(d), str(ref), "--all"]) == 1
    assert any(l.startswith("ok  ") for l in capsys.readouterr().out.splitlines())


def test_reference_under_results_ref_is_found_from_any_folder(pair, monkeypatch, capsys):
    d, _, _ = pair
    from rockshed.paths import RESULTS_REF_DIR
    shipped = sorted(p.parent for p in RESULTS_REF_DIR.glob("*/summary.json"))
    assert shipped, "results-ref ships at least one reference summary"
    monkeypatch.chdir(d)
    rel = shipped[0].relative_to(RESULTS_REF_DIR.parent)
    assert not rel.exists()  # not from this folder ...
    main(["compare", str(d), str(rel)])
    out = capsys.readouterr().out
    assert f"reference: {shipped[0] / 'summary.json'}" in out  # ... but found in the repository


def test_reference_command_writes_provenance(pair, tmp_path):
    d, _, _ = pair
    dest = tmp_path / "newref"
    assert main(["reference", str(d), "x", "--dest", str(dest)]) == 0
    prov = json.loads((dest / "provenance.json").read_text())
    assert prov["run_command"].startswith("synthetic make_run")
    assert prov["postprocessing_versions"]["numpy"]
    assert json.loads((dest / "summary.json").read_text()) == json.loads((d / "summary.json").read_text())


@pytest.mark.parametrize("marker", ["FAILED", "no DONE"])
def test_reference_of_an_unfinished_case_is_refused(pair, tmp_path, capsys, marker):
    # issue 28, case 13: a case that holds FAILED was stored with exit 0
    d, _, _ = pair
    if marker == "FAILED":
        (d / "FAILED").write_text("interrupted (SIGTERM) while running the drop\n")
    else:
        (d / "DONE").unlink()
    dest = tmp_path / "newref"
    assert main(["reference", str(d), "x", "--dest", str(dest)]) == 2
    err = capsys.readouterr().err
    assert f"rockshed-post: error: {d}: not a finished case" in err, err
    assert not dest.exists()


def test_reference_to_an_existing_file_is_refused_in_one_line(pair, tmp_path, capsys):
    # issue 28, case 14: --dest EXISTING_FILE gave a FileExistsError traceback
    d, _, _ = pair
    dest = tmp_path / "afile"
    dest.write_text("mine\n")
    assert main(["reference", str(d), "x", "--dest", str(dest)]) == 2
    err = capsys.readouterr().err
    assert f"rockshed-post: error: {dest}: exists and is not a folder" in err and "Traceback" not in err, err
    assert dest.read_text() == "mine\n"


def test_reference_of_a_plate_test_keeps_its_levels_and_figure(tmp_path):
    # a plate test's provenance is in its summary.json; its held levels and
    # its load-settlement figure are stored with it (docs/platetest.md)
    run = tmp_path / "plate"
    (run / "raw").mkdir(parents=True)
    (run / "figures").mkdir()
    (run / "DONE").write_text("done\n")
    summary = {"test": "plate-load test", "command": "scripts/run_platetest.sh RUN seed=1", "git_commit": "abc",
               "liggghts_version": "LIGGGHTS-PUBLIC 3.8.0", "np": 1, "parameters": {"bed": {}, "plate": {}}}
    (run / "summary.json").write_text(json.dumps(summary))
    (run / "raw" / "platetest_levels.txt").write_text("# level stage\n1 seat\n")
    (run / "figures" / "load_settlement.png").write_bytes(b"\x89PNG fake")
    (run / "raw" / "platetest_timeseries.txt").write_text("# large, not stored\n")
    dest = tmp_path / "stored"
    assert main(["reference", str(run), "x", "--dest", str(dest)]) == 0
    prov = json.loads((dest / "provenance.json").read_text())
    assert prov["run_command"] == "scripts/run_platetest.sh RUN seed=1" and prov["run_git_commit"] == "abc"
    assert (dest / "raw" / "platetest_levels.txt").read_text() == "# level stage\n1 seat\n"
    assert (dest / "figures" / "load_settlement.png").read_bytes() == b"\x89PNG fake"
    assert not (dest / "raw" / "platetest_timeseries.txt").exists()
