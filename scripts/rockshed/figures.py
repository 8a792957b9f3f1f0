"""Figures of one run folder (the seed's Figs. 3, 5-9 and the energy budget).

Impact curves are drawn against the time since first contact, the origin the
seed and the experimental series (experiments.py) use.
"""

import sys
from pathlib import Path

import numpy as np

from . import experiments as exp_mod
from .analysis import slab_frame_at
from .errors import InputFileError
from .plotting import finish, new_figure, run_caption

EXP_STYLE = {"color": "k", "lw": 1.2, "ls": "--"}
# Time since contact drawn linearly in the penetration figure (the impact).
LINEAR_MS = 100.0


def _tau_ms(a, t):
    origin = a.t_contact if a.has_contact else 0.0
    return (np.asarray(t) - origin) * 1e3


def _time_label(a):
    return "time since first contact [ms]" if a.has_contact else "time since release [ms] (no contact)"


def _overlay(ax, series, quantity, scale=1.0):
    """Draw the experimental series and peaks of one quantity; return how many."""
    n = 0
    for s in series:
        if s.quantity != quantity:
            continue
        if s.kind == "series":
            ax.plot(s.time_s * 1e3, s.value * scale, label=s.label, **EXP_STYLE)
        else:
            ax.axhline(s.value[0] * scale, color="k", lw=0.8, ls=":", label=f"{s.label}, peak")
        n += 1
    return n


def _time_scale(ax, a):
    """A run to rest lasts a second or more after a contact of some 20 ms: drawn
    linearly, the impact would be squeezed into the origin. Such records get
    a time axis linear up to LINEAR_MS and logarithmic beyond."""
    if a.has_contact and _tau_ms(a, a.t[-1]) > 3 * LINEAR_MS:
        ax.set_xscale("symlog", linthresh=LINEAR_MS, linscale=2)
        ax.set_xlabel(_time_label(a) + f", linear to {LINEAR_MS:g} ms, logarithmic beyond")
    else:
        ax.set_xlabel(_time_label(a))


def _time_axes(ax, a, series, quantity, ylabel, scale=1.0):
    """What every curve against time gets: the experimental overlay of its
    quantity, the time axis, the y label, a grid and a legend (if any)."""
    _overlay(ax, series, quantity, scale)
    _time_scale(ax, a)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8)


def fig_penetration(a, out, series):
    fig, axes = new_figure()
    ax = axes[0, 0]
    sel = np.isfinite(a.penetration)
    if sel.any():
        ax.plot(_tau_ms(a, a.t[sel]), a.penetration[sel], label="simulation: z_contact - block_z")
    else:
        ax.text(0.5, 0.5, "no contact: penetration undefined", transform=ax.transAxes, ha="center")
    s = a.scalars
    if np.isfinite(s["penetration_first_stop_m"]):
        end = ", end of deceleration" if s["end_of_deceleration_by"] == "first stop" else ""
        ax.plot(_tau_ms(a, s["time_of_first_stop_s"]), s["penetration_first_stop_m"], "o", color="C3",
                label=f"first stop ({(s['time_of_first_stop_s'] - a.t_contact) * 1e3:.1f} ms{end}): "
                      f"{s['penetration_first_stop_m']:.3f} m")
    if s["end_of_deceleration_by"] == "force back to weight":
        ax.plot(_tau_ms(a, a.t_impact_end), s["penetration_end_of_deceleration_m"], "D", color="C4",
                label=f"end of deceleration, force back to weight ({s['impact_duration_s'] * 1e3:.1f} ms, "
                      f"still {-s['velocity_end_of_deceleration_m_s']:.2f} m/s down): "
                      f"{s['penetration_end_of_deceleration_m']:.3f} m")
    if np.isfinite(a.t_rebound_top):
        ax.plot(_tau_ms(a, a.t_rebound_top), s["penetration_first_stop_m"] - s["rebound_m"], "^", color="C2",
                label=f"top of the rebound: {s['rebound_m']:.3f} m above the first stop")
    if np.isfinite(s["max_penetration_m"]):
        ax.plot(_tau_ms(a, s["time_of_max_penetration_s"]), s["max_penetration_m"], "v", color="C1",
                label=f"maximum {s['max_penetration_m']:.3f} m")
    if sel.any():
        if a.came_to_rest:
            end_label = f"at rest ({float(_tau_ms(a, a.t_end_rest)):.0f} ms): {s['final_penetration_m']:.3f} m"
        else:
            why = "t_max" if s.get("end_reason") == "t_max" else "rest unknown"
            end_label = f"end of record, NOT at rest ({why}): {s['final_penetration_m']:.3f} m"
        ax.plot(_tau_ms(a, a.t[-1]), s["final_penetration_m"], "s", color="k", mfc="none", label=end_label)
    _time_axes(ax, a, series, "penetration", "penetration below first-contact height [m]")
    ax.invert_yaxis()
    return finish(fig, out / "penetration.png", "Block penetration (seed Fig. 6)", run_caption(a.run.metadata))


