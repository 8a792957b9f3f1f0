/* ----------------------------------------------------------------------
   fix sample/hold: global values (of computes, fixes, equal-style
   variables) sampled every N steps and held in between, readable on every
   step. A costly quantity that an output reads on every row is then
   evaluated every N steps only; fix ave/time with Nrepeat 1 samples alike
   but its output may be read only on its own steps.

   Drop-in compatible with an upstream source build (copy both files and
   style_error.h into LIGGGHTS' src/). Manual page: docs/fix_sample_hold.md.
------------------------------------------------------------------------- */

#ifdef FIX_CLASS

FixStyle(sample/hold,FixSampleHold)

#else

#ifndef LMP_FIX_SAMPLE_HOLD_H
#define LMP_FIX_SAMPLE_HOLD_H

#include <vector>

#include "fix.h"

namespace LAMMPS_NS {

class FixSampleHold : public Fix {
 public:
  FixSampleHold(class LAMMPS *, int, char **);
  ~FixSampleHold();
  int setmask();
  void init();
  void setup(int);
  void end_of_step();
  double compute_vector(int);

 private:
  enum Kind { COMPUTE, FIX, VARIABLE };
  struct Value {
    Kind kind;
    char *id;       // compute, fix or variable name
    int index;      // 0 = scalar, k = element k (1-based) of a global vector
    int which;      // index into modify->compute / modify->fix / variable list
  };
  bigint period_;
  std::vector<Value> values_;
  std::vector<double> held_;
  bigint sampled_step_;   // step of the held values; -1 = none yet

  void resolve(Value &v, bool strict);
  void sample();
};

}  // namespace LAMMPS_NS

#endif
#endif
