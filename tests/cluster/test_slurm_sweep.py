"""Sweeps on a real Slurm cluster, and MPI across hosts (issue 13).

A one-node Slurm cluster (slurm_cluster.py: munged, slurmctld and slurmd from a
private slurm.conf, stopped by their pids when the module ends, passed or not)
runs a tiny sweep (the tiny bed of tests/scene, three cases, one failing on
purpose) through the documented route, scripts/cluster/submit.sh:

- the bed is built once, while the other array task waits on its lock;
- the failure is recorded; the final tables come from the dependent job,
  which starts after the last task has ended;
- submitting again resumes (done cases are not run again) and a sweep still
  queued is not submitted twice;
- scripts/sweep.sh on the same table gives the same summary.csv: the same
  rows, statuses and values (the same seeds, so the same numbers).

Then MPI: a case with np=2 in a Slurm allocation takes the allocation's slots
(and is refused in an allocation of one), and the Open MPI hostfile route
(ROCKSHED_MPIRUN="mpirun --hostfile FILE") takes the hostfile's.

Run: /usr/bin/python3 -m pytest tests/cluster -q   (as root; about a minute)
"""

import csv
import fcntl
import json
import os
import re
import signal
import subprocess
import time
from datetime import datetime
from pathlib import Path

import pytest

from slurm_cluster import SlurmCluster, missing_tools

REPO = Path(__file__).resolve().parents[2]
SUBMIT = REPO / "scripts" / "cluster" / "submit.sh"
SWEEP = REPO / "scripts" / "sweep.sh"
RUN_CASE = REPO / "scripts" / "run_case.sh"
LMP = Path(os.environ.get("LIGGGHTS_PFC", REPO / "build" / "liggghts-pfc"))

# The tiny bed and block of tests/scene and tests/sweep, short drops; the
# blow-up threshold of 'broken' is exceeded at once.
TINY = "L=0.8 block_radius=0.15 block_mass=36 t_max=0.01".split()
TABLE = """# tiny sweep for the Slurm test
case     L    block_radius  block_mass  t_max  h    blowup
h1       0.8  0.15          36          0.01   1    3
h2       0.8  0.15          36          0.01   2    3
broken   0.8  0.15          36          0.01   1    0.01
"""
CASES = ["h1", "h2", "broken"]
WAITING = "is being built by another case; waiting"


def base_env(bed_cache, cluster=None, **extra):
    """The environment of a user's shell: the driver under test, a private bed
    cache, the test's cluster if any, and no Slurm job around the test."""
    env = {k: v for k, v in os.environ.items()
           if not k.startswith(("SLURM_", "SBATCH_", "ROCKSHED_"))}
    env.update(LIGGGHTS_PFC=str(LMP), ROCKSHED_BED_CACHE=str(bed_cache))
    if cluster is not None:
        env["SLURM_CONF"] = str(cluster.conf)
    env.update(extra)
    return env


def run(argv, env, cwd, timeout=300):
    return subprocess.run([str(a) for a in argv], env=env, cwd=str(cwd), timeout=timeout,
                          stdout=subprocess.PIPE, stderr=subprocess.STDOUT, universal_newlines=True)


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    missing = missing_tools()
    if missing:
        pytest.fail("%s not installed: apt-get install slurm-wlm munge (scripts/setup.sh)"
                    % ", ".join(missing), pytrace=False)
    if os.geteuid() != 0:
        pytest.skip("the one-node Slurm cluster runs its daemons as root")
    if not LMP.exists():
        pytest.fail("LIGGGHTS driver %s not found: build it or set LIGGGHTS_PFC" % LMP, pytrace=False)
    # a TERM (e.g. from a test runner) unwinds through the fixture's teardown
    old = signal.signal(signal.SIGTERM, lambda *a: (_ for _ in ()).throw(KeyboardInterrupt()))
    try:
        # array tasks 0-3 at most: a table of 4 rows is too long (checked below)
        with SlurmCluster(tmp_path_factory.mktemp("slurm"), conf=["MaxArraySize=4"]) as c:
            yield c
    finally:
        signal.signal(signal.SIGTERM, old)
    assert c.stopped, "a Slurm daemon did not stop"


@pytest.fixture(scope="module")
def bed_cache(tmp_path_factory):
    return tmp_path_factory.mktemp("beds")


