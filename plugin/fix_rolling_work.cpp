/* ----------------------------------------------------------------------
   fix rolling/work (docs/fix_rolling_work.md)

   fix ID group-ID rolling/work [walls W1 W2 ...]

   Global scalar, extensive, J: the energy the rolling torques have taken
   from the spheres of group-ID since the fix was defined (the work done on
   the rolling springs: stored in them and dissipated when they slip).
   Global vector of 2: [1] contacts between spheres, [2] wall contacts.

   Booked to t, as fix damping/local books its work: at end_of_step the
   fix adds dt M(t).w(t), the change of the rotational kinetic energy that
   M(t) causes over the two half kicks of velocity Verlet around t, and
   reports it less the share of the half kick after t, not done yet:
   dt/4 M.(2 w + dt/2 T / I) per sphere (T its total torque).
------------------------------------------------------------------------- */

#include "fix_rolling_work.h"

#include <cstring>
#include <string>

#include "atom.h"
#include "comm.h"
#include "compute_energy_budget.h"
#include "fix_property_atom.h"
#include "fix_wall_gran.h"
#include "force.h"
#include "modify.h"
#include "neigh_list.h"
#include "pair_gran.h"
#include "pair_gran_proxy.h"
#include "style_error.h"
#include "update.h"

using namespace LAMMPS_NS;
using namespace FixConst;

FixRollingWork::FixRollingWork(LAMMPS *lmp, int narg, char **arg) :
  Fix(lmp, narg, arg),
  pair_(NULL)
{
  int iarg = 3;
  while (iarg < narg) {
    if (strcmp(arg[iarg], "walls") != 0 || !wall_ids_.empty())
      style_fail(lmp, "Fix rolling/work %s: unknown keyword '%s' (allowed: walls W1 W2 ..., once)", id, arg[iarg]);
    for (iarg++; iarg < narg && strcmp(arg[iarg], "walls") != 0; iarg++) {
      char *copy = new char[strlen(arg[iarg]) + 1];
      strcpy(copy, arg[iarg]);
      wall_ids_.push_back(copy);
    }
    if (wall_ids_.empty())
      style_fail(lmp, "Fix rolling/work %s: walls needs at least one fix ID (fix wall/gran ... rolling_friction "
                 "epsd2)", id);
  }
  scalar_flag = 1;
  extscalar = 1;
  vector_flag = 1;
  size_vector = 2;
  extvector = 1;
  global_freq = 1;
  restart_global = 1;
  nevery = 1;
  for (int k = 0; k < 4; k++) work_[k] = 0.0;
}

FixRollingWork::~FixRollingWork()
{
  for (size_t k = 0; k < wall_ids_.size(); k++) delete[] wall_ids_[k];
}

int FixRollingWork::setmask()
{
  return END_OF_STEP;
}

void FixRollingWork::init()
{
  // one force computation per step: the torque of the step is the one kept
  if (strcmp(update->integrate_style, "verlet") != 0)
    style_fail(lmp, "Fix rolling/work %s: needs run_style verlet (got %s)", id, update->integrate_style);
  const std::string who = std::string("Fix rolling/work ") + id;
  const int model = check_rolling_model(lmp, who.c_str(), NULL);
  PairGranProxy *pg = dynamic_cast<PairGranProxy *>(force->pair_match("gran", 0));
  if (model == EnergyBudget::ROLLING_NONE || !pg->contact_match("tangential", "history") || pg->dnum_pair() != 6)
    style_fail(lmp, "Fix rolling/work %s: needs pair_style gran ... tangential history rolling_friction epsd2 "
               "(or epsd) and nothing else with contact history (the torque is read from it)", id);
  pair_ = pg;
  wall_hist_.clear();
  for (size_t k = 0; k < wall_ids_.size(); k++) {
    const int ifix = modify->find_fix(wall_ids_[k]);
    FixWallGran *w = ifix < 0 ? NULL : dynamic_cast<FixWallGran *>(modify->fix[ifix]);
    if (!w)
      style_fail(lmp, "Fix rolling/work %s: walls: '%s' is not the ID of a fix wall/gran", id, wall_ids_[k]);
    if (w->is_mesh_wall() || EnergyBudget::rolling_model_of(w) != model || w->dnum() != 6)
      style_fail(lmp, "Fix rolling/work %s: walls: fix '%s' must be a primitive wall with the pair style's "
                 "model (... tangential history rolling_friction epsd2 or epsd)", id, wall_ids_[k]);
    // a primitive wall keeps one contact per sphere in this property/atom
    const std::string hname = std::string("history_") + wall_ids_[k];
    Fix *h = modify->find_fix_property(hname.c_str(), "property/atom", "vector", 0, 0, style, false);
    if (!h)
      style_fail(lmp, "Fix rolling/work %s: walls: fix '%s' has no contact history %s", id, wall_ids_[k],
                 hname.c_str());
    wall_hist_.push_back(static_cast<FixPropertyAtom *>(h));
  }
}

