/* ----------------------------------------------------------------------
   fix wall/gran/lean (docs/fix_wall_gran_lean.md).

   The kernel repeats what LIGGGHTS 3.8 computes for a primitive wall with
   hooke/stiffness and tangential history (fix_wall_gran.cpp
   post_force_primitive, fix_wall_gran_base.h Granular::compute_force,
   surface_model_default.h, normal_model_hooke_stiffness.h,
   tangential_model_history.h) operation for operation, so that a test can
   ask for bit-identical forces, torques, stored wall forces and shear
   histories (tests/scene/test_wall_gran_lean.py). The stock code resets its
   force structures to 0 and adds to them; the kernel starts from 0.0 too,
   as 0.0 + x is not x when x is -0. A wall velocity of 0 subtracted and an
   area ratio of 1 multiplied are left out: x - 0 = x and 1 x = x exactly.
------------------------------------------------------------------------- */

#include "fix_wall_gran_lean.h"
#include "tangential_history.h"

#include <cmath>
#include <cstring>

#include "atom.h"
#include "comm.h"
#include "fix_property_atom.h"
#include "fix_property_global.h"
#include "force.h"
#include "modify.h"
#include "neighbor.h"
#include "primitive_wall.h"
#include "style_error.h"
#include "update.h"

using namespace LAMMPS_NS;

namespace {

// The model's words the lean kernel computes, before the wall's keywords
// and after them (the settings), with the value it assumes. Any other:
// the stock code.
struct Word {
  const char *key, *value;
};
const Word kModelWords[] = {
    {"model", "hooke/stiffness"}, {"tangential", "history"}, {"cohesion", "off"},
    {"rolling_friction", "off"},  {"surface", "default"},
};
const Word kSettingWords[] = {
    {"tangential_damping", "on"}, {"limitForce", "off"}, {"absolute_damping", "off"},
};

template <size_t N>
int word_index(const Word (&words)[N], const char *key)
{
  for (size_t k = 0; k < N; k++)
    if (strcmp(key, words[k].key) == 0) return static_cast<int>(k);
  return -1;
}

std::string quoted(char **arg, int k, int n, int narg)
{
  std::string s = "'";
  for (int m = k; m < k + n && m < narg; m++) s += (m > k ? " " : "") + std::string(arg[m]);
  return s + "'";
}

}  // namespace

FixWallGranLean::FixWallGranLean(LAMMPS *lmp, int narg, char **arg) : FixWallGran(lmp, narg, arg), lean_(false), stored_known_(false)
{
  // FixWallGran has parsed and checked the arguments; iarg_ is where its
  // model settings begin. Before: the model's words, then the wall's.
  bool model = false, tangential = false;
  int k = 3;
  for (; k < narg && args_reason_.empty(); k += 2) {
    const int w = word_index(kModelWords, arg[k]);
    if (w < 0) break;
    if (k + 1 >= narg || strcmp(arg[k + 1], kModelWords[w].value) != 0)
      args_reason_ = "the model's words " + quoted(arg, k, 2, narg);
    model = model || w == 0;
    tangential = tangential || w == 1;
  }
  if (args_reason_.empty() && !(model && tangential))
    args_reason_ = "no 'model hooke/stiffness tangential history'";
  while (args_reason_.empty() && k < iarg_) {
    if (strcmp(arg[k], "primitive") == 0 && k + 4 < narg) {
      const char *wall = arg[k + 3];
      if (strcmp(wall, "xplane") != 0 && strcmp(wall, "yplane") != 0 && strcmp(wall, "zplane") != 0)
        args_reason_ = "a primitive " + std::string(wall) + ", not a plane";
      k += 5;
    } else if (strcmp(arg[k], "store_force") == 0) {
      k += 2;
    } else {
      args_reason_ = "the wall's word '" + std::string(arg[k]) + "'";
    }
  }
  for (k = iarg_; k < narg && args_reason_.empty(); k += 2) {
    const int w = word_index(kSettingWords, arg[k]);
    if (w < 0 || k + 1 >= narg || strcmp(arg[k + 1], kSettingWords[w].value) != 0)
      args_reason_ = "the model's words " + quoted(arg, k, 2, narg);
  }
}

