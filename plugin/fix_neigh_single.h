/* ----------------------------------------------------------------------
   fix neigh/single: the atoms of a single large body (a block: one atom,
   or the few spheres of a clump) are taken out of LIGGGHTS' neighbour
   bins, so that their size no longer sets the bins and the stencil every
   soil sphere searches; their pairs are found by a direct pass at each
   rebuild and added to the pair style's list. For LIGGGHTS 3.8; the
   contacts and the forces are unchanged.

   Drop-in compatible with an upstream source build (copy both files and
   style_error.h into LIGGGHTS' src/). Manual page: docs/fix_neigh_single.md.
------------------------------------------------------------------------- */

#ifdef FIX_CLASS

FixStyle(neigh/single,FixNeighSingle)

#else

#ifndef LMP_FIX_NEIGH_SINGLE_H
#define LMP_FIX_NEIGH_SINGLE_H

#include <vector>

#include "fix.h"

namespace LAMMPS_NS {

class FixNeighSingle : public Fix {
 public:
  FixNeighSingle(class LAMMPS *, int, char **);
  int setmask();
  void init();
  void setup_pre_force(int);
  void pre_force(int);
  double extend_cut_ghost();
  double memory_usage();

 private:
  struct Pair_ {
    int owner;     // local atom whose list holds the pair
    int other;     // its partner, local or ghost
    bool touching;
  };

  void add_pairs();
  bool lists_already_edited() const;

  std::vector<int> types_;
  std::vector<char> listed_;     // listed_[type] = 1 for a listed type
  double reported_cut_;          // the cutoff without the fix last reported; < 0 = none yet
  double reach_;                 // largest contact reach of a listed atom (pair cutoff, no skin)
  double ghost_reach_;           // the listed types' largest self cutoff (the ghost cutoff needs it)

  // storage of the edited lists, valid until the next rebuild (the contact
  // history fix reads them at the next pre_exchange)
  std::vector<Pair_> pairs_;
  std::vector<int> neigh_, touch_;
  std::vector<double> hist_;
  int marker_atom_;              // an edited atom: its list still points into neigh_
  const int *marker_ptr_;        //   until LIGGGHTS rebuilds the lists
};

}  // namespace LAMMPS_NS

#endif
#endif
