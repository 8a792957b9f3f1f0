/* ----------------------------------------------------------------------
   compute energy/budget (docs/compute_energy_budget.md)

   compute ID group-ID energy/budget [gravity g] [walls W1 W2 ...] [groups G1 G2 ...]

   Global vector, extensive, J:
     1 normal springs between spheres (both in group-ID)
     2 tangential springs between spheres
     3 normal springs of the walls W (sphere in group-ID)
     4 tangential springs of the walls W
     5 translational kinetic energy of group-ID
     6 rotational kinetic energy of group-ID
     7 gravitational potential energy of group-ID, sum m g z
     then 5, 6 and 7 for each group of `groups`, in that order;
     last: the rolling springs between spheres, then of the walls
     (rolling_friction epsd2 or epsd; 0 without rolling friction).
   Global scalar: the sum of 1 to 7 and of the two rolling springs.
------------------------------------------------------------------------- */

#include "compute_energy_budget.h"
#include "pair_gran_lean.h"
#include "plastic_normal.h"

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <string>

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "fix_property_global.h"
#include "fix_property_atom.h"
#include "fix_wall_gran.h"
#include "force.h"
#include "group.h"
#include "modify.h"
#include "neigh_list.h"
#include "pair_gran.h"
#include "pair_gran_proxy.h"
#include "primitive_wall.h"
#include "style_error.h"
#include "update.h"

using namespace LAMMPS_NS;

namespace {

bool is_keyword(const char *s)
{
  return strcmp(s, "gravity") == 0 || strcmp(s, "walls") == 0 || strcmp(s, "groups") == 0;
}

}  // namespace

double const *const *LAMMPS_NS::rolling_viscous_damping(LAMMPS *lmp)
{
  const int nt = lmp->atom->ntypes;
  Fix *fv = lmp->modify->find_fix_property("coefficientRollingViscousDamping", "property/global",
                                           "peratomtypepair", nt, nt, "rolling_friction epsd", false);
  return fv ? static_cast<FixPropertyGlobal *>(fv)->get_array() : NULL;
}

int LAMMPS_NS::check_rolling_model(LAMMPS *lmp, const char *who, double const *const **mu_r)
{
  PairGranProxy *pg = dynamic_cast<PairGranProxy *>(lmp->force->pair_match("gran", 0));
  if (!pg) style_fail(lmp, "%s: needs pair_style gran", who);
  const int model = EnergyBudget::rolling_model_of(pg);
  if (model < 0)
    style_fail(lmp, "%s: the pair style's rolling friction model is not supported (allowed: none, "
               "rolling_friction epsd2 or epsd, whose torque is the one they keep in the contact history)", who);
  if (mu_r) *mu_r = NULL;
  if (model != EnergyBudget::ROLLING_EPSD) return model;
  const int nt = lmp->atom->ntypes;
  Fix *fm = lmp->modify->find_fix_property("coefficientRollingFriction", "property/global", "peratomtypepair",
                                           nt, nt, who, false);
  Fix *fv = lmp->modify->find_fix_property("coefficientRollingViscousDamping", "property/global",
                                           "peratomtypepair", nt, nt, who, false);
  if (!fm || !fv)
    style_fail(lmp, "%s: rolling_friction epsd needs fix property/global coefficientRollingFriction and "
               "coefficientRollingViscousDamping peratomtypepair %d", who, nt);
  if (mu_r) *mu_r = static_cast<FixPropertyGlobal *>(fm)->get_array();
  return model;
}

