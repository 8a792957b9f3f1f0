"""First stop, rebound, maximum and final penetration, impact duration and
run to rest, on signals whose answers are known in closed form."""

import json

import numpy as np
import pytest

import synthetic
from rockshed import signals
from rockshed.cli import main
from rockshed.summary import summarize

DT = 1e-4


def piecewise(t, t0, v0, pieces):
    """Exact velocity and displacement (up positive) of a block moving at v0
    at t0 under piecewise-constant accelerations [(duration, a), ...]; the
    last piece lasts to the end of t. Before t0: NaN."""
    t = np.asarray(t, dtype=float)
    v = np.full_like(t, np.nan)
    x = np.full_like(t, np.nan)
    start, vs, xs = t0, v0, 0.0
    for k, (dur, a) in enumerate(pieces):
        end = np.inf if k == len(pieces) - 1 else start + dur
        sel = (t >= start) & (t < end)
        tau = t[sel] - start
        v[sel] = vs + a * tau
        x[sel] = xs + vs * tau + 0.5 * a * tau ** 2
        xs, vs, start = xs + vs * dur + 0.5 * a * dur ** 2, vs + a * dur, end
    return v, x


# A bounce: contact at T0 at speed V, constant deceleration A; the block stops
# after V/A, is pushed up for TAU more, flies freely under -G, lands and is
# stopped again by A2, then rests.
T0, V, A, TAU, G, A2 = 0.00537, 14.0, 700.0, 0.004, 9.81, 400.0


@pytest.fixture
def bounce():
    u = A * TAU                                 # upward speed when the push ends
    t_air = 2 * u / G                           # back at the launch height, at -u
    t_fall = 0.03                               # falls further before the second landing
    w = u + G * t_fall                          # landing speed
    pieces = [(V / A + TAU, A), (t_air + t_fall, -G), (w / A2, A2), (1.0, 0.0)]
    t = np.arange(0, 1.0, DT)
    v, x = piecewise(t, T0, -V, pieces)
    pen = -x
    answers = {
        "t_stop": T0 + V / A,
        "pen_stop": V ** 2 / (2 * A),
        "rebound": A * TAU ** 2 / 2 + u ** 2 / (2 * G),
        "t_top": T0 + V / A + TAU + u / G,
        # launch height, the fall below it, and the second stopping distance
        "pen_max": V ** 2 / (2 * A) - A * TAU ** 2 / 2 + (u * t_fall + G * t_fall ** 2 / 2) + w ** 2 / (2 * A2),
    }
    return t, v, pen, answers


def test_first_stop_and_rebound_of_a_bounce(bounce):
    t, v, pen, ans = bounce
    i = int(np.flatnonzero(t >= T0)[0])
    ts = signals.first_stop(t, v, i)
    # velocity is linear through the stop: interpolation is exact there
    assert ts == pytest.approx(ans["t_stop"], abs=1e-9)
    assert signals.value_at(t[i:], pen[i:], ts) == pytest.approx(ans["pen_stop"], abs=A * DT ** 2)
    rise, ttop = signals.rebound(t[i:], pen[i:], ts)
    # the stop height interpolated (curvature A), the top sampled (curvature G)
    assert rise == pytest.approx(ans["rebound"], abs=(A + G) * DT ** 2 / 8)
    assert ttop == pytest.approx(ans["t_top"], abs=DT)
    assert np.nanmax(pen) == pytest.approx(ans["pen_max"], abs=A2 * DT ** 2)


def test_first_stop_with_a_speed_tolerance(bounce):
    t, v, pen, ans = bounce
    i = int(np.flatnonzero(t >= T0)[0])
    vs = 0.005
    ts = signals.first_stop(t, v, i, vs)
    assert ts == pytest.approx(T0 + (V - vs) / A, abs=1e-9)
    assert ts - ans["t_stop"] == pytest.approx(-vs / A)


