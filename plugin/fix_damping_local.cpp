/* ----------------------------------------------------------------------
   fix damping/local: PFC-style local non-viscous damping.
   Manual page: docs/fix_damping_local.md

   In a step (Verlet::run): initial_integrate (v to t+dt/2, x to t+dt),
   forces (pair, then post_force of every fix), pre_final_integrate: the fix
   damps the complete F with the half-step velocity; final_integrate (v to
   t+dt); end_of_step: the fix books the work with the on-step velocity. The
   damped force stays in atom->f and also drives the first half of the next
   step, as in PFC's central-difference scheme. A setup (every `run`) computes
   the forces anew: they are damped at pre_initial_integrate of its first step,
   after every fix has finished its setup.

   Invariants of the per-atom state. It is owned here, through the grow/
   exchange/restart callbacks, so that it follows the atoms and so that
   copy_arrays sees a deleted atom (whatever fix deletes it, and when):
   - FD, MD: the damping force and moment of the last point; -sign() of them
     is the sign of the half-step velocity they were made with (0 included),
     which a continued run must use again.
   - WF, WM: the work of the damping on the atom, per component (so that one
     flat loop books it): during a run including the half step after the last
     point (pending_in_work_), between runs and in restart files without it.
   - SNAP: x, v, omega at the end of the last run that made steps (NaN: none),
     and the type: copy_arrays books a deleted atom's work under it, since
     LIGGGHTS has already overwritten the atom's own type there. A run keeps
     an atom's signs only if x, v, omega and the step counter are unchanged
     since the snapshot: the only way to see an edit between runs.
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
const int WIDTH[] = {3, 3, 3, 3, 10};  // per atom: FD MD WF WM SNAP (x v omega type)
const int NPER = 22;                    // their sum, one row of exchange and restart
const int ROW_WF = 6, ROW_WM = 9, ROW_SNAP = 12, SNAP_TYPE = 9;
}  // namespace

// Kernels. restrict lets GCC vectorise them without run-time alias checks; on
// x86-64 GCC also builds AVX2 variants of the two that run every step, picked
// at load time where the processor has them (docs/benchmarks.md). Both do the
// same operations per component, so they give the same results.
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
    const double fd = force(coef[j], f[j], keep[j] != 0.0 ? -sign(fd_last[j]) : sign(v[j]));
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

FixDampingLocal::FixDampingLocal(LAMMPS *lmp, int narg, char **arg) :
  Fix(lmp, narg, arg), ntypes_(atom->ntypes), setup_pending_(false), pending_in_work_(false),
  snap_step_(-1), sums_valid_(false)
{
  for (int k = 0; k < NARRAY; k++) state_[k] = NULL;
  if (!atom->radius_flag || !atom->rmass_flag || !atom->omega_flag || !atom->torque_flag)
    style_fail(lmp, "Fix damping/local requires atom attributes radius, rmass, omega and torque: "
               "use atom_style sphere (or granular); the current atom_style has no angular "
               "velocity or torque to damp");
  // syntax: a_1 ... a_N [rotation b_1 ... b_N], N = number of atom types
  alpha_.assign(ntypes_ + 1, 0.0);
  beta_.assign(ntypes_ + 1, 0.0);
  const int iarg = parse_list(narg, arg, 3, "force", alpha_);
  if (iarg == narg)
    beta_ = alpha_;  // default: moments are damped like forces
  else
    parse_list(narg, arg, iarg + 1, "rotation", beta_);
  gone_.assign(2 * (ntypes_ + 1), 0.0);

  scalar_flag = vector_flag = 1;
  size_vector = ntypes_ + 2;
  global_freq = 1;
  extscalar = extvector = 1;
  restart_global = restart_peratom = 1;
  create_attribute = 1;
  grow_arrays(atom->nmax);
  atom->add_callback(0);
  atom->add_callback(1);
  for (int i = 0; i < atom->nlocal; i++) set_arrays(i);
}

FixDampingLocal::~FixDampingLocal()
{
  atom->delete_callback(id, 0);
  atom->delete_callback(id, 1);
  for (int k = 0; k < NARRAY; k++) memory->destroy(state_[k]);
}

// One coefficient per atom type from arg[iarg...] into coef[1..ntypes]; stops
// at the keyword 'rotation' and returns its index (or narg).
int FixDampingLocal::parse_list(int narg, char **arg, int iarg, const char *what,
                                std::vector<double> &coef)
{
  const bool forces = strcmp(what, "force") == 0;
  int n = 0;
  for (; iarg < narg && strcmp(arg[iarg], "rotation") != 0; iarg++) {
    if (n++ == ntypes_)
      style_fail(lmp, "Fix damping/local %s: unexpected argument '%s' after the %d %s "
                 "coefficients (one per atom type)%s", id, arg[iarg], ntypes_, what,
                 forces ? "; the only keyword is 'rotation'" : "");
    char *end = NULL;
    coef[n] = strtod(arg[iarg], &end);
    if (end == arg[iarg] || *end != '\0')
      style_fail(lmp, "Fix damping/local %s: %s coefficient for atom type %d is '%s', which is "
                 "not a number (allowed range [0, 1])", id, what, n, arg[iarg]);
    if (!(coef[n] >= 0.0 && coef[n] <= 1.0))
      style_fail(lmp, "Fix damping/local %s: %s coefficient for atom type %d is %s, outside the "
                 "allowed range [0, 1]", id, what, n, arg[iarg]);
  }
  if (!forces && iarg < narg)
    style_fail(lmp, "Fix damping/local %s: keyword 'rotation' given twice", id);
  if (n != ntypes_)
    style_fail(lmp, "Fix damping/local %s: expected %d %s coefficients%s (one per atom type, the "
               "box has %d types), got %d", id, ntypes_, what,
               forces ? "" : " after keyword 'rotation'", ntypes_, n);
  return iarg;
}

int FixDampingLocal::setmask()
{
  return PRE_INITIAL_INTEGRATE | PRE_FINAL_INTEGRATE | END_OF_STEP | POST_RUN;
}

// Atoms of this fix's group, over all ranks, in (in) or outside (!in) groupbits.
int FixDampingLocal::count(int groupbits, bool in)
{
  int mine = 0, all = 0;
  for (int i = 0; i < atom->nlocal; i++)
    if ((atom->mask[i] & groupbit) && ((atom->mask[i] & groupbits) != 0) == in) mine++;
  MPI_Allreduce(&mine, &all, 1, MPI_INT, MPI_SUM, world);
  return all;
}

// The damping and its energy are those of velocity Verlet (fix nve/sphere)
// moving the atoms sphere by sphere: a rigid body or a multisphere clump would
// be damped sphere by sphere, unlike PFC's clumps, which are damped as bodies.
// Two damping/local fixes on one atom would damp it twice.
void FixDampingLocal::init()
{
  if (strstr(update->integrate_style, "respa"))
    style_fail(lmp, "Fix damping/local does not support run_style respa");
  int nve = 0, n;
  for (int k = 0; k < modify->nfix; k++) {
    Fix *fix = modify->fix[k];
    if (strcmp(fix->style, "nve/sphere") == 0)
      nve |= fix->groupbit;
    else if ((fix->time_integrate || strstr(fix->style, "rigid") ||
              strstr(fix->style, "multisphere")) && (n = count(fix->groupbit, true)) > 0)
      style_fail(lmp, "Fix damping/local %s: %d atoms of group %s are also integrated by fix %s "
                 "(%s); only atoms moved by fix nve/sphere can be damped (rigid bodies and "
                 "multisphere clumps would be damped sphere by sphere): leave them out of the "
                 "group", id, n, group->names[igroup], fix->id, fix->style);
  }
  if ((n = count(nve, false)) > 0)
    style_fail(lmp, "Fix damping/local %s: %d atoms of group %s are not integrated by fix "
               "nve/sphere; the damping needs the atoms it acts on to be moved by fix "
               "nve/sphere: define one for them, or leave them out of the group", id, n,
               group->names[igroup]);
  const int me = modify->find_fix(id);
  for (int k = 0; k < modify->nfix; k++) {
    Fix *fix = modify->fix[k];
    if (strcmp(fix->style, style) == 0) {
      if (k < me && (n = count(fix->groupbit, true)) > 0)
        style_fail(lmp, "Fix damping/local %s: %d atoms of its group %s are also in group %s of "
                   "fix damping/local %s; only one fix damping/local per atom is allowed (it "
                   "would be damped twice): use one fix, with one coefficient per atom type",
                   id, n, group->names[igroup], group->names[fix->igroup], fix->id);
    } else if (k > me && (modify->fmask[k] & PRE_FINAL_INTEGRATE)) {
      style_warn(lmp, "Fix damping/local %s: fix %s (%s) acts at pre_final_integrate after it; "
                 "forces it adds there are not damped. Define fix damping/local after it.", id,
                 fix->id, fix->style);
    }
  }
}

void FixDampingLocal::setup(int /*vflag*/)
{
  // Other fixes may still add setup forces after this one; wait for all.
  setup_pending_ = true;
  sums_valid_ = false;
  for (int i = 0; i < atom->nlocal; i++) state_[SNAP][i][SNAP_TYPE] = atom->type[i];
}

