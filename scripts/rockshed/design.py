"""Design formula for the peak impact force on a soil-covered slab.

Labiouse, Descoeudres and Montani (1996), "Experimental study of rock sheds
impacted by rock blocks", Structural Engineering International 6(3), as
commonly cited (the original was not available to check):

    F_max [kN] = 1.765 * M_E^0.4 * R^0.2 * (m g)^0.6 * H^0.6

with M_E the soil's plate modulus in kPa, R the block radius in m, m g the
block weight in kN and H the drop height in m. The formula is dimensional, so
the conversion happens here, once; callers use SI units.
"""

import numpy as np

COEFFICIENT_KN = 1.765


def labiouse_peak_force_N(plate_modulus_Pa, block_radius_m, block_mass_kg, drop_height_m, gravity_m_s2=9.81):
    """Peak impact force in N (array if drop_height_m is an array)."""
    h = np.asarray(drop_height_m, dtype=float)
    for name, v in (("plate_modulus_Pa", plate_modulus_Pa), ("block_radius_m", block_radius_m),
                    ("block_mass_kg", block_mass_kg), ("gravity_m_s2", gravity_m_s2)):
        if not np.isfinite(v) or v <= 0:
            raise ValueError(f"{name} must be positive, got {v!r}")
    if np.any(h < 0) or not np.all(np.isfinite(h)):
        raise ValueError("drop_height_m must be finite and non-negative")
    me_kpa = plate_modulus_Pa / 1e3
    weight_kn = block_mass_kg * gravity_m_s2 / 1e3
    f_kn = COEFFICIENT_KN * me_kpa ** 0.4 * block_radius_m ** 0.2 * weight_kn ** 0.6 * h ** 0.6
    f = f_kn * 1e3
    return float(f) if np.ndim(f) == 0 else f
