"""Where the repository's own folders are, independent of the working directory."""

import subprocess
from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent
REPO_ROOT = PACKAGE_DIR.parents[1]
RESULTS_REF_DIR = REPO_ROOT / "results-ref"
EXPERIMENTS_DIR = RESULTS_REF_DIR / "experiments"
DOCS_POSTPROCESSING = REPO_ROOT / "docs" / "postprocessing.md"


def git(*args):
    """What git ARGS prints about this checkout, or None (no git, not a
    checkout, or git refused)."""
    try:
        r = subprocess.run(["git", "-C", str(REPO_ROOT), *args], capture_output=True, text=True, timeout=10,
                           stdin=subprocess.DEVNULL)
    except (OSError, subprocess.SubprocessError):
        return None
    return r.stdout.strip() if r.returncode == 0 else None


def git_commit():
    """The commit of this checkout, written next to every result; None if unknown."""
    return git("rev-parse", "HEAD") or None


def git_dirty():
    """True if tracked files differ from the commit; None if git cannot tell."""
    status = git("status", "--porcelain", "--untracked-files=no")
    return None if status is None else bool(status)