def jobs(cluster, jobid):
    """scontrol's fields of the job (or of every task of the array) JOBID."""
    r = cluster.run(["scontrol", "-o", "show", "job", str(jobid)])
    assert r.returncode == 0, r.stdout
    return [dict(re.findall(r"(\w[\w/:]*)=(\S*)", line)) for line in r.stdout.splitlines() if line]


def epoch(stamp):
    return datetime.strptime(stamp, "%Y-%m-%dT%H:%M:%S").timestamp()


def submitted(stdout):
    """(array job id or None, post job id) from submit.sh's report."""
    a = re.search(r"array job (\d+)", stdout)
    p = re.search(r"post-processing job (\d+)", stdout)
    assert p, stdout
    return (a.group(1) if a else None), p.group(1)


def wait(cluster, what):
    if not cluster.wait_idle(600):
        pytest.fail("the jobs of %s did not end in 600 s: %s" % (what, cluster.run(["squeue"]).stdout))


def bed_gate(bed_cache, env, cwd):
    """Take the lock of the tiny bed (the flock that run_case.sh takes on
    BED_CACHE/KEY.lock, KEY as run_case.sh --check says it): every case on
    that soil waits until the descriptor returned is closed."""
    r = run([RUN_CASE, "--check"] + TINY + ["h=1"], env, cwd)
    m = re.search(r"bed\s+not cached: built first into (\S+) \(", r.stdout)
    assert r.returncode == 0 and m, r.stdout
    fd = os.open(m.group(1) + ".lock", os.O_WRONLY | os.O_CREAT, 0o644)
    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    return fd


def waiting_logs(out):
    """How many cases of the sweep OUT said they wait on the bed's lock."""
    return sum(WAITING in f.read_text(errors="replace") for f in out.glob("*/run_case.log"))


