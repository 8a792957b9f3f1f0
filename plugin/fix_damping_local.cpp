/* ----------------------------------------------------------------------
   fix damping/local: PFC-style local non-viscous damping.
   Manual page: docs/fix_damping_local.md

   Where it acts in a time step (see Verlet::run):
     initial_integrate  v(t) -> v(t+dt/2), x(t) -> x(t+dt)
     force_clear, pair forces, post_force (gravity, walls, ... in input order)
     pre_final_integrate  <- damps: F is complete whatever the order of the
                             fixes, and v is the half-step velocity v(t+dt/2)
     final_integrate    v(t+dt/2) -> v(t+dt)
     end_of_step        <- books the work, with the on-step velocity v(t+dt)
   The damped force stays in atom->f and so also drives the first half of the
   next step, exactly as in PFC's central-difference scheme. After a setup
   (every `run`) the forces are computed anew, so they are damped once more in
   pre_initial_integrate, after every fix has finished its setup.

   Invariants:
   - state_[FD], state_[MD] hold the damping force and moment of the last
     point; -sign() of them is the sign of the half-step velocity they were
     made with (0 included), which a continued run must use again.
   - state_[WF], state_[WM] hold the work of the damping on the atom: during
     a run including the half step after the last point (pending_in_work_),
     between runs and in restart files without it.
   - state_[SNAP] holds x, v, omega at the end of the last run (NaN: none) and
     the type; a run continues an atom's kept signs only if its state and the
     step counter are unchanged since then.
------------------------------------------------------------------------- */

#include "fix_damping_local.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "force.h"
#include "group.h"
#include "memory.h"
#include "modify.h"
#include "neighbor.h"
#include "style_error.h"
#include "update.h"

using namespace LAMMPS_NS;
using namespace FixConst;

namespace {

// Moment of inertia prefactors, as in fix nve/sphere.
const double INERTIA_SPHERE = 0.4;
const double INERTIA_DISC = 0.5;

// The per-atom arrays, their widths and where each starts in a packed row.
enum { FD, MD, WF, WM, SNAP };
const int WIDTH[] = {3, 3, 3, 3, 10};
const int OFFSET[] = {0, 3, 6, 9, 12};
const int NPER = 22;
const int SNAP_TYPE = 9;   // SNAP: x 0-2, v 3-5, omega 6-8, type 9

}  // namespace

/* ----------------------------------------------------------------------
   Kernels. restrict is what lets GCC vectorise them without run-time alias
   checks; on x86-64 GCC also builds AVX2 variants of the two that run every
   step, picked at load time where the processor has them (docs/benchmarks.md).
------------------------------------------------------------------------- */

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && __GNUC__ >= 6 && \
    !defined(DAMPING_LOCAL_NO_TARGET_CLONES)
#define DAMPING_LOCAL_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define DAMPING_LOCAL_CLONES
#endif

DAMPING_LOCAL_CLONES
void DampingLocal::damp(int n, const double *__restrict coef, const double *__restrict v,
                        double *__restrict f, double *__restrict fd_last)
{
  for (int j = 0; j < n; j++) {
    const double fd = force(coef[j], f[j], v[j]);
    f[j] += fd;
    fd_last[j] = fd;
  }
}

void DampingLocal::damp_setup(int n, const double *coef, const double *keep, const double *v,
                              double *f, double *fd_last)
{
  for (int j = 0; j < n; j++) {
    const double s = keep[j] != 0.0 ? -sign(fd_last[j]) : sign(v[j]);
    const double fd = force(coef[j], f[j], s);
    f[j] += fd;
    fd_last[j] = fd;
  }
}

DAMPING_LOCAL_CLONES
void DampingLocal::add_work(int n, double dt, const double *__restrict fd,
                            const double *__restrict v, double *__restrict work)
{
  for (int j = 0; j < n; j++) work[j] += dt * fd[j] * v[j];
}

/* ---------------------------------------------------------------------- */