def test_creeping_block_has_a_first_stop_only_with_the_tolerance():
    # Decelerated hard to 0.1 m/s, then gently (1 m/s^2) to a creep of 2 mm/s,
    # which it keeps for 0.3 s, then rests: the velocity reaches zero only at
    # the end of the creep, so a zero crossing would put the 'end of the
    # impact' 0.3 s late.
    c, vs, v1, a1 = 0.002, 0.005, 0.1, 1.0
    t = np.arange(0, 0.8, DT)
    v, x = piecewise(t, T0, -V, [((V - v1) / A, A), ((v1 - c) / a1, a1), (0.3, 0.0), (1e-3, c / 1e-3), (1.0, 0.0)])
    pen = -x
    i = int(np.flatnonzero(t >= T0)[0])
    ts = signals.first_stop(t, v, i, vs)
    assert ts == pytest.approx(T0 + (V - v1) / A + (v1 - vs) / a1, abs=1e-9)
    zero = signals.first_stop(t, v, i)
    assert zero is None or zero > ts + 0.3
    assert signals.rebound(t[i:], pen[i:], ts) == (0.0, None)
    assert np.nanmax(pen) == pytest.approx(pen[-1])
    creep = (vs ** 2 - c ** 2) / (2 * a1) + 0.3 * c + c * 1e-3 / 2
    assert pen[-1] - signals.value_at(t[i:], pen[i:], ts) == pytest.approx(creep, abs=1e-9)


def test_block_that_never_stops():
    t = np.arange(0, 0.1, DT)
    v = -5.0 + 10.0 * t          # still descending at the end
    assert signals.first_stop(t, v, 0, 0.005) is None


def test_summary_of_a_run_that_rested(tmp_path):
    imp = synthetic.make_run(tmp_path / "r", synthetic.Impact(h=1.0, T=0.03), sensors=False, slab_frames=False)
    s, _ = summarize(tmp_path / "r")
    # the closed-form impact stops the block exactly at t0 + T and holds it
    assert s["came_to_rest"] is True and s["end_reason"] == "rest"
    assert s["rest_time_s"] == pytest.approx(float(imp.times()[-1]))
    assert s["time_of_first_stop_s"] == pytest.approx(imp.t0 + imp.T, abs=DT)
    assert s["impact_duration_s"] == pytest.approx(imp.T, abs=DT)
    assert s["penetration_first_stop_m"] == pytest.approx(imp.max_penetration(), abs=1e-6)
    assert s["rebound_m"] == 0.0 and s["time_of_rebound_top_s"] is None
    assert 0 < s["penetration_first_stop_m"] <= s["max_penetration_m"]
    assert s["final_penetration_m"] <= s["max_penetration_m"]
    assert not any("rest" in w for w in s["warnings"])


def test_first_stop_uses_rest_v_of_the_run(tmp_path):
    # Near the end of this impact the block slows as v ~ -k (T - tau)^2; with
    # rest_v it stops where v = -rest_v, found here by bisection on the
    # closed form, independently of the sampled signal.
    rest_v = 0.005
    imp = synthetic.Impact(h=4.0, T=0.04, params={"rest_v": rest_v})
    synthetic.make_run(tmp_path / "r", imp, sensors=False, slab_frames=False)
    s, _ = summarize(tmp_path / "r")
    lo, hi = imp.t0, imp.t0 + imp.T
    for _ in range(80):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if float(imp.velocity(mid)) < -rest_v else (lo, mid)
    assert s["first_stop_speed_m_s"] == rest_v
    # linear interpolation of a quadratic approach: within one output interval
    assert s["time_of_first_stop_s"] == pytest.approx(lo, abs=DT)
    assert s["time_of_first_stop_s"] < imp.t0 + imp.T
    assert s["penetration_first_stop_m"] == pytest.approx(float(imp.penetration(lo)), abs=1e-5)


def test_t_max_without_rest_is_said_on_the_terminal_and_in_warnings(tmp_path, capsys):
    synthetic.make_run(tmp_path / "r", synthetic.Impact(params={"t_max": 0.5}), end_reason="t_max",
                       sensors=False, slab_frames=False)
    assert main(["summarize", str(tmp_path / "r")]) == 0
    err = capsys.readouterr().err
    s = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert s["came_to_rest"] is False and s["rest_time_s"] is None
    hits = [w for w in s["warnings"] if "t_max = 0.5 s before the block came to rest" in w]
    assert len(hits) == 1 and hits[0] in err