// After a setup: its forces, complete now. Verlet::run has already advanced
// ntimestep, so they belong to the step before. An atom whose x, v and omega
// are those of the snapshot, with the step counter unchanged, keeps its
// signs: it is damped as an uninterrupted run would damp it. Any other atom
// (first run, created since, or edited between the runs by velocity, set,
// displace_atoms, ...) takes the signs of its velocity now.
// Then the half step ahead, driven by the forces in atom->f, is part of the
// run: the damped setup forces, or after `run N pre no` (no setup) the last
// step's, whose half step the end of that run took out.
void FixDampingLocal::pre_initial_integrate()
{
  if (setup_pending_) {
    setup_pending_ = false;
    build_coefficients();
    const bool same_step = snap_step_ == update->ntimestep - 1;
    double **x = atom->x, **v = atom->v, **omega = atom->omega;
    for (int i = 0; i < atom->nlocal; i++) {
      const double *s = state_[SNAP][i];
      bool same = same_step;
      for (int k = 0; k < 3; k++) {
        // A periodic image shift at the setup is not an edit.
        const double prd = domain->prd[k], dx = x[i][k] - s[k];
        same = same && v[i][k] == s[3 + k] && omega[i][k] == s[6 + k] &&
               (domain->periodicity[k]
                    ? std::fabs(dx - prd * std::floor(dx / prd + 0.5)) <= 1e-12 * prd
                    : dx == 0.0);
      }
      const double keep[3] = {same ? 1.0 : 0.0, same ? 1.0 : 0.0, same ? 1.0 : 0.0};
      DampingLocal::damp_setup(3, &ca_[3 * i], keep, v[i], atom->f[i], state_[FD][i]);
      DampingLocal::damp_setup(3, &cb_[3 * i], keep, omega[i], atom->torque[i], state_[MD][i]);
    }
  }
  if (!pending_in_work_) shift_pending(1.0);
}

