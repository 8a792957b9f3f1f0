/* ----------------------------------------------------------------------
   fix damping/local: PFC-style local non-viscous damping.
   Manual page: docs/fix_damping_local.md

   Where it acts in a time step (see Verlet::run):
     initial_integrate  v(t) -> v(t+dt/2), x(t) -> x(t+dt)
     force_clear, pair forces, post_force (gravity, walls, ... in input order)
     pre_final_integrate  <- here: F is complete whatever the order of the
                             fixes, and v is the half-step velocity v(t+dt/2)
     final_integrate    v(t+dt/2) -> v(t+dt)
   The damped force stays in atom->f and so also drives the first half of the
   next step, exactly as in PFC's central-difference scheme. After a setup
   (every `run`) the forces are computed anew, so they are damped once more in
   pre_initial_integrate, after every fix has finished its setup.
------------------------------------------------------------------------- */

#include "fix_damping_local.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "fix_property_atom.h"
#include "force.h"
#include "modify.h"
#include "neighbor.h"
#include "output.h"
#include "update.h"

using namespace LAMMPS_NS;
using namespace FixConst;

namespace {

// Moment of inertia prefactors, as in fix nve/sphere.
const double INERTIA_SPHERE = 0.4;
const double INERTIA_DISC = 0.5;

}  // namespace

/* ---------------------------------------------------------------------- */

FixDampingLocal::FixDampingLocal(LAMMPS *lmp, int narg, char **arg) :
  Fix(lmp, narg, arg),
  ntypes_(0),
  alpha_(NULL), beta_(NULL), e_trans_(NULL), e_rot_(NULL), e_all_(NULL),
  setup_pending_(false),
  signs_step_(-1),
  signs_id_(NULL),
  signs_(NULL),
  ncomp_(0), maxcomp_(0), cache_valid_(false), cache_dt_(0.0), masses_vary_(false),
  cum_empty_(true),
  ca_(NULL), cb_(NULL), cm_(NULL), ci_(NULL),
  cum_a_(NULL), cum_b_(NULL), last_a_(NULL), last_b_(NULL)
{
  if (!atom->radius_flag || !atom->rmass_flag || !atom->omega_flag || !atom->torque_flag)
    fail("Fix damping/local requires atom attributes radius, rmass, omega and torque: use "
         "atom_style sphere (or granular); the current atom_style has no angular velocity or "
         "torque to damp");

  ntypes_ = atom->ntypes;
  alpha_ = new double[ntypes_ + 1];
  beta_ = new double[ntypes_ + 1];
  e_trans_ = new double[ntypes_ + 1];
  e_rot_ = new double[ntypes_ + 1];
  e_all_ = new double[2 * (ntypes_ + 1)];
  for (int t = 0; t <= ntypes_; t++) alpha_[t] = beta_[t] = e_trans_[t] = e_rot_[t] = 0.0;

  parse_coefficients(narg - 3, &arg[3]);

  scalar_flag = 1;
  vector_flag = 1;
  size_vector = ntypes_ + 2;
  global_freq = 1;
  extscalar = 1;
  extvector = 1;
  restart_global = 1;

  std::string sid = std::string("damping_local_signs_") + id;
  signs_id_ = new char[sid.size() + 1];
  strcpy(signs_id_, sid.c_str());
}

/* ---------------------------------------------------------------------- */

FixDampingLocal::~FixDampingLocal()
{
  delete[] alpha_;
  delete[] beta_;
  delete[] e_trans_;
  delete[] e_rot_;
  delete[] e_all_;
  delete[] signs_id_;
  free_components();
}

/* ----------------------------------------------------------------------
   syntax: a_1 ... a_N [rotation b_1 ... b_N], N = number of atom types
------------------------------------------------------------------------- */

void FixDampingLocal::parse_coefficients(int narg, char **arg)
{
  int iarg = parse_list(narg, arg, 0, "force", alpha_);
  if (iarg == narg) {
    // Default: moments are damped like forces.
    for (int t = 1; t <= ntypes_; t++) beta_[t] = alpha_[t];
    return;
  }
  parse_list(narg, arg, iarg + 1, "rotation", beta_);
}

/* ----------------------------------------------------------------------
   One coefficient per atom type from arg[iarg...] into coef[1..ntypes];
   stops at the keyword 'rotation' and returns its index (or narg).
------------------------------------------------------------------------- */

