"""Bad or edge inputs of the post-processing (issue 15): one-line errors, never
a traceback, and warnings where the numbers cannot be trusted."""

import json

import numpy as np
import pytest

import synthetic
from conftest import run_cli
from rockshed import sweep
from rockshed.errors import InputFileError
from rockshed.readers import load_run, read_timeseries
from rockshed.sweeptable import RESERVED, case_status, read_table


def _cut_rows(rundir, keep):
    """Keep the header and the first KEEP data rows of the time series."""
    ts = rundir / "raw" / "timeseries.txt"
    lines = ts.read_text().splitlines()
    ts.write_text("\n".join(lines[:1 + keep]) + "\n")


@pytest.mark.parametrize("rows", [1, 2])
def test_one_or_two_rows_give_a_one_line_error(tmp_path, rows):
    d = tmp_path / "case"
    synthetic.make_run(d)
    _cut_rows(d, rows)
    with pytest.raises(InputFileError, match=r"data row\(s\); at least 3 are needed.*out_dt"):
        read_timeseries(d / "raw" / "timeseries.txt")
    r = run_cli("run", d, "--no-experiments", cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    assert "Traceback" not in r.stderr and r.stderr.count("\n") == 1, r.stderr
    assert "timeseries.txt" in r.stderr and "out_dt" in r.stderr


def test_a_short_case_does_not_block_the_sweep_tables(tmp_path):
    out = tmp_path / "sweep"
    for name, h in (("a", 1.0), ("b", 4.0)):
        synthetic.make_run(out / name, synthetic.Impact(h=h), frame_every=200)
    _cut_rows(out / "b", 2)
    r = run_cli("sweep", out, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    rows = (out / "summary.csv").read_text().splitlines()
    assert rows[1].startswith("a,done") and rows[2].startswith("b,error"), rows


def test_coarse_sampling_is_warned(tmp_path):
    """2 rows between first contact and the peak block force (the sampling of
    out_dt=0.02 on a 40 ms impact): a warning in the summary; the default
    sampling gives none."""
    fine = tmp_path / "fine"
    synthetic.make_run(fine, frame_every=200)
    assert not any("sampling" in w for w in load_run(fine).warnings)
    coarse = tmp_path / "coarse"
    synthetic.make_run(coarse, synthetic.Impact(dt_out=0.01), frame_every=1)
    warnings = load_run(coarse).warnings
    assert any("cannot resolve the impact" in w and "out_dt" in w for w in warnings), warnings


@pytest.mark.parametrize("value", ["-1", "nan", "0", "inf", "x"])
def test_energy_tolerance_is_checked(tmp_path, value):
    r = run_cli("summarize", tmp_path, "--energy-tol", value, cwd=tmp_path)
    assert r.returncode == 2 and "--energy-tol" in r.stderr, r.stderr
    assert "Traceback" not in r.stderr


def test_help_exits_0_with_examples(tmp_path):
    for words in (["--help"], ["help"], ["run", "--help"], ["sweep", "--help"], ["compare", "--help"]):
        r = run_cli(*words, cwd=tmp_path)
        assert r.returncode == 0 and r.stdout.startswith("usage:"), (words, r.stderr)
    assert "Examples:" in run_cli("--help", cwd=tmp_path).stdout
    assert list(tmp_path.iterdir()) == []  # no side effects


def test_table_encodings(tmp_path):
    t = tmp_path / "t.txt"
    # a Latin-1 byte in a comment is harmless, a byte-order mark too
    t.write_bytes(b"# caf\xe9\ncase h\na 1\n")
    assert [c.name for c in read_table(t)] == ["a"]
    t.write_bytes(b"\xef\xbb\xbfcase h\na 1\n")
    assert [c.arguments() for c in read_table(t)] == [["h=1"]]
    # in a value it is named, with its line
    t.write_bytes(b"case h\ncaf\xe9 1\n")
    with pytest.raises(InputFileError, match=r"line 2: .*byte 0xe9, which is not UTF-8"):
        read_table(t)
    r = run_cli("sweep-cases", t, cwd=tmp_path)
    assert r.returncode == 2 and "Traceback" not in r.stderr and "line 2" in r.stderr


@pytest.mark.parametrize("name", list(RESERVED) + ["..", ".hidden", "-x", "a" * 300])
def test_case_names_that_collide_are_refused(tmp_path, name):
    t = tmp_path / "t.txt"
    t.write_text("case h\n%s 1\n" % name)
    with pytest.raises(InputFileError, match="line 2: case name"):
        read_table(t)


def test_np_column_is_refused(tmp_path):
    t = tmp_path / "t.txt"
    t.write_text("h np\n1 2\n")
    with pytest.raises(InputFileError, match="column 'np'.*--np"):
        read_table(t)


def test_one_column_of_heights_names_its_cases(tmp_path):
    t = tmp_path / "t.txt"
    t.write_text("h\n1\n4\n7\n10\n")
    assert [c.name for c in read_table(t)] == ["h=1", "h=4", "h=7", "h=10"]


def test_a_case_is_done_only_with_its_rows_parameters(tmp_path):
    t = tmp_path / "t.txt"
    t.write_text("case h mu_soil\na 1 0.7\n")
    out = tmp_path / "sweep"
    case = read_table(t)[0]
    assert case_status(out, case) == ("todo", "")
    synthetic.make_run(out / "a", synthetic.Impact(h=1.0, params={"mu_soil": 0.7}), frame_every=200)
    assert case_status(out, case) == ("done", "")
    (out / "a" / "sweep_row.txt").write_text("h=1\nmu_soil=0.7\nnp=1\n")
    assert case_status(out, case, ["np=1"]) == ("done", "")
    assert case_status(out, case, ["np=2"])[0] == "changed"
    t.write_text("case h mu_soil\na 10 0.7\n")   # the row edited after the case ran
    status, detail = case_status(out, read_table(t)[0], ["np=1"])
    assert status == "changed" and "h 1 -> 10" in detail, detail
    # a folder from before sweep_row.txt existed: its metadata.json decides
    (out / "a" / "sweep_row.txt").unlink()
    status, detail = case_status(out, read_table(t)[0])
    assert status == "changed" and "h 1 -> 10" in detail, detail
    meta = json.loads((out / "a" / "metadata.json").read_text())
    assert meta["parameters"]["h"] == 1.0
