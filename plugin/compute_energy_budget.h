/* ----------------------------------------------------------------------
   compute energy/budget: the terms of a granular energy budget in one pass
   over the atoms and the contacts, for LIGGGHTS 3.8 with hooke/stiffness
   and tangential history: kinetic energy (translational, rotational) and
   gravitational potential energy per group, and the elastic energy of the
   normal and tangential springs between spheres and of the wall springs,
   and, with rolling_friction epsd2 or epsd, of the rolling springs.

   The sphere-sphere springs are read where the pair style keeps them: the
   overlap from the positions, the tangential spring elongation from the
   contact history of the pair's neighbour list. Nothing is re-evaluated,
   so a row costs a loop over the neighbour list, not a pair-force pass.

   Drop-in compatible with an upstream source build (copy both files and
   style_error.h into LIGGGHTS' src/). Manual page:
   docs/compute_energy_budget.md.
------------------------------------------------------------------------- */

#ifdef COMPUTE_CLASS

ComputeStyle(energy/budget,ComputeEnergyBudget)

#else

#ifndef LMP_COMPUTE_ENERGY_BUDGET_H
#define LMP_COMPUTE_ENERGY_BUDGET_H

#include <vector>

#include "compute.h"

namespace LAMMPS_NS {

namespace EnergyBudget {

// Elastic energy of a linear normal spring of stiffness kn at overlap
// delta (hooke/stiffness: Fn = kn delta).
inline double normal_energy(double kn, double delta)
{
  return 0.5 * kn * delta * delta;
}

// Elastic energy of a linear tangential spring of stiffness kt whose
// elongation is the contact history s. LIGGGHTS keeps Ft = -kt s also
// while the contact slides (it scales s back to the Coulomb limit).
inline double tangential_energy(double kt, const double *s)
{
  return 0.5 * kt * (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
}

// Energy of a wall contact from the force f it exerts on the sphere and
// the wall normal n (unit): Fn^2 / (2 kn) + |Ft|^2 / (2 kt), Ft = f - Fn n.
inline void wall_energy(const double *f, const double *n, double kn, double kt, double &en,
                        double &et)
{
  const double fn = f[0] * n[0] + f[1] * n[1] + f[2] * n[2];
  const double ft2 = f[0] * f[0] + f[1] * f[1] + f[2] * f[2] - fn * fn;
  en = 0.5 * fn * fn / kn;
  et = 0.5 * (ft2 > 0.0 ? ft2 : 0.0) / kt;
}

// Rolling friction (LIGGGHTS 3.8, epsd2 and epsd): the rolling torque M is a
// spring, kept in the contact history, of stiffness
//   epsd2: kr = kt R^2,   epsd: kr = 2.25 kn mu_r^2 R^2
// (R = r_i r_j / (r_i + r_j), or the sphere's radius on a wall), held below
// mu_r R |Fn|. Its elastic energy is |M|^2 / (2 kr). (epsd also has a
// rolling dashpot, applied beside M but not kept: it stores no energy; its
// work is fix rolling/work's.)
enum Rolling { ROLLING_NONE, ROLLING_EPSD2, ROLLING_EPSD };
inline double rolling_stiffness(int model, double kn, double kt, double mu_r, double reff)
{
  return (model == ROLLING_EPSD ? 2.25 * kn * mu_r * mu_r : kt) * reff * reff;
}
inline double rolling_energy(double kr, const double *m)
{
  return kr > 0.0 ? 0.5 * (m[0] * m[0] + m[1] * m[1] + m[2] * m[2]) / kr : 0.0;
}

// Which of these a pair style or wall uses (contact_match), -1 for another
// rolling model. "off" first: a name the library does not know matches
// the id of "off".
template <class T>
int rolling_model_of(T *c)
{
  if (c->contact_match("rolling_friction", "off")) return ROLLING_NONE;
  if (c->contact_match("rolling_friction", "epsd2")) return ROLLING_EPSD2;
  if (c->contact_match("rolling_friction", "epsd")) return ROLLING_EPSD;
  return -1;
}

// Kinetic energy of a solid sphere: translational and rotational
// (I = 2/5 m r^2, as compute erotate/sphere).
inline void sphere_kinetic(double m, double r, const double *v, const double *w, double &et,
                           double &er)
{
  et = 0.5 * m * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  er = 0.2 * m * r * r * (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
}

// Whether a neighbour pair (i owned, j owned or ghost) is counted on this
// rank: with newton off a pair across two ranks is in the lists of both;
// it counts on the rank whose owned sphere has the larger ID (as
// compute pair/gran/local lists it), so the sum over ranks counts it once.
inline bool counts_here(bool j_is_ghost, int tag_i, int tag_j)
{
  return !j_is_ghost || tag_i > tag_j;
}

}  // namespace EnergyBudget

// The rolling model of the pair style for a style that reads its torques
// (compute energy/budget, fix rolling/work): refuses other models. epsd's
// rolling dashpot stores nothing (the history keeps the spring's torque,
// whose energy the compute books); fix rolling/work books its work. Sets
// *mu_r (when mu_r is given) for epsd, NULL otherwise. `who` names the style
// and ID in the messages.
int check_rolling_model(class LAMMPS *lmp, const char *who, double const *const **mu_r);
// coefficientRollingViscousDamping[itype-1][jtype-1] (epsd's dashpot), NULL if not defined
double const *const *rolling_viscous_damping(class LAMMPS *lmp);

class ComputeEnergyBudget : public Compute {
 public:
  ComputeEnergyBudget(class LAMMPS *, int &iarg, int, char **);
  ~ComputeEnergyBudget();
  void init();
  double compute_scalar();
  void compute_vector();

  // layout of the vector (0-based here; c_ID[k+1] in a deck)
  // (the groups' 3 elements each follow NFIXED, then the 2 rolling elements
  // and the work of pair gran/lean's plastic contacts, cumulative: not an
  // energy held, so not in the scalar)
  enum { E_NORMAL, E_TANGENTIAL, E_WALL_NORMAL, E_WALL_TANGENTIAL, KE_TRANS, KE_ROT, PE, NFIXED };
  enum { E_ROLL, E_WALL_ROLL, E_PLASTIC, NTAIL };

 private:
  double g_;                             // gravity magnitude, along -z
  std::vector<char *> wall_ids_;         // fix wall/gran IDs
  std::vector<class FixWallGran *> walls_;
  std::vector<int> groupbits_;           // groups of the keyword groups
  class PairGran *pair_;
  class PairGranLean *lean_;             // the pair as gran/lean (plastic contacts), NULL otherwise
  int plastic_offset_;                   // history value of the largest overlap, -1: elastic
  int shear_offset_;                     // first of the 3 shear history values
  int roll_offset_;                      // first of the 3 rolling torque values, -1: no rolling
  int roll_model_;                       // EnergyBudget::Rolling
  double const *const *mu_r_;            // coefficientRollingFriction[itype-1][jtype-1] (epsd)
  int roll_index_;                       // index of E_ROLL in vector
  std::vector<class FixPropertyAtom *> wall_hist_;  // per wall: its contact history (rolling only)
  double const *const *kn_;              // kn[itype-1][jtype-1]
  double const *const *kt_;
  double *local_;                        // this rank's share of vector
  void sum_contacts(double *e);
  void sum_walls(double *e);
  void sum_atoms(double *e);
};

}  // namespace LAMMPS_NS

#endif
#endif
