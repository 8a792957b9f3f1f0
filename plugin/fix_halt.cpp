/* ----------------------------------------------------------------------
   fix halt (docs/fix_halt.md)

   fix ID group-ID halt N v_name operator value [repeat K]
                                 [error hard|continue] [message yes|no]

   How the run ends. Verlet::run of LIGGGHTS 3.8 steps a fixed count and
   leaves its loop early only when SignalHandler::request_quit is set
   without a pending restart request: the way SIGINT/SIGTERM end a run at
   the end of a step. The fix raises that flag at the end of the step where
   the condition is met and lowers it in post_run(), which Verlet::cleanup
   calls before the run command returns; so the input script goes on, which
   a real signal would not let it do. A flag the fix did not raise (a real
   signal) is left alone.
   At that step it also makes the step the run's last (update->laststep),
   as LIGGGHTS does itself for a signal, so that the thermo output and every
   fix defined after this one treat it as the end of the run.
------------------------------------------------------------------------- */

#include "fix_halt.h"

#include <cmath>
#include <cstdlib>
#include <cstring>

#include "comm.h"
#include "input.h"
#include "modify.h"
#include "output.h"
#include "signal_handling.h"
#include "style_error.h"
#include "update.h"
#include "variable.h"

using namespace LAMMPS_NS;
using namespace FixConst;

namespace {

// in the order of Halt::Op
const char *const OP_NAMES[] = {"<", "<=", ">", ">=", "==", "!="};

}  // namespace

bool Halt::parse_op(const char *s, Op &op)
{
  for (int k = 0; k < 6; k++)
    if (strcmp(s, OP_NAMES[k]) == 0) {
      op = static_cast<Op>(k);
      return true;
    }
  return false;
}

const char *Halt::op_name(Op op)
{
  return OP_NAMES[op];
}

bool Halt::holds(double value, Op op, double threshold)
{
  switch (op) {
    case LT: return value < threshold;
    case LE: return value <= threshold;
    case GT: return value > threshold;
    case GE: return value >= threshold;
    case EQ: return value == threshold;
    case NE: return value != threshold;
  }
  return false;
}

namespace {

const char *USAGE = "fix ID group halt N v_name operator value [repeat K] [error hard|continue] [message yes|no]";

bool whole_number(const char *s, double lo, double hi, double &out)
{
  char *e = NULL;
  out = strtod(s, &e);
  return e != s && *e == '\0' && out >= lo && out <= hi && out == std::floor(out);
}

}  // namespace

FixHalt::FixHalt(LAMMPS *lmp, int narg, char **arg) :
  Fix(lmp, narg, arg),
  var_(NULL),
  op_(Halt::GT),
  threshold_(0.0),
  repeat_(1),
  hard_(true),
  message_(true),
  count_(0),
  last_value_(0.0),
  halt_step_(-1),
  owns_quit_(false)
{
  if (narg < 7) style_fail(lmp, "Fix halt %s: needs N, a variable, an operator and a value: %s", id, USAGE);
  double n = 0.0;
  if (!whole_number(arg[3], 1.0, 2e9, n))
    style_fail(lmp, "Fix halt %s: N (steps between checks) must be a whole number >= 1; got '%s'", id, arg[3]);
  nevery = static_cast<int>(n);

  if (strncmp(arg[4], "v_", 2) != 0 || arg[4][2] == '\0') {
    if (!strcmp(arg[4], "bondmax") || !strcmp(arg[4], "tlimit") || !strcmp(arg[4], "diskfree"))
      style_fail(lmp, "Fix halt %s: attribute '%s' of LAMMPS' fix halt is not offered here; "
                 "give an equal-style variable as v_name", id, arg[4]);
    style_fail(lmp, "Fix halt %s: the attribute must be an equal-style variable, v_name; got '%s'", id, arg[4]);
  }
  var_ = new char[strlen(arg[4] + 2) + 1];
  strcpy(var_, arg[4] + 2);

  if (!Halt::parse_op(arg[5], op_))
    style_fail(lmp, "Fix halt %s: operator must be one of < <= > >= == != ; got '%s'", id, arg[5]);
  char *e = NULL;
  threshold_ = strtod(arg[6], &e);
  if (e == arg[6] || *e != '\0' || !std::isfinite(threshold_))
    style_fail(lmp, "Fix halt %s: the value to compare with must be a finite number; got '%s'", id, arg[6]);

  for (int iarg = 7; iarg < narg; iarg += 2) {
    const char *key = arg[iarg];
    if (strcmp(key, "repeat") && strcmp(key, "error") && strcmp(key, "message"))
      style_fail(lmp, "Fix halt %s: unknown keyword '%s' (allowed: repeat, error, message)", id, key);
    if (iarg + 1 >= narg) style_fail(lmp, "Fix halt %s: keyword %s needs a value", id, key);
    const char *val = arg[iarg + 1];
    if (!strcmp(key, "repeat")) {
      if (!whole_number(val, 1.0, 2e9, n))
        style_fail(lmp, "Fix halt %s: repeat K (consecutive checks) must be a whole number >= 1; got '%s'", id,
                   val);
      repeat_ = static_cast<int>(n);
    } else if (!strcmp(key, "error")) {
      if (!strcmp(val, "hard"))
        hard_ = true;
      else if (!strcmp(val, "continue"))
        hard_ = false;
      else if (!strcmp(val, "soft"))
        style_fail(lmp, "Fix halt %s: error soft (LAMMPS: skip the later runs too) is not offered; "
                   "error continue stops this run and lets the script go on", id);
      else
        style_fail(lmp, "Fix halt %s: error must be hard or continue; got '%s'", id, val);
    } else {
      if (!strcmp(val, "yes"))
        message_ = true;
      else if (!strcmp(val, "no"))
        message_ = false;
      else
        style_fail(lmp, "Fix halt %s: message must be yes or no; got '%s'", id, val);
    }
  }

  scalar_flag = 1;
  vector_flag = 1;
  size_vector = 3;
  global_freq = 1;
  extscalar = 0;
  extvector = 0;
  restart_global = 1;
}