ComputeEnergyBudget::ComputeEnergyBudget(LAMMPS *lmp, int &iarg, int narg, char **arg) :
  Compute(lmp, iarg, narg, arg),
  g_(0.0),
  pair_(NULL),
  lean_(NULL),
  plastic_offset_(-1),
  shear_offset_(-1),
  roll_offset_(-1),
  roll_model_(0),
  mu_r_(NULL),
  roll_index_(0),
  kn_(NULL),
  kt_(NULL),
  local_(NULL)
{
  bool seen_gravity = false, seen_walls = false, seen_groups = false;
  while (iarg < narg) {
    const char *kw = arg[iarg];
    if (strcmp(kw, "gravity") == 0) {
      if (seen_gravity) style_fail(lmp, "Compute energy/budget %s: keyword gravity given twice", id);
      seen_gravity = true;
      if (iarg + 1 >= narg)
        style_fail(lmp, "Compute energy/budget %s: gravity needs a value, g in m/s^2 (>= 0, along -z)", id);
      char *end = NULL;
      g_ = strtod(arg[iarg + 1], &end);
      if (end == arg[iarg + 1] || *end != '\0' || !std::isfinite(g_) || g_ < 0.0)
        style_fail(lmp, "Compute energy/budget %s: gravity must be a number >= 0 (m/s^2, along -z); got '%s'",
                   id, arg[iarg + 1]);
      iarg += 2;
    } else if (strcmp(kw, "walls") == 0) {
      if (seen_walls) style_fail(lmp, "Compute energy/budget %s: keyword walls given twice", id);
      seen_walls = true;
      iarg++;
      while (iarg < narg && !is_keyword(arg[iarg])) {
        char *copy = new char[strlen(arg[iarg]) + 1];
        strcpy(copy, arg[iarg]);
        wall_ids_.push_back(copy);
        iarg++;
      }
      if (wall_ids_.empty())
        style_fail(lmp, "Compute energy/budget %s: walls needs at least one fix ID (fix wall/gran ... "
                   "store_force yes)", id);
    } else if (strcmp(kw, "groups") == 0) {
      if (seen_groups) style_fail(lmp, "Compute energy/budget %s: keyword groups given twice", id);
      seen_groups = true;
      iarg++;
      while (iarg < narg && !is_keyword(arg[iarg])) {
        const int ig = group->find(arg[iarg]);
        if (ig < 0)
          style_fail(lmp, "Compute energy/budget %s: groups: no group '%s' (define it before the compute)",
                     id, arg[iarg]);
        groupbits_.push_back(group->bitmask[ig]);
        iarg++;
      }
      if (groupbits_.empty())
        style_fail(lmp, "Compute energy/budget %s: groups needs at least one group ID", id);
    } else {
      style_fail(lmp, "Compute energy/budget %s: unknown keyword '%s' (allowed: gravity, walls, groups)", id, kw);
    }
  }

  scalar_flag = 1;
  extscalar = 1;
  vector_flag = 1;
  roll_index_ = NFIXED + 3 * static_cast<int>(groupbits_.size());
  size_vector = roll_index_ + NTAIL;
  extvector = 1;
  vector = new double[size_vector];
  local_ = new double[size_vector];
}

ComputeEnergyBudget::~ComputeEnergyBudget()
{
  for (size_t k = 0; k < wall_ids_.size(); k++) delete[] wall_ids_[k];
  delete[] vector;
  delete[] local_;
}

