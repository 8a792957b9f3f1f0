/* ----------------------------------------------------------------------
   fix sample/hold: global values (of computes, fixes, equal-style
   variables) sampled every N steps and held in between, readable on every
   step. A costly quantity that an output reads on every row is then
   evaluated every N steps only; fix ave/time with Nrepeat 1 samples alike
   but its output may be read only on its own steps.

   Drop-in compatible with an upstream source build (copy both files,
   global_values.h and style_error.h into LIGGGHTS' src/). Manual page:
   docs/fix_sample_hold.md.
------------------------------------------------------------------------- */

#ifdef FIX_CLASS

FixStyle(sample/hold,FixSampleHold)

#else

#ifndef LMP_FIX_SAMPLE_HOLD_H
#define LMP_FIX_SAMPLE_HOLD_H

#include <string>
#include <vector>

#include "fix.h"
#include "global_values.h"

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
  bigint period_;
  std::string who_;        // "Fix sample/hold ID", for messages
  std::vector<GlobalValues::Value> values_;
  std::vector<double> held_;
  bigint sampled_step_;   // step of the held values; -1 = none yet

  void sample();
};

}  // namespace LAMMPS_NS

#endif
#endif
