// fix damping/local: PFC-style local non-viscous damping for LIGGGHTS 3.8
// (docs/fix_damping_local.md). Drop-in for an upstream build: copy this file,
// fix_damping_local.cpp and style_error.h to src/.

#ifdef FIX_CLASS
FixStyle(damping/local,FixDampingLocal)
#else
#ifndef LMP_FIX_DAMPING_LOCAL_H
#define LMP_FIX_DAMPING_LOCAL_H

#include <stdint.h>
#include <vector>
#include "fix.h"

namespace LAMMPS_NS {
namespace DampingLocal {  // the arithmetic (tests/unit/test_damping_kernel.cpp)
// sign(0) = 0: a component at rest is not damped, as in PFC. Each comparison
// is converted on its own, so that the loops vectorise on plain SSE2.
inline double sign(double v) { return static_cast<double>(v > 0.0) - static_cast<double>(v < 0.0); }

// Damping force of one component, -a |f| sign(v).
inline double force(double a, double f, double v) { return -a * (f < 0.0 ? -f : f) * sign(v); }

// At a setup: the sign of v, or (keep) of v - kick f, the half-step velocity
// before the setup as far as the on-step state tells it.
inline double setup_force(double a, double f, double v, double k, bool keep)
{ return force(a, f, keep ? v - k * f : v); }

// Damps f[0..n) (f += fd, fd = force(c, f, v)) and adds to sums[0] the sum of
// fd v and to sums[1] the sum of kick fd (f + fd): with v the half-step
// velocity and kick = dt/2 / mass, the damping's share of the half kick ahead
// (final_integrate) is dt/4 (2 s0 + s1), of the one after it dt/4 (2 s0 + 3 s1).
// amb[j] = 1 where setup_force, given f and the on-step v + kick (f + fd) of
// fix nve/sphere, could take another sign than v's: |v - kick f| < 2 kick |c f|
// (docs, Restart), else 0; returns how many.
int damp(int n, const double *c, const double *kick, const double *v, double *f, double *sums,
         double *amb);
}  // namespace DampingLocal

class FixDampingLocal : public Fix {
 public:
  FixDampingLocal(class LAMMPS *, int, char **);
  int setmask();
  void init();
  void setup(int);
  void pre_initial_integrate();
  void pre_final_integrate();
  void post_run();
  double compute_scalar();
  double compute_vector(int);
  void write_restart(FILE *);
  void restart(char *);

 private:
  int ntypes_;
  std::vector<double> alpha_, beta_;  // per type [1..N]
  // Work on this rank, [t] forces, [N+1+t] moments: booked, and the share of
  // the next step's first half kick.
  std::vector<double> done_, next_;
  bool setup_pending_;  // the forces of the last setup are not damped yet
  bool same_;           // nothing changed since the last run that made steps
  bigint mark_step_;    // its last step (-1: none)
  uint64_t mark_sum_;   // checksum() then
  // The signs of the components of step mine_step_ that a setup could not
  // tell (damp_atoms): this rank's, after a setup or a restart all ranks'.
  std::vector<int64_t> mine_;
  bigint mine_step_;
  // Rebuilt where the atoms may have been reordered (rebuild()).
  int major_;
  std::vector<double> ca_, cb_, kf_, km_, amb_;
  std::vector<int> others_;

  int parse(int, char **, int, int, const char *, std::vector<double> &);
  int count(int groupbits, bool in);
  void rebuild();
  uint64_t checksum();
  void book(int t, const double *s);
  void damp_atoms(int i0, int n, const double *cf, const double *cm, double *s);
  std::vector<int64_t> gather();
};
}  // namespace LAMMPS_NS
#endif
#endif
