"""Docs numbers generated from results-ref/ (scripts/rockshed/docnumbers.py)."""

import json

import pytest

from rockshed import docnumbers


def test_the_docs_are_those_of_results_ref():
    """Every generated block of docs/ and README.md equals what results-ref/
    gives now: a regenerated result not carried into the docs fails here
    (fix: scripts/rockshed-post docs)."""
    assert docnumbers.update(check=True) == []


def test_a_block_is_rewritten_from_its_source_and_the_rest_kept(tmp_path):
    (tmp_path / "sweeps" / "s").mkdir(parents=True)
    (tmp_path / "sweeps" / "s" / "table2.md").write_text("# Table 2\n\n| a | b |\n|---|---|\n| 1 | 2 |\n")
    head = "intro\n<!-- generated from results-ref/sweeps/s (table2): scripts/rockshed-post docs -->\n"
    text = head + "old numbers\n<!-- end generated -->\nafter\n"
    new, changed = docnumbers.render(text, tmp_path)
    assert changed == ["sweeps/s"]
    assert new == head + "| a | b |\n|---|---|\n| 1 | 2 |\n<!-- end generated -->\nafter\n"
    assert docnumbers.render(new, tmp_path) == (new, [])


def test_reference_block_in_engineering_units(tmp_path):
    src = tmp_path / "ref"
    src.mkdir()
    s = {"seed": 32452843, "particles": 5856, "dt_s": 4.3e-5, "static_slab_force_N": 83000.0,
         "soil_weight_N": 82950.0, "peak_slab_force_N": 784816.0, "time_of_peak_slab_force_s": 0.0122,
         "peak_slab_force_from_sensors_N": 700000.0, "peak_block_force_N": 556083.0,
         "time_of_peak_block_force_s": 0.0087, "peak_block_acceleration_m_s2": 1156.5, "gravity_m_s2": 9.81,
         "penetration_first_stop_m": 0.147, "time_of_first_stop_s": 0.021, "rebound_m": 0.047,
         "max_penetration_m": 0.257, "final_penetration_m": 0.257, "came_to_rest": True, "rest_time_s": 1.28,
         "end_time_s": 1.28, "impact_duration_s": 0.0189, "end_of_deceleration_by": "first stop",
         "penetration_end_of_deceleration_m": 0.147, "time_of_end_of_deceleration_s": 0.021,
         "block_sink_rate_at_rest_m_s": 0.0034, "parameters": {"energy_tangential": 1},
         "energy_input_J": 50176.0, "energy_dissipated_damping_J": 34216.0,
         "energy_dissipated_friction_J": 15885.0, "wall_time_s": 95.2}
    (src / "summary.json").write_text(json.dumps(s))
    (src / "provenance.json").write_text(json.dumps({"run_command": "scripts/run_case.sh runs/reference h=10",
                                                     "liggghts_version": "LIGGGHTS-PUBLIC 3.8.0", "np": 1,
                                                     "run_git_commit": "0123456789"}))
    body = docnumbers.KINDS["reference"](src)
    assert "| packing | seed 32452843, 5856 spheres |" in body      # an integer whole
    assert "785 kN at 12.2 ms" in body and "147 mm at 21.0 ms" in body and "at rest at 1.28 s" in body
    assert "118 g" in body
    assert "| penetration at the end of deceleration | 147 mm at 21.0 ms (by first stop) |" in body
    assert "| impact duration, first contact to the end of deceleration | 18.9 ms |" in body
    assert "3.40 mm/s" in body and "15.88 kJ friction |" in body
    # a budget without the tangential springs leaves them in the residual
    s["parameters"] = {"energy_tangential": 0}
    (src / "summary.json").write_text(json.dumps(s))
    assert "kJ friction and tangential springs |" in docnumbers.KINDS["reference"](src)


def test_unknown_kind_and_unclosed_block_are_refused(tmp_path):
    with pytest.raises(ValueError, match="unknown kind 'nope'"):
        docnumbers.render("<!-- generated from results-ref/x (nope): scripts/rockshed-post docs -->\n"
                          "<!-- end generated -->\n", tmp_path)
    with pytest.raises(ValueError, match="has no"):
        docnumbers.render("<!-- generated from results-ref/x (file): scripts/rockshed-post docs -->\n", tmp_path)


def test_sweep_times_from_the_logs(tmp_path):
    d = tmp_path / "sweeps" / "heights"
    d.mkdir(parents=True)
    (d / "table.txt").write_text("# heights\ncase h\na 1\nb 4\nc 7\n")
    (d / "sweep.log").write_text("# sweep started x\nstart  a\ndone   a (40 s)\nstart  b\ndone   b (55 s)\n"
                                 "start  c\nFAILED c: drop failed\n# sweep ended after 70 s\n")
    body = docnumbers.KINDS["sweeptimes"](tmp_path / "sweeps")
    assert "| heights | 3 | 2 | 95 | 70 |" in body
    # a resumed sweep: its log holds the run before, with a case the table
    # has since dropped and a case run again; each case of the table counts
    # once, with its last time
    (d / "sweep.log").write_text((d / "sweep.log").read_text() + "# sweep started y\nstart  old\ndone   old (9 s)\n"
                                 "start  c\ndone   c (30 s)\nstart  b\ndone   b (50 s)\n# sweep ended after 80 s\n")
    body = docnumbers.KINDS["sweeptimes"](tmp_path / "sweeps")
    assert "| heights | 3 | 3 | 120 | 80 |" in body


