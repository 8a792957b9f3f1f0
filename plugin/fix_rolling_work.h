/* ----------------------------------------------------------------------
   fix rolling/work: the work of the rolling-friction torques, summed every
   step, so that an energy budget books rolling resistance as a term of its
   own instead of leaving it in the friction residual. For LIGGGHTS 3.8
   with rolling_friction epsd2 or epsd (the torque is read from the contact
   history, where the model keeps the torque it applied).

   Drop-in compatible with an upstream source build (copy both files,
   compute_energy_budget.{h,cpp} and style_error.h into LIGGGHTS' src/). Manual
   page: docs/fix_rolling_work.md.
------------------------------------------------------------------------- */

#ifdef FIX_CLASS

FixStyle(rolling/work,FixRollingWork)

#else

#ifndef LMP_FIX_ROLLING_WORK_H
#define LMP_FIX_ROLLING_WORK_H

#include <vector>

#include "fix.h"

namespace LAMMPS_NS {

namespace RollingWork {

// Power that a rolling torque takes from the spheres: the model puts -M on
// sphere i and +M on sphere j (on a wall: -M on the sphere, w_j = 0), so the
// spheres lose M.(w_i - w_j).
inline double power(const double *m, const double *wi, const double *wj)
{
  return m[0] * (wi[0] - wj[0]) + m[1] * (wi[1] - wj[1]) + m[2] * (wi[2] - wj[2]);
}

}  // namespace RollingWork

class FixRollingWork : public Fix {
 public:
  FixRollingWork(class LAMMPS *, int, char **);
  ~FixRollingWork();
  int setmask();
  void init();
  void end_of_step();
  double compute_scalar();
  double compute_vector(int);
  void write_restart(FILE *);
  void restart(char *);

 private:
  std::vector<char *> wall_ids_;
  std::vector<class FixPropertyAtom *> wall_hist_;  // history_<wall ID>, per wall
  class PairGran *pair_;
  // this rank's share (J): [0] sphere-sphere, [1] walls, to t + dt/2; [2],
  // [3] of that, the half kick after t (the last end_of_step's)
  double work_[4];
  std::vector<double> kick_;  // dt/2 / I per local sphere
  void sum(double *out);
};

}  // namespace LAMMPS_NS

#endif
#endif

/* ERROR messages (each names the fix ID):

E: Fix rolling/work: unknown keyword / walls needs at least one fix ID

Syntax: fix ID group rolling/work [walls W1 W2 ...].

E: Fix rolling/work: needs pair_style gran with rolling_friction epsd2 or epsd

Only these keep the applied torque in the contact history (epsd with its
rolling dashpot coefficient 0).

E: Fix rolling/work: walls: no fix / not wall/gran / mesh wall / another rolling model
*/
