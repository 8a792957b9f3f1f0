/* ----------------------------------------------------------------------
   fix halt: stops a run at the first check step where a condition on an
   equal-style variable has held at K consecutive checks; then either stops
   LIGGGHTS with an error (error hard) or lets the input script go on after
   the run (error continue). The syntax of LAMMPS' fix halt for v_name, plus
   `repeat K`. LIGGGHTS 3.8 has no way to end a run early but a signal; this
   fix takes that way (SignalHandler::request_quit, see the .cpp).

   A deck that checks a condition between short runs in a loop (run N pre no
   post no) pays for a run's setup and end each time; with this fix it runs
   one long run that the condition ends.

   Drop-in compatible with an upstream source build (copy both files and
   style_error.h into LIGGGHTS' src/). Manual page: docs/fix_halt.md.
------------------------------------------------------------------------- */

#ifdef FIX_CLASS

FixStyle(halt,FixHalt)

#else

#ifndef LMP_FIX_HALT_H
#define LMP_FIX_HALT_H

#include <cstdio>

#include "fix.h"

namespace LAMMPS_NS {

namespace Halt {

enum Op { LT, LE, GT, GE, EQ, NE };

// Parses "<", "<=", ">", ">=", "==", "!=" into op; false for anything else.
bool parse_op(const char *s, Op &op);
// value op threshold, as C++ compares doubles (NaN fails all but !=).
bool holds(double value, Op op, double threshold);
const char *op_name(Op op);

}  // namespace Halt

class FixHalt : public Fix {
 public:
  FixHalt(class LAMMPS *, int, char **);
  ~FixHalt();
  int setmask();
  int modify_param(int, char **);
  void init();
  void end_of_step();
  void post_run();
  double compute_scalar();
  double compute_vector(int);
  void write_restart(FILE *);
  void restart(char *);

 private:
  char *var_;          // the variable's name, without v_
  Halt::Op op_;
  double threshold_;
  int repeat_;         // consecutive checks the condition must hold
  bool hard_;          // error hard: stop LIGGGHTS; else error continue
  bool message_;
  bigint count_;       // consecutive checks, up to the last one, where it held
  double last_value_;  // the variable at the last check
  bigint halt_step_;   // step at which this fix stopped a run; -1 none
  bool owns_quit_;     // this fix raised the quit request, and lowers it

  double evaluate();
};

}  // namespace LAMMPS_NS

#endif
#endif
