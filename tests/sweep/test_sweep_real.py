"""A tiny real sweep: scripts/sweep.sh with scripts/run_case.sh on the tiny bed
of tests/scene (about 300 spheres). Three cases on one soil share one bed,
built once although two cases start together; one case fails on purpose (a
kinetic-energy blow-up threshold it must exceed) and is recorded while the
others finish; the sweep tables are written. The machinery alone (resumption,
refused tables) is in test_sweep_machinery.py."""

import csv
import json
import os
import subprocess
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
SWEEP = REPO / "scripts" / "sweep.sh"
LMP = Path(os.environ.get("LIGGGHTS_PFC", REPO / "build" / "liggghts-pfc"))

# The tiny bed and block of tests/scene/conftest.py, short drops.
TABLE = """# tiny sweep for the tests
case     L    block_radius  block_mass  t_max  h    blowup
h0.5     0.8  0.15          36          0.01   0.5  3
h1       0.8  0.15          36          0.01   1    3
h2       0.8  0.15          36          0.01   2    3
broken   0.8  0.15          36          0.01   1    0.01
"""


def test_tiny_sweep_shares_the_bed_and_records_the_failure(tmp_path):
    table = tmp_path / "tiny.txt"
    table.write_text(TABLE)
    out = tmp_path / "sweep"
    env = dict(os.environ, ROCKSHED_BED_CACHE=str(tmp_path / "beds"), LIGGGHTS_PFC=str(LMP))
    r = subprocess.run(["bash", str(SWEEP), str(table), str(out), "-j", "2"], env=env,
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, universal_newlines=True,
                       timeout=1200)
    assert r.returncode == 1, r.stdout  # one case failed
    assert "4 cases, 3 done, 1 failed" in r.stdout, r.stdout
    assert "failed: broken:" in r.stdout and "unstable" in r.stdout

    beds = [d for d in (tmp_path / "beds").iterdir() if d.is_dir()]
    assert len(beds) == 1, beds  # one soil, one bed, although two cases started together
    reused = []
    for name in ("h0.5", "h1", "h2"):
        meta = json.loads((out / name / "metadata.json").read_text())
        assert meta["bed"]["key"] == beds[0].name
        reused.append(meta["bed"]["reused"])
        assert (out / name / "DONE").exists() and (out / name / "summary.json").exists()
    assert reused.count(False) <= 1 and reused.count(True) >= 2, reused

    rows = list(csv.DictReader(open(out / "summary.csv")))
    assert sorted(row["case"] for row in rows) == ["broken", "h0.5", "h1", "h2"]
    assert (out / "table2.md").exists()


def test_ctrl_c_of_a_real_sweep_leaves_nothing_behind(tmp_path):
    """Ctrl-C of a sweep left a 3 MB restart_forced_liggghts_<N>.data in the
    caller's folder, twice out of two tries (issue 15). Ctrl-C signals the
    whole foreground process group, as killpg does here."""
    import signal
    import time
    table = tmp_path / "long.txt"
    # never at rest: a process left running would go on for t_max = 20 s of
    # drop, minutes, far beyond the wait for the processes to end below
    table.write_text("case  L    block_radius  block_mass  t_max  h  rest_v\n"
                     "long  0.8  0.15          36          20     1  1e-9\n")
    cwd = tmp_path / "cwd"
    cwd.mkdir()
    out = tmp_path / "sweep"
    env = dict(os.environ, ROCKSHED_BED_CACHE=str(tmp_path / "beds"), LIGGGHTS_PFC=str(LMP))
    proc = subprocess.Popen(["bash", str(SWEEP), str(table), str(out)], env=env, cwd=str(cwd),
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, universal_newlines=True,
                            start_new_session=True)
    ts = out / "long" / "raw" / "timeseries.txt"
    deadline = time.time() + 600
    while not (ts.exists() and ts.stat().st_size > 2000):
        assert proc.poll() is None and time.time() < deadline, proc.communicate()[0]
        time.sleep(0.2)
    os.killpg(proc.pid, signal.SIGINT)
    text = proc.communicate(timeout=120)[0]
    assert proc.returncode != 0, text

    def left():
        return subprocess.run(["pgrep", "-f", str(out)], stdout=subprocess.PIPE, universal_newlines=True).stdout

    deadline = time.time() + 10        # none at once where the sweep waited for its cases' trees
    while left() and time.time() < deadline:
        time.sleep(0.1)
    assert left() == "", "processes left running: " + left()
    assert list(cwd.iterdir()) == [], list(cwd.iterdir())
    assert not list(out.rglob("restart_forced*"))
    assert (out / "long" / "FAILED").exists() and not (out / "long" / "DONE").exists()
    assert "interrupted" in (out / "sweep.log").read_text()
