/* ----------------------------------------------------------------------
   fix damping/local: PFC-style local non-viscous damping for LIGGGHTS 3.8.

   Drop-in compatible with an upstream LIGGGHTS source build: copy this file
   and fix_damping_local.cpp into LIGGGHTS' src/ and rebuild; the FixStyle
   block below is found by the style scan. The manual page is
   docs/fix_damping_local.md.
------------------------------------------------------------------------- */

#ifdef FIX_CLASS

FixStyle(damping/local,FixDampingLocal)

#else

#ifndef LMP_FIX_DAMPING_LOCAL_H
#define LMP_FIX_DAMPING_LOCAL_H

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
// branch, so that the fix's loops over it vectorise.
inline double force(double a, double f, double v)
{
  return -a * (f < 0.0 ? -f : f) * sign(v);
}

// The sign a run continued from the last one gives to a component: that of
// the half-step velocity the last step used, which is minus the sign of the
// damping force it kept; where that force was 0, the sign of v.
inline double kept_sign(double fd_last, double v)
{
  return fd_last != 0.0 ? -sign(fd_last) : sign(v);
}

// Per-atom vectors kept between steps: damping force and on-step velocity,
// for forces and for moments.
const int NSTATE = 4;

}  // namespace DampingLocal

class FixDampingLocal : public Fix {
 public:
  FixDampingLocal(class LAMMPS *, int, char **);
  ~FixDampingLocal();
  int setmask();
  void post_create();
  void pre_delete(bool);
  void init();
  void setup(int);
  void setup_pre_exchange();
  void pre_exchange();
  void pre_initial_integrate();
  void pre_final_integrate();
  void post_run();
  double compute_scalar();
  double compute_vector(int);
  void write_restart(FILE *);
  void restart(char *);

 private:
  int ntypes_;
  double *alpha_;        // force coefficient per type, [1..ntypes]
  double *beta_;         // moment coefficient per type, [1..ntypes]
  double *e_trans_;      // energy dissipated on this rank, per type, by forces
  double *e_rot_;        // likewise by moments (both: the flushed part)
  double *e_all_;        // scratch for the MPI sums, 2*(ntypes+1)

  bool setup_pending_;   // forces of a new setup are not damped yet
  bigint state_step_;    // step the kept per-atom state belongs to
  char *state_id_[DampingLocal::NSTATE];  // ids of the internal fix property/atom
  class FixPropertyAtom *state_[DampingLocal::NSTATE];

  // Per force component, in LIGGGHTS' atom order: copies of the coefficients
  // (0 outside the group), dt/2 over mass and moment of inertia, and the work
  // not yet summed per type. Rebuilt when the atoms are reordered (neighbour
  // list builds), at setup, or when dt or the masses change, so that the loop
  // of an ordinary step runs over flat arrays.
  int ncomp_;            // 3 * nlocal the arrays were built for
  int maxcomp_;
  bool cache_valid_;
  double cache_dt_;
  bool masses_vary_;     // some fix changes radii or masses: rebuild every step
  bool cum_empty_;       // no work held per component
  double *ca_, *cb_;     // force and moment coefficients
  double *cm_, *ci_;     // dt/2 / m and dt/2 / I
  double *cum_a_, *cum_b_;  // sum of (Fd0 + Fd1)(v0 + v1) since the last flush

  void parse_coefficients(int narg, char **arg);
  int parse_list(int narg, char **arg, int iarg, const char *what, double *coef);
  double parse_one(const char *text, const char *what, int type);
  void fail(const char *msg);
  void find_state();
  void free_components();
  void prepare_components();
  void damp_step();
  void damp_setup(bool continuing);
  void sum_components(double *out_trans, double *out_rot);
  void flush();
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

E: Fix damping/local: ... is not a number

Each coefficient must be a plain floating-point number.

E: Fix damping/local: ... outside the allowed range [0, 1]

A coefficient of 0 switches the damping off for that type, 1 removes all of
the force component that does work. Values outside [0, 1] reverse the force.

E: Fix damping/local does not support run_style respa

The damping is applied once per full step.

E: Fix damping/local ...: its internal fix damping_local_..._ID was deleted

The fix keeps per-atom state in four internal fix property/atom; unfix of
one of them leaves it without. Define fix damping/local again.

W: Fix damping/local: fix ... acts at pre_final_integrate after fix damping/local

Forces that fix adds are not damped. Define fix damping/local after it.
*/
