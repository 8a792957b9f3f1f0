/* Registration of our fix styles in the stock (prebuilt) LIGGGHTS library.

   Upstream LIGGGHTS learns about a fix style at compile time: the build scans
   every header for a FixStyle(name,Class) block and generates style_fix.h,
   which Modify's constructor turns into entries of its private map
   Modify::fix_map (style name -> creator function; computes likewise in
   Modify::compute_map). Debian ships the library already built, so we add
   our entries to those maps at run time instead.

   The map is private and LIGGGHTS offers no public way to extend it. C++
   waives access checks for the template arguments of an explicit template
   instantiation ([temp.explicit]), so instantiating a template with
   &Modify::fix_map yields a member pointer to it, which a friend function
   hands out. This is the only place in the project that relies on the trick;
   an upstream source build does not need it (drop plugin/fix_*.{h,cpp} into
   src/ and rebuild).

   Restriction: the `clear` command recreates Modify with the stock map, so our
   styles are unknown after `clear`. */

#include "register_styles.h"

#include <map>
#include <string>

#include "compute.h"
#include "fix.h"
#include "lammps.h"
#include "modify.h"

#include "compute_drop_probe.h"
#include "compute_energy_budget.h"
#include "fix_damping_local.h"
#include "fix_damping_rigid.h"
#include "fix_neigh_single.h"
#include "fix_progress.h"
#include "fix_rolling_work.h"
#include "fix_slip_work.h"
#include "fix_wall_gran_lean.h"
#include "force.h"
#include "pair_gran_lean.h"

namespace {

using LAMMPS_NS::Compute;
using LAMMPS_NS::Fix;
using LAMMPS_NS::LAMMPS;
using LAMMPS_NS::Modify;

// Same signatures as Modify's private FixCreator and ComputeCreator typedefs.
typedef Fix *(*FixCreator)(LAMMPS *, int, char **);
typedef Compute *(*ComputeCreator)(LAMMPS *, int, int, char **);

// One tag per private member: its type, and the friend that returns a
// pointer to it once MemberAccess has been instantiated with that member.
struct FixMapTag {
  typedef std::map<std::string, FixCreator> *Modify::*type;
  friend type member(FixMapTag);
};
struct ComputeMapTag {
  typedef std::map<std::string, ComputeCreator> *Modify::*type;
  friend type member(ComputeMapTag);
};

template <class Tag, typename Tag::type M>
struct MemberAccess {
  friend typename Tag::type member(Tag) { return M; }
};

template struct MemberAccess<FixMapTag, &Modify::fix_map>;
template struct MemberAccess<ComputeMapTag, &Modify::compute_map>;

template <class T>
Fix *create_fix(LAMMPS *lmp, int narg, char **arg)
{
  return new T(lmp, narg, arg);
}

template <class T>
LAMMPS_NS::Pair *create_pair(LAMMPS *lmp)
{
  return new T(lmp);
}

template <class T>
Compute *create_compute(LAMMPS *lmp, int iarg, int narg, char **arg)
{
  return new T(lmp, iarg, narg, arg);
}

}  // namespace

void rockshed::register_styles(LAMMPS *lmp)
{
  std::map<std::string, FixCreator> &fix_map = *(lmp->modify->*member(FixMapTag()));
  fix_map["damping/local"] = &create_fix<LAMMPS_NS::FixDampingLocal>;
  fix_map["damping/rigid"] = &create_fix<LAMMPS_NS::FixDampingRigid>;
  fix_map["neigh/single"] = &create_fix<LAMMPS_NS::FixNeighSingle>;
  fix_map["progress"] = &create_fix<LAMMPS_NS::FixProgress>;
  fix_map["rolling/work"] = &create_fix<LAMMPS_NS::FixRollingWork>;
  fix_map["slip/work"] = &create_fix<LAMMPS_NS::FixSlipWork>;
  fix_map["wall/gran/lean"] = &create_fix<LAMMPS_NS::FixWallGranLean>;
  std::map<std::string, ComputeCreator> &compute_map = *(lmp->modify->*member(ComputeMapTag()));
  compute_map["drop/probe"] = &create_compute<LAMMPS_NS::ComputeDropProbe>;
  compute_map["energy/budget"] = &create_compute<LAMMPS_NS::ComputeEnergyBudget>;
  // Force's pair style map is public
  (*lmp->force->pair_map)["gran/lean"] = &create_pair<LAMMPS_NS::PairGranLean>;
}
