"""The sink (docs/scene.md "The sink"): after the impact the drop goes on at
dt_fraction_sink x the critical step. On the tiny case (default soil): where
it begins (after the slab peak and the end of the impact, by its stated
criterion), that everything before it is the run without a sink bit for bit
(so every impact measure is), the time column and the times of the slab
maps after it, the rest counted in seconds; no sink when the impact's step is
already as long."""

import json

import numpy as np
import pytest

from conftest import TINY_BED, TINY_DROP, read_table, run_case


@pytest.fixture(scope="module")
def without(tmp_path_factory, cache):
    out = tmp_path_factory.mktemp("sink") / "without"
    run_case(out, TINY_BED + TINY_DROP + ["dt_fraction_sink=0"], cache)
    ts, _ = read_table(out / "raw" / "timeseries.txt")
    return json.loads((out / "metadata.json").read_text()), ts, json.loads((out / "summary.json").read_text())


def test_it_begins_after_the_impact_by_its_criterion(tiny):
    m, ts, p = tiny.meta, tiny.ts, tiny.meta["parameters"]
    sink = m["sink"]
    assert sink is not None and m["dt_sink_s"] == pytest.approx(p["dt_fraction_sink"] * m["dt_critical_s"], rel=1e-12)
    assert sink["dt_s"] == m["dt_sink_s"] > m["dt_s"]
    s = json.loads((tiny.path / "summary.json").read_text())
    assert sink["time_s"] > s["time_of_peak_slab_force_s"] and sink["time_s"] >= s["time_of_end_of_deceleration_s"]
    t = ts["time"]
    k = int(np.argmin(np.abs(t - sink["time_s"])))
    assert t[k] == pytest.approx(sink["time_s"], abs=1e-12)
    static = ts["slab_fz"][0] + m["block_mass_kg"] * m["gravity_m_s2"]
    peak = ts["slab_fz"][:k + 1].max()
    f = p["sink_load"]
    # its row satisfies the criterion; the check before it (check_dt) did not
    assert peak >= 2 * static and ts["slab_fz"][k] <= static + f * (peak - static)
    assert ts["block_fz"][k] <= (1 + f) * m["block_mass_kg"] * m["gravity_m_s2"]
    screen = (tiny.path / "raw" / "screen.drop.txt").read_text()
    assert screen.count("ROCKSHED-SINK: the impact is over at t = ") == 1


def test_before_it_the_run_is_the_run_without_it(tiny, without):
    meta0, ts0, s0 = without
    assert meta0["sink"] is None and meta0["dt_sink_s"] == 0
    t_sink = tiny.meta["sink"]["time_s"]
    n = int(np.searchsorted(tiny.ts["time"], t_sink, side="right"))
    for name in tiny.ts:
        np.testing.assert_array_equal(tiny.ts[name][:n], ts0[name][:n], err_msg=name)
    s = json.loads((tiny.path / "summary.json").read_text())
    for key in ("peak_slab_force_N", "peak_block_force_N", "peak_block_acceleration_m_s2",
                "penetration_end_of_deceleration_m", "velocity_end_of_deceleration_m_s", "impact_duration_s",
                "contact_impulse_N_s", "time_of_peak_slab_force_s"):
        assert s[key] == s0[key], key
    # and after it the sink takes fewer steps to rest
    assert s["came_to_rest"] and s0["came_to_rest"]
    assert tiny.meta["end"]["step"] < 0.7 * meta0["end"]["step"]