int FixDampingLocal::parse_list(int narg, char **arg, int iarg, const char *what, double *coef)
{
  char msg[512];
  const bool forces = strcmp(what, "force") == 0;
  int n = 0;
  for (; iarg < narg && strcmp(arg[iarg], "rotation") != 0; iarg++) {
    if (n == ntypes_) {
      snprintf(msg, sizeof(msg),
               "Fix damping/local %s: unexpected argument '%s' after the %d %s coefficients "
               "(one per atom type)%s", id, arg[iarg], ntypes_, what,
               forces ? "; the only keyword is 'rotation'" : "");
      fail(msg);
    }
    n++;
    coef[n] = parse_one(arg[iarg], what, n);
  }
  if (!forces && iarg < narg) {
    snprintf(msg, sizeof(msg), "Fix damping/local %s: keyword 'rotation' given twice", id);
    fail(msg);
  }
  if (n != ntypes_) {
    snprintf(msg, sizeof(msg),
             "Fix damping/local %s: expected %d %s coefficients%s (one per atom type, the box "
             "has %d types), got %d", id, ntypes_, what,
             forces ? "" : " after keyword 'rotation'", ntypes_, n);
    fail(msg);
  }
  return iarg;
}

/* ---------------------------------------------------------------------- */

double FixDampingLocal::parse_one(const char *text, const char *what, int type)
{
  char msg[512];
  char *end = NULL;
  const double value = strtod(text, &end);
  if (end == text || *end != '\0') {
    snprintf(msg, sizeof(msg),
             "Fix damping/local %s: %s coefficient for atom type %d is '%s', which is not a "
             "number (allowed range [0, 1])", id, what, type, text);
    fail(msg);
  }
  if (!(value >= 0.0 && value <= 1.0)) {
    snprintf(msg, sizeof(msg),
             "Fix damping/local %s: %s coefficient for atom type %d is %s, outside the allowed "
             "range [0, 1]", id, what, type, text);
    fail(msg);
  }
  return value;
}

/* ----------------------------------------------------------------------
   Error::all without its random "special message": LIGGGHTS 3.8 builds that
   message in a temporary string and prints it after it is freed, so one error
   in five ends with a line of garbage. Called by all ranks, like Error::all.
------------------------------------------------------------------------- */

void FixDampingLocal::fail(const char *msg)
{
  if (comm->me == 0) {
    if (screen) fprintf(screen, "ERROR: %s\n", msg);
    if (logfile) fprintf(logfile, "ERROR: %s\n", msg);
  }
  error->done();
}

/* ---------------------------------------------------------------------- */

int FixDampingLocal::setmask()
{
  int mask = 0;
  mask |= PRE_EXCHANGE;
  mask |= PRE_INITIAL_INTEGRATE;
  mask |= PRE_FINAL_INTEGRATE;
  mask |= POST_RUN;
  return mask;
}

/* ----------------------------------------------------------------------
   The signs of the half-step velocity used at the last step of a run are the
   one piece of state that positions and velocities do not carry: the next
   run (or a run read from a restart file) needs them to damp the recomputed
   forces exactly as an uninterrupted run would. They live in an internal
   fix property/atom, which migrates with the atoms and goes into restart files.
------------------------------------------------------------------------- */

void FixDampingLocal::post_create()
{
  const int ifix = modify->find_fix(signs_id_);
  if (ifix >= 0) {
    signs_ = static_cast<FixPropertyAtom *>(modify->fix[ifix]);
    return;
  }
  const char *fixarg[9];
  fixarg[0] = signs_id_;
  fixarg[1] = "all";
  fixarg[2] = "property/atom";
  fixarg[3] = signs_id_;
  fixarg[4] = "scalar";
  fixarg[5] = "yes";   // written to restart files
  fixarg[6] = "no";    // ghosts do not need it
  fixarg[7] = "no";
  fixarg[8] = "-1";    // no stored signs yet
  signs_ = modify->add_fix_property_atom(9, const_cast<char **>(fixarg), style);
}

/* ---------------------------------------------------------------------- */

void FixDampingLocal::pre_delete(bool unfixflag)
{
  if (unfixflag && modify->find_fix(signs_id_) >= 0) modify->delete_fix(signs_id_);
}

/* ---------------------------------------------------------------------- */

void FixDampingLocal::init()
{
  if (strstr(update->integrate_style, "respa"))
    fail("Fix damping/local does not support run_style respa");

  // The pointer may be stale if the internal fix was deleted or replaced.
  const int isigns = modify->find_fix(signs_id_);
  signs_ = isigns >= 0 ? static_cast<FixPropertyAtom *>(modify->fix[isigns]) : NULL;

  masses_vary_ = false;
  for (int i = 0; i < modify->nfix; i++)
    if (modify->fix[i]->rad_mass_vary_flag) masses_vary_ = true;

  const int me = modify->find_fix(id);
  if (comm->me == 0) {
    for (int i = me + 1; i < modify->nfix; i++) {
      if (!(modify->fmask[i] & PRE_FINAL_INTEGRATE) || i == isigns) continue;
      char msg[512];
      snprintf(msg, sizeof(msg),
               "Fix damping/local %s: fix %s (%s) acts at pre_final_integrate after it; forces "
               "it adds there are not damped. Define fix damping/local after it.",
               id, modify->fix[i]->id, modify->fix[i]->style);
      error->warning(FLERR, msg);
    }
  }
}

