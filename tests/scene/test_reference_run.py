"""The production scene against its stored reference: runs/reference, the
case README.md's first command runs (and .ci/run with it), compared with
results-ref/h10-reference by `rockshed-post compare`, with the tolerances
per quantity of docs/postprocessing.md "Regression comparison".

Skipped, and shown as skipped, when runs/reference is not there or was made
from another commit (then rerun README.md's first command)."""

import json
import subprocess

import pytest

from conftest import REPO

RUN = REPO / "runs" / "reference"
STORED = REPO / "results-ref" / "h10-reference"


def _head():
    p = subprocess.run(["git", "-C", str(REPO), "rev-parse", "HEAD"], capture_output=True, text=True)
    return p.stdout.strip() if p.returncode == 0 else None


def test_reference_case_is_the_stored_one():
    if not (RUN / "DONE").is_file():
        pytest.skip(f"{RUN} has not been run: README.md's first command makes it")
    made_by = json.loads((RUN / "metadata.json").read_text()).get("git_commit")
    if made_by != _head():
        pytest.skip(f"{RUN} was made by commit {made_by}, not HEAD: rerun README.md's first command")
    p = subprocess.run([str(REPO / "scripts" / "rockshed-post"), "compare", str(RUN), str(STORED)],
                       capture_output=True, text=True)
    assert p.returncode == 0, f"runs/reference differs from {STORED}:\n{p.stdout[-4000:]}\n{p.stderr[-2000:]}"
