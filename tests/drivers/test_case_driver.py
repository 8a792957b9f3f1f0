"""The case driver (scripts/run_case.sh -> rockshed/drivers/) on a stand-in
for LIGGGHTS (fake_liggghts.py): the bed lock, the check of a cached bed,
the stop of a process tree, FAILED and its stage, in seconds. What the Bash
driver could not be tested for; the real runs are in tests/scene."""

import errno
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
RUN_CASE = REPO / "scripts" / "run_case.sh"
FAKE = HERE / "fake_liggghts.py"
sys.path.insert(0, str(REPO / "scripts"))

from rockshed.drivers import bedcache, folders, process  # noqa: E402

ARGS = ["L=0.8", "thickness=0.1", "block_radius=0.1", "block_mass=10", "h=0.2", "t_max=0.05", "render=0"]


def env_for(tmp_path, **fake):
    env = dict(os.environ, LIGGGHTS_PFC=str(FAKE), ROCKSHED_BED_CACHE=str(tmp_path / "beds"),
               FAKE_PIDS=str(tmp_path / "pids"))
    env.pop("ROCKSHED_QUIET", None)
    env.update({f"FAKE_{k.upper()}": str(v) for k, v in fake.items()})
    return env


def start(tmp_path, out, **fake):
    return subprocess.Popen([str(RUN_CASE), str(out), *ARGS], env=env_for(tmp_path, **fake), text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)


def alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    with open(f"/proc/{pid}/stat") as fh:
        return fh.read().rsplit(")", 1)[1].split()[0] != "Z"


def wait_for(path, proc, timeout=30):
    deadline = time.time() + timeout
    while not (path.exists() and path.read_text().strip()):
        assert proc.poll() is None, proc.communicate()
        assert time.time() < deadline, f"{path} never written"
        time.sleep(0.05)
    return [int(p) for p in path.read_text().split()]


# ---------------------------------------------------------------- the lock

def test_a_lock_is_exclusive_between_processes_and_freed_when_its_holder_dies(tmp_path):
    path = tmp_path / "k.lock"
    holder = subprocess.Popen([sys.executable, "-c", f"""
import sys, time
sys.path.insert(0, {str(REPO / 'scripts')!r})
from rockshed.drivers.folders import Lock
lock = Lock({str(path)!r})
assert lock.try_acquire()
print("held", flush=True)
time.sleep(60)
"""], stdout=subprocess.PIPE, text=True)
    assert holder.stdout.readline().strip() == "held"
    mine = folders.Lock(path)
    assert not mine.try_acquire()
    holder.kill()
    holder.wait()
    assert mine.try_acquire(), "a dead holder must not keep the lock"
    mine.release()


def test_a_folder_lock_refuses_a_second_holder(tmp_path):
    a, b = folders.Lock(tmp_path, folder=True), folders.Lock(tmp_path, folder=True)
    assert a.try_acquire() and not b.try_acquire()
    a.release()
    assert b.try_acquire()


# ---------------------------------------------------------------- the check of a cached bed

def test_check_bed_names_each_kind_of_damage(tmp_path):
    bed = tmp_path / "KEY"
    bed.mkdir()
    assert "missing" in bedcache.check_bed(bed, "KEY")
    data = os.urandom(1000)
    (bed / "bed.restart").write_bytes(data)
    good = {"key": "KEY", "stats": {"particles": 4},
            "restart": {"bytes": 1000, "sha256": bedcache.file_sha256(bed / "bed.restart")}}
    (bed / "bed.json").write_text(json.dumps(good))
    assert bedcache.check_bed(bed, "KEY") is None
    assert "for key 'KEY', not OTHER" in bedcache.check_bed(bed, "OTHER")
    (bed / "bed.restart").write_bytes(data[:500])
    assert "500 bytes" in bedcache.check_bed(bed, "KEY") and "truncated" in bedcache.check_bed(bed, "KEY")
    (bed / "bed.restart").write_bytes(bytes([data[0] ^ 1]) + data[1:])
    assert "checksum" in bedcache.check_bed(bed, "KEY")
    (bed / "bed.json").write_text(json.dumps(dict(good, restart={})))
    assert "no checksum" in bedcache.check_bed(bed, "KEY")
    (bed / "bed.json").write_text("{")
    assert "not valid JSON" in bedcache.check_bed(bed, "KEY")