def fig_slab_load(a, out, series):
    fig, axes = new_figure()
    ax = axes[0, 0]
    ax.plot(_tau_ms(a, a.t), a.slab_fz / 1e3, label="simulation: total force on the slab (DEM sum)")
    s = a.scalars
    if a.sensor_load is not None:
        ax.plot(_tau_ms(a, a.sensor_load.time), a.sensor_load.force / 1e3, color="C1", lw=1,
                label="simulation: gauges P3-P7 integrated over rings (the experiment's way)")
        ax.plot(_tau_ms(a, s["time_of_peak_slab_force_from_sensors_s"]), s["peak_slab_force_from_sensors_N"] / 1e3,
                "^", color="C1", mfc="none", label=f"peak from the gauges {s['peak_slab_force_from_sensors_N'] / 1e3:.1f} kN")
    ax.axhline(a.static_slab_force / 1e3, color="C2", ls="--", lw=1,
               label=f"static slab force {a.static_slab_force / 1e3:.2f} kN (before contact)")
    ax.plot(_tau_ms(a, s["time_of_peak_slab_force_s"]), s["peak_slab_force_N"] / 1e3, "^", color="C3",
            label=f"peak {s['peak_slab_force_N'] / 1e3:.1f} kN")
    _time_axes(ax, a, series, "slab_force", "slab force [kN]", 1e-3)
    return finish(fig, out / "slab_load.png", "Slab load (seed Fig. 7)", run_caption(a.run.metadata))


def fig_velocity(a, out, series):
    fig, axes = new_figure()
    ax = axes[0, 0]
    ax.plot(_tau_ms(a, a.t), a.vz, label="simulation: block_vz")
    if np.isfinite(a.t_impact_end):
        ax.axvline(_tau_ms(a, a.t_impact_end), color="C3", ls=":", lw=1,
                   label=f"end of deceleration ({a.scalars['end_of_deceleration_by']}): "
                         f"duration {a.scalars['impact_duration_s'] * 1e3:.1f} ms")
    if np.isfinite(a.t_stop) and a.t_stop != a.t_impact_end:
        ax.axvline(_tau_ms(a, a.t_stop), color="C4", ls="--", lw=1, label="first stop")
    _time_axes(ax, a, series, "block_velocity", "block vertical velocity [m/s] (up positive)")
    return finish(fig, out / "block_velocity.png", "Block velocity (seed Fig. 8)", run_caption(a.run.metadata))


