/* ----------------------------------------------------------------------
   fix print/values: a row of global values (of computes, fixes, equal-style
   variables) written to a file every N steps, each value formatted by
   printf. What fix print writes from a string of ${...} substitutions, with
   no string built and parsed per row; what fix ave/time writes with
   Nrepeat 1, with as many digits as asked (ave/time of LIGGGHTS 3.8 writes
   6, too few for an energy budget).

   Drop-in compatible with an upstream source build (copy both files,
   global_values.h and style_error.h into LIGGGHTS' src/). Manual page:
   docs/fix_print_values.md.
------------------------------------------------------------------------- */

#ifdef FIX_CLASS

FixStyle(print/values,FixPrintValues)

#else

#ifndef LMP_FIX_PRINT_VALUES_H
#define LMP_FIX_PRINT_VALUES_H

#include <cstdio>
#include <string>
#include <vector>

#include "fix.h"
#include "global_values.h"

namespace LAMMPS_NS {

namespace PrintValues {

// true if fmt is one printf conversion of a double (%[flags][width][.prec]
// e|E|f|F|g|G|a|A) with any text around it and no other conversion
bool valid_format(const char *fmt);

}  // namespace PrintValues

class FixPrintValues : public Fix {
 public:
  FixPrintValues(class LAMMPS *, int, char **);
  ~FixPrintValues();
  int setmask();
  void init();
  void setup(int);
  void end_of_step();

 private:
  std::string who_;       // "Fix print/values ID", for messages
  std::vector<GlobalValues::Value> values_;
  std::string format_;
  FILE *fp_;              // rank 0 only
  bigint written_step_;   // step of the last row; -1 = none yet
  std::string row_;

  void write_row();
};

}  // namespace LAMMPS_NS

#endif
#endif
