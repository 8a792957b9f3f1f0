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

#include "compute.h"
#include "input.h"
#include "modify.h"
#include "style_error.h"
#include "update.h"
#include "variable.h"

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

  for (int iarg = 4; iarg < narg; iarg++) {
    const char *a = arg[iarg];
    Value v;
    if (strncmp(a, "c_", 2) == 0) v.kind = COMPUTE;
    else if (strncmp(a, "f_", 2) == 0) v.kind = FIX;
    else if (strncmp(a, "v_", 2) == 0) v.kind = VARIABLE;
    else
      style_fail(lmp, "Fix sample/hold %s: value '%s' must be c_ID, c_ID[k], f_ID, f_ID[k] or v_name", id, a);
    const char *name = a + 2;
    const char *br = strchr(name, '[');
    size_t len = br ? static_cast<size_t>(br - name) : strlen(name);
    if (len == 0)
      style_fail(lmp, "Fix sample/hold %s: value '%s' has no ID after the prefix", id, a);
    v.index = 0;
    if (br) {
      if (v.kind == VARIABLE)
        style_fail(lmp, "Fix sample/hold %s: value '%s': a variable takes no index (v_name, equal-style)", id, a);
      const long k = strtol(br + 1, &e, 10);
      if (e == br + 1 || strcmp(e, "]") != 0 || k < 1)
        style_fail(lmp, "Fix sample/hold %s: value '%s': the index must be a whole number >= 1, as in c_ID[2]",
                   id, a);
      v.index = static_cast<int>(k);
    }
    v.id = new char[len + 1];
    memcpy(v.id, name, len);
    v.id[len] = '\0';
    v.which = -1;
    values_.push_back(v);
  }
  for (size_t k = 0; k < values_.size(); k++) resolve(values_[k], false);

  vector_flag = 1;
  size_vector = static_cast<int>(values_.size());
  global_freq = 1;
  extvector = -1;
  extlist = new int[size_vector];
  for (int k = 0; k < size_vector; k++) {
    const Value &v = values_[k];
    int ext = 0;
    if (v.kind == COMPUTE) {
      Compute *c = modify->compute[v.which];
      ext = v.index == 0 ? c->extscalar : (c->extvector >= 0 ? c->extvector : c->extlist[v.index - 1]);
    } else if (v.kind == FIX) {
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
  for (size_t k = 0; k < values_.size(); k++) delete[] values_[k].id;
  delete[] extlist;
}

int FixSampleHold::setmask()
{
  return END_OF_STEP;
}

/* Finds the source of a value and checks that it gives what is asked.
   Variables are checked at init() only (strict), since a deck may define
   them after the fix; sample() looks them up by name again. */
void FixSampleHold::resolve(Value &v, bool strict)
{
  if (v.kind == COMPUTE) {
    v.which = modify->find_compute(v.id);
    if (v.which < 0) style_fail(lmp, "Fix sample/hold %s: no compute with ID '%s'", id, v.id);
    Compute *c = modify->compute[v.which];
    if (v.index == 0 && !c->scalar_flag)
      style_fail(lmp, "Fix sample/hold %s: compute '%s' has no global scalar: give an element, c_%s[k]", id, v.id,
                 v.id);
    if (v.index > 0 && (!c->vector_flag || v.index > c->size_vector))
      style_fail(lmp, "Fix sample/hold %s: compute '%s' has no element %d of a global vector (it has %d)", id, v.id,
                 v.index, c->vector_flag ? c->size_vector : 0);
  } else if (v.kind == FIX) {
    v.which = modify->find_fix(v.id);
    if (v.which < 0) style_fail(lmp, "Fix sample/hold %s: no fix with ID '%s'", id, v.id);
    Fix *f = modify->fix[v.which];
    if (f == this) style_fail(lmp, "Fix sample/hold %s: a value reads the fix itself", id);
    if (v.index == 0 && !f->scalar_flag)
      style_fail(lmp, "Fix sample/hold %s: fix '%s' has no global scalar: give an element, f_%s[k]", id, v.id, v.id);
    if (v.index > 0 && (!f->vector_flag || v.index > f->size_vector))
      style_fail(lmp, "Fix sample/hold %s: fix '%s' has no element %d of a global vector (it has %d)", id, v.id,
                 v.index, f->vector_flag ? f->size_vector : 0);
    if (f->global_freq != 1)
      style_fail(lmp, "Fix sample/hold %s: fix '%s' gives its global values every %d steps only; sample/hold "
                 "reads fixes whose values are current on every step", id, v.id, f->global_freq);
  } else if (strict) {
    v.which = input->variable->find(v.id);
    if (v.which < 0) style_fail(lmp, "Fix sample/hold %s: no variable '%s'", id, v.id);
    if (!input->variable->equalstyle(v.which))
      style_fail(lmp, "Fix sample/hold %s: variable '%s' is not equal-style", id, v.id);
  }
}

void FixSampleHold::init()
{
  for (size_t k = 0; k < values_.size(); k++) resolve(values_[k], true);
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
  for (size_t k = 0; k < values_.size(); k++) {
    const Value &v = values_[k];
    double x = 0.0;
    if (v.kind == COMPUTE) {
      Compute *c = modify->compute[v.which];
      if (v.index == 0) {
        if (!(c->invoked_flag & INVOKED_SCALAR)) {
          c->compute_scalar();
          c->invoked_flag |= INVOKED_SCALAR;
        }
        x = c->scalar;
      } else {
        if (!(c->invoked_flag & INVOKED_VECTOR)) {
          c->compute_vector();
          c->invoked_flag |= INVOKED_VECTOR;
        }
        x = c->vector[v.index - 1];
      }
    } else if (v.kind == FIX) {
      Fix *f = modify->fix[v.which];
      x = v.index == 0 ? f->compute_scalar() : f->compute_vector(v.index - 1);
    } else {
      // by name at every sample: LIGGGHTS moves a redefined variable to the
      // end of its list, so an index found before a redefinition between runs
      // (the drop deck redefines its loop variables) would read another one
      const int iv = input->variable->find(v.id);
      if (iv < 0 || !input->variable->equalstyle(iv))
        style_fail(lmp, "Fix sample/hold %s: variable '%s' is gone or no longer equal-style", id, v.id);
      x = input->variable->compute_equal(iv);
    }
    held_[k] = x;
  }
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