/* ----------------------------------------------------------------------
   Energy book-keeping.

   The damping force Fd(t) acts through the half kick before t and the one
   after it; its work over each is dt/2 Fd(t).v(t), with v(t) the on-step
   velocity. Summed, this is the trapezoidal rule of velocity Verlet: exact
   for constant forces, and otherwise off from the measured mechanical energy
   only by the scheme's O(dt^2) energy error.

   To keep the per-type sums out of the loop of every step, the work is kept
   per force component: cum_ holds dt P for each point since the last flush,
   last_ the power P of the latest point, whose second half is not done yet
   at an output time. The arrays follow LIGGGHTS' atom order, so they are
   flushed into the per-type totals before the atoms are reordered
   (pre_exchange, which precedes every exchange and sort) and at the end of
   every run (post_run: the next setup recomputes, and counts, the pending
   second half).
------------------------------------------------------------------------- */

void FixDampingLocal::setup(int /*vflag*/)
{
  // Other fixes may still add setup forces after this one; wait for all.
  setup_pending_ = true;
  cache_valid_ = false;
}

/* ---------------------------------------------------------------------- */

void FixDampingLocal::setup_pre_exchange()
{
  flush(false);
}

/* ---------------------------------------------------------------------- */

void FixDampingLocal::pre_exchange()
{
  flush(true);
}

/* ---------------------------------------------------------------------- */

void FixDampingLocal::post_run()
{
  flush(false);
}

/* ---------------------------------------------------------------------- */

void FixDampingLocal::pre_initial_integrate()
{
  if (!setup_pending_) return;
  setup_pending_ = false;
  // The forces of the setup, complete now. Verlet::run has already advanced
  // ntimestep, so they belong to the step before. The first half of their
  // work was counted by the previous run; count the second half.
  prepare_components();
  if (signs_ && signs_step_ == update->ntimestep - 1)
    damp_components<true, false>(0.5, 0.0);
  else
    damp_components<false, false>(0.5, 0.0);
}

/* ---------------------------------------------------------------------- */

void FixDampingLocal::pre_final_integrate()
{
  const bigint step = update->ntimestep;
  if (neighbor->ago == 0 || masses_vary_ || cache_dt_ != update->dt) cache_valid_ = false;
  prepare_components();
  if (signs_ && (step == update->laststep || output->restart_requested(step))) {
    damp_components<false, true>(1.0, 1.0);
    signs_step_ = step;
  } else {
    damp_fast();
  }
}

/* ----------------------------------------------------------------------
   Per-component arrays: coefficients (0 outside the group), dt/2 over the
   mass or the moment of inertia, and the energy arrays.
------------------------------------------------------------------------- */

void FixDampingLocal::free_components()
{
  double **arrays[8] = {&ca_, &cb_, &cm_, &ci_, &cum_a_, &cum_b_, &last_a_, &last_b_};
  for (int k = 0; k < 8; k++) {
    delete[] *arrays[k];
    *arrays[k] = NULL;
  }
  maxcomp_ = 0;
}

void FixDampingLocal::prepare_components()
{
  const int nlocal = atom->nlocal;
  const int n = 3 * nlocal;
  if (cache_valid_ && n == ncomp_) return;

  // Energies still held per component belong to the old order: keep them.
  if (n != ncomp_) flush(true);
  if (n > maxcomp_) {
    free_components();
    maxcomp_ = n + n / 4 + 3;
    double **arrays[8] = {&ca_, &cb_, &cm_, &ci_, &cum_a_, &cum_b_, &last_a_, &last_b_};
    for (int k = 0; k < 8; k++) *arrays[k] = new double[maxcomp_];
    for (int j = 0; j < maxcomp_; j++) cum_a_[j] = cum_b_[j] = last_a_[j] = last_b_[j] = 0.0;
  }

  const int *mask = atom->mask;
  const int *type = atom->type;
  const double *rmass = atom->rmass;
  const double *radius = atom->radius;
  const double dtf = 0.5 * update->dt * force->ftm2v;
  const double inertia = domain->dimension == 2 ? INERTIA_DISC : INERTIA_SPHERE;
  for (int i = 0; i < nlocal; i++) {
    const bool in = (mask[i] & groupbit) != 0;
    const double a = in ? alpha_[type[i]] : 0.0;
    const double b = in ? beta_[type[i]] : 0.0;
    const double dtfm = dtf / rmass[i];
    const double dtirot = dtf / (inertia * rmass[i] * radius[i] * radius[i]);
    for (int k = 0; k < 3; k++) {
      ca_[3 * i + k] = a;
      cb_[3 * i + k] = b;
      cm_[3 * i + k] = dtfm;
      ci_[3 * i + k] = dtirot;
    }
  }
  ncomp_ = n;
  cache_dt_ = update->dt;
  cache_valid_ = true;
}