FixDampingLocal::FixDampingLocal(LAMMPS *lmp, int narg, char **arg) :
  Fix(lmp, narg, arg),
  ntypes_(atom->ntypes),
  coef_valid_(false),
  setup_pending_(false),
  pending_in_work_(false),
  snap_step_(-1),
  exported_(-1),
  sums_valid_(false)
{
  for (int k = 0; k < NARRAY; k++) state_[k] = NULL;
  if (!atom->radius_flag || !atom->rmass_flag || !atom->omega_flag || !atom->torque_flag)
    style_fail(lmp, "Fix damping/local requires atom attributes radius, rmass, omega and torque: "
               "use atom_style sphere (or granular); the current atom_style has no angular "
               "velocity or torque to damp");

  alpha_.assign(ntypes_ + 1, 0.0);
  beta_.assign(ntypes_ + 1, 0.0);
  gone_.assign(2 * (ntypes_ + 1), 0.0);
  sums_.assign(ntypes_ + 3, 0.0);
  parse_coefficients(narg - 3, &arg[3]);

  scalar_flag = 1;
  vector_flag = 1;
  size_vector = ntypes_ + 2;
  global_freq = 1;
  extscalar = 1;
  extvector = 1;
  restart_global = 1;
  restart_peratom = 1;
  create_attribute = 1;

  grow_arrays(atom->nmax);
  atom->add_callback(0);
  atom->add_callback(1);
  for (int i = 0; i < atom->nlocal; i++) set_arrays(i);
}

/* ---------------------------------------------------------------------- */

FixDampingLocal::~FixDampingLocal()
{
  atom->delete_callback(id, 0);
  atom->delete_callback(id, 1);
  for (int k = 0; k < NARRAY; k++) memory->destroy(state_[k]);
}

/* ----------------------------------------------------------------------
   syntax: a_1 ... a_N [rotation b_1 ... b_N], N = number of atom types
------------------------------------------------------------------------- */

void FixDampingLocal::parse_coefficients(int narg, char **arg)
{
  const int iarg = parse_list(narg, arg, 0, "force", alpha_);
  if (iarg == narg)
    beta_ = alpha_;   // default: moments are damped like forces
  else
    parse_list(narg, arg, iarg + 1, "rotation", beta_);
}

/* ----------------------------------------------------------------------
   One coefficient per atom type from arg[iarg...] into coef[1..ntypes];
   stops at the keyword 'rotation' and returns its index (or narg).
------------------------------------------------------------------------- */

int FixDampingLocal::parse_list(int narg, char **arg, int iarg, const char *what,
                                std::vector<double> &coef)
{
  const bool forces = strcmp(what, "force") == 0;
  int n = 0;
  for (; iarg < narg && strcmp(arg[iarg], "rotation") != 0; iarg++) {
    if (n == ntypes_)
      style_fail(lmp, "Fix damping/local %s: unexpected argument '%s' after the %d %s "
                 "coefficients (one per atom type)%s", id, arg[iarg], ntypes_, what,
                 forces ? "; the only keyword is 'rotation'" : "");
    n++;
    char *end = NULL;
    const double value = strtod(arg[iarg], &end);
    if (end == arg[iarg] || *end != '\0')
      style_fail(lmp, "Fix damping/local %s: %s coefficient for atom type %d is '%s', which is "
                 "not a number (allowed range [0, 1])", id, what, n, arg[iarg]);
    if (!(value >= 0.0 && value <= 1.0))
      style_fail(lmp, "Fix damping/local %s: %s coefficient for atom type %d is %s, outside the "
                 "allowed range [0, 1]", id, what, n, arg[iarg]);
    coef[n] = value;
  }
  if (!forces && iarg < narg)
    style_fail(lmp, "Fix damping/local %s: keyword 'rotation' given twice", id);
  if (n != ntypes_)
    style_fail(lmp, "Fix damping/local %s: expected %d %s coefficients%s (one per atom type, the "
               "box has %d types), got %d", id, ntypes_, what,
               forces ? "" : " after keyword 'rotation'", ntypes_, n);
  return iarg;
}

/* ---------------------------------------------------------------------- */

int FixDampingLocal::setmask()
{
  return PRE_INITIAL_INTEGRATE | PRE_FINAL_INTEGRATE | END_OF_STEP | POST_RUN;
}

/* ---------------------------------------------------------------------- */

void FixDampingLocal::init()
{
  if (strstr(update->integrate_style, "respa"))
    style_fail(lmp, "Fix damping/local does not support run_style respa");
  check_integrators();
  check_overlaps();

  const int me = modify->find_fix(id);
  if (comm->me != 0) return;
  for (int i = me + 1; i < modify->nfix; i++) {
    // Other damping/local fixes act on other atoms (check_overlaps).
    if (!(modify->fmask[i] & PRE_FINAL_INTEGRATE) ||
        strcmp(modify->fix[i]->style, style) == 0) continue;
    char msg[512];
    snprintf(msg, sizeof(msg),
             "Fix damping/local %s: fix %s (%s) acts at pre_final_integrate after it; forces "
             "it adds there are not damped. Define fix damping/local after it.",
             id, modify->fix[i]->id, modify->fix[i]->style);
    error->warning(FLERR, msg);
  }
}

