/* ----------------------------------------------------------------------
   fix slip/work (docs/fix_slip_work.md)

   fix ID group-ID slip/work [walls W1 W2 ...]

   Global scalar, extensive, J: the slip (Coulomb friction) dissipation at
   the contacts of the spheres of group-ID since the fix's first setup t0,
     D(t) = W(t) - (E_t(t) - E_t(t0)),
   W the work the tangential contact forces and their torques have taken
   from the spheres, E_t the energy of the tangential springs,
   1/2 kt |s|^2 per contact (on a wall this is |F_t|^2 / (2 kt), as
   compute energy/budget has it: F_t = -kt s). A contact that breaks with
   energy in its spring loses it: that energy counts as dissipated.
   Global vector of 2: [1] contacts between spheres, [2] wall contacts.

   W is booked to t, as fix rolling/work books its torques' work: at
   end_of_step the fix adds dt p(t), p the power taken with the on-step
   velocities (the change of kinetic energy that the contact's force and
   torque cause over the two half kicks of velocity Verlet around t), and
   reports the sum less the share of the half kick after t, not done yet.
------------------------------------------------------------------------- */

#include "fix_slip_work.h"

#include <cmath>
#include <cstring>
#include <string>

#include "atom.h"
#include "comm.h"
#include "compute_energy_budget.h"
#include "fix_property_atom.h"
#include "fix_property_global.h"
#include "fix_wall_gran.h"
#include "force.h"
#include "modify.h"
#include "neigh_list.h"
#include "pair_gran.h"
#include "pair_gran_lean.h"
#include "pair_gran_proxy.h"
#include "primitive_wall.h"
#include "style_error.h"
#include "wall_list.h"
#include "update.h"

using namespace LAMMPS_NS;
using namespace FixConst;

namespace {

// FixWallGran keeps whether a primitive wall moves tangentially (keyword
// shear) in a protected member without an accessor; a member pointer
// taken through a derived class reads it (the class is never made).
struct WallPeek : FixWallGran {
  static bool moves(FixWallGran *w) { return w->*(&WallPeek::shear_) != 0; }
};

}  // namespace

FixSlipWork::FixSlipWork(LAMMPS *lmp, int narg, char **arg) :
  Fix(lmp, narg, arg),
  pair_(NULL),
  lean_(NULL),
  ntp_(0),
  started_(false)
{
  who_ = std::string("Fix slip/work ") + id;
  wall_ids_ = WallList::parse(lmp, who_.c_str(), narg, arg, 3, "primitive fix wall/gran ... tangential history");
  scalar_flag = 1;
  extscalar = 1;
  vector_flag = 1;
  size_vector = 2;
  extvector = 1;
  global_freq = 1;
  restart_global = 1;
  nevery = 1;
  for (int k = 0; k < 4; k++) work_[k] = 0.0;
  et0_[0] = et0_[1] = et_[0] = et_[1] = 0.0;
}

FixSlipWork::~FixSlipWork()
{
}

int FixSlipWork::setmask()
{
  return END_OF_STEP;
}

