// The tangential force of LIGGGHTS 3.8's `tangential_model history` as
// `model hooke/stiffness` gives it, for the lean kernels of a pair
// (pair_gran_lean.cpp) and of the walls (fix_wall_gran_lean.cpp). The
// operations are the stock code's, in its order: the kernels must give its
// forces and its shear history bit for bit, so one copy serves both.

#ifndef ROCKSHED_TANGENTIAL_HISTORY_H
#define ROCKSHED_TANGENTIAL_HISTORY_H

#include <cmath>

namespace rockshed {

// SHEAR: the contact's shear displacement (updated when UPDATE_HISTORY);
// VTR: the tangential relative velocity; EN: the unit normal; KT, GT: the
// tangential stiffness and damping coefficient (the dashpot is MEFF x GT);
// MU x |FN| the Coulomb limit. Returns the tangential force in FT.
inline void tangential_history(double *shear, bool update_history, double dt, double vtr1, double vtr2,
                               double vtr3, double enx, double eny, double enz, double kt, double gt,
                               double meff, double mu, double Fn, double &Ft1, double &Ft2, double &Ft3)
{
  if (update_history) {
    shear[0] += vtr1 * dt;
    shear[1] += vtr2 * dt;
    shear[2] += vtr3 * dt;
    const double rsht = shear[0] * enx + shear[1] * eny + shear[2] * enz;
    shear[0] -= rsht * enx;
    shear[1] -= rsht * eny;
    shear[2] -= rsht * enz;
  }
  const double shrmag = sqrt(shear[0] * shear[0] + shear[1] * shear[1] + shear[2] * shear[2]);
  Ft1 = -(kt * shear[0]);
  Ft2 = -(kt * shear[1]);
  Ft3 = -(kt * shear[2]);
  const double Ft_shear = kt * shrmag;
  const double Ft_friction = mu * fabs(Fn);
  if (Ft_shear > Ft_friction) {
    if (shrmag != 0.0) {
      const double ratio = Ft_friction / Ft_shear;
      Ft1 *= ratio;
      Ft2 *= ratio;
      Ft3 *= ratio;
      if (update_history) {
        shear[0] = -Ft1 / kt;
        shear[1] = -Ft2 / kt;
        shear[2] = -Ft3 / kt;
      }
    } else {
      Ft1 = Ft2 = Ft3 = 0.0;
    }
  } else {
    const double gammat = meff * gt;
    Ft1 -= gammat * vtr1;
    Ft2 -= gammat * vtr2;
    Ft3 -= gammat * vtr3;
  }
}

}  // namespace rockshed

#endif