# ---------------------------------------------------------------- the stop of a process tree

def test_a_signal_to_the_driver_stops_descendants_that_left_the_group(tmp_path):
    """supervise() raises Interrupted after TERM and KILL reached the child,
    its process group, and a grandchild in a session of its own."""
    pids = tmp_path / "pids"
    script = f"""
import os, signal, sys, threading
sys.path.insert(0, {str(REPO / 'scripts')!r})
from rockshed.drivers import process
process.catch_signals()
threading.Timer(1.0, lambda: os.kill(os.getpid(), signal.SIGHUP)).start()
try:
    process.supervise([{str(FAKE)!r}, "-in", "drop.lmp"], env=dict(os.environ, FAKE_MODE="sleep",
                      FAKE_PIDS={str(pids)!r}))
except process.Interrupted as e:
    sys.exit(e.exit_status)
"""
    p = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=60)
    assert p.returncode == 129, p.stderr
    child, grandchild = [int(x) for x in pids.read_text().split()]
    time.sleep(0.2)
    assert not alive(child) and not alive(grandchild)


def test_a_tree_that_ignores_term_is_killed_after_the_grace_time(tmp_path):
    proc = subprocess.Popen(["bash", "-c", "trap '' TERM; sleep 60 & wait"], start_new_session=True)
    deadline = time.time() + 20        # a loaded machine may take a while to start the sleep
    while not process.descendants(proc.pid):
        assert time.time() < deadline, "the shell never started its sleep"
        time.sleep(0.05)
    time.sleep(0.2)                    # the trap is set before the sleep starts; let bash reach its wait
    kids = process.descendants(proc.pid)
    t0 = time.monotonic()
    process.stop_tree(proc, grace=1.0)
    assert 0.9 < time.monotonic() - t0 < 10
    assert not any(alive(p) for p in kids + [proc.pid])


# ---------------------------------------------------------------- FAILED, DONE and the stages

def test_a_failed_bed_build_is_set_aside_and_recorded(tmp_path):
    out = tmp_path / "case"
    p = start(tmp_path, out, mode="fail", stage="bed")
    _, err = p.communicate(timeout=60)
    assert p.returncode == 1, err
    failed = (out / "FAILED").read_text()
    assert failed.startswith("bed build failed: ERROR: stand-in failure"), failed
    assert "--- last lines of" in failed and "screen.bed.txt" in failed
    beds = tmp_path / "beds"
    assert [d.name for d in beds.iterdir() if d.is_dir()] == ["failed"]
    assert not (out / "DONE").exists()


def test_an_unsettled_bed_is_never_cached(tmp_path):
    # issue 28, case 21: a bed whose slab load over weight is NaN (an empty or
    # unweighed soil) was cached as settled and offered for reuse
    out = tmp_path / "case"
    p = start(tmp_path, out, slab="nan")
    _, err = p.communicate(timeout=60)
    assert p.returncode == 1, err
    failed = (out / "FAILED").read_text()
    assert failed.startswith("bed build failed: the slab load over the soil's weight is nan"), failed
    assert "did not settle" in failed and "not cached" in failed
    beds = tmp_path / "beds"
    assert [d.name for d in beds.iterdir() if d.is_dir()] == ["failed"]
    assert not list(beds.glob(".build.*"))
    # nor one off its weight by more than settle_f
    out2 = tmp_path / "case2"
    p = start(tmp_path, out2, slab="40")
    _, err = p.communicate(timeout=60)
    assert p.returncode == 1 and "off 1 by more than settle_f = 0.001" in (out2 / "FAILED").read_text(), err
    # and a cached bed.json recording a NaN load is not reused
    bed = tmp_path / "KEY"
    bed.mkdir()
    (bed / "bed.restart").write_bytes(b"x" * 10)
    (bed / "bed.json").write_text(json.dumps({"key": "KEY", "stats": {"particles": 4, "slab_load_over_weight": float("nan")},
                                              "restart": {"bytes": 10, "sha256": bedcache.file_sha256(bed / "bed.restart")}}))
    assert "not a number" in bedcache.check_bed(bed, "KEY")