void FixSlipWork::init()
{
  // one force computation per step: the force of the step is the one kept
  if (strcmp(update->integrate_style, "verlet") != 0)
    style_fail(lmp, "Fix slip/work %s: needs run_style verlet (got %s)", id, update->integrate_style);
  PairGranProxy *pg = dynamic_cast<PairGranProxy *>(force->pair_match("gran", 0));
  if (!pg)
    style_fail(lmp, "Fix slip/work %s: needs pair_style gran (or gran/lean) model hooke/stiffness tangential "
               "history", id);
  if (!pg->contact_match("normal", "hooke/stiffness") || !pg->contact_match("tangential", "history"))
    style_fail(lmp, "Fix slip/work %s: pair_style %s: the model must be hooke/stiffness tangential history "
               "(F_t = -kt s with the stiffness kt; other normal or tangential models are not supported)",
               id, force->pair_style);
  // the shear values come first in the history; a rolling model adds 3
  const int roll = EnergyBudget::rolling_model_of(pg);
  // (and pair gran/lean's plastic contacts their largest overlap after them)
  PairGranLean *lean = dynamic_cast<PairGranLean *>(pg);
  const int dnum_walls = roll == EnergyBudget::ROLLING_NONE ? 3 : 6;  // the walls are elastic
  const int dnum = dnum_walls + (lean && lean->plastic_offset() >= 0 ? 1 : 0);
  if (roll < 0 || pg->dnum_pair() != dnum)
    style_fail(lmp, "Fix slip/work %s: pair_style %s keeps %d contact-history values per contact; allowed: "
               "the 3 shear values of tangential history, 3 more of rolling_friction epsd2 or epsd, 1 more of "
               "pair gran/lean's plastic contacts "
               "(no other rolling model, cohesion history or computeElasticPotential)", id, force->pair_style,
               pg->dnum_pair());
  pair_ = pg;
  // pair_style gran/lean tallies the tangential loads per sphere as it
  // applies them: the power is then a pass over the spheres instead of the
  // contacts (accumulate). Only for the whole system: a contact with one
  // sphere outside the group counts for neither, which a tally per sphere
  // cannot tell apart.
  lean_ = igroup == 0 ? dynamic_cast<PairGranLean *>(pg) : NULL;
  if (lean_) lean_->request_tangential_tally();
  const int nt = atom->ntypes;
  Fix *fkt = modify->find_fix_property("kt", "property/global", "peratomtypepair", nt, nt, style, false);
  if (!fkt)
    style_fail(lmp, "Fix slip/work %s: no fix property/global kt peratomtypepair %d (hooke/stiffness)", id, nt);
  // kt in force/distance (hooke/stiffness divides by nktv2p), by
  // [itype * (ntypes + 1) + jtype]
  double const *const *kt = static_cast<FixPropertyGlobal *>(fkt)->get_array();
  ntp_ = nt + 1;
  kt_.assign(static_cast<size_t>(ntp_) * ntp_, 0.0);
  for (int a = 1; a <= nt; a++)
    for (int b = 1; b <= nt; b++) kt_[a * ntp_ + b] = kt[a - 1][b - 1] / force->nktv2p;
  // a tangential dashpot acts beside the spring and is not kept: refused
  // (absolute_damping reads gammat_abs instead)
  const char *gnames[2] = {"gammat", "gammat_abs"};
  for (int g = 0; g < 2; g++) {
    Fix *fg = modify->find_fix_property(gnames[g], "property/global", "peratomtypepair", nt, nt, style, false);
    if (!fg) continue;
    double const *const *gt = static_cast<FixPropertyGlobal *>(fg)->get_array();
    for (int a = 0; a < nt; a++)
      for (int b = 0; b < nt; b++)
        if (gt[a][b] != 0.0)
          style_fail(lmp, "Fix slip/work %s: %s is %g for types %d-%d; only 0 is supported (a tangential "
                     "dashpot's work is not the slip's)", id, gnames[g], gt[a][b], a + 1, b + 1);
  }
  if (pg->fr_pair())
    style_fail(lmp, "Fix slip/work %s: fix rigid is not supported (the half kick is nve/sphere's)", id);

  wall_hist_.clear();
  walls_.clear();
  for (size_t k = 0; k < wall_ids_.size(); k++) {
    const char *wid = wall_ids_[k].c_str();
    FixWallGran *w = WallList::wall(lmp, who_.c_str(), wall_ids_[k]);
    if (w->is_mesh_wall() || !w->primitiveWall())
      style_fail(lmp, "Fix slip/work %s: walls: fix '%s' is a mesh wall; only primitive walls (planes, "
                 "cylinders) are supported", id, wid);
    if (!w->contact_match("normal", "hooke/stiffness") || !w->contact_match("tangential", "history") ||
        EnergyBudget::rolling_model_of(w) != roll || w->dnum() != dnum_walls)
      style_fail(lmp, "Fix slip/work %s: walls: fix '%s' must have the pair style's model (hooke/stiffness "
                 "tangential history, same rolling_friction, nothing else with contact history)", id,
                 wid);
    if (WallPeek::moves(w))
      style_fail(lmp, "Fix slip/work %s: walls: fix '%s' moves (shear); only walls at rest are supported "
                 "(a moving wall's friction also works on the wall)", id, wid);
    const int wt = w->atom_type_wall();
    if (wt < 1 || wt > nt)
      style_fail(lmp, "Fix slip/work %s: walls: fix '%s' has wall type %d, outside 1..%d", id, wid,
                 wt, nt);
    wall_hist_.push_back(WallList::history(lmp, who_.c_str(), wall_ids_[k], style));
    walls_.push_back(w);
  }
}

