"""The drop's outputs from computes (issue 11): the energy columns add up,
the last chunk stops at t_max, and progress lines reach the terminal while
run_case.sh runs, unless ROCKSHED_QUIET=1."""

import json
import math
import os
import subprocess

import numpy as np

from conftest import LMP, RUN_CASE, TINY_BED, read_table, run_case

BLOCK = ["block_radius=0.15", "block_mass=36", "rest_v=0.01", "alpha_block=0.5"]


def test_elastic_energy_is_the_sum_of_its_springs(tiny):
    ts = tiny.ts
    assert np.allclose(ts["e_elastic"], ts["e_elastic_normal"] + ts["e_elastic_wall"] + ts["e_elastic_tangential"],
                       rtol=1e-12, atol=1e-12)
    assert ts["e_elastic_tangential"].max() > 0
    assert "tangential springs of every contact" in tiny.meta["energy_note"]


def test_last_chunk_ends_at_t_max(tmp_path, cache):
    """t_max that is not a whole number of check chunks: the drop ends on the
    first step at or after t_max, not up to a chunk later."""
    out = tmp_path / "cut"
    run_case(out, TINY_BED + BLOCK + ["h=1", "t_max=0.01234", "vtk=0"], cache)
    meta = json.loads((out / "metadata.json").read_text())
    dt = meta["dt_s"]
    n_end = math.ceil(0.01234 / dt)
    assert meta["end"]["reason"] == "t_max"
    assert n_end % 10 != 0                         # not a whole chunk (check_dt = 10 steps here)
    assert meta["end"]["step"] == n_end, (meta["end"], n_end)
    ts, _ = read_table(out / "raw" / "timeseries.txt")
    assert ts["time"][-1] <= 0.01234 + dt


def _env(cache, **extra):
    return dict(os.environ, ROCKSHED_BED_CACHE=str(cache), LIGGGHTS_PFC=str(LMP), **extra)


def test_progress_lines_arrive_while_the_case_runs(tmp_path, cache, tiny):
    """Lines of fix progress (every progress_dt of wall time) are relayed to
    run_case.sh's stdout as LIGGGHTS writes them: the first one is read while
    the case is still running."""
    out = tmp_path / "live"
    # a drop of a few thousand steps, several progress_dt long even on a fast machine
    p = subprocess.Popen([str(RUN_CASE), str(out)] + TINY_BED + BLOCK + ["h=1", "t_max=0.3", "vtk=0",
                                                                         "progress_dt=0.05"],
                         env=_env(cache), stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True, cwd="/")
    # run_case.sh's own progress lines ("run_case.sh: ...") come first
    before = []
    first = p.stdout.readline()
    while first and not first.startswith("Progress "):
        before.append(first)
        first = p.stdout.readline()
    running = p.poll() is None
    rest = p.stdout.read()
    assert p.wait(timeout=600) == 0
    assert first.startswith("Progress drop: t = "), (before, first)
    assert running, "the first progress line came only after the case had ended"
    # t and the end are simulated times, right after the sink's change of
    # step too (step x dt was not: "t = 0.1048 s of 0.3292 s" once): the end
    # is t_max rounded up to a whole step (4 digits printed)
    t_now, t_end = (float(w) for w in first.split("t = ")[1].split(" s (")[0].split(" s of "))
    assert 0 < t_now < t_end and 0.3 <= t_end <= 0.3 + 1e-3, first
    assert "steps/s, about " in first and first.rstrip().endswith("left")
    lines = before + [first] + rest.splitlines()
    # stdout holds progress only: LIGGGHTS' progress lines and run_case.sh's
    assert all(l.startswith(("Progress ", "run_case.sh: ")) for l in lines if l.strip()), lines
    # the screen file keeps them too; every one, before and after the sink's
    # longer step, in simulated time that only grows, to the same end
    kept = [l for l in (out / "raw" / "screen.drop.txt").read_text().splitlines() if l.startswith("Progress drop:")]
    assert kept
    times = [tuple(float(w) for w in l.split("t = ")[1].split(" s (")[0].split(" s of ")) for l in kept]
    assert all(0.3 <= end <= 0.3 + 1e-3 and 0 < t <= end for t, end in times), kept
    assert [t for t, _ in times] == sorted(t for t, _ in times), kept


def test_quiet_switch(tmp_path, cache, tiny):
    out = tmp_path / "quiet"
    p = subprocess.run([str(RUN_CASE), str(out)] + TINY_BED + BLOCK + ["h=1", "t_max=0.05", "vtk=0",
                                                                       "progress_dt=0.005"],
                       env=_env(cache, ROCKSHED_QUIET="1"), capture_output=True, text=True, timeout=600, cwd="/")
    assert p.returncode == 0, p.stderr[-2000:]
    assert "Progress" not in p.stdout and "Progress" not in p.stderr
    assert "Progress drop:" in (out / "raw" / "screen.drop.txt").read_text()


def test_progress_bad_arguments(tmp_path):
    for args, words in [("", "needs the wall time between lines"), ("0", "seconds must be a number > 0"),
                        ("5 end -3", "end must be a whole step number >= 0"), ("5 end", "end needs the last step"),
                        ("5 label", "label needs a word"), ("5 every 3", "unknown keyword 'every'")]:
        deck = tmp_path / "bad.lmp"
        deck.write_text("units si\nregion b block 0 1 0 1 0 1\ncreate_box 1 b\n"
                        f"fix p all progress {args}\n")
        p = subprocess.run([str(LMP), "-in", str(deck), "-log", "none"], capture_output=True, text=True,
                           errors="replace", timeout=60, cwd=tmp_path)
        out = p.stdout + p.stderr
        assert "ERROR: Fix progress p: " in out and words in out, (args, out[-800:])