def test_unknown_end_is_said(tmp_path):
    synthetic.make_run(tmp_path / "r", end_reason=None, sensors=False, slab_frames=False)
    s, _ = summarize(tmp_path / "r")
    assert s["came_to_rest"] is None
    assert any("whether the block came to rest is unknown" in w for w in s["warnings"])


def test_end_read_from_metadata_when_drop_summary_is_missing(tmp_path):
    synthetic.make_run(tmp_path / "r", end_reason=None, sensors=False, slab_frames=False)
    meta = json.loads((tmp_path / "r" / "metadata.json").read_text())
    meta["end"] = {"reason": "rest", "time_s": 0.123}
    (tmp_path / "r" / "metadata.json").write_text(json.dumps(meta))
    s, _ = summarize(tmp_path / "r")
    assert s["came_to_rest"] is True and s["rest_time_s"] == 0.123


def test_fall_to_interpolates():
    t = np.linspace(0, 1, 11)
    y = 5.0 - 4.0 * t
    assert signals.first_fall_to(t, y, 2.0) == pytest.approx(0.75, abs=1e-12)
    assert signals.first_fall_to(t, y, -1.0) is None


def test_impact_of_a_block_that_creeps_ends_with_its_deceleration(tmp_path):
    # Contact at speed Vc, deceleration A down to 0.5 m/s, then 50 ms of
    # sinking under its weight alone (contact force m g), then a gentle
    # deceleration a1 to rest: the impact is the first deceleration, the
    # first stop comes at the end, and there is no rebound.
    imp = synthetic.Impact(h=1.0, T=0.03, params={"rest_v": 0.005})
    run = tmp_path / "creep"
    synthetic.make_run(run, imp, sensors=False, slab_frames=False)
    cols = imp.columns()
    t = cols["time"]
    Acc, vcreep, a1, m, g = 120.0, 0.5, 5.0, imp.m, imp.g
    Vc = imp.V
    pieces = [((Vc - vcreep) / Acc, Acc), (0.05, 0.0), (vcreep / a1, a1), (1.0, 0.0)]
    # contact on a sample, so that the first-contact height is exact
    k0 = int(np.ceil(imp.t0 / DT))
    t = imp.t0 + (np.arange(int((pieces[0][0] + 0.05 + vcreep / a1 + 0.03) / DT) + k0) - k0) * DT
    v, x = piecewise(t, imp.t0, -Vc, pieces)
    before = t < imp.t0
    vz = np.where(before, -imp.v0 - g * t, v)
    z = np.where(before, imp.z0 - imp.v0 * t - 0.5 * g * t ** 2, imp.z_c + np.nan_to_num(x))
    acc = np.select([t < imp.t0, t < imp.t0 + pieces[0][0], t < imp.t0 + pieces[0][0] + 0.05,
                     t < imp.t0 + pieces[0][0] + 0.05 + vcreep / a1], [-g, Acc, 0.0, a1], 0.0)
    fz = np.where(before, 0.0, m * (acc + g))
    n = len(t)
    new = {k: (np.resize(c, n) if k not in ("time",) else t) for k, c in cols.items()}
    new.update(time=t, block_vz=vz, block_z=z, block_fz=fz, block_az=acc, slab_fz=np.resize(cols["slab_fz"], n))
    synthetic.write_table(run / "raw" / "timeseries.txt", new, synthetic.UNITS)
    s, _ = summarize(run)
    t_decel = imp.t0 + (Vc - vcreep) / Acc
    assert s["end_of_deceleration_by"] == "force back to weight"
    assert s["time_of_end_of_deceleration_s"] == pytest.approx(t_decel, abs=DT)
    assert s["time_of_force_back_to_weight_s"] == s["time_of_end_of_deceleration_s"]
    assert s["impact_duration_s"] == pytest.approx((Vc - vcreep) / Acc, abs=DT)
    assert s["velocity_end_of_deceleration_m_s"] == pytest.approx(-vcreep, abs=Acc * DT)
    assert s["penetration_end_of_deceleration_m"] == pytest.approx((Vc ** 2 - vcreep ** 2) / (2 * Acc),
                                                                   abs=vcreep * DT)
    t_stop = t_decel + 0.05 + (vcreep - 0.005) / a1
    assert s["time_of_first_stop_s"] == pytest.approx(t_stop, abs=1e-9)
    assert s["rebound_m"] == 0.0
    total = (Vc ** 2 - vcreep ** 2) / (2 * Acc) + 0.05 * vcreep + vcreep ** 2 / (2 * a1)
    assert s["max_penetration_m"] == pytest.approx(total, abs=1e-9)
    assert 0 < s["penetration_first_stop_m"] <= s["max_penetration_m"]


