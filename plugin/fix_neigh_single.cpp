/* ----------------------------------------------------------------------
   fix neigh/single (docs/fix_neigh_single.md)

   fix ID group-ID neigh/single TYPE [TYPE ...]

   Why: the neighbour machinery of LIGGGHTS 3.8 ('neighbor ... bin') sizes
   its bins and its one stencil by the largest cutoff over all pairs of
   types, and the granular pair styles give a pair of types the cutoff of
   their largest radii. One 0.36 m block among 5 cm spheres thus makes
   every sphere search a stencil fit for the block: about 650 candidates per
   build to find about 7 pairs, where its own cutoff (2 r_max + skin) needs
   about 40. The 'multi' neighbour style, made for this, builds empty
   granular lists in LIGGGHTS 3.8, so it is not an option.

   How:
   - init() (after the pair style has set its cutoffs, before
     Neighbor::init reads them) sets to 0 the cutoff of every pair of types
     that involves a listed type, so the bins and the stencil are those of
     the other types alone. It keeps the ghost cutoff where it was (the
     listed types' self cutoff), so that both ranks of a pair across a
     subdomain boundary hold both atoms (LIGGGHTS' newton-off rule),
     through the hook Comm::setup asks of every fix (extend_cut_ghost).
   - After each rebuild (pre_force, before the pair forces; the setup too)
     a direct pass over all local and ghost atoms finds every atom within
     (r_i + r_j) * contactDistanceFactor + skin of a listed atom, the test
     of LIGGGHTS' granular builds, honours the neigh_modify exclusions, and
     appends the pair to the list of one local atom of it: the non-listed
     one, or the local one. The contact history of a touching pair comes
     from the contact history fix's partner arrays, as in the stock build.
     The edited lists live in this fix's storage until the next rebuild
     (the history fix reads them at the next pre_exchange).
   So the lists hold the same pairs as without the fix, in another order:
   the forces are the same up to round-off.
------------------------------------------------------------------------- */

#include "fix_neigh_single.h"

#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "fix_contact_history.h"
#include "force.h"
#include "modify.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "pair.h"
#include "style_error.h"

using namespace LAMMPS_NS;

