/* ----------------------------------------------------------------------
   pair gran/lean: pair_style gran with a lean kernel for its most common
   model, linear springs with shear history (model hooke/stiffness
   tangential history, no cohesion, no rolling resistance). The same
   arithmetic as the stock kernel, in the same order, so the same forces
   bit for bit, without the stock kernel's per-pair bookkeeping (two force
   structures reset and copied, a contact-data structure filled, hooks of
   every sub-model). Everything else (arguments, contact history, restart,
   compute pair/gran/local, energy tracking, any other model or option)
   is the stock PairGranProxy's, and the stock kernel runs whenever the
   lean one would not give the same result. For LIGGGHTS 3.8.
   It also has a capability of its own: plastic contacts, a hysteretic
   normal spring (plastic_normal.h), which stock LIGGGHTS has only with
   Young's-modulus stiffnesses (hooke/hysteresis).

   Drop-in compatible with an upstream source build (copy both files and
   style_error.h into LIGGGHTS' src/). Manual page: docs/pair_gran_lean.md.
------------------------------------------------------------------------- */

#ifdef PAIR_CLASS

PairStyle(gran/lean,PairGranLean)

#else

#ifndef LMP_PAIR_GRAN_LEAN_H
#define LMP_PAIR_GRAN_LEAN_H

#include <string>
#include <vector>

#include "pair_gran_proxy.h"

namespace LAMMPS_NS {

class PairGranLean : public PairGranProxy {
 public:
  PairGranLean(class LAMMPS *);
  void settings(int, char **);
  void init_style();

  // why the lean kernel does not run in this run ("" = it runs)
  std::string stock_reason() const { return args_reason_.empty() ? run_reason_ : args_reason_; }

  // The tangential tally, for fix slip/work: asked for at every init (the
  // pair's init_style forgets it, a fix's init asks again), the lean
  // kernel then adds up, per local sphere, the tangential contact force
  // and its torque it applied (6 values: F_t, T_t), and this rank's share
  // of the tangential springs' energy, 1/2 kt |s|^2 (a pair across ranks
  // on the rank of the larger ID). tally_step() is the step of the force
  // computation that filled it, -1 when the last one was the stock
  // kernel's (which has no tally) or none was asked for.
  void request_tangential_tally() { tally_wanted_ = true; }
  bigint tally_step() const { return tally_step_; }
  const double *tally() const { return tally_.data(); }
  int tally_nlocal() const { return static_cast<int>(tally_.size() / 6); }
  double tally_spring_energy() const { return tally_et_; }

  // Plastic contacts (plastic_normal.h), on where a fix property/global
  // unloadingStiffnessRatio peratomtypepair gives a type pair a ratio
  // k2 / kn above 1 (docs/pair_gran_lean.md): the history offset of the
  // contact's largest overlap (-1: every contact elastic), the ratio of a
  // type pair, and the work the plastic contacts have dissipated on this
  // rank since the pair style was defined (a pair across ranks on the rank
  // of the larger ID; not in a restart file: a reader takes differences).
  int plastic_offset() const { return plastic_offset_; }
  double unloading_ratio(int itype, int jtype) const
  {
    return plastic_offset_ < 0 ? 1.0 : ratio_[itype * ntp_ + jtype];
  }
  double plastic_work() const { return plastic_work_; }

 protected:
  void compute_force(int eflag, int vflag, int addflag);

 private:
  template <bool TALLY, bool PLASTIC> void lean_kernel();
  bool lean_this_call(int eflag, int vflag, int addflag) const;

  int plastic_offset_;        // history value of the largest overlap, -1: no plastic contacts
  std::vector<double> ratio_;  // k2 / kn per type pair (1: elastic)
  double plastic_work_;
  bool warned_cpl_;           // the warning of compute pair/gran/local with plastic contacts, once
  bool lean_;                // the lean kernel may run in this run
  std::string args_reason_;  // why not, from the arguments ("" = they name its model)
  std::string run_reason_;   // why not, from the set-up of the run
  std::string said_;         // the last line said about it
  int ntp_;                  // ntypes + 1: the tables below are [itype * ntp_ + jtype]
  std::vector<double> kn_, kt_, gn_, gt_, mu_;
  bool tally_wanted_;
  bigint tally_step_;
  double tally_et_;
  std::vector<double> tally_;
};

}  // namespace LAMMPS_NS

#endif
#endif