// At the first setup the springs' energy is E_t(t0). At every setup the
// half kick after t is taken afresh: `velocity` or `set` between runs, or
// the setup's forces, may differ from what the last end_of_step saw; the
// work to t does not change.
void FixSlipWork::setup(int)
{
  double s[4];
  accumulate(s);
  if (!started_) {
    MPI_Allreduce(et_, et0_, 2, MPI_DOUBLE, MPI_SUM, world);
    started_ = true;
  }
  const double dt = update->dt;
  for (int k = 0; k < 2; k++) {
    const double half = 0.5 * dt * s[2 * k] + 0.25 * dt * s[2 * k + 1];
    work_[k] += half - work_[2 + k];
    work_[2 + k] = half;
  }
}

void FixSlipWork::end_of_step()
{
  double s[4];
  accumulate(s);
  const double dt = update->dt;
  for (int k = 0; k < 2; k++) SlipWork::book(work_[k], work_[2 + k], s[2 * k], s[2 * k + 1], dt);
}

// This rank's power taken by the tangential loads with the on-step
// velocities, and the term of the half kick after t: s = {p, q} between
// spheres, {p, q} of the walls; and its share of the springs' energy now,
// et_ (a pair across ranks counted on the rank of the larger ID). E_t is
// taken here, in the same pass, and not when the fix is read: between
// runs the lists may be stale (delete_atoms), and a read then must not
// walk them.
void FixSlipWork::accumulate(double *s)
{
  double **x = atom->x, **v = atom->v, **omega = atom->omega;
  double **f = atom->f, **torque = atom->torque;
  const double *radius = atom->radius, *rmass = atom->rmass;
  const int *type = atom->type;
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  // the half kick of a sphere (solid sphere, as fix nve/sphere)
  const double half_dt = 0.5 * update->dt * force->ftm2v;
  double p = 0.0, q = 0.0, e = 0.0;
  if (lean_ && lean_->tally_step() == update->ntimestep && lean_->tally_nlocal() == nlocal) {
    // The tally of this step's forces: what a sphere's tangential loads
    // take is -(F_t.v + T_t.w), summed over the spheres instead of the
    // contacts (the same sum, in another order: equal to round-off). The
    // springs' energy is the contact pass's sum, in its order.
    const double *t = lean_->tally();
    for (int i = 0; i < nlocal; i++) {
      const double *ti = &t[6 * i], *vi = v[i], *wi = omega[i], *fi = f[i], *mi = torque[i];
      double k[6];
      SlipWork::half_kick(half_dt, rmass[i], radius[i], fi, mi, k);
      p -= ti[0] * vi[0] + ti[1] * vi[1] + ti[2] * vi[2] + ti[3] * wi[0] + ti[4] * wi[1] + ti[5] * wi[2];
      q -= ti[0] * k[0] + ti[1] * k[1] + ti[2] * k[2] + ti[3] * k[3] + ti[4] * k[4] + ti[5] * k[5];
    }
    e = lean_->tally_spring_energy();
  } else {
    // once per step rather than per contact
    kick_.resize(6 * static_cast<size_t>(nlocal));
    for (int i = 0; i < nlocal; i++) SlipWork::half_kick(half_dt, rmass[i], radius[i], f[i], torque[i], &kick_[6 * i]);
    contact_pass(p, q, e);
  }
  s[0] = p;
  s[1] = q;
  et_[0] = e;

  p = q = e = 0.0;
  for (size_t k = 0; k < walls_.size(); k++) {
    double **h = wall_hist_[k]->array_atom;
    PrimitiveWall *pw = walls_[k]->primitiveWall();
    const int wt = walls_[k]->atom_type_wall();
    // the wall's own list of the spheres near it (post_force_primitive's):
    // the others touch it not and have no spring
    int *near = NULL;
    const int nnear = pw->getNeighbors(near);
    for (int in = 0; in < nnear; in++) {
      const int i = near[in];
      const double *sh = h[i];
      if (!(mask[i] & groupbit) || (sh[0] == 0.0 && sh[1] == 0.0 && sh[2] == 0.0)) continue;
      const double kt = kt_[type[i] * ntp_ + wt];
      e += EnergyBudget::tangential_energy(kt, sh);
      // as fix_wall_gran.cpp (post_force_primitive) and fix_wall_gran_base.h
      double d[3];
      const double dist = pw->resolveContact(x[i], radius[i], d);
      if (dist > 0.0) continue;
      const double deltan = -dist;
      const double rinv = 1.0 / (radius[i] - deltan);
      const double n[3] = {-d[0] * rinv, -d[1] * rinv, -d[2] * rinv};
      double c[3];
      SlipWork::cross(n, sh, c);
      const double cr = radius[i] - 0.5 * deltan;
      double k[6];
      SlipWork::half_kick(half_dt, rmass[i], radius[i], f[i], torque[i], k);
      p += SlipWork::share(kt, sh, c, cr, v[i], omega[i]);
      q += SlipWork::share(kt, sh, c, cr, k, k + 3);
    }
  }
  s[2] = p;
  s[3] = q;
  et_[1] = e;
}

