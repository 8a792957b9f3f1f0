/* fix damping/local (docs/fix_damping_local.md). At pre_final_integrate the
   fix damps the complete F with the half-step velocity, books the damping's
   share of the half kick to v(t+dt) and keeps that of the next step's first
   half kick in next_, booked at the next pre_initial_integrate. The work is
   booked by type on the rank that did it: no per-atom state, and deleted or
   lost atoms keep theirs. A setup's forces are damped at the first step. */

#include "fix_damping_local.h"
#include <algorithm>
#include <cstdlib>
#include <cstring>
#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "force.h"
#include "group.h"
#include "modify.h"
#include "neighbor.h"
#include "style_error.h"
#include "update.h"

using namespace LAMMPS_NS;
using namespace FixConst;

// The sums run in the order of the components (GCC vectorises the rest and
// adds in order), so that every build gives the same bits. On x86-64 GCC also
// builds an AVX2 variant, picked at load time (docs/benchmarks.md).
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && __GNUC__ >= 6 && \
    !defined(DAMPING_LOCAL_NO_TARGET_CLONES)
__attribute__((target_clones("avx2", "default")))
#endif
int DampingLocal::damp(int n, const double *__restrict c, const double *__restrict kick,
                       const double *__restrict v, double *__restrict f, double *sums,
                       double *__restrict amb)
{
  double p = 0.0, q = 0.0;
  int64_t m = 0;
  for (int j = 0; j < n; j++) {
    const double f0 = f[j], fd = force(c[j], f0, v[j]), fn = (f[j] += fd);
    p += fd * v[j];
    q += fd * kick[j] * fn;
    // v(t+dt) as fix nve/sphere will make it, setup_force's estimate from it
    const double u = (v[j] + kick[j] * fn) - kick[j] * f0;
    const double w = kick[j] * (c[j] * (f0 < 0.0 ? -f0 : f0));
    amb[j] = static_cast<double>((u < 0.0 ? -u : u) < w + w);
    m += amb[j] != 0.0;
  }
  sums[0] += p;
  sums[1] += q;
  return static_cast<int>(m);
}

FixDampingLocal::FixDampingLocal(LAMMPS *lmp, int narg, char **arg) :
  Fix(lmp, narg, arg), ntypes_(atom->ntypes), setup_pending_(false), same_(false),
  mark_step_(-1), mark_sum_(0), mine_step_(-1), major_(0)
{
  if (!atom->radius_flag || !atom->rmass_flag || !atom->omega_flag || !atom->torque_flag)
    style_fail(lmp, FLERR, "Fix damping/local requires atom attributes radius, rmass, omega "
               "and torque (atom_style sphere or granular)");
  int iarg = 3, ntyp = ntypes_;  // [types M] a_1 .. a_M [rotation b_1 .. b_M]
  if (narg > 3 && strcmp(arg[3], "types") == 0) {
    char *end = NULL;
    ntyp = narg > 4 ? static_cast<int>(strtol(arg[4], &end, 10)) : 0;
    if (narg < 5 || *end != '\0' || ntyp < 1 || ntyp > ntypes_)
      style_fail(lmp, FLERR, "Fix damping/local %s: types is '%s', not an integer in [1, %d] "
                 "(the number of atom types)", id, narg > 4 ? arg[4] : "", ntypes_);
    iarg = 5;
  }
  alpha_.assign(ntypes_ + 1, 0.0);
  iarg = parse(narg, arg, iarg, ntyp, "force", alpha_);
  beta_ = alpha_;  // default: moments damped like forces
  if (iarg < narg) parse(narg, arg, iarg + 1, ntyp, "rotation", beta_);
  done_.assign(2 * (ntypes_ + 1), 0.0);
  next_ = done_;
  scalar_flag = vector_flag = extscalar = extvector = global_freq = restart_global = 1;
  size_vector = ntypes_ + 2;
}

