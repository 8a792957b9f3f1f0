"""The skips_show plugin (tests/support/skips_show.py): a pytest run with a
skipped test exits with CTest's SKIP_RETURN_CODE 77, a failure still fails,
and a run without skips exits 0. Each case is a pytest run on a file of two
tests (about a second each)."""

import subprocess
import sys
from pathlib import Path

import pytest

SUPPORT = Path(__file__).resolve().parents[1] / "support"


@pytest.mark.parametrize("second, status", [
    ("assert True", 0),
    ("pytest.skip('no cluster here')", 77),
    ("assert False", 1),
])
def test_exit_status(tmp_path, second, status):
    skip_and = "pytest.skip('no cluster here')" if status == 1 else "assert True"
    (tmp_path / "test_sample.py").write_text(
        "import pytest\n\n"
        f"def test_first():\n    {skip_and}\n\n"
        f"def test_second():\n    {second}\n")
    p = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-p", "skips_show",
                        str(tmp_path)], capture_output=True, text=True, cwd=tmp_path,
                       env={"PYTHONPATH": str(SUPPORT), "PATH": "/usr/bin:/bin"})
    assert p.returncode == status, p.stdout + p.stderr
    if "skip" in second + skip_and:
        assert "test(s) skipped" in p.stdout and "no cluster here" in p.stdout, p.stdout
