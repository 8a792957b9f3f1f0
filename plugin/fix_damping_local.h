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
  return static_cast<double>((v > 0.0) - (v < 0.0));
}

// Damping force of one component: -a |f| sign(v). Plain arithmetic, no
// branch, so that the fix's loops over it vectorise.
inline double force(double a, double f, double v)
{
  return -a * (f < 0.0 ? -f : f) * sign(v);
}

// Three-valued signs of the six velocity components, packed as a base-3
// number in [0, 728] so that one double per atom remembers them.
inline double encode_signs(const double *v, const double *omega)
{
  double code = 0.0, weight = 1.0;
  for (int k = 0; k < 3; k++, weight *= 3.0) code += (sign(v[k]) + 1.0) * weight;
  for (int k = 0; k < 3; k++, weight *= 3.0) code += (sign(omega[k]) + 1.0) * weight;
  return code;
}

inline void decode_signs(double code, double *s)
{
  int c = static_cast<int>(code + 0.5);
  for (int k = 0; k < 6; k++) {
    s[k] = static_cast<double>(c % 3 - 1);
    c /= 3;
  }
}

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
  double *e_rot_;        // likewise by moments (both: flushed part)
  double *e_all_;        // scratch for the MPI sums, 2*(ntypes+1)

  bool setup_pending_;   // forces of a new setup are not damped yet
  bigint signs_step_;    // step at which the per-atom signs were stored
  char *signs_id_;       // id of the internal fix property/atom holding them
  class FixPropertyAtom *signs_;

  // Per force component, in LIGGGHTS' atom order (see the .cpp): copies of
  // the coefficients (0 outside the group), dt/2 over mass and moment of
  // inertia, and the energy not yet summed per type. Rebuilt when the atoms
  // are reordered (neighbour-list builds), at setup, or when dt or the masses
  // change, so that the loop of an ordinary step runs over flat arrays.
  int ncomp_;            // 3 * nlocal the arrays were built for
  int maxcomp_;
  bool cache_valid_;
  double cache_dt_;
  bool masses_vary_;     // some fix changes radii or masses: rebuild every step
  bool cum_empty_;       // nothing held per component
  double *ca_, *cb_;     // force and moment coefficients
  double *cm_, *ci_;     // dt/2 / m and dt/2 / I
  double *cum_a_, *cum_b_;    // dissipated energy since the last flush
  double *last_a_, *last_b_;  // power of the latest point

  void parse_coefficients(int narg, char **arg);
  int parse_list(int narg, char **arg, int iarg, const char *what, double *coef);
  double parse_one(const char *text, const char *what, int type);
  void fail(const char *msg);
  void free_components();
  void prepare_components();
  void damp_fast();
  template <bool USE_STORED, bool STORE> void damp_components(double weight, double kick);
  void sum_components(bool keep_full, double *out_trans, double *out_rot);
  void flush(bool keep_full);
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

W: Fix damping/local: fix ... acts at pre_final_integrate after fix damping/local

Forces that fix adds are not damped. Define fix damping/local after it.
*/
