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
  pending_trans_(NULL), pending_rot_(NULL), de_trans_(NULL), de_rot_(NULL),
  setup_pending_(false),
  signs_step_(-1),
  signs_id_(NULL),
  signs_(NULL)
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
  pending_trans_ = new double[ntypes_ + 1];
  pending_rot_ = new double[ntypes_ + 1];
  de_trans_ = new double[ntypes_ + 1];
  de_rot_ = new double[ntypes_ + 1];
  for (int t = 0; t <= ntypes_; t++) {
    alpha_[t] = beta_[t] = e_trans_[t] = e_rot_[t] = 0.0;
    pending_trans_[t] = pending_rot_[t] = de_trans_[t] = de_rot_[t] = 0.0;
  }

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
  delete[] pending_trans_;
  delete[] pending_rot_;
  delete[] de_trans_;
  delete[] de_rot_;
  delete[] signs_id_;
}

/* ----------------------------------------------------------------------
   syntax: a_1 ... a_N [rotation b_1 ... b_N], N = number of atom types
------------------------------------------------------------------------- */

void FixDampingLocal::parse_coefficients(int narg, char **arg)
{
  char msg[512];
  int iarg = 0;
  int nforce = 0;

  while (iarg < narg && strcmp(arg[iarg], "rotation") != 0) {
    if (nforce == ntypes_) {
      snprintf(msg, sizeof(msg),
               "Fix damping/local %s: unexpected argument '%s' after the %d force coefficients "
               "(one per atom type); the only keyword is 'rotation'", id, arg[iarg], ntypes_);
      fail(msg);
    }
    nforce++;
    alpha_[nforce] = parse_one(arg[iarg], "force", nforce);
    iarg++;
  }
  if (nforce != ntypes_) {
    snprintf(msg, sizeof(msg),
             "Fix damping/local %s: expected %d force coefficients (one per atom type, the box "
             "has %d types), got %d", id, ntypes_, ntypes_, nforce);
    fail(msg);
  }

  if (iarg == narg) {
    // Default: moments are damped like forces.
    for (int t = 1; t <= ntypes_; t++) beta_[t] = alpha_[t];
    return;
  }

  iarg++;  // skip 'rotation'
  int nrot = 0;
  while (iarg < narg) {
    if (strcmp(arg[iarg], "rotation") == 0) {
      snprintf(msg, sizeof(msg), "Fix damping/local %s: keyword 'rotation' given twice", id);
      fail(msg);
    }
    if (nrot == ntypes_) {
      snprintf(msg, sizeof(msg),
               "Fix damping/local %s: unexpected argument '%s' after the %d rotation "
               "coefficients (one per atom type)", id, arg[iarg], ntypes_);
      fail(msg);
    }
    nrot++;
    beta_[nrot] = parse_one(arg[iarg], "rotation", nrot);
    iarg++;
  }
  if (nrot != ntypes_) {
    snprintf(msg, sizeof(msg),
             "Fix damping/local %s: expected %d rotation coefficients after keyword 'rotation' "
             "(one per atom type, the box has %d types), got %d", id, ntypes_, ntypes_, nrot);
    fail(msg);
  }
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
  mask |= PRE_INITIAL_INTEGRATE;
  mask |= PRE_FINAL_INTEGRATE;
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

/* ---------------------------------------------------------------------- */

void FixDampingLocal::setup(int /*vflag*/)
{
  // Other fixes may still add setup forces after this one; wait for all.
  setup_pending_ = true;
}

/* ---------------------------------------------------------------------- */

void FixDampingLocal::pre_initial_integrate()
{
  if (!setup_pending_) {
    // Second half of the last point: its work belongs to the half kick that
    // initial_integrate is about to make.
    for (int t = 1; t <= ntypes_; t++) {
      e_trans_[t] += pending_trans_[t];
      e_rot_[t] += pending_rot_[t];
      pending_trans_[t] = pending_rot_[t] = 0.0;
    }
    return;
  }
  setup_pending_ = false;
  // The forces were recomputed by the setup: they replace the pending half
  // of the previous run's last point. Verlet::run has already advanced
  // ntimestep, so the forces belong to the step before.
  for (int t = 1; t <= ntypes_; t++) pending_trans_[t] = pending_rot_[t] = 0.0;
  apply(signs_step_ == update->ntimestep - 1, false, true);
  accumulate(false);
}

/* ---------------------------------------------------------------------- */

void FixDampingLocal::pre_final_integrate()
{
  const bigint step = update->ntimestep;
  const bool store = (step == update->laststep) || output->restart_requested(step);
  apply(false, store, false);
  accumulate(true);
  if (store) signs_step_ = step;
}

/* ----------------------------------------------------------------------
   Energy: the damping force Fd(t) acts through the half kick before t and
   the one after it; its work over those two is dt/2 Fd(t).v(t) each, with
   v(t) the on-step velocity. The first half is counted at once, the second
   at the start of the next step, so that f_ID at an output time matches the
   on-step state there. Summed, this is the trapezoidal rule of the
   velocity-Verlet scheme: exact for constant forces, and otherwise off from
   the measured mechanical energy only by the scheme's O(dt^2) error.
------------------------------------------------------------------------- */

void FixDampingLocal::accumulate(bool keep_second_half)
{
  const double half = 0.5 * update->dt;
  for (int t = 1; t <= ntypes_; t++) {
    e_trans_[t] += half * de_trans_[t];
    e_rot_[t] += half * de_rot_[t];
    pending_trans_[t] = keep_second_half ? half * de_trans_[t] : 0.0;
    pending_rot_[t] = keep_second_half ? half * de_rot_[t] : 0.0;
  }
}

/* ----------------------------------------------------------------------
   F_i += -a |F_i| sign(v_i),  M_i += -b |M_i| sign(omega_i)

   Also sums, per type, the power -Fd.v(t) with the on-step velocity v(t):
   at pre_final_integrate the one final_integrate will produce,
   v(t+dt/2) + dt/2 F/m; after a setup the velocity held (on_step_velocity).
------------------------------------------------------------------------- */

void FixDampingLocal::apply(bool use_stored_signs, bool store_signs, bool on_step_velocity)
{
  double **f = atom->f;
  double **v = atom->v;
  double **torque = atom->torque;
  double **omega = atom->omega;
  const double *radius = atom->radius;
  const double *rmass = atom->rmass;
  const int *type = atom->type;
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;

  double *code = signs_ ? signs_->vector_atom : NULL;
  if (!code) use_stored_signs = store_signs = false;

  // The half kick still to come; none where v is already on-step.
  const double dtf = on_step_velocity ? 0.0 : 0.5 * update->dt * force->ftm2v;
  const double dtfrot = dtf / (domain->dimension == 2 ? INERTIA_DISC : INERTIA_SPHERE);
  for (int t = 1; t <= ntypes_; t++) de_trans_[t] = de_rot_[t] = 0.0;

  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;

    double s[6];
    if (use_stored_signs && code[i] >= 0.0) {
      DampingLocal::decode_signs(code[i], s);
    } else {
      for (int k = 0; k < 3; k++) s[k] = DampingLocal::sign(v[i][k]);
      for (int k = 0; k < 3; k++) s[3 + k] = DampingLocal::sign(omega[i][k]);
    }
    if (store_signs) code[i] = DampingLocal::encode_signs(v[i], omega[i]);

    const int t = type[i];
    const double a = alpha_[t];
    const double b = beta_[t];
    const double inv_m = 1.0 / rmass[i];
    const double dtfm = dtf * inv_m;
    const double dtirot = dtfrot * inv_m / (radius[i] * radius[i]);

    double de_trans = 0.0, de_rot = 0.0;
    for (int k = 0; k < 3; k++) {
      const double fk = f[i][k];
      const double fd = -a * std::fabs(fk) * s[k];
      const double fnew = fk + fd;
      f[i][k] = fnew;
      de_trans -= fd * (v[i][k] + dtfm * fnew);

      const double mk = torque[i][k];
      const double md = -b * std::fabs(mk) * s[3 + k];
      const double mnew = mk + md;
      torque[i][k] = mnew;
      de_rot -= md * (omega[i][k] + dtirot * mnew);
    }
    de_trans_[t] += de_trans;
    de_rot_[t] += de_rot;
  }
}

/* ---------------------------------------------------------------------- */

void FixDampingLocal::sum_energies()
{
  const int n = ntypes_ + 1;
  double *local = new double[2 * n];
  for (int t = 0; t < n; t++) {
    local[t] = e_trans_[t];
    local[n + t] = e_rot_[t];
  }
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