def read_summary(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return {r["case"]: r for r in rows}, list(rows[0].keys())


def test_slurm_sweep_matches_the_local_sweep(cluster, bed_cache, tmp_path):
    table = tmp_path / "tiny.txt"
    table.write_text(TABLE)
    out, local = tmp_path / "slurm-sweep", tmp_path / "local-sweep"
    env = base_env(bed_cache, cluster)

    # A refused table submits nothing, and says why as the local sweep does.
    bad = tmp_path / "bad.txt"
    bad.write_text(TABLE.replace("blowup", "blowupp"))
    r = run([SUBMIT, bad, out, "--ntasks=1"], env, tmp_path)
    assert r.returncode == 2 and "case 'h1'" in r.stdout and "blowupp" in r.stdout, r.stdout
    assert not out.exists() and not cluster.run(["squeue", "-h"]).stdout.strip()
    # so is a table with more rows than the cluster has array task numbers
    long = tmp_path / "long.txt"
    long.write_text(TABLE + "h3 0.8 0.15 36 0.01 3 3\n")
    r = run([SUBMIT, long, out], env, tmp_path)
    assert r.returncode == 2 and "MaxArraySize - 1 = 3" in r.stdout, r.stdout
    assert not out.exists() and not cluster.run(["squeue", "-h"]).stdout.strip()

    # 1. Submit: an array of three tasks and a post job that waits for it.
    # The test holds the bed's lock until the tasks that the node runs at
    # once (two on two CPUs) all wait on it: then one builds the bed while
    # the other waits, however slowly Slurm starts the second task (the
    # tiny bed takes seconds to build; without the gate the second task had
    # to start within them).
    gate = bed_gate(bed_cache, env, tmp_path)
    try:
        r = run([SUBMIT, table, out, "--ntasks=1"], env, tmp_path)
        assert r.returncode == 0, r.stdout
        array, post = submitted(r.stdout)
        assert "3 cases; 0 done before" in r.stdout and "squeue -j %s,%s" % (array, post) in r.stdout
        (p,) = jobs(cluster, post)
        assert p["JobState"] == "PENDING" and p["Dependency"].startswith("afterany:%s_*" % array), p
        # not twice at once: two tasks of one case would remove each other's folder
        again = run([SUBMIT, table, out, "--ntasks=1"], env, tmp_path)
        assert again.returncode == 2 and "still queued or running" in again.stdout, again.stdout
        at_once = min(2, cluster.cpus)
        deadline = time.time() + 300
        while waiting_logs(out) < at_once:
            if time.time() > deadline:
                pytest.fail("%d array tasks did not wait on the bed's lock within 300 s: %s" % (
                    at_once, cluster.run(["squeue"]).stdout))
            time.sleep(0.2)
    finally:
        os.close(gate)                  # releases the lock: a task takes it and builds the bed
    wait(cluster, "the sweep")

    tasks = {int(t["ArrayTaskId"]): t for t in jobs(cluster, array)}
    assert sorted(tasks) == [1, 2, 3]
    assert [tasks[i]["JobState"] for i in (1, 2, 3)] == ["COMPLETED", "COMPLETED", "FAILED"], tasks
    (p,) = jobs(cluster, post)
    # the post job says a case failed with its exit status, after every task ended
    assert p["JobState"] == "FAILED" and p["ExitCode"] == "1:0", p
    assert epoch(p["StartTime"]) >= max(epoch(t["EndTime"]) for t in tasks.values()), (p, tasks)

    # the failure is recorded, in the case folder and in the post job's report
    assert (out / "broken" / "FAILED").read_text().startswith("drop failed: ROCKSHED-ERROR: unstable")
    report = (out / "slurm" / ("rockshed-post-%s.out" % post)).read_text()
    assert "sweep: 3 cases, 2 done, 1 not done" in report and "failed: broken: drop failed" in report
    # the tables are the post job's: written after it started
    assert (out / "summary.csv").stat().st_mtime >= epoch(p["StartTime"])
    assert (out / "table2.md").exists()

    # one bed for the one soil, built by one task while another waited on the lock
    beds = [d for d in bed_cache.iterdir() if d.is_dir() and d.name != "failed"]
    assert len(beds) == 1, beds
    # after the gate one task built it (whichever took the lock first, 'broken'
    # too), every other waited on the builder's lock or came later and reused it
    logs = {c: (out / c / "run_case.log").read_text() for c in CASES}
    assert sum(WAITING in log for log in logs.values()) >= min(2, cluster.cpus), logs
    builders = [c for c in CASES if "building the settled bed" in logs[c]]
    assert len(builders) == 1, logs
    assert all("reusing the settled bed" in logs[c] for c in CASES if c not in builders), logs
    for c in ("h1", "h2"):   # ('broken' fails before its metadata.json)
        assert json.loads((out / c / "metadata.json").read_text())["bed"]["reused"] is (c not in builders), c

    # 2. Submit again, while the local sweep runs the same table beside it on
    # the same bed: only the case without DONE runs again.
    done_before = {c: (out / c / "DONE").stat().st_mtime_ns for c in ("h1", "h2")}
    local_run = subprocess.Popen([str(SWEEP), str(table), str(local), "-j", "1"], env=env,
                                 cwd=str(tmp_path), stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                 universal_newlines=True)
    try:
        r = run([SUBMIT, table, out, "--ntasks=1"], env, tmp_path)
        assert r.returncode == 0, r.stdout
        array2, post2 = submitted(r.stdout)
        assert "3 cases; 2 done before (skipped)" in r.stdout and "1 tasks (rows 3)" in r.stdout, r.stdout
        local_out, _ = local_run.communicate(timeout=600)
    finally:
        if local_run.poll() is None:
            local_run.kill()
    wait(cluster, "the resubmitted sweep")
    assert [t["ArrayTaskId"] for t in jobs(cluster, array2)] == ["3"]
    assert {c: (out / c / "DONE").stat().st_mtime_ns for c in ("h1", "h2")} == done_before
    log = (out / "sweep.log").read_text()
    assert log.count("start  broken") == 2 and log.count("start  h1") == 1, log
    assert "sweep: 3 cases, 2 done, 1 not done" in (out / "slurm" / ("rockshed-post-%s.out" % post2)).read_text()

    assert local_run.returncode == 1 and "3 cases, 2 done, 1 failed" in local_out, local_out
    assert len([d for d in bed_cache.iterdir() if d.is_dir() and d.name != "failed"]) == 1

    # 3. The same summary.csv: rows, columns, statuses, values (not the wall
    # times; a failure's reason up to its log excerpt, which names the folder).
    slurm_rows, slurm_cols = read_summary(out / "summary.csv")
    local_rows, local_cols = read_summary(local / "summary.csv")
    assert slurm_cols == local_cols
    assert sorted(slurm_rows) == sorted(local_rows) == sorted(CASES)
    compared = 0
    for case in CASES:
        a, b = slurm_rows[case], local_rows[case]
        assert a["status"] == b["status"] == ("failed" if case == "broken" else "done")
        assert a["reason"].split(" --- ")[0] == b["reason"].split(" --- ")[0]
        for col in slurm_cols:
            if col not in ("wall_time_s", "reason"):
                assert a[col] == b[col], (case, col, a[col], b[col])
                compared += a[col] != ""
    assert compared > 100  # the numbers were there to compare


def test_np2_in_a_slurm_allocation_takes_its_ranks(cluster, bed_cache, tmp_path):
    if cluster.cpus < 2:
        pytest.skip("a node with one CPU has no allocation of two ranks")
    table = tmp_path / "one.txt"
    table.write_text("case %s h\nnp2 %s 1\n" % (" ".join(a.split("=")[0] for a in TINY),
                                                " ".join(a.split("=")[1] for a in TINY)))
    out = tmp_path / "sweep"
    # --display-allocation: Open MPI prints the slots it was given
    env = base_env(bed_cache, cluster, ROCKSHED_MPIRUN="mpirun --display-allocation")
    # np=2 in an allocation of one task: refused (the allocation, not the machine, sets the ranks)
    one = tmp_path / "one-slot"
    # held (--hold) until the array's dependency on it has been read: a job
    # that has ended no longer shows in the array's Dependency
    r1 = run(["sbatch", "--parsable", "--hold", "--ntasks=1", "-o", tmp_path / "one-slot.out",
              "--wrap", " ".join([str(RUN_CASE), str(one)] + TINY + ["h=1", "np=2"])],
             env, tmp_path)
    assert r1.returncode == 0, r1.stdout
    first = r1.stdout.strip()
    try:
        # the sweep after it: a --dependency of the user's holds the array
        r = run([SUBMIT, table, out, "--ntasks=2", "--dependency=afterany:%s" % first], env, tmp_path)
        assert r.returncode == 0, r.stdout
        array, _ = submitted(r.stdout)
        (a,) = jobs(cluster, array)
        assert a["Dependency"].startswith("afterany:%s" % first), a
        assert a["JobState"] == "PENDING", a
    finally:
        released = cluster.run(["scontrol", "release", first])
    assert released.returncode == 0, released.stdout
    wait(cluster, "the np=2 case")

    meta = json.loads((out / "np2" / "metadata.json").read_text())
    assert meta["np"] == 2 and (out / "np2" / "DONE").exists()
    screen = (out / "np2" / "raw" / "screen.drop.txt").read_text()
    assert "2 by 1 by 1 MPI processor grid" in screen
    assert re.search(r"ALLOCATED NODES.*\n\s*%s: .*slots=2 " % re.escape(cluster.node), screen), screen[:800]

    # np=2 in an allocation of one task is refused before anything runs,
    # naming the allocation (run_case.sh checks np against SLURM_NTASKS)
    said = (tmp_path / "one-slot.out").read_text()
    assert "np must be a whole number from 1 to 1 (the tasks of this Slurm allocation (SLURM_NTASKS))" in said, said
    assert not one.exists() or not any(one.iterdir()), list(one.iterdir())


def test_hostfile_route(bed_cache, tmp_path):
    """ROCKSHED_MPIRUN="mpirun --hostfile FILE" with this machine's slots: the
    ranks go where the hostfile says (no Slurm here)."""
    node = os.uname().nodename.split(".")[0]
    hosts = tmp_path / "hosts"
    hosts.write_text("%s slots=2\n" % node)
    env = base_env(bed_cache, ROCKSHED_MPIRUN="mpirun --hostfile %s --display-allocation" % hosts)
    out = tmp_path / "np2"
    r = run([RUN_CASE, out] + TINY + ["h=1", "np=2"], env, tmp_path)
    assert r.returncode == 0, r.stdout[-3000:]
    assert json.loads((out / "metadata.json").read_text())["np"] == 2
    screen = (out / "raw" / "screen.drop.txt").read_text()
    assert "2 by 1 by 1 MPI processor grid" in screen
    assert re.search(r"ALLOCATED NODES.*\n\s*%s: .*slots=2 " % re.escape(node), screen), screen[:800]

    if len(os.sched_getaffinity(0)) < 2:
        return  # run_case.sh then allows oversubscription, and one slot is enough
    hosts.write_text("%s slots=1\n" % node)
    out1 = tmp_path / "one-slot"
    r = run([RUN_CASE, out1] + TINY + ["h=1", "np=2"], env, tmp_path)
    assert r.returncode == 1 and (out1 / "FAILED").exists(), r.stdout[-3000:]
    assert "not enough slots" in (out1 / "raw" / "screen.drop.txt").read_text()