void FixRollingWork::end_of_step()
{
  // the rolling torque follows the 3 shear values (contact_models.h order)
  const int roll = 3;
  double **omega = atom->omega;
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  const double dt = update->dt;
  const double zero[3] = {0.0, 0.0, 0.0};
  double **torque = atom->torque;
  const double *radius = atom->radius, *rmass = atom->rmass;
  // half kick per unit torque, dt/2 / I (solid sphere, as fix nve/sphere)
  kick_.resize(nlocal);
  for (int i = 0; i < nlocal; i++)
    kick_[i] = 0.5 * dt * force->ftm2v / (0.4 * rmass[i] * radius[i] * radius[i]);

  double p = 0.0, q = 0.0;
  NeighList *list = pair_->list;
  NeighList *hist = pair_->listgranhistory;
  if (list && hist) {
    double **x = atom->x;
    const int dnum = pair_->dnum();
    for (int ii = 0; ii < list->inum; ii++) {
      const int i = list->ilist[ii];
      if (!(mask[i] & groupbit)) continue;
      const int *jlist = list->firstneigh[i];
      const double *h = hist->firstdouble[i];
      for (int jj = 0; jj < list->numneigh[i]; jj++) {
        const int j = jlist[jj] & NEIGHMASK;
        if (!(mask[j] & groupbit)) continue;
        const double dx = x[i][0] - x[j][0], dy = x[i][1] - x[j][1], dz = x[i][2] - x[j][2];
        const double radsum = radius[i] + radius[j];
        if (dx * dx + dy * dy + dz * dz >= radsum * radsum) continue;
        // Each rank books the share of its own spheres, with their on-step
        // angular velocity: a ghost's is still the half-step one at
        // end_of_step. With newton off a pair across two ranks is in both
        // lists, each rank's sphere as i and the torque kept as seen from
        // it (-M on the other rank), so the two shares make the whole.
        const double *h3 = &h[dnum * jj + roll];
        p += RollingWork::power(h3, omega[i], j < nlocal ? omega[j] : zero);
        for (int k = 0; k < 3; k++)  // a ghost j's share: on its own rank
          q += h3[k] * (kick_[i] * torque[i][k] - (j < nlocal ? kick_[j] * torque[j][k] : 0.0));
      }
    }
  }
  work_[0] += dt * p;
  work_[2] = 0.5 * dt * p + 0.25 * dt * q;

  p = q = 0.0;
  for (size_t k = 0; k < wall_hist_.size(); k++) {
    double **h = wall_hist_[k]->array_atom;
    for (int i = 0; i < nlocal; i++)
      if (mask[i] & groupbit) {
        p += RollingWork::power(&h[i][roll], omega[i], zero);
        for (int c = 0; c < 3; c++) q += h[i][roll + c] * kick_[i] * torque[i][c];
      }
  }
  work_[1] += dt * p;
  work_[3] = 0.5 * dt * p + 0.25 * dt * q;
}

// The work up to t, summed over the ranks at every call (no cache: a value
// summed earlier in the step would miss this step's end_of_step).
void FixRollingWork::sum(double *out)
{
  MPI_Allreduce(work_, out, 4, MPI_DOUBLE, MPI_SUM, world);
  out[0] -= out[2];
  out[1] -= out[3];
}

double FixRollingWork::compute_scalar()
{
  double s[4];
  sum(s);
  return s[0] + s[1];
}

double FixRollingWork::compute_vector(int n)
{
  double s[4];
  sum(s);
  return s[n];
}

// The sums (work to t + dt/2 and the half kick after t) go to rank 0's share
// in the restart file, so that a continued run keeps counting.
void FixRollingWork::write_restart(FILE *fp)
{
  double s[4];
  MPI_Allreduce(work_, s, 4, MPI_DOUBLE, MPI_SUM, world);
  if (comm->me == 0) {
    const int size = 4 * sizeof(double);
    fwrite(&size, sizeof(int), 1, fp);
    fwrite(s, sizeof(double), 4, fp);
  }
}

void FixRollingWork::restart(char *buf)
{
  const double *d = reinterpret_cast<const double *>(buf);
  for (int k = 0; k < 4; k++) work_[k] = comm->me == 0 ? d[k] : 0.0;
}
