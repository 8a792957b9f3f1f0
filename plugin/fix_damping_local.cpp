// fix damping/local (docs/fix_damping_local.md): at pre_final_integrate it damps the whole F
// with the half-step velocity and books the work by type on the rank that did it (deleted or
// lost atoms keep theirs); a setup's forces wait for the first step.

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

// Sums by lanes (component j in lane j mod 4): the same bits from every build, four
// components per operation in the AVX2 variant picked at load time (docs/benchmarks.md).
typedef double lanes __attribute__((vector_size(32)));
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && __GNUC__ >= 6 && \
    !defined(DAMPING_LOCAL_NO_TARGET_CLONES)
__attribute__((target_clones("avx2", "default")))
#endif
void DampingLocal::damp(int n, double c, const double *__restrict kick,
                        const double *__restrict v, double *__restrict f, double *sums)
{
  lanes p = {0.0, 0.0, 0.0, 0.0}, q = p;
  const int n4 = n & ~3;
  for (int j = 0; j < n4; j += 4) {
    lanes fd, u, k, fn;
    for (int l = 0; l < 4; l++)
      fn[l] = f[j + l], u[l] = v[j + l], k[l] = kick[j + l], fd[l] = force(c, fn[l], u[l]);
    fn += fd;
    for (int l = 0; l < 4; l++) f[j + l] = fn[l];
    p += fd * u, q += fd * k * fn;
  }
  for (int j = n4; j < n; j++) {
    const double fd = force(c, f[j], v[j]), fn = (f[j] += fd);
    p[j - n4] += fd * v[j], q[j - n4] += fd * kick[j] * fn;
  }
  sums[0] += (p[0] + p[1]) + (p[2] + p[3]), sums[1] += (q[0] + q[1]) + (q[2] + q[3]);
}

FixDampingLocal::FixDampingLocal(LAMMPS *lmp, int narg, char **arg) :
  Fix(lmp, narg, arg), ntypes_(atom->ntypes), alpha_(ntypes_ + 1, 0.0),
  done_(2 * ntypes_ + 2, 0.0), next_(done_), setup_pending_(false), mark_step_(-1)
{
  if (!atom->radius_flag || !atom->rmass_flag || !atom->omega_flag || !atom->torque_flag)
    style_fail(lmp, FLERR, "Fix damping/local requires atom attributes radius, rmass, omega "
               "and torque (atom_style sphere or granular)");
  const bool types = narg > 3 && strcmp(arg[3], "types") == 0;  // [types M] a_1 .. a_M
  char *end = NULL;                                                // [rotation b_1 .. b_M]
  const int ntyp = !types ? ntypes_ : narg > 4 ? static_cast<int>(strtol(arg[4], &end, 10)) : 0;
  if (types && (narg < 5 || *end != '\0' || ntyp < 1 || ntyp > ntypes_))
    style_fail(lmp, FLERR, "Fix damping/local %s: types is '%s', not an integer in [1, %d]", id,
               narg > 4 ? arg[4] : "", ntypes_);
  const int iarg = parse(narg, arg, types ? 5 : 3, ntyp, true, alpha_);
  beta_ = alpha_;  // default: moments damped like forces
  if (iarg < narg) parse(narg, arg, iarg + 1, ntyp, false, beta_);
  scalar_flag = vector_flag = extscalar = extvector = global_freq = restart_global = 1;
  size_vector = ntypes_ + 2;
}

