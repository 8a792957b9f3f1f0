"""The tiny drop on one rank against two (issue 29): the same bed, the same
parameters; the values of summary.json (peaks, penetrations, impact
duration, energies, rest) and every column of raw/timeseries.txt and
raw/sensors.txt within the tolerances stated below.

On two ranks the forces on a sphere are summed in another order: the runs
differ by round-off, and the collisions amplify it. Measured on the tiny drop,
np=1 against np=2 and against four more runs that differ from it by
round-off only (neigh_single=0 on one and on two ranks, h and block_mass
changed by 1e-12 relative):

- up to the end of the impact (time_of_end_of_deceleration_s, 15.5 ms, 180
  rows) the columns agree to 1.9e-12 of their scale (np=2; 3.2e-11 at most
  for the others) and the impact's values of summary.json to 1.9e-12
  relative (1.5e-11);
- afterwards the difference grows about tenfold every 7-10 ms (np=2: 1e-10
  of the scale at 33 ms, 1e-6 at 62 ms, 1e-2 at 0.1 s): the sink to rest is
  chaotic, and the runs part like two drops on two beds. There a column
  differs by up to 0.10 of its scale (slab_fz, block_fz; a sensor's by
  0.18), the penetrations and the energies by up to 2.7 % (the friction's
  share), the first stop by 1.6 %, and the rest comes up to 24 % later
  (np=2: at 1.54 s against 1.24 s, so the runs end at other rows: they are
  compared on their common time rows).

A real difference shows in the impact at once: a soil damping 1 % higher
(alpha_soil 0.303) moves block_fz by 1.1e-2 of its scale and the peak slab
load by 1.8e-3 relative before 15.5 ms; a block mass 1 % higher by 3e-2 and
2.5e-3 (the negative control below runs the first). After the impact such
changes drown in the chaos (1 % more soil damping moves the final
penetration by 0.46 %, less than round-off does): the comparison is tight
where the drop is deterministic, and loose but bounded where it is not. The
loose part catches what goes wrong on two ranks only later: compute
drop/probe made to clear only its slab sums between steps (the block's
values of a rank the block has left then stay in the sum over the ranks)
passes the impact and gives here block_z 0.93 of its scale apart (the block
seemingly 0.6 m above the surface at the end) and no rest.
"""

import json

import numpy as np
import pytest

from conftest import TINY_BED, TINY_DROP, Case, read_table, run_case

# Up to the end of the impact: 1e-7 of each column's scale and 1e-8 relative
# for summary.json's values of the impact; 3000 and 700 times the largest
# round-off measured, 1e5 times below a 1 % different soil damping.
IMPACT_TOL = 1e-7
IMPACT_REL = 1e-8
# After the impact: 0.3 of each column's scale, three times the 0.10
# measured; half or twice a force or an energy in the sink (a sum over the
# ranks gone wrong on the sink's longer step) still shows.
LATE_TOL = 0.3
# A sensor (0.09 m^2 of the slab, a few contacts) parts more: 0.18 of its
# scale measured, 0.5 allowed.
SENSOR_LATE_TOL = 0.5
# summary.json's values after the impact, relative: 8 %, three times the
# measured 2.7 % (penetrations, first stop, energies); the rest time 60 %,
# 2.5 times the measured 24 % (it ends a creep of 0.1-0.6 mm/s, which
# round-off moves most); both runs come to rest, for the same reason.
LATE_REL = 0.08
REST_REL = 0.6

# summary.json: the impact's values (deterministic to round-off) ...
IMPACT_KEYS = ("time_of_first_contact_s", "contact_height_m", "impact_velocity_m_s", "static_slab_force_N",
               "peak_slab_force_N", "time_of_peak_slab_force_s", "peak_block_force_N",
               "time_of_peak_block_force_s", "peak_block_acceleration_m_s2", "peak_block_acceleration_logged_m_s2",
               "peak_block_acceleration_from_force_m_s2", "time_of_force_back_to_weight_s",
               "time_of_end_of_deceleration_s", "penetration_end_of_deceleration_m",
               "velocity_end_of_deceleration_m_s", "impact_duration_s", "contact_impulse_N_s", "sink_time_s",
               "peak_sensor_force_N", "peak_slab_force_from_sensors_N", "time_of_peak_slab_force_from_sensors_s",
               "static_slab_force_from_sensors_N", "slab_map_time_s", "slab_map_total_force_N", "soil_weight_N")
# ... and those of the sink to rest (chaotic). Not compared: the block's sink
# rate and the soil's kinetic energy at the rest (a creep of a few 0.1 mm/s:
# 86 % and 49 % apart on round-off alone; the rest rule bounds the second).
LATE_KEYS = ("max_penetration_m", "final_penetration_m", "penetration_first_stop_m", "time_of_first_stop_s",
             "energy_input_J", "energy_dissipated_damping_J", "energy_dissipated_friction_J",
             "energy_residual_end_J")
# The block's vectors: a lateral component starts at 0 and grows only from
# the drop's loss of symmetry, so its own range is that loss; its scale is
# the largest range of the three components.
VECTORS = (("block_x", "block_y", "block_z"), ("block_vx", "block_vy", "block_vz"),
           ("block_fx", "block_fy", "block_fz"))


