"""scripts/sweep.sh with a stand-in for run_case.sh (fake_run_case.py): the
machinery alone, in seconds. The real cases are in test_sweep_real.py."""

import json
import csv
import os
import sys
import signal
import subprocess
import time

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
SWEEP = os.path.join(REPO, "scripts", "sweep.sh")
FAKE = os.path.join(HERE, "fake_run_case.py")


def write(path, text):
    with open(path, "w") as out:
        out.write(text)
    return str(path)


def sweep(table, outdir, *options, wait=True):
    env = dict(os.environ, ROCKSHED_RUN_CASE=FAKE)
    cmd = ["bash", SWEEP, str(table), str(outdir)] + list(options)
    if not wait:
        return subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                universal_newlines=True, start_new_session=True)
    return subprocess.run(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                          universal_newlines=True, timeout=300)


def wait_for_case(case, proc, timeout=60):
    """Until the sweep PROC has started CASE (its run_case.log exists)."""
    deadline = time.time() + timeout
    while not (case / "run_case.log").exists():
        assert time.time() < deadline and proc.poll() is None, f"{case.name} not started"
        time.sleep(0.05)


def test_malformed_tables_are_refused_before_anything_runs(tmp_path):
    cases = {
        "unknown name": ("h bogus\n1 2\n", "case 'h=1_bogus=2': unknown parameter 'bogus'"),
        "not a number": ("h\n1\nten\n", "line 3: value 'ten' of column 'h' is not a number"),
        "short row": ("h mu_soil\n1\n", "line 2: 1 values for the 2 columns"),
        "empty": ("# only a comment\n", "no header line"),
        "duplicate case": ("case h\na 1\na 2\n", "case 'a' appears twice"),
    }
    for name, (text, message) in cases.items():
        table = write(tmp_path / "table.txt", text)
        out = tmp_path / ("out_" + name.replace(" ", "_"))
        r = sweep(table, out)
        assert r.returncode == 2, (name, r.stdout)
        assert message in r.stdout, (name, r.stdout)
        assert not out.exists(), name  # nothing ran, nothing was written


def test_parallel_jobs_failure_recorded_and_tables(tmp_path):
    table = write(tmp_path / "table.txt",
                  "# four cases, one fails on purpose\n"
                  "case  h   sleep  fail\n"
                  "a     1   1.0    0\n"
                  "b     4   1.0    0\n"
                  "c     7   0.2    1\n"
                  "d     10  1.0    0\n")
    out = tmp_path / "out"
    r = sweep(table, out, "-j", "2")
    assert r.returncode == 1, r.stdout
    assert "4 cases, 3 done, 1 failed" in r.stdout
    assert "failed: c: deliberate failure (fail=1)" in r.stdout
    for name in "abd":
        assert (out / name / "DONE").exists() and (out / name / "summary.json").exists()
    assert (out / "c" / "FAILED").exists() and not (out / "c" / "DONE").exists()

    # Two jobs at a time: some cases ran during the same interval.
    spans = [tuple(map(float, open(out / n / "interval.txt").read().split())) for n in "abd"]
    overlaps = sum(1 for i in range(3) for j in range(i + 1, 3)
                   if spans[i][0] < spans[j][1] and spans[j][0] < spans[i][1])
    assert overlaps >= 1, spans

    rows = open(out / "summary.csv").read().splitlines()
    assert len(rows) == 5  # header + 4 cases, the failed one included
    assert any(row.startswith("c,") and "failed" in row for row in rows), rows

    # Stored as a reference, with what made it.
    ref = tmp_path / "ref"
    post = os.path.join(REPO, "scripts", "rockshed-post")
    subprocess.run([post, "reference-sweep", str(out), "tiny", "--dest", str(ref)], check=True,
                   stdout=subprocess.PIPE)
    prov = json.load(open(ref / "provenance.json"))
    assert prov["sweep_command"].endswith("-j 2 --np 1") and len(prov["sweep_git_commit"]) >= 7
    assert sorted(prov["cases"]) == ["a", "b", "d"]  # c failed before writing metadata
    assert open(ref / "summary.csv").read() == open(out / "summary.csv").read()


def test_a_killed_sweep_resumes(tmp_path):
    table = write(tmp_path / "table.txt", "case h sleep\nfirst 1 0.1\nslow 4 30\nlast 7 0.1\n")
    out = tmp_path / "out"
    proc = sweep(table, out, wait=False)
    wait_for_case(out / "slow", proc)
    os.killpg(proc.pid, signal.SIGTERM)
    proc.wait(timeout=30)
    assert proc.returncode != 0
    # The running case was stopped with the sweep, not left behind.
    left = subprocess.run(["pgrep", "-f", str(out / "slow")], stdout=subprocess.PIPE)
    assert left.returncode == 1, left.stdout
    assert (out / "first" / "DONE").exists()
    assert not (out / "slow" / "DONE").exists()  # partial: nothing that looks complete
    assert not (out / "last").exists()

    faster = write(tmp_path / "table.txt", "case h sleep\nfirst 1 0.1\nslow 4 0.1\nlast 7 0.1\n")
    r = sweep(faster, out)
    assert r.returncode == 0, r.stdout
    assert "skip   first (done before)" in r.stdout
    assert "start  slow" in r.stdout and "start  last" in r.stdout
    assert all((out / n / "DONE").exists() for n in ("first", "slow", "last"))


