/* ----------------------------------------------------------------------
   fix neigh/single (docs/fix_neigh_single.md)

   fix ID group-ID neigh/single TYPE [TYPE ...]

   Why: the neighbour machinery of LIGGGHTS 3.8 ('neighbor ... bin') sizes
   its bins and its one stencil by the largest cutoff over all pairs of
   types, and the granular pair styles give the pair (T,T) the cutoff
   2 * (largest radius of type T). One 0.36 m block among 5 cm spheres thus
   makes every sphere look through bins fit for two blocks touching each
   other, although a type with one atom has no (T,T) pair at all. The
   'multi' neighbour style, made for this, misses contacts of sized
   particles in LIGGGHTS 3.8, so it is not an option.

   How: Fix::init runs after the pair style has set its cutoffs (cutsq) and
   before Neighbor::init reads them (LAMMPS::init: force, ..., modify,
   neighbor), on every run that is set up. Here the self-pair cutoff of each
   listed type is set to 0, so Neighbor::init gives that pair no list
   cutoff and leaves it out of the largest one. Its pairs with the other
   types keep their cutoffs. The granular neighbour builds test every pair
   against its own radii plus the skin, and the pair force tests the radii:
   neither reads cutsq, so the list holds the same contacts and the forces
   are those without this fix; only the order in which the lists are built
   changes, hence round-off.

   Safe only while a type has at most one atom: checked at every init, with
   the insertion fixes that could add atoms of the type (Fix::max_rad) and
   the periodic images of the single atom, which would otherwise be missed.
   Mesh walls are refused: they infer the largest radius from the largest
   cutoff. Primitive walls keep their own lists (built with the skin).
------------------------------------------------------------------------- */

#include "fix_neigh_single.h"

#include <mpi.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "force.h"
#include "modify.h"
#include "neighbor.h"
#include "pair.h"
#include "style_error.h"

using namespace LAMMPS_NS;

namespace {

// Largest cutoff over all pairs of types, as Neighbor::init will see it.
double largest_cutoff(double **cutsq, int ntypes)
{
  double c2 = 0.0;
  for (int i = 1; i <= ntypes; i++)
    for (int j = 1; j <= ntypes; j++)
      if (cutsq[i][j] > c2) c2 = cutsq[i][j];
  return sqrt(c2);
}

}  // namespace

FixNeighSingle::FixNeighSingle(LAMMPS *lmp, int narg, char **arg) :
  Fix(lmp, narg, arg),
  reported_cut_(-1.0)
{
  const int ntypes = atom->ntypes;
  if (narg < 4)
    style_fail(lmp, "Fix neigh/single %s: needs at least one atom type (1 to %d): "
               "fix ID group neigh/single TYPE [TYPE ...]", id, ntypes);
  for (int iarg = 3; iarg < narg; iarg++) {
    char *e = NULL;
    const long t = strtol(arg[iarg], &e, 10);
    if (e == arg[iarg] || *e != '\0' || t < 1 || t > ntypes)
      style_fail(lmp, "Fix neigh/single %s: TYPE must be an atom type from 1 to %d; got '%s'",
                 id, ntypes, arg[iarg]);
    for (size_t k = 0; k < types_.size(); k++)
      if (types_[k] == t)
        style_fail(lmp, "Fix neigh/single %s: type %ld is given twice", id, t);
    types_.push_back(static_cast<int>(t));
  }
}

int FixNeighSingle::setmask()
{
  return 0;  // no step hooks: all the work is in init()
}

void FixNeighSingle::init()
{
  Pair *pair = force->pair;
  if (!pair || !pair->cutsq)
    style_fail(lmp, "Fix neigh/single %s: needs a pair style (its cutoffs are what the fix trims)", id);

  const int ntypes = atom->ntypes;
  std::vector<bigint> local(types_.size(), 0), count(types_.size(), 0);
  const int *type = atom->type;
  for (int i = 0; i < atom->nlocal; i++)
    for (size_t k = 0; k < types_.size(); k++)
      if (type[i] == types_[k]) local[k]++;
  MPI_Allreduce(&local[0], &count[0], static_cast<int>(types_.size()), MPI_LMP_BIGINT, MPI_SUM, world);

  // Mesh walls take the largest particle radius from the neighbour cutoff
  // (FixNeighlistMesh: (cutneighmax - skin) / 2), which this fix lowers.
  for (int f = 0; f < modify->nfix; f++)
    if (strcmp(modify->fix[f]->style, "neighlist/mesh") == 0)
      style_fail(lmp, "Fix neigh/single %s: not with mesh walls (fix %s): LIGGGHTS sizes their "
                 "neighbour lists by the largest cutoff, which this fix lowers", id, modify->fix[f]->id);

  const double before = largest_cutoff(pair->cutsq, ntypes);
  for (size_t k = 0; k < types_.size(); k++) {
    const int t = types_[k];
    if (count[k] > 1)
      style_fail(lmp, "Fix neigh/single %s: type %d has " BIGINT_FORMAT " atoms; "
                 "only a type with at most one atom has no pairs of its own", id, t, count[k]);
    for (int f = 0; f < modify->nfix; f++)
      if (modify->fix[f] != this && modify->fix[f]->max_rad(t) > 0.0)
        style_fail(lmp, "Fix neigh/single %s: fix %s (%s) may insert atoms of type %d; "
                   "give neigh/single only types that keep at most one atom",
                   id, modify->fix[f]->id, modify->fix[f]->style, t);
    const double self = sqrt(pair->cutsq[t][t]);
    for (int d = 0; d < 3; d++)
      if (domain->periodicity[d] && domain->prd[d] < self)
        style_fail(lmp, "Fix neigh/single %s: the box is periodic in %c and %g long, shorter than "
                   "type %d's self cutoff %g: its atom could touch its own image",
                   id, "xyz"[d], domain->prd[d], t, self);
    pair->cutsq[t][t] = 0.0;
  }

  // One line when the fix lowers the cutoff, not on every run of a chunked deck.
  const double after = largest_cutoff(pair->cutsq, ntypes);
  if (after < before && after != reported_cut_ && comm->me == 0) {
    char msg[256];
    snprintf(msg, sizeof(msg),
             "fix neigh/single %s: largest pair cutoff %g instead of %g (neighbour cutoff %g with the skin)\n",
             id, after, before, after + neighbor->skin);
    if (screen) fputs(msg, screen);
    if (logfile) fputs(msg, logfile);
  }
  reported_cut_ = after;
}