def test_a_failed_drop_names_liggghts_words_and_no_done(tmp_path):
    out = tmp_path / "case"
    p = start(tmp_path, out, mode="fail", stage="drop")
    _, err = p.communicate(timeout=60)
    assert p.returncode == 1
    assert (out / "FAILED").read_text().startswith("drop failed: ERROR: stand-in failure")
    assert "run_case.sh: FAILED: drop failed" in err and not (out / "DONE").exists()
    # the bed was built and cached before the drop failed: the next case reuses it
    q = start(tmp_path, tmp_path / "again", mode="fail", stage="drop")
    stdout, _ = q.communicate(timeout=60)
    assert "reusing the settled bed" in stdout


@pytest.mark.parametrize("sig, status", [(signal.SIGTERM, 143), (signal.SIGINT, 130), (signal.SIGHUP, 129)])
def test_an_interrupt_during_the_bed_build_leaves_nothing_cached(tmp_path, sig, status):
    out = tmp_path / "case"
    p = start(tmp_path, out, mode="sleep", stage="bed")
    child, grandchild = wait_for(tmp_path / "pids", p)
    p.send_signal(sig)
    _, err = p.communicate(timeout=60)
    assert p.returncode == status, err
    name = signal.Signals(sig).name
    assert (out / "FAILED").read_text().startswith(
        f"interrupted ({name}) while building the settled bed; the bed being built was discarded")
    assert not alive(child) and not alive(grandchild)
    left = [d.name for d in (tmp_path / "beds").iterdir() if not d.name.endswith(".lock")]
    assert left == [], left
    # the bed's lock is free: another case may build it now
    lock = folders.Lock(next((tmp_path / "beds").glob("*.lock")))
    assert lock.try_acquire()


def test_an_interrupt_during_the_drop_frees_the_folder(tmp_path):
    out = tmp_path / "case"
    p = start(tmp_path, out, mode="sleep", stage="drop")
    wait_for(tmp_path / "pids", p)
    p.send_signal(signal.SIGTERM)
    p.communicate(timeout=60)
    assert p.returncode == 143
    assert (out / "FAILED").read_text().startswith("interrupted (SIGTERM) while running the drop")
    # the same command may run the case again at once (folder lock released, folder ours)
    (tmp_path / "pids").unlink()
    q = start(tmp_path, out, mode="fail", stage="drop")
    _, err = q.communicate(timeout=60)
    assert q.returncode == 1 and "another run_case.sh" not in err, err


def test_two_cases_on_a_new_soil_build_one_bed(tmp_path):
    """The second case waits for the first one's build and reuses it (the
    stand-in's drop then fails at the post-processing: no DONE, FAILED
    names the stage)."""
    procs = [start(tmp_path, tmp_path / f"c{k}", delay=2) for k in range(2)]
    outs = [p.communicate(timeout=60) for p in procs]
    stdout = [o for o, _ in outs]
    assert sum("building the settled bed" in s for s in stdout) == 1, stdout
    assert sum("being built by another case; waiting" in s for s in stdout) == 1, stdout
    assert sum("reusing the settled bed" in s for s in stdout) == 1, stdout
    beds = [d for d in (tmp_path / "beds").iterdir() if d.is_dir()]
    assert len(beds) == 1 and bedcache.check_bed(beds[0], beds[0].name) is None
    for k, p in enumerate(procs):
        assert p.returncode == 1
        failed = (tmp_path / f"c{k}" / "FAILED").read_text()
        assert failed.startswith("post-processing failed"), failed
        assert (tmp_path / f"c{k}" / "metadata.json").is_file() and not (tmp_path / f"c{k}" / "DONE").exists()


def test_an_interrupt_inside_the_post_processing_is_an_interrupt(tmp_path, monkeypatch):
    """The post-processing runs in the case's process, behind a handler that
    makes any error of it the case's failure: a signal arriving there must
    still end the case as interrupted (exit 130/143/129), not as failed."""
    from rockshed import cli
    from rockshed.drivers import case

    def signal_arrives(_argv):
        raise process.Interrupted("TERM")
    monkeypatch.setattr(cli, "main", signal_arrives)
    with pytest.raises(process.Interrupted):
        case.post_process(tmp_path)
    assert "Traceback" not in (tmp_path / "post.log").read_text()


