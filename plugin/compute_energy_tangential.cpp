/* ----------------------------------------------------------------------
   compute energy/tangential (docs/compute_energy_tangential.md)

   compute ID group-ID energy/tangential pgl-ID

   pgl-ID: a compute pair/gran/local with the keywords id and force
   (other keywords allowed; LIGGGHTS allows one such compute per pair
   style, so this one shares the deck's). A contact counts when both its
   spheres are in the groups of both computes.

   Global scalar, extensive, J: sum over the sphere-sphere contacts of
   |Ft|^2 / (2 kt(itype, jtype)), Ft = the contact force minus its part
   along the line of centres (as pair/gran/local's force_tangential). With
   hooke/stiffness and gammat = 0 that is the tangential spring force; with
   tangential damping it is not (Restrictions in the manual page).
------------------------------------------------------------------------- */

#include "compute_energy_tangential.h"

#include <cstdio>
#include <cstring>
#include <string>

#include "atom.h"
#include "comm.h"
#include "compute_pair_gran_local.h"
#include "error.h"
#include "fix_property_global.h"
#include "modify.h"
#include "style_error.h"
#include "update.h"

using namespace LAMMPS_NS;

ComputeEnergyTangential::ComputeEnergyTangential(LAMMPS *lmp, int &iarg, int narg, char **arg) :
  Compute(lmp, iarg, narg, arg),
  pgl_id_(NULL),
  pgl_(NULL),
  kt_(NULL),
  ntypes_(0)
{
  if (narg != iarg + 1)
    style_fail(lmp, "Compute energy/tangential takes one argument, the ID of a compute "
               "pair/gran/local with the keywords id and force; got %d", narg - iarg);
  pgl_id_ = new char[strlen(arg[iarg]) + 1];
  strcpy(pgl_id_, arg[iarg]);
  scalar_flag = 1;
  extscalar = 1;
}

ComputeEnergyTangential::~ComputeEnergyTangential()
{
  delete[] pgl_id_;
}

void ComputeEnergyTangential::init()
{
  int icompute = modify->find_compute(pgl_id_);
  if (icompute < 0)
    style_fail(lmp, "Compute energy/tangential %s: no compute with ID '%s' (define "
               "'compute %s all pair/gran/local id force' before it)", id, pgl_id_, pgl_id_);
  Compute *c = modify->compute[icompute];
  if (strcmp(c->style, "pair/gran/local") != 0)
    style_fail(lmp, "Compute energy/tangential %s: compute '%s' is of style %s, not "
               "pair/gran/local", id, pgl_id_, c->style);
  pgl_ = static_cast<ComputePairGranLocal *>(c);
  if (pgl_->offset_id1() < 0 || pgl_->offset_f() < 0)
    style_fail(lmp, "Compute energy/tangential %s: compute pair/gran/local '%s' needs "
               "the keywords id and force", id, pgl_id_);
  ntypes_ = atom->ntypes;
  Fix *f = modify->find_fix_property("kt", "property/global", "peratomtypepair", ntypes_, ntypes_,
                                     style, false);
  if (!f)
    style_fail(lmp, "Compute energy/tangential %s: no 'fix property/global kt "
               "peratomtypepair %d ...' (the tangential stiffness of hooke/stiffness)", id, ntypes_);
  kt_ = static_cast<FixPropertyGlobal *>(f)->get_array();
}

double ComputeEnergyTangential::compute_scalar()
{
  invoked_scalar = update->ntimestep;
  if (pgl_->invoked_local != update->ntimestep) pgl_->compute_local();

  const int rows = pgl_->size_local_rows;
  double **data = pgl_->array_local;
  const int o_id = pgl_->offset_id1();
  const int o_f = pgl_->offset_f();
  const int *type = atom->type;
  double **x = atom->x;
  const int *mask = atom->mask;
  double e = 0.0;
  int missing = 0;
  // pair/gran/local lists a contact across ranks on one rank only
  // (newton off: the one that holds the smaller tag as a ghost), so the sum
  // over ranks counts every contact once.
  for (int k = 0; k < rows; k++) {
    const double *row = data[k];
    const int i = atom->map(static_cast<int>(row[o_id]));
    const int j = atom->map(static_cast<int>(row[o_id + 1]));
    if (i < 0 || j < 0) {
      missing++;
      continue;
    }
    if (!(mask[i] & groupbit) || !(mask[j] & groupbit)) continue;
    double ft[3];
    EnergyTangential::tangential_part(row + o_f, x[i], x[j], ft);
    e += EnergyTangential::spring_energy(ft[0], ft[1], ft[2], kt_[type[i] - 1][type[j] - 1]);
  }
  int missing_all = 0;
  MPI_Allreduce(&missing, &missing_all, 1, MPI_INT, MPI_SUM, world);
  if (missing_all > 0)
    style_fail(lmp, "Compute energy/tangential %s: %d contacts name spheres this rank "
               "does not hold (atom map); LIGGGHTS needs atom_modify map array", id, missing_all);
  MPI_Allreduce(&e, &scalar, 1, MPI_DOUBLE, MPI_SUM, world);
  return scalar;
}