void FixWallGranLean::init()
{
  FixWallGran::init();

  // What holds for the whole run; what may change from step to step is
  // checked at each call (lean_this_call).
  run_reason_.clear();
  if (!args_reason_.empty())
    {}  // the arguments say it already
  else if (meshwall_ != 0 || !primitiveWall_)
    run_reason_ = "not a primitive wall";
  else if (dnum_ != 3 || !fix_history_primitive_)
    run_reason_ = "the model keeps other contact history than the 3 shear values";
  else if (!atom->sphere_flag || !atom->rmass || !atom->radius || atom->superquadric_flag || atom->shapetype_flag)
    run_reason_ = "atoms that are not plain spheres with per-atom mass";
  else if (force->cg_active())
    run_reason_ = "coarse graining";
  else if (fix_rigid_)
    run_reason_ = "a fix rigid (the contact's mass is the body's)";
  else if (fix_sum_normal_force_)
    run_reason_ = "a sum of normal forces (property/atom sum_normal_force_)";
  else if (strcmp(update->integrate_style, "verlet") != 0)
    run_reason_ = std::string("run_style ") + update->integrate_style;

  if (args_reason_.empty() && run_reason_.empty()) {
    const int nt = atom->ntypes;
    const int jt = atom_type_wall_;
    const char *names[] = {"kn", "kt", "gamman", "gammat", "coefficientFriction"};
    std::vector<double> *tables[] = {&kn_, &kt_, &gn_, &gt_, &mu_};
    for (int p = 0; p < 5 && run_reason_.empty(); p++) {
      Fix *fp = modify->find_fix_property(names[p], "property/global", "peratomtypepair", nt, nt,
                                          "fix wall/gran/lean", false);
      if (!fp) {
        run_reason_ = std::string("no fix property/global ") + names[p] + " peratomtypepair";
        break;
      }
      FixPropertyGlobal *g = static_cast<FixPropertyGlobal *>(fp);
      tables[p]->assign(nt + 1, 0.0);
      for (int i = 1; i <= nt; i++) (*tables[p])[i] = g->compute_array(i - 1, jt - 1);
    }
    // the model converts its stiffnesses from pressure units at each
    // contact; once per run gives the same quotients
    for (size_t i = 0; i < kn_.size(); i++) {
      kn_[i] /= force->nktv2p;
      kt_[i] /= force->nktv2p;
    }
  }
  const std::string why = stock_reason();
  lean_ = why.empty();
  const std::string line = lean_ ? std::string("fix wall/gran/lean ") + id +
                                       ": the lean kernel (plane, hooke/stiffness, tangential history)"
                                 : std::string("fix wall/gran/lean ") + id + ": the stock code of fix wall/gran (" +
                                       why + ")";
  if (line != said_ && comm->me == 0) {
    if (screen) fprintf(screen, "%s\n", line.c_str());
    if (logfile) fprintf(logfile, "%s\n", line.c_str());
  }
  said_ = line;
}

bool FixWallGranLean::lean_this_call() const
{
  // compute wall/gran/local's pass (computeflag off, addflag on), heat
  // transfer, multicontact data and a contact distance above the touch
  // (the stock code then calls the "close" hooks): the stock code does them
  return lean_ && computeflag_ && !addflag_ && !heattransfer_flag_ && !fix_store_multicontact_data_ &&
         neighbor->contactDistanceFactor == 1.0;
}

// With store_force yes the stock pass sets the stored force of every local
// sphere to 0 before the contacts, five walls x every sphere x every step,
// although only the spheres that touched the wall at the last step hold
// one. Between two neighbour builds the spheres keep their places in the
// arrays, so resetting those the last lean call wrote gives the same
// stored forces; after a build (spheres sorted, exchanged), at a setup, or
// when the stock code wrote them, the stock reset runs.
void FixWallGranLean::post_force_wall(int vflag)
{
  const bool sparse = stored_known_ && lean_this_call() && store_force_ && !store_force_contact_ &&
                      !store_force_contact_stress_ && !update->setupflag && neighbor->ago != 0 &&
                      atom->nlocal == nlocal_;
  if (!sparse) {
    FixWallGran::post_force_wall(vflag);
    return;
  }
  // what the stock pass sets before the contacts (init: spheres with
  // per-atom radius and mass, no fix rigid, no mesh)
  x_ = atom->x;
  f_ = atom->f;
  radius_ = atom->radius;
  rmass_ = atom->rmass;
  wallforce_ = fix_wallforce_->array_atom;
  cutneighmax_ = neighbor->cutneighmax;
  for (size_t k = 0; k < stored_.size(); k++) {
    double *const w = wallforce_[stored_[k]];
    w[0] = w[1] = w[2] = 0.0;
  }
  post_force_primitive(vflag);
}

void FixWallGranLean::post_force_primitive(int vflag)
{
  if (!lean_this_call()) {
    stored_known_ = false;
    FixWallGran::post_force_primitive(vflag);
    return;
  }
  lean_kernel();
}