// The power, half-kick term and springs' energy of the contacts between
// spheres, from the contact history (any force computation; kick_ filled).
void FixSlipWork::contact_pass(double &p, double &q, double &e)
{
  double **x = atom->x, **v = atom->v, **omega = atom->omega;
  const double *radius = atom->radius;
  const int *type = atom->type;
  const int *mask = atom->mask;
  const int *tag = atom->tag;
  const int nlocal = atom->nlocal;
  NeighList *list = pair_->list;
  NeighList *hist = pair_->listgranhistory;
  if (!list || !hist) return;
  const int dnum = pair_->dnum();
  for (int ii = 0; ii < list->inum; ii++) {
    const int i = list->ilist[ii];
    if (!(mask[i] & groupbit)) continue;
    const int *jlist = list->firstneigh[i];
    const double *h = hist->firstdouble[i];
    const double *xi = x[i], *vi = v[i], *wi = omega[i], *ki = &kick_[6 * i];
    const double ri = radius[i];
    const double *kti = &kt_[type[i] * ntp_];
    const int jnum = list->numneigh[i];
    for (int jj = 0; jj < jnum; jj++) {
      const double *sh = &h[dnum * jj];
      if (sh[0] == 0.0 && sh[1] == 0.0 && sh[2] == 0.0) continue;  // no tangential load
      const int j = jlist[jj] & NEIGHMASK;
      if (!(mask[j] & groupbit)) continue;
      const double delta[3] = {xi[0] - x[j][0], xi[1] - x[j][1], xi[2] - x[j][2]};
      const double rsq = delta[0] * delta[0] + delta[1] * delta[1] + delta[2] * delta[2];
      const double radsum = ri + radius[j];
      // touching as the pair style decides it (pair_gran_base.h)
      if (rsq >= radsum * radsum) continue;
      // as pair_gran_base.h and surface_model_default.h have them
      const double r = sqrt(rsq);
      const double rinv = 1.0 / r;
      const double n[3] = {delta[0] * rinv, delta[1] * rinv, delta[2] * rinv};
      const double half_deltan = 0.5 * (radsum - r);
      const double kt = kti[type[j]];
      const double cri = ri - half_deltan;
      double c[3];
      SlipWork::cross(n, sh, c);
      if (j < nlocal) {
        // both spheres here: their two shares in one (share's comment)
        const double crj = radius[j] - half_deltan;
        const double *vj = v[j], *wj = omega[j], *kj = &kick_[6 * j];
        const double du[3] = {vi[0] - vj[0], vi[1] - vj[1], vi[2] - vj[2]};
        const double dw[3] = {cri * wi[0] + crj * wj[0], cri * wi[1] + crj * wj[1], cri * wi[2] + crj * wj[2]};
        const double dk[3] = {ki[0] - kj[0], ki[1] - kj[1], ki[2] - kj[2]};
        const double dkw[3] = {cri * ki[3] + crj * kj[3], cri * ki[4] + crj * kj[4], cri * ki[5] + crj * kj[5]};
        p += SlipWork::share(kt, sh, c, 1.0, du, dw);
        q += SlipWork::share(kt, sh, c, 1.0, dk, dkw);
        e += EnergyBudget::tangential_energy(kt, sh);
      } else {
        // Each rank books the share of its own spheres, with their
        // on-step velocities: a ghost's are still the half-step ones at
        // end_of_step. With newton off (pair gran with history requires
        // it) a pair across two ranks is in both lists, each rank's
        // sphere as i with the history as seen from it, so the shares
        // make the whole; its spring counts on one rank.
        p += SlipWork::share(kt, sh, c, cri, vi, wi);
        q += SlipWork::share(kt, sh, c, cri, ki, ki + 3);
        if (EnergyBudget::counts_here(true, tag[i], tag[j])) e += EnergyBudget::tangential_energy(kt, sh);
      }
    }
  }
}