FixHalt::~FixHalt()
{
  // A fix deleted between a halt and the end of its run cannot happen (no
  // command runs in between), but never leave the flag raised.
  if (owns_quit_) SignalHandler::request_quit = false;
  delete[] var_;
}

int FixHalt::setmask()
{
  return END_OF_STEP;
}

// fix_modify ID repeat K: a deck that changes the time step between runs
// keeps a condition's duration in seconds (the drop's rest after its sink
// step); the consecutive checks counted so far stay counted.
int FixHalt::modify_param(int narg, char **arg)
{
  if (strcmp(arg[0], "repeat") != 0)
    style_fail(lmp, "fix_modify %s: unknown keyword '%s' (fix halt takes repeat K)", id, arg[0]);
  double n = 0.0;
  if (narg < 2 || !whole_number(arg[1], 1.0, 2e9, n))
    style_fail(lmp, "fix_modify %s repeat: K (consecutive checks) must be a whole number >= 1; got '%s'", id,
               narg < 2 ? "" : arg[1]);
  repeat_ = static_cast<int>(n);
  return 2;
}

void FixHalt::init()
{
  const int iv = input->variable->find(var_);
  if (iv < 0) style_fail(lmp, "Fix halt %s: no variable '%s'", id, var_);
  if (!input->variable->equalstyle(iv)) style_fail(lmp, "Fix halt %s: variable '%s' is not equal-style", id, var_);
}

double FixHalt::evaluate()
{
  // by name at every check: LIGGGHTS moves a redefined variable to the end
  // of its list, and a run with `pre no` does not call init()
  const int iv = input->variable->find(var_);
  if (iv < 0 || !input->variable->equalstyle(iv))
    style_fail(lmp, "Fix halt %s: variable '%s' is gone or no longer equal-style", id, var_);
  modify->clearstep_compute();
  const double v = input->variable->compute_equal(iv);
  modify->addstep_compute(update->ntimestep + nevery);
  return v;
}

void FixHalt::end_of_step()
{
  const bigint step = update->ntimestep;
  last_value_ = evaluate();
  count_ = Halt::holds(last_value_, op_, threshold_) ? count_ + 1 : 0;
  if (count_ < repeat_) return;

  char what[512];
  if (repeat_ > 1)
    snprintf(what, sizeof(what), "v_%s %s %.10g at %d consecutive checks (every %d steps); the last at step "
             BIGINT_FORMAT " (value %.17g)", var_, Halt::op_name(op_), threshold_, repeat_, nevery, step,
             last_value_);
  else
    snprintf(what, sizeof(what), "v_%s %s %.10g at step " BIGINT_FORMAT " (value %.17g)", var_,
             Halt::op_name(op_), threshold_, step, last_value_);
  if (hard_) style_fail(lmp, "Fix halt %s: %s", id, what);

  if (message_ && comm->me == 0) {
    if (screen) fprintf(screen, "Fix halt %s: %s: the run stops here\n", id, what);
    if (logfile) fprintf(logfile, "Fix halt %s: %s: the run stops here\n", id, what);
  }
  halt_step_ = step;
  update->laststep = step;
  output->next_thermo = step;
  output->next = step;
  if (!SignalHandler::request_quit) {
    SignalHandler::request_quit = true;
    owns_quit_ = true;
  }
}

void FixHalt::post_run()
{
  if (owns_quit_) {
    SignalHandler::request_quit = false;
    owns_quit_ = false;
  }
  if (halt_step_ >= 0 && halt_step_ == update->laststep && update->ntimestep != halt_step_)
    style_warn(lmp, "Fix halt %s: could not stop the run at step " BIGINT_FORMAT " (a restart asked for by a "
               "signal was pending); it ended at step " BIGINT_FORMAT, id, halt_step_, update->ntimestep);
  // the step count of the run as it was done (Finish prints it)
  if (halt_step_ == update->ntimestep) update->nsteps = static_cast<int>(update->ntimestep - update->firststep);
}

// 1 if this fix stopped the run that ended at the current step, else 0.
double FixHalt::compute_scalar()
{
  return halt_step_ >= 0 && halt_step_ == update->ntimestep ? 1.0 : 0.0;
}

// [1] as the scalar; [2] the consecutive checks, up to the last, at which
// the condition held; [3] the variable at the last check.
double FixHalt::compute_vector(int n)
{
  if (n == 0) return compute_scalar();
  if (n == 1) return static_cast<double>(count_);
  return last_value_;
}

// The count goes into the restart file, so that a continued run needs the
// same number of checks as an uninterrupted one.
void FixHalt::write_restart(FILE *fp)
{
  if (comm->me == 0) {
    const double d[2] = {static_cast<double>(count_), last_value_};
    const int size = 2 * sizeof(double);
    fwrite(&size, sizeof(int), 1, fp);
    fwrite(d, sizeof(double), 2, fp);
  }
}

void FixHalt::restart(char *buf)
{
  const double *d = reinterpret_cast<const double *>(buf);
  count_ = static_cast<bigint>(d[0]);
  last_value_ = d[1];
}
