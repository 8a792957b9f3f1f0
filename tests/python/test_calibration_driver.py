"""scripts/run_calibration.sh and run_calibrations.sh
(scripts/rockshed/drivers/calibration.py) on a stand-in for LIGGGHTS: the
refusals, FAILED and DONE, the stop of the process tree on a signal, the
folder lock, a table's skip and interrupt. Each test takes about a second."""

import csv
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
ONE = REPO / "scripts" / "run_calibration.sh"
TABLE = REPO / "scripts" / "run_calibrations.sh"

# What LIGGGHTS does for the driver, cheaply: it reads -var out, writes
# calibration.txt there (a linear elastic specimen: E = 5 MPa, nu = 0.3) and
# the screen lines the driver reads. STANDIN_MODE chooses a failure instead;
# 'sleep' writes its pid and its child's into STANDIN_PIDS and waits.
STANDIN = r'''#!{python}
import os, subprocess, sys, time
argv = sys.argv[1:]
out = argv[argv.index("out") + 1]
mode = os.environ.get("STANDIN_MODE", "ok")
with open(os.path.join(out, "argv.txt"), "w") as fh:
    fh.write(os.getcwd() + "\n" + "\n".join(argv) + "\n")
# as LIGGGHTS leaves where it runs when a signal stops it
open("restart_forced_liggghts_100.data", "w").write("x")
print("LIGGGHTS (Version LIGGGHTS-PUBLIC 3.8.0, stand-in)", flush=True)
if mode == "fail":
    print("ERROR: the stand-in fails on purpose (standin.cpp:1)", flush=True)
    sys.exit(1)
if mode == "noiso":
    print("ROCKSHED-ERROR: isotropic compression did not converge", flush=True)
    sys.exit(1)
if mode == "sleep":
    child = subprocess.Popen(["sleep", "30"])
    pids = os.environ["STANDIN_PIDS"]
    with open(os.path.join(pids, f"{{os.getpid()}}.tmp"), "w") as fh:
        fh.write(f"{{os.getpid()}} {{child.pid}}\n")
    os.rename(os.path.join(pids, f"{{os.getpid()}}.tmp"), os.path.join(pids, f"{{os.getpid()}}.pids"))
    time.sleep(30)
    sys.exit(0)
rows = {{"fewrows": 2, "norows": 0}}.get(mode, 41)
step = 2e-4 if mode == "coarse" else 5e-6      # coarse: a fast loading, as cal_rate=10 gives
E, nu, p3 = 5e6, 0.3, 1e5
with open(os.path.join(out, "calibration.txt"), "w") as fh:
    fh.write("# time[s] eps_x[-] eps_y[-] eps_z[-] sigma_x[Pa] sigma_y[Pa] sigma_z[Pa] phi[-] ke[J]\n")
    for k in range(rows):
        ez = step * k
        fh.write(f"{{k * 1e-3}} {{nu * ez}} {{nu * ez}} {{-ez}} {{p3}} {{p3}} {{p3 + E * ez}} 0.55 0\n")
print("ROCKSHED-ISO: stresses 1e5 1e5 1e5 Pa, solid fraction 0.55, 123 spheres, box 0.6 m")
print("ROCKSHED-TRIAX: strain rate 0.01 /s, inertial number 2e-05 (quasi-static below 1e-3)")
'''


@pytest.fixture
def env(tmp_path):
    exe = tmp_path / "liggghts-standin"
    exe.write_text(STANDIN.format(python=sys.executable))
    exe.chmod(0o755)
    pids = tmp_path / "pids"
    pids.mkdir()
    e = dict(os.environ, LIGGGHTS_PFC=str(exe), STANDIN_PIDS=str(pids), ROCKSHED_QUIET="1")
    e.pop("CAL_FIT_STRAIN", None)
    return e


def run(cmd, env, **kw):
    return subprocess.run([str(c) for c in cmd], env=env, capture_output=True, text=True, timeout=60, **kw)


def alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def wait_for_pids(folder, n, timeout=20):
    """The pids the N sleeping stand-ins wrote (each: its own, its child's)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        files = sorted(Path(folder).glob("*.pids"))
        if len(files) >= n:
            return [int(p) for f in files for p in f.read_text().split()]
        time.sleep(0.05)
    raise AssertionError(f"{n} stand-ins did not start within {timeout} s")


# ---------------------------------------------------------------- one test

@pytest.mark.parametrize("args, words", [
    (["h=3"], ["'h=3'", "does nothing here"]),
    (["plate_diameter=0.6"], ["'plate_diameter=0.6'", "run_platetest.sh", "does nothing here"]),
    (["mu_roll=3"], ["'mu_roll=3'", "[0, 1]"]),
    (["mu_roll"], ["'mu_roll' is not NAME=VALUE"]),
])
def test_refused_argument_creates_nothing(tmp_path, env, args, words):
    out = tmp_path / "cal"
    p = run([ONE, out, *args], env)
    assert p.returncode == 2, p.stderr
    for w in words:
        assert w in p.stderr and p.stderr.startswith("run_calibration.sh: "), p.stderr
    assert not out.exists()
    assert list((tmp_path / "pids").iterdir()) == []


@pytest.mark.parametrize("first, words", [
    ("-o", "unknown option '-o'"), ("mu_roll=0.1", "must be the output folder"), ("a b", "holds a blank"),
])
def test_refused_folder_names(tmp_path, env, first, words):
    p = run([ONE, first], env, cwd=tmp_path)
    assert p.returncode == 2 and words in p.stderr, p.stderr
    assert sorted(x.name for x in tmp_path.iterdir()) == ["liggghts-standin", "pids"]


def test_foreign_file_is_refused_and_kept(tmp_path, env):
    out = tmp_path / "cal"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    p = run([ONE, out], env)
    assert p.returncode == 2 and "(notes.txt)" in p.stderr and "nothing was deleted" in p.stderr, p.stderr
    assert [x.name for x in out.iterdir()] == ["notes.txt"]


def test_done_with_the_stand_in(tmp_path, env):
    out = tmp_path / "cal"
    p = run([ONE, out, "mu_roll=0.25", "seed=10067"], dict(env, CAL_FIT_STRAIN="1e-4"))
    assert p.returncode == 0, p.stderr
    assert p.stdout.startswith("calibration: E = 5 MPa") and "20 rows over 0.0001 axial strain" in p.stdout
    assert (out / "DONE").is_file() and not (out / "FAILED").exists()
    res = json.loads((out / "calibration.json").read_text())
    assert res["E_Pa"] == pytest.approx(5e6) and res["nu"] == pytest.approx(0.3)
    assert (res["strain_rate_1_s"], res["inertial_number"], res["particles"]) == (0.01, 2e-05, 123)
    assert res["fit_axial_strain"] == 1e-4 and res["confining_stress_Pa"] > 0
    cwd, *argv = (out / "raw" / "argv.txt").read_text().splitlines()
    assert Path(cwd) == out / "raw"
    assert argv[argv.index("-in") + 1].endswith("inputs/calibration.lmp")
    assert argv[argv.index("-log") + 1] == str(out / "raw" / "log.calibration.lammps")
    given = {argv[i + 1]: argv[i + 2] for i, a in enumerate(argv) if a == "-var"}
    # the size classes are drawn with the next prime above seed, as for the bed
    assert given["mu_roll"] == "0.25" and given["seed"] == "10067" and given["seed_psd"] == "10069"
    assert (out / "raw" / "screen.calibration.txt").read_text().startswith("LIGGGHTS (Version")
    assert not list((out / "raw").glob("restart_forced_*"))
    # a calibration folder is taken again: the former run is replaced
    p = run([ONE, out, "mu_roll=0.25"], env)
    assert p.returncode == 0 and "5e-05 axial strain" in p.stdout, p.stderr


def test_liggghts_failure_gives_failed(tmp_path, env):
    out = tmp_path / "cal"
    p = run([ONE, out], dict(env, STANDIN_MODE="fail"))
    assert p.returncode == 1, p.stderr
    failed = (out / "FAILED").read_text()
    assert failed.startswith("calibration failed: ERROR: the stand-in fails on purpose"), failed
    assert "--- last lines of" in failed and "screen.calibration.txt" in failed
    assert "run_calibration.sh: FAILED: calibration failed: ERROR" in p.stderr
    assert not (out / "DONE").exists() and not (out / "calibration.json").exists()


def test_fit_failure_gives_failed_not_a_traceback(tmp_path, env):
    out = tmp_path / "cal"
    p = run([ONE, out], dict(env, STANDIN_MODE="fewrows"))
    assert p.returncode == 1, p.stderr
    failed = (out / "FAILED").read_text()
    assert failed.startswith("calibration analysis failed: only 1 rows within the fit window of 5e-05"), failed
    assert "the axial loading wrote 1 rows in all" in failed and "raise cal_strain" in failed, failed
    assert "Traceback" not in p.stderr and not (out / "DONE").exists()
    p = run([ONE, tmp_path / "cal2"], dict(env, CAL_FIT_STRAIN="five"))
    assert p.returncode == 1 and "Traceback" not in p.stderr
    failed = (tmp_path / "cal2" / "FAILED").read_text()
    assert failed.startswith("calibration analysis failed: CAL_FIT_STRAIN (the fit window, in the environment) "
                             "must be an axial strain > 0 such as 5e-5, got 'five'"), failed
    p = run([ONE, tmp_path / "cal3"], dict(env, STANDIN_MODE="norows"))
    assert p.returncode == 1 and "Traceback" not in p.stderr, p.stderr
    assert "has no rows: the axial loading wrote none" in (tmp_path / "cal3" / "FAILED").read_text()


def test_fit_window_too_narrow_names_what_run_calibration_takes(tmp_path, env):
    """Issue 28, case 11 (cal_rate=10 cal_size=0.4): the hint named
    --fit-strain, an option of the fit's CLI that run_calibration.sh does
    not take. It names what the user can set: cal_rate (to the rate that
    fits), cal_dt_fraction, or CAL_FIT_STRAIN in the environment; the value
    it gives works."""
    out = tmp_path / "cal"
    p = run([ONE, out, "cal_rate=10", "cal_size=0.4"], dict(env, STANDIN_MODE="coarse"))
    assert p.returncode == 1 and "Traceback" not in p.stderr, p.stderr
    failed = (out / "FAILED").read_text().splitlines()[0]
    assert "--fit-strain" not in failed and "--fit-strain" not in p.stderr, failed
    assert failed.startswith("calibration analysis failed: only 0 rows within the fit window of 5e-05 axial "
                             "strain (at least 3 are needed): a row every 0.0002 of axial strain"), failed
    # the stand-in prints a rate of 0.01 /s: 3 rows need a window of 6e-4, 12 times 5e-5
    assert "lower cal_rate 12-fold (cal_rate <= 0.000833 1/s) or cal_dt_fraction" in failed, failed
    window = re.search(r"widen the window to CAL_FIT_STRAIN=([0-9.e-]+) in the environment", failed)
    assert window, failed
    p = run([ONE, tmp_path / "cal2", "cal_rate=10", "cal_size=0.4"],
            dict(env, STANDIN_MODE="coarse", CAL_FIT_STRAIN=window.group(1)))
    assert p.returncode == 0 and (tmp_path / "cal2" / "DONE").exists(), p.stderr
    assert "3 rows over 0.000606 axial strain" in p.stdout, p.stdout


SIGNALS = [(signal.SIGTERM, "SIGTERM", 143), (signal.SIGINT, "SIGINT", 130), (signal.SIGHUP, "SIGHUP", 129)]


@pytest.mark.parametrize("sig, name, status", SIGNALS)
def test_signal_stops_the_tree_and_writes_failed(tmp_path, env, sig, name, status):
    out = tmp_path / "cal"
    proc = subprocess.Popen([str(ONE), str(out)], env=dict(env, STANDIN_MODE="sleep"),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        pids = wait_for_pids(tmp_path / "pids", 1)
        # one test at a time in a folder
        second = run([ONE, out], env)
        assert second.returncode == 2 and "another run_calibration.sh is running" in second.stderr, second.stderr
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == status, err
    failed = (out / "FAILED").read_text()
    assert failed.startswith(f"interrupted ({name}); run the same command again to rerun the calibration"), failed
    assert not [p for p in pids if alive(p)], "a process of the test was left running"
    assert not list((out / "raw").glob("restart_forced_*")) and not (out / "DONE").exists()


# ---------------------------------------------------------------- a table

def _table(tmp_path, rows="a   0\nb   0.2\n"):
    t = tmp_path / "t.txt"
    t.write_text("common  cal_size=0.6\ncase    mu_roll\n" + rows)
    return t


def test_table_runs_skips_and_records(tmp_path, env):
    t, out = _table(tmp_path), tmp_path / "out"
    p = run([TABLE, t, out, "-j", "2"], env)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "run_calibrations.sh: a: calibration: E = 5 MPa" in p.stdout
    assert p.stdout.rstrip().endswith(f"run_calibrations.sh: 2 tests done: {out}/calibration_table.md")
    with open(out / "calibration_table.csv") as fh:
        assert [r["case"] for r in csv.DictReader(fh)] == ["a", "b"]
    assert (out / "b.args").read_text() == "cal_size=0.6 mu_roll=0.2\n"
    prov = json.loads((out / "provenance.json").read_text())
    assert prov["command"] == "scripts/run_calibrations.sh t.txt OUTDIR -j 2" and prov["table"] == t.read_text()
    p = run([TABLE, t, out], env)
    assert p.returncode == 0 and p.stdout.count("skipped") == 2, p.stdout + p.stderr
    # a changed row runs again, the other is skipped
    t.write_text(t.read_text().replace("b   0.2", "b   0.3"))
    p = run([TABLE, t, out], env)
    assert p.returncode == 0 and p.stdout.count("skipped") == 1 and "b: calibration" in p.stdout, p.stdout


def test_table_failed_row_goes_on(tmp_path, env):
    t, out = _table(tmp_path), tmp_path / "out"
    p = run([TABLE, t, out], dict(env, STANDIN_MODE="fail"))
    assert p.returncode == 1
    assert "run_calibrations.sh: a: FAILED (calibration failed: ERROR: the stand-in" in p.stderr, p.stderr
    assert "run_calibrations.sh: b: FAILED (" in p.stderr and "some tests failed" in p.stderr
    assert (out / "provenance.json").is_file()


@pytest.mark.parametrize("args, words", [
    (["-x"], "unknown option '-x'"), (["-j"], "-j needs a number"), (["-j", "0"], "-j must be a whole number"),
    (["extra"], "unexpected argument 'extra'"),
])
def test_table_refusals(tmp_path, env, args, words):
    t = _table(tmp_path)
    p = run([TABLE, t, tmp_path / "out", *args], env)
    assert p.returncode == 2 and words in p.stderr, p.stderr
    assert not (tmp_path / "out").exists()


def test_table_bad_row_refused_before_anything_runs(tmp_path, env):
    t = _table(tmp_path, "a   0\nbad 3\n")
    p = run([TABLE, t, tmp_path / "out"], env)
    assert p.returncode == 2 and "run_calibrations.sh: bad: argument 'mu_roll=3'" in p.stderr, p.stderr
    assert "row 'bad' refused (nothing was run)" in p.stderr
    assert not (tmp_path / "out").exists()


def processes_under(folder):
    """Every live process whose command line names FOLDER (a test's driver,
    its stand-in LIGGGHTS), however far from this one in the tree."""
    found = []
    for e in os.listdir("/proc"):
        if e.isdigit() and int(e) != os.getpid():
            try:
                line = Path(f"/proc/{e}/cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
            except OSError:
                continue
            if str(folder) in line and alive(int(e)):
                found.append((int(e), line))
    return found


# issue 28, case 8: a kill -TERM of run_calibrations.sh left run_calibration.sh
# and LIGGGHTS running, orphaned (the shell table of before the Python drivers)
@pytest.mark.parametrize("sig, name, status", SIGNALS)
@pytest.mark.parametrize("jobs", ["1", "2"])
def test_table_signal_stops_every_test(tmp_path, env, sig, name, status, jobs):
    t, out = _table(tmp_path), tmp_path / "out"
    proc = subprocess.Popen([str(TABLE), str(t), str(out), "-j", jobs], env=dict(env, STANDIN_MODE="sleep"),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        pids = wait_for_pids(tmp_path / "pids", int(jobs))
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == status, err
    assert f"interrupted ({name})" in err
    started = ("a", "b")[:int(jobs)]
    for case in started:
        assert (out / case / "FAILED").read_text().startswith(f"interrupted ({name})")
    assert not [p for p in pids if alive(p)], "a process of a test was left running"
    assert not processes_under(out), "a run_calibration.sh or LIGGGHTS of the table was left running"
    if jobs == "1":
        assert not (out / "b").exists(), "a row after the interrupt was started"
    assert not (out / "calibration_table.md").exists()


def test_two_tables_on_one_outdir(tmp_path, env):
    """Issue 28, case 9: a second run_calibrations.sh on the OUTDIR of one
    that runs is refused, naming the first (its command and pid), before it
    writes anything; the first goes on undisturbed."""
    t, out = _table(tmp_path), tmp_path / "out"
    first = subprocess.Popen([str(TABLE), str(t), str(out)], env=dict(env, STANDIN_MODE="sleep"),
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        pids = wait_for_pids(tmp_path / "pids", 1)
        log, args = (out / "a.log").read_bytes(), (out / "a.args").read_text()
        t2 = tmp_path / "t2.txt"
        t2.write_text("case mu_roll\na 0.3\n")
        second = run([TABLE, t2, out], env)
        assert second.returncode == 2, second.stdout + second.stderr
        assert (f"run_calibrations.sh: another run_calibrations.sh is running in {out} "
                f"(pid {first.pid}: run_calibrations.sh {t} {out})") in second.stderr, second.stderr
        assert (out / "a.log").read_bytes() == log and (out / "a.args").read_text() == args
        assert all(alive(p) for p in pids) and first.poll() is None
    finally:
        first.send_signal(signal.SIGTERM)
        first.communicate(timeout=30)
    assert first.returncode == 143
    # the lock goes with its holder: the same command may run at once
    p = run([TABLE, t, out], env)
    assert p.returncode == 0, p.stdout + p.stderr


def test_table_outdir_held_by_another_command(tmp_path, env):
    """The lock is that of every command with an OUTDIR (an flock on the
    folder): held by any other process, the table is refused naming it."""
    sys.path.insert(0, str(REPO / "scripts"))
    from rockshed.drivers.folders import Lock
    out = tmp_path / "out"
    out.mkdir()
    held = Lock(out, folder=True)
    assert held.try_acquire()
    try:
        p = run([TABLE, _table(tmp_path), out], env)
    finally:
        held.release()
    assert p.returncode == 2, p.stdout + p.stderr
    assert f"another command holds the lock of {out} (pid {os.getpid()}: " in p.stderr, p.stderr
    assert not list(out.iterdir())


@pytest.mark.parametrize("text, words", [
    # issue 28, case 5: a second common line silently replaced the first
    ("common cal_size=0.6\ncommon mu_roll=0.1\ncase mu_roll\na 0\n",
     ["t.txt:2: a second 'common' line (the first is line 1)"]),
    # case 6: a common line after a row did not apply to the rows above it
    ("case mu_roll\na 0\ncommon cal_size=0.6\nb 0.1\n",
     ["t.txt:3: the 'common' line must come before the header"]),
    # case 7: a case name that is a path wrote outside OUTDIR
    ("case mu_roll\n../victim 0\n", ["t.txt:2: case name '../victim' may hold only", "inside OUTDIR"]),
    (".hidden_is_not_a_case_either", None),
    # case 10: a case named as the table's own file
    ("case mu_roll\ncalibration_table.md 0\n", ["t.txt:2: case name 'calibration_table.md' is a file of the table"]),
    ("case mu_roll\na.log 0\n", ["case name 'a.log' ends like the log"]),
])
def test_table_layout_and_case_names_refused_before_anything_runs(tmp_path, env, text, words):
    if words is None:
        text, words = "case mu_roll\n.x 0\n", ["case name '.x' may hold only"]
    t = tmp_path / "t.txt"
    t.write_text(text)
    victim = tmp_path / "victim.log"
    victim.write_text("mine\n")
    out = tmp_path / "out"
    p = run([TABLE, t, out], env)
    assert p.returncode == 2, p.stdout + p.stderr
    for w in words:
        assert w in p.stderr, p.stderr
    assert "Traceback" not in p.stderr
    assert not out.exists() and victim.read_text() == "mine\n"
    assert sorted(x.name for x in tmp_path.iterdir()) == ["liggghts-standin", "pids", "t.txt", "victim.log"]


def test_a_compression_that_does_not_converge_names_cal_p0(tmp_path, env):
    """Issue 28 (unclear): the deck's 'isotropic compression did not
    converge' did not name cal_p0; a cal_p0 far from those calibrated is
    warned of before the test runs."""
    out = tmp_path / "cal"
    p = run([ONE, out, "cal_p0=1e8"], dict(env, STANDIN_MODE="noiso"))
    assert p.returncode == 1, p.stderr
    assert "run_calibration.sh: warning: cal_p0=1e+08 Pa is far from the confining stresses calibrated" in p.stderr
    failed = (out / "FAILED").read_text().splitlines()[0]
    assert failed.startswith("calibration failed: ROCKSHED-ERROR: isotropic compression did not converge (to "
                             "cal_p0 = 1e+08 Pa"), failed
    assert "choose a cal_p0 nearer those" in failed
    p = run([ONE, tmp_path / "ok", "cal_p0=2e4"], env)
    assert p.returncode == 0 and "warning" not in p.stderr, p.stderr
