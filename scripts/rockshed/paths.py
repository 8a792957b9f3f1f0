"""Where the repository's own folders are, independent of the working directory."""

from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent
REPO_ROOT = PACKAGE_DIR.parents[1]
RESULTS_REF_DIR = REPO_ROOT / "results-ref"
EXPERIMENTS_DIR = RESULTS_REF_DIR / "experiments"
DOCS_POSTPROCESSING = REPO_ROOT / "docs" / "postprocessing.md"
