/* ----------------------------------------------------------------------
   pair gran/lean (docs/pair_gran_lean.md).

   The kernel repeats the stock kernel's arithmetic for hooke/stiffness with
   tangential history (LIGGGHTS 3.8: pair_gran_base.h, surface_model_default.h,
   normal_model_hooke_stiffness.h, tangential_model_history.h) operation for
   operation, so that a test can ask for bit-identical forces, torques and
   shear histories (tests/scene/test_pair_gran_lean.py). Where the stock code
   adds a zero (a structure reset to 0 and then added to), the zero is left
   out: x + 0 = x and 1 * x = x exactly, for every x but the sign of a zero.
------------------------------------------------------------------------- */

#include "pair_gran_lean.h"
#include "plastic_normal.h"
#include "tangential_history.h"

#include <cmath>
#include <cstdio>
#include <cstring>

#include "atom.h"
#include "comm.h"
#include "contact_model_constants.h"
#include "fix_property_global.h"
#include "force.h"
#include "modify.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "style_error.h"
#include "update.h"

using namespace LAMMPS_NS;

namespace {

// The arguments of the model the lean kernel computes, and the options
// whose value it assumes (their defaults). Any other word: the stock kernel.
struct Word {
  const char *key, *value;
};
const Word kLeanWords[] = {
    {"model", "hooke/stiffness"}, {"tangential", "history"},     {"cohesion", "off"},
    {"rolling_friction", "off"},  {"surface", "default"},        {"tangential_damping", "on"},
    {"limitForce", "off"},        {"absolute_damping", "off"},
};

bool lean_word(const char *key, const char *value)
{
  for (const Word &w : kLeanWords)
    if (strcmp(key, w.key) == 0) return strcmp(value, w.value) == 0;
  return false;
}

}  // namespace

PairGranLean::PairGranLean(LAMMPS *lmp) :
  PairGranProxy(lmp), plastic_offset_(-1), plastic_work_(0.0), warned_cpl_(false), lean_(false), ntp_(0), tally_wanted_(false),
  tally_step_(-1), tally_et_(0.0)
{
}

void PairGranLean::settings(int narg, char **arg)
{
  PairGranProxy::settings(narg, arg);  // parses and checks them, as pair_style gran does
  // LIGGGHTS' contact-history fix finds the granular pair style by the exact
  // name "gran" (FixContactHistory::init), so the style goes by that name
  // once created; a restart file then names pair_style gran, which stock
  // LIGGGHTS reads
  if (strcmp(force->pair_style, "gran") != 0) {
    delete[] force->pair_style;
    force->pair_style = new char[5];
    strcpy(force->pair_style, "gran");
  }
  args_reason_.clear();
  bool model = false, tangential = false;
  for (int k = 0; k < narg && args_reason_.empty(); k += 2) {
    if (k + 1 == narg || !lean_word(arg[k], arg[k + 1])) {
      args_reason_ = std::string("the model's words '") + arg[k] + (k + 1 < narg ? std::string(" ") + arg[k + 1] : "") + "'";
    } else {
      model = model || strcmp(arg[k], "model") == 0;
      tangential = tangential || strcmp(arg[k], "tangential") == 0;
    }
  }
  if (args_reason_.empty() && !(model && tangential))
    args_reason_ = "no 'model hooke/stiffness tangential history'";

  // Plastic contacts: their largest overlap is one more contact-history
  // value, registered here as the models register theirs, so that it moves
  // with the contact between steps, ranks and restarts. Only the lean
  // kernel applies them: a model it does not run is refused.
  plastic_offset_ = -1;
  if (modify->find_fix_property("unloadingStiffnessRatio", "property/global", "peratomtypepair", 0, 0,
                                "pair gran/lean", false)) {
    if (!args_reason_.empty())
      style_fail(lmp, "Pair gran/lean: plastic contacts (fix property/global unloadingStiffnessRatio) need the lean "
                 "kernel, and the pair style's arguments name what it does not compute (%s): only 'model "
                 "hooke/stiffness tangential history' without rolling friction or cohesion",
                 args_reason_.c_str());
    plastic_offset_ = add_history_value("plasticMaxOverlap", "0");
  }
}

