/* ----------------------------------------------------------------------
   fix progress: a line on the screen at most every few seconds of wall
   time during long runs (simulated time against its end, steps per second,
   estimated time left). For LIGGGHTS 3.8; no effect on the dynamics.

   Drop-in compatible with an upstream source build (copy both files and
   style_error.h into LIGGGHTS' src/). Manual page: docs/fix_progress.md.
------------------------------------------------------------------------- */

#ifdef FIX_CLASS

FixStyle(progress,FixProgress)

#else

#ifndef LMP_FIX_PROGRESS_H
#define LMP_FIX_PROGRESS_H

#include <cstddef>
#include <string>

#include "fix.h"

namespace LAMMPS_NS {

namespace Progress {

// The progress line: label, simulated time t (and its end t_end when
// t_end > 0), the rate in steps per second and, with an end, the wall time
// left at that rate.
std::string line(const char *label, double t, double t_end, double steps_per_s, double steps_left);

// "42 s", "3 min 05 s", "2 h 07 min": a wall-time estimate to read at a glance.
std::string duration(double seconds);

}  // namespace Progress

class FixProgress : public Fix {
 public:
  FixProgress(class LAMMPS *, int, char **);
  ~FixProgress();
  int setmask();
  void setup(int);
  void end_of_step();

 private:
  double interval_;        // wall seconds between lines
  bigint end_step_;        // last step of the work; -1 = unknown
  char *label_;
  bool started_;
  double t_last_;          // wall time of the last line (or of the start)
  bigint step_last_;
};

}  // namespace LAMMPS_NS

#endif
#endif
