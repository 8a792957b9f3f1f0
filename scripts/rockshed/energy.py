"""Energy budget of a drop (definitions: docs/postprocessing.md, 'Energy budget').

LIGGGHTS reports kinetic, potential, elastic and damping energy but not the
work done by Coulomb sliding, so friction is obtained as what is left over.
Unless the drop measured them (energy_tangential=1), that residual also
holds the energy of the tangential springs between spheres, and it always
holds every numerical error. Friction work and spring energy are never
negative, so a negative residual is energy made by the numerics: that is the
check. Such a residual may fall (the springs give back their energy when
contacts unload), so its largest fall is reported, not judged. With the
springs measured, R is friction work plus error, friction work never
falls, and the largest fall of R is the check.
With rolling resistance (mu_roll > 0) the work of the rolling torques is
measured (column e_rolling, fix rolling/work: stored in the rolling springs
and dissipated) and booked as a term of its own, so R stays the sliding
friction.
When the drop measured the slip dissipation at the contacts (column
e_friction, fix slip/work), friction is that column and R is what is left
after every measured term: the numerical error (and, unless e_elastic holds
them, the tangential springs between spheres), judged as max |R| / E_in.
Runs without the column read as before.
"""

from dataclasses import dataclass, field

import numpy as np

from . import params, signals

MECHANICAL = ("ke_block", "ke_soil", "pe_block", "pe_soil", "e_elastic")

# Relative to energy_input_J: a residual falling by more than this is energy
# created by the numerics and is flagged.
DEFAULT_TOLERANCE = 0.01


def is_frictionless(parameters):
    """True when every friction coefficient among the parameters (names
    starting with 'mu') is zero, and there is at least one (mu_soil, mu_block,
    any mu_wall). Without any mu parameter the run is taken as frictional,
    which uses the weaker of the two checks."""
    # mu_roll is rolling resistance, measured on its own (e_rolling), not
    # sliding friction
    # a sentinel counts as the value it stands for (mu_soil_drop's -1: the
    # bed's mu_soil), and mu_soil_drop is the soil's coefficient in the drop
    values = params.effective_values(parameters)
    mus = {k: v for k, v in values.items() if k.lower().startswith("mu") and k != "mu_roll"}
    if not mus:
        return False
    try:
        if "mu_soil_drop" in mus:
            mus["mu_soil"] = mus.pop("mu_soil_drop")
        return all(float(v) == 0.0 for v in mus.values())
    except (TypeError, ValueError):
        return False


def tangential_measured(parameters):
    """True when e_elastic holds the tangential springs between spheres too
    (the drop ran with energy_tangential=1, compute energy/tangential)."""
    try:
        return float(parameters.get("energy_tangential", 0)) == 1.0
    except (TypeError, ValueError):
        return False


@dataclass
class EnergyBudget:
    t: np.ndarray
    e_mech: np.ndarray
    e_damp: np.ndarray          # dissipated by damping since t[0]
    residual: np.ndarray        # R(t) = E_mech(0) - E_mech(t) - e_damp(t) - e_rolling(t) - e_plastic(t) [- e_friction(t)]
    components: dict            # each mechanical term minus its value at t[0]
    energy_input_J: float
    energy_dissipated_damping_J: float
    energy_dissipated_friction_J: float
    energy_rolling_J: float     # work of the rolling torques (0 without rolling resistance)
    energy_plastic_J: float     # dissipated by the plastic contacts (0 with elastic ones)
    energy_residual_end_J: float
    energy_residual_min_J: float
    energy_negative_residual_rel: float
    energy_balance_error: float
    energy_balance_definition: str
    energy_residual_drawdown_rel: float
    frictionless: bool
    tolerance: float
    warnings: list = field(default_factory=list)
    e_rolling: np.ndarray = None  # work of the rolling torques since t[0] (zeros without)
    e_friction: np.ndarray = None  # measured slip dissipation since t[0] (None: not measured)
    e_plastic: np.ndarray = None  # dissipated by the plastic contacts since t[0] (None: elastic contacts)

    @property
    def ok(self):
        return bool(np.isfinite(self.energy_balance_error) and self.energy_balance_error <= self.tolerance)


