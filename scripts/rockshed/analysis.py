"""Analysis of one run: the curves and scalars that the summary and the
figures share, computed once from the raw files."""

from dataclasses import dataclass, field

import numpy as np

from . import energy, signals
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
    t_rest: float                 # nan if the block never stops descending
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
        penetration = np.where(t >= tc, zc - ts["block_z"], nan)

    # Static slab force: mean over the stated window before first contact; if
    # the block touches at the very first sample, the first sample is all there is.
    t_end_static = tc if ic is not None else t[-1]
    w0 = max(float(t[0]), t_end_static - STATIC_WINDOW_S)
    static, n_static = signals.window_mean(t, ts["slab_fz"], w0, t_end_static)
    if n_static == 0:
        static, n_static, w0, t_end_static = float(ts["slab_fz"][0]), 1, float(t[0]), float(t[0])
        warnings.append("no sample before first contact: static slab force is the first sample")

    t_rest = nan
    if ic is not None:
        tr = signals.first_rise_to(t, vz, 0.0, ic)
        if tr is None:
            warnings.append("the block is still descending at the end of the record: impact duration undefined")
        else:
            t_rest = tr

    eb = energy.energy_budget(ts, meta.get("parameters", {}), energy_tolerance)
    warnings.extend(eb.warnings)

    s = {}
    s["time_of_first_contact_s"] = tc
    s["contact_height_m"] = zc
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
    if ic is not None:
        k = ic + int(np.argmax(penetration[ic:]))
        s["max_penetration_m"], s["time_of_max_penetration_s"] = float(penetration[k]), float(t[k])
        s["final_penetration_m"] = float(penetration[-1])
    else:
        s["max_penetration_m"] = s["time_of_max_penetration_s"] = s["final_penetration_m"] = nan
    s["impact_duration_s"] = t_rest - tc if np.isfinite(t_rest) else nan
    s["contact_impulse_N_s"] = (signals.integral(t, ts["block_fz"], tc, t_rest)
                                if np.isfinite(t_rest) else nan)
    for key in ("energy_input_J", "energy_dissipated_damping_J", "energy_dissipated_friction_J",
                "energy_residual_end_J", "energy_residual_min_J", "energy_negative_residual_rel",
                "energy_balance_error", "energy_balance_definition", "energy_residual_drawdown_rel",
                "frictionless"):
        s[key] = getattr(eb, key)
    s["energy_created_by_numerics"] = bool(np.isfinite(eb.energy_negative_residual_rel)
                                           and eb.energy_negative_residual_rel > eb.tolerance)
    s["energy_tolerance"] = eb.tolerance
    s["energy_balance_ok"] = eb.ok
    soil_mass = meta.get("soil_mass_kg")
    s["soil_weight_N"] = soil_mass * g if soil_mass is not None else nan
    s["end_time_s"] = float(t[-1])
    s["samples"] = len(t)
    s["output_interval_s"] = float(np.median(np.diff(t))) if len(t) > 1 else nan

    if run.sensors is not None:
        sens = run.sensors
        s["peak_sensor_force_N"] = {n: float(np.max(sens[n])) for n in sens.names if n != "time"}

    return RunAnalysis(
        run=run, t=t, contact_index=ic, t_contact=tc, z_contact=zc, penetration=penetration,
        vz=vz, acc_diff=acc_diff, acc_force=acc_force, acc_logged=ts["block_az"],
        block_fz=ts["block_fz"], slab_fz=ts["slab_fz"], static_slab_force=static,
        static_window=(w0, t_end_static), static_samples=n_static, t_rest=t_rest,
        energy=eb, scalars=s, warnings=warnings)


def slab_frame_at(run, time_s):
    """The stored slab dump nearest to time_s, or None if there are none."""
    if not run.slab_dumps:
        return None
    times = np.array([run.slab_time(step) for step, _ in run.slab_dumps])
    k = int(np.argmin(np.abs(times - time_s)))
    return read_slab_dump(run.slab_dumps[k][1], run.metadata["dt_s"], run.metadata.get("drop_start_step", 0))