/* ----------------------------------------------------------------------
   The ordinary step: damping and power over flat arrays (LIGGGHTS keeps its
   per-atom 3-vectors contiguous), with the signs of the half-step velocity.
   P = -Fd.(v + dtf F/m) is the power at the on-step velocity that
   final_integrate will produce.
------------------------------------------------------------------------- */

namespace {

// One flat loop over force (or moment) components. restrict on parameters is
// what lets GCC vectorise it without run-time alias checks. On x86-64, GCC
// also builds an AVX2 variant, picked at load time where the processor has
// it (4 components per instruction instead of 2, measured in
// docs/benchmarks.md); elsewhere the plain build is used.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && __GNUC__ >= 6 && \
    !defined(DAMPING_LOCAL_NO_TARGET_CLONES)
__attribute__((target_clones("avx2", "default")))
#endif
void damp_flat(int n, double dt, const double *__restrict coef,
               const double *__restrict kick, const double *__restrict vel,
               double *__restrict force, double *__restrict cum, double *__restrict last)
{
  for (int j = 0; j < n; j++) {
    const double fd = DampingLocal::force(coef[j], force[j], vel[j]);
    const double fnew = force[j] + fd;
    force[j] = fnew;
    const double p = -fd * (vel[j] + kick[j] * fnew);
    cum[j] += dt * p;
    last[j] = p;
  }
}

}  // namespace

void FixDampingLocal::damp_fast()
{
  const int n = 3 * atom->nlocal;
  if (n == 0) return;
  damp_flat(n, update->dt, ca_, cm_, atom->v[0], atom->f[0], cum_a_, last_a_);
  damp_flat(n, update->dt, cb_, ci_, atom->omega[0], atom->torque[0], cum_b_, last_b_);
  cum_empty_ = false;
}

/* ----------------------------------------------------------------------
   The general case, atom by atom: signs remembered from the end of the last
   run (USE_STORED) or stored for the next one (STORE). weight is the share
   of dt this point counts now; kick = 1 where the half kick to the on-step
   velocity is still to come, 0 where the velocity is on-step already (after
   a setup).
------------------------------------------------------------------------- */

template <bool USE_STORED, bool STORE>
void FixDampingLocal::damp_components(double weight, double kick)
{
  const int nlocal = atom->nlocal;
  double **f = atom->f;
  double **torque = atom->torque;
  double **v = atom->v;
  double **omega = atom->omega;
  double *code = signs_ ? signs_->vector_atom : NULL;
  const double dt = update->dt;

  for (int i = 0; i < nlocal; i++) {
    double s[6];
    if (USE_STORED && code[i] >= 0.0) {
      DampingLocal::decode_signs(code[i], s);
    } else {
      for (int k = 0; k < 3; k++) s[k] = v[i][k];
      for (int k = 0; k < 3; k++) s[3 + k] = omega[i][k];
    }
    if (STORE) code[i] = DampingLocal::encode_signs(v[i], omega[i]);

    for (int k = 0; k < 3; k++) {
      const int j = 3 * i + k;
      const double fd = DampingLocal::force(ca_[j], f[i][k], s[k]);
      f[i][k] += fd;
      const double pa = -fd * (v[i][k] + kick * cm_[j] * f[i][k]);
      const double md = DampingLocal::force(cb_[j], torque[i][k], s[3 + k]);
      torque[i][k] += md;
      const double pb = -md * (omega[i][k] + kick * ci_[j] * torque[i][k]);
      cum_a_[j] += weight * dt * pa;
      cum_b_[j] += weight * dt * pb;
      last_a_[j] = weight == 1.0 ? pa : 0.0;
      last_b_[j] = weight == 1.0 ? pb : 0.0;
    }
  }
  cum_empty_ = false;
}

