/* ----------------------------------------------------------------------
   fix sample/hold (docs/fix_sample_hold.md)

   fix ID group-ID sample/hold N value1 value2 ...
     value = c_ID, c_ID[k], f_ID, f_ID[k] or v_name (equal-style)

   Global vector: value k as sampled at the latest sample, readable on
   every step. Samples: at the end of every step that is a multiple of N,
   at the last step of every run, and at the setup of a run unless its
   step has been sampled already (the end of the run before it).
------------------------------------------------------------------------- */

#include "fix_sample_hold.h"

#include <cmath>
#include <cstdlib>
#include <cstring>

#include "modify.h"
#include "style_error.h"
#include "update.h"

using namespace LAMMPS_NS;
using namespace FixConst;

FixSampleHold::FixSampleHold(LAMMPS *lmp, int narg, char **arg) :
  Fix(lmp, narg, arg),
  period_(0),
  sampled_step_(-1)
{
  if (narg < 5)
    style_fail(lmp, "Fix sample/hold %s: needs the steps between samples and at least one value: "
               "fix ID group sample/hold N value1 value2 ... (value = c_ID, c_ID[k], f_ID, f_ID[k], v_name)", id);
  char *e = NULL;
  const double n = strtod(arg[3], &e);
  if (e == arg[3] || *e != '\0' || !(n >= 1.0) || n > 2e9 || n != std::floor(n))
    style_fail(lmp, "Fix sample/hold %s: N (steps between samples) must be a whole number >= 1; got '%s'", id,
               arg[3]);
  period_ = static_cast<bigint>(n);

  who_ = std::string("Fix sample/hold ") + id;
  for (int iarg = 4; iarg < narg; iarg++) values_.push_back(GlobalValues::parse(lmp, who_.c_str(), arg[iarg]));
  for (size_t k = 0; k < values_.size(); k++) GlobalValues::resolve(lmp, who_.c_str(), this, values_[k], false);

  vector_flag = 1;
  size_vector = static_cast<int>(values_.size());
  global_freq = 1;
  extvector = -1;
  extlist = new int[size_vector];
  for (int k = 0; k < size_vector; k++) {
    const GlobalValues::Value &v = values_[k];
    int ext = 0;
    if (v.kind == GlobalValues::COMPUTE) {
      Compute *c = modify->compute[v.which];
      ext = v.index == 0 ? c->extscalar : (c->extvector >= 0 ? c->extvector : c->extlist[v.index - 1]);
    } else if (v.kind == GlobalValues::FIX) {
      Fix *f = modify->fix[v.which];
      ext = v.index == 0 ? f->extscalar : (f->extvector >= 0 ? f->extvector : f->extlist[v.index - 1]);
    }
    extlist[k] = ext;
  }
  held_.assign(values_.size(), 0.0);
  nevery = 1;
}

FixSampleHold::~FixSampleHold()
{
  delete[] extlist;
}

int FixSampleHold::setmask()
{
  return END_OF_STEP;
}

void FixSampleHold::init()
{
  for (size_t k = 0; k < values_.size(); k++) GlobalValues::resolve(lmp, who_.c_str(), this, values_[k], true);
}

void FixSampleHold::setup(int)
{
  // At the setup of a run that continues the previous one at the same step
  // (run N pre no in chunks) the values held are that step's already.
  if (sampled_step_ != update->ntimestep) sample();
}

void FixSampleHold::end_of_step()
{
  const bigint step = update->ntimestep;
  if (step % period_ == 0 || step == update->laststep) sample();
}

void FixSampleHold::sample()
{
  modify->clearstep_compute();
  for (size_t k = 0; k < values_.size(); k++) held_[k] = GlobalValues::read(lmp, who_.c_str(), values_[k]);
  sampled_step_ = update->ntimestep;
  // the next sample, for computes that need to know it in advance
  bigint next = (update->ntimestep / period_ + 1) * period_;
  if (update->laststep > update->ntimestep && update->laststep < next) next = update->laststep;
  modify->addstep_compute(next);
}

double FixSampleHold::compute_vector(int n)
{
  if (sampled_step_ < 0)
    style_fail(lmp, "Fix sample/hold %s: read before its first sample (a run, even run 0, samples at its setup)",
               id);
  return held_[n];
}