void PairGranLean::init_style()
{
  PairGranProxy::init_style();
  // a fix that reads the tally asks for it again in its own init, which
  // comes after this one (LAMMPS::init: the force field, then the fixes)
  tally_wanted_ = false;
  tally_step_ = -1;

  // What holds for the whole run; what may change from step to step is
  // checked at each call (lean_this_call).
  run_reason_.clear();
  if (!args_reason_.empty())
    {}  // the arguments say it already
  else if (!is_history() || dnum_pair() != 3 + (plastic_offset_ >= 0 ? 1 : 0))
    run_reason_ = "the model keeps other contact history than the 3 shear values (elastic or dissipated energy)";
  else if (!atom->sphere_flag || !atom->rmass || atom->superquadric_flag || atom->shapetype_flag)
    run_reason_ = "atoms that are not plain spheres with per-atom mass";
  else if (force->cg_active())
    run_reason_ = "coarse graining";
  else if (modify->n_fixes_style("insert/stream/predefined") > 0)
    run_reason_ = "fix insert/stream/predefined";
  else if (modify->n_fixes_style("relax/contacts") > 0)
    run_reason_ = "fix relax/contacts";

  if (args_reason_.empty() && run_reason_.empty()) {
    const int nt = atom->ntypes;
    ntp_ = nt + 1;
    const char *names[] = {"kn", "kt", "gamman", "gammat", "coefficientFriction"};
    std::vector<double> *tables[] = {&kn_, &kt_, &gn_, &gt_, &mu_};
    for (int p = 0; p < 5 && run_reason_.empty(); p++) {
      Fix *fp = modify->find_fix_property(names[p], "property/global", "peratomtypepair", nt, nt, "pair gran/lean",
                                          false);
      if (!fp) {
        run_reason_ = std::string("no fix property/global ") + names[p] + " peratomtypepair";
        break;
      }
      FixPropertyGlobal *g = static_cast<FixPropertyGlobal *>(fp);
      tables[p]->assign(ntp_ * ntp_, 0.0);
      for (int i = 1; i <= nt; i++)
        for (int j = 1; j <= nt; j++) (*tables[p])[i * ntp_ + j] = g->compute_array(i - 1, j - 1);
    }
    // the model converts its stiffnesses from pressure units at each
    // contact; once per run gives the same quotients
    for (size_t k = 0; k < kn_.size(); k++) {
      kn_[k] /= force->nktv2p;
      kt_[k] /= force->nktv2p;
    }
  }
  const std::string why = stock_reason();
  lean_ = why.empty();
  if (plastic_offset_ >= 0) {
    if (!lean_)
      style_fail(lmp, "Pair gran/lean: plastic contacts (fix property/global unloadingStiffnessRatio) need the lean "
                 "kernel, which cannot run here: %s", why.c_str());
    const int nt = atom->ntypes;
    Fix *fr = modify->find_fix_property("unloadingStiffnessRatio", "property/global", "peratomtypepair", nt, nt,
                                        "pair gran/lean", false);
    if (!fr)
      style_fail(lmp, "Pair gran/lean: fix property/global unloadingStiffnessRatio must be peratomtypepair %d "
                 "(one ratio k2/kn per pair of the %d atom types)", nt, nt);
    ratio_.assign(ntp_ * ntp_, 1.0);
    for (int i = 1; i <= nt; i++)
      for (int j = 1; j <= nt; j++) {
        const double r = static_cast<FixPropertyGlobal *>(fr)->compute_array(i - 1, j - 1);
        if (!(r >= 1.0 && r <= 1e3))
          style_fail(lmp, "Pair gran/lean: unloadingStiffnessRatio of types %d and %d is %g; allowed: 1 "
                     "(elastic) to 1000 (the unloading stiffness k2 = ratio x kn)", i, j, r);
        ratio_[i * ntp_ + j] = r;
      }
  }
  std::string line = lean_ ? "pair gran/lean: the lean kernel (hooke/stiffness, tangential history)"
                           : "pair gran/lean: the stock kernel of pair gran (" + why + ")";
  if (plastic_offset_ >= 0) {
    double rmax = 1.0;
    for (size_t k = 0; k < ratio_.size(); k++) rmax = ratio_[k] > rmax ? ratio_[k] : rmax;
    char buf[128];
    snprintf(buf, sizeof buf, ", plastic contacts: unloading stiffness up to %g x kn", rmax);
    line += buf;
  }
  if (line != said_ && comm->me == 0) {
    if (screen) fprintf(screen, "%s\n", line.c_str());
    if (logfile) fprintf(logfile, "%s\n", line.c_str());
  }
  said_ = line;
}

bool PairGranLean::lean_this_call(int eflag, int vflag, int addflag) const
{
  // energy and virial tallies, a pair/gran/local invocation, a setup with
  // computeflag off, per-contact storage, rigid bodies, frozen atoms and
  // a contact distance above the touch, no shear history list (yet): the
  // stock kernel does them
  return lean_ && !eflag && !vflag && !(addflag && cpl()) && computeflag_ && !store_contact_forces_ &&
         !store_contact_forces_stress_ && !store_multicontact_data_ && !fix_sum_normal_force_ && !fix_rigid &&
         freeze_group_bit_ == 0 && neighbor->contactDistanceFactor == 1.0 && listgranhistory &&
         listgranhistory->firstdouble;
}