void ComputeEnergyBudget::init()
{
  // The springs are read from the pair style's own state, so the model
  // must be the one whose state they are (linear springs, shear history).
  PairGranProxy *pg = dynamic_cast<PairGranProxy *>(force->pair_match("gran", 0));
  if (!pg)
    style_fail(lmp, "Compute energy/budget %s: needs pair_style gran model hooke/stiffness tangential history", id);
  if (!pg->contact_match("normal", "hooke/stiffness") || !pg->contact_match("tangential", "history"))
    style_fail(lmp, "Compute energy/budget %s: the pair style is not gran model hooke/stiffness tangential "
               "history (the springs it reads would not be the stored energy)", id);
  pair_ = pg;
  // The tangential model registers its three shear values without a name
  // lookup (get_history_offset does not know them); they come first, before
  // any value of a fix. A rolling model adds its torque, the next three (the
  // models register in the order normal, cohesion, tangential, rolling:
  // contact_models.h). Other layouts are refused.
  std::string who = std::string("Compute energy/budget ") + id;
  roll_model_ = check_rolling_model(lmp, who.c_str(), &mu_r_);
  const bool rolling = roll_model_ != EnergyBudget::ROLLING_NONE;
  // pair gran/lean's plastic contacts keep their largest overlap after
  // the shear values (and are refused with a rolling model)
  lean_ = dynamic_cast<PairGranLean *>(pg);
  plastic_offset_ = lean_ ? lean_->plastic_offset() : -1;
  if (pg->dnum_pair() != (rolling ? 6 : 3) + (plastic_offset_ >= 0 ? 1 : 0))
    style_fail(lmp, "Compute energy/budget %s: the pair style keeps %d contact-history values per contact; "
               "only the 3 of tangential history (and 3 more with rolling_friction epsd2 or epsd) are "
               "supported (no cohesion or computeElasticPotential with history)", id, pg->dnum_pair());
  shear_offset_ = 0;
  roll_offset_ = rolling ? 3 : -1;

  const int nt = atom->ntypes;
  Fix *fkn = modify->find_fix_property("kn", "property/global", "peratomtypepair", nt, nt, style, false);
  Fix *fkt = modify->find_fix_property("kt", "property/global", "peratomtypepair", nt, nt, style, false);
  if (!fkn || !fkt)
    style_fail(lmp, "Compute energy/budget %s: no 'fix property/global kn/kt peratomtypepair %d ...' "
               "(the stiffnesses of hooke/stiffness)", id, nt);
  kn_ = static_cast<FixPropertyGlobal *>(fkn)->get_array();
  kt_ = static_cast<FixPropertyGlobal *>(fkt)->get_array();

  walls_.clear();
  wall_hist_.clear();
  for (size_t k = 0; k < wall_ids_.size(); k++) {
    const int ifix = modify->find_fix(wall_ids_[k]);
    if (ifix < 0)
      style_fail(lmp, "Compute energy/budget %s: walls: no fix with ID '%s'", id, wall_ids_[k]);
    FixWallGran *w = dynamic_cast<FixWallGran *>(modify->fix[ifix]);
    if (!w)
      style_fail(lmp, "Compute energy/budget %s: walls: fix '%s' is of style %s, not wall/gran", id,
                 wall_ids_[k], modify->fix[ifix]->style);
    if (w->is_mesh_wall() || !w->primitiveWall())
      style_fail(lmp, "Compute energy/budget %s: walls: fix '%s' is a mesh wall; only primitive walls "
                 "(planes, cylinders) are supported", id, wall_ids_[k]);
    if (!w->store_force() || !w->fix_wallforce())
      style_fail(lmp, "Compute energy/budget %s: walls: fix '%s' needs store_force yes", id, wall_ids_[k]);
    if (!w->contact_match("normal", "hooke/stiffness") || !w->contact_match("tangential", "history"))
      style_fail(lmp, "Compute energy/budget %s: walls: fix '%s' is not model hooke/stiffness tangential history",
                 id, wall_ids_[k]);
    const int wt = w->atom_type_wall();
    if (wt < 1 || wt > nt)
      style_fail(lmp, "Compute energy/budget %s: walls: fix '%s' has wall type %d, outside 1..%d", id,
                 wall_ids_[k], wt, nt);
    // the walls roll as the spheres do, or the rolling energy is not the
    // stored one; a primitive wall keeps its history in property/atom
    // history_<wall ID>, same layout as the pair's
    if (EnergyBudget::rolling_model_of(w) != roll_model_)
      style_fail(lmp, "Compute energy/budget %s: walls: the rolling friction of fix '%s' is not the pair "
                 "style's: give the walls the pair's contact model", id, wall_ids_[k]);
    FixPropertyAtom *hist = NULL;
    if (rolling) {
      const std::string hname = std::string("history_") + wall_ids_[k];
      hist = static_cast<FixPropertyAtom *>(modify->find_fix_property(hname.c_str(), "property/atom", "vector",
                                                                        0, 0, style, false));
      if (!hist || w->dnum() != 6)
        style_fail(lmp, "Compute energy/budget %s: walls: fix '%s' keeps no rolling history where expected "
                   "(property/atom %s with 6 values)", id, wall_ids_[k], hname.c_str());
    }
    walls_.push_back(w);
    wall_hist_.push_back(hist);
  }
}