void FixWallGranLean::lean_kernel()
{
  const int *const mask = atom->mask;
  double **const v = atom->v;
  double **const omega = atom->omega;
  double **const torque = atom->torque;
  const int *const type = atom->type;
  double **const hist = fix_history_primitive_->array_atom;
  double **const wallforce = store_force_ ? fix_wallforce_->array_atom : NULL;
  const bool update_history = shearupdate_ != 0;  // computeflag_: lean_this_call
  const double dt = update->dt;
  const double cut = cutneighmax_;

  stored_.clear();
  int *neighbors;
  const int nneigh = primitiveWall_->getNeighbors(neighbors);
  for (int n = 0; n < nneigh; n++) {
    const int i = neighbors[n];
    if (!(mask[i] & groupbit)) continue;
    const double radi = radius_[i];
    double delta[3] = {0.0, 0.0, 0.0};
    // the wall's gap (negative: overlap) and the vector to it
    const double gap = primitiveWall_->resolveContact(x_[i], radi, delta);
    if (gap > cut) continue;  // as the stock code: the history is kept
    double *const shear = hist[i];
    if (!(gap <= 0)) {
      shear[0] = shear[1] = shear[2] = 0.0;
      continue;
    }

    // geometry as Granular::compute_force sets it up: the overlap passed
    // in, the distance to the wall, the normal from the wall to the sphere
    const double overlap = -gap;
    const double dx = -delta[0], dy = -delta[1], dz = -delta[2];
    const double r = radi - overlap;
    const double rinv = 1.0 / r;
    const double enx = dx * rinv, eny = dy * rinv, enz = dz * rinv;
    const double meff = rmass_[i];
    const int itype = type[i];

    // kinematics (surface model "default", a wall at rest)
    const double vr1 = v[i][0], vr2 = v[i][1], vr3 = v[i][2];
    const double vn = vr1 * enx + vr2 * eny + vr3 * enz;
    const double vt1 = vr1 - vn * enx;
    const double vt2 = vr2 - vn * eny;
    const double vt3 = vr3 - vn * enz;
    const double deltan = radi - r;           // the surface model's, which the springs use
    const double cr = radi - 0.5 * overlap;   // the contact radius, from the overlap passed in
    const double wr1 = cr * omega[i][0] * rinv;
    const double wr2 = cr * omega[i][1] * rinv;
    const double wr3 = cr * omega[i][2] * rinv;
    const double vtr1 = vt1 - (dz * wr2 - dy * wr3);
    const double vtr2 = vt2 - (dx * wr3 - dz * wr1);
    const double vtr3 = vt3 - (dy * wr1 - dx * wr2);

    // normal force (hooke/stiffness)
    const double kt = kt_[itype];
    const double Fn = -(meff * gn_[itype]) * vn + kn_[itype] * deltan;

    // tangential force (history): shear displacement, Coulomb limit
    double Ft1, Ft2, Ft3;
    rockshed::tangential_history(shear, update_history, dt, vtr1, vtr2, vtr3, enx, eny, enz, kt, gt_[itype],
                                 meff, mu_[itype], Fn, Ft1, Ft2, Ft3);
    const double tor1 = eny * Ft3 - enz * Ft2;
    const double tor2 = enz * Ft1 - enx * Ft3;
    const double tor3 = enx * Ft2 - eny * Ft1;

    // the stock force structure: reset to 0, the normal then the
    // tangential force added; the torque likewise
    const double F1 = (0.0 + Fn * enx) + Ft1;
    const double F2 = (0.0 + Fn * eny) + Ft2;
    const double F3 = (0.0 + Fn * enz) + Ft3;
    double *const f = f_[i];
    const double f_old[3] = {f[0], f[1], f[2]};
    f[0] += F1;
    f[1] += F2;
    f[2] += F3;
    torque[i][0] += 0.0 + -cr * tor1;
    torque[i][1] += 0.0 + -cr * tor2;
    torque[i][2] += 0.0 + -cr * tor3;
    // the stored wall force is what the atom's force gained, as the stock
    // code books it (not F itself: the two differ in the last bits)
    if (wallforce) {
      stored_.push_back(i);
#ifndef FIX_WALL_GRAN_LEAN_MUTANT
      wallforce[i][0] += f[0] - f_old[0];
      wallforce[i][1] += f[1] - f_old[1];
      wallforce[i][2] += f[2] - f_old[2];
#else
      // the negative control of tests/scene/test_wall_gran_lean.py
      wallforce[i][0] += F1;
      wallforce[i][1] += F2;
      wallforce[i][2] += F3;
#endif
    }
  }
  stored_known_ = wallforce != NULL;
}