def test_bad_options_are_refused(tmp_path):
    table = write(tmp_path / "table.txt", "h\n1\n")
    for options, message in ((["-j", "0"], "-j: '0' is not a whole number"),
                             (["--np", "two"], "--np: 'two' is not a whole number"),
                             (["--fast"], "unknown option '--fast'")):
        r = sweep(table, tmp_path / "out", *options)
        assert r.returncode == 2 and message in r.stdout, (options, r.stdout)


def test_one_sweep_at_a_time_in_an_outdir(tmp_path):
    """A second sweep on the same OUTDIR (a "resume" while the first still
    runs) is refused and does not touch the first one's running case."""
    table = write(tmp_path / "table.txt", "case h sleep\nslow 1 20\n")
    out = tmp_path / "out"
    first = sweep(table, out, wait=False)
    try:
        wait_for_case(out / "slow", first)
        second = sweep(table, out)
        assert second.returncode == 2, second.stdout
        assert "another sweep.sh is running in" in second.stdout and f"(pid {first.pid}: sweep.sh " in second.stdout, second.stdout
        assert (out / "slow" / "run_case.log").exists() and first.poll() is None
    finally:
        os.killpg(first.pid, signal.SIGTERM)
        first.wait(timeout=30)


def test_an_edited_row_is_run_again(tmp_path):
    table = write(tmp_path / "table.txt", "case h\na 1\nb 4\n")
    out = tmp_path / "out"
    assert sweep(table, out).returncode == 0
    write(table, "case h\na 10\nb 4\n")
    r = sweep(table, out)
    assert r.returncode == 0, r.stdout
    assert "rerun  a: it ran with other parameters than its row now (h 1 -> 10)" in r.stdout, r.stdout
    assert "skip   b (done before)" in r.stdout
    meta = json.load(open(out / "a" / "metadata.json"))
    assert meta["parameters"]["h"] == 10.0
    # and the ranks are part of the row: another --np reruns every case
    r = sweep(table, out, "--np", "2")
    assert r.stdout.count("rerun  ") == 2, r.stdout


def test_progress_and_quiet(tmp_path):
    table = write(tmp_path / "table.txt", "case h fail\na 1 0\nb 4 1\nc 7 0\n")
    r = sweep(table, tmp_path / "out")
    assert r.returncode == 1
    lines = [l for l in r.stdout.splitlines() if l.startswith("sweep: ") and " of 3 cases" in l]
    assert lines[-1] == "sweep: 3 of 3 cases finished (0 done before), 1 failed, none left", r.stdout
    assert any(l.endswith(" left") and "about" in l for l in lines[:-1]), lines
    r = sweep(table, tmp_path / "out")      # a resume: the done cases count as done before
    assert "(2 done before)" in r.stdout, r.stdout
    q = sweep(table, tmp_path / "quiet", "--quiet")
    assert q.returncode == 1 and " of 3 cases" not in q.stdout and "start  " in q.stdout
    assert "3 cases, 2 done, 1 failed" in q.stdout


def test_outdir_problems_are_refused_with_2(tmp_path):
    table = write(tmp_path / "table.txt", "h\n1\n")
    afile = write(tmp_path / "afile", "x")
    foreign = tmp_path / "home"
    foreign.mkdir()
    write(foreign / "thesis.tex", "keep me")
    (foreign / "h=1").mkdir()
    write(foreign / "h=1" / "notes.txt", "keep me too")
    for outdir, message in ((afile, "exists and is not a folder"),
                            (foreign, "is not empty and is not a sweep folder"),
                            (tmp_path / "with space", "holds a blank"),
                            (tmp_path / "afile" / "sub", "cannot create OUTDIR")):
        r = sweep(table, outdir)
        assert r.returncode == 2 and message in r.stdout, (outdir, r.stdout)
    assert (foreign / "h=1" / "notes.txt").read_text() == "keep me too"


def test_a_folder_that_is_not_a_case_folder_is_never_removed(tmp_path):
    table = write(tmp_path / "table.txt", "case h\nmine 1\n")
    out = tmp_path / "out"
    assert sweep(table, out).returncode == 0
    # someone's folder where a case of the sweep would go
    import shutil
    shutil.rmtree(out / "mine")
    (out / "mine").mkdir()
    write(out / "mine" / "data.csv", "precious")
    r = sweep(table, out)
    assert r.returncode == 1, r.stdout
    assert (out / "mine" / "data.csv").read_text() == "precious"


def test_help_has_no_side_effects(tmp_path):
    for script in ("sweep.sh", "sweep_case.sh"):
        for word in ("--help", "-h", "help"):
            r = subprocess.run(["bash", os.path.join(REPO, "scripts", script), word], cwd=str(tmp_path),
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, universal_newlines=True)
            assert r.returncode == 0 and r.stdout.startswith("usage:") and "Example" in r.stdout, (script, word)
    assert list(tmp_path.iterdir()) == []