def test_liggghts_does_not_outlive_a_killed_driver(tmp_path):
    """KILL cannot be caught: LIGGGHTS (the driver's child) gets TERM from
    the kernel when the driver dies, instead of running on as an orphan."""
    p = start(tmp_path, tmp_path / "case", mode="sleep", stage="drop")
    child, _ = wait_for(tmp_path / "pids", p)
    p.kill()
    p.communicate(timeout=30)
    deadline = time.time() + 10
    while alive(child) and time.time() < deadline:
        time.sleep(0.1)
    assert not alive(child), "LIGGGHTS left running after its driver was killed"


def builder_and_waiter(tmp_path, delay, stderr=subprocess.DEVNULL):
    """Case c1 building a new bed (the stand-in sleeps DELAY s in it) and
    case c2 waiting on its lock, c2's output in c2.out: (c1, c2, c2.out)."""
    first = start(tmp_path, tmp_path / "c1", delay=delay)
    deadline = time.time() + 30
    while not list((tmp_path / "beds").glob(".build.*")):
        assert time.time() < deadline and first.poll() is None
        time.sleep(0.05)
    said = tmp_path / "c2.out"
    with open(said, "w") as fh:
        second = subprocess.Popen([str(RUN_CASE), str(tmp_path / "c2"), *ARGS], env=env_for(tmp_path),
                                  stdout=fh, stderr=stderr if stderr is not None else subprocess.STDOUT)
    deadline = time.time() + 30
    while "being built by another case; waiting" not in said.read_text():
        assert time.time() < deadline and second.poll() is None
        time.sleep(0.05)
    return first, second, said


def test_an_interrupt_while_waiting_for_the_bed_is_said(tmp_path):
    first, second, said = builder_and_waiter(tmp_path, delay=5)
    second.send_signal(signal.SIGTERM)
    second.wait(timeout=30)
    assert second.returncode == 143
    assert (tmp_path / "c2" / "FAILED").read_text().startswith(
        "interrupted (SIGTERM) while waiting for another case to build the bed")
    first.communicate(timeout=60)
    assert "building the settled bed" not in (tmp_path / "c2" / "FAILED").read_text()


def test_rockshed_run_lists_its_commands_and_refuses_others():
    run = REPO / "scripts" / "rockshed-run"
    p = subprocess.run([str(run), "--help"], capture_output=True, text=True)
    assert p.returncode == 0 and p.stderr == ""
    from rockshed.drivers.main import COMMANDS
    assert all(f"  {c} " in p.stdout for c in COMMANDS), p.stdout
    p = subprocess.run([str(run), "bogus"], capture_output=True, text=True)
    assert p.returncode == 2 and "unknown command 'bogus'" in p.stderr


def test_a_users_raw_figures_and_summary_are_not_emptied(tmp_path):
    # issue 28, case 23: an OUTDIR holding only a user's raw/, figures/ and
    # summary.json was emptied without a word, and the case ran
    out = tmp_path / "case"
    for d in ("raw", "figures"):
        (out / d).mkdir(parents=True)
        (out / d / "mine.txt").write_text("mine\n")
    (out / "summary.json").write_text("{\"mine\": 1}\n")
    p = start(tmp_path, out)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 2, err
    assert "holds raw summary.json figures but no trace of a case of run_case.sh" in err, err
    assert "nothing was deleted" in err and "Traceback" not in err
    assert sorted(str(x.relative_to(out)) for x in out.rglob("*")) == [
        "figures", "figures/mine.txt", "raw", "raw/mine.txt", "summary.json"]
    assert not (tmp_path / "beds").exists()