// ntyp coefficients from arg[iarg..] into c[1..ntyp], up to 'rotation'; its index.
int FixDampingLocal::parse(int narg, char **arg, int iarg, int ntyp, bool forces,
                           std::vector<double> &c)
{
  const char *what = forces ? "force" : "rotation";
  int n = 0;
  for (char *end = NULL; iarg < narg && strcmp(arg[iarg], "rotation") != 0; iarg++) {
    if (n++ == ntyp)
      style_fail(lmp, FLERR, "Fix damping/local %s: unexpected argument '%s' after %d %s "
                 "coefficients (one per type)", id, arg[iarg], ntyp, what);
    c[n] = strtod(arg[iarg], &end);
    if (end == arg[iarg] || *end != '\0' || !(c[n] >= 0.0 && c[n] <= 1.0))
      style_fail(lmp, FLERR, "Fix damping/local %s: %s coefficient of type %d is '%s', not a "
                 "number in [0, 1]", id, what, n, arg[iarg]);
  }
  if (!forces && iarg < narg)
    style_fail(lmp, FLERR, "Fix damping/local %s: keyword 'rotation' given twice", id);
  if (n != ntyp)
    style_fail(lmp, FLERR, "Fix damping/local %s: %d %s coefficients expected (types 1 to %d), "
               "got %d", id, ntyp, what, ntyp, n);
  return iarg;
}

// The damping and its energy are those of fix nve/sphere, sphere by sphere (PFC: clumps).
void FixDampingLocal::init()
{
  if (strstr(update->integrate_style, "respa"))
    style_fail(lmp, FLERR, "Fix damping/local does not support run_style respa");
  auto count = [this](int bits, bool in) {  // atoms of the group, all ranks, in (or not) bits
    int mine = 0, all = 0;
    for (int i = 0; i < atom->nlocal; i++)
      mine += (atom->mask[i] & groupbit) && ((atom->mask[i] & bits) != 0) == in;
    MPI_Allreduce(&mine, &all, 1, MPI_INT, MPI_SUM, world);
    return all;
  };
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
    else if (strcmp(fix->style, style) == 0 && k < me && (n = count(fix->groupbit, true)) > 0)
      style_fail(lmp, FLERR, "Fix damping/local %s: %d atoms of its group %s are also in group %s "
                 "of fix damping/local %s; only one fix damping/local per atom is allowed", id, n,
                 group->names[igroup], group->names[fix->igroup], fix->id);
    else if (k > me && strcmp(fix->style, style) != 0 && (modify->fmask[k] & PRE_FINAL_INTEGRATE) &&
             count(fix->groupbit, true) > 0)
      style_warn(lmp, "Fix damping/local %s: fix %s (%s) acts at pre_final_integrate after it; "
                 "forces it adds there are not damped", id, fix->id, fix->style);
  }
  if ((n = count(nve, false)) > 0)
    style_fail(lmp, FLERR, "Fix damping/local %s: %d atoms of group %s are not integrated by fix "
               "nve/sphere", id, n, group->names[igroup]);
}

void FixDampingLocal::setup(int /*vflag*/)
{
  setup_pending_ = true;  // the first step drops next_: the new forces drive the next kick
  signs_ = gather();      // atoms may have changed ranks since
  if (mark_step_ != update->ntimestep) signs_.clear();
  rebuild();
}

// The forces of the last setup (`run 0` leaves them to the next run), damped with sign(v),
// or for an atom unchanged since the end of the last run with the sign of then (post_run).
void FixDampingLocal::pre_initial_integrate()
{
  double **f[2] = {atom->f, atom->torque}, **v[2] = {atom->v, atom->omega};
  for (size_t k = 0; !setup_pending_ && k < done_.size(); k++) done_[k] += next_[k];
  for (int i = 0; setup_pending_ && i < atom->nlocal; i++) {
    if (!(atom->mask[i] & groupbit)) continue;
    const int t = atom->type[i];
    const double c[2] = {alpha_[t], beta_[t]}, kick[2] = {kf_[3 * i], km_[3 * i]};
    double s[6], sum[2] = {0.0, 0.0};
    for (int k = 0; k < 6; k++) s[k] = DampingLocal::sign(v[k / 3][i][k % 3]);
    const uint64_t key = signs_.empty() ? 0 : hash(i) & ~31ULL;
    std::vector<uint64_t>::iterator it = std::lower_bound(signs_.begin(), signs_.end(), key);
    for (; key && it != signs_.end() && (*it & ~31ULL) == key; ++it)
      s[(*it >> 2) & 7] = static_cast<double>(*it & 3) - 1.0;
    for (int k = 0; k < 6; k++) {
      double &x = f[k / 3][i][k % 3], d = DampingLocal::force(c[k / 3], x, s[k]);
      sum[k / 3] += d * (2.0 * v[k / 3][i][k % 3] + kick[k / 3] * (x += d));
    }
    for (int b = 0; b < 2; b++)  // the share of the half kick ahead
      done_[b * (ntypes_ + 1) + t] += 0.25 * update->dt * sum[b];
  }
  setup_pending_ = false;
  next_.assign(next_.size(), 0.0);
}