// ntyp coefficients from arg[iarg..] into c[1..ntyp], up to the keyword
// 'rotation'; returns its index (or narg).
int FixDampingLocal::parse(int narg, char **arg, int iarg, int ntyp, const char *what,
                           std::vector<double> &c)
{
  const bool forces = what[0] == 'f';
  int n = 0;
  for (; iarg < narg && strcmp(arg[iarg], "rotation") != 0; iarg++) {
    if (n++ == ntyp)
      style_fail(lmp, FLERR, "Fix damping/local %s: unexpected argument '%s' after the %d %s "
                 "coefficients (one per atom type)%s", id, arg[iarg], ntyp, what,
                 forces ? "; the only keyword is 'rotation'" : "");
    char *end = NULL;
    c[n] = strtod(arg[iarg], &end);
    if (end == arg[iarg] || *end != '\0')
      style_fail(lmp, FLERR, "Fix damping/local %s: %s coefficient for atom type %d is '%s', "
                 "which is not a number (allowed range [0, 1])", id, what, n, arg[iarg]);
    if (!(c[n] >= 0.0 && c[n] <= 1.0))
      style_fail(lmp, FLERR, "Fix damping/local %s: %s coefficient for atom type %d is %s, "
                 "outside the allowed range [0, 1]", id, what, n, arg[iarg]);
  }
  if (!forces && iarg < narg)
    style_fail(lmp, FLERR, "Fix damping/local %s: keyword 'rotation' given twice", id);
  if (n != ntyp)
    style_fail(lmp, FLERR, "Fix damping/local %s: expected %d %s coefficients%s (one per atom "
               "type, %s %d%s), got %d", id, ntyp, what, forces ? "" : " after keyword 'rotation'",
               ntyp == ntypes_ ? "the box has" : "types 1 to", ntyp,
               ntyp == ntypes_ ? " types" : "", n);
  return iarg;
}

int FixDampingLocal::setmask() { return PRE_INITIAL_INTEGRATE | PRE_FINAL_INTEGRATE | POST_RUN; }

// Atoms of the group, over all ranks, in (in) or outside (!in) groupbits.
int FixDampingLocal::count(int groupbits, bool in)
{
  int mine = 0, all = 0;
  for (int i = 0; i < atom->nlocal; i++)
    if ((atom->mask[i] & groupbit) && ((atom->mask[i] & groupbits) != 0) == in) mine++;
  MPI_Allreduce(&mine, &all, 1, MPI_INT, MPI_SUM, world);
  return all;
}

// The damping and its energy are those of velocity Verlet (fix nve/sphere)
// sphere by sphere; PFC damps clumps as bodies.
void FixDampingLocal::init()
{
  if (strstr(update->integrate_style, "respa"))
    style_fail(lmp, FLERR, "Fix damping/local does not support run_style respa");
  int nve = 0, n;
  const int me = modify->find_fix(id);
  for (int k = 0; k < modify->nfix; k++) {
    Fix *fix = modify->fix[k];
    if (strcmp(fix->style, "nve/sphere") == 0)
      nve |= fix->groupbit;
    else if ((fix->time_integrate || strstr(fix->style, "rigid") ||
              strstr(fix->style, "multisphere")) && (n = count(fix->groupbit, true)) > 0)
      style_fail(lmp, FLERR, "Fix damping/local %s: %d atoms of group %s are also integrated by "
                 "fix %s (%s); only atoms moved by fix nve/sphere can be damped", id, n,
                 group->names[igroup], fix->id, fix->style);
    else if (strcmp(fix->style, style) == 0) {
      if (k < me && (n = count(fix->groupbit, true)) > 0)
        style_fail(lmp, FLERR, "Fix damping/local %s: %d atoms of its group %s are also in "
                   "group %s of fix damping/local %s; only one fix damping/local per atom is "
                   "allowed", id, n, group->names[igroup], group->names[fix->igroup], fix->id);
    } else if (k > me && (modify->fmask[k] & PRE_FINAL_INTEGRATE))
      style_warn(lmp, "Fix damping/local %s: fix %s (%s) acts at pre_final_integrate after it; "
                 "forces it adds there are not damped", id, fix->id, fix->style);
  }
  if ((n = count(nve, false)) > 0)
    style_fail(lmp, FLERR, "Fix damping/local %s: %d atoms of group %s are not integrated by fix "
               "nve/sphere (define one, or leave them out of the group)", id, n,
               group->names[igroup]);
  // A continued run: nothing changed (checked before the setup wraps x)
  same_ = mark_step_ >= 0 && mark_step_ == update->ntimestep && checksum() == mark_sum_;
}