def test_an_interrupted_cases_own_files_are_taken_again(tmp_path):
    # issue 28, case 20: after an interrupt in the post-processing or the
    # render, the same command runs the case again (processed/ is its own)
    out = tmp_path / "case"
    p = start(tmp_path, out, mode="fail", stage="drop")
    p.communicate(timeout=60)
    assert (out / "FAILED").is_file() and (out / "raw" / ".run_case").is_file()
    for d in ("processed", "figures"):
        (out / d).mkdir(exist_ok=True)
        (out / d / "x.txt").write_text("written by the case\n")
    (out / "post.log").write_text("")
    (out / "summary.json").write_text("{}")
    # (the stand-in writes no time series: the case runs up to its post-processing)
    ran = "post-processing failed"
    p = start(tmp_path, out)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 1 and ran in (out / "FAILED").read_text(), err
    assert not (out / "processed" / "x.txt").exists() and not (out / "figures" / "x.txt").exists()
    # and the folder of a case of an older version (no marker, its drop's screen)
    old = tmp_path / "old"
    (old / "raw").mkdir(parents=True)
    (old / "raw" / "screen.drop.txt").write_text("LIGGGHTS\n")
    (old / "figures").mkdir()
    p = start(tmp_path, old)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 1 and ran in (old / "FAILED").read_text(), err


def test_a_launcher_of_ones_own_is_never_oversubscribed(monkeypatch):
    # issue 28, case 1: with ROCKSHED_MPIRUN="mpirun --hostfile h" (one slot)
    # np=3 ran on 3 ranks: --oversubscribe was added beyond the local cores
    many = (os.cpu_count() or 1) + 1
    monkeypatch.setenv("ROCKSHED_MPIRUN", "mpirun --hostfile h")
    cmd = process.liggghts_command(many)
    assert cmd[:3] == ["mpirun", "--hostfile", "h"] and "--oversubscribe" not in cmd
    assert cmd[-3:-1] == ["-np", str(many)]
    monkeypatch.delenv("ROCKSHED_MPIRUN")
    assert "--oversubscribe" in process.liggghts_command(many)
    assert "--oversubscribe" not in process.liggghts_command(1) and process.liggghts_command(1)[0] != "mpirun"


def main_in_process(case, out):
    """The case driver run in this process on OUT (so that a test can
    patch it), with the signal handlers it installs put back after."""
    saved = {s: signal.getsignal(s) for s in process.SIGNALS}
    try:
        return case.main([str(out), *ARGS])
    finally:
        for s, h in saved.items():
            signal.signal(s, h)


def _full_disk(path):
    return OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))


@pytest.mark.parametrize("where", ["screen output", "bed.json", "truncated by LIGGGHTS"])
def test_a_full_disk_during_the_bed_build_is_said_and_leaves_no_build(tmp_path, monkeypatch, capsys, where):
    """Issue 28, case 18: a bed build on a full disk gave a traceback on the
    terminal and left .build.<key>.<pid> in the cache for good. The disk is
    made full where the driver writes (LIGGGHTS' screen output, bed.json)
    or, as LIGGGHTS does not check its writes, by a truncated bed_atoms.txt
    on a disk with no space left: "No space left on device" in FAILED and on
    the terminal, no traceback, nothing left of the build in the cache."""
    from rockshed.drivers import case
    for k, v in env_for(tmp_path).items():
        monkeypatch.setenv(k, v)
    monkeypatch.setenv("ROCKSHED_QUIET", "1")
    real_run, real_write = process.run_liggghts, Path.write_text

    def run_liggghts(ranks, screen, args, cwd):
        status = real_run(ranks, screen, args, cwd)
        if "bed" in Path(args[1]).stem:
            if where == "screen output":
                raise _full_disk(screen)
            if where == "truncated by LIGGGHTS":
                atoms = Path(cwd) / "bed_atoms.txt"
                real_write(atoms, atoms.read_text()[:60])
        return status

    def write_text(self, data, *a, **k):
        if where == "bed.json" and self.name == "bed.json":
            raise _full_disk(self)
        return real_write(self, data, *a, **k)
    monkeypatch.setattr(process, "run_liggghts", run_liggghts)
    monkeypatch.setattr(Path, "write_text", write_text)
    monkeypatch.setattr(bedcache, "low_on_space", lambda path: where == "truncated by LIGGGHTS", raising=False)
    out = tmp_path / "case"
    status = main_in_process(case, out)
    err = capsys.readouterr().err
    assert status == 1, err
    assert "Traceback" not in err, err
    failed = (out / "FAILED").read_text().splitlines()[0]
    assert failed.startswith(f"bed build failed: No space left on device in the bed cache {tmp_path / 'beds'}"), failed
    assert "the bed being built was removed, nothing was cached" in failed and "ROCKSHED_BED_CACHE" in failed
    assert f"run_case.sh: FAILED: {failed}" in err, err
    beds = tmp_path / "beds"
    assert not list(beds.glob(".build.*")), list(beds.iterdir())
    assert not [d for d in beds.iterdir() if d.is_dir() and d.name != "failed"]
    assert not (out / "DONE").exists()


