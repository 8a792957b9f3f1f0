/* ----------------------------------------------------------------------
   fix wall/gran/lean: fix wall/gran with a lean kernel for its most common
   use, a primitive plane (xplane, yplane, zplane) with linear springs and
   shear history (model hooke/stiffness tangential history, no cohesion, no
   rolling resistance). The same arithmetic as the stock per-contact code,
   in the same order, so the same forces, torques, stored wall forces and
   shear histories bit for bit, without the stock code's per-contact
   bookkeeping (a contact-data structure filled, two force structures reset
   and copied, the sub-models' hooks). Everything else (arguments, the
   contact history history_<ID>, restart, store_force, compute
   wall/gran/local, any other model, wall or option) is the stock
   FixWallGran's, and the stock code runs whenever the lean one would not
   give the same result. For LIGGGHTS 3.8.

   Drop-in compatible with an upstream source build (copy both files and
   style_error.h into LIGGGHTS' src/). Manual page: docs/fix_wall_gran_lean.md.
------------------------------------------------------------------------- */

#ifdef FIX_CLASS

FixStyle(wall/gran/lean,FixWallGranLean)

#else

#ifndef LMP_FIX_WALL_GRAN_LEAN_H
#define LMP_FIX_WALL_GRAN_LEAN_H

#include <string>
#include <vector>

#include "fix_wall_gran.h"

namespace LAMMPS_NS {

class FixWallGranLean : public FixWallGran {
 public:
  FixWallGranLean(class LAMMPS *, int, char **);
  void init();

  // why the lean kernel does not run in this run ("" = it runs)
  std::string stock_reason() const { return args_reason_.empty() ? run_reason_ : args_reason_; }

 protected:
  void post_force_wall(int vflag);
  void post_force_primitive(int vflag);

 private:
  void lean_kernel();
  bool lean_this_call() const;

  bool lean_;                // the lean kernel may run in this run
  std::string args_reason_;  // why not, from the arguments ("" = they name its model and a plane)
  std::string run_reason_;   // why not, from the set-up of the run
  std::string said_;         // the last line said about it
  // the wall's row of the per-type-pair tables, [itype], 1..ntypes
  std::vector<double> kn_, kt_, gn_, gt_, mu_;
  // the local spheres whose stored wall force the last lean call wrote, and
  // whether that list tells every nonzero stored force (post_force_wall)
  std::vector<int> stored_;
  bool stored_known_;
};

}  // namespace LAMMPS_NS

#endif
#endif
