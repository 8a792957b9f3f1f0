"""The stability table of a sweep of extreme cases (rockshed/stability.py):
every case gets its outcome, whether it ran, was refused or was stopped."""

import synthetic
from conftest import run_cli
from rockshed.stability import stability_rows


def test_outcomes(tmp_path):
    (tmp_path / "table.txt").write_text("case h dt_fraction_drop\nran 10 -\nbig_dt - 0.6\nblew - -\n")
    synthetic.make_run(tmp_path / "ran", slab_frames=False, sensors=False)
    synthetic.make_run(tmp_path / "big_dt", done=False,
                       failed="drop failed: ROCKSHED-ERROR: time step 2.6e-4 s is 0.6 x the critical step "
                              "4.3e-4 s; the stable limit is 2.2e-4 s (0.5 x critical)")
    synthetic.make_run(tmp_path / "blew", done=False,
                       failed="drop failed: ROCKSHED-ERROR: unstable at t = 0.01 s: kinetic energy 1e9 J\n"
                              "--- last lines of screen.drop.txt:\nLoop time of 1 on 1 procs")
    (tmp_path / "beds").mkdir()  # the bed cache of the benchmark: not a case
    rows = {r["case"]: r for r in stability_rows(tmp_path)}
    assert set(rows) == {"ran", "big_dt", "blew"}
    assert rows["ran"]["outcome"] == "ran, budget closes" and rows["ran"]["arguments"] == "h=10"
    assert rows["ran"]["all_finite"] is True
    assert rows["big_dt"]["outcome"] == "refused" and "stable limit" in rows["big_dt"]["diagnosis"]
    assert rows["blew"]["outcome"] == "stopped" and "unstable at t" in rows["blew"]["diagnosis"]
    assert "last lines" not in rows["blew"]["diagnosis"]
    p = run_cli("stability", tmp_path, cwd=tmp_path.anchor)
    assert p.returncode == 0, p.stderr
    md = (tmp_path / "stability.md").read_text()
    assert "| big_dt | dt_fraction_drop=0.6 | refused |" in md
