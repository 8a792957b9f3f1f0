/* ----------------------------------------------------------------------
   fix progress (docs/fix_progress.md)

   fix ID group-ID progress seconds [end N] [label word]

   Rank 0 alone looks at its clock and prints, so the fix adds no
   communication to a step.
------------------------------------------------------------------------- */

#include "fix_progress.h"

#include <mpi.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "comm.h"
#include "style_error.h"
#include "update.h"

using namespace LAMMPS_NS;
using namespace FixConst;

std::string Progress::duration(double seconds)
{
  char buf[64];
  const long s = static_cast<long>(seconds + 0.5);
  if (s < 60)
    snprintf(buf, sizeof(buf), "%ld s", s);
  else if (s < 3600)
    snprintf(buf, sizeof(buf), "%ld min %02ld s", s / 60, s % 60);
  else
    snprintf(buf, sizeof(buf), "%ld h %02ld min", s / 3600, (s % 3600) / 60);
  return buf;
}

std::string Progress::line(const char *label, double t, double t_end, double steps_per_s, double steps_left)
{
  char buf[256];
  if (t_end > 0.0) {
    const double pct = 100.0 * t / t_end;
    const std::string left = steps_per_s > 0.0 ? duration(steps_left / steps_per_s) : std::string("?");
    snprintf(buf, sizeof(buf), "Progress %s: t = %.4g s of %.4g s (%.0f %%), %.0f steps/s, about %s left",
             label, t, t_end, pct, steps_per_s, left.c_str());
  } else {
    snprintf(buf, sizeof(buf), "Progress %s: t = %.4g s, %.0f steps/s", label, t, steps_per_s);
  }
  return buf;
}

FixProgress::FixProgress(LAMMPS *lmp, int narg, char **arg) :
  Fix(lmp, narg, arg),
  interval_(10.0),
  end_step_(-1),
  label_(NULL),
  started_(false),
  t_last_(0.0),
  step_last_(0)
{
  if (narg < 4)
    style_fail(lmp, "Fix progress %s: needs the wall time between lines, in s (> 0): "
               "fix ID group progress seconds [end N] [label word]", id);
  char *e = NULL;
  interval_ = strtod(arg[3], &e);
  if (e == arg[3] || *e != '\0' || !std::isfinite(interval_) || interval_ <= 0.0)
    style_fail(lmp, "Fix progress %s: seconds must be a number > 0; got '%s'", id, arg[3]);
  const char *label = "run";
  for (int iarg = 4; iarg < narg; iarg += 2) {
    if (strcmp(arg[iarg], "end") == 0) {
      if (iarg + 1 >= narg) style_fail(lmp, "Fix progress %s: end needs the last step of the work (>= 0)", id);
      const double v = strtod(arg[iarg + 1], &e);
      if (e == arg[iarg + 1] || *e != '\0' || !(v >= 0.0) || v > 9e18 || v != floor(v))
        style_fail(lmp, "Fix progress %s: end must be a whole step number >= 0; got '%s'", id, arg[iarg + 1]);
      end_step_ = static_cast<bigint>(v);
    } else if (strcmp(arg[iarg], "label") == 0) {
      if (iarg + 1 >= narg) style_fail(lmp, "Fix progress %s: label needs a word", id);
      label = arg[iarg + 1];
    } else {
      style_fail(lmp, "Fix progress %s: unknown keyword '%s' (allowed: end, label)", id, arg[iarg]);
    }
  }
  label_ = new char[strlen(label) + 1];
  strcpy(label_, label);
}

FixProgress::~FixProgress()
{
  delete[] label_;
}

int FixProgress::setmask()
{
  return END_OF_STEP;
}

void FixProgress::setup(int)
{
  // The clock starts at the first run after the fix is defined; later runs
  // (a deck running in chunks) continue the count.
  if (!started_) {
    started_ = true;
    t_last_ = MPI_Wtime();
    step_last_ = update->ntimestep;
  }
}

void FixProgress::end_of_step()
{
  if (comm->me != 0) return;
  const double now = MPI_Wtime();
  if (now - t_last_ < interval_) return;
  const bigint step = update->ntimestep;
  const double rate = (step - step_last_) / (now - t_last_);
  // Simulated time as LIGGGHTS keeps it across changes of the step (the
  // drop's sink runs at a longer one): step x dt would be wrong after one.
  // The end: the steps left at the step now.
  const double t = update->get_cur_time();
  const double left = end_step_ > step ? static_cast<double>(end_step_ - step) : 0.0;
  const double t_end = end_step_ >= 0 ? t + left * update->dt : -1.0;
  const std::string s = Progress::line(label_, t, t_end, rate, left);
  if (screen) {
    fprintf(screen, "%s\n", s.c_str());
    fflush(screen);
  }
  if (logfile) fprintf(logfile, "%s\n", s.c_str());
  t_last_ = now;
  step_last_ = step;
}
