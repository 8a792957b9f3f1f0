"""scripts/cluster/submit.sh's plan, with stand-ins for sbatch and squeue (no
cluster): which rows a resubmission sends, by the local sweep's rule."""

import os
import subprocess
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
SUBMIT = REPO / "scripts" / "cluster" / "submit.sh"


def _fake_sbatch(tmp_path):
    """An sbatch that records its arguments and prints a job id."""
    log = tmp_path / "sbatch.args"
    fake = tmp_path / "sbatch"
    fake.write_text("#!/bin/sh\necho \"$*\" >> %s\necho 42\n" % log)
    fake.chmod(0o755)
    return fake, log


def _done(out, name, row, np_=1):
    d = out / name
    d.mkdir(parents=True)
    (d / "sweep_row.txt").write_text("\n".join(row + ["np=%d" % np_]) + "\n")
    (d / "DONE").write_text("x\n")


def test_resubmission_sends_the_cases_not_done_with_their_rows(tmp_path):
    table = tmp_path / "t.txt"
    table.write_text("case h\na 1\nb 4\nc 7\n")
    out = tmp_path / "out"
    _done(out, "a", ["h=1"])
    _done(out, "b", ["h=2"])          # its row says h = 4 now: run again
    fake, log = _fake_sbatch(tmp_path)
    env = dict(os.environ, SBATCH=str(fake), SQUEUE="no-such-squeue")
    r = subprocess.run([str(SUBMIT), str(table), str(out)], env=env, capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "3 cases; 1 done before (skipped)" in r.stdout and "2 tasks (rows 2-3)" in r.stdout, r.stdout
    assert "--array=2-3" in log.read_text().splitlines()[0]
    # with other ranks, the done case is not done any more
    log.unlink()
    r = subprocess.run([str(SUBMIT), str(table), str(out), "--ntasks=2"], env=env, capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "--array=1-3" in log.read_text().splitlines()[0], log.read_text()


def test_help_exits_0_and_submits_nothing(tmp_path):
    fake, log = _fake_sbatch(tmp_path)
    env = dict(os.environ, SBATCH=str(fake))
    for word in ("--help", "-h"):
        r = subprocess.run([str(SUBMIT), word], env=env, capture_output=True, text=True, timeout=60)
        assert r.returncode == 0 and "submit.sh" in r.stdout and not r.stderr, (word, r.stdout, r.stderr)
    assert not log.exists()


def test_no_slurm_controller_is_said(tmp_path):
    # issue 28, case 12: with no Slurm controller, squeue failed under set -e
    # and pipefail: exit 1 and no message
    table = tmp_path / "t.txt"
    table.write_text("case h\na 1\n")
    fake, log = _fake_sbatch(tmp_path)
    squeue = tmp_path / "squeue"
    squeue.write_text("#!/bin/sh\necho 'slurm_load_jobs error: Unable to contact slurm controller "
                      "(connect failure)' >&2\nexit 1\n")
    squeue.chmod(0o755)
    env = dict(os.environ, SBATCH=str(fake), SQUEUE=str(squeue))
    r = subprocess.run([str(SUBMIT), str(table), str(tmp_path / "out")], env=env, capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 2, r.stdout + r.stderr
    assert "Unable to contact slurm controller" in r.stderr and "no Slurm controller answers" in r.stderr, r.stderr
    assert "nothing was submitted" in r.stderr and not log.exists()


def test_the_array_reads_the_snapshot_and_a_resubmission_says_what_changed(tmp_path):
    """The tasks read their rows by number from OUTDIR/table.txt, the copy
    taken at submission, never from the user's table (issue 28: an edit while
    the sweep ran shifted the cases); a resubmission with an edited table
    says what changed, by case name."""
    table = tmp_path / "t.txt"
    table.write_text("case h\na 1\nb 4\n")
    out = tmp_path / "out"
    fake, log = _fake_sbatch(tmp_path)
    env = dict(os.environ, SBATCH=str(fake), SQUEUE="no-such-squeue")
    r = subprocess.run([str(SUBMIT), str(table), str(out)], env=env, capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    assert f"{out / 'table.txt'} {out}" in log.read_text().splitlines()[0], log.read_text()
    assert (out / "table.txt").read_text() == table.read_text()
    assert "differs from" not in r.stdout
    table.write_text("case h\nz 2\na 1\nb 5\n")
    log.unlink()
    r = subprocess.run([str(SUBMIT), str(table), str(out)], env=env, capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    assert f"{table} differs from {out / 'table.txt'}" in r.stdout, r.stdout
    assert "added:   z (h=2)" in r.stdout and "changed: b (h 4 -> 5)" in r.stdout, r.stdout
    assert (out / "table.txt").read_text() == table.read_text()
    assert not list(out.glob(".table.txt.*"))