def fig_acceleration(a, out, series):
    fig, axes = new_figure(2, 1, size=(7.5, 6.4), sharex=True, height_ratios=[3, 1.4])
    ax, axd = axes[0, 0], axes[1, 0]
    tau = _tau_ms(a, a.t)
    ax.plot(tau, a.acc_diff, label="(a) d(block_vz)/dt, central differences (seed's method)")
    ax.plot(tau, a.acc_force, ls="--", label="(b) block_fz / m - g (contact force only)")
    ax.plot(tau, a.acc_logged, ls=":", lw=1, label="block_az logged (total force incl. damping / m)")
    _overlay(ax, series, "block_acceleration")
    ax.set_ylabel("block acceleration [m/s²] (up positive)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    axd.plot(tau, a.acc_diff - a.acc_force, color="C3", label="(a) - (b)")
    axd.axhline(0, color="k", lw=0.5)
    _time_scale(axd, a)
    axd.set_ylabel("difference [m/s²]")
    axd.grid(alpha=0.3)
    axd.legend(fontsize=7)
    s = a.scalars
    title = (f"Block acceleration (seed Fig. 9): peak (a) {s['peak_block_acceleration_m_s2']:.4g}, "
             f"(b) {s['peak_block_acceleration_from_force_m_s2']:.4g} m/s²")
    return finish(fig, out / "block_acceleration.png", title, run_caption(a.run.metadata))


def fig_slab_map(a, out, series):
    frame = slab_frame_at(a.run, a.scalars["time_of_peak_slab_force_s"])
    if frame is None:
        return None
    fig, axes = new_figure(size=(6.8, 6.2))
    ax = axes[0, 0]
    loaded = frame.fz != 0
    sc = ax.scatter(frame.x[loaded], frame.y[loaded], c=frame.fz[loaded], s=14, cmap="viridis",
                    label=f"particle-slab contacts ({int(loaded.sum())})")
    fig.colorbar(sc, ax=ax, label="force of the particle on the slab fz [N]")
    sensors = a.run.metadata.get("sensors", [])
    import matplotlib.patches as mpatches
    for k, sen in enumerate(sensors):
        half = sen["size"] / 2
        ax.add_patch(mpatches.Rectangle((sen["x"] - half, sen["y"] - half), sen["size"], sen["size"],
                                        fill=False, ec="C3", lw=1.2, label="sensor areas" if k == 0 else None))
        ax.annotate(sen["name"], (sen["x"], sen["y"] + half), color="C3", fontsize=8, ha="center", va="bottom")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend(fontsize=8, loc="upper right")
    # times since first contact, as on every time axis of the figures
    title = (f"Slab force map at {float(_tau_ms(a, frame.time_s)):.2f} ms after first contact (seed Fig. 3)\n"
             f"sum {np.sum(frame.fz) / 1e3:.1f} kN; peak slab force {a.scalars['peak_slab_force_N'] / 1e3:.1f} kN "
             f"at {float(_tau_ms(a, a.scalars['time_of_peak_slab_force_s'])):.2f} ms")
    return finish(fig, out / "slab_force_map.png", title, run_caption(a.run.metadata))


def fig_sensors(a, out, series):
    sens = a.run.sensors
    if sens is None:
        return None
    fig, axes = new_figure()
    ax = axes[0, 0]
    for name in sens.names:
        if name != "time":
            ax.plot(_tau_ms(a, sens["time"]), sens[name] / 1e3, label=f"simulation {name}")
    for name in sens.names:
        if name != "time":
            _overlay(ax, series, f"sensor_force_{name}", 1e-3)
    _time_scale(ax, a)
    ax.set_ylabel("sensor force [kN]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return finish(fig, out / "sensor_forces.png", "Forces on the slab sensors (seed Fig. 5)", run_caption(a.run.metadata))


def fig_energy(a, out, series):
    e = a.energy
    fig, axes = new_figure(2, 1, size=(7.5, 6.8), sharex=True)
    ax, axb = axes[0, 0], axes[1, 0]
    tau = _tau_ms(a, e.t)
    names = {"ke_block": "ke_block - ke_block(0)", "ke_soil": "ke_soil - ke_soil(0)", "pe_block": "pe_block - pe_block(0)",
             "pe_soil": "pe_soil - pe_soil(0)", "e_elastic": "e_elastic - e_elastic(0)"}
    for k, label in names.items():
        ax.plot(tau, e.components[k] / 1e3, label=label)
    ax.set_ylabel("energy change [kJ]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    lost = e.e_mech[0] - e.e_mech
    axb.plot(tau, lost / 1e3, label="mechanical energy lost E_mech(0) - E_mech(t)")
    axb.plot(tau, e.e_damp / 1e3, label="dissipated by damping e_damp")
    if e.energy_rolling_J != 0.0:
        axb.plot(tau, e.e_rolling / 1e3, label="work of the rolling torques e_rolling")
    if e.e_friction is not None:
        axb.plot(tau, e.e_friction / 1e3, label="slip dissipation measured e_friction")
    if e.e_plastic is not None:
        axb.plot(tau, e.e_plastic / 1e3, label="dissipated by the plastic contacts e_plastic")
    if e.frictionless:
        r_label = "residual R (numerical error: frictionless run)"
    elif e.e_friction is not None:
        r_label = "residual R (after every measured term)"
    else:
        r_label = "residual R = friction dissipation"
    axb.plot(tau, e.residual / 1e3, label=r_label)
    axb.axhline(-e.tolerance * e.energy_input_J / 1e3, color="C3", ls=":", lw=1,
                label=f"-{e.tolerance:.0%} of energy input (R below is flagged)")
    axb.set_ylabel("energy [kJ]")
    axb.set_xlabel(_time_label(a))
    axb.grid(alpha=0.3)
    axb.legend(fontsize=7)
    title = (f"Energy budget: input {e.energy_input_J / 1e3:.2f} kJ, damping {e.energy_dissipated_damping_J / 1e3:.2f} kJ, "
             f"friction {e.energy_dissipated_friction_J / 1e3:.2f} kJ, "
             + (f"rolling {e.energy_rolling_J / 1e3:.2f} kJ, " if e.energy_rolling_J != 0.0 else "")
             + (f"plastic {e.energy_plastic_J / 1e3:.2f} kJ, " if e.e_plastic is not None else "")
             + f"balance error {e.energy_balance_error:.2g}")
    return finish(fig, out / "energy_budget.png", title, run_caption(a.run.metadata))


RUN_FIGURES = (fig_penetration, fig_slab_load, fig_velocity, fig_acceleration, fig_slab_map, fig_sensors, fig_energy)


def run_experiments(meta, experiments_dir):
    """Experimental series for the case of this run (empty when none)."""
    if experiments_dir is None or not Path(experiments_dir).is_dir():
        return []
    allseries = exp_mod.load_directory(experiments_dir)
    return exp_mod.matching(allseries, meta.get("drop_height_m", meta["parameters"].get("h")),
                            meta.get("block_mass_kg"), meta.get("bed_thickness_m"))


def make_figures(analysis, experiments_dir=None, me_kpa=()):
    """Write RUNDIR/figures/*.png; return the paths written."""
    out = Path(analysis.run.path) / "figures"
    out.mkdir(exist_ok=True)
    try:
        series = run_experiments(analysis.run.metadata, experiments_dir)
    except InputFileError as e:
        # A bad experiments file must not cost a finished run its figures;
        # check-experiments (and the test suite) reports it as an error.
        print(f"rockshed-post: warning: experimental series not overlaid: {e}", file=sys.stderr)
        series = []
    paths = [f(analysis, out, series) for f in RUN_FIGURES]
    if me_kpa:
        from .sweep_plots import plot_peak_force_vs_height
        s = analysis.scalars
        meta = analysis.run.metadata
        point = {"drop_height_m": meta.get("drop_height_m", meta["parameters"].get("h")),
                 "peak_block_force_N": s["peak_block_force_N"], "peak_slab_force_N": s["peak_slab_force_N"]}
        paths.append(plot_peak_force_vs_height([("this run", [point])], me_kpa, meta.get("block_radius_m"),
                                               analysis.run.mass, analysis.run.gravity,
                                               out / "peak_force_vs_drop_height.png", run_caption(meta)))
    return [p for p in paths if p is not None]