void PairGranLean::compute_force(int eflag, int vflag, int addflag)
{
  tally_step_ = -1;  // until a lean call fills it again
  if (plastic_offset_ >= 0 && addflag && cpl() && !computeflag_ && !eflag && !vflag) {
    // compute pair/gran/local: it lists what the stock kernel computes,
    // the elastic force kn delta (a plastic contact's is less on unloading)
    if (!warned_cpl_)
      style_warn(lmp, "pair gran/lean: compute pair/gran/local lists the elastic normal force kn x overlap of "
                 "plastic contacts, not their force (docs/pair_gran_lean.md)");
    warned_cpl_ = true;
    PairGranProxy::compute_force(eflag, vflag, addflag);
    return;
  }
  // plastic contacts tally the virial (compute pressure: the triaxial
  // test's stresses) in the lean kernel itself, as the stock kernel does
  // for its forces (ev_tally_xyz of each contact's force, zero energy)
  const bool ev_plastic = plastic_offset_ >= 0 && (eflag || vflag);
  if (!lean_this_call(ev_plastic ? 0 : eflag, ev_plastic ? 0 : vflag, addflag)) {
    if (plastic_offset_ >= 0)
      style_fail(lmp, "Pair gran/lean: plastic contacts need the lean kernel, which cannot run for this force "
                 "computation (a fix rigid or freeze, stored per-contact forces or a contact distance factor "
                 "other than 1; docs/pair_gran_lean.md, Restrictions)");
    PairGranProxy::compute_force(eflag, vflag, addflag);
    return;
  }
  if (ev_plastic)
    ev_setup(eflag, vflag);
  else
    evflag = vflag_fdotr = 0;
  // the tally holds local spheres only: with newton on a ghost's share
  // would come back by reverse communication, which the tally has not
  if (tally_wanted_ && !force->newton_pair) {
    const int nlocal = atom->nlocal;
    tally_.assign(6 * static_cast<size_t>(nlocal), 0.0);
    tally_et_ = 0.0;
    if (plastic_offset_ >= 0)
      lean_kernel<true, true>();
    else
      lean_kernel<true, false>();
    tally_step_ = update->ntimestep;
  } else {
    if (plastic_offset_ >= 0)
      lean_kernel<false, true>();
    else
      lean_kernel<false, false>();
  }
}

