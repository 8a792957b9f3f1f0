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

   Energy: velocity Verlet changes the on-step kinetic energy over a step by
   exactly sum over forces of dt/4 (F(t) + F(t+dt)).(v(t) + v(t+dt)), so that
   is the work of the damping force over a step. It needs the damping force
   and the on-step velocity of the step before, which are kept per atom (in
   internal fix property/atom, so that they follow the atoms and go into
   restart files). The sign of the kept damping force is also what a new run
   needs to damp its recomputed forces exactly as an uninterrupted run would.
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
#include "update.h"

using namespace LAMMPS_NS;
using namespace FixConst;

namespace {

// Moment of inertia prefactors, as in fix nve/sphere.
const double INERTIA_SPHERE = 0.4;
const double INERTIA_DISC = 0.5;

// The per-atom state, one internal fix property/atom (3 values) each:
// damping force and on-step velocity of the last point, for forces and for
// moments.
const char *const STATE_NAMES[DampingLocal::NSTATE] = {"fd", "v", "md", "omega"};

}  // namespace

/* ---------------------------------------------------------------------- */

FixDampingLocal::FixDampingLocal(LAMMPS *lmp, int narg, char **arg) :
  Fix(lmp, narg, arg),
  ntypes_(0),
  alpha_(NULL), beta_(NULL), e_trans_(NULL), e_rot_(NULL), e_all_(NULL),
  setup_pending_(false),
  state_step_(-1),
  ncomp_(0), maxcomp_(0), cache_valid_(false), cache_dt_(0.0), masses_vary_(false),
  cum_empty_(true),
  ca_(NULL), cb_(NULL), cm_(NULL), ci_(NULL), cum_a_(NULL), cum_b_(NULL)
{
  for (int k = 0; k < DampingLocal::NSTATE; k++) {
    state_id_[k] = NULL;
    state_[k] = NULL;
  }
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

  for (int k = 0; k < DampingLocal::NSTATE; k++) {
    std::string sid = std::string("damping_local_") + STATE_NAMES[k] + "_" + id;
    state_id_[k] = new char[sid.size() + 1];
    strcpy(state_id_[k], sid.c_str());
  }
}

/* ---------------------------------------------------------------------- */