def test_no_number_left_to_fill_in_the_docs():
    """Drafts mark a number still to be measured as @NAME@ (or an upper-case
    placeholder word): none may reach a user."""
    import re
    left = []
    for page in docnumbers.pages():
        for k, line in enumerate(page.read_text().splitlines(), start=1):
            if re.search(r"@[A-Z][A-Z0-9_]*@|\b(STUDY_READING|GRAVEL_READING|CAL_READING|RESTTIMES|REST_A05|REST_KN4|FRICTIONLESS_NUMBERS|BED_TABLE|SPEED_READING|SPEED_MIN)\b", line):
                left.append(f"{page.name}:{k}: {line.strip()[:60]}")
    assert not left, left


def test_stored_results_carry_no_path_of_the_machine():
    """results-ref/ is read on other machines: the sweep and run folders
    become OUTDIR / RUNDIR, a checkout's own paths relative ones."""
    from rockshed.cli import _portable
    text = ("# command: /home/u/other-clone/scripts/sweep.sh /home/u/other-clone/inputs/sweeps/d.txt "
            "/scratch/u/study/d -j 2\nscripts/run_case.sh /scratch/u/study/d/a_s1 h=1\n")
    out = _portable(text, "/scratch/u/study/d", "OUTDIR")
    assert out == ("# command: scripts/sweep.sh inputs/sweeps/d.txt OUTDIR -j 2\n"
                   "scripts/run_case.sh OUTDIR/a_s1 h=1\n")


def test_docs_check_on_a_summary_missing_its_keys_names_them(tmp_path, monkeypatch, capsys):
    # issue 28, case 16: docs --check with a stored summary missing its keys
    # gave a TypeError traceback
    from rockshed import paths
    from rockshed.cli import main
    (tmp_path / "docs").mkdir()
    (tmp_path / "README.md").write_text("readme\n")
    (tmp_path / "docs" / "page.md").write_text(
        "<!-- generated from results-ref/ref (reference): scripts/rockshed-post docs -->\n"
        "old\n<!-- end generated -->\n")
    src = tmp_path / "results-ref" / "ref"
    src.mkdir(parents=True)
    (src / "summary.json").write_text(json.dumps({"seed": 1, "came_to_rest": False}))
    (src / "provenance.json").write_text(json.dumps({"run_command": "x"}))
    monkeypatch.setattr(paths, "REPO_ROOT", tmp_path)
    assert main(["docs", "--check"]) == 2
    err = capsys.readouterr().err
    assert f"rockshed-post: error: {src / 'summary.json'}: not the summary of a finished case" in err, err
    assert "dt_s" in err and "end_time_s" in err and "Traceback" not in err


def test_cases_block_of_a_stored_sweep_of_the_old_schema(tmp_path):
    # Two cases stored under schema 1 (results-ref/ before the renaming): read
    # under today's names. Ratios by hand: 973 / 758 = 1.284, 697 / 841 =
    # 0.829, mean 1.056; static 98 / 83 = 1.181, 80 / 82 = 0.976.
    cols = ["case", "status", "reason", "seed", "schema", "drop_height_m", "particles", "time_of_first_contact_s",
            "time_of_first_stop_s", "time_of_end_of_impact_s", "end_of_impact_by", "penetration_end_of_impact_m",
            "velocity_end_of_impact_m_s", "impact_duration_s", "came_to_rest", "rest_time_s", "final_penetration_m",
            "peak_slab_force_N", "peak_slab_force_from_sensors_N", "static_slab_force_N",
            "static_slab_force_from_sensors_N", "wall_time_s"]
    rows = [["a", "done", "", "11", "rockshed-summary/1", "10", "5856", "0.0001", "0.0202", "0.0202", "first stop",
             "0.140", "0.0", "0.0201", "True", "1.06", "0.255", "758000", "973000", "83000", "98000", "46"],
            ["b", "done", "", "13", "rockshed-summary/1", "1", "5873", "0.0001", "2.7501", "0.0373",
             "end of deceleration", "0.075", "-0.53", "0.0372", "False", "", "0.164", "841000", "697000", "82000",
             "80000", "99"]]
    (tmp_path / "summary.csv").write_text("\n".join(",".join(r) for r in [cols] + rows) + "\n")
    body = docnumbers.KINDS["cases"](tmp_path)
    assert "| a | 10 | 11 | 5856 | 20.1 ms (first stop) | 0.00 m/s down | 140 mm | 20.1 ms | 1.06 s | 255 mm |" in body
    assert "| b | 1 | 13 | 5873 | 37.2 ms (force back to weight) | 0.53 m/s down | 75 mm | 2.75 s | not at rest | - |" in body
    assert "973 kN / 758 kN = 1.28" in body and "697 kN / 841 kN = 0.83" in body
    assert "over the 2 cases: 0.83 to 1.28, mean 1.06; static: 0.976 to 1.181." in body