# Issue 28, the unclear cases a user meets first: refused by --check (before
# any bed), naming the parameter, the allowed range and the remedy
@pytest.mark.parametrize("arg, words", [
    # dt_fraction=0.9 was refused by the drop deck after the bed was built
    ("dt_fraction=0.9", ["'dt_fraction=0.9'", "dt_fraction must be a number >= 1e-3 and <= 0.5"]),
    # check_dt=1 ran to DONE with the peak's snapshots at the end and no stability check
    ("check_dt=1", ["check_dt (1 s) must be in [1e-6, 0.0178] s", "thickness / (2 v0)", "peak's snapshots"]),
    ("check_dt=0.03", ["check_dt (0.03 s) must be in [1e-6, 0.0178] s"]),
    # a bed thinner than one sphere was built empty
    ("thickness=0.05", ["thickness (0.05 m) must be at least one layer of the smallest spheres, 2 r_min = 0.08 m",
                        "raise thickness or lower r_min"]),
])
def test_meaningless_values_are_refused_by_check(tmp_path, arg, words):
    p = subprocess.run([str(RUN_CASE), "--check", arg], env=env_for(tmp_path), capture_output=True, text=True,
                       timeout=60)
    assert p.returncode == 2, p.stdout + p.stderr
    for w in words:
        assert w in p.stderr, f"{w!r} not in {p.stderr}"
    assert "Traceback" not in p.stderr
    assert not (tmp_path / "beds").exists()