// PLASTIC: with plastic contacts (plastic_offset_ >= 0); a template
// argument, so that the seed's elastic kernel has no test of it per contact
template <bool TALLY, bool PLASTIC>
void PairGranLean::lean_kernel()
{
  // the per-atom arrays are contiguous (LAMMPS' memory->create): flat
  // indexing saves the row pointer's load per neighbour
  const double *const x = atom->x[0];
  const double *const v = atom->v[0];
  double *const f = atom->f[0];
  const double *const omega = atom->omega[0];
  double *const torque = atom->torque[0];
  const double *const radius = atom->radius;
  const double *const rmass = atom->rmass;
  const int *const type = atom->type;
  const int nlocal = atom->nlocal;
  const bool newton_pair = force->newton_pair;
  const bool update_history = shearupdate_ != 0;
  const int *const tag = atom->tag;
  double *const tally = TALLY ? tally_.data() : NULL;
  double et = 0.0;
  const double dt = update->dt;
  const int dnum = this->dnum();

  const int inum = list->inum;
  const int *const ilist = list->ilist;
  const int *const numneigh = list->numneigh;
  int **const firstneigh = list->firstneigh;
  int **const first_flag = listgranhistory->firstneigh;  // lean_this_call: the list is there
  double **const first_hist = listgranhistory->firstdouble;
  const int touch = LIGGGHTS::ContactModels::CONTACT_NORMAL_MODEL |
                    LIGGGHTS::ContactModels::CONTACT_TANGENTIAL_MODEL;
  const int hoff = plastic_offset_;
  double wp = 0.0;                    // plastic work of this call

  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    const double xi = x[3 * i], yi = x[3 * i + 1], zi = x[3 * i + 2];
    const double radi = radius[i];
    const int itype = type[i];
    int *const flags = first_flag ? first_flag[i] : NULL;
    double *const hist = first_hist[i];
    const int *const jlist = firstneigh[i];
    const int jnum = numneigh[i];

    for (int jj = 0; jj < jnum; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      const double delx = xi - x[3 * j];
      const double dely = yi - x[3 * j + 1];
      const double delz = zi - x[3 * j + 2];
      const double rsq = delx * delx + dely * dely + delz * delz;
      const double radj = radius[j];
      const double radsum = radi + radj;
      // not touching: the stock kernel does nothing either (with a contact
      // distance factor of 1, its "close" branch is never taken)
      if (!(rsq < radsum * radsum)) {
        // apart: a plastic contact that closes again starts anew
        if (PLASTIC && update_history) hist[dnum * jj + hoff] = 0.0;
        continue;
      }

      const double r = sqrt(rsq);
      const double rinv = 1.0 / r;
      const double enx = delx * rinv, eny = dely * rinv, enz = delz * rinv;
      const double mi = rmass[i], mj = rmass[j];
      const double meff = mi * mj / (mi + mj);
      const int jtype = type[j];
      const int tp = itype * ntp_ + jtype;

      // kinematics (surface model "default")
      const double vr1 = v[3 * i] - v[3 * j];
      const double vr2 = v[3 * i + 1] - v[3 * j + 1];
      const double vr3 = v[3 * i + 2] - v[3 * j + 2];
      const double vn = vr1 * enx + vr2 * eny + vr3 * enz;
      const double vt1 = vr1 - vn * enx;
      const double vt2 = vr2 - vn * eny;
      const double vt3 = vr3 - vn * enz;
      const double deltan = radsum - r;
      const double cri = radi - 0.5 * deltan;
      const double crj = radj - 0.5 * deltan;
      const double wr1 = (cri * omega[3 * i] + crj * omega[3 * j]) * rinv;
      const double wr2 = (cri * omega[3 * i + 1] + crj * omega[3 * j + 1]) * rinv;
      const double wr3 = (cri * omega[3 * i + 2] + crj * omega[3 * j + 2]) * rinv;
      const double vtr1 = vt1 - (delz * wr2 - dely * wr3);
      const double vtr2 = vt2 - (delx * wr3 - delz * wr1);
      const double vtr3 = vt3 - (dely * wr1 - delx * wr2);

      if (flags) flags[jj] |= touch;

      // normal force (hooke/stiffness)
      const double kt = kt_[tp];
      double fel = kn_[tp] * deltan;
      if (PLASTIC && ratio_[tp] > 1.0) {
        double *const dm = &hist[dnum * jj + hoff];
        const double dmax = deltan > *dm ? deltan : *dm;
        fel = rockshed::plastic_normal_force(kn_[tp], ratio_[tp], deltan, dmax);
        if (update_history && dmax > *dm) {
          if (j < nlocal || tag[i] > tag[j]) wp += rockshed::plastic_work(kn_[tp], ratio_[tp], *dm, dmax);
          *dm = dmax;
        }
      }
      const double Fn = -(meff * gn_[tp]) * vn + fel;
      const double Fn1 = Fn * enx, Fn2 = Fn * eny, Fn3 = Fn * enz;

      // tangential force (history): shear displacement, Coulomb limit
      double *const shear = &hist[dnum * jj];
      double Ft1, Ft2, Ft3;
      rockshed::tangential_history(shear, update_history, dt, vtr1, vtr2, vtr3, enx, eny, enz, kt, gt_[tp],
                                   meff, mu_[tp], Fn, Ft1, Ft2, Ft3);
      const double tor1 = eny * Ft3 - enz * Ft2;
      const double tor2 = enz * Ft1 - enx * Ft3;
      const double tor3 = enx * Ft2 - eny * Ft1;

      const double F1 = Fn1 + Ft1, F2 = Fn2 + Ft2, F3 = Fn3 + Ft3;
      if (PLASTIC && evflag) ev_tally_xyz(i, j, nlocal, newton_pair, 0.0, 0.0, F1, F2, F3, delx, dely, delz);
      f[3 * i] += F1;
      f[3 * i + 1] += F2;
      f[3 * i + 2] += F3;
      torque[3 * i] += -cri * tor1;
      torque[3 * i + 1] += -cri * tor2;
      torque[3 * i + 2] += -cri * tor3;
      if (newton_pair || j < nlocal) {
        f[3 * j] += -F1;
        f[3 * j + 1] += -F2;
        f[3 * j + 2] += -F3;
        torque[3 * j] += -crj * tor1;
        torque[3 * j + 1] += -crj * tor2;
        torque[3 * j + 2] += -crj * tor3;
      }
      if (TALLY) {
        // the tangential share of what was just applied (newton off here)
        double *const ti = &tally[6 * i];
        ti[0] += Ft1;
        ti[1] += Ft2;
        ti[2] += Ft3;
        ti[3] += -cri * tor1;
        ti[4] += -cri * tor2;
        ti[5] += -cri * tor3;
        if (j < nlocal) {
          double *const tj = &tally[6 * j];
          tj[0] += -Ft1;
          tj[1] += -Ft2;
          tj[2] += -Ft3;
          tj[3] += -crj * tor1;
          tj[4] += -crj * tor2;
          tj[5] += -crj * tor3;
        }
        // as fix slip/work's contact pass sums it, in its order
        if (j < nlocal || tag[i] > tag[j])
          et += 0.5 * kt * (shear[0] * shear[0] + shear[1] * shear[1] + shear[2] * shear[2]);
      }
    }
  }
  if (TALLY) tally_et_ = et;
  if (PLASTIC) plastic_work_ += wp;
}