void FixDampingLocal::pre_final_integrate()
{
  // LIGGGHTS reorders the atoms (exchange, sort, deletions) only where it
  // builds the neighbour lists.
  const int n = 3 * atom->nlocal;
  if (neighbor->ago == 0 || ca_.size() != static_cast<size_t>(n)) build_coefficients();
  if (n == 0) return;
  DampingLocal::damp(n, &ca_[0], atom->v[0], atom->f[0], state_[FD][0]);
  DampingLocal::damp(n, &cb_[0], atom->omega[0], atom->torque[0], state_[MD][0]);
}

void FixDampingLocal::end_of_step()
{
  const int n = 3 * atom->nlocal;
  sums_valid_ = false;
  if (n == 0) return;
  DampingLocal::add_work(n, update->dt, state_[FD][0], atom->v[0], state_[WF][0]);
  DampingLocal::add_work(n, update->dt, state_[MD][0], atom->omega[0], state_[WM][0]);
}

// End of a run: the half step ahead is not done (the next run recomputes its
// forces). A run without steps (run 0) damped nothing: its setup forces, still
// in atom->f, wait for the first step of the next run (which with `pre no` has
// no setup of its own), and the signs and the snapshot stay those of the last
// run that made steps.
void FixDampingLocal::post_run()
{
  if (pending_in_work_) shift_pending(-1.0);
  if (setup_pending_) return;
  for (int i = 0; i < atom->nlocal; i++) snapshot(i, state_[SNAP][i]);
  snap_step_ = update->ntimestep;
}