def test_times_after_it(tiny):
    m, t = tiny.meta, tiny.ts["time"]
    sink, n_out = m["sink"], m["output_every_steps"]
    d = np.diff(t)
    before, after = d[t[1:] <= sink["time_s"]], d[t[:-1] >= sink["time_s"]][:-1]  # the last row: the end
    np.testing.assert_allclose(before, n_out * m["dt_s"], rtol=1e-9)
    np.testing.assert_allclose(after, n_out * sink["dt_s"], rtol=1e-9)
    assert m["end"]["time_s"] == pytest.approx(t[-1], abs=1e-12)
    # the slab maps after the sink: their times from their steps at its step
    s = json.loads((tiny.path / "summary.json").read_text())
    assert s["sink_time_s"] == sink["time_s"] and s["output_interval_s"] == pytest.approx(n_out * m["dt_s"])
    from rockshed.readers import load_run
    run = load_run(tiny.path)
    late = [step for step, _ in run.slab_dumps if step > sink["step"]]
    assert late, "a slab map after the sink (the last state at least)"
    assert run.slab_time(late[-1]) == pytest.approx(t[-1], abs=1e-9)
    # and they keep their spacing in time, slab_dt, at the longer step (the
    # dump's interval in steps set anew where the sink begins); the last one
    # is the end state
    p = m["parameters"]
    times = [run.slab_time(step) for step in late[:-1]]
    assert len(times) >= 3 and times[-1] <= p["slab_tmax"] + p["slab_dt"]
    np.testing.assert_allclose(np.diff(times), p["slab_dt"], atol=sink["dt_s"])


def test_rest_time_counts_seconds_at_its_step(tiny):
    """rest_time = 20 ms is n_rest checks at the sink's step (fix_modify
    rest repeat): the block rests at the last n_rest checks and not at the
    one before; with the impact's count (3 x more checks) it would have
    rested for 3 x rest_time."""
    m, p, ts = tiny.meta, tiny.meta["parameters"], tiny.ts
    assert m["end"]["reason"] == "rest"
    n_out = m["output_every_steps"]
    n_chk = n_out * int(np.floor(p["check_dt"] / (n_out * m["dt_s"]) + 0.5))
    t_chk = n_chk * m["dt_sink_s"]
    n_rest = int(np.ceil(p["rest_time"] / t_chk))
    t, t_end = ts["time"], m["end"]["time_s"]
    speed = np.sqrt(ts["block_vx"] ** 2 + ts["block_vy"] ** 2 + ts["block_vz"] ** 2)
    # at rest: the block, and the soil's kinetic energy below rest_ke_soil x
    # the deck's energy put in (docs/scene.md "End of the drop"; the energy
    # columns are sampled at the checks)
    kv = dict(l.split(None, 1) for l in (tiny.path / "raw" / "drop_summary.txt").read_text().splitlines())
    mass = float(kv["block_mass_kg"])
    e_in = 0.5 * mass * float(kv["v0_m_s"]) ** 2 + mass * m["gravity_m_s2"] * float(kv["block_z0_m"])
    resting = []
    for j in range(n_rest + 1):
        k = int(np.argmin(np.abs(t - (t_end - j * t_chk))))
        assert t[k] == pytest.approx(t_end - j * t_chk, abs=1e-9), (j, t[k])
        resting.append(bool(speed[k] < p["rest_v"] and ts["block_fz"][k] > 0
                            and ts["ke_soil"][k] < p["rest_ke_soil"] * e_in))
    assert resting == [True] * n_rest + [False], resting


def test_no_sink_when_the_impact_step_is_as_long(tmp_path, cache):
    out = tmp_path / "long"
    run_case(out, TINY_BED + [a for a in TINY_DROP if not a.startswith("t_max=")]
             + ["t_max=0.05", "dt_fraction_drop=0.3", "dt_fraction_sink=0.3"], cache)
    meta = json.loads((out / "metadata.json").read_text())
    assert meta["sink"] is None and meta["dt_sink_s"] == 0
    assert "ROCKSHED-SINK" not in (out / "raw" / "screen.drop.txt").read_text()


def test_not_before_the_impact_when_the_block_flies_first(tmp_path, cache):
    """Released 5 cm above the soil, the block flies for about 25 ms (50
    checks) with the slab carrying the soil alone, below its static load
    with the block: only a slab peak of twice the static load tells the
    impact has happened."""
    out = tmp_path / "gap"
    run_case(out, TINY_BED + [a for a in TINY_DROP if not a.startswith("t_max=")] + ["t_max=0.1", "gap=0.05"], cache)
    meta = json.loads((out / "metadata.json").read_text())
    s = json.loads((out / "summary.json").read_text())
    assert s["time_of_first_contact_s"] > 0.02
    assert meta["sink"] is not None and meta["sink"]["time_s"] > s["time_of_peak_slab_force_s"]
    assert meta["sink"]["time_s"] >= s["time_of_end_of_deceleration_s"]