def test_a_case_cut_short_after_its_row_file_is_resumed(tmp_path):
    # issue 28, case 19: a sweep on a full disk left a case folder holding only
    # an empty sweep_row.txt; once space was freed the resume refused it
    table = write(tmp_path / "table.txt", "case h\nfirst 1\n")
    out = tmp_path / "out"
    (out / "first").mkdir(parents=True)
    write(out / "table.txt", "case h\nfirst 1\n")
    write(out / "first" / "sweep_row.txt", "")
    r = sweep(table, out)
    assert r.returncode == 0, r.stdout
    assert (out / "first" / "DONE").exists()


def test_a_full_disk_failure_records_its_reason(tmp_path):
    """Issue 28, case 19: on a full disk run_case.sh could leave FAILED
    empty, and the sweep recorded empty failure reasons (sweep.log, the
    verdict, summary.csv). The reason is run_case.sh's own words from
    run_case.log when they reached it, else the exit status; never empty."""
    table = write(tmp_path / "table.txt", "case h fail\nspoken 1 2\nsilent 1 3\n")
    out = tmp_path / "out"
    r = sweep(table, out)
    assert r.returncode == 1, r.stdout
    spoken = (out / "spoken" / "FAILED").read_text().splitlines()[0]
    assert spoken == f"No space left on device ({out}/spoken/raw/timeseries.txt) while running the drop", spoken
    silent = (out / "silent" / "FAILED").read_text().splitlines()[0]
    assert silent == "run_case.sh exited with status 1 (see run_case.log)", silent
    log = (out / "sweep.log").read_text()
    for name, reason in (("spoken", spoken), ("silent", silent)):
        assert f"FAILED {name}: {reason}" in log and f"failed: {name}: {reason}" in r.stdout, r.stdout
    with open(out / "summary.csv") as fh:
        rows = {row["case"]: row for row in csv.DictReader(fh)}
    assert rows["spoken"]["reason"].startswith("No space left on device"), rows["spoken"]
    assert rows["silent"]["reason"].startswith("run_case.sh exited with status 1"), rows["silent"]


def test_an_empty_failed_on_a_disk_still_full_is_said(tmp_path, monkeypatch):
    """The same when not even run_case.log holds a word and the disk is
    still full: the reason says the disk is full."""
    sys.path.insert(0, os.path.join(REPO, "scripts"))
    from rockshed import readers
    from rockshed.drivers import sweep as driver
    case = tmp_path / "c"
    case.mkdir()
    (case / "FAILED").write_text("")
    monkeypatch.setattr(driver, "low_on_space", lambda path: True)
    monkeypatch.setattr(readers, "low_on_space", lambda path: True)
    assert driver.case_failure_reason(case, 1).startswith(f"No space left on device ({case}): the case could not "
                                                          "record why it failed; free space")
    assert driver.recorded_reason(case).startswith("No space left on device")
    assert readers.run_status(case) == ("failed", "FAILED file is empty (No space left on device: the disk is full)")


def test_a_table_edited_while_its_sweep_runs_changes_nothing_of_it(tmp_path):
    """The sweep runs the rows of its snapshot OUTDIR/table.txt, taken when it
    starts (issue 28: a row inserted at the top while the sweep ran shifted
    the cases by one; the last one was reported failed with no reason). A
    resume with the edited table says what changed and runs the changed and
    added rows as new cases."""
    first = "case h sleep\na 1 2\nb 4 0.1\nc 7 0.1\n"
    table = write(tmp_path / "mine.txt", first)
    out = tmp_path / "out"
    proc = sweep(table, out, wait=False)
    wait_for_case(out / "a", proc)
    edited = "case h sleep\nz 2 0.1\na 1 2\nb 5 0.1\nc 7 0.1\n"
    write(table, edited)
    stdout, _ = proc.communicate(timeout=120)
    assert proc.returncode == 0, stdout
    assert "3 cases, 3 done, 0 failed" in stdout, stdout
    assert "no reason recorded" not in stdout
    assert not (out / "z").exists()
    assert (out / "table.txt").read_text() == first
    for name, h in (("a", 1), ("b", 4), ("c", 7)):
        assert json.load(open(out / name / "metadata.json"))["parameters"]["h"] == h

    # the resume with the edited table: said, then its changes run
    r = sweep(table, out)
    assert r.returncode == 0, r.stdout
    assert f"{table} differs from {out / 'table.txt'}" in r.stdout, r.stdout
    assert "added:   z (h=2 sleep=0.1)" in r.stdout and "changed: b (h 4 -> 5)" in r.stdout, r.stdout
    assert "skip   a (done before)" in r.stdout and "skip   c (done before)" in r.stdout
    assert "start  z" in r.stdout and "rerun  b" in r.stdout
    assert (out / "table.txt").read_text() == edited
    assert "# table changed since the earlier run:" in (out / "sweep.log").read_text()
    # the same table again: nothing to say
    r = sweep(table, out)
    assert r.returncode == 0 and "differs from" not in r.stdout, r.stdout