void FixDampingLocal::setup(int /*vflag*/)
{
  setup_pending_ = true;
  next_.assign(next_.size(), 0.0);  // the new forces drive the next kick
  mine_ = gather();                 // atoms may have changed ranks since
  if (!same_ || mine_step_ != update->ntimestep) mine_.clear();
  rebuild();
}

// The forces of the last setup (a `run 0` leaves them for the next run, which
// with `pre no` has none of its own), damped with sign(v), or if nothing has
// changed since the last run that made steps with the sign recorded by its
// last step or else of v - dt/2 F/m: the half-step velocity before the setup.
void FixDampingLocal::pre_initial_integrate()
{
  if (!setup_pending_) {
    for (size_t k = 0; k < done_.size(); k++) done_[k] += next_[k];
  } else {
    setup_pending_ = false;
    double **f[2] = {atom->f, atom->torque}, **v[2] = {atom->v, atom->omega};
    for (int i = 0; i < atom->nlocal; i++) {
      if (!(atom->mask[i] & groupbit)) continue;
      const int t = atom->type[i];
      const double c[2] = {alpha_[t], beta_[t]}, kick[2] = {kf_[3 * i], km_[3 * i]};
      double s[6] = {2, 2, 2, 2, 2, 2}, sum[2] = {0.0, 0.0};  // 2: no sign recorded
      const int64_t tag = atom->tag[i];
      std::vector<int64_t>::iterator it = std::lower_bound(mine_.begin(), mine_.end(), tag << 5);
      for (; it != mine_.end() && (*it >> 5) == tag; ++it)
        s[(*it >> 2) & 7] = static_cast<double>(*it & 3) - 1.0;
      for (int k = 0; k < 6; k++) {
        const int b = k / 3;
        double &x = f[b][i][k % 3], u = v[b][i][k % 3];
        const double d = s[k] != 2 ? DampingLocal::force(c[b], x, s[k]) :
                         DampingLocal::setup_force(c[b], x, u, kick[b], same_);
        sum[b] += d * (2.0 * u + kick[b] * (x += d));
      }
      done_[t] += 0.25 * update->dt * sum[0];  // the share of the half kick ahead
      done_[ntypes_ + 1 + t] += 0.25 * update->dt * sum[1];
    }
  }
  next_.assign(next_.size(), 0.0);
}

// The rank's most frequent damped type by flat loops over all force and
// moment components (vectorised), the atoms of other types one by one.
void FixDampingLocal::pre_final_integrate()
{
  // LIGGGHTS reorders atoms only where it builds the neighbour lists
  const int n = 3 * atom->nlocal;
  if (neighbor->ago == 0 || ca_.size() != static_cast<size_t>(n)) rebuild();
  mine_.clear();
  mine_step_ = update->ntimestep;
  double s[4] = {0.0, 0.0, 0.0, 0.0};
  if (major_ > 0) damp_atoms(0, n, &ca_[0], &cb_[0], s), book(major_, s);
  for (size_t k = 0; k < others_.size(); k++) {
    const int i = others_[k], t = atom->type[i];
    const double a[3] = {alpha_[t], alpha_[t], alpha_[t]}, b[3] = {beta_[t], beta_[t], beta_[t]};
    s[0] = s[1] = s[2] = s[3] = 0.0;
    damp_atoms(i, 3, a, b, s);
    book(t, s);
  }
}

