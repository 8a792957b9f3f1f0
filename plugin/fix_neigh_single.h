/* ----------------------------------------------------------------------
   fix neigh/single: atom types that hold a single atom give up their
   self-pair cutoff, so that they no longer set the neighbour bins and
   stencils of everything else. For LIGGGHTS 3.8; the forces are unchanged.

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

 private:
  std::vector<int> types_;
  double reported_cut_;    // largest pair cutoff last reported; < 0 = none yet
};

}  // namespace LAMMPS_NS

#endif
#endif