void ComputeEnergyBudget::sum_contacts(double *e)
{
  NeighList *list = pair_->list;
  NeighList *hist = pair_->listgranhistory;
  if (!list || !hist) return;
  const int dnum = pair_->dnum();
  double **x = atom->x;
  const double *radius = atom->radius;
  const int *type = atom->type;
  const int *mask = atom->mask;
  const int *tag = atom->tag;
  const int nlocal = atom->nlocal;
  double en = 0.0, et = 0.0, er = 0.0;
  for (int ii = 0; ii < list->inum; ii++) {
    const int i = list->ilist[ii];
    if (!(mask[i] & groupbit)) continue;
    const int *jlist = list->firstneigh[i];
    const double *h = hist->firstdouble[i];
    const int jnum = list->numneigh[i];
    for (int jj = 0; jj < jnum; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      if (!(mask[j] & groupbit)) continue;
      const double dx = x[i][0] - x[j][0];
      const double dy = x[i][1] - x[j][1];
      const double dz = x[i][2] - x[j][2];
      const double rsq = dx * dx + dy * dy + dz * dz;
      const double radsum = radius[i] + radius[j];
      // touching as the pair style decides it (pair_gran_base.h)
      if (rsq >= radsum * radsum) continue;
      if (!EnergyBudget::counts_here(j >= nlocal, tag[i], tag[j])) continue;
      const int ti = type[i] - 1, tj = type[j] - 1;
      const double delta = radsum - sqrt(rsq);
      const double ratio = plastic_offset_ >= 0 ? lean_->unloading_ratio(type[i], type[j]) : 1.0;
      if (ratio > 1.0) {
        const double dm = h[dnum * jj + plastic_offset_];
        en += rockshed::plastic_normal_energy(kn_[ti][tj], ratio, delta, delta > dm ? delta : dm);
      } else {
        en += EnergyBudget::normal_energy(kn_[ti][tj], delta);
      }
      et += EnergyBudget::tangential_energy(kt_[ti][tj], &h[dnum * jj + shear_offset_]);
      if (roll_offset_ >= 0) {
        const double reff = radius[i] * radius[j] / radsum;
        const double mur = mu_r_ ? mu_r_[ti][tj] : 0.0;
        er += EnergyBudget::rolling_energy(
            EnergyBudget::rolling_stiffness(roll_model_, kn_[ti][tj], kt_[ti][tj], mur, reff),
            &h[dnum * jj + roll_offset_]);
      }
    }
  }
  e[E_NORMAL] += en;
  e[E_TANGENTIAL] += et;
  e[roll_index_ + E_ROLL] += er;
}

