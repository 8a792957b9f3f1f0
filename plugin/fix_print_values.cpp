/* ----------------------------------------------------------------------
   fix print/values (docs/fix_print_values.md)

   fix ID group-ID print/values N file|append FILE value1 value2 ...
                                [title text|none] [format fmt]
     value = c_ID, c_ID[k], f_ID, f_ID[k] or v_name (equal-style)

   A row at the end of every step that is a multiple of N, and at the setup
   of a run whose step is one and has no row yet (the state a run starts
   from, t = 0 for the drop). Every rank reads the values (computes sum
   over ranks); rank 0 writes.
------------------------------------------------------------------------- */

#include "fix_print_values.h"

#include <mpi.h>

#include <cmath>
#include <cstdlib>
#include <cstring>

#include "comm.h"
#include "modify.h"
#include "style_error.h"
#include "update.h"

using namespace LAMMPS_NS;
using namespace FixConst;

bool PrintValues::valid_format(const char *fmt)
{
  int conversions = 0;
  for (const char *p = fmt; *p; p++) {
    if (*p != '%') continue;
    if (p[1] == '%') {
      p++;
      continue;
    }
    p++;
    while (*p && strchr("-+ #0", *p)) p++;
    while (*p >= '0' && *p <= '9') p++;
    if (*p == '.') {
      p++;
      while (*p >= '0' && *p <= '9') p++;
    }
    if (!*p || !strchr("eEfFgGaA", *p)) return false;
    conversions++;
  }
  return conversions == 1;
}

FixPrintValues::FixPrintValues(LAMMPS *lmp, int narg, char **arg) :
  Fix(lmp, narg, arg),
  format_("%.15g"),
  fp_(NULL),
  written_step_(-1)
{
  who_ = std::string("Fix print/values ") + id;
  const char *w = who_.c_str();
  if (narg < 7)
    style_fail(lmp, "%s: needs N, file or append, a file name and at least one value: fix ID group "
               "print/values N file|append FILE value1 ... [title text|none] [format fmt] (value = c_ID, "
               "c_ID[k], f_ID, f_ID[k], v_name)", w);
  char *e = NULL;
  const double n = strtod(arg[3], &e);
  if (e == arg[3] || *e != '\0' || !(n >= 1.0) || n > 2e9 || n != std::floor(n))
    style_fail(lmp, "%s: N (steps between rows) must be a whole number >= 1; got '%s'", w, arg[3]);
  nevery = static_cast<int>(n);
  const bool append = strcmp(arg[4], "append") == 0;
  if (!append && strcmp(arg[4], "file") != 0)
    style_fail(lmp, "%s: after N comes file (a new file) or append (to the end of one); got '%s'", w, arg[4]);

  int iarg = 6;
  for (; iarg < narg && GlobalValues::is_value(arg[iarg]); iarg++)
    values_.push_back(GlobalValues::parse(lmp, w, arg[iarg]));
  if (values_.empty())
    style_fail(lmp, "%s: needs at least one value (c_ID, c_ID[k], f_ID, f_ID[k], v_name) after the file name; "
               "got '%s'", w, arg[6]);
  std::string title = "#";
  for (int k = 6; k < iarg; k++) title += std::string(" ") + arg[k];
  bool has_title = true;
  for (; iarg < narg; iarg += 2) {
    const char *key = arg[iarg];
    if (strcmp(key, "title") && strcmp(key, "format"))
      style_fail(lmp, "%s: '%s' is neither a value (c_ID, c_ID[k], f_ID, f_ID[k], v_name) nor a keyword "
                 "(title, format)", w, key);
    if (iarg + 1 >= narg) style_fail(lmp, "%s: keyword %s needs a value", w, key);
    if (!strcmp(key, "title")) {
      has_title = strcmp(arg[iarg + 1], "none") != 0;
      title = arg[iarg + 1];
    } else {
      if (!PrintValues::valid_format(arg[iarg + 1]))
        style_fail(lmp, "%s: format '%s' must hold one printf conversion of a number (e, f, g or a, as in "
                   "%%.15g)", w, arg[iarg + 1]);
      format_ = arg[iarg + 1];
    }
  }
  for (size_t k = 0; k < values_.size(); k++) GlobalValues::resolve(lmp, w, this, values_[k], false);

  int ok = 1;
  if (comm->me == 0) {
    fp_ = fopen(arg[5], append ? "a" : "w");
    ok = fp_ != NULL;
    if (fp_ && has_title) {
      fprintf(fp_, "%s\n", title.c_str());
      fflush(fp_);
    }
  }
  // every rank stops if rank 0 cannot write
  MPI_Bcast(&ok, 1, MPI_INT, 0, world);
  if (!ok) style_fail(lmp, "%s: cannot open '%s' to write", w, arg[5]);
}

FixPrintValues::~FixPrintValues()
{
  if (fp_) fclose(fp_);
}

int FixPrintValues::setmask()
{
  return END_OF_STEP;
}

void FixPrintValues::init()
{
  for (size_t k = 0; k < values_.size(); k++) GlobalValues::resolve(lmp, who_.c_str(), this, values_[k], true);
}

void FixPrintValues::setup(int)
{
  if (update->ntimestep % nevery == 0 && written_step_ != update->ntimestep) write_row();
}

void FixPrintValues::end_of_step()
{
  write_row();
}

void FixPrintValues::write_row()
{
  modify->clearstep_compute();
  row_.clear();
  char buf[128];
  for (size_t k = 0; k < values_.size(); k++) {
    const double x = GlobalValues::read(lmp, who_.c_str(), values_[k]);
    snprintf(buf, sizeof(buf), format_.c_str(), x);
    if (k) row_ += ' ';
    row_ += buf;
  }
  written_step_ = update->ntimestep;
  modify->addstep_compute((update->ntimestep / nevery + 1) * nevery);
  if (fp_) {
    fputs(row_.c_str(), fp_);
    fputc('\n', fp_);
    fflush(fp_);
  }
}
