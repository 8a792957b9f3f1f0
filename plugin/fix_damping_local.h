/* ----------------------------------------------------------------------
   fix damping/local: PFC-style local non-viscous damping for LIGGGHTS 3.8.

   Drop-in compatible with an upstream LIGGGHTS source build: copy this file,
   fix_damping_local.cpp and style_error.h into LIGGGHTS' src/ and rebuild;
   the FixStyle block below is found by the style scan. The manual page is
   docs/fix_damping_local.md.
------------------------------------------------------------------------- */

#ifdef FIX_CLASS

FixStyle(damping/local,FixDampingLocal)

#else

#ifndef LMP_FIX_DAMPING_LOCAL_H
#define LMP_FIX_DAMPING_LOCAL_H

#include <vector>

#include "fix.h"

namespace LAMMPS_NS {

namespace DampingLocal {

// sign(0) = 0: a component at rest is not damped, as in PFC. This is what
// separates the scheme from LAMMPS' damping/cundall, where v = 0 counts as +1.
inline double sign(double v)
{
  // Each comparison converted on its own: vectorises on plain SSE2 too.
  return static_cast<double>(v > 0.0) - static_cast<double>(v < 0.0);
}

// Damping force of one component: -a |f| sign(v). Plain arithmetic, no
// branch, so that the loops over it vectorise.
inline double force(double a, double f, double v)
{
  return -a * (f < 0.0 ? -f : f) * sign(v);
}

// The kernels, over n force components laid out flat (LIGGGHTS' per-atom
// 3-vectors are contiguous). In the unit tests too.

// An ordinary step, at pre_final_integrate (v = half-step velocity):
// f += fd = force(coef, f, v); fd_last = fd.
void damp(int n, const double *coef, const double *v, double *f, double *fd_last);

// The forces of a setup (v = on-step velocity). The sign is that of the
// half-step velocity the last step damped with, -sign(fd_last), where the
// atom's state is kept (keep[j] = 1: same run sequence, state not edited);
// else that of v. Then fd_last = fd.
void damp_setup(int n, const double *coef, const double *keep, const double *v, double *f,
                double *fd_last);

// End of a step (v = on-step velocity v(t)): work += dt fd(t).v(t), the
// damping force's share of the kinetic-energy change over the half steps on
// both sides of t (docs/fix_damping_local.md, Energy).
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

  // Per-atom state, owned here so that it follows the atoms (exchange, sort,
  // restart) and so that a deleted atom is seen (copy_arrays): damping force
  // and moment of the last point, work of forces and of moments (all three
  // per atom, contiguous, for the flat loops), and the snapshot of the end of
  // the last run (x, v, omega, type). Indices and widths: the enum in the .cpp.
  static const int NARRAY = 5;
  double **state_[NARRAY];
  // work of atoms deleted on this rank, per type: [t] forces, [n+t] moments
  std::vector<double> gone_;

  // Coefficient per force and per moment component (0 outside the group), in
  // atom order: rebuilt at setup and when the atoms are reordered.
  std::vector<double> ca_, cb_;
  bool coef_valid_;

  bool setup_pending_;   // the forces of a new setup are not damped yet
  bool pending_in_work_; // the work holds the half step after the last point
  bigint snap_step_;     // step of the state snapshot taken at the end of a run
  int exported_;         // atom just packed for exchange (copy_arrays: not deleted)

  std::vector<double> sums_;  // MPI sums [t] forces, [n+t] moments, t = 1..N
  bool sums_valid_;

  void parse_coefficients(int narg, char **arg);
  int parse_list(int narg, char **arg, int iarg, const char *what, std::vector<double> &coef);
  void check_integrators();
  void check_overlaps();
  void build_coefficients();
  void atom_pending(int i, double *pf, double *pm) const;
  void shift_pending(double sign);
  void snapshot();
  void sum_energies();
};

}  // namespace LAMMPS_NS

#endif
#endif

/* ERROR/WARNING messages:

E: Fix damping/local requires atom attributes radius, rmass, omega and torque

Use atom_style sphere (or granular): the damping of moments needs the
angular velocity and the torque, and the energy book-keeping needs the mass.

E: Fix damping/local: expected N force coefficients ...

There must be exactly one force coefficient per atom type, and after the
keyword rotation exactly one moment coefficient per atom type.

E: Fix damping/local: ... is not a number / outside the allowed range [0, 1]

Each coefficient is a plain number in [0, 1].

E: Fix damping/local does not support run_style respa

The damping is applied once per full step.

E: Fix damping/local ...: N atoms of group ... are not integrated by fix nve/sphere

The damping and its energy assume velocity Verlet (fix nve/sphere).

E: Fix damping/local ...: N atoms of group ... are also integrated by fix ...

Rigid bodies and multisphere clumps would be damped sphere by sphere.

E: Fix damping/local ...: N atoms of group ... are also in group ... of fix damping/local ...

One fix damping/local per atom.

W: Fix damping/local: fix ... acts at pre_final_integrate after fix damping/local

Forces that fix adds are not damped. Define fix damping/local after it.
*/
