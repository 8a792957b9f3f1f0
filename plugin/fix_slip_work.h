/* ----------------------------------------------------------------------
   fix slip/work: the energy that Coulomb sliding dissipates at the
   contacts, measured: the work the tangential contact forces (and their
   torques) take from the spheres, less the change of the energy stored in
   the tangential springs. For LIGGGHTS 3.8 with model hooke/stiffness
   tangential history and gammat 0, pair_style gran or gran/lean, with or
   without rolling_friction epsd2 / epsd: the shear spring s is read from
   the contact history (its first three values), where F_t = -kt s holds
   after the Coulomb truncation.

   Drop-in compatible with an upstream source build (copy both files,
   compute_energy_budget.{h,cpp}, pair_gran_lean.{h,cpp}, style_error.h and
   wall_list.h into LIGGGHTS' src/).
   Manual page: docs/fix_slip_work.md.
------------------------------------------------------------------------- */

#ifdef FIX_CLASS

FixStyle(slip/work,FixSlipWork)

#else

#ifndef LMP_FIX_SLIP_WORK_H
#define LMP_FIX_SLIP_WORK_H

#include <string>
#include <vector>

#include "fix.h"

namespace LAMMPS_NS {

namespace SlipWork {

// What a contact's tangential load takes from one of its spheres.
// LIGGGHTS 3.8 (tangential_model_history.h) puts F_t = -kt s on sphere i
// and the torque -cr_i (n x F_t), s the shear spring (after the Coulomb
// truncation), n the unit normal towards i, cr_i = r_i - delta/2 its lever
// arm; sphere j gets -F_t and -cr_j (n x F_t). With c = n x s these are
// F = -kt s, T = kt cr_i c on i and F = kt s, T = kt cr_j c on j, so
// -(F.u + T.x) is kt (s.u - cr_i c.x) on i and -kt (s.u + cr_j c.x) on j:
// share(kt, s, c, cr_i, u, x) and share(-kt, s, c, -cr_j, u, x). With
// (u, x) = (v, w), the on-step velocities, it is the power p taken; with
// (dt/2 F_tot / m, dt/2 T_tot / I), the sphere's total force and torque,
// the term q of the half kick after t, which takes dt/2 p + dt/4 q. On a
// wall the sphere's share alone. Both spheres' shares together are
// share(kt, s, c, 1, u_i - u_j, cr_i x_i + cr_j x_j). The two spheres' p sum to kt s . vtr, vtr
// the library's relative tangential velocity at the contact point (the
// unit tests check it against the library's expressions).
inline void cross(const double *n, const double *s, double *c)
{
  c[0] = n[1] * s[2] - n[2] * s[1];
  c[1] = n[2] * s[0] - n[0] * s[2];
  c[2] = n[0] * s[1] - n[1] * s[0];
}
inline double share(double kt, const double *s, const double *c, double cr, const double *u, const double *x)
{
  return kt * (s[0] * u[0] + s[1] * u[1] + s[2] * u[2] - cr * (c[0] * x[0] + c[1] * x[1] + c[2] * x[2]));
}

// The velocity and spin that the half kick after t adds to a sphere of
// mass M and radius R (solid, as fix nve/sphere): K = {dt/2 F / M, dt/2 T / I}.
inline void half_kick(double half_dt, double m, double r, const double *f, const double *t, double *k)
{
  const double kv = half_dt / m, kw = kv / (0.4 * r * r);
  for (int c = 0; c < 3; c++) {
    k[c] = kv * f[c];
    k[3 + c] = kw * t[c];
  }
}

// Booking to t (as fix rolling/work): at end_of_step the work of step t is
// dt p (both half kicks around t, on-step velocities); of it, the half
// kick after t, dt/2 p + dt/4 q, is not done yet. work: the sum to t + dt/2,
// half: the pending half kick; the work done to t is work - half.
inline void book(double &work, double &half, double p, double q, double dt)
{
  work += dt * p;
  half = 0.5 * dt * p + 0.25 * dt * q;
}

// The slip dissipation: the work taken to t less what the springs gained.
inline double dissipation(double work_to_t, double et, double et0)
{
  return work_to_t - (et - et0);
}

}  // namespace SlipWork

class FixSlipWork : public Fix {
 public:
  FixSlipWork(class LAMMPS *, int, char **);
  ~FixSlipWork();
  int setmask();
  void init();
  void setup(int);
  void end_of_step();
  double compute_scalar();
  double compute_vector(int);
  void write_restart(FILE *);
  void restart(char *);

 private:
  std::string who_;  // "Fix STYLE ID", for messages
  std::vector<std::string> wall_ids_;
  std::vector<class FixPropertyAtom *> wall_hist_;  // history_<wall ID>, per wall
  std::vector<class FixWallGran *> walls_;
  class PairGran *pair_;
  class PairGranLean *lean_;  // pair_ when it is gran/lean and the group is all: its tally serves
  std::vector<double> kt_;  // kt / nktv2p by [itype * ntp_ + jtype] (hooke/stiffness)
  int ntp_;                 // ntypes + 1
  // this rank's share (J): [0] sphere-sphere, [1] walls, to t + dt/2; [2],
  // [3] of that, the half kick after t
  double work_[4];
  // the springs' energy at the first setup (global): [0] spheres, [1] walls
  double et0_[2];
  // this rank's share of the springs' energy at the last end_of_step or setup
  double et_[2];
  bool started_;  // et0_ taken (a setup ran, or read from a restart file)
  // per local sphere: its half_kick, for the contact pass
  std::vector<double> kick_;
  void accumulate(double *s);
  void contact_pass(double &p, double &q, double &e);
  void values(double *out);
};

}  // namespace LAMMPS_NS

#endif
#endif

/* ERROR messages (each names the fix ID):

E: Fix slip/work: unknown keyword / walls needs at least one fix ID

Syntax: fix ID group slip/work [walls W1 W2 ...].

E: Fix slip/work: needs pair_style gran (or gran/lean) model hooke/stiffness tangential history

F_t = -kt s holds for that model only; its contact history must be the
3 shear values (and 3 more of rolling_friction epsd2 or epsd).

E: Fix slip/work: gammat %g for types %d-%d; only 0

A tangential dashpot acts beside the spring and is not kept.

E: Fix slip/work: walls: not wall/gran / mesh wall / another model / moving wall
*/
