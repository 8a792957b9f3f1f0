// The plastic normal contact of pair gran/lean (docs/pair_gran_lean.md,
// "Plastic contacts"): a linear hysteretic spring after Walton and Braun
// (1986). Loading beyond the largest overlap reached, delta_max, follows
// kn; unloading and reloading below it follow the stiffer k2 = R kn, so
// the force falls to 0 at a residual overlap delta_max (1 - 1/R) and the
// energy of a loading-unloading cycle that is not given back is
// 1/2 kn (1 - 1/R) delta_max^2. A head-on collision of two spheres
// rebounds with the coefficient of restitution e = 1 / sqrt(R). The force
// is never attractive. R = 1 is the linear spring of hooke/stiffness.
// One copy for the kernel that applies it and the compute that books its
// stored energy (compute_energy_budget.cpp).

#ifndef ROCKSHED_PLASTIC_NORMAL_H
#define ROCKSHED_PLASTIC_NORMAL_H

namespace rockshed {

// The elastic part of the normal force at overlap DELTA > 0 of a contact
// whose largest overlap so far is DMAX (the larger of the two counts).
inline double plastic_normal_force(double kn, double ratio, double delta, double dmax)
{
  const double load = kn * delta;
  if (delta >= dmax) return load;
  const double unload = kn * dmax + ratio * kn * (delta - dmax);
  return unload < load ? (unload > 0.0 ? unload : 0.0) : load;
}

// The energy the spring would give back, F^2 / (2 k2), F as above.
inline double plastic_normal_energy(double kn, double ratio, double delta, double dmax)
{
  const double f = plastic_normal_force(kn, ratio, delta, dmax);
  return 0.5 * f * f / (ratio * kn);
}

// The energy dissipated when the largest overlap grows from D0 to D1.
inline double plastic_work(double kn, double ratio, double d0, double d1)
{
  return 0.5 * kn * (1.0 - 1.0 / ratio) * (d1 * d1 - d0 * d0);
}

}  // namespace rockshed

#endif
