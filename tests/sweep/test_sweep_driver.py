"""The sweep drivers (scripts/rockshed/drivers/sweep.py) on a stand-in case:
what the Bash sweep_case.sh and sweep.sh could not be tested for. A signal
to the driver alone (not to its process group) stops the case's whole tree,
FAILED says so and the case's lock is free again; two drivers on one case;
an orphaned run still holding a case folder. Seconds, no LIGGGHTS."""

import fcntl
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
SWEEP_CASE = REPO / "scripts" / "sweep_case.sh"
SWEEP = REPO / "scripts" / "sweep.sh"
sys.path.insert(0, str(REPO / "scripts"))

from rockshed.drivers import sweep as S  # noqa: E402

# A run_case.sh stand-in: mode=0 finishes (DONE), mode=1 starts a grandchild
# and both sleep (the grandchild's pid in OUTDIR/grandchild.pid), mode=2
# exits 3 without FAILED.
STAND_IN = """#!/usr/bin/python3
import os, subprocess, sys, time
if sys.argv[1] == "--check":
    sys.exit(0)
out = sys.argv[1]
mode = dict(w.split("=", 1) for w in sys.argv[2:]).get("mode", "0")
print("stand-in", " ".join(sys.argv[1:]), flush=True)
if mode == "1":
    child = subprocess.Popen(["sleep", "60"])
    with open(os.path.join(out, "grandchild.pid.tmp"), "w") as f:
        f.write(str(child.pid))
    os.rename(os.path.join(out, "grandchild.pid.tmp"), os.path.join(out, "grandchild.pid"))
    time.sleep(60)
elif mode == "2":
    sys.exit(3)
with open(os.path.join(out, "DONE"), "w") as f:
    f.write("now\\n")
"""


@pytest.fixture
def env(tmp_path):
    fake = tmp_path / "fake_run_case"
    fake.write_text(STAND_IN)
    fake.chmod(0o755)
    return dict(os.environ, ROCKSHED_RUN_CASE=str(fake))


def table(tmp_path, text):
    t = tmp_path / "table.txt"
    t.write_text(text)
    return t


def start(cmd, env):
    return subprocess.Popen([str(c) for c in cmd], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)


def run(cmd, env):
    return subprocess.run([str(c) for c in cmd], env=env, capture_output=True, text=True, timeout=60)


def wait_for(path, proc, seconds=30):
    deadline = time.time() + seconds
    while not path.exists():
        assert proc.poll() is None, proc.communicate()
        assert time.time() < deadline, f"no {path}"
        time.sleep(0.05)
    return int(path.read_text())


def alive(pid):
    """Running and not a zombie (a container's init may not reap orphans)."""
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def test_a_term_to_sweep_case_stops_the_whole_tree_and_frees_the_case(tmp_path, env):
    t = table(tmp_path, "case mode\nc 1\n")
    out = tmp_path / "out"
    p = start([SWEEP_CASE, t, out, 1], env)
    grandchild = wait_for(out / "c" / "grandchild.pid", p)
    assert alive(grandchild)
    os.kill(p.pid, signal.SIGTERM)         # the driver alone, as a scheduler or a user's kill does
    stdout, _ = p.communicate(timeout=30)
    assert p.returncode == 143
    time.sleep(0.2)
    assert not alive(grandchild), "the case's grandchild outlived the stop"
    failed = (out / "c" / "FAILED").read_text()
    assert failed.startswith("interrupted (SIGTERM)"), failed
    assert not (out / "c" / "DONE").exists()
    log = (out / "sweep.log").read_text()
    assert "start  c" in log and "FAILED c: interrupted (SIGTERM)" in log, log
    # the lock went with the driver: the case runs again at once
    table(tmp_path, "case mode\nc 0\n")
    r = run([SWEEP_CASE, t, out, 1], env)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "done   c (" in r.stdout and (out / "c" / "DONE").exists() and not (out / "c" / "FAILED").exists()
    assert (out / "c" / "sweep_row.txt").read_text() == "mode=0\nnp=1\n"
    assert "stand-in %s mode=0 render=0 np=1" % (out / "c") in (out / "c" / "run_case.log").read_text()


def test_two_sweep_cases_on_one_case_the_second_is_refused(tmp_path, env):
    t = table(tmp_path, "case mode\nc 1\n")
    out = tmp_path / "out"
    first = start([SWEEP_CASE, t, out, 1], env)
    try:
        grandchild = wait_for(out / "c" / "grandchild.pid", first)
        second = run([SWEEP_CASE, t, out, 1], env)
        assert second.returncode == 2
        assert "sweep_case.sh: case 'c' is being run by another process; refused" in second.stderr
        # the first one's case was not touched
        assert first.poll() is None and alive(grandchild)
        assert (out / "c" / "grandchild.pid").exists() and not (out / "c" / "FAILED").exists()
    finally:
        os.kill(first.pid, signal.SIGINT)
        first.communicate(timeout=30)
    assert first.returncode == 143         # as the Bash trap said, for INT too