// Flat loops over the force and moment components of each run of damped atoms of one type
// (rebuilt where LIGGGHTS may have reordered atoms: where it builds neighbour lists).
void FixDampingLocal::pre_final_integrate()
{
  if (neighbor->ago == 0 || kf_.size() != 3 * static_cast<size_t>(atom->nlocal)) rebuild();
  for (size_t r = 0; r < runs_.size(); r += 3) {
    const int i = runs_[r], n = 3 * runs_[r + 1], t = runs_[r + 2];
    double s[4] = {0.0, 0.0, 0.0, 0.0}, q = 0.25 * update->dt;
    DampingLocal::damp(n, alpha_[t], &kf_[3 * i], atom->v[i], atom->f[i], s);
    DampingLocal::damp(n, beta_[t], &km_[3 * i], atom->omega[i], atom->torque[i], s + 2);
    for (int b = 0, j = t; b < 2; b++, j += ntypes_ + 1) {  // the shares of the two half kicks
      done_[j] += q * (2.0 * s[2 * b] + s[2 * b + 1]);
      next_[j] += q * (2.0 * s[2 * b] + 3.0 * s[2 * b + 1]);
    }
  }
}

// The step, and the damped components whose half-step velocity had another sign than v now
// (the damped forces are still in atom->f). A run without steps changes nothing.
void FixDampingLocal::post_run()
{
  if (setup_pending_) return;
  mark_step_ = update->ntimestep;
  signs_.clear();
  double **f[2] = {atom->f, atom->torque}, **v[2] = {atom->v, atom->omega};
  for (int i = 0; i < atom->nlocal; i++) {
    if (!(atom->mask[i] & groupbit)) continue;
    const int t = atom->type[i];
    const double c[2] = {alpha_[t], beta_[t]}, kick[2] = {kf_[3 * i], km_[3 * i]};
    for (int k = 0; k < 6; k++) {
      const double u = v[k / 3][i][k % 3], fn = f[k / 3][i][k % 3];
      const double s = DampingLocal::half_step_sign(u, kick[k / 3], fn);
      if (c[k / 3] > 0.0 && s != DampingLocal::sign(u))
        signs_.push_back((hash(i) & ~31ULL) | static_cast<uint64_t>(4 * k + s + 1));
    }
  }
}

// signs_ of all ranks, sorted, without duplicates.
std::vector<uint64_t> FixDampingLocal::gather()
{
  int n = static_cast<int>(signs_.size()), total = 0;
  std::vector<int> counts(comm->nprocs), offsets(comm->nprocs);
  MPI_Allgather(&n, 1, MPI_INT, &counts[0], 1, MPI_INT, world);
  for (int p = 0; p < comm->nprocs; p++) offsets[p] = total, total += counts[p];
  std::vector<uint64_t> all(total + 1);  // never empty
  MPI_Allgatherv(n ? &signs_[0] : &all[0], n, MPI_UINT64_T, &all[0], &counts[0], &offsets[0],
                 MPI_UINT64_T, world);
  std::sort(all.begin(), all.end() - 1);
  all.erase(std::unique(all.begin(), all.end() - 1), all.end());
  return all;
}