def _scales(ts_a, ts_b, ia, ib):
    """{column: its range over both runs' common rows (a vector's largest)}."""
    scale = {c: float(np.ptp(np.r_[ts_a[c][ia], ts_b[c][ib]])) for c in ts_a}
    for vec in VECTORS:
        s = max(scale[c] for c in vec)
        scale.update({c: s for c in vec})
    return scale


def differences(a, b, t_impact):
    """What differs between the cases A and B beyond the tolerances, in
    words (empty: none); T_IMPACT ends the impact (a's summary)."""
    out = []
    if sorted(a.ts) != sorted(b.ts):
        return [f"columns differ: {sorted(set(a.ts) ^ set(b.ts))}"]
    # the common time rows (the sink's longer step comes at a time the impact
    # decides; the rest may come at another row)
    _, ia, ib = np.intersect1d(a.ts["time"], b.ts["time"], assume_unique=True, return_indices=True)
    shorter = min(len(a.ts["time"]), len(b.ts["time"]))
    if len(ia) < 0.9 * shorter or not np.array_equal(ia, np.arange(len(ia))):
        out.append(f"only {len(ia)} of {shorter} rows at common times")
    impact = a.ts["time"][ia] <= t_impact
    if impact.sum() < 10:
        return out + [f"only {impact.sum()} common rows in the impact"]
    scale = _scales(a.ts, b.ts, ia, ib)
    for c in a.ts:
        d = np.abs(a.ts[c][ia] - b.ts[c][ib])
        late = SENSOR_LATE_TOL if c.startswith("sensor ") else LATE_TOL
        for rows, tol, where in ((impact, IMPACT_TOL, "in the impact"), (None, late, "")):
            idx = np.flatnonzero(rows) if where else np.arange(len(d))
            k = int(idx[np.argmax(d[idx])])
            worst = float(d[k])
            if worst > tol * scale[c]:
                out.append(f"{c} {where or 'overall'}: {worst:.3g} apart at t = {a.ts['time'][ia][k]:.4g} s, "
                           f"{worst / scale[c] if scale[c] else np.inf:.2g} of its scale {scale[c]:.3g} "
                           f"(tolerance {tol:g})")
    sa, sb = a.summary, b.summary
    for keys, rel in ((IMPACT_KEYS, IMPACT_REL), (LATE_KEYS, LATE_REL), (("rest_time_s",), REST_REL)):
        for k in keys:
            x, y = sa[k], sb[k]
            if x is None or y is None:
                if x is not y:
                    out.append(f"summary {k}: {x} against {y}")
                continue
            if isinstance(x, dict):
                x, y = np.array(list(x.values())), np.array([y[n] for n in x])
            if not np.allclose(x, y, rtol=rel, atol=0):
                out.append(f"summary {k}: {x} against {y} (relative tolerance {rel:g})")
    for k in ("came_to_rest", "end_reason", "end_of_deceleration_by"):
        if sa[k] != sb[k]:
            out.append(f"summary {k}: {sa[k]!r} against {sb[k]!r}")
    return out


def _case(path, proc=None):
    """The case at PATH, its summary.json, and the sensors' columns of
    raw/sensors.txt (rows at the times of the time series) beside the
    time series' columns."""
    c = Case(path, proc)
    c.summary = json.loads((c.path / "summary.json").read_text())
    sens, _ = read_table(c.path / "raw" / "sensors.txt")
    assert np.array_equal(sens["time"], c.ts["time"])
    c.ts.update({f"sensor {k}": v for k, v in sens.items() if k != "time"})
    return c


@pytest.fixture(scope="module")
def tiny_np2(tiny, cache, tmp_path_factory):
    out = tmp_path_factory.mktemp("ranks") / "np2"
    return _case(out, run_case(out, TINY_BED + TINY_DROP + ["np=2"], cache))


def test_two_ranks_drop_as_one(tiny, tiny_np2):
    one, two = _case(tiny.path), tiny_np2
    assert one.meta["np"] == 1 and two.meta["np"] == 2
    assert two.meta["bed"]["reused"] is True and two.meta["bed"]["key"] == one.meta["bed"]["key"]
    assert "2 by 1 by 1 MPI processor grid" in (two.path / "raw" / "screen.drop.txt").read_text()
    assert one.summary["end_reason"] == "rest", one.summary["end_reason"]
    diff = differences(one, two, one.summary["time_of_end_of_deceleration_s"])
    assert diff == [], "\n".join(diff)


def test_a_changed_soil_damping_is_caught(tiny, cache, tmp_path):
    """The negative control: the same comparison on a drop with a soil
    damping 1 % higher (alpha_soil 0.303 for 0.3, on one rank) flags the
    impact. Up to 20 ms only (the impact ends at 15.5 ms): a few seconds."""
    one = _case(tiny.path)
    out = tmp_path / "alpha"
    args = [a for a in TINY_DROP if not a.startswith("t_max=")] + ["t_max=0.02", "alpha_soil=0.303"]
    other = _case(out, run_case(out, TINY_BED + args, cache))
    diff = differences(one, other, one.summary["time_of_end_of_deceleration_s"])
    flagged = " ".join(diff)
    for what in ("block_fz in the impact", "slab_fz in the impact", "e_damp_soil in the impact",
                 "summary peak_slab_force_N", "summary peak_block_force_N"):
        assert what in flagged, diff
