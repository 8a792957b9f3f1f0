"""Analysis of one run: the curves and scalars that the summary and the
figures share, computed once from the raw files."""

from dataclasses import dataclass, field

import numpy as np

from . import energy, sensors, signals
from .readers import read_slab_dump

# Window before first contact over which the static slab force is averaged.
STATIC_WINDOW_S = 0.01


@dataclass
class RunAnalysis:
    run: object
    t: np.ndarray
    contact_index: object         # int or None
    t_contact: float
    z_contact: float
    penetration: np.ndarray       # nan before contact
    vz: np.ndarray
    acc_diff: np.ndarray          # d(block_vz)/dt
    acc_force: np.ndarray         # block_fz/m - g
    acc_logged: np.ndarray        # block_az column
    block_fz: np.ndarray
    slab_fz: np.ndarray
    static_slab_force: float
    static_window: tuple
    static_samples: int
    t_stop: float                 # first stop; nan if none
    t_impact_end: float           # end of the deceleration: first stop or contact force back to weight; nan if neither
    t_rebound_top: float          # highest point after the first stop; nan if no rebound
    came_to_rest: object          # True, False or None (unknown: no raw/drop_summary.txt)
    t_end_rest: float             # when the deck found the block at rest; nan if it did not
    sensor_load: object           # sensors.SensorLoad or None
    energy: energy.EnergyBudget
    scalars: dict
    warnings: list = field(default_factory=list)

    @property
    def has_contact(self):
        return self.contact_index is not None

    def since_contact(self, t):
        return np.asarray(t) - self.t_contact


def _peak_after(t, y, start):
    if start is None:
        return float("nan"), float("nan")
    v, tp, _ = signals.peak(t, y, start)
    return v, tp


def read_keyvalues(path):
    """{key: text} of a 'key value' file (raw/drop_summary.txt)."""
    out = {}
    for line in path.read_text(errors="replace").splitlines():
        parts = line.split(None, 1)
        if len(parts) == 2:
            out[parts[0]] = parts[1].strip()
    return out


def end_of_drop(run):
    """(reason, end time) of the drop as the deck decided it: from
    raw/drop_summary.txt, else metadata 'end'; (None, nan) if neither says."""
    path = run.path / "raw" / "drop_summary.txt"
    if path.is_file():
        kv = read_keyvalues(path)
        try:
            tend = float(kv.get("end_time_s", "nan"))
        except ValueError:
            tend = float("nan")
        if "reason" in kv:
            return kv["reason"], tend
    end = run.metadata.get("end") or {}
    if isinstance(end, dict) and end.get("reason"):
        tend = end.get("time_s")
        return str(end["reason"]), float(tend) if isinstance(tend, (int, float)) else float("nan")
    return None, float("nan")


REFERENCES = [[f"ref{k}_{c}" for c in "xyz"] for k in (1, 2, 3)]


def rotation_angle(ts):
    """The angle (degrees, 0-180) by which a body has turned since the first
    row, at every row: from its three reference spheres (their positions
    about the centre of mass, columns ref1_x ... ref3_z; inputs/drop.lmp)
    the rotation R with R B(0) = B(t), B the matrix of their offsets, and
    its angle (cos (tr R - 1) / 2, sin from R - R^T). None for a sphere (no such columns) or
    a body whose reference offsets do not span the space (a row of spheres)."""
    if not all(c in ts for row in REFERENCES for c in row):
        return None
    centre = np.stack([ts["block_x"], ts["block_y"], ts["block_z"]], axis=1)
    b = np.stack([np.stack([ts[c] for c in row], axis=1) - centre for row in REFERENCES], axis=2)
    b0 = b[0]
    if abs(np.linalg.det(b0)) < 1e-9 * max(float(np.abs(b0).max()), 1e-30) ** 3:
        return None
    r = b @ np.linalg.inv(b0)
    # cos from the trace, sin from the antisymmetric part: atan2 keeps the
    # small angles of free flight exact, where arccos alone loses half the digits
    cos = (np.trace(r, axis1=1, axis2=2) - 1.0) / 2.0
    sin = 0.5 * np.linalg.norm(np.stack([r[:, 2, 1] - r[:, 1, 2], r[:, 0, 2] - r[:, 2, 0],
                                         r[:, 1, 0] - r[:, 0, 1]], axis=1), axis=1)
    return np.degrees(np.arctan2(sin, cos))