// Runs of damped atoms of one type (first atom, atoms, type); per component of damped atoms
// the half kicks dt/2 / m and dt/2 / I as fix nve/sphere makes them.
void FixDampingLocal::rebuild()
{
  km_ = kf_ = std::vector<double>(3 * atom->nlocal, 0.0);
  runs_.clear();
  for (int i = 0, t; i < atom->nlocal; i++) {
    if (!(atom->mask[i] & groupbit) || (alpha_[t = atom->type[i]] == 0.0 && beta_[t] == 0.0))
      continue;
    const size_t r = runs_.size();
    if (r > 0 && runs_[r - 3] + runs_[r - 2] == i && runs_[r - 1] == t) runs_[r - 2]++;
    else runs_.push_back(i), runs_.push_back(1), runs_.push_back(t);
    const double dtf = 0.5 * update->dt * force->ftm2v, rad = atom->radius[i], m = atom->rmass[i];
    for (int j = 3 * i; j < 3 * i + 3; j++)
      kf_[j] = dtf / m, km_[j] = dtf / (domain->dimension == 2 ? 0.5 : 0.4) / (rad * rad * m);
  }
}

// A hash of v, omega and x (in non-periodic dimensions: a setup wraps x): edits change it.
uint64_t FixDampingLocal::hash(int i)
{
  uint64_t h = 0x2545F4914F6CDD1DULL, bits;
  for (int k = 0; k < 9; k++) {
    const double d = k < 3 ? atom->v[i][k] : k < 6 ? atom->omega[i][k - 3] :
                     domain->periodicity[k - 6] ? 0.0 : atom->x[i][k - 6];
    memcpy(&bits, &d, sizeof(bits));
    h = (h ^ bits) * 0x9E3779B97F4A7C15ULL, h ^= h >> 29;
  }
  return h;
}

// Minus the work summed over the ranks at every call: of type n+1 (forces and moments), or
// for n = N of the forces, N+1 of the moments.
double FixDampingLocal::compute_vector(int n)
{
  std::vector<double> all(done_.size());
  MPI_Allreduce(&done_[0], &all[0], static_cast<int>(all.size()), MPI_DOUBLE, MPI_SUM, world);
  double sum = 0.0;
  for (int b = 0; b < 2; b++)
    for (int t = 1; t <= ntypes_; t++)
      if (n < ntypes_ ? t == n + 1 : b == n - ntypes_) sum -= all[b * (ntypes_ + 1) + t];
  return sum;
}

// Global restart: ntypes, step of the signs (now, during a run), work by type, the signs.
void FixDampingLocal::write_restart(FILE *fp)
{
  const int n = 2 * (ntypes_ + 1);
  if (update->whichflag != 0) post_run();
  std::vector<uint64_t> signs = gather();
  std::vector<double> list(3 + n + signs.size());
  MPI_Allreduce(&done_[0], &list[2], n, MPI_DOUBLE, MPI_SUM, world);
  list[0] = ntypes_, list[1] = static_cast<double>(mark_step_), list[2 + n] = signs.size();
  if (!signs.empty()) memcpy(&list[3 + n], &signs[0], signs.size() * sizeof(uint64_t));
  const int size = static_cast<int>(list.size() * sizeof(double));
  if (comm->me == 0) fwrite(&size, sizeof(int), 1, fp), fwrite(&list[0], size, 1, fp);
}

// Every rank reads all; rank 0 keeps the work, every rank the signs.
void FixDampingLocal::restart(char *buf)
{
  const double *list = reinterpret_cast<double *>(buf);
  if (static_cast<int>(list[0]) != ntypes_)
    return style_warn(lmp, "Fix damping/local %s: restart file for %d atom types, the box has "
                      "%d; f_%s starts from 0", id, static_cast<int>(list[0]), ntypes_, id);
  const size_t n = done_.size(), nsigns = static_cast<size_t>(list[2 + n]);
  mark_step_ = static_cast<bigint>(list[1]);
  for (size_t k = 0; k < n; k++) done_[k] = comm->me == 0 ? list[2 + k] : 0.0;
  const uint64_t *signs = reinterpret_cast<const uint64_t *>(list + 3 + n);
  signs_.assign(signs, signs + nsigns);
}