void FixDampingLocal::snapshot(int i, double *s) const
{
  for (int k = 0; k < 3; k++) {
    s[k] = atom->x[i][k];
    s[3 + k] = atom->v[i][k];
    s[6 + k] = atom->omega[i][k];
  }
}

// The coefficient of each force and moment component (0 outside the group):
// three copies per atom, so that the loops of a step run over flat arrays and
// vectorise (the per-atom loop they replaced: docs/benchmarks.md, history).
void FixDampingLocal::build_coefficients()
{
  const int nlocal = atom->nlocal;
  ca_.resize(3 * nlocal);
  cb_.resize(3 * nlocal);
  for (int i = 0; i < nlocal; i++) {
    const bool in = (atom->mask[i] & groupbit) != 0;
    for (int k = 0; k < 3; k++) {
      ca_[3 * i + k] = in ? alpha_[atom->type[i]] : 0.0;
      cb_[3 * i + k] = in ? beta_[atom->type[i]] : 0.0;
    }
  }
}

// Work of the half step after the last point, atom i, forces and moments. Needs
// the damped force of that point, still in atom->f at the end of a step.
// Moments of inertia as in fix nve/sphere: solid sphere, disc in 2d.
void FixDampingLocal::atom_pending(int i, double *pf, double *pm) const
{
  const double dt = update->dt, dtf = 0.5 * dt * force->ftm2v;
  const double inertia = domain->dimension == 2 ? 0.5 : 0.4;
  const double m = atom->rmass[i], r = atom->radius[i];
  const double kick = dtf / m, kick_rot = dtf / (inertia * m * r * r);
  *pf = *pm = 0.0;
  for (int k = 0; k < 3; k++) {
    *pf += DampingLocal::pending(dt, kick, state_[FD][i][k], atom->v[i][k], atom->f[i][k]);
    *pm += DampingLocal::pending(dt, kick_rot, state_[MD][i][k], atom->omega[i][k],
                                 atom->torque[i][k]);
  }
}

// Puts the half step ahead into the work (sign 1, the start of a run) or takes
// it out (sign -1, its end).
void FixDampingLocal::shift_pending(double sign)
{
  double pf, pm;
  for (int i = 0; i < atom->nlocal; i++) {
    atom_pending(i, &pf, &pm);
    state_[WF][i][0] += sign * pf;
    state_[WM][i][0] += sign * pm;
  }
  pending_in_work_ = sign > 0.0;
  sums_valid_ = false;
}

// The energy dissipated: minus the work of the damping, without the half step
// ahead. sums_ (laid out as gone_) holds it by type, forces and moments apart,
// summed over the ranks once per step for the scalar and all the vector.
double FixDampingLocal::compute_vector(int n)
{
  const int n1 = ntypes_ + 1;
  if (!sums_valid_) {
    std::vector<double> local(gone_);
    for (int i = 0; i < atom->nlocal; i++) {
      double pf = 0.0, pm = 0.0;
      if (pending_in_work_) atom_pending(i, &pf, &pm);
      const double *wf = state_[WF][i], *wm = state_[WM][i];
      local[atom->type[i]] -= wf[0] + wf[1] + wf[2] - pf;
      local[n1 + atom->type[i]] -= wm[0] + wm[1] + wm[2] - pm;
    }
    sums_.resize(2 * n1);
    MPI_Allreduce(&local[0], &sums_[0], 2 * n1, MPI_DOUBLE, MPI_SUM, world);
    sums_valid_ = true;
  }
  if (n < ntypes_) return sums_[n + 1] + sums_[n1 + n + 1];  // type n+1
  double sum = 0.0;  // n = N: by forces, N+1: by moments
  for (int t = 1; t <= ntypes_; t++) sum += sums_[(n - ntypes_) * n1 + t];
  return sum;
}