def test_bounce_impact_ends_at_the_first_stop(tmp_path):
    # The half-sine impact stops the block while the soil still pushes it
    # harder than its weight: the first stop comes first.
    imp = synthetic.Impact(h=10.0, T=0.02, params={"rest_v": 0.005})
    synthetic.make_run(tmp_path / "r", imp, sensors=False, slab_frames=False)
    s, _ = summarize(tmp_path / "r")
    assert s["end_of_deceleration_by"] == "first stop"
    assert s["time_of_end_of_deceleration_s"] == s["time_of_first_stop_s"] < s["time_of_force_back_to_weight_s"]
    assert s["penetration_end_of_deceleration_m"] == s["penetration_first_stop_m"]


def test_headline_measures_defined_in_every_stored_case():
    """The penetration at the end of the deceleration and the impact
    duration are defined in every finished case of every stored sweep (read
    under today's names from summary.csv files of schema 1), whichever way
    the deceleration ended; the first stop is not: without a rebound it
    comes only in the slow sink, hundreds of milliseconds later."""
    from rockshed import paths
    from rockshed.sweep import records_from_csv
    files = sorted((paths.RESULTS_REF_DIR / "sweeps").glob("*/summary.csv"))
    files.append(paths.RESULTS_REF_DIR / "speed-accuracy" / "summary.csv")
    assert len(files) >= 7
    n, by = 0, set()
    late_first_stop = 0
    for f in files:
        for r in records_from_csv(f):
            if r.status != "done":
                continue
            s = r.summary
            n += 1
            assert s["schema"] == "rockshed-summary/2", f
            assert s["penetration_end_of_deceleration_m"] > 0, (f, r.name)
            # Kinematics, not a fixed bound (a 1000 kg block from 1 m decelerates
            # for 0.19 s): in the soil the block is slower than it arrived
            # (stored: 1.6 to 5.1 x penetration / impact speed), and the
            # deceleration ends long before the rest (stored: by 13 % of the
            # rest time at most), not in the slow sink as a first stop may.
            pen_over_v0 = s["penetration_end_of_deceleration_m"] / s["impact_velocity_m_s"]
            assert pen_over_v0 < s["impact_duration_s"], (f, r.name)
            if s["came_to_rest"]:
                assert s["time_of_end_of_deceleration_s"] < 0.5 * s["rest_time_s"], (f, r.name)
            assert s["time_of_end_of_deceleration_s"] == pytest.approx(
                s["time_of_first_contact_s"] + s["impact_duration_s"], abs=1e-12), (f, r.name)
            assert s["end_of_deceleration_by"] in ("first stop", "force back to weight")
            by.add(s["end_of_deceleration_by"])
            if s["end_of_deceleration_by"] == "force back to weight":
                assert s["time_of_force_back_to_weight_s"] == s["time_of_end_of_deceleration_s"]
                # no first stop at all within a short t_max counts too
                first = s["time_of_first_stop_s"]
                late_first_stop += first is None or first - s["time_of_first_contact_s"] > 0.1
    assert n >= 140 and by == {"first stop", "force back to weight"}
    assert late_first_stop >= 20