/* ----------------------------------------------------------------------
   The damping assumes that velocity Verlet (fix nve/sphere) moves the atoms
   sphere by sphere: the energy it books is that scheme's, and a rigid body
   or a multisphere clump would be damped sphere by sphere, unlike PFC's
   clumps, which are damped as bodies.
------------------------------------------------------------------------- */

void FixDampingLocal::check_integrators()
{
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  int nve = 0;
  for (int k = 0; k < modify->nfix; k++) {
    Fix *fix = modify->fix[k];
    const bool rigid = strstr(fix->style, "rigid") || strstr(fix->style, "multisphere");
    if (!fix->time_integrate && !rigid) continue;
    if (strcmp(fix->style, "nve/sphere") == 0) {
      nve |= fix->groupbit;
      continue;
    }
    int mine = 0, all = 0;
    for (int i = 0; i < nlocal; i++)
      if ((mask[i] & groupbit) && (mask[i] & fix->groupbit)) mine++;
    MPI_Allreduce(&mine, &all, 1, MPI_INT, MPI_SUM, world);
    if (all > 0)
      style_fail(lmp, "Fix damping/local %s: %d atoms of group %s are also integrated by fix %s "
                 "(%s); only atoms moved by fix nve/sphere can be damped (rigid bodies and "
                 "multisphere clumps would be damped sphere by sphere): leave them out of the "
                 "group", id, all, group->names[igroup], fix->id, fix->style);
  }
  int mine = 0, all = 0;
  for (int i = 0; i < nlocal; i++)
    if ((mask[i] & groupbit) && !(mask[i] & nve)) mine++;
  MPI_Allreduce(&mine, &all, 1, MPI_INT, MPI_SUM, world);
  if (all > 0)
    style_fail(lmp, "Fix damping/local %s: %d atoms of group %s are not integrated by fix "
               "nve/sphere; the damping needs the atoms it acts on to be moved by fix "
               "nve/sphere: define one for them, or leave them out of the group", id, all,
               group->names[igroup]);
}

/* ----------------------------------------------------------------------
   Two damping/local fixes on one atom would damp it twice, each with the
   force the other has already damped.
------------------------------------------------------------------------- */

void FixDampingLocal::check_overlaps()
{
  const int *mask = atom->mask;
  const int me = modify->find_fix(id);
  for (int k = 0; k < me; k++) {
    Fix *other = modify->fix[k];
    if (strcmp(other->style, style) != 0) continue;
    int mine = 0, all = 0;
    for (int i = 0; i < atom->nlocal; i++)
      if ((mask[i] & groupbit) && (mask[i] & other->groupbit)) mine++;
    MPI_Allreduce(&mine, &all, 1, MPI_INT, MPI_SUM, world);
    if (all > 0)
      style_fail(lmp, "Fix damping/local %s: %d atoms of its group %s are also in group %s of fix "
                 "damping/local %s; only one fix damping/local per atom is allowed (it would be "
                 "damped twice): use one fix, with one coefficient per atom type", id, all,
                 group->names[igroup], group->names[other->igroup], other->id);
  }
}

/* ---------------------------------------------------------------------- */

void FixDampingLocal::setup(int /*vflag*/)
{
  // Other fixes may still add setup forces after this one; wait for all.
  setup_pending_ = true;
  coef_valid_ = false;
  sums_valid_ = false;
  for (int i = 0; i < atom->nlocal; i++) state_[SNAP][i][SNAP_TYPE] = atom->type[i];
}

/* ----------------------------------------------------------------------
   The forces of the setup, complete now. Verlet::run has already advanced
   ntimestep, so they belong to the step before. An atom whose x, v and omega
   are those of the end of the last run, with the step counter unchanged,
   keeps its signs: it is damped as an uninterrupted run would damp it. Any
   other atom (first run, created since, or edited between the runs by
   velocity, set, displace_atoms, ...) takes the signs of its velocity now.
------------------------------------------------------------------------- */

