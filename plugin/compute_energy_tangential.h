/* ----------------------------------------------------------------------
   compute energy/tangential: elastic energy stored in the tangential
   springs of the sphere-sphere contacts, sum over contacts of
   |Ft|^2 / (2 kt), for LIGGGHTS 3.8 (hooke/stiffness, tangential history).

   No LIGGGHTS 3.8 command gives it: it is a sum over contacts of a square.
   The contacts come from a compute pair/gran/local with the keywords
   `id force`, named by the user; kt per type pair from the same
   `fix property/global kt peratomtypepair` the pair style reads.

   Drop-in compatible with an upstream source build (copy both files into
   LIGGGHTS' src/). Manual page: docs/compute_energy_tangential.md.
------------------------------------------------------------------------- */

#ifdef COMPUTE_CLASS

ComputeStyle(energy/tangential,ComputeEnergyTangential)

#else

#ifndef LMP_COMPUTE_ENERGY_TANGENTIAL_H
#define LMP_COMPUTE_ENERGY_TANGENTIAL_H

#include "compute.h"

namespace LAMMPS_NS {

namespace EnergyTangential {

// Part of the contact force f normal to the line of centres xj - xi (what
// pair/gran/local calls force_tangential).
inline void tangential_part(const double *f, const double *xi, const double *xj, double *ft)
{
  double n[3] = {xj[0] - xi[0], xj[1] - xi[1], xj[2] - xi[2]};
  const double len2 = n[0] * n[0] + n[1] * n[1] + n[2] * n[2];
  const double fn = (f[0] * n[0] + f[1] * n[1] + f[2] * n[2]) / len2;
  for (int k = 0; k < 3; k++) ft[k] = f[k] - fn * n[k];
}

// Elastic energy of one linear tangential spring carrying the force
// (fx, fy, fz) with stiffness kt. Also right while the contact slides:
// LIGGGHTS then scales the spring back to the Coulomb limit, so that
// Ft = kt x (spring elongation) still holds.
inline double spring_energy(double fx, double fy, double fz, double kt)
{
  return 0.5 * (fx * fx + fy * fy + fz * fz) / kt;
}

}  // namespace EnergyTangential

class ComputeEnergyTangential : public Compute {
 public:
  ComputeEnergyTangential(class LAMMPS *, int &iarg, int, char **);
  ~ComputeEnergyTangential();
  void init();
  double compute_scalar();

 private:
  char *pgl_id_;                 // ID of the compute pair/gran/local
  class ComputePairGranLocal *pgl_;
  double const *const *kt_;      // kt[itype-1][jtype-1]
  int ntypes_;
};

}  // namespace LAMMPS_NS

#endif
#endif