/* ----------------------------------------------------------------------
   Energy held per component, summed per type into out_trans, out_rot
   (indices 1..ntypes). keep_full: count the latest point whole (its second
   half kick is done); otherwise only its first half.
------------------------------------------------------------------------- */

void FixDampingLocal::sum_components(bool keep_full, double *out_trans, double *out_rot)
{
  const int natoms = ncomp_ / 3 < atom->nlocal ? ncomp_ / 3 : atom->nlocal;
  const int *type = atom->type;
  const double half = keep_full ? 0.0 : 0.5 * update->dt;
  for (int i = 0; i < natoms; i++) {
    double ea = 0.0, eb = 0.0;
    for (int k = 0; k < 3; k++) {
      ea += cum_a_[3 * i + k] - half * last_a_[3 * i + k];
      eb += cum_b_[3 * i + k] - half * last_b_[3 * i + k];
    }
    out_trans[type[i]] += ea;
    out_rot[type[i]] += eb;
  }
}

void FixDampingLocal::flush(bool keep_full)
{
  if (cum_empty_) return;
  sum_components(keep_full, e_trans_, e_rot_);
  for (int j = 0; j < maxcomp_; j++) cum_a_[j] = cum_b_[j] = last_a_[j] = last_b_[j] = 0.0;
  cum_empty_ = true;
}

/* ----------------------------------------------------------------------
   e_all_ = MPI sum of the energies up to now: [1..N] by forces per type,
   [N+2..2N+1] by moments per type.
------------------------------------------------------------------------- */

void FixDampingLocal::sum_energies()
{
  const int n = ntypes_ + 1;
  double *local = new double[2 * n];
  for (int t = 0; t < n; t++) {
    local[t] = e_trans_[t];
    local[n + t] = e_rot_[t];
  }
  if (!cum_empty_) sum_components(false, local, local + n);
  MPI_Allreduce(local, e_all_, 2 * n, MPI_DOUBLE, MPI_SUM, world);
  delete[] local;
}

/* ----------------------------------------------------------------------
   scalar: energy dissipated since the fix was defined [energy units]
------------------------------------------------------------------------- */

double FixDampingLocal::compute_scalar()
{
  sum_energies();
  double total = 0.0;
  for (int t = 1; t <= ntypes_; t++) total += e_all_[t] + e_all_[ntypes_ + 1 + t];
  return total;
}

/* ----------------------------------------------------------------------
   vector: 1..N energy dissipated on atoms of type 1..N (forces + moments),
   N+1 by forces on all types, N+2 by moments on all types
------------------------------------------------------------------------- */

double FixDampingLocal::compute_vector(int n)
{
  sum_energies();
  const int off = ntypes_ + 1;
  if (n < ntypes_) return e_all_[n + 1] + e_all_[off + n + 1];
  double total = 0.0;
  for (int t = 1; t <= ntypes_; t++) total += (n == ntypes_) ? e_all_[t] : e_all_[off + t];
  return total;
}

/* ----------------------------------------------------------------------
   global restart: ntypes, step of the stored signs, energies per type
------------------------------------------------------------------------- */

void FixDampingLocal::write_restart(FILE *fp)
{
  sum_energies();
  const int off = ntypes_ + 1;
  const int n = 2 + 2 * ntypes_;
  double *list = new double[n];
  list[0] = ntypes_;
  list[1] = static_cast<double>(signs_step_);
  for (int t = 1; t <= ntypes_; t++) {
    list[1 + t] = e_all_[t];
    list[1 + ntypes_ + t] = e_all_[off + t];
  }
  if (comm->me == 0) {
    const int size = n * sizeof(double);
    fwrite(&size, sizeof(int), 1, fp);
    fwrite(list, sizeof(double), n, fp);
  }
  delete[] list;
}

/* ---------------------------------------------------------------------- */

void FixDampingLocal::restart(char *buf)
{
  const double *list = reinterpret_cast<const double *>(buf);
  const int n = static_cast<int>(list[0]);
  if (n != ntypes_) {
    char msg[512];
    snprintf(msg, sizeof(msg),
             "Fix damping/local %s: the restart file holds energies for %d atom types but the "
             "box has %d; the dissipated energy starts again from 0", id, n, ntypes_);
    if (comm->me == 0) error->warning(FLERR, msg);
    return;
  }
  signs_step_ = static_cast<bigint>(list[1]);
  // Rank 0 carries the whole restored sum so that the MPI sum stays right.
  for (int t = 1; t <= ntypes_; t++) {
    e_trans_[t] = comm->me == 0 ? list[1 + t] : 0.0;
    e_rot_[t] = comm->me == 0 ? list[1 + ntypes_ + t] : 0.0;
  }
}