void FixDampingLocal::pre_initial_integrate()
{
  if (!setup_pending_) {
    // The first step of a run without a setup (`run N pre no`): atom->f still
    // holds the last step's damped forces, so its half step ahead, taken out
    // at the end of that run, is part of this one again.
    if (!pending_in_work_) {
      shift_pending(1.0);
      pending_in_work_ = true;
      sums_valid_ = false;
    }
    return;
  }
  setup_pending_ = false;
  build_coefficients();
  const int nlocal = atom->nlocal;
  const bool same_step = snap_step_ == update->ntimestep - 1;
  double **x = atom->x, **v = atom->v, **omega = atom->omega;
  std::vector<double> keep(3 * nlocal, 0.0);
  for (int i = 0; i < nlocal && same_step; i++) {
    const double *s = state_[SNAP][i];
    bool same = true;
    for (int k = 0; k < 3; k++) {
      // A periodic image shift at the setup is not an edit.
      const double prd = domain->prd[k], dx = x[i][k] - s[k];
      const bool at = domain->periodicity[k]
                          ? std::fabs(dx - prd * std::floor(dx / prd + 0.5)) <= 1e-12 * prd
                          : dx == 0.0;
      same = same && at && v[i][k] == s[3 + k] && omega[i][k] == s[6 + k];
    }
    keep[3 * i] = keep[3 * i + 1] = keep[3 * i + 2] = same ? 1.0 : 0.0;
  }
  if (nlocal > 0) {
    DampingLocal::damp_setup(3 * nlocal, &ca_[0], &keep[0], v[0], atom->f[0], state_[FD][0]);
    DampingLocal::damp_setup(3 * nlocal, &cb_[0], &keep[0], omega[0], atom->torque[0],
                             state_[MD][0]);
  }
  // The half step ahead, with these forces, is part of the run.
  shift_pending(1.0);
  pending_in_work_ = true;
  sums_valid_ = false;
}

/* ---------------------------------------------------------------------- */

void FixDampingLocal::pre_final_integrate()
{
  // Atoms are reordered (exchange, sort, deletions) only where lists are built.
  if (neighbor->ago == 0) coef_valid_ = false;
  build_coefficients();
  const int n = 3 * atom->nlocal;
  if (n == 0) return;
  DampingLocal::damp(n, &ca_[0], atom->v[0], atom->f[0], state_[FD][0]);
  DampingLocal::damp(n, &cb_[0], atom->omega[0], atom->torque[0], state_[MD][0]);
}

/* ---------------------------------------------------------------------- */

void FixDampingLocal::end_of_step()
{
  const int n = 3 * atom->nlocal;
  sums_valid_ = false;
  if (n == 0) return;
  const double dt = update->dt;
  DampingLocal::add_work(n, dt, state_[FD][0], atom->v[0], state_[WF][0]);
  DampingLocal::add_work(n, dt, state_[MD][0], atom->omega[0], state_[WM][0]);
}

/* ----------------------------------------------------------------------
   End of a run: the half step ahead is not done (the next run recomputes its
   forces); keep the state the next run compares with.
------------------------------------------------------------------------- */

void FixDampingLocal::post_run()
{
  if (pending_in_work_) shift_pending(-1.0);
  pending_in_work_ = false;
  sums_valid_ = false;
  // A run without steps (run 0) damped nothing: its setup forces, still in
  // atom->f, wait for the first step of the next run, which with `pre no`
  // has no setup of its own; the kept signs and the snapshot stay those of
  // the last run that made steps.
  if (setup_pending_) return;
  double **x = atom->x, **v = atom->v, **omega = atom->omega;
  for (int i = 0; i < atom->nlocal; i++)
    for (int k = 0; k < 3; k++) {
      state_[SNAP][i][k] = x[i][k];
      state_[SNAP][i][3 + k] = v[i][k];
      state_[SNAP][i][6 + k] = omega[i][k];
    }
  snap_step_ = update->ntimestep;
}

/* ----------------------------------------------------------------------
   Coefficient of each force and moment component (0 outside the group), so
   that the loops of a step run over flat arrays.
------------------------------------------------------------------------- */

void FixDampingLocal::build_coefficients()
{
  const int nlocal = atom->nlocal;
  if (coef_valid_ && ca_.size() == static_cast<size_t>(3 * nlocal)) return;
  ca_.resize(3 * nlocal);
  cb_.resize(3 * nlocal);
  for (int i = 0; i < nlocal; i++) {
    const bool in = (atom->mask[i] & groupbit) != 0;
    const int t = atom->type[i];
    for (int k = 0; k < 3; k++) {
      ca_[3 * i + k] = in ? alpha_[t] : 0.0;
      cb_[3 * i + k] = in ? beta_[t] : 0.0;
    }
  }
  coef_valid_ = true;
}