// Damps the n force and n moment components from atom i0 on (coefficients
// cf, cm), adds their sums to s[0..1] and s[2..3] and records, as (tag * 8 +
// component) * 4 + sign + 1, the sign of those setup_force could mistake.
void FixDampingLocal::damp_atoms(int i0, int n, const double *cf, const double *cm, double *s)
{
  double **f[2] = {atom->f, atom->torque}, **v[2] = {atom->v, atom->omega}, *amb = &amb_[3 * i0];
  const double *c[2] = {cf, cm}, *kick[2] = {&kf_[3 * i0], &km_[3 * i0]};
  for (int b = 0; b < 2; b++)
    if (DampingLocal::damp(n, c[b], kick[b], v[b][i0], f[b][i0], s + 2 * b, amb))
      for (int j = 0; j < n; j++)
        if (amb[j] != 0.0)
          mine_.push_back((static_cast<int64_t>(atom->tag[i0 + j / 3]) * 8 + 3 * b + j % 3) * 4 +
                          static_cast<int64_t>(DampingLocal::sign(v[b][i0][j])) + 1);
}

// mine_ of all ranks, sorted, without duplicates (after a setup or a restart
// every rank holds all).
std::vector<int64_t> FixDampingLocal::gather()
{
  int n = static_cast<int>(mine_.size()), total = 0;
  std::vector<int> counts(comm->nprocs), offsets(comm->nprocs);
  MPI_Allgather(&n, 1, MPI_INT, &counts[0], 1, MPI_INT, world);
  for (int p = 0; p < comm->nprocs; p++) offsets[p] = total, total += counts[p];
  std::vector<int64_t> all(total + 1);
  MPI_Allgatherv(mine_.empty() ? &all[0] : &mine_[0], n, MPI_INT64_T, &all[0], &counts[0],
                 &offsets[0], MPI_INT64_T, world);
  all.pop_back();
  std::sort(all.begin(), all.end());
  all.erase(std::unique(all.begin(), all.end()), all.end());
  return all;
}

// The shares of the two half kicks of the damped force and moment, s[0..1]
// and s[2..3] (DampingLocal::damp).
void FixDampingLocal::book(int t, const double *s)
{
  const double q = 0.25 * update->dt;
  for (int b = 0, k = t; b < 2; b++, k += ntypes_ + 1) {
    done_[k] += q * (2.0 * s[2 * b] + s[2 * b + 1]);
    next_[k] += q * (2.0 * s[2 * b] + 3.0 * s[2 * b + 1]);
  }
}

// next_ stays for `run N pre no`. A run without steps changes nothing.
void FixDampingLocal::post_run()
{
  if (setup_pending_) return;
  mark_step_ = update->ntimestep;
  mark_sum_ = checksum();
}

// Per component: the coefficients of the rank's most frequent damped type (0
// elsewhere) and, for damped atoms, the half kick per unit force and moment,
// dt/2 / m and dt/2 / I (as fix nve/sphere); the atoms of the other types.
void FixDampingLocal::rebuild()
{
  const int nlocal = atom->nlocal, *type = atom->type, *mask = atom->mask;
  std::vector<int> n(ntypes_ + 1, 0);
  for (int i = 0; i < nlocal; i++)
    if ((mask[i] & groupbit) && (alpha_[type[i]] > 0.0 || beta_[type[i]] > 0.0)) n[type[i]]++;
  major_ = 0;
  for (int t = 1; t <= ntypes_; t++)
    if (n[t] > n[major_]) major_ = t;
  ca_.assign(3 * nlocal, 0.0);
  cb_ = kf_ = km_ = amb_ = ca_;
  others_.clear();
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit) || n[type[i]] == 0) continue;
    if (type[i] != major_) others_.push_back(i);
    const bool in = type[i] == major_;
    // as fix nve/sphere computes them, to the last bit
    const double dtf = 0.5 * update->dt * force->ftm2v, r = atom->radius[i], m = atom->rmass[i];
    const double kf = dtf / m, km = dtf / (domain->dimension == 2 ? 0.5 : 0.4) / (r * r * m);
    for (int k = 3 * i; k < 3 * i + 3; k++) {
      ca_[k] = in ? alpha_[major_] : 0.0, cb_[k] = in ? beta_[major_] : 0.0;
      kf_[k] = kf, km_[k] = km;
    }
  }
}