namespace {

// Neighbor keeps its exclusion test protected. A class derived from it may
// name the member, and the pointer it forms is a pointer to Neighbor's
// member, callable on the neighbour object (standard C++; never built).
struct NeighborExclusions : public Neighbor {
  typedef int (Neighbor::*Test)(int, int, int, int, int *, int *) const;
  static Test test() { return &NeighborExclusions::exclusion; }
  static int Neighbor::*flag() { return &NeighborExclusions::exclude; }
};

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
  reported_cut_(-1.0),
  reach_(0.0),
  ghost_reach_(0.0),
  marker_atom_(-1),
  marker_ptr_(NULL)
{
  const int ntypes = atom->ntypes;
  if (narg < 4)
    style_fail(lmp, "Fix neigh/single %s: needs at least one atom type (1 to %d): "
               "fix ID group neigh/single TYPE [TYPE ...]", id, ntypes);
  listed_.assign(ntypes + 1, 0);
  for (int iarg = 3; iarg < narg; iarg++) {
    char *e = NULL;
    const long t = strtol(arg[iarg], &e, 10);
    if (e == arg[iarg] || *e != '\0' || t < 1 || t > ntypes)
      style_fail(lmp, "Fix neigh/single %s: TYPE must be an atom type from 1 to %d; got '%s'",
                 id, ntypes, arg[iarg]);
    if (listed_[t])
      style_fail(lmp, "Fix neigh/single %s: type %ld is given twice", id, t);
    listed_[t] = 1;
    types_.push_back(static_cast<int>(t));
  }
}

int FixNeighSingle::setmask()
{
  return FixConst::PRE_FORCE;
}

void FixNeighSingle::init()
{
  Pair *pair = force->pair;
  if (!pair || !pair->cutsq)
    style_fail(lmp, "Fix neigh/single %s: needs a pair style (its cutoffs are what the fix trims)", id);
  if (!force->pair_match("gran", 0))
    style_fail(lmp, "Fix neigh/single %s: needs a granular pair style (pair_style gran); got %s",
               id, force->pair_style);
  if (force->newton_pair)
    style_fail(lmp, "Fix neigh/single %s: needs 'newton off' (the granular contact history of "
               "LIGGGHTS 3.8 does), not newton on for pairs", id);
  if (neighbor->style != 1 && neighbor->style != 0)
    style_fail(lmp, "Fix neigh/single %s: needs 'neighbor SKIN bin' or 'nsq' (LIGGGHTS 3.8 builds "
               "no granular lists with multi)", id);

  // Mesh walls take the largest particle radius from the neighbour cutoff
  // (FixNeighlistMesh: (cutneighmax - skin) / 2), which this fix lowers.
  for (int f = 0; f < modify->nfix; f++)
    if (strcmp(modify->fix[f]->style, "neighlist/mesh") == 0)
      style_fail(lmp, "Fix neigh/single %s: not with mesh walls (fix %s): LIGGGHTS sizes their "
                 "neighbour lists by the largest cutoff, which this fix lowers", id, modify->fix[f]->id);

  // Few atoms: the direct pass costs (listed atoms) x (all atoms) per rebuild.
  const int ntypes = atom->ntypes;
  bigint local = 0, count = 0;
  for (int i = 0; i < atom->nlocal; i++)
    if (listed_[atom->type[i]]) local++;
  MPI_Allreduce(&local, &count, 1, MPI_LMP_BIGINT, MPI_SUM, world);
  if (count > 0 && 2 * count > atom->natoms)
    style_fail(lmp, "Fix neigh/single %s: the listed types hold " BIGINT_FORMAT " of " BIGINT_FORMAT
               " atoms; list only the types of a large body with few atoms (the block), not the soil",
               id, count, atom->natoms);

  const double before = largest_cutoff(pair->cutsq, ntypes);
  double reach2 = 0.0;
  for (size_t k = 0; k < types_.size(); k++)
    for (int j = 1; j <= ntypes; j++)
      // pairs of two listed atoms where there are two, or periodic images
      if (!listed_[j] || count > 1 || domain->xperiodic || domain->yperiodic || domain->zperiodic)
        reach2 = std::max(reach2, pair->cutsq[types_[k]][j]);
  reach_ = sqrt(reach2);
  double self2 = 0.0;
  for (size_t k = 0; k < types_.size(); k++) self2 = std::max(self2, pair->cutsq[types_[k]][types_[k]]);
  ghost_reach_ = sqrt(self2);
  for (size_t k = 0; k < types_.size(); k++)
    for (int j = 1; j <= ntypes; j++)
      pair->cutsq[types_[k]][j] = pair->cutsq[j][types_[k]] = 0.0;
  const double after = largest_cutoff(pair->cutsq, ntypes);

  // Ghost atoms: a pair across two subdomains (or a periodic boundary) is
  // computed by both ranks, each of which must hold both atoms. LIGGGHTS
  // sends an atom within half the ghost cutoff plus half the skin plus its
  // own radius of a boundary, so a soil sphere at the listed atom's reach
  // is sent only if the cutoff is at least the listed atoms' self cutoff
  // plus the skin: what it was without the fix. Comm::setup asks every fix
  // for this (extend_cut_ghost, plus the skin), after init.
  const double need = reach_ + neighbor->skin;
  const double ghost = std::max(std::max(ghost_reach_, after) + neighbor->skin, comm->cutghostuser);

  // One line when the fix lowers the cutoff, not on every run of a chunked deck.
  if (after < before && before != reported_cut_ && comm->me == 0) {
    char msg[512];
    snprintf(msg, sizeof(msg),
             "fix neigh/single %s: largest pair cutoff %g instead of %g (neighbour cutoff %g with the skin); "
             "the pairs of " BIGINT_FORMAT " listed atom(s) found directly within %g, ghost cutoff %g\n",
             id, after, before, after + neighbor->skin, count, need, ghost);
    if (screen) fputs(msg, screen);
    if (logfile) fputs(msg, logfile);
  }
  if (after < before) reported_cut_ = before;
  marker_ptr_ = NULL;
}

double FixNeighSingle::extend_cut_ghost()
{
  return ghost_reach_;
}

void FixNeighSingle::setup_pre_force(int)
{
  // a run with 'pre no' does not rebuild the lists: they hold this fix's
  // pairs, whose history the pair style has kept current since
  if (!lists_already_edited()) add_pairs();
}

void FixNeighSingle::pre_force(int)
{
  if (!lists_already_edited()) add_pairs();
}

// A rebuild gives every local atom a list in LIGGGHTS' pages; until then the
// marker atom's list still points into this fix's storage.
bool FixNeighSingle::lists_already_edited() const
{
  const NeighList *list = force->pair->list;
  return marker_ptr_ && marker_atom_ >= 0 && marker_atom_ < atom->nlocal &&
         list->firstneigh[marker_atom_] == marker_ptr_;
}

void FixNeighSingle::add_pairs()
{
  NeighList *list = force->pair->list;
  if (!list) return;
  if (list->ghostflag)
    style_fail(lmp, "Fix neigh/single %s: the pair style's list holds neighbours of ghost atoms, "
               "which this fix does not edit", id);
  NeighList *hl = list->listgranhistory;
  FixContactHistory *fh = list->fix_history;
  const int dnum = (fh && hl) ? hl->dnum : 0;

  const int nlocal = atom->nlocal;
  const int nall = nlocal + atom->nghost;
  double **x = atom->x;
  const double *radius = atom->radius;
  const int *type = atom->type;
  const int *tag = atom->tag;
  const double cdf = neighbor->contactDistanceFactor;
  const double skin = neighbor->skin;
  const NeighborExclusions::Test excluded = NeighborExclusions::test();
  const bool exclusions = neighbor->*NeighborExclusions::flag();

  // 1. every pair of a listed atom within reach, once per rank
  pairs_.clear();
  for (int b = 0; b < nall; b++) {
    if (!listed_[type[b]]) continue;
    const bool b_local = b < nlocal;
    for (int j = 0; j < nall; j++) {
      if (j == b) continue;
      const bool j_listed = listed_[type[j]];
      if (j_listed && j < b) continue;  // two listed atoms: from the first
      const bool j_local = j < nlocal;
      if (!b_local && !j_local) continue;
      if (exclusions && (neighbor->*excluded)(b, j, type[b], type[j], atom->mask, atom->molecule))
        continue;
      const double dx = x[b][0] - x[j][0], dy = x[b][1] - x[j][1], dz = x[b][2] - x[j][2];
      const double rsq = dx * dx + dy * dy + dz * dz;
      const double radsum = (radius[b] + radius[j]) * cdf;
      if (rsq > (radsum + skin) * (radsum + skin)) continue;
      Pair_ p;
      if (b_local && j_local) {
        p.owner = j_listed ? std::min(b, j) : j;
        p.other = p.owner == j ? b : j;
      } else {
        p.owner = b_local ? b : j;
        p.other = b_local ? j : b;
      }
      p.touching = rsq < radsum * radsum;
      pairs_.push_back(p);
    }
  }
  struct ByOwner {
    bool operator()(const Pair_ &a, const Pair_ &b) const
    { return a.owner != b.owner ? a.owner < b.owner : a.other < b.other; }
  };
  std::sort(pairs_.begin(), pairs_.end(), ByOwner());

  // 2. the atoms whose lists change: the owners, every local listed atom
  // (LIGGGHTS may have found some of its pairs), and one atom at least,
  // so that the marker tells a rebuild from none
  std::vector<int> edited;
  for (size_t k = 0; k < pairs_.size(); k++) edited.push_back(pairs_[k].owner);
  for (int i = 0; i < nlocal; i++)
    if (listed_[type[i]]) edited.push_back(i);
  if (edited.empty() && list->inum > 0) edited.push_back(list->ilist[0]);
  std::sort(edited.begin(), edited.end());
  edited.erase(std::unique(edited.begin(), edited.end()), edited.end());

  // 3. sizes: the stock pairs kept (none of a listed atom's) plus the new ones
  std::vector<int> offset(edited.size() + 1, 0);
  size_t next = 0;
  for (size_t e = 0; e < edited.size(); e++) {
    const int o = edited[e];
    int n = 0;
    if (!listed_[type[o]])
      for (int jj = 0; jj < list->numneigh[o]; jj++)
        if (!listed_[type[list->firstneigh[o][jj] & NEIGHMASK]]) n++;
    while (next < pairs_.size() && pairs_[next].owner == o) { n++; next++; }
    offset[e + 1] = offset[e] + n;
  }
  const int total = offset[edited.size()];
  neigh_.assign(total + 1, 0);  // + 1: an address for empty lists
  touch_.assign(total + 1, 0);
  hist_.assign(static_cast<size_t>(total + 1) * (dnum > 0 ? dnum : 1), 0.0);

  // 4. fill, then point the lists at the copies
  next = 0;
  for (size_t e = 0; e < edited.size(); e++) {
    const int o = edited[e];
    int m = offset[e];
    if (!listed_[type[o]]) {
      const int *jlist = list->firstneigh[o];
      for (int jj = 0; jj < list->numneigh[o]; jj++) {
        if (listed_[type[jlist[jj] & NEIGHMASK]]) continue;
        neigh_[m] = jlist[jj];
        if (dnum > 0) {
          touch_[m] = hl->firstneigh[o][jj];
          std::copy(&hl->firstdouble[o][dnum * jj], &hl->firstdouble[o][dnum * (jj + 1)], &hist_[dnum * m]);
        }
        m++;
      }
    }
    for (; next < pairs_.size() && pairs_[next].owner == o; next++, m++) {
      const Pair_ &p = pairs_[next];
      neigh_[m] = p.other;
      if (dnum > 0 && p.touching)
        for (int k = 0; k < fh->n_partner(o); k++)
          if (fh->partner(o, k) == tag[p.other]) {
            touch_[m] = 1;
            fh->contacthistory(o, k, &hist_[dnum * m]);
            break;
          }
    }
    list->firstneigh[o] = &neigh_[offset[e]];
    list->numneigh[o] = m - offset[e];
    if (dnum > 0) {
      hl->firstneigh[o] = &touch_[offset[e]];
      hl->firstdouble[o] = &hist_[dnum * offset[e]];
    }
  }
  marker_atom_ = edited.empty() ? -1 : edited[0];
  marker_ptr_ = edited.empty() ? NULL : list->firstneigh[edited[0]];
}

double FixNeighSingle::memory_usage()
{
  return neigh_.capacity() * sizeof(int) + touch_.capacity() * sizeof(int) +
         hist_.capacity() * sizeof(double) + pairs_.capacity() * sizeof(Pair_);
}