/* ----------------------------------------------------------------------
   Work of the half step after the last point, atom i, forces and moments.
   Needs the damped force of that point, still in atom->f at the end of a step.
------------------------------------------------------------------------- */

void FixDampingLocal::atom_pending(int i, double *pf, double *pm) const
{
  const double dt = update->dt;
  const double dtf = 0.5 * dt * force->ftm2v;
  const double inertia = domain->dimension == 2 ? INERTIA_DISC : INERTIA_SPHERE;
  const double m = atom->rmass[i], r = atom->radius[i];
  const double kick = dtf / m, kick_rot = dtf / (inertia * m * r * r);
  *pf = *pm = 0.0;
  for (int k = 0; k < 3; k++) {
    *pf += DampingLocal::pending(dt, kick, state_[FD][i][k], atom->v[i][k], atom->f[i][k]);
    *pm += DampingLocal::pending(dt, kick_rot, state_[MD][i][k], atom->omega[i][k],
                                 atom->torque[i][k]);
  }
}

void FixDampingLocal::shift_pending(double sign)
{
  double pf, pm;
  for (int i = 0; i < atom->nlocal; i++) {
    atom_pending(i, &pf, &pm);
    state_[WF][i][0] += sign * pf;
    state_[WM][i][0] += sign * pm;
  }
}

/* ----------------------------------------------------------------------
   sums_ = MPI sums of the energy dissipated up to now: [t-1] on type t,
   [N] by forces, [N+1] by moments, [N+2] all. Once per step.
------------------------------------------------------------------------- */

void FixDampingLocal::sum_energies()
{
  if (sums_valid_) return;
  const int n = ntypes_ + 1;
  std::vector<double> local(gone_);
  for (int i = 0; i < atom->nlocal; i++) {
    double pf = 0.0, pm = 0.0;
    if (pending_in_work_) atom_pending(i, &pf, &pm);
    const double *wf = state_[WF][i], *wm = state_[WM][i];
    // dissipated = minus the work of the damping
    local[atom->type[i]] -= wf[0] + wf[1] + wf[2] - pf;
    local[n + atom->type[i]] -= wm[0] + wm[1] + wm[2] - pm;
  }
  std::vector<double> all(2 * n);
  MPI_Allreduce(&local[0], &all[0], 2 * n, MPI_DOUBLE, MPI_SUM, world);
  sums_.assign(ntypes_ + 3, 0.0);
  for (int t = 1; t <= ntypes_; t++) {
    sums_[t - 1] = all[t] + all[n + t];
    sums_[ntypes_] += all[t];
    sums_[ntypes_ + 1] += all[n + t];
  }
  sums_[ntypes_ + 2] = sums_[ntypes_] + sums_[ntypes_ + 1];
  sums_valid_ = true;
}

/* ----------------------------------------------------------------------
   scalar: energy dissipated since the fix was defined [energy units];
   vector: 1..N on atoms of type 1..N, N+1 by forces, N+2 by moments
------------------------------------------------------------------------- */

double FixDampingLocal::compute_scalar()
{
  sum_energies();
  return sums_[ntypes_ + 2];
}

double FixDampingLocal::compute_vector(int n)
{
  sum_energies();
  return sums_[n];
}

/* ----------------------------------------------------------------------
   global restart: ntypes, step of the per-atom snapshot, energy of the
   deleted atoms per type (the rest is per atom)
------------------------------------------------------------------------- */

void FixDampingLocal::write_restart(FILE *fp)
{
  const int n = 2 * (ntypes_ + 1);
  std::vector<double> list(2 + n);
  MPI_Allreduce(&gone_[0], &list[2], n, MPI_DOUBLE, MPI_SUM, world);
  list[0] = ntypes_;
  // Written during a run, the per-atom part is the state of now (pack_restart).
  list[1] = static_cast<double>(pending_in_work_ ? update->ntimestep : snap_step_);
  if (comm->me == 0) {
    const int size = (2 + n) * sizeof(double);
    fwrite(&size, sizeof(int), 1, fp);
    fwrite(&list[0], sizeof(double), 2 + n, fp);
  }
}

