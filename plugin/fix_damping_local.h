// fix damping/local: PFC-style local non-viscous damping for LIGGGHTS 3.8
// (docs/fix_damping_local.md); with style_error.h a drop-in for src/.

#ifdef FIX_CLASS
FixStyle(damping/local,FixDampingLocal)
#else
#ifndef LMP_FIX_DAMPING_LOCAL_H
#define LMP_FIX_DAMPING_LOCAL_H

#include <vector>
#include "fix.h"

namespace LAMMPS_NS {
namespace DampingLocal {  // the arithmetic (tests/unit/test_damping_kernel.cpp)
// sign(0) = 0: a component at rest is not damped, as in PFC.
inline double sign(double v) { return static_cast<double>(v > 0.0) - static_cast<double>(v < 0.0); }

// Damping force of one component, -a |f| sign(v).
inline double force(double a, double f, double v) { return -a * (f < 0.0 ? -f : f) * sign(v); }

// At the end of a step, v = v' + kick fn as fix nve/sphere made it (fn the damped
// force): sign(v'), exactly (rounding is monotone; 0 if |v'| < ulp(kick fn) / 2).
inline double half_step_sign(double v, double kick, double fn) { return sign(v - kick * fn); }

// Damps f[0..n) (f += fd = force(c, f, v)), adds sum fd v to sums[0] and sum kick fd (f + fd)
// to sums[1]: with v the half-step velocity and kick = dt/2 / m, the damping's share of the
// half kick ahead is dt/4 (2 s0 + s1), of the next one dt/4 (2 s0 + 3 s1).
void damp(int n, double c, const double *kick, const double *v, double *f, double *sums);
}  // namespace DampingLocal

class FixDampingLocal : public Fix {
 public:
  FixDampingLocal(class LAMMPS *, int, char **);
  int setmask()
  { return FixConst::PRE_INITIAL_INTEGRATE | FixConst::PRE_FINAL_INTEGRATE | FixConst::POST_RUN; }
  void init();
  void setup(int);
  void pre_initial_integrate();
  void pre_final_integrate();
  void post_run();
  double compute_scalar() { return compute_vector(ntypes_) + compute_vector(ntypes_ + 1); }
  double compute_vector(int);
  void write_restart(FILE *);
  void restart(char *);

 private:
  int ntypes_;
  std::vector<double> alpha_, beta_;  // per type [1..N]
  // Work on this rank, [t] forces, [N+1+t] moments: booked, and the share of
  std::vector<double> done_, next_;  // the next step's first half kick
  bool setup_pending_;  // the forces of the last setup are not damped yet
  bigint mark_step_;    // the step of signs_: (hash() & ~31) | component << 2 |
  std::vector<uint64_t> signs_;  // sign + 1 where v' and v had other signs (post_run())
  std::vector<double> kf_, km_;  // half kicks, and runs of one type (rebuild())
  std::vector<int> runs_;

  int parse(int, char **, int, int, bool, std::vector<double> &);
  void rebuild();
  uint64_t hash(int i);
  std::vector<uint64_t> gather();
};
}  // namespace LAMMPS_NS
#endif
#endif