void ComputeEnergyBudget::sum_walls(double *e)
{
  double **x = atom->x;
  double *radius = atom->radius;
  const int *type = atom->type;
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  for (size_t k = 0; k < walls_.size(); k++) {
    FixWallGran *w = walls_[k];
    double **f = w->fix_wallforce()->array_atom;
    PrimitiveWall *pw = w->primitiveWall();
    const int wt = w->atom_type_wall() - 1;
    double **hist = wall_hist_[k] ? wall_hist_[k]->array_atom : NULL;
    double en = 0.0, et = 0.0, er = 0.0;
    for (int i = 0; i < nlocal; i++) {
      if (!(mask[i] & groupbit)) continue;
      const double *fi = f[i];
      if (fi[0] == 0.0 && fi[1] == 0.0 && fi[2] == 0.0) continue;
      // the wall normal at this sphere: the direction to its closest wall point
      double d[3] = {0.0, 0.0, 0.0};
      pw->resolveContact(x[i], radius[i], d);
      const double len = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      if (len == 0.0) continue;
      const double n[3] = {d[0] / len, d[1] / len, d[2] / len};
      double a, b;
      EnergyBudget::wall_energy(fi, n, kn_[type[i] - 1][wt], kt_[type[i] - 1][wt], a, b);
      en += a;
      et += b;
      if (hist) {
        const int ti = type[i] - 1;
        const double kr = EnergyBudget::rolling_stiffness(roll_model_, kn_[ti][wt], kt_[ti][wt],
                                                          mu_r_ ? mu_r_[ti][wt] : 0.0, radius[i]);
        er += EnergyBudget::rolling_energy(kr, &hist[i][roll_offset_]);
      }
    }
    e[E_WALL_NORMAL] += en;
    e[E_WALL_TANGENTIAL] += et;
    e[roll_index_ + E_WALL_ROLL] += er;
  }
}

void ComputeEnergyBudget::sum_atoms(double *e)
{
  double **x = atom->x;
  double **v = atom->v;
  double **omega = atom->omega;
  const double *radius = atom->radius;
  const double *rmass = atom->rmass;
  const int *mask = atom->mask;
  const tagint *image = atom->image;
  const int nlocal = atom->nlocal;
  const int ng = static_cast<int>(groupbits_.size());
  for (int i = 0; i < nlocal; i++) {
    const bool in_all = (mask[i] & groupbit) != 0;
    bool in_any = in_all;
    for (int k = 0; k < ng && !in_any; k++) in_any = (mask[i] & groupbits_[k]) != 0;
    if (!in_any) continue;
    double kt, kr, xu[3];
    EnergyBudget::sphere_kinetic(rmass[i], radius[i], v[i], omega[i], kt, kr);
    domain->unmap(x[i], image[i], xu);
    const double pe = rmass[i] * g_ * xu[2];
    if (in_all) {
      e[KE_TRANS] += kt;
      e[KE_ROT] += kr;
      e[PE] += pe;
    }
    for (int k = 0; k < ng; k++) {
      if (!(mask[i] & groupbits_[k])) continue;
      e[NFIXED + 3 * k] += kt;
      e[NFIXED + 3 * k + 1] += kr;
      e[NFIXED + 3 * k + 2] += pe;
    }
  }
}

void ComputeEnergyBudget::compute_vector()
{
  invoked_vector = update->ntimestep;
  for (int k = 0; k < size_vector; k++) local_[k] = 0.0;
  sum_contacts(local_);
  sum_walls(local_);
  sum_atoms(local_);
  local_[roll_index_ + E_PLASTIC] = plastic_offset_ >= 0 ? lean_->plastic_work() : 0.0;
  MPI_Allreduce(local_, vector, size_vector, MPI_DOUBLE, MPI_SUM, world);
}

double ComputeEnergyBudget::compute_scalar()
{
  invoked_scalar = update->ntimestep;
  // Reuse the vector only if it was evaluated in this round of evaluations
  // (invoked_flag, cleared by Modify::clearstep_compute before each round):
  // within one step `velocity` or `set` between two runs change the state.
  if (!(invoked_flag & INVOKED_VECTOR) || invoked_vector != update->ntimestep) {
    compute_vector();
    invoked_flag |= INVOKED_VECTOR;
  }
  scalar = 0.0;
  for (int k = 0; k < NFIXED; k++) scalar += vector[k];
  scalar += vector[roll_index_ + E_ROLL] + vector[roll_index_ + E_WALL_ROLL];
  return scalar;
}