void FixDampingLocal::restart(char *buf)
{
  const double *list = reinterpret_cast<const double *>(buf);
  const int n = static_cast<int>(list[0]);
  if (n != ntypes_) {
    char msg[512];
    snprintf(msg, sizeof(msg),
             "Fix damping/local %s: the restart file holds energies for %d atom types but the "
             "box has %d; the energy of deleted atoms starts again from 0", id, n, ntypes_);
    if (comm->me == 0) error->warning(FLERR, msg);
    return;
  }
  snap_step_ = static_cast<bigint>(list[1]);
  // Rank 0 carries the whole restored sum so that the MPI sum stays right.
  for (int k = 0; k < 2 * (ntypes_ + 1); k++) gone_[k] = comm->me == 0 ? list[2 + k] : 0.0;
  sums_valid_ = false;
}

/* ----------------------------------------------------------------------
   Per-atom state: the grow/exchange/restart callbacks of LAMMPS.
------------------------------------------------------------------------- */

void FixDampingLocal::grow_arrays(int nmax)
{
  for (int k = 0; k < NARRAY; k++) memory->grow(state_[k], nmax, WIDTH[k], "damping/local:state");
}

// Atom j is overwritten by atom i. With delflag, j leaves this rank: packed
// for another one just before (exchange), or deleted, and then its energy
// stays here, under the type it had.
void FixDampingLocal::copy_arrays(int i, int j, int delflag)
{
  if (delflag && j != exported_) {
    const int t = static_cast<int>(state_[SNAP][j][SNAP_TYPE]);
    if (t >= 1 && t <= ntypes_) {
      const double *wf = state_[WF][j], *wm = state_[WM][j];
      gone_[t] -= wf[0] + wf[1] + wf[2];
      gone_[ntypes_ + 1 + t] -= wm[0] + wm[1] + wm[2];
    }
    sums_valid_ = false;
  }
  exported_ = -1;
  for (int k = 0; k < NARRAY; k++)
    for (int c = 0; c < WIDTH[k]; c++) state_[k][j][c] = state_[k][i][c];
}

void FixDampingLocal::set_arrays(int i)
{
  const double none = std::numeric_limits<double>::quiet_NaN();
  for (int k = 0; k < NARRAY; k++)
    for (int c = 0; c < WIDTH[k]; c++) state_[k][i][c] = k == SNAP ? none : 0.0;
  state_[SNAP][i][SNAP_TYPE] = atom->type[i];
}

int FixDampingLocal::pack_exchange(int i, double *buf)
{
  exported_ = i;
  int m = 0;
  for (int k = 0; k < NARRAY; k++)
    for (int c = 0; c < WIDTH[k]; c++) buf[m++] = state_[k][i][c];
  return m;
}

int FixDampingLocal::unpack_exchange(int nlocal, double *buf)
{
  int m = 0;
  for (int k = 0; k < NARRAY; k++)
    for (int c = 0; c < WIDTH[k]; c++) state_[k][nlocal][c] = buf[m++];
  return m;
}

// Written during a run (restart keyword), the file holds the state of now:
// the work without the half step ahead, and the snapshot of now.
int FixDampingLocal::pack_restart(int i, double *buf)
{
  buf[0] = NPER + 1;
  int m = 1;
  for (int k = 0; k < NARRAY; k++)
    for (int c = 0; c < WIDTH[k]; c++) buf[m++] = state_[k][i][c];
  if (pending_in_work_) {
    double pf, pm;
    atom_pending(i, &pf, &pm);
    buf[1 + OFFSET[WF]] -= pf;
    buf[1 + OFFSET[WM]] -= pm;
    for (int k = 0; k < 3; k++) {
      buf[1 + OFFSET[SNAP] + k] = atom->x[i][k];
      buf[1 + OFFSET[SNAP] + 3 + k] = atom->v[i][k];
      buf[1 + OFFSET[SNAP] + 6 + k] = atom->omega[i][k];
    }
  }
  return m;
}

void FixDampingLocal::unpack_restart(int nlocal, int nth)
{
  double **extra = atom->extra;
  int m = 0;
  for (int k = 0; k < nth; k++) m += static_cast<int>(extra[nlocal][m]);
  m++;
  for (int k = 0; k < NARRAY; k++)
    for (int c = 0; c < WIDTH[k]; c++) state_[k][nlocal][c] = extra[nlocal][m++];
}

int FixDampingLocal::size_restart(int /*i*/)
{
  return NPER + 1;
}

int FixDampingLocal::maxsize_restart()
{
  return NPER + 1;
}

double FixDampingLocal::memory_usage()
{
  return static_cast<double>(atom->nmax) * NPER * sizeof(double) +
         static_cast<double>(ca_.capacity() + cb_.capacity()) * sizeof(double);
}
