"""The sweep-table reader (rockshed/sweeptable.py): '-' for "not given" and
the preset column."""

import pytest

from rockshed.errors import InputFileError
from rockshed.sweeptable import read_table


def test_not_given_and_preset(tmp_path):
    t = tmp_path / "t.txt"
    t.write_text("# one setting at a time\n"
                 "case  preset  h   L\n"
                 "ref   -       -   -\n"
                 "fast  fast    -   -\n"
                 "big   fast    -   3.4   # the preset's L overridden\n"
                 "h4    -       4   -\n")
    cases = {c.name: c.arguments() for c in read_table(t)}
    assert cases == {"ref": [], "fast": ["preset=fast"], "big": ["preset=fast", "L=3.4"], "h4": ["h=4"]}


def test_a_soil_column(tmp_path):
    """The soil column names a soil of inputs/soils.txt per row; the sweep's
    check of a finished case compares it with metadata.json's "soil"."""
    import json
    from rockshed.sweeptable import case_status
    t = tmp_path / "t.txt"
    t.write_text("case soil h\nseed_h4 - 4\ngravel_h4 gravel 4\n")
    cases = {c.name: c for c in read_table(t)}
    assert {n: c.arguments() for n, c in cases.items()} == {"seed_h4": ["h=4"], "gravel_h4": ["soil=gravel", "h=4"]}
    for name, ran in (("seed_h4", "seed"), ("gravel_h4", "seed")):
        d = tmp_path / "out" / name
        d.mkdir(parents=True)
        (d / "DONE").write_text("")
        (d / "metadata.json").write_text(json.dumps({"soil": ran, "parameters": {"h": 4.0}}))
    assert case_status(tmp_path / "out", cases["seed_h4"])[0] == "done"
    state, detail = case_status(tmp_path / "out", cases["gravel_h4"])
    assert state == "changed" and "soil seed -> gravel" in detail
    t.write_text("case soil h\na gr/avel 1\n")
    with pytest.raises(InputFileError, match="soil 'gr/avel' is not a soil name"):
        read_table(t)


def test_bad_values(tmp_path):
    t = tmp_path / "t.txt"
    t.write_text("case preset h\na fa/st 1\n")
    with pytest.raises(InputFileError, match="not a preset name"):
        read_table(t)
    t.write_text("case h\na --\n")
    with pytest.raises(InputFileError, match="not a number"):
        read_table(t)


def test_a_choice_parameter_is_a_column(tmp_path):
    """Issue 28 (unclear): rolling_model could not be a sweep column ('not a
    number'). A choice parameter takes one of its names; another is refused
    naming the choices."""
    t = tmp_path / "t.txt"
    t.write_text("case rolling_model mu_roll\na epsd2 0.1\nb epsd 0.1\nc - 0.2\n")
    cases = {c.name: c.arguments() for c in read_table(t)}
    assert cases == {"a": ["rolling_model=epsd2", "mu_roll=0.1"], "b": ["rolling_model=epsd", "mu_roll=0.1"],
                     "c": ["mu_roll=0.2"]}
    t.write_text("case rolling_model\na epsd3\n")
    with pytest.raises(InputFileError, match="value 'epsd3' of column 'rolling_model' is not one of its "
                                             "choices: epsd2, epsd"):
        read_table(t)