double FixDampingLocal::compute_scalar()
{
  return compute_vector(ntypes_) + compute_vector(ntypes_ + 1);  // forces + moments
}

// Global restart: ntypes, step of the snapshot, work of the deleted atoms per
// type (the rest is per atom).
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
  if (static_cast<int>(list[0]) != ntypes_)
    return style_warn(lmp, "Fix damping/local %s: the restart file holds energies for %d atom "
                      "types but the box has %d; the energy of deleted atoms starts again from 0",
                      id, static_cast<int>(list[0]), ntypes_);
  snap_step_ = static_cast<bigint>(list[1]);
  // Rank 0 carries the whole restored sum so that the MPI sum stays right.
  for (int k = 0; k < 2 * (ntypes_ + 1); k++) gone_[k] = comm->me == 0 ? list[2 + k] : 0.0;
  sums_valid_ = false;
}

void FixDampingLocal::grow_arrays(int nmax)
{
  for (int k = 0; k < NARRAY; k++) memory->grow(state_[k], nmax, WIDTH[k], "damping/local:state");
}

// Atom j is overwritten by atom i. With delflag, j leaves this rank: sent to
// another one (its work, packed, left 0 behind: pack_exchange) or deleted, and
// then its work stays here, under the type it had.
void FixDampingLocal::copy_arrays(int i, int j, int delflag)
{
  const int t = static_cast<int>(state_[SNAP][j][SNAP_TYPE]);
  if (delflag && t >= 1 && t <= ntypes_) {
    const double *wf = state_[WF][j], *wm = state_[WM][j];
    gone_[t] -= wf[0] + wf[1] + wf[2];
    gone_[ntypes_ + 1 + t] -= wm[0] + wm[1] + wm[2];
    sums_valid_ = false;
  }
  for (int k = 0; k < NARRAY; k++)
    for (int c = 0; c < WIDTH[k]; c++) state_[k][j][c] = state_[k][i][c];
}

void FixDampingLocal::set_arrays(int i)
{
  for (int k = 0; k < NARRAY; k++)
    for (int c = 0; c < WIDTH[k]; c++)
      state_[k][i][c] = k == SNAP ? std::numeric_limits<double>::quiet_NaN() : 0.0;
  state_[SNAP][i][SNAP_TYPE] = atom->type[i];
}

int FixDampingLocal::pack_atom(int i, double *buf) const
{
  int m = 0;
  for (int k = 0; k < NARRAY; k++)
    for (int c = 0; c < WIDTH[k]; c++) buf[m++] = state_[k][i][c];
  return m;
}

// The atom leaves this rank with its state; the work it takes along must not
// be booked again here as that of a deleted atom (copy_arrays, next).
int FixDampingLocal::pack_exchange(int i, double *buf)
{
  const int m = pack_atom(i, buf);
  for (int c = 0; c < 3; c++) state_[WF][i][c] = state_[WM][i][c] = 0.0;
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
  pack_atom(i, buf + 1);
  if (pending_in_work_) {
    double pf, pm;
    atom_pending(i, &pf, &pm);
    buf[1 + ROW_WF] -= pf;
    buf[1 + ROW_WM] -= pm;
    snapshot(i, buf + 1 + ROW_SNAP);
  }
  return NPER + 1;
}

void FixDampingLocal::unpack_restart(int nlocal, int nth)
{
  double *row = atom->extra[nlocal];
  for (int k = 0; k < nth; k++) row += static_cast<int>(row[0]);
  unpack_exchange(nlocal, row + 1);
}

int FixDampingLocal::size_restart(int /*i*/) { return NPER + 1; }
int FixDampingLocal::maxsize_restart() { return NPER + 1; }

double FixDampingLocal::memory_usage()
{
  return static_cast<double>(atom->nmax) * NPER * sizeof(double) +
         static_cast<double>(ca_.capacity() + cb_.capacity()) * sizeof(double);
}