// D to t per kind, summed over the ranks at every call (no cache: a value
// summed earlier in the step would miss this step's end_of_step).
void FixSlipWork::values(double *out)
{
  double in[6], g[6];
  for (int k = 0; k < 4; k++) in[k] = work_[k];
  in[4] = et_[0];
  in[5] = et_[1];
  MPI_Allreduce(in, g, 6, MPI_DOUBLE, MPI_SUM, world);
  // before the first setup nothing is measured
  for (int k = 0; k < 2; k++)
    out[k] = started_ ? SlipWork::dissipation(g[k] - g[2 + k], g[4 + k], et0_[k]) : 0.0;
}

double FixSlipWork::compute_scalar()
{
  double d[2];
  values(d);
  return d[0] + d[1];
}

double FixSlipWork::compute_vector(int n)
{
  double d[2];
  values(d);
  return d[n];
}

// The rank sums (work to t + dt/2, the half kick after t, E_t now) go to
// rank 0's share, E_t(t0) to every rank, so that a continued run keeps
// counting and reads right before its first setup.
void FixSlipWork::write_restart(FILE *fp)
{
  double in[6], s[9];
  for (int k = 0; k < 4; k++) in[k] = work_[k];
  in[4] = et_[0];
  in[5] = et_[1];
  MPI_Allreduce(in, s, 6, MPI_DOUBLE, MPI_SUM, world);
  s[6] = et0_[0];
  s[7] = et0_[1];
  s[8] = started_ ? 1.0 : 0.0;
  if (comm->me == 0) {
    const int size = 9 * sizeof(double);
    fwrite(&size, sizeof(int), 1, fp);
    fwrite(s, sizeof(double), 9, fp);
  }
}

void FixSlipWork::restart(char *buf)
{
  const double *d = reinterpret_cast<const double *>(buf);
  for (int k = 0; k < 4; k++) work_[k] = comm->me == 0 ? d[k] : 0.0;
  et_[0] = comm->me == 0 ? d[4] : 0.0;
  et_[1] = comm->me == 0 ? d[5] : 0.0;
  et0_[0] = d[6];
  et0_[1] = d[7];
  started_ = d[8] != 0.0;
}