FixDampingLocal::~FixDampingLocal()
{
  delete[] alpha_;
  delete[] beta_;
  delete[] e_trans_;
  delete[] e_rot_;
  delete[] e_all_;
  for (int k = 0; k < DampingLocal::NSTATE; k++) delete[] state_id_[k];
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

/* ---------------------------------------------------------------------- */

void FixDampingLocal::post_create()
{
  for (int k = 0; k < DampingLocal::NSTATE; k++) {
    if (modify->find_fix(state_id_[k]) >= 0) continue;
    const char *fixarg[11];
    fixarg[0] = state_id_[k];
    fixarg[1] = "all";
    fixarg[2] = "property/atom";
    fixarg[3] = state_id_[k];
    fixarg[4] = "vector";
    fixarg[5] = "yes";   // written to restart files
    fixarg[6] = "no";    // ghosts do not need it
    fixarg[7] = "no";
    fixarg[8] = "0";     // atoms created later: no damping force or velocity yet
    fixarg[9] = "0";
    fixarg[10] = "0";
    modify->add_fix_property_atom(11, const_cast<char **>(fixarg), style);
  }
  find_state();
}

/* ---------------------------------------------------------------------- */

void FixDampingLocal::find_state()
{
  for (int k = 0; k < DampingLocal::NSTATE; k++) {
    const int ifix = modify->find_fix(state_id_[k]);
    state_[k] = ifix >= 0 ? static_cast<FixPropertyAtom *>(modify->fix[ifix]) : NULL;
    if (!state_[k]) {
      char msg[512];
      snprintf(msg, sizeof(msg), "Fix damping/local %s: its internal fix %s was deleted; "
               "define fix damping/local again", id, state_id_[k]);
      fail(msg);
    }
  }
}

/* ---------------------------------------------------------------------- */

void FixDampingLocal::pre_delete(bool unfixflag)
{
  if (!unfixflag) return;
  for (int k = 0; k < DampingLocal::NSTATE; k++)
    if (modify->find_fix(state_id_[k]) >= 0) modify->delete_fix(state_id_[k]);
}

/* ---------------------------------------------------------------------- */

void FixDampingLocal::init()
{
  if (strstr(update->integrate_style, "respa"))
    fail("Fix damping/local does not support run_style respa");

  // The pointers may be stale if the internal fixes were replaced.
  find_state();

  masses_vary_ = false;
  for (int i = 0; i < modify->nfix; i++)
    if (modify->fix[i]->rad_mass_vary_flag) masses_vary_ = true;

  const int me = modify->find_fix(id);
  if (comm->me == 0) {
    for (int i = me + 1; i < modify->nfix; i++) {
      if (!(modify->fmask[i] & PRE_FINAL_INTEGRATE)) continue;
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
   Energy book-keeping. The work of each step is kept per force component
   (cum_, in LIGGGHTS' atom order), so that the loop of every step needs no
   per-type sums. It is flushed into the per-type totals before the atoms are
   reordered (pre_exchange, which precedes every exchange and sort), at the
   end of every run, and when dt changes.
------------------------------------------------------------------------- */

void FixDampingLocal::setup(int /*vflag*/)
{
  // Other fixes may still add setup forces after this one; wait for all.
  setup_pending_ = true;
  cache_valid_ = false;
}

void FixDampingLocal::setup_pre_exchange()
{
  flush();
}

void FixDampingLocal::pre_exchange()
{
  flush();
}

void FixDampingLocal::post_run()
{
  flush();
}

/* ---------------------------------------------------------------------- */

void FixDampingLocal::pre_initial_integrate()
{
  if (!setup_pending_) return;
  setup_pending_ = false;
  // The forces of the setup, complete now. Verlet::run has already advanced
  // ntimestep, so they belong to the step before; the kept state is of that
  // step when the run continues the last one.
  prepare_components();
  damp_setup(state_step_ == update->ntimestep - 1);
  state_step_ = update->ntimestep - 1;
}

/* ---------------------------------------------------------------------- */

void FixDampingLocal::pre_final_integrate()
{
  if (neighbor->ago == 0 || masses_vary_ || cache_dt_ != update->dt) cache_valid_ = false;
  prepare_components();
  damp_step();
  state_step_ = update->ntimestep;
}

/* ----------------------------------------------------------------------
   Per-component arrays: coefficients (0 outside the group), dt/2 over the
   mass or the moment of inertia, and the work since the last flush.
------------------------------------------------------------------------- */

void FixDampingLocal::free_components()
{
  double **arrays[6] = {&ca_, &cb_, &cm_, &ci_, &cum_a_, &cum_b_};
  for (int k = 0; k < 6; k++) {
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

  // Work still held per component belongs to the old order and dt.
  if (n != ncomp_ || cache_dt_ != update->dt) flush();
  if (n > maxcomp_) {
    free_components();
    maxcomp_ = n + n / 4 + 3;
    double **arrays[6] = {&ca_, &cb_, &cm_, &ci_, &cum_a_, &cum_b_};
    for (int k = 0; k < 6; k++) *arrays[k] = new double[maxcomp_];
    for (int j = 0; j < maxcomp_; j++) cum_a_[j] = cum_b_[j] = 0.0;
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
   The loop of an ordinary step, over flat arrays (LIGGGHTS keeps its per-atom
   3-vectors contiguous, and so does fix property/atom). For each component:
   damp with the sign of the half-step velocity, predict the on-step velocity
   final_integrate will produce, add (Fd0 + Fd1)(v0 + v1) to the work sum and
   keep Fd1, v1 for the next step. restrict on parameters is what lets GCC
   vectorise it without run-time alias checks; on x86-64 GCC also builds an
   AVX2 variant, picked at load time where the processor has it
   (docs/benchmarks.md).
------------------------------------------------------------------------- */

namespace {

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && __GNUC__ >= 6 && \
    !defined(DAMPING_LOCAL_NO_TARGET_CLONES)
__attribute__((target_clones("avx2", "default")))
#endif
void damp_flat(int n, const double *__restrict coef, const double *__restrict kick,
               const double *__restrict vel, double *__restrict force,
               double *__restrict fd_last, double *__restrict v_last, double *__restrict work)
{
  for (int j = 0; j < n; j++) {
    const double fd = DampingLocal::force(coef[j], force[j], vel[j]);
    const double fnew = force[j] + fd;
    force[j] = fnew;
    const double v_on = vel[j] + kick[j] * fnew;
    work[j] += (fd_last[j] + fd) * (v_on + v_last[j]);
    fd_last[j] = fd;
    v_last[j] = v_on;
  }
}

}  // namespace

void FixDampingLocal::damp_step()
{
  const int n = 3 * atom->nlocal;
  if (n == 0) return;
  damp_flat(n, ca_, cm_, atom->v[0], atom->f[0], state_[0]->array_atom[0],
            state_[1]->array_atom[0], cum_a_);
  damp_flat(n, cb_, ci_, atom->omega[0], atom->torque[0], state_[2]->array_atom[0],
            state_[3]->array_atom[0], cum_b_);
  cum_empty_ = false;
}

/* ----------------------------------------------------------------------
   After a setup: damp the recomputed forces. Where the run continues the
   last one (continuing), the sign of the kept damping force is the sign the
   uninterrupted run used; otherwise, or where it is 0, the sign of the
   velocity held, which is on-step. No work is counted: it belongs to the
   first step, which finds Fd and v of this point in the kept state.
------------------------------------------------------------------------- */

void FixDampingLocal::damp_setup(bool continuing)
{
  const int n = 3 * atom->nlocal;
  if (n == 0) return;
  const double *coef[2] = {ca_, cb_};
  double *force[2] = {atom->f[0], atom->torque[0]};
  const double *vel[2] = {atom->v[0], atom->omega[0]};
  for (int part = 0; part < 2; part++) {
    double *fd_last = state_[2 * part]->array_atom[0];
    double *v_last = state_[2 * part + 1]->array_atom[0];
    for (int j = 0; j < n; j++) {
      const double s = continuing ? DampingLocal::kept_sign(fd_last[j], vel[part][j])
                                  : DampingLocal::sign(vel[part][j]);
      const double fd = DampingLocal::force(coef[part][j], force[part][j], s);
      force[part][j] += fd;
      fd_last[j] = fd;
      v_last[j] = vel[part][j];
    }
  }
}

/* ----------------------------------------------------------------------
   Work held per component, as dissipated energy, summed per type into
   out_trans, out_rot (indices 1..ntypes).
------------------------------------------------------------------------- */

void FixDampingLocal::sum_components(double *out_trans, double *out_rot)
{
  const int natoms = ncomp_ / 3 < atom->nlocal ? ncomp_ / 3 : atom->nlocal;
  const int *type = atom->type;
  // dissipated = -(work of Fd) = -dt/4 sum (Fd0 + Fd1)(v0 + v1)
  const double scale = -0.25 * cache_dt_;
  for (int i = 0; i < natoms; i++) {
    double ea = 0.0, eb = 0.0;
    for (int k = 0; k < 3; k++) {
      ea += cum_a_[3 * i + k];
      eb += cum_b_[3 * i + k];
    }
    out_trans[type[i]] += scale * ea;
    out_rot[type[i]] += scale * eb;
  }
}

void FixDampingLocal::flush()
{
  if (cum_empty_) return;
  sum_components(e_trans_, e_rot_);
  for (int j = 0; j < maxcomp_; j++) cum_a_[j] = cum_b_[j] = 0.0;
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
  if (!cum_empty_) sum_components(local, local + n);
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
   global restart: ntypes, step of the kept per-atom state, energies per type
------------------------------------------------------------------------- */

void FixDampingLocal::write_restart(FILE *fp)
{
  sum_energies();
  const int off = ntypes_ + 1;
  const int n = 2 + 2 * ntypes_;
  double *list = new double[n];
  list[0] = ntypes_;
  list[1] = static_cast<double>(state_step_);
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
  state_step_ = static_cast<bigint>(list[1]);
  // Rank 0 carries the whole restored sum so that the MPI sum stays right.
  for (int t = 1; t <= ntypes_; t++) {
    e_trans_[t] = comm->me == 0 ? list[1 + t] : 0.0;
    e_rot_[t] = comm->me == 0 ? list[1 + ntypes_ + t] : 0.0;
  }
}
