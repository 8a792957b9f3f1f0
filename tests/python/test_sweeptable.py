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


def test_bad_values(tmp_path):
    t = tmp_path / "t.txt"
    t.write_text("case preset h\na fa/st 1\n")
    with pytest.raises(InputFileError, match="not a preset name"):
        read_table(t)
    t.write_text("case h\na --\n")
    with pytest.raises(InputFileError, match="not a number"):
        read_table(t)