def analyze(run, energy_tolerance=energy.DEFAULT_TOLERANCE):
    ts = run.timeseries
    meta = run.metadata
    m, g = run.mass, run.gravity
    t = ts["time"]
    warnings = list(run.warnings)

    vz = ts["block_vz"]
    acc_diff = signals.derivative(t, vz)
    acc_force = ts["block_fz"] / m - g
    fc = signals.first_contact(t, ts["block_fz"])
    nan = float("nan")
    if fc is None:
        warnings.append("block_fz never becomes positive: no contact, impact quantities undefined")
        ic, tc, zc = None, nan, nan
        penetration = np.full_like(t, nan)
    else:
        ic, tc = fc
        zc = signals.value_at(t, ts["block_z"], tc)
        # a body's penetration is that of its lowest point (block_zlow), which
        # may change sphere as it turns; a sphere's lowest point moves with
        # its centre, whose column it is taken from, as it always was
        zl = ts["block_zlow"] if "block_zlow" in ts else ts["block_z"]
        penetration = np.where(t >= tc, signals.value_at(t, zl, tc) - zl, nan)

    # Static slab force: mean over the stated window before first contact; if
    # the block touches at the very first sample, the first sample is all there is.
    t_end_static = tc if ic is not None else t[-1]
    w0 = max(float(t[0]), t_end_static - STATIC_WINDOW_S)
    static, n_static = signals.window_mean(t, ts["slab_fz"], w0, t_end_static)
    if n_static == 0:
        static, n_static, w0, t_end_static = float(ts["slab_fz"][0]), 1, float(t[0]), float(t[0])
        warnings.append("no sample before first contact: static slab force is the first sample")

    # The first stop: the block no longer descends faster than the deck's
    # rest speed rest_v. With a rebound this is the zero crossing of
    # block_vz to within rest_v; without one it comes only in the slow sink.
    params = meta.get("parameters", {})
    v_stop = float(params.get("rest_v", 0.0) or 0.0)
    # The end of the deceleration: the first instant at which the block's
    # speed stops falling, i.e. its acceleration no longer opposes its
    # velocity. While it descends that happens either when it stops (vz
    # reaches -rest_v: with a rebound, the turn) or when the soil's force on
    # it falls back to its weight after the peak (without one: a block dropped
    # from 1 m is slowed in some 40 ms to about 0.5 m/s and then sinks for a
    # second under little more than its weight), whichever comes first. One
    # event in every case, unlike the first stop, which without a rebound is
    # the rest a second later.
    t_stop = t_top = t_back = nan
    if ic is not None:
        ts_ = signals.first_stop(t, vz, ic, v_stop)
        if ts_ is None:
            warnings.append(f"the block still descends faster than rest_v = {v_stop:g} m/s at the end of the "
                            "record: first stop undefined")
        else:
            t_stop = ts_
            _, tt = signals.rebound(t[ic:], penetration[ic:], t_stop)
            t_top = nan if tt is None else tt
        kp = ic + int(np.argmax(ts["block_fz"][ic:]))
        td = signals.first_fall_to(t, ts["block_fz"], m * g, kp)
        t_back = nan if td is None else td
    t_end_decel = float(np.nanmin([t_stop, t_back])) if np.isfinite([t_stop, t_back]).any() else nan
    if ic is not None and not np.isfinite(t_end_decel):
        warnings.append("the block neither stops nor stops being decelerated before the end of the record: "
                        "end of deceleration and impact duration undefined")

    reason, t_end_deck = end_of_drop(run)
    came_to_rest = None if reason is None else reason == "rest"
    if reason is None:
        warnings.append("no raw/drop_summary.txt and no 'end' in metadata.json: whether the block came to rest is unknown")
    elif reason == "t_max":
        warnings.append(f"the drop reached t_max = {params.get('t_max', float('nan')):g} s before the block came to rest "
                        f"(speed at the end {abs(float(vz[-1])):.3g} m/s vertical, rest_v = {v_stop:g} m/s): "
                        "final_penetration_m is not at rest; run again with a larger t_max")
    elif reason != "rest":
        warnings.append(f"the drop ended by '{reason}', not at rest")

    sensor_load, why = sensors.slab_force_from_sensors(run)
    if sensor_load is None and run.sensors is not None:
        warnings.append(f"slab load from the sensors not computed: {why}")
    if sensor_load is not None and sensor_load.left_out:
        warnings.append(f"sensors {', '.join(sensor_load.left_out)} lie outside the slab "
                        f"(L = {params.get('L', float('nan')):g} m): left out of the slab load from the sensors")

    eb = energy.energy_budget(ts, meta.get("parameters", {}), energy_tolerance)
    warnings.extend(eb.warnings)

    s = {}
    s["time_of_first_contact_s"] = tc
    s["contact_height_m"] = zc
    s["contact_lowest_point_m"] = (signals.value_at(t, ts["block_zlow"], tc) if "block_zlow" in ts
                                   else zc - float(meta.get("block_radius_m") or nan))
    s["impact_velocity_m_s"] = -signals.value_at(t, vz, tc) if ic is not None else nan
    s["static_slab_force_N"] = static
    s["static_slab_window_start_s"] = w0
    s["static_slab_window_end_s"] = t_end_static
    s["static_slab_samples"] = n_static
    s["peak_slab_force_N"], s["time_of_peak_slab_force_s"] = _peak_after(t, ts["slab_fz"], 0)
    s["peak_block_force_N"], s["time_of_peak_block_force_s"] = _peak_after(t, ts["block_fz"], ic)
    s["peak_block_acceleration_m_s2"], s["time_of_peak_block_acceleration_s"] = _peak_after(t, acc_diff, ic)
    s["peak_block_acceleration_from_force_m_s2"], _ = _peak_after(t, acc_force, ic)
    s["peak_block_acceleration_logged_m_s2"], _ = _peak_after(t, ts["block_az"], ic)
    s["came_to_rest"] = came_to_rest
    s["rest_time_s"] = t_end_deck if came_to_rest else nan
    s["end_reason"] = reason
    s["first_stop_speed_m_s"] = v_stop
    # How fast the block still sinks when the drop is called at rest: the
    # least-squares slope of block_z over the last rest_time, the window in
    # which the deck found the block slow (a bearing creep of the soil, not
    # the impact: docs/scene.md "End of the drop").
    s["block_sink_rate_at_rest_m_s"] = nan
    rest_time = float(params.get("rest_time", 0.0) or 0.0)
    if came_to_rest and rest_time > 0:
        win = t >= t[-1] - rest_time - 1e-12
        if win.sum() >= 2:
            s["block_sink_rate_at_rest_m_s"] = -float(np.polyfit(t[win], ts["block_z"][win], 1)[0])
    s["soil_kinetic_energy_end_J"] = float(ts["ke_soil"][-1]) if "ke_soil" in ts else nan
    s["time_of_first_stop_s"] = t_stop
    if ic is not None:
        k = ic + int(np.argmax(penetration[ic:]))
        s["max_penetration_m"], s["time_of_max_penetration_s"] = float(penetration[k]), float(t[k])
        s["final_penetration_m"] = float(penetration[-1])
    else:
        s["max_penetration_m"] = s["time_of_max_penetration_s"] = s["final_penetration_m"] = nan
    if np.isfinite(t_stop):
        s["penetration_first_stop_m"] = signals.value_at(t[ic:], penetration[ic:], t_stop)
        s["rebound_m"], _ = signals.rebound(t[ic:], penetration[ic:], t_stop)
    else:
        s["penetration_first_stop_m"] = s["rebound_m"] = nan
    s["time_of_rebound_top_s"] = t_top
    s["time_of_force_back_to_weight_s"] = t_back
    # the headline measures of the impact (docs/postprocessing.md): at the
    # end of the deceleration and from first contact to it
    s["time_of_end_of_deceleration_s"] = t_end_decel
    if np.isfinite(t_end_decel):
        s["end_of_deceleration_by"] = "first stop" if t_end_decel == t_stop else "force back to weight"
        s["penetration_end_of_deceleration_m"] = signals.value_at(t[ic:], penetration[ic:], t_end_decel)
        s["velocity_end_of_deceleration_m_s"] = signals.value_at(t, vz, t_end_decel)
    else:
        s["end_of_deceleration_by"] = None
        s["penetration_end_of_deceleration_m"] = s["velocity_end_of_deceleration_m_s"] = nan
    # a body's rotation from its release (the angle of the rotation that
    # takes its reference spheres where they are; null for a sphere)
    angle = rotation_angle(ts)
    for key, when in (("rotation_end_of_deceleration_deg", t_end_decel), ("rotation_end_deg", float(t[-1]))):
        s[key] = (float(np.interp(when, t, angle)) if angle is not None and np.isfinite(when) else nan)
    s["rotation_max_deg"] = float(np.max(angle)) if angle is not None else nan
    s["impact_duration_s"] = t_end_decel - tc if np.isfinite(t_end_decel) else nan
    s["contact_impulse_N_s"] = (signals.integral(t, ts["block_fz"], tc, t_end_decel)
                                if np.isfinite(t_end_decel) else nan)
    for key in ("energy_input_J", "energy_dissipated_damping_J", "energy_dissipated_friction_J", "energy_rolling_J",
                "energy_residual_end_J", "energy_residual_min_J", "energy_negative_residual_rel",
                "energy_balance_error", "energy_balance_definition", "energy_residual_drawdown_rel",
                "frictionless"):
        s[key] = getattr(eb, key)
    if eb.e_plastic is not None:  # plastic contacts (plastic_ratio > 1): their dissipation
        s["energy_plastic_J"] = eb.energy_plastic_J
    s["energy_created_by_numerics"] = bool(np.isfinite(eb.energy_negative_residual_rel)
                                           and eb.energy_negative_residual_rel > eb.tolerance)
    s["energy_tolerance"] = eb.tolerance
    s["energy_balance_ok"] = eb.ok
    soil_mass = meta.get("soil_mass_kg")
    s["soil_weight_N"] = soil_mass * g if soil_mass is not None else nan
    s["end_time_s"] = float(t[-1])
    s["samples"] = len(t)
    # the rows of the impact: after the sink begins they come at its longer step
    sink = meta.get("sink") or {}
    t_rows = t[t <= sink["time_s"]] if sink.get("time_s") is not None else t
    s["output_interval_s"] = float(np.median(np.diff(t_rows))) if len(t_rows) > 1 else nan
    s["sink_time_s"] = float(sink["time_s"]) if sink.get("time_s") is not None else nan
    s["dt_sink_s"] = float(sink["dt_s"]) if sink.get("dt_s") is not None else nan

    if run.sensors is not None:
        sens = run.sensors
        s["peak_sensor_force_N"] = {n: float(np.max(sens[n])) for n in sens.names if n != "time"}
    if sensor_load is not None:
        st = sensor_load.time
        s["peak_slab_force_from_sensors_N"], s["time_of_peak_slab_force_from_sensors_s"], _ = \
            signals.peak(st, sensor_load.force)
        s["static_slab_force_from_sensors_N"], _ = signals.window_mean(st, sensor_load.force, w0, t_end_static)
        s["sensor_rings"] = [{"sensor": r.name, "radius_m": r.radius_m, "inner_m": r.inner_m,
                              "outer_m": r.outer_m if np.isfinite(r.outer_m) else None,
                              "area_m2": r.area_m2, "sensor_area_m2": r.gauge_area_m2}
                             for r in sensor_load.rings]
        s["sensor_ring_outer_edge"] = sensor_load.edge
    else:
        s["peak_slab_force_from_sensors_N"] = s["time_of_peak_slab_force_from_sensors_s"] = nan
        s["static_slab_force_from_sensors_N"] = nan

    return RunAnalysis(
        run=run, t=t, contact_index=ic, t_contact=tc, z_contact=zc, penetration=penetration,
        vz=vz, acc_diff=acc_diff, acc_force=acc_force, acc_logged=ts["block_az"],
        block_fz=ts["block_fz"], slab_fz=ts["slab_fz"], static_slab_force=static,
        static_window=(w0, t_end_static), static_samples=n_static, t_stop=t_stop, t_impact_end=t_end_decel,
        t_rebound_top=t_top, came_to_rest=came_to_rest, t_end_rest=s["rest_time_s"],
        sensor_load=sensor_load, energy=eb, scalars=s, warnings=warnings)


def slab_frame_at(run, time_s):
    """The stored slab dump nearest to time_s, or None if there are none."""
    if not run.slab_dumps:
        return None
    times = np.array([run.slab_time(step) for step, _ in run.slab_dumps])
    k = int(np.argmin(np.abs(times - time_s)))
    return read_slab_dump(run.slab_dumps[k][1], run.metadata["dt_s"], run.metadata.get("drop_start_step", 0),
                          run.metadata.get("sink"))
