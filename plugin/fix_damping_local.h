/* ----------------------------------------------------------------------
   fix damping/local: PFC-style local non-viscous damping for LIGGGHTS 3.8.
   Manual page (syntax, errors, restrictions): docs/fix_damping_local.md.

   Drop-in compatible with an upstream LIGGGHTS source build: copy this file,
   fix_damping_local.cpp and style_error.h into LIGGGHTS' src/ and rebuild;
   the FixStyle block below is found by the style scan.
------------------------------------------------------------------------- */

#ifdef FIX_CLASS

FixStyle(damping/local,FixDampingLocal)

#else

#ifndef LMP_FIX_DAMPING_LOCAL_H
#define LMP_FIX_DAMPING_LOCAL_H

#include <vector>

#include "fix.h"

namespace LAMMPS_NS {

// The arithmetic of the fix, over n components laid out flat (LIGGGHTS'
// per-atom 3-vectors are contiguous); the unit tests test it.
namespace DampingLocal {

// sign(0) = 0: a component at rest is not damped, as in PFC (LAMMPS'
// damping/cundall counts v = 0 as +1). Each comparison is converted on its
// own, so that the loops vectorise on plain SSE2 too.
inline double sign(double v) { return static_cast<double>(v > 0.0) - static_cast<double>(v < 0.0); }

// Damping force of one component, -a |f| sign(v), without a branch.
inline double force(double a, double f, double v) { return -a * (f < 0.0 ? -f : f) * sign(v); }

// A step, at pre_final_integrate (v = half-step velocity): f += fd, fd_last = fd.
void damp(int n, const double *coef, const double *v, double *f, double *fd_last);

// The forces of a setup (v = on-step velocity): where keep[j] != 0 (state
// kept) with the sign of the half-step velocity the last step damped with,
// -sign(fd_last); elsewhere with sign(v). Then fd_last = fd.
void damp_setup(int n, const double *coef, const double *keep, const double *v, double *f,
                double *fd_last);

// End of a step, v = v(t): work += dt fd.v, the damping force's share of the
// kinetic-energy change over the half steps on both sides of t.
void add_work(int n, double dt, const double *fd, const double *v, double *work);

// Of that, the share of the half step after t, not done yet at t:
// dt/4 fd (2 v + kick f), kick = dt/2 / mass (or / moment of inertia).
inline double pending(double dt, double kick, double fd, double v, double f)
{
  return 0.25 * dt * fd * (2.0 * v + kick * f);
}

}  // namespace DampingLocal

class FixDampingLocal : public Fix {
 public:
  FixDampingLocal(class LAMMPS *, int, char **);
  ~FixDampingLocal();
  int setmask();
  void init();
  void setup(int);
  void pre_initial_integrate();
  void pre_final_integrate();
  void end_of_step();
  void post_run();
  double compute_scalar();
  double compute_vector(int);
  void write_restart(FILE *);
  void restart(char *);

  void grow_arrays(int);
  void copy_arrays(int, int, int);
  void set_arrays(int);
  int pack_exchange(int, double *);
  int unpack_exchange(int, double *);
  int pack_restart(int, double *);
  void unpack_restart(int, int);
  int size_restart(int);
  int maxsize_restart();
  double memory_usage();

 private:
  int ntypes_;
  std::vector<double> alpha_, beta_;  // coefficients per type, [1..ntypes]
  // Per-atom state (its invariants: top of the .cpp): damping force, damping
  // moment, work of the forces, of the moments (3 per atom each, flat for the
  // kernels), snapshot at the end of the last run (x, v, omega, type).
  enum { FD, MD, WF, WM, SNAP, NARRAY };
  double **state_[NARRAY];
  std::vector<double> gone_;     // work of atoms deleted here: [t] forces, [N+1+t] moments
  std::vector<double> ca_, cb_;  // coefficient per force/moment component, 0 outside the group
  bool setup_pending_;    // the forces of a new setup are not damped yet
  bool pending_in_work_;  // the work holds the half step after the last point
  bigint snap_step_;      // step of the snapshot
  std::vector<double> sums_;  // gone_ plus the atoms' work, summed over the ranks
  bool sums_valid_;

  int parse_list(int narg, char **arg, int iarg, const char *what, std::vector<double> &coef);
  int count(int groupbits, bool in);
  void build_coefficients();
  void atom_pending(int i, double *pf, double *pm) const;
  void shift_pending(double sign);
  void snapshot(int i, double *s) const;
  int pack_atom(int i, double *buf) const;
};

}  // namespace LAMMPS_NS

#endif
#endif
