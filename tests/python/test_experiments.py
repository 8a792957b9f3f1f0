"""Experimental CSV format: round trip, validation, matching and overlay."""

import numpy as np
import pytest

import synthetic
from rockshed import experiments as ex
from rockshed.analysis import analyze
from rockshed.cli import main
from rockshed.errors import InputFileError
from rockshed.figures import fig_slab_load, run_experiments
from rockshed.readers import load_run

HEADER = ",".join(ex.COLUMNS)


def series(**kw):
    base = dict(test_id="T10", quantity="slab_force", kind="series", drop_height_m=10.0, block_mass_kg=500.0,
                bed_thickness_m=0.5, time_s=np.array([0.0, 0.01, 0.02]), value=np.array([1e3, 3.5e5, 2e4]),
                unit="N", source="test source", figure="Fig. X", digitised_by="pytest", notes="")
    base.update(kw)
    return ex.ExperimentSeries(**base)


def test_round_trip(tmp_path):
    written = [series(),
               series(quantity="block_acceleration", unit="m/s^2", value=np.array([0.0, 480.5, 3.25])),
               series(quantity="penetration", kind="peak", unit="m", time_s=np.array([np.nan]), value=np.array([0.31]),
                      notes="peak, time not given")]
    p = tmp_path / "exp.csv"
    ex.write_experiments(p, written)
    read = ex.read_experiments(p)
    assert len(read) == 3
    for a, b in zip(written, read):
        for f in ("test_id", "quantity", "kind", "drop_height_m", "block_mass_kg", "bed_thickness_m", "unit",
                  "source", "figure", "digitised_by", "notes"):
            assert getattr(a, f) == getattr(b, f), f
        np.testing.assert_array_equal(a.value, b.value)
        np.testing.assert_array_equal(a.time_s, b.time_s)


GOOD_ROW = "T10,10,500,0.5,slab_force,series,0.001,12000,N,Montani 1998,Fig. 7a,A. Person"


@pytest.mark.parametrize("text,fragments", [
    ("", ["empty file"]),
    ("# only a comment\n", ["empty file"]),
    (HEADER + "\n", ["header but no data rows"]),
    (HEADER.replace(",digitised_by", "") + "\n" + GOOD_ROW.rsplit(",", 1)[0], ["missing column 'digitised_by'"]),
    (HEADER + "\n" + GOOD_ROW + "\n" + GOOD_ROW.replace("0.001,12000", "0.002,nan"), ["line 3", "column 'value'", "nan"]),
    (HEADER + "\n" + GOOD_ROW.replace(",N,", ",kN,"), ["line 2", "must be in [N], got [kN]"]),
    (HEADER + "\n" + GOOD_ROW.replace("slab_force", "slab_pressure"), ["unknown quantity 'slab_pressure'"]),
    (HEADER + "\n" + GOOD_ROW.replace("A. Person", ""), ["empty provenance column 'digitised_by'"]),
    (HEADER + "\n" + GOOD_ROW + "\n" + GOOD_ROW, ["line 3", "time_s does not increase"]),
    (HEADER + "\n" + GOOD_ROW.replace("series", "peak") + "\n" + GOOD_ROW.replace("series", "peak"), ["2 peak rows"]),
    (HEADER + "\n" + GOOD_ROW + "\n" + GOOD_ROW.replace("0.001", "0.002").replace("Fig. 7a", "Fig. 7b"), ["line 3", "provenance differ"]),
    (HEADER + "\n" + GOOD_ROW.replace("series", "curve"), ["kind must be 'series' or 'peak'"]),
    (HEADER + "\n" + "T10,10,500", ["expected 12 fields, found 3"]),
    (HEADER + "\n" + GOOD_ROW.replace("slab_force", "sensor_force_P9"),
     ["line 2", "no sensor P9", "P3, P4, P5, P6, P7"]),
])
def test_bad_files_name_file_and_problem(tmp_path, text, fragments):
    p = tmp_path / "bad.csv"
    p.write_text(text)
    with pytest.raises(InputFileError) as ei:
        ex.read_experiments(p)
    msg = str(ei.value)
    assert str(p) in msg
    for f in fragments:
        assert f in msg, msg


def test_matching_by_test_conditions():
    s = [series(drop_height_m=10.0), series(drop_height_m=4.0), series(drop_height_m=10.0, bed_thickness_m=1.0)]
    assert ex.matching(s, 10.0, 500.0, 0.5) == [s[0]]
    assert ex.matching(s, 4.0) == [s[1]]


def test_overlay_on_the_matching_run(tmp_path):
    d = tmp_path / "run"
    synthetic.make_run(d, synthetic.Impact(T=0.01, rest=0.001), slab_frames=False)
    expdir = tmp_path / "exp"
    expdir.mkdir()
    ex.write_experiments(expdir / "a.csv", [series(), series(test_id="T4", drop_height_m=4.0)])
    a = analyze(load_run(d))
    found = run_experiments(a.run.metadata, expdir)
    assert [s.test_id for s in found] == ["T10"]
    out = fig_slab_load(a, d, found)
    assert out.read_bytes()[:4] == b"\x89PNG"


def test_check_experiments_cli(tmp_path, capsys):
    ex.write_experiments(tmp_path / "good.csv", [series()])
    assert main(["check-experiments", str(tmp_path)]) == 0
    assert "ok, 1 series" in capsys.readouterr().out
    (tmp_path / "bad.csv").write_text(HEADER + "\n" + GOOD_ROW.replace(",N,", ",kN,"))
    assert main(["check-experiments", str(tmp_path)]) == 2
    assert "bad.csv, line 2" in capsys.readouterr().err


def test_check_experiments_takes_one_file_and_says_when_nothing_was_checked(tmp_path, capsys):
    ex.write_experiments(tmp_path / "good.csv", [series(quantity="sensor_force_P3")])
    assert main(["check-experiments", str(tmp_path / "good.csv")]) == 0
    assert "good.csv: ok, 1 series" in capsys.readouterr().out
    empty = tmp_path / "empty"
    empty.mkdir()
    assert main(["check-experiments", str(empty)]) == 0
    out = capsys.readouterr().out
    assert "nothing checked" in out and str(empty / "README.md") not in out
    assert main(["check-experiments", str(tmp_path / "absent")]) == 2
    assert "no such file or folder" in capsys.readouterr().err


def test_scene_sensors_are_those_of_the_drop_deck():
    import re
    from rockshed.paths import REPO_ROOT
    deck = (REPO_ROOT / "inputs" / "drop.lmp").read_text()
    assert tuple(re.findall(r"^region rP(\d+) ", deck, re.M)) == tuple(n[1:] for n in ex.SCENE_SENSORS)


def test_shipped_experiments_folder_is_valid():
    # Whatever is added to results-ref/experiments must pass the loader.
    from rockshed.paths import EXPERIMENTS_DIR
    assert (EXPERIMENTS_DIR / "README.md").is_file()
    ex.load_directory(EXPERIMENTS_DIR)