def test_a_case_that_leaves_no_failed_gets_one(tmp_path, env):
    t = table(tmp_path, "case mode\nc 2\n")
    out = tmp_path / "out"
    r = run([SWEEP_CASE, t, out, 1, 2], env)
    assert r.returncode == 1
    assert (out / "c" / "FAILED").read_text() == "run_case.sh exited with status 3 (see run_case.log)\n"
    assert "FAILED c: run_case.sh exited with status 3 (see run_case.log)" in r.stdout
    missing = dict(env, ROCKSHED_RUN_CASE=str(tmp_path / "no-such-run-case"))
    r = run([SWEEP_CASE, t, out, 1], missing)
    assert r.returncode == 1
    assert (out / "c" / "FAILED").read_text().startswith("run_case.sh exited with status 127")
    assert "No such file" in (out / "c" / "run_case.log").read_text()


def test_an_orphaned_run_still_in_the_folder_is_not_removed_under_it(tmp_path, env):
    """A run_case.sh left running by a killed sweep_case.sh (SIGKILL: no
    trap) holds its folder's lock; the next sweep_case.sh does not delete
    the folder under it."""
    t = table(tmp_path, "case mode\nc 0\n")
    out = tmp_path / "out"
    (out / "c").mkdir(parents=True)
    (out / "c" / "run_case.log").write_text("running\n")
    fd = os.open(out / "c", os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)      # what case.py's take_folder holds while a case runs
        r = run([SWEEP_CASE, t, out, 1], env)
        assert r.returncode == 2 and "a run_case.sh still runs in" in r.stderr, r.stderr
        assert (out / "c" / "run_case.log").read_text() == "running\n"
    finally:
        os.close(fd)
    assert run([SWEEP_CASE, t, out, 1], env).returncode == 0


def test_a_term_to_the_sweep_alone_stops_every_running_case(tmp_path, env):
    t = table(tmp_path, "case mode\na 1\nb 1\nc 0\n")
    out = tmp_path / "out"
    p = start([SWEEP, t, out, "-j", "2"], env)
    pids = [wait_for(out / n / "grandchild.pid", p) for n in "ab"]
    os.kill(p.pid, signal.SIGTERM)
    stdout, stderr = p.communicate(timeout=60)
    assert p.returncode == 130, stdout + stderr
    assert "sweep.sh: interrupted; run the same command again to resume" in stderr
    time.sleep(0.2)
    assert not any(alive(g) for g in pids)
    assert all((out / n / "FAILED").exists() for n in "ab") and not (out / "c").exists()
    log = (out / "sweep.log").read_text()
    assert "# sweep interrupted after " in log and log.count("FAILED ") == 2, log
    # resumed: the stopped cases run again, all are done
    table(tmp_path, "case mode\na 0\nb 0\nc 0\n")
    r = run([SWEEP, t, out, "-j", "2"], env)
    assert "sweep: 3 cases, 3 done, 0 failed" in r.stdout, r.stdout + r.stderr


def test_usage_and_refusals_of_sweep_case(tmp_path, env):
    r = run([SWEEP_CASE, "t"], env)
    assert r.returncode == 2 and r.stderr.startswith("usage: scripts/sweep_case.sh TABLE OUTDIR INDEX [NP]")
    for args, message in ((["t", "o", "-1"], "'-1' looks like an option"),
                          (["t", "o", "01"], "INDEX '01' is not a whole number >= 1"),
                          (["t", "o", "1", "x"], "NP 'x' is not a whole number >= 1")):
        r = run([SWEEP_CASE, *args], env)
        assert r.returncode == 2 and message in r.stderr, (args, r.stderr)
    t = table(tmp_path, "case mode\nc 0\n")
    r = run([SWEEP_CASE, t, tmp_path / "out", 2], env)
    assert r.returncode == 2 and "rockshed-post: error: " in r.stderr and "has no case number 2 (it has 1)" in r.stderr


def test_study_refuses_an_unknown_sweep(tmp_path):
    r = run([REPO / "scripts" / "run_study.sh", tmp_path / "s", "no_such_sweep"], os.environ)
    assert r.returncode == 2 and "run_study.sh: no sweep 'no_such_sweep' in inputs/sweeps/" in r.stderr
    assert "validation" in r.stderr and not (tmp_path / "s").exists()


def test_time_left_in_words():
    assert [S.human(s) for s in (0, 89, 90, 5399, 5400, 7230)] == [
        "about 0 s", "about 89 s", "about 2 min", "about 90 min", "about 1 h 30 min", "about 2 h 1 min"]


def test_whole_numbers_as_the_shell_took_them():
    assert [S.whole_number(t) for t in ("1", "12", "0", "01", "-1", "1.0", " 1", "", "²")] == \
        [True, True, False, False, False, False, False, False, False]