@pytest.mark.parametrize("arg, plan, warning", [
    # vtk_dt=1e-5 wrote about 10 GB without a word
    ("vtk_dt=1e-5", "VTK on (10003 snapshots, about 70.9 GB)",
     "warning: vtk_dt=1e-05 writes about 10003 VTK snapshots up to slab_tmax = 0.1 s, about 70.9 GB in raw/vtk with their XML copies"),
    ("vtk_dt=1e-3", "VTK on (103 snapshots, about 730 MB)", None),
    ("out_dt=1e-6", "a row every 0.001 ms (at most 1.65 GB)", None),
    ("debug_pairs=10", "VTK on (3 snapshots", "warning: debug_pairs=10 writes every sphere contact"),
    ("", "a row every 0.1 ms (at most 16.5 MB), slab maps every 5 ms up to 100 ms, VTK on (3 snapshots, about "
         "21.3 MB)", None),
])
def test_check_says_what_the_outputs_cost(tmp_path, arg, plan, warning):
    p = subprocess.run([str(RUN_CASE), "--check"] + ([arg] if arg else []), env=env_for(tmp_path),
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stdout + p.stderr
    assert plan in p.stdout, p.stdout
    if warning:
        assert f"run_case.sh: {warning}" in p.stderr, p.stderr
    else:
        assert "warning" not in p.stderr, p.stderr


@pytest.mark.parametrize("arg, words", [
    ("fill_factor=0.5", ["warning: fill_factor=0.5 pours less solid", "raise fill_factor (default 1.3)"]),
    ("fill_fraction=0.5", ["warning: fill_fraction=0.5: random insertion", "at most 0.35 (default 0.3)"]),
    ("blowup=1", ["warning: blowup=1: the drop is stopped as unstable", "keep the default 3"]),
])
def test_values_that_mislead_are_warned_of_by_check(tmp_path, arg, words):
    """Issue 28 (unclear): fill_factor, fill_fraction and blowup gave later
    messages that did not name them; --check names them and the remedy."""
    p = subprocess.run([str(RUN_CASE), "--check", arg], env=env_for(tmp_path), capture_output=True, text=True,
                       timeout=60)
    assert p.returncode == 0, p.stdout + p.stderr
    for w in words:
        assert w in p.stderr, p.stderr


def test_a_stop_by_blowup_names_it(tmp_path):
    out = tmp_path / "case"
    p = start(tmp_path, out, mode="fail", stage="drop",
              message="ROCKSHED-ERROR: unstable at t = 0.01 s: kinetic energy 2e4 J (energy put in 1e4 J); reduce dt")
    p.communicate(timeout=60)
    failed = (out / "FAILED").read_text().splitlines()[0]
    assert failed.endswith("reduce dt (the stop of blowup = 3 x the energy put in)"), failed
    out2 = tmp_path / "case2"
    p = subprocess.Popen([str(RUN_CASE), str(out2), *ARGS, "blowup=1"],
                         env=env_for(tmp_path, mode="fail", stage="drop",
                                     message="ROCKSHED-ERROR: unstable at t = 0.01 s: kinetic energy 2e4 J (energy "
                                             "put in 1e4 J); reduce dt"), text=True,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    p.communicate(timeout=60)
    failed = (out2 / "FAILED").read_text().splitlines()[0]
    assert "(the stop of blowup = 1 x the energy put in; raise blowup to its default 3 if it was lowered)" in failed


def test_a_drop_that_fails_on_a_full_disk_says_so(tmp_path, monkeypatch, capsys):
    """Issue 28 (unclear): a full disk during the drop: LIGGGHTS aborted,
    and 'No space left' appeared nowhere. The disk found full when the drop
    failed is said first, in FAILED and on the terminal."""
    from rockshed.drivers import case
    for k, v in env_for(tmp_path, mode="fail", stage="drop").items():
        monkeypatch.setenv(k, v)
    monkeypatch.setenv("ROCKSHED_QUIET", "1")
    monkeypatch.setattr(case, "low_on_space", lambda path: True, raising=False)
    out = tmp_path / "case"
    status = main_in_process(case, out)
    err = capsys.readouterr().err
    assert status == 1 and "Traceback" not in err, err
    failed = (out / "FAILED").read_text().splitlines()[0]
    assert failed.startswith(f"drop failed: No space left on device ({out}): ERROR: stand-in failure"), failed
    assert f"FAILED: {failed}" in err


def test_minus_zero_is_the_bed_of_zero(tmp_path):
    """Issue 28 (unclear): mu_roll=-0 built and cached a second bed,
    identical to that of mu_roll=0 (the decks read both as 0)."""
    keys = set()
    for arg in ("mu_roll=0", "mu_roll=-0", "mu_roll=-0.0"):
        p = subprocess.run([str(RUN_CASE), "--check", arg], env=env_for(tmp_path), capture_output=True, text=True,
                           timeout=60)
        assert p.returncode == 0, p.stderr
        keys.add(next(w for w in p.stdout.split() if "/beds/" in w))
    assert len(keys) == 1, keys


def test_a_waiting_case_builds_the_bed_when_its_builder_dies(tmp_path):
    """Issue 29 item 5: the builder killed (KILL, nothing of it can clean
    up) while a second case waits on the bed's lock: the second takes the
    lock, builds the bed itself and caches one sound bed; the dead
    builder's half-made build is not taken for a bed."""
    first, second, said = builder_and_waiter(tmp_path, delay=30, stderr=None)
    first.kill()
    first.communicate(timeout=30)
    second.wait(timeout=120)
    text = said.read_text()
    assert "building the settled bed" in text, text
    beds = [d for d in (tmp_path / "beds").iterdir() if d.is_dir() and not d.name.startswith(".")]
    assert len(beds) == 1 and bedcache.check_bed(beds[0], beds[0].name) is None, text
    assert not list((tmp_path / "beds").glob(".build.*")), "the dead builder's build is left in the cache"
    assert "the unfinished build of a case that died" in text, text
    # the stand-in's post-processing fails (as in the test above): the
    # second case got past its bed to the drop and its outputs
    assert (tmp_path / "c2" / "metadata.json").is_file(), text