def energy_budget(table, parameters, tolerance=DEFAULT_TOLERANCE):
    t = table["time"]
    e_mech = sum(table[k] for k in MECHANICAL)
    e_damp = table["e_damp"] - table["e_damp"][0]
    # runs before rolling resistance have no e_rolling column: no such work
    e_roll = table["e_rolling"] - table["e_rolling"][0] if "e_rolling" in table else np.zeros_like(t)
    residual = e_mech[0] - e_mech - e_damp - e_roll
    # drops with elastic contacts (plastic_ratio = 1) have no e_plastic column
    e_plast = table["e_plastic"] - table["e_plastic"][0] if "e_plastic" in table else None
    if e_plast is not None:
        residual = residual - e_plast
    # runs before fix slip/work have no e_friction column: friction is R
    e_fric = table["e_friction"] - table["e_friction"][0] if "e_friction" in table else None
    if e_fric is not None:
        residual = residual - e_fric
    components = {k: table[k] - table[k][0] for k in MECHANICAL}

    # What the drop puts in: the block's kinetic energy at release plus the
    # potential energy the block and the soil lose by the end of the record.
    e_in = float(table["ke_block"][0]
                 + (table["pe_block"][0] - table["pe_block"][-1])
                 + (table["pe_soil"][0] - table["pe_soil"][-1]))
    frictionless = is_frictionless(parameters)
    warnings = []
    if e_in > 0:
        neg_rel = max(0.0, -float(residual.min())) / e_in
        drawdown = signals.max_drawdown(residual) / e_in
        if frictionless:
            definition = "max|R|/E_in (frictionless: R must vanish)"
            err = float(np.max(np.abs(residual))) / e_in
        elif e_fric is not None:
            springs = ("" if tangential_measured(parameters) else
                       " and the tangential springs between spheres, not in e_elastic")
            plastic = " - e_plastic" if e_plast is not None else ""
            definition = ("max|R|/E_in (friction measured, e_friction: R = E_mech(0) - E_mech - e_damp "
                          "- e_rolling" + plastic + " - e_friction is the numerical error" + springs + ")")
            err = float(np.max(np.abs(residual))) / e_in
        elif tangential_measured(parameters):
            definition = ("max drawdown of R/E_in (frictional, tangential springs measured: "
                          "R = friction work + numerical error, and friction work never decreases)")
            err = drawdown
        else:
            definition = ("max(0, -min R)/E_in (frictional: R = friction work + tangential spring "
                          "energy between spheres + numerical error, and only the error can be negative)")
            err = neg_rel
    else:
        neg_rel = err = drawdown = float("nan")
        definition = "undefined: energy input <= 0"
        warnings.append(f"energy input {e_in:g} J is not positive: energy balance undefined")

    if np.isfinite(neg_rel) and neg_rel > tolerance:
        k = int(np.argmin(residual))
        warnings.append(
            f"energy created by the numerics: residual R = {residual[k]:.4g} J at t = {t[k]:.6g} s "
            f"({neg_rel:.2%} of the energy input, tolerance {tolerance:.2%})")
    if np.isfinite(err) and err > tolerance:
        warnings.append(f"energy balance error {err:.3g} exceeds tolerance {tolerance:g} ({definition})")

    if e_fric is not None:
        friction = float(e_fric[-1])
    else:
        friction = 0.0 if frictionless else float(residual[-1])
    return EnergyBudget(
        t=t, e_mech=e_mech, e_damp=e_damp, residual=residual, components=components,
        energy_input_J=e_in,
        energy_dissipated_damping_J=float(e_damp[-1]),
        energy_dissipated_friction_J=friction,
        energy_rolling_J=float(e_roll[-1]),
        energy_plastic_J=float(e_plast[-1]) if e_plast is not None else 0.0,
        e_rolling=e_roll,
        e_plastic=e_plast,
        e_friction=e_fric,
        energy_residual_end_J=float(residual[-1]),
        energy_residual_min_J=float(residual.min()),
        energy_negative_residual_rel=neg_rel,
        energy_balance_error=err,
        energy_balance_definition=definition,
        energy_residual_drawdown_rel=drawdown,
        frictionless=frictionless,
        tolerance=tolerance,
        warnings=warnings,
    )
