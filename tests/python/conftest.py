"""Make the package under scripts/ and the synthetic-run helper importable
from wherever pytest is started."""

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
SCRIPTS = HERE.parents[1] / "scripts"
for p in (str(SCRIPTS), str(HERE)):
    if p not in sys.path:
        sys.path.insert(0, p)


import os  # noqa: E402
import subprocess  # noqa: E402

import pytest  # noqa: E402

CLI = HERE.parents[1] / "scripts" / "rockshed-post"


def run_cli(*args, cwd):
    """The command as run_case.sh runs it: a subprocess, no display."""
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "MPLBACKEND", "WAYLAND_DISPLAY")}
    return subprocess.run([str(CLI), *map(str, args)], cwd=cwd, env=env, capture_output=True, text=True, timeout=120)


@pytest.fixture(scope="session")
def cli_run(tmp_path_factory):
    """A synthetic run folder processed once by `rockshed-post run` from
    another working directory; shared because drawing figures is the slow part."""
    import synthetic
    d = tmp_path_factory.mktemp("cli") / "case"
    synthetic.make_run(d, frame_every=50)
    result = run_cli("run", d, "--no-experiments", cwd=d.anchor)
    return d, result