// Sum over the atoms of a hash of id, v, omega and x (x in non-periodic
// dimensions only): an edit between two runs changes it.
uint64_t FixDampingLocal::checksum()
{
  uint64_t mine = 0, all = 0;
  for (int i = 0; i < atom->nlocal; i++) {
    uint64_t h = static_cast<uint64_t>(atom->tag[i]), bits;
    for (int k = 0; k < 9; k++) {
      const double d = k < 3 ? (domain->periodicity[k] ? 0.0 : atom->x[i][k])
                             : (k < 6 ? atom->v[i][k - 3] : atom->omega[i][k - 6]);
      memcpy(&bits, &d, sizeof(bits));
      h = (h ^ bits) * 0x9E3779B97F4A7C15ULL;
      h ^= h >> 29;
    }
    mine += h;
  }
  MPI_Allreduce(&mine, &all, 1, MPI_UINT64_T, MPI_SUM, world);
  return all;
}

// Minus the work of the damping, summed over the ranks at every call: by type
// (forces and moments), n = N: by the forces, N+1: by the moments.
double FixDampingLocal::compute_vector(int n)
{
  const int n1 = ntypes_ + 1;
  std::vector<double> all(2 * n1);
  MPI_Allreduce(&done_[0], &all[0], 2 * n1, MPI_DOUBLE, MPI_SUM, world);
  if (n < ntypes_) return -(all[n + 1] + all[n1 + n + 1]);
  double sum = 0.0;
  for (int t = 1; t <= ntypes_; t++) sum -= all[(n - ntypes_) * n1 + t];
  return sum;
}

double FixDampingLocal::compute_scalar()
{
  return compute_vector(ntypes_) + compute_vector(ntypes_ + 1);
}

// Global restart: ntypes, step and checksum of the last run that made steps
// (of now, when written during a run), the work by type, the step of the
// recorded signs, their number and the signs of all ranks.
void FixDampingLocal::write_restart(FILE *fp)
{
  const int n = 2 * (ntypes_ + 1);
  const std::vector<int64_t> signs = gather();
  std::vector<double> list(5 + n + signs.size());
  MPI_Allreduce(&done_[0], &list[3], n, MPI_DOUBLE, MPI_SUM, world);
  if (update->whichflag != 0 && !setup_pending_) post_run();
  list[0] = ntypes_;
  list[1] = static_cast<double>(mark_step_);
  memcpy(&list[2], &mark_sum_, sizeof(mark_sum_));
  list[3 + n] = static_cast<double>(mine_step_);
  list[4 + n] = static_cast<double>(signs.size());
  if (!signs.empty()) memcpy(&list[5 + n], &signs[0], signs.size() * sizeof(int64_t));
  const int size = static_cast<int>(list.size() * sizeof(double));
  if (comm->me == 0)
    fwrite(&size, sizeof(int), 1, fp), fwrite(&list[0], sizeof(double), list.size(), fp);
}

// Every rank reads all; rank 0 keeps the work, every rank the signs.
void FixDampingLocal::restart(char *buf)
{
  const double *list = reinterpret_cast<double *>(buf);
  if (static_cast<int>(list[0]) != ntypes_)
    return style_warn(lmp, "Fix damping/local %s: restart file for %d atom types, the box has "
                      "%d; f_%s starts from 0", id, static_cast<int>(list[0]), ntypes_, id);
  const size_t n = done_.size(), nsigns = static_cast<size_t>(list[4 + n]);
  mark_step_ = static_cast<bigint>(list[1]);
  memcpy(&mark_sum_, &list[2], sizeof(mark_sum_));
  for (size_t k = 0; k < n; k++) done_[k] = comm->me == 0 ? list[3 + k] : 0.0;
  mine_step_ = static_cast<bigint>(list[3 + n]);
  mine_.resize(nsigns);
  if (nsigns) memcpy(&mine_[0], &list[5 + n], nsigns * sizeof(int64_t));
}
