"""What a case leaves when it is stopped, and what it says when it ends
(issues 15 and 16): a signal ends LIGGGHTS with the case and is recorded,
LIGGGHTS' forced restart file is left nowhere, one case at a time in a
folder, and the end line says what summary.json says."""

import json
import os
import re
import signal
import subprocess
import time

import pytest

from conftest import LMP, RUN_CASE, TINY_BED, run_case

# Never at rest (rest_v): a LIGGGHTS left running by the stop would go on to
# t_max = 20 s of drop, minutes of wall time, far beyond the wait of
# _left_running (the test stops it within its first 0.1 s).
LONG = TINY_BED + ["block_radius=0.15", "block_mass=36", "h=1", "t_max=20", "rest_v=1e-9"]


def _start(out, cache, cwd, quiet=False):
    env = dict(os.environ, ROCKSHED_BED_CACHE=str(cache), LIGGGHTS_PFC=str(LMP))
    env.pop("ROCKSHED_QUIET", None)
    if quiet:
        env["ROCKSHED_QUIET"] = "1"
    return subprocess.Popen([str(RUN_CASE), str(out), *LONG], env=env, cwd=str(cwd),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _wait_for_drop(out, proc):
    ts = out / "raw" / "timeseries.txt"
    deadline = time.time() + 300
    while not (ts.exists() and ts.stat().st_size > 2000):
        assert proc.poll() is None, proc.communicate()
        assert time.time() < deadline
        time.sleep(0.2)


def _liggghts_in(out):
    r = subprocess.run(["pgrep", "-f", str(out / "raw")], stdout=subprocess.PIPE, text=True)
    return r.stdout.split()


def _left_running(out, timeout=10):
    """The pids of processes running in OUT's raw/ (LIGGGHTS) once none is
    left, or TIMEOUT s have passed ([] at once where the case's driver
    waited for its tree)."""
    deadline = time.time() + timeout
    while _liggghts_in(out) and time.time() < deadline:
        time.sleep(0.1)
    return _liggghts_in(out)


# Quiet too: without ROCKSHED_QUIET the driver relays LIGGGHTS' screen through
# a pipe, and a LIGGGHTS it failed to stop would die of SIGPIPE once the
# driver is gone, so only the quiet case shows that the driver itself stops
# its tree (mutant tried: no stop of the tree and no PDEATHSIG, caught only
# quiet).
@pytest.mark.parametrize("sig, quiet", [(signal.SIGTERM, False), (signal.SIGINT, False), (signal.SIGTERM, True)])
def test_a_signal_ends_the_case_and_everything_it_started(tiny, cache, tmp_path, sig, quiet):
    cwd = tmp_path / "cwd"
    cwd.mkdir()
    out = tmp_path / "case"
    proc = _start(out, cache, cwd, quiet)
    _wait_for_drop(out, proc)
    # a second case in the same folder is refused while the first runs
    env = dict(os.environ, ROCKSHED_BED_CACHE=str(cache), LIGGGHTS_PFC=str(LMP))
    second = subprocess.run([str(RUN_CASE), str(out), *LONG], env=env, capture_output=True, text=True)
    assert second.returncode == 2 and "another run_case.sh is running" in second.stderr, second.stderr
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode != 0
    assert _left_running(out) == [], "LIGGGHTS was left running"
    name = "INT" if sig == signal.SIGINT else "TERM"
    assert (out / "FAILED").read_text().startswith(f"interrupted (SIG{name}) while running the drop")
    assert not (out / "DONE").exists()
    # LIGGGHTS writes restart_forced_liggghts_<step>.data where it runs on a signal
    left = [p for p in list(cwd.rglob("*")) + list(out.rglob("restart_forced*")) if p.is_file()]
    assert left == [], left
    # the folder is ours: the same command runs the case again
    assert "did not write" not in run_case(out, ["h=x"], cache, check=False).stderr


def test_end_line_in_engineering_units_agrees_with_summary(tiny):
    line = [l for l in tiny.proc.stdout.splitlines() if l.startswith("run_case.sh: done:")]
    assert len(line) == 1, tiny.proc.stdout
    s = json.loads((tiny.path / "summary.json").read_text())
    m = re.search(r"peak slab load ([0-9.]+) kN at ([0-9.]+) ms", line[0])
    assert float(m.group(1)) == pytest.approx(s["peak_slab_force_N"] / 1e3, rel=1e-3)
    assert float(m.group(2)) == pytest.approx(s["time_of_peak_slab_force_s"] * 1e3, rel=1e-2)
    m = re.search(r"max penetration ([0-9.]+) mm", line[0])
    assert float(m.group(1)) == pytest.approx(s["max_penetration_m"] * 1e3, rel=1e-3)
    # the headline measures of the impact (docs/postprocessing.md)
    m = re.search(r"penetration at the end of deceleration ([0-9.]+) mm; impact ([0-9.]+) ms", line[0])
    assert float(m.group(1)) == pytest.approx(s["penetration_end_of_deceleration_m"] * 1e3, rel=1e-3)
    assert float(m.group(2)) == pytest.approx(s["impact_duration_s"] * 1e3, rel=1e-2)
    assert "ROCKSHED-END" not in tiny.proc.stdout + tiny.proc.stderr
    # progress and results on stdout; stderr holds only warnings
    assert "drop into" in tiny.proc.stdout
    assert all("warning" in l for l in tiny.proc.stderr.splitlines()), tiny.proc.stderr


def test_quiet_and_check_of_a_cached_bed(tiny, cache, tmp_path):
    out = tmp_path / "q"
    p = run_case(out, ["--quiet"] + TINY_BED + ["block_radius=0.15", "block_mass=36", "h=0.5",
                                                 "t_max=0.005"], cache)
    assert p.stdout.splitlines() and all(l.startswith("run_case.sh: done:") for l in p.stdout.splitlines()), \
        p.stdout
    env = dict(os.environ, ROCKSHED_BED_CACHE=str(cache), LIGGGHTS_PFC=str(LMP))
    c = subprocess.run([str(RUN_CASE), "--check", *TINY_BED, "block_radius=0.15", "block_mass=36"], env=env,
                       capture_output=True, text=True)
    assert c.returncode == 0 and "bed         cached: " in c.stdout and tiny.meta["bed"]["key"] in c.stdout


def test_a_finished_case_holds_only_what_run_case_calls_its_own(tiny, tmp_path):
    """Every file a case writes must be one run_case.sh knows as its own:
    a case interrupted after the post-processing (processed/ written) was
    refused by the same command ("files that run_case.sh did not write")."""
    import shutil
    from rockshed.drivers import case as C
    again = tmp_path / "again"
    shutil.copytree(tiny.path, again)
    (again / "DONE").unlink()
    unknown = sorted(p.name for p in again.iterdir() if p.name not in C.OURS)
    assert unknown == [], unknown
    out, lock = C.take_folder(again)
    lock.release()
    # a fresh raw/ with only the marker a case writes first (its folder is then known for a case's)
    assert sorted(p.name for p in out.iterdir()) == ["raw"]
    assert [p.name for p in (out / "raw").iterdir()] == [C.MARKER]
